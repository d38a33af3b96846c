"""The report's note on designed kernels: how each kernel made by ``kernelsym design`` was made.

A kernel file written by ``kernelsym design`` carries a ``[design]`` table (family, parameters and how
each was fixed, constraints, objective, search), which :mod:`kernelsym.kernelfile` keeps as the kernel's
``provenance``. :func:`data` gathers it for the report's data (``report.json``: ``"designed"``), and
:func:`latex` renders one section listing it; with no designed kernel the section is empty, so the
report of the paper's ten is unchanged. The kernels themselves sit beside the paper's ten in every
table and figure like any user kernel.
"""

from __future__ import annotations

import re

from kernelsym.report.latex import escape, prose

__all__ = ["data", "latex"]


def data(kernels) -> list[dict]:
    """[{"id", "name", "design": [[key, text], ...]}] for the kernels with a design provenance."""
    return [{"id": k.id, "name": k.name, "design": [[key, text] for key, text in k.provenance]}
            for k in kernels if getattr(k, "provenance", ())]


def _code(text: str) -> str:
    """Monospaced, breakable after operators and commas (formulas and long search texts wrap)."""
    return re.sub(r"(,|\+|;|(?<!\*)\*(?!\*))", lambda m: m.group() + r"\allowbreak{}", escape(text))


def latex(report: dict) -> str:
    """The LaTeX section of the designed kernels ("" when there is none)."""
    designed = report.get("designed") or []
    if not designed:
        return ""
    lines = [r"\clearpage", r"\section{Designed kernels}\label{sec:designed}", "",
             "These kernels were made by \\texttt{kernelsym design} (the best member of a family under exact "
             "constraints, docs/design.md); they appear beside the paper's kernels in every table and figure. "
             "How each was designed, from the \\texttt{[design]} table of its kernel file:", ""]
    for entry in designed:
        lines += [r"\medskip\noindent\textbf{" + escape(entry["name"]) + r"} (\texttt{" + escape(entry["id"]) + "})",
                  r"\begin{description}\setlength{\itemsep}{0pt}"]
        for key, text in entry["design"]:
            body = _code(text) if key in ("family", "parameters") else prose(text)
            wrapped = r"\texttt{\small " + body + "}" if key in ("family", "parameters") else body
            lines.append(r"\item[" + escape(key) + "] " + wrapped)
        lines += [r"\end{description}", ""]
    return "\n".join(lines) + "\n"
