"""The report's data (:mod:`kernelsym.report.data`) rendered to LaTeX through the shipped template.

The template (``templates/report.tex``, package data) is plain LaTeX with ``%%NAME%%`` markers on
lines of their own; :func:`fill` replaces each by a block built here (a marker is a LaTeX comment,
so the bare template still compiles). Text from the data is escaped (:func:`escape`); exact values
and expressions, stored as SymPy strings, are read back by the safe parser
(:func:`kernelsym.parse.parse_expression`, never ``eval``) and typeset by ``sympy.latex``. Floats are
printed with :data:`DIGITS` significant digits, so the ``.tex`` is the same byte for byte for the
same data (the ``timing`` key is never read).
"""

from __future__ import annotations

import math
import re
from importlib import resources

import sympy as sp

DIGITS = 4
_MARKER = re.compile(r"^%%([A-Z0-9_]+)%%$", re.MULTILINE)
_SPECIAL = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_", "{": r"\{",
            "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}", "<": r"\textless{}",
            ">": r"\textgreater{}", "|": r"\textbar{}"}
_ESCAPE = re.compile("|".join(re.escape(c) for c in _SPECIAL))
_OPENING_QUOTE = re.compile(r"(^|[\s(])'")
VERDICT_COLOUR = {"reproduced": "ok", "partly": "partly", "not reproduced": "bad", "not checkable": "na"}


def escape(text) -> str:
    """``text`` with LaTeX's special characters escaped; ``--`` kept as two hyphens (no en-dash ligature)."""
    text = _ESCAPE.sub(lambda m: _SPECIAL[m.group()], str(text)).replace("--", "-{}-")
    return _OPENING_QUOTE.sub(r"\1`", text)


def num(x, digits: int = DIGITS) -> str:
    """A float in math mode (no ``$``): fixed significant digits, ``a \\times 10^{b}`` outside [1e-3, 1e4)."""
    if x is None:
        return r"\text{--}"
    if isinstance(x, bool):
        return r"\text{yes}" if x else r"\text{no}"
    x = float(x)
    if math.isnan(x):
        return r"\text{--}"
    if math.isinf(x):
        return r"\infty" if x > 0 else r"-\infty"
    if x == 0:
        return "0"
    if 1e-3 <= abs(x) < 1e4:
        return f"{x:.{digits}g}"
    mantissa, exponent = f"{x:.{digits - 1}e}".split("e")
    return rf"{mantissa} \times 10^{{{int(exponent)}}}"


def m(x, digits: int = DIGITS) -> str:
    """:func:`num` wrapped in ``$...$``."""
    return f"${num(x, digits)}$"


def expr(text: str | None) -> str:
    """A SymPy string typeset by ``sympy.latex`` (math mode content); ``\\texttt`` when it does not parse."""
    from kernelsym.errors import KernelError
    from kernelsym.parse import parse_expression

    if text is None:
        return r"\text{--}"
    if text in ("oo", "inf"):
        return r"\infty"
    try:
        return sp.latex(parse_expression(text))
    except KernelError:
        return r"\text{\texttt{" + escape(text) + "}}"


def value(v: dict | None, decimal: bool = True) -> str:
    """An exact value ``{"exact", "value", "numeric"}``: typeset, shortened by factor(together()) when that helps.

    A numeric value (the mpmath fallback) is shown as its decimal only, marked with ``\\approx``.
    """
    from kernelsym.errors import KernelError
    from kernelsym.parse import parse_expression

    if v is None or v.get("exact") is None:
        return r"$\text{--}$"
    if v.get("numeric"):
        return rf"$\approx {num(v['value'], 10)}$"
    try:
        e = parse_expression(v["exact"])
    except KernelError:
        return r"\texttt{" + escape(v["exact"]) + "}"
    short = sp.factor(sp.together(e))
    e = short if sp.count_ops(short) < sp.count_ops(e) else e
    if e.is_Rational or not decimal or v.get("value") is None:
        return f"${sp.latex(e)}$"
    return rf"${sp.latex(e)} \approx {num(v['value'])}$"


def fill(template: str, blocks: dict[str, str]) -> str:
    """Replace every ``%%NAME%%`` line of ``template`` by ``blocks[NAME]``; every marker and block must match."""
    names = _MARKER.findall(template)
    missing, unused = set(names) - set(blocks), set(blocks) - set(names)
    if missing or unused:
        raise ValueError(f"template markers without blocks: {sorted(missing)}; blocks without markers: "
                         f"{sorted(unused)}")
    return _MARKER.sub(lambda mt: blocks[mt.group(1)].rstrip("\n"), template)


def template() -> str:
    """The shipped LaTeX template (package data ``kernelsym/report/templates/report.tex``)."""
    return resources.files("kernelsym.report").joinpath("templates/report.tex").read_text(encoding="utf-8")


def render(data: dict) -> str:
    """The report's ``.tex`` text from its data (deterministic: same data, same bytes)."""
    return fill(template(), blocks(data))


# -- helpers for the blocks -----------------------------------------------------------------------

def _label(e: dict) -> str:
    """A kernel's table label: its Table 1 number, or a dagger for kernels not in the paper."""
    return str(e["number"]) if e["source"] == "paper" else ("U" if e["source"] == "user" else "C")


def _name(e: dict) -> str:
    return escape(e["name"]) + (r" \textit{(user)}" if e["source"] == "user" else "")


def _failure(e: dict, *stages: str) -> str | None:
    msgs = [f["message"] for f in e["failures"] if f["stage"] in stages]
    return "; ".join(msgs) if msgs else None


def _failed_cell(message: str, columns: int) -> str:
    return rf"\multicolumn{{{columns}}}{{L{{0.6\linewidth}}}}{{\textcolor{{bad}}{{failed:}} {escape(message)}}}"


def _rows(rows: list[list[str]]) -> str:
    return "\n".join(" & ".join(r) + r" \\" for r in rows)


def _longtable(spec: str, header: list[str], rows: list[list[str]], caption: str | None = None) -> str:
    head = " & ".join(header) + r" \\"
    cap = rf"\caption{{{caption}}}\\" + "\n" if caption else ""
    return (f"\\begin{{longtable}}{{{spec}}}\n{cap}\\toprule\n{head}\n\\midrule\n\\endhead\n\\bottomrule\n"
            f"\\endfoot\n{_rows(rows)}\n\\end{{longtable}}\n")


def _yes(flag, extra: str = "") -> str:
    if flag is None:
        return "--"
    return (r"\textcolor{ok}{yes}" if flag else r"\textcolor{bad}{no}") + extra


def _cases(analysis: dict) -> str:
    """W(q) per piece with its interval (a ``cases`` environment), zero beyond a compact support."""
    pieces = analysis["pieces"]
    lines = []
    for p in pieces:
        hi = "" if p["hi"] == "oo" else rf" < {expr(p['hi'])}"
        lines.append(rf"{expr(p['w'])}, & {expr(p['lo'])} \le q{hi}")
    if analysis["compact"]:
        lines.append(rf"0, & q \ge {expr(analysis['support_exact'])}")
    if len(lines) == 1:
        return r"\fit{$\displaystyle " + lines[0].replace("&", r"\quad") + "$}"
    return r"\fit{$\displaystyle \begin{cases}" + r" \\[0.6ex] ".join(lines) + r"\end{cases}$}"


def _kernels(data: dict) -> list[dict]:
    return data["kernels"]


# -- the blocks -----------------------------------------------------------------------------------

def _summary(data: dict) -> str:
    ks = _kernels(data)
    counts = {v: sum(c["verdict"] == v for c in data["claims"]) for v in VERDICT_COLOUR}
    paper = [e for e in ks if e["source"] == "paper"]
    others = [e for e in ks if e["source"] != "paper"]
    runs = (data["shocktube"] or {}).get("runs", [])
    text = (f"This report analyses {len(ks)} kernel{'s' if len(ks) != 1 else ''} "
            f"({len(paper)} of the paper's Table 1"
            + (f"; also: {', '.join(escape(e['name']) for e in others)}" if others else "") + ")"
            + (f" and runs the shock tube with {len(runs)} of them" if runs else "") + ". "
            f"Of the {len(data['claims'])} claims of the paper checked here, "
            + ", ".join(rf"\textcolor{{{VERDICT_COLOUR[v]}}}{{{counts[v]} {v}}}" for v in VERDICT_COLOUR) + ".")
    if data["failures"]:
        text += rf" \textcolor{{bad}}{{{len(data['failures'])} section(s) failed}} (Section~\ref{{sec:failures}})."
    return text + "\n"


def _claims_table(data: dict) -> str:
    rows = [[str(i), escape(c["claim"]), escape(c["where"]),
             rf"\textcolor{{{VERDICT_COLOUR[c['verdict']]}}}{{\textbf{{{c['verdict']}}}}}"]
            for i, c in enumerate(data["claims"], start=1)]
    return _longtable(r"@{}r L{10.2cm} L{3.0cm} L{2.4cm}@{}", ["", "Claim (paper)", "Where", "Verdict"], rows,
                      "The paper's claims and the verdicts of this computation (details below).")


def _claims_detail(data: dict) -> str:
    out = []
    for i, c in enumerate(data["claims"], start=1):
        out.append(rf"\claim{{{i}}}{{{escape(c['claim'])}}}{{{VERDICT_COLOUR[c['verdict']]}}}{{{c['verdict']}}}"
                   rf"{{{escape(c['where'])}}}{{{escape(c['id'])}}}")
        out.append(rf"\claimpart{{Computed}}{{{escape(c['test'])}}}")
        out.append(rf"\claimpart{{Result}}{{{escape(c['result'])}}}")
        if c["note"]:
            out.append(rf"\claimpart{{Note}}{{{escape(c['note'])}}}")
    return "\n".join(out) + "\n"


def _table1(data: dict) -> str:
    rows = []
    for e in _kernels(data):
        a = e["analysis"]
        if a is None:
            rows.append([_label(e), _name(e), _failed_cell(_failure(e, "analysis") or "no analysis", 3)])
            continue
        rows.append([_label(e), _name(e), _cases(a), value(a["dwdq_at_0"]), _yes(a["criterion2"])])
    return _longtable(r"@{}r L{2.4cm} L{9.4cm} L{3.2cm} l@{}",
                      ["No.", "Name", r"$W(q)$, $q = r/h$ ($h = 1$)", r"$\mathrm{d}W/\mathrm{d}q(0^+)$",
                       "Crit.~2"], rows, "Table 1 of the paper regenerated: the kernels and criterion 2, Eq.~(8).")


def _sigma(s: dict) -> str:
    if not s.get("normalisable", True):
        return r"\textit{not normalisable}"
    return rf"\fit{{{value(s)}}}"


def _normalisation(data: dict) -> str:
    rows = []
    for e in _kernels(data):
        a = e["analysis"]
        if a is None:
            rows.append([_label(e), _name(e), _failed_cell(_failure(e, "analysis") or "no analysis", 4)])
            continue
        rows.append([_label(e), _name(e), rf"\fit{{{value(a['normalisation'])}}}"]
                    + [_sigma(a["sigma"][d]) for d in ("1", "2", "3")])
    notes = [f"{escape(e['name'])}, {d}D: {escape(e['analysis']['sigma'][d]['reason'])}" for e in _kernels(data)
             if e["analysis"] for d in ("1", "2", "3") if not e["analysis"]["sigma"][d].get("normalisable", True)]
    table = _longtable(r"@{}r L{2.4cm} L{2.4cm} L{2.4cm} L{4.0cm} L{4.0cm}@{}",
                       ["No.", "Name", r"$\int w\,\mathrm{d}x$", r"$\sigma_1$", r"$\sigma_2$", r"$\sigma_3$"], rows,
                       r"Normalisation, Eq.~(1): the integral of $W$ as given (1D); $\sigma_d$ in 1, 2, 3 dimensions.")
    return table + ("\n".join(r"\noindent " + n + r"\par" for n in notes) + "\n" if notes else "")


def _verdict(v: dict) -> str:
    """positivity / monotonicity: yes, or no with the counterexample q; * when decided numerically."""
    star = "*" if v["numeric"] else ""
    if v["holds"]:
        return _yes(True, star)
    where = "" if v["counterexample"] is None else rf" ($q = {num(v['counterexample'], 3)}$)"
    return _yes(False, star + where)


def _fourier(f: dict | None) -> list[str]:
    """Per dimension: yes, or no with the minimum of the transform relative to its value at k = 0."""
    if not f:
        return ["--"] * 3
    return ["--" if "error" in f[d] else _yes(f[d]["nonnegative"], "" if f[d]["nonnegative"] else
                                              rf" (${num(f[d]['min'], 2)}$)") for d in ("1", "2", "3")]


def _smoothness(k) -> str:
    return r"$C^\infty$\textsuperscript{a}" if k is None else ("discontinuous" if k < 0 else f"$C^{{{k}}}$")


def _moments(data: dict) -> str:
    rows = []
    for e in _kernels(data):
        a = e["analysis"]
        if a is None:
            rows.append([_label(e), _name(e), _failed_cell(_failure(e, "analysis") or "no analysis", 3)])
            continue
        rows.append([_label(e), _name(e), *(rf"\fit{{{value(a['moments'][k])}}}" for k in ("2", "4")),
                     rf"$O(h^{{{a['error_order']}}})$"])
    return _longtable(r"@{}r L{2.4cm} L{5.8cm} L{5.8cm} l@{}",
                      ["No.", "Name", r"$\int x^2 W\,\mathrm{d}x$", r"$\int x^4 W\,\mathrm{d}x$", "Eq.~(3)"], rows,
                      "Second and fourth moments (1D, $h = 1$) and the order of the function estimate's error.")


def _properties(data: dict) -> str:
    rows = []
    for e in _kernels(data):
        a = e["analysis"]
        if a is None:
            rows.append([_label(e), _name(e), _failed_cell(_failure(e, "analysis") or "no analysis", 6)])
            continue
        rows.append([_label(e), _name(e), _smoothness(a["continuity_class"]), _verdict(a["positive"]),
                     _verdict(a["monotone"]), *_fourier(e["fourier"])])
    return _longtable(r"@{}r L{2.4cm} c L{1.4cm} L{2.2cm} L{2.3cm} L{2.3cm} L{2.3cm}@{}",
                      ["No.", "Name", "Class", r"$W \ge 0$", r"$W' \le 0$", r"$\hat W_1 \ge 0$",
                       r"$\hat W_2 \ge 0$", r"$\hat W_3 \ge 0$"], rows,
                      "Continuity class, positivity, monotonicity and the sign of the Fourier transform.")


def _at(u, alpha) -> str:
    return rf"$({u:g}, {alpha:g})$"


def _criteria(data: dict) -> str:
    by_id = {e["id"]: e for e in _kernels(data)}
    ranks2 = {r["kernel"]: r["rank"] for r in data["rankings"]["l2"]}
    rows = []
    for r in data["rankings"]["l1"]:
        e = by_id[r["kernel"]]
        c = e["criteria"]
        wm, wn = c["worst_M"], c["worst_N"]
        rows.append([str(r["rank"]), _label(e), _name(e) + ("*" if c["normalised_for_criteria"] else ""), m(c["l1"]),
                     f"{m(c['l2'])} ({ranks2[e['id']]})", f"{m(wm['M'] - 1.0)} at {_at(wm['u'], wm['alpha'])}",
                     f"{m(wn['N'])} at {_at(wn['u'], wn['alpha'])}"])
    failed = [e for e in _kernels(data) if e["criteria"] is None]
    rows += [["--", _label(e), _name(e), _failed_cell(_failure(e, "criteria", "analysis") or "not computed", 4)]
             for e in failed]
    out = _longtable(r"@{}r r L{2.4cm} l l l l@{}",
                     ["Rank", "No.", "Name", "$l_1$", "$l_2$ (rank)", r"worst $M - 1$ at $(u/d, \alpha)$",
                      r"worst $N$ at $(u/d, \alpha)$"], rows,
                     r"Criteria 1 and 3: $l_1$, $l_2$ (Eqs.~11--12) and the worst $M - 1$ and $N$ on the grid.")
    if any(e["criteria"] and e["criteria"]["normalised_for_criteria"] for e in _kernels(data)):
        out += r"\noindent * normalised for the criteria with its exact $\sigma_1$.\par" + "\n"
    return out


CAPTIONS = {
    "fig2": r"Influence of the estimated particle position on $M$ (paper's Fig.~2).",
    "fig3": r"Influence of the estimated particle position on $N$ (paper's Fig.~3).",
    "fig4": r"Influence of the smoothing length on $M$ (paper's Fig.~4).",
    "fig5": r"Influence of the smoothing length on $N$ (paper's Fig.~5).",
    "fig6": r"The deviations $l_1$ and $l_2$, Eqs.~(11)--(12) (paper's Fig.~6).",
    "fig7": r"Shock tube at $t = 0.15$: density, pressure, velocity and internal energy against the exact "
            r"solution (paper's Fig.~7).",
}


def _figure(name: str, path: str, names: dict) -> str:
    caption = CAPTIONS.get(name, rf"{escape(name)}.")
    if name.startswith("map-") and name[4:] in names:
        caption = (rf"$M - 1$ and $N$ of {escape(names[name[4:]])} over the $(u/d, \alpha)$ grid; the star marks the "
                   "worst point.")
    return (f"\\begin{{figure}}[htbp]\n\\centering\n\\includegraphics[width=\\linewidth,height=0.42\\textheight,"
            f"keepaspectratio]{{{path}}}\n\\caption{{{caption}}}\\label{{fig:{escape(name)}}}\n\\end{{figure}}\n")


def _figures(data: dict, fig7: bool) -> str:
    fig = data["figures"]
    files = {k: v for k, v in fig["files"].items() if (k == "fig7") == fig7}
    if files:
        names = {e["id"]: e["name"] for e in _kernels(data)}
        return "".join(_figure(k, v, names) for k, v in files.items())
    if not fig["requested"]:
        return r"\noindent\textit{Figures were not requested (\texttt{--no-figures}).}\par" + "\n"
    what = "Fig.~7" if fig7 else "Figs.~2--6"
    return (rf"\noindent\textit{{{what}: not produced (see the notes on standard error and "
            r"\texttt{report.json}).}\par" + "\n")


def _status(r: dict) -> str:
    if r["status"] == "ok":
        return r"\textcolor{ok}{stable}"
    if r["status"] == "unstable":
        f = r["failure"]
        return (rf"\textcolor{{bad}}{{unstable}} at step {f['step']} ($t = {num(f['time'], 3)}$), particle "
                rf"{f['particle']}: {escape(f['reason'])}")
    return rf"\textcolor{{bad}}{{failed}}: {escape(r['message'])}"


def _shocktube(data: dict) -> str:
    st = data["shocktube"]
    if st is None:
        return r"\noindent\textit{No shock-tube runs were requested.}\par" + "\n"
    p, x = st["params"], st["exact"]
    intro = (rf"\noindent {p['particles']} particles, $h = {num(p['h'])}$, $\Delta t = {num(p['dt'])}$, "
             rf"{p.get('steps', '--')} steps to $t = {num(p['t_end'])}$, $\gamma = {num(p['gamma'])}$. Exact solution "
             rf"(Riemann): $p^* = {num(x['p_star'])}$, $u^* = {num(x['u_star'])}$, rarefaction from "
             rf"$x = {num(x['rarefaction_head'])}$ to ${num(x['rarefaction_tail'])}$, contact at "
             rf"${num(x['contact'])}$, shock at $x = {num(x['shock'])}$.\par" + "\n")
    runs = st["runs"]
    status = _longtable(r"@{}L{2.6cm} L{10.4cm} l@{}", ["Kernel", "Status", "Shock at"],
                        [[escape(r["name"]), _status(r), m(r["shock_position"])] for r in runs],
                        r"Shock-tube runs: status and measured shock position.")
    rows = []
    for r in runs:
        if r["status"] != "ok":
            rows.append([escape(r["name"]), r"\multicolumn{5}{l}{no error norms: the run did not finish}"])
            continue
        for i, f in enumerate(("density", "pressure", "velocity", "energy")):
            err = r["errors"][f]
            rel = (r["relative_L1"] or {}).get(f)
            rows.append([escape(r["name"]) if i == 0 else "", f, m(err["L1"]), m(err["L2"]), m(err["Linf"]),
                         "--" if rel is None else rf"${num(100 * rel, 3)}\,\%$"])
    window = p.get("window", [-0.4, 0.4])
    errors = _longtable(r"@{}L{2.6cm} l l l l l@{}", ["Kernel", "Field", "$L_1$", "$L_2$", r"$L_\infty$",
                                                    r"$L_1/\overline{|f|}$"], rows,
                        rf"Errors against the exact solution over $[{num(window[0])}, {num(window[1])}]$.")
    return intro + status + errors


def _conventions(data: dict) -> str:
    items = [rf"\item[{escape(c['topic'])}] {escape(c['text'])}" for c in data["conventions"]]
    return "\\begin{description}\n" + "\n".join(items) + "\n\\end{description}\n"


def _failures(data: dict) -> str:
    if not data["failures"]:
        return r"\noindent No section failed.\par" + "\n"
    items = [rf"\item \textbf{{{escape(f['kernel'])}}}, {escape(f['stage'])}: {escape(f['message'])}"
             for f in data["failures"]]
    return "\\begin{itemize}\n" + "\n".join(items) + "\n\\end{itemize}\n"


def _versions(data: dict) -> str:
    rows = [[escape(k), r"\texttt{" + escape(v) + "}"] for k, v in data["versions"].items()]
    return "\\begin{tabular}{@{}ll@{}}\n\\toprule\n" + _rows(rows) + "\n\\bottomrule\n\\end{tabular}\n"


def blocks(data: dict) -> dict[str, str]:
    """Every ``%%NAME%%`` block of the template, built from ``data``."""
    return {
        "TITLE": escape(data["title"]), "PAPER": escape(data["paper"]), "SUMMARY": _summary(data),
        "CLAIMS_TABLE": _claims_table(data), "CLAIMS_DETAIL": _claims_detail(data), "TABLE1": _table1(data),
        "NORMALISATION": _normalisation(data), "MOMENTS": _moments(data), "PROPERTIES": _properties(data),
        "CRITERIA": _criteria(data),
        "CRITERIA_FIGURES": _figures(data, fig7=False), "SHOCKTUBE": _shocktube(data),
        "SHOCKTUBE_FIGURE": _figures(data, fig7=True), "CONVENTIONS": _conventions(data),
        "FAILURES": _failures(data), "VERSIONS": _versions(data),
    }
