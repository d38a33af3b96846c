"""The report's data (:mod:`kernelsym.report.data`) rendered to LaTeX through the shipped template.

The template (``templates/report.tex``, package data) is plain LaTeX with ``%%NAME%%`` markers on
lines of their own; :func:`fill` replaces each by a block built from the data by :func:`blocks` (a
marker is a LaTeX comment, so the bare template still compiles). The tables come from
:mod:`kernelsym.report.tables`, the text blocks from here; both typeset values with
:mod:`kernelsym.report.latex` (:func:`escape`, :func:`num`, exact values read back by the safe parser),
so the ``.tex`` is the same byte for byte for the same data (the ``timing`` key is never read).
"""

from __future__ import annotations

import re
from importlib import resources

from kernelsym.report import tables as T
from kernelsym.report.companions import latex as companions_latex
from kernelsym.report.dehnen_aly import latex as dehnen_aly_latex
from kernelsym.report.designed import latex as designed_latex
from kernelsym.report.latex import VERDICT_COLOUR, escape, expr, num, prose
from kernelsym.report.stability import latex as stability_latex
from kernelsym.report.verdicts import ordinal

__all__ = ["blocks", "escape", "fill", "num", "prose", "render", "template"]

_MARKER = re.compile(r"^%%([A-Z0-9_]+)%%$", re.MULTILINE)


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


# -- the text blocks ------------------------------------------------------------------------------

def _claim_by_id(data: dict, cid: str) -> dict | None:
    return next((c for c in data["claims"] if c["id"] == cid), None)


def _kname(name: str) -> str:
    """A kernel's name in running text, quoted when it holds a comma ('1/X, 2' is one kernel)."""
    return f"`{escape(name)}'" if "," in name else escape(name)


def _v(c: dict) -> str:
    return rf"\verdict{{{VERDICT_COLOUR[c['verdict']]}}}{{{c['verdict']}}}"


def _rho(t: dict | None) -> str:
    if not t or t.get("rho") is None:
        return "undefined"
    return rf"$\rho = {t['rho']:.2f}$ ($p = {t['p']:.3f}$)"


def _summary(data: dict) -> str:
    """The first page's findings, in prose, from the claims and the data; each names the claim that holds the
    numbers and its evidence (Table R3 lists them all)."""
    ks = data["kernels"]
    names = {e["id"]: e["name"] for e in ks}
    counts = {v: sum(c["verdict"] == v for c in data["claims"]) for v in VERDICT_COLOUR}
    paper = [e for e in ks if e["source"] == "paper"]
    others = [e for e in ks if e["source"] != "paper"]
    runs = (data["shocktube"] or {}).get("runs", [])
    head = (f"The paper is recomputed from the kernels' exact expressions for {len(ks)} kernel"
            f"{'s' if len(ks) != 1 else ''} ({len(paper)} of paper Table~1"
            + (f"; also: {', '.join(_kname(e['name']) for e in others)}" if others else "") + ")"
            + (f", {len(runs)} of them through the paper's shock tube" if runs else "") + ". "
            + rf"Of its {len(data['claims'])} statements checked (Table~\ref{{tab:claims}}), "
            + ", ".join(rf"\verdict{{{VERDICT_COLOUR[v]}}}{{{counts[v]} {v}}}" for v in VERDICT_COLOUR) + ".")
    claim = {c["id"]: (i, c) for i, c in enumerate(data["claims"], start=1)}
    items = []

    def say(cid, text):
        if cid in claim:
            i, c = claim[cid]
            items.append(text(c).rstrip(".") + f" (claim~{i}).")

    say("best-kernels", lambda c: "Gaussian and Q-spline best meet criteria 1 and 3: " + _v(c) + " -- ranks by "
        r"$l_1$, $l_2$: " + ", ".join(f"{escape(names.get(k, k))} {c['numbers']['l1_rank'][k]}, "
                                      f"{c['numbers']['l2_rank'][k]}" for k in c["numbers"].get("l1_rank", {})))
    say("quadric2-l1", lambda c: r"Quadric 2 has the largest $l_1$: " + _v(c) + (
        f" -- it is the {ordinal(c['numbers']['quadric-2_place_from_worst'])} largest; that of "
        f"{_kname(names.get(c['numbers']['worst'], ''))} is the largest" if c["numbers"].get("worst") not in
        (None, "quadric-2") else ""))
    say("quadric2-far", lambda c: r"Quadric 2's $M$ and $N$ are the furthest from their targets: " + _v(c) + (
        " -- the furthest of the eight kernels that satisfy criterion 2, not of all ten"
        if c["verdict"] == "partly" else ""))
    say("criteria-dynamic", lambda c: "The criteria agree with the dynamic test (the paper's main conclusion): "
        + _v(c) + (" -- density $L_1$ against $l_1$: " + _rho(c["numbers"]["tests"]["l1"]) + ", against $l_2$: "
                   + _rho(c["numbers"]["tests"]["l2"]) + f" over {len(c['numbers']['kernels'])} kernels"
                   + (r" (Figure~\ref{fig:scatter})" if "fig:scatter" in labels(data) else "")
                   if c["numbers"].get("tests") else ""))
    say("criterion1-critical", lambda c: "Criterion 1 is more critical than the other two: " + _v(c))
    say("higher-order-stable", lambda c: "Higher-order kernels are more stable: " + _v(c) + (
        " -- the continuity order against the lattice's unstable $\\alpha$ range: "
        + _rho(c["numbers"]["tests"].get("lattice")) + ", against the shock tube's noise at rest: "
        + _rho(c["numbers"]["tests"].get("shocktube")) if c["numbers"].get("tests") else ""))
    for cid, what in (("quadric2-shock", "Quadric 2's shock tube is unstable and far from exact"),
                      ("quadric1-front", "Quadric 1 overestimates the density ahead of the shock")):
        if cid in claim and claim[cid][1].get("explanation"):
            say(cid, lambda c, what=what: f"{what}: {_v(c)}; the paper's cause: {_v(c['explanation'])}")
    flat = claim.get("flat-gaussian-qspline", (0, {}))[1]
    exact = (flat.get("numbers") or {}).get("exact_partitions") or {}
    if exact:
        items.append("Exact partitions of unity ($M = 1$, $N = 0$ for every $u/d$): " + "; ".join(
            rf"{_kname(names.get(k, k))} at $\alpha = {', '.join(f'{a:g}' for a in al)}$" for k, al in exact.items())
            + (r" (Figures~\ref{fig:fig2}--\ref{fig:fig5})." if "fig:fig5" in labels(data) else "."))
    da = data.get("dehnen_aly")
    if da and da.get("claims"):  # the 2D/3D section: its verdicts (the measured cost claim through its macro)
        items.append(r"Dehnen \& Aly's claims in 3D (Section~\ref{sec:dehnen-aly}, " + escape(da["level"]) + " level): "
                     + "; ".join(f"({'abcdef'[i]}) " + (r"\verdict{\ksdacostcolour}{\ksdacostverdict}"
                                                       if c["id"] == "da-cost-sublinear" else _v(c))
                                 for i, c in enumerate(da["claims"])) + ".")
    text = head + "\n\\begin{itemize}\\setlength{\\itemsep}{0pt}\\setlength{\\parskip}{0pt}\n" + \
        "\n".join(rf"\item {t}" for t in items) + "\n\\end{itemize}\n"
    if data["failures"]:
        text += rf"\textcolor{{bad}}{{{len(data['failures'])} section(s) failed}} (Section~\ref{{sec:failures}})." + "\n"
    return text


def _ranges(alphas: list, ok: list, step: float) -> str:
    """The runs of consecutive ``alphas`` (spacing ``step``) where ``ok``: ``$0.8$--$1.2$, $2$``, or none."""
    good = [a for a, flag in zip(alphas, ok, strict=True) if flag]
    if not good:
        return "none"
    runs, start, prev = [], good[0], good[0]
    for a in good[1:]:
        if a - prev > step * 1.5:
            runs.append((start, prev))
            start = a
        prev = a
    runs.append((start, prev))
    return ", ".join(f"${a:g}$" if a == b else f"${a:g}$--${b:g}$" for a, b in runs)


def _stable_ranges(e: dict) -> str:
    """The alpha ranges of the 1D lattice-stability scan where the lattice does not pair."""
    s = e.get("stability")
    if not s:
        return "--"
    alphas = s["alphas"]
    step = alphas[1] - alphas[0] if len(alphas) > 1 else 0.0
    return _ranges(alphas, [not any(lo - 1e-9 <= a <= hi + 1e-9 for lo, hi in s["unstable_alpha"]) for a in alphas],
                   step)


#: the alphas at which a recommended kernel must not pair (the paper's usual h/d; paper Sect. 2: alpha = 1 usually)
USUAL_ALPHAS = (1.0, 1.2)


def _zone_cell(e: dict) -> str:
    """The 3D fcc alphas where the lattice does not pair (dispersion.zone), or why it was not scanned."""
    z = e.get("zone")
    if not z:
        return _stable_ranges(e) + r"\textsuperscript{1D}"
    if z.get("skipped"):
        f3 = ((e.get("fourier") or {}).get("3") or {}).get("nonnegative")
        return r"not scanned\textsuperscript{b}" + (r" ($\hat W_3 \ge 0$)" if f3 else "")
    alphas = z["alphas"]
    step = alphas[1] - alphas[0] if len(alphas) > 1 else 0.0
    return _ranges(alphas, [p is False for p in z["pairs"]], step)


def _pairs_free(e: dict) -> bool:
    """Does the kernel's lattice stay unpaired at :data:`USUAL_ALPHAS`? 3D fcc when scanned; an unscanned kernel
    with a non-negative 3D Fourier transform counts (Dehnen & Aly 2012: then it cannot pair); else the 1D scan."""
    z = e.get("zone")
    if z and not z.get("skipped"):
        at = dict(zip(z["alphas"], z["pairs"], strict=True))
        return all(at.get(a) is False for a in USUAL_ALPHAS)
    if z and z.get("skipped"):
        return bool(((e.get("fourier") or {}).get("3") or {}).get("nonnegative"))
    s = e.get("stability")
    return bool(s) and not s["unstable_alpha"]


def _takeaway(data: dict) -> str:
    """The per-kernel table to take away (criteria, stability, shock tube, cost) and the recommendation."""
    from kernelsym.report.tables import _label, _longtable, _yes
    from kernelsym.report.latex import s as sci

    ks = [e for e in data["kernels"] if e["criteria"] is not None]
    if not ks:
        return ""
    r1 = {r["kernel"]: r["rank"] for r in data["rankings"]["l1"]}
    r2 = {r["kernel"]: r["rank"] for r in data["rankings"]["l2"]}
    runs = {r["kernel"]: r for r in (data["shocktube"] or {}).get("runs", [])}
    done = sorted((k for k, r in runs.items() if r["status"] == "ok"), key=lambda k: runs[k]["errors"]["density"]["L1"])
    r3 = {k: i + 1 for i, k in enumerate(done)}
    rows = []
    for e in ks:
        run = runs.get(e["id"])
        if run is None:
            dyn = "--"
        elif run["status"] == "ok":
            dyn = f"{sci(run['errors']['density']['L1'])} ({r3[e['id']]})"
        else:
            dyn = r"\textcolor{bad}{" + run["status"] + "}"
        a = e["analysis"] or {}
        rows.append([_label(e), escape(e["name"]), _yes(a.get("criterion2")),
                     f"{sci(e['criteria']['l1'])} ({r1[e['id']]})", f"{sci(e['criteria']['l2'])} ({r2[e['id']]})",
                     _zone_cell(e), dyn, r"\kscost{" + escape(e["id"]) + "}"])
    zone = next((e["zone"] for e in ks if e.get("zone")), None)
    grid = "" if zone is None else ", ".join(f"{a:g}" for a in zone["alphas"])
    table = _longtable(r"@{}r L{1.9cm} c l l L{2.0cm} l r@{}",
                       ["No.", "Kernel", "Crit.~2", "$l_1$ (rank)", "$l_2$ (rank)", r"no pairing, $\alpha$",
                        r"shock tube $\rho$ $L_1$ (rank)", r"$\mu$s/step"], rows,
                       r"Each kernel at a glance: criterion 2 (Table~\ref{tab:table1}); $l_1$, $l_2$ of criteria 1 and "
                       r"3 (Table~\ref{tab:criteria}); the $\alpha = h/d$ of the grid " + grid + r" where the 3D fcc "
                       r"lattice of the solver's scheme, the kernel normalised in 3D, does not pair anywhere in the "
                       r"Brillouin zone (\texttt{kernelsym.numeric.dispersion.zone}; the 1D relation is in "
                       + refs(["tab:stability"], labels(data)) + r"; \textsuperscript{b} an infinite support is not "
                       r"scanned, for its cost: $\hat W_3 \ge 0$ rules pairing out, Dehnen \& Aly~\cite{dehnen2012}); the "
                       r"shock tube's density $L_1$ over $[-0.4, 0.4]$ ("
                       + refs(["tab:runs", "fig:scatter"], labels(data)) + r"); cost: the "
                       r"solver's measured wall time per shock-tube step (400 particles, one thread, compilation "
                       r"excluded; this run's timing, one run each at a load average of \ksload, so only differences "
                       r"of several times mean something; kept in \texttt{report-timing.tex}, not in the deterministic "
                       r"\texttt{report.tex}).", colsep="4pt", label="tab:takeaway")
    return table + _recommendation(data, ks, r1, r2, r3, runs)


def _recommendation(data, ks, r1, r2, r3, runs) -> str:
    """A kernel that passes criterion 2, never pairs on the scanned alpha range and ran stably; the best of those by
    the sum of its l1, l2 and shock-tube ranks. Deterministic: cost is shown, not used."""
    usual = "$ and $".join(f"{a:g}" for a in USUAL_ALPHAS)
    ok = [e for e in ks if (e["analysis"] or {}).get("criterion2") and _pairs_free(e) and e["id"] in r3]
    if not ok:
        return (r"\noindent\textbf{Recommendation.} No kernel here passes criterion 2, keeps its lattice unpaired at "
                rf"$\alpha = {usual}$ and ran the shock tube stably.\par" + "\n")
    score = {e["id"]: r1[e["id"]] + r2[e["id"]] + r3[e["id"]] for e in ok}
    ok.sort(key=lambda e: (score[e["id"]], r1[e["id"]]))
    best, rest = ok[0], ok[1:]
    best_run = runs[best["id"]]["errors"]["density"]["L1"]
    top_id = min(r3, key=r3.get)
    top = runs[top_id]["errors"]["density"]["L1"]
    names = {e["id"]: e["name"] for e in data["kernels"]}
    text = (rf"\noindent\textbf{{Recommendation.}} Of the kernels that satisfy criterion 2, whose lattice does not "
            rf"pair at the usual $\alpha = {usual}$ and whose shock tube ran stably "
            rf"({escape(', '.join(e['name'] for e in ok))}), "
            rf"\textbf{{{escape(best['name'])}}} has the best sum of its $l_1$, $l_2$ and shock-tube ranks "
            rf"({r1[best['id']]} + {r2[best['id']]} + {r3[best['id']]} = {score[best['id']]})")
    if top_id != best["id"]:
        text += (rf"; its density $L_1$ is {100 * (best_run / top - 1):.0f}\,\% above the best run's "
                 rf"({escape(names[top_id])})")
    if rest:
        text += rf"; next: {escape(', '.join(e['name'] for e in rest[:2]))}"
    return text + r". The shock tube's density $L_1$ barely separates the kernels that pass (a few per cent), so the " \
        r"criteria and the lattice's stability decide; the cost column is for the reader's own trade-off (it is " \
        r"measured, so it is not used here: the choice stays the same run to run).\par" + "\n"


def _notation(data: dict) -> str:
    """Symbols and the paper's equations, defined before any claim uses them."""
    return r"""\begin{description}\setlength{\itemsep}{0pt}
\item[Lattice] Particles sit on a 1D lattice of spacing $d$ (in $\lambda$ dimensions the paper's
$d^\lambda = m/\rho$); $u$, $0 \le u \le d/2$, is the distance of the estimated point from the nearest lattice
particle, so $u/d \in [0, 1/2]$ (paper Fig.~1).
\item[Kernel] $h$ is the smoothing length and $\alpha = h/d$ its dimensionless form (the paper's range
$0.8 \le \alpha \le 1.5$); $q = r/h$; $W(r, h) = \sigma_d\,w(q)/h^d$ with $w$ the shape and $\sigma_d$ its
normalisation in $d$ dimensions (paper Eq.~1); $R$ is the support radius in $q$; $W' = \mathrm{d}W/\mathrm{d}q$.
\item[Paper Eqs.] (1) normalisation; (3) the vanishing second moment; (4) the SPH interpolant; (5)--(6) criterion 1,
$M(u/d, \alpha) = 1$; (8) criterion 2, $\mathrm{d}W/\mathrm{d}r = 0$ at $r = 0$; (9)--(10) criterion 3,
$N(u/d, \alpha) = 0$; (11)--(12) the deviations $l_1$ of $M - 1$ and $l_2$ of $N$, root mean squares over the grid of
$u/d$ and $\alpha$; (13)--(15) the shock tube's density sum, momentum and energy equations.
\item[$M$, $N$] $M(u/d, \alpha) = \frac{1}{\alpha}\sum_k W\!\left(\frac{|u/d - k|}{\alpha}\right)$ and
$N(u/d, \alpha) = \frac{1}{\alpha}\sum_k W'\!\left(\frac{|u/d - k|}{\alpha}\right)\operatorname{sign}(u/d - k)$, the sums
over all lattice points $k$ (paper Eqs.~5 and 9 with $d = 1$ and the 1D-normalised $W$, so the targets are exactly
$M = 1$, $N = 0$); the factor $1/\alpha$ on $N$ is ours (below). At $u = 0$ the particle on the point contributes
$W'(0^+)$ ($\operatorname{sign} 0 = +1$), so $N(0, \alpha) = W'(0^+)/\alpha$ and criterion 3 contains criterion 2. $M$ and
$N$ always mean these lattice sums here; the mass a softened point encloses (Section~\ref{sec:companions}) is
$\mu(q)$.
\item[Verdicts] \verdict{ok}{reproduced}, \verdict{partly}{partly}, \verdict{bad}{not reproduced},
\verdict{na}{not checkable} (an input it needs is missing). Report tables and figures are numbered R1, R2, \dots;
the paper's are quoted as ``paper Table~1'', ``paper Fig.~7''.
\end{description}
"""


def _thresholds(data: dict) -> str:
    """The thresholds the verdicts rest on, their values and why; every claim shows its verdict at x0.5 and x2."""
    from kernelsym.report import claims_criteria, claims_critical, claims_shocktube
    from kernelsym.report.tables import _longtable
    from kernelsym.report.verdicts import THRESHOLDS

    values = {}
    for mod in (claims_criteria, claims_shocktube, claims_critical):
        for name in THRESHOLDS:
            if hasattr(mod, name):
                values.setdefault(name, getattr(mod, name))
    rows = [[r"\texttt{" + escape(name) + "}", f"${num(values[name])}$", prose(THRESHOLDS[name])]
            for name in THRESHOLDS if name in values]
    steps = ", ".join(f"{c['step']:g}" for c in data.get("grid_checks") or [])
    return _longtable(r"@{}l l L{12.2cm}@{}", ["Threshold", "Value", "Why this value"], rows,
                      r"The thresholds behind the verdicts. Each claim is decided again with each of its thresholds "
                      r"halved and doubled" + (rf", and each claim on criteria 1 and 3 on the coarser grids of step "
                                               rf"{steps}" if steps else "") +
                      r"; its \emph{Robustness} line shows the verdicts.", label="tab:thresholds")


def labels(data: dict) -> set[str]:
    r"""The ``\label``s this report's .tex defines (a claim's evidence is referenced only where it exists)."""
    out = {"tab:claims", "tab:table1", "tab:normalisation", "tab:moments", "tab:properties", "tab:criteria",
           "tab:thresholds", "sec:conventions", "sec:claims", "sec:table1", "sec:analysis", "sec:companions",
           "sec:criteria", "sec:stability", "sec:shocktube", "sec:failures", "sec:versions"}
    if any(e["criteria"] for e in data["kernels"]):
        out.add("tab:takeaway")
    if any(e.get("stability") for e in data["kernels"]):
        out.add("tab:stability")
    st = data.get("shocktube")
    if st:
        out |= {"tab:runs", "tab:evidence"}
        if st.get("scene_criteria"):
            out.add("tab:scene")
        if any(r.get("full", True) for r in st["runs"]):
            out.add("tab:errors")
        if any((r.get("regions") or {}).get("density") for r in st["runs"]):
            out.add("tab:regions")
        if st.get("placements"):
            out.add("tab:placements")
        out.add("sec:conclusion")
    out |= {f"fig:{name}" for name in (data.get("figures") or {}).get("files", {})}
    return out


def refs(items, have: set[str]) -> str:
    """``Table~\ref{..}``, ``Figure~\ref{..}``, ``Section~\ref{..}`` for the labels of ``items`` that exist."""
    words = {"tab": "Table", "fig": "Figure", "sec": "Section"}
    return ", ".join(rf"{words[x.split(':')[0]]}~\ref{{{x}}}" for x in items if x in have) or "--"


def _robustness(c: dict) -> str:
    rob = c.get("robustness") or {}
    parts = [f"grid step {g['step']:g}: {g['verdict']}" for g in rob.get("grid", [])]
    by = {}
    for t in rob.get("thresholds", []):
        by.setdefault(t["name"], []).append(f"x{t['factor']:g}: {t['verdict']}")
    parts += [r"\texttt{" + escape(name) + "} " + ", ".join(v) for name, v in by.items()]
    if not parts:  # exact values, the exact Riemann solution, the paper's own numbers or ranges decide it
        return "no grid step or threshold of this computation enters the verdict"
    same = all(g["verdict"] == c["verdict"] for g in rob.get("grid", [])) and \
        all(t["verdict"] == c["verdict"] for t in rob.get("thresholds", []))
    head = "the same verdict" if same else r"\textcolor{partly}{the verdict changes}"
    return f"{head} on the coarser grids and with each threshold halved and doubled: " + "; ".join(
        escape(p) if not p.startswith(r"\texttt") else p for p in parts)


def _claims_detail(data: dict) -> str:
    have = labels(data)
    out = []
    for i, c in enumerate(data["claims"], start=1):
        out.append(rf"\claim{{{i}}}{{{prose(c['claim'])}}}{{{VERDICT_COLOUR[c['verdict']]}}}{{{c['verdict']}}}"
                   rf"{{paper {escape(c['where'])}}}{{{escape(c['id'])}}}")
        out.append(rf"\claimpart{{Computed}}{{{prose(c['test'])}}}")
        out.append(rf"\claimpart{{Result}}{{{prose(c['result'])}}}")
        out.append(rf"\claimpart{{Decided by}}{{{refs(c.get('evidence') or [], have)}.}}")
        if c["note"]:
            out.append(rf"\claimpart{{Note}}{{{prose(c['note'])}}}")
        cause = c.get("explanation")
        if cause:
            out.append(rf"\claimpart{{Cause (paper)}}{{{prose(cause['claim'])} "
                       rf"\verdict{{{VERDICT_COLOUR[cause['verdict']]}}}{{{cause['verdict']}}}: "
                       rf"{prose(cause['result'])}.}}")
        rob = _robustness(c)
        if rob:
            out.append(rf"\claimpart{{Robustness}}{{{rob}.}}")
        conv = c.get("convention") or {}
        if conv.get("dependent"):
            text = (f"the verdict depends on the N convention: under the N of paper Eq. 10 (alpha times ours) it is "
                    f"'{conv['verdict_eq10']}'" + (f"; there: {conv['result_eq10']}" if conv.get("result_eq10")
                                                   else ""))
            out.append(rf"\claimpart{{Convention}}{{\textcolor{{partly}}{{{prose(text)}}}}}")
        elif conv.get("result_eq10"):
            same = prose("the same verdict under the N of paper Eq. 10: " + conv["result_eq10"])
            out.append(rf"\claimpart{{Convention}}{{{same}}}")
    return "\n".join(out) + "\n"


def _provenance(data: dict) -> str:
    """Title-page provenance: the paper by title, the kernelsym version, the commit, the exact command line."""
    p = data.get("provenance") or {}
    lines = [rf"\noindent Source paper: \emph{{{escape(data['paper'])}}}."]
    what = [rf"kernelsym {escape(p.get('version', '?'))}"]
    if p.get("commit"):
        what.append(rf"commit \texttt{{{escape(p['commit'])}}}")
    if p.get("date"):
        what.append(escape(p["date"]) + (" (the commit's date)" if p.get("date_source") == "commit" else ""))
    lines.append(r"\\ Made by " + ", ".join(what) + r" with")
    lines.append(r"\\ {\small\texttt{" + escape(p.get("command", "kernelsym report")) + "}}")
    lines.append(r"\\ The source paper's text, as supplied, names no authors or journal; it is cited by its title "
                 r"(reference~\cite{paper}).")
    return "\\begin{center}\\begin{minipage}{0.9\\linewidth}\\raggedright\n" + "\n".join(lines) + \
        "\n\\end{minipage}\\end{center}\n"


def _identities(data: dict) -> str:
    items = data.get("identities") or []
    if not items:
        return ""
    from kernelsym import catalogue

    numbers = {k.id: k.number for k in catalogue.TABLE1}

    def who(kid, name, source, other_name):
        if source == "paper" and kid in numbers:
            return rf"paper kernel {_kname(name)} (No.~{numbers[kid]})"
        if source == "user":  # a user kernel may be named like the kernel it equals: say which is which
            return rf"the user kernel ``{escape(name)}''"
        return rf"the catalogue's {_kname(name)}" if name == other_name else _kname(name)

    words = [rf"{who(i['kernel'], i['name'], i.get('kernel_source'), i['same_as_name'])} is exactly "
             rf"{who(i['same_as'], i['same_as_name'], i.get('same_as_source'), i['name'])} times "
             rf"${expr(i['factor'])}$" for i in items]
    return (r"\noindent\textbf{Identities.} After normalisation these kernels are the same function: "
            + "; ".join(words) + r" (the constant is absorbed by $\sigma_d$ in every dimension, so their criteria, "
            r"$l_1$, $l_2$ and shock tubes coincide).\par" + "\n")


def _captions() -> dict:
    from kernelsym.figures import DEFAULT_ALPHA

    a = f"{DEFAULT_ALPHA:g}"
    log = (r" Lower panel: the same on a logarithmic axis, {} (values below $10^{{-16}}$, rounding of an exact zero, "
           r"are drawn at the floor).")
    worst = (r" Not a cut at one $u/d$, which would hide errors (at $u/d = 1/4$ the $N$ of the B-spline and Q-spline "
             r"is exactly 0 for $0.875 < \alpha < 1.125$): for each $\alpha$, the value at the $u/d$ where it is "
             r"furthest from its target.")
    return {
        "fig2": rf"$M$ against the estimated point's position $u/d$ at $\alpha = h/d = {a}$ (paper Fig.~2)."
                + log.format(r"$|M - 1|$"),
        "fig3": rf"$N$ against $u/d$ at $\alpha = {a}$ (paper Fig.~3)." + log.format(r"$|N|$"),
        "fig4": r"$M$ against the smoothing length $\alpha = h/d$, worst over $u/d$ (paper Fig.~4)." + worst
                + log.format(r"$|M - 1|$"),
        "fig5": r"$N$ against $\alpha$, worst over $u/d$ (paper Fig.~5)." + worst + log.format(r"$|N|$"),
        "fig6": r"The deviations $l_1$ and $l_2$, paper Eqs.~(11)--(12), over $u/d \in [0, 0.5]$, "
                r"$\alpha \in [0.8, 1.5]$ (paper Fig.~6); hatching tells the bars apart in greyscale.",
        "fig7": r"Shock tube at $t = 0.15$: density, pressure, velocity and internal energy against the exact "
                r"solution (paper Fig.~7), each with the residual SPH $-$ exact below it. Quadric 2's particles "
                r"(when drawn) are small grey dots behind the others.",
        "scatter": r"The paper's main conclusion tested: every kernel's shock-tube density $L_1$ (Table~\ref{tab:runs}) "
                   r"against its $l_1$ (left) and $l_2$ (right) of criteria 1 and 3 (Table~\ref{tab:criteria}); "
                   r"an unstable run is an open triangle at the top. Markers as in Figures~\ref{fig:fig2}--"
                   r"\ref{fig:fig5}.",
    }


CAPTIONS = _captions()


def _left_out(data: dict) -> str:
    """The runs missing from Fig. 7 (unstable or failed before the end time), for its caption."""
    drawn = set(data["figures"].get("fig7_runs") or [])
    words = []
    for r in (data["shocktube"] or {}).get("runs", []):
        if r["kernel"] in drawn or not r.get("full", True):  # the main conclusion's extra runs are not Fig. 7's
            continue
        f = r["failure"] or {}
        words.append(escape(r["name"]) + (rf" (unstable at step {f['step']}, $t = {num(f['time'], 3)}$)"
                                          if r["status"] == "unstable" else " (failed)"))
    if not words:
        return ""
    return (r" Not drawn, as they stopped before the end time (Table~\ref{tab:runs}): " + ", ".join(words) + ".")


def _figure(name: str, path: str, names: dict, extra: str = "") -> str:
    caption = CAPTIONS.get(name, rf"{escape(name)}.") + extra
    if name.startswith("map-") and name[4:] in names:
        caption = (rf"$M - 1$ and $N$ of {escape(names[name[4:]])} over the $(u/d, \alpha)$ grid; the star marks the "
                   "worst point.")
    # drawn at the text width (kernelsym.plotstyle): included at scale 1, so the figures' 8-9 pt text stays so
    return (f"\\begin{{figure}}[htp]\n\\centering\n\\includegraphics[width=\\linewidth,height=0.85\\textheight,"
            f"keepaspectratio]{{{path}}}\n\\caption{{{caption}}}\\label{{fig:{escape(name)}}}\n\\end{{figure}}\n")


def _figures(data: dict, fig7: bool) -> str:
    fig = data["figures"]
    files = {k: v for k, v in fig["files"].items() if (k == "fig7") == fig7 and k != "scatter"}
    if files:
        names = {e["id"]: e["name"] for e in data["kernels"]}
        intro = "" if fig7 or "fig2" not in files else (
            r"\noindent Figures~\ref{fig:fig2}--\ref{fig:fig6} redraw paper Figs.~2--6." + "\n\n")
        return intro + "".join(_figure(k, v, names, _left_out(data) if k == "fig7" else "") for k, v in files.items())
    if not fig["requested"]:
        return r"\noindent\textit{Figures were not requested (\texttt{--no-figures}).}\par" + "\n"
    if fig7 and data["shocktube"] is None:
        return ""
    if fig7 and not any(r["status"] == "ok" for r in data["shocktube"]["runs"]):
        return r"\noindent\textit{Paper Fig.~7: no run reached the end time (Table~\ref{tab:runs}).}\par" + "\n"
    what = "paper Fig.~7" if fig7 else "paper Figs.~2--6"
    return (rf"\noindent\textit{{{what}: not produced (Section~\ref{{sec:failures}} says why).}}\par" + "\n")


def _conventions(data: dict) -> str:
    items = [rf"\item[{prose(c['topic'])}] {prose(c['text'])}" for c in data["conventions"]]
    return "\\begin{description}\n" + "\n".join(items) + "\n\\end{description}\n"


def _failures(data: dict) -> str:
    if not data["failures"]:
        return r"\noindent No section failed.\par" + "\n"
    items = [rf"\item \textbf{{{escape(f['kernel'])}}}, {escape(f['stage'])}: {escape(f['message'])}"
             for f in data["failures"]]
    return "\\begin{itemize}\n" + "\n".join(items) + "\n\\end{itemize}\n"


def _conclusion(data: dict) -> str:
    """The section testing the paper's main conclusion: every kernel through the shock tube against the criteria."""
    st = data.get("shocktube")
    if not st:
        return ""
    have = labels(data)
    fig = (data.get("figures") or {}).get("files", {}).get("scatter")
    n_full = sum(r.get("full", True) for r in st["runs"])
    text = [r"\ksbarrier", r"\section{The paper's main conclusion: the criteria against the dynamic test}"
            r"\label{sec:conclusion}",
            r"Paper Sect.~5 ends: the properties of the kernels evaluated by the three criteria ``are in accordance "
            r"with the application in dynamic field''. The paper ran four kernels; here "
            rf"{len(st['runs'])} run the same scene (Table~\ref{{tab:runs}}): {n_full} in full (at the scene's time "
            r"step, half and twice it) and the others at the scene's time step"
            + (r". Figure~\ref{fig:scatter} sets each run's density $L_1$ against its kernel's $l_1$ and $l_2$."
               if fig else ".")]
    for cid in ("criteria-dynamic", "criterion1-critical", "higher-order-stable"):
        c = _claim_by_id(data, cid)
        if c is None:
            continue
        n = data["claims"].index(c) + 1
        text.append(rf"\par\noindent\textbf{{Claim {n}}} ({prose(c['claim'])}): "
                    rf"\verdict{{{VERDICT_COLOUR[c['verdict']]}}}{{{c['verdict']}}}. {prose(c['result'])}."
                    + (rf" {prose(c['note'])}" if c["note"] else ""))
    out = "\n".join(text) + "\n"
    if fig:
        out += _figure("scatter", fig, {})
    del have
    return out


REFERENCES = (
    ("paper", r"\emph{On criteria for smoothed particle hydrodynamics kernels in stable field}. The source paper; "
              r"the text supplied to this project (its Table~1, Eqs.~1--15, Figs.~1--7) names no authors, journal "
              r"or year."),
    ("dehnen2012", r"W.~Dehnen and H.~Aly, Improving convergence in smoothed particle hydrodynamics simulations "
                   r"without pairing instability, \emph{Mon.\ Not.\ R.\ Astron.\ Soc.} \textbf{425} (2012) 1068--1082."),
    ("morris1996", r"J.~P. Morris, A study of the stability properties of smooth particle hydrodynamics, "
                   r"\emph{Publ.\ Astron.\ Soc.\ Aust.} \textbf{13} (1996) 97--102."),
    ("liu2003", r"G.~R. Liu and M.~B. Liu, \emph{Smoothed Particle Hydrodynamics: a Meshfree Particle Method}, "
                r"World Scientific, Singapore, 2003 (its 1D shock-tube code is the paper's set-up)."),
    ("monaghan1992", r"J.~J. Monaghan, Smoothed particle hydrodynamics, \emph{Annu.\ Rev.\ Astron.\ Astrophys.} "
                     r"\textbf{30} (1992) 543--574."),
    ("monaghan2005", r"J.~J. Monaghan, Smoothed particle hydrodynamics, \emph{Rep.\ Prog.\ Phys.} \textbf{68} (2005) "
                     r"1703--1759."),
    ("monaghan1985", r"J.~J. Monaghan and J.~C. Lattanzio, A refined particle method for astrophysical problems, "
                     r"\emph{Astron.\ Astrophys.} \textbf{149} (1985) 135--143."),
    ("wendland1995", r"H.~Wendland, Piecewise polynomial, positive definite and compactly supported radial functions "
                     r"of minimal degree, \emph{Adv.\ Comput.\ Math.} \textbf{4} (1995) 389--396."),
    ("price2012", r"D.~J. Price, Smoothed particle hydrodynamics and magnetohydrodynamics, \emph{J.\ Comput.\ Phys.} "
                  r"\textbf{231} (2012) 759--794."),
    ("fulk1996", r"D.~A. Fulk and D.~W. Quinn, An analysis of 1-D smoothed particle hydrodynamics kernels, "
                 r"\emph{J.\ Comput.\ Phys.} \textbf{126} (1996) 165--180."),
    ("hernquist1989", r"L.~Hernquist and N.~Katz, TREESPH: a unification of SPH with the hierarchical tree method, "
                      r"\emph{Astrophys.\ J.\ Suppl.\ Ser.} \textbf{70} (1989) 419--446."),
    ("schoenberg1946", r"I.~J. Schoenberg, Contributions to the problem of approximation of equidistant data by "
                       r"analytic functions, \emph{Q.\ Appl.\ Math.} \textbf{4} (1946) 45--99, 112--141."),
    ("toro2009", r"E.~F. Toro, \emph{Riemann Solvers and Numerical Methods for Fluid Dynamics}, 3rd ed., Springer, "
                 r"Berlin, 2009 (the exact Riemann solution)."),
)


def _references() -> str:
    items = "\n".join(rf"\bibitem{{{key}}} {text}" for key, text in REFERENCES)
    return "\\ksbarrier\n\\begin{thebibliography}{99}\n" + items + "\n\\end{thebibliography}\n"


def blocks(data: dict) -> dict[str, str]:
    """Every ``%%NAME%%`` block of the template, built from ``data``."""
    return {
        "TITLE": escape(data["title"]), "PAPER": escape(data["paper"]), "SUMMARY": _summary(data),
        "TAKEAWAY": _takeaway(data), "NOTATION": _notation(data), "THRESHOLDS": _thresholds(data),
        "CONCLUSION": _conclusion(data), "REFERENCES": _references(),
        "PROVENANCE": _provenance(data), "IDENTITIES": _identities(data),
        "CLAIMS_TABLE": T.claims_table(data, lambda c: refs(c.get("evidence") or [], labels(data))),
        "CLAIMS_DETAIL": _claims_detail(data), "TABLE1": T.table1(data),
        "NORMALISATION": T.normalisation(data), "MOMENTS": T.moments(data), "PROPERTIES": T.properties(data),
        "COMPANIONS": companions_latex(data),
        "CRITERIA": T.criteria(data),
        "CRITERIA_FIGURES": _figures(data, fig7=False), "STABILITY": stability_latex(data),
        "SHOCKTUBE": T.shocktube(data, _figures(data, fig7=True)),
        "SHOCKTUBE_FIGURE": designed_latex(data), "CONVENTIONS": _conventions(data),
        "FAILURES": _failures(data), "VERSIONS": T.versions(data), "DEHNEN_ALY": dehnen_aly_latex(data),
    }
