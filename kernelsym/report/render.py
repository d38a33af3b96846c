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
from kernelsym.report.designed import latex as designed_latex
from kernelsym.report.latex import VERDICT_COLOUR, escape, expr, num, prose
from kernelsym.report.stability import latex as stability_latex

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

def _summary(data: dict) -> str:
    ks = data["kernels"]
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


def _claims_detail(data: dict) -> str:
    out = []
    for i, c in enumerate(data["claims"], start=1):
        out.append(rf"\claim{{{i}}}{{{prose(c['claim'])}}}{{{VERDICT_COLOUR[c['verdict']]}}}{{{c['verdict']}}}"
                   rf"{{the paper's {escape(c['where'])}}}{{{escape(c['id'])}}}")
        out.append(rf"\claimpart{{Computed}}{{{prose(c['test'])}}}")
        out.append(rf"\claimpart{{Result}}{{{prose(c['result'])}}}")
        if c["note"]:
            out.append(rf"\claimpart{{Note}}{{{prose(c['note'])}}}")
        conv = c.get("convention") or {}
        if conv.get("dependent"):
            text = (f"the verdict depends on the N convention: under the paper's Eq. 10 N (alpha times ours) it is "
                    f"'{conv['verdict_eq10']}'" + (f"; there: {conv['result_eq10']}" if conv.get("result_eq10")
                                                   else ""))
            out.append(rf"\claimpart{{Convention}}{{\textcolor{{partly}}{{{prose(text)}}}}}")
        elif conv.get("result_eq10"):
            same = prose("the same verdict under the paper's Eq. 10 N: " + conv["result_eq10"])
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
        what.append(escape(p["date"]))
    lines.append(r"\\ Made by " + ", ".join(what) + r" with")
    lines.append(r"\\ {\small\texttt{" + escape(p.get("command", "kernelsym report")) + "}}")
    return "\\begin{center}\\begin{minipage}{0.9\\linewidth}\\raggedright\n" + "\n".join(lines) + \
        "\n\\end{minipage}\\end{center}\n"


def _identities(data: dict) -> str:
    items = data.get("identities") or []
    if not items:
        return ""
    from kernelsym import catalogue

    numbers = {k.id: k.number for k in catalogue.TABLE1}

    def who(kid, name):
        return (rf"the paper's {escape(name)} (No.~{numbers[kid]})" if kid in numbers else escape(name))

    words = [rf"{who(i['kernel'], i['name'])} is exactly {who(i['same_as'], i['same_as_name'])} times "
             rf"${expr(i['factor'])}$" for i in items]
    return (r"\noindent\textbf{Identities.} After normalisation these kernels are the same function: "
            + "; ".join(words) + r" (the constant is absorbed by $\sigma_d$ in every dimension, so their criteria, "
            r"$l_1$, $l_2$ and shock tubes coincide).\par" + "\n")


def _captions() -> dict:
    from kernelsym.figures import DEFAULT_ALPHA, DEFAULT_U

    a, (u4, u5) = f"{DEFAULT_ALPHA:g}", (f"{x:g}" for x in DEFAULT_U)
    log = (r" Lower panel: the same on a logarithmic axis, {} (values below $10^{{-16}}$, rounding of an exact zero, "
           r"are drawn at the floor).")
    return {
        "fig2": rf"$M$ against the estimated point's position $u/d$ at $\alpha = h/d = {a}$ (the paper's Fig.~2)."
                + log.format(r"$|M - 1|$"),
        "fig3": rf"$N$ against $u/d$ at $\alpha = {a}$ (the paper's Fig.~3)." + log.format(r"$|N|$"),
        "fig4": rf"$M$ against the smoothing length $\alpha = h/d$ at $u/d = {u4}$ (the paper's Fig.~4)."
                + log.format(r"$|M - 1|$"),
        "fig5": rf"$N$ against $\alpha$ at $u/d = {u5}$ (the paper's Fig.~5)." + log.format(r"$|N|$"),
        "fig6": r"The deviations $l_1$ and $l_2$, Eqs.~(11)--(12), over $u/d \in [0, 0.5]$, $\alpha \in [0.8, 1.5]$ "
                r"(the paper's Fig.~6).",
        "fig7": r"Shock tube at $t = 0.15$: density, pressure, velocity and internal energy against the exact "
                r"solution (the paper's Fig.~7), each with the residual SPH $-$ exact below it. Quadric 2's particles "
                r"(when drawn) are small grey dots behind the others.",
    }


CAPTIONS = _captions()


def _left_out(data: dict) -> str:
    """The runs missing from Fig. 7 (unstable or failed before the end time), for its caption."""
    drawn = set(data["figures"].get("fig7_runs") or [])
    words = []
    for r in (data["shocktube"] or {}).get("runs", []):
        if r["kernel"] in drawn:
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
    height = "0.8" if name == "fig7" else "0.4"  # Fig. 7 (eight panels) has a page of its own; two others per page
    return (f"\\begin{{figure}}[htbp]\n\\centering\n\\includegraphics[width=\\linewidth,height={height}\\textheight,"
            f"keepaspectratio]{{{path}}}\n\\caption{{{caption}}}\\label{{fig:{escape(name)}}}\n\\end{{figure}}\n")


def _figures(data: dict, fig7: bool) -> str:
    fig = data["figures"]
    files = {k: v for k, v in fig["files"].items() if (k == "fig7") == fig7}
    if files:
        names = {e["id"]: e["name"] for e in data["kernels"]}
        return "".join(_figure(k, v, names, _left_out(data) if k == "fig7" else "") for k, v in files.items())
    if not fig["requested"]:
        return r"\noindent\textit{Figures were not requested (\texttt{--no-figures}).}\par" + "\n"
    if fig7 and data["shocktube"] is None:
        return ""
    if fig7 and not any(r["status"] == "ok" for r in data["shocktube"]["runs"]):
        return r"\noindent\textit{The paper's Fig.~7: no run reached the end time (Table~\ref{tab:runs}).}\par" + "\n"
    what = "the paper's Fig.~7" if fig7 else "the paper's Figs.~2--6"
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


def blocks(data: dict) -> dict[str, str]:
    """Every ``%%NAME%%`` block of the template, built from ``data``."""
    return {
        "TITLE": escape(data["title"]), "PAPER": escape(data["paper"]), "SUMMARY": _summary(data),
        "PROVENANCE": _provenance(data), "IDENTITIES": _identities(data),
        "CLAIMS_TABLE": T.claims_table(data), "CLAIMS_DETAIL": _claims_detail(data), "TABLE1": T.table1(data),
        "NORMALISATION": T.normalisation(data), "MOMENTS": T.moments(data), "PROPERTIES": T.properties(data),
        "COMPANIONS": companions_latex(data),
        "CRITERIA": T.criteria(data),
        "CRITERIA_FIGURES": _figures(data, fig7=False), "STABILITY": stability_latex(data),
        "SHOCKTUBE": T.shocktube(data),
        "SHOCKTUBE_FIGURE": _figures(data, fig7=True) + designed_latex(data), "CONVENTIONS": _conventions(data),
        "FAILURES": _failures(data), "VERSIONS": T.versions(data),
    }
