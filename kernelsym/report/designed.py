"""The report's note on designed kernels: how each kernel made by ``kernelsym design`` was made, and for a kernel
designed against simulations its Gresho-Chan and glass numbers.

A kernel file written by ``kernelsym design`` carries a ``[design]`` table (family, parameters and how
each was fixed, constraints, objective, search), which :mod:`kernelsym.kernelfile` keeps as the kernel's
``provenance``. :func:`data` gathers it for the report's data (``report.json``: ``"designed"``), and
:func:`latex` renders one section listing it; with no designed kernel the section is empty, so the
report of the paper's ten is unchanged. The kernels themselves sit beside the paper's ten in every
table and figure like any user kernel.

A kernel designed against a simulation objective (``kernelsym design --objective gresho|glass``) also has a
``simulations`` entry (the neighbour number, particles, t_end, seeds it was designed at). For it :func:`data`
runs both objectives again at those settings (:mod:`sph.studies.objectives`: the Gresho-Chan L1 of v_phi in
2D, the glass E0 in the design's D; an objective the design did not use runs with the same neighbour and
particle number, or its default particle number where that does not fit) over the design's spread seeds,
with Wendland C2 beside it at the same settings: the section's table (``"dynamics"`` in report.json).
kernelsym.report is the one kernelsym module that runs sph.
"""

from __future__ import annotations

import math
import re

from kernelsym.report.latex import escape, prose

__all__ = ["data", "latex"]

REFERENCE = "wendland-c2-2d"
"""The kernel run beside a designed one at the same settings (the production default the issue names)."""


def settings(text: str) -> dict:
    """{objective: {key: value}} and the seed counts from a ``simulations`` provenance entry."""
    out = {}
    for part in text.split(";"):
        name, _, rest = part.strip().partition(":")
        pairs = dict(re.findall(r"(\w+) = ([-+0-9.e]+)", rest if rest else name))
        if rest:
            out[name.strip()] = {k: float(v) for k, v in pairs.items()}
        else:
            out.setdefault("_seeds", {}).update({k: int(float(v)) for k, v in pairs.items()})
    return out


def _runs(kernel, text: str) -> dict:
    """Gresho L1 and glass E0 of the kernel and of :data:`REFERENCE` at the design's settings."""
    from sph.studies.objectives import OBJECTIVES, run_task

    given = settings(text)
    seeds = range(1, given.get("_seeds", {}).get("spread_seeds", 3) + 1)
    known = [s for n, s in given.items() if n != "_seeds"]
    neighbours = known[0]["neighbours"] if known else None
    dim = int(known[0].get("dim", 2)) if known else 2
    particles = int(known[0]["particles"]) if known and "particles" in known[0] else None
    out = {}
    for name, objective in OBJECTIVES.items():
        own = given.get(name, {})
        d = int(own.get("dim", dim if dim in objective.dims else objective.dims[0]))
        count = int(own["particles"]) if "particles" in own else particles
        if name == "gresho" and count is not None and math.isqrt(count) ** 2 != count:
            count = None  # gresho needs a square: its default
        s = objective.settings(d, own.get("neighbours", neighbours), count if d == dim else None, own.get("t_end"))
        row = {"settings": s, "described": objective.describe(s)}
        for label, what in (("kernel", kernel), ("reference", REFERENCE)):
            values = [run_task((name, what, None, seed, s))["value"] for seed in seeds]
            finite = [v for v in values if math.isfinite(v)]
            mean = sum(finite) / len(finite) if finite else None
            spread = (math.sqrt(sum((v - mean) ** 2 for v in finite) / (len(finite) - 1))
                      if len(finite) > 1 else None)
            row[label] = {"values": [v if math.isfinite(v) else None for v in values], "mean": mean,
                          "spread": spread}
        out[name] = row
    return out


def data(kernels) -> list[dict]:
    """[{"id", "name", "design": [[key, text], ...], "dynamics"?}] for the kernels with a design provenance."""
    out = []
    for k in kernels:
        prov = getattr(k, "provenance", ())
        if not prov:
            continue
        entry = {"id": k.id, "name": k.name, "design": [[key, text] for key, text in prov]}
        simulated = dict(prov).get("simulations")
        if simulated:
            entry["dynamics"] = _runs(k, simulated)
        out.append(entry)
    return out


def _code(text: str) -> str:
    """Monospaced, breakable after operators and commas (formulas and long search texts wrap)."""
    return re.sub(r"(,|\+|;|(?<!\*)\*(?!\*))", lambda m: m.group() + r"\allowbreak{}", escape(text))


def _number(cell: dict) -> str:
    if cell["mean"] is None:
        return "unstable"
    spread = "" if cell["spread"] is None else f" $\\pm$ {cell['spread']:.2e}"
    return f"{cell['mean']:.3e}{spread}"


def _dynamics_table(dyn: dict) -> list[str]:
    lines = [r"\begin{tabular}{lll}", r"\hline",
             r"objective & this kernel & Wendland C2 \\", r"\hline"]
    for name, row in dyn.items():
        label = "Gresho $L_1(v_\\phi)$" if name == "gresho" else "glass $E_0$"
        lines.append(f"{label} & {_number(row['kernel'])} & {_number(row['reference'])} \\\\")
    lines += [r"\hline", r"\end{tabular}", ""]
    lines += [r"\noindent{\small " + "; ".join(prose(row["described"]) for row in dyn.values())
              + r"; mean $\pm$ standard deviation over the seeds.}", ""]
    return lines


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
        if entry.get("dynamics"):
            lines += ["Run again for this report at the settings it was designed at:", "", r"\smallskip",
                      *_dynamics_table(entry["dynamics"])]
    return "\n".join(lines) + "\n"
