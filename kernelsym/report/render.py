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
from kernelsym.report.latex import VERDICT_COLOUR, escape, num, prose
from kernelsym.report.designed import latex as designed_latex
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
                   rf"{{{escape(c['where'])}}}{{{escape(c['id'])}}}")
        out.append(rf"\claimpart{{Computed}}{{{prose(c['test'])}}}")
        out.append(rf"\claimpart{{Result}}{{{prose(c['result'])}}}")
        if c["note"]:
            out.append(rf"\claimpart{{Note}}{{{prose(c['note'])}}}")
    return "\n".join(out) + "\n"


CAPTIONS = {
    "fig2": r"Influence of the estimated particle position on $M$ (paper's Fig.~2).",
    "fig3": r"Influence of the estimated particle position on $N$ (paper's Fig.~3).",
    "fig4": r"Influence of the smoothing length on $M$ (paper's Fig.~4).",
    "fig5": r"Influence of the smoothing length on $N$ (paper's Fig.~5).",
    "fig6": r"The deviations $l_1$ and $l_2$, Eqs.~(11)--(12) (paper's Fig.~6).",
    "fig7": r"Shock tube at $t = 0.15$: density, pressure, velocity and internal energy against the exact "
            r"solution (paper's Fig.~7).",
}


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
    height = "0.6" if name == "fig7" else "0.42"  # Fig. 7 (four panels) has a page of its own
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
        return r"\noindent\textit{Fig.~7: no run reached the end time (Table~\ref{tab:runs}).}\par" + "\n"
    what = "Fig.~7" if fig7 else "Figs.~2--6"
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
        "CLAIMS_TABLE": T.claims_table(data), "CLAIMS_DETAIL": _claims_detail(data), "TABLE1": T.table1(data),
        "NORMALISATION": T.normalisation(data), "MOMENTS": T.moments(data), "PROPERTIES": T.properties(data),
        "COMPANIONS": companions_latex(data),
        "CRITERIA": T.criteria(data),
        "CRITERIA_FIGURES": _figures(data, fig7=False), "STABILITY": stability_latex(data),
        "SHOCKTUBE": T.shocktube(data),
        "SHOCKTUBE_FIGURE": _figures(data, fig7=True) + designed_latex(data), "CONVENTIONS": _conventions(data),
        "FAILURES": _failures(data), "VERSIONS": T.versions(data),
    }
