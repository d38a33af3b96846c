"""``sph stability``: the largest stable Courant number of each kernel (scan + bisection)."""

from __future__ import annotations

from kernelsym.cli.common import table
from sph.cli.sweep import add_study_arguments, finish_study, kernels_from

HELP = "largest stable Courant number per kernel on the paper's shock tube (scan 0.05-1.5, then bisection)"
DEFAULT = ("gaussian", "b-spline", "double-b-spline", "q-spline", "quadric-1", "quadric-2", "thrice", "quartic",
           "cosine", "inverse-x-2")  # Table 1


def add_arguments(parser) -> None:
    add_study_arguments(parser, "stability", "the ten Table 1 kernels")


def _fmt(value) -> str:
    return "-" if value is None else f"{value:.4g}"


def _again(r: dict) -> str:
    """Stable Courant numbers above the first unstable one (and unstable ones below the edge), else '-'."""
    above = [f"{c:.4g}" for c in r.get("stable_above_edge", [])]
    below = [f"unstable at {c:.4g} below" for c in r.get("unstable_below_edge", [])]
    return ", ".join(above + below) or "-"


def _human(data: dict) -> str:
    rows = []
    for r in data["kernels"]:
        failure = r["failure"]
        why = "" if failure is None else f"step {failure['step']}, particle {failure['particle']}: {failure['reason']}"
        lowest = _fmt(r["max_stable_courant"]) + ("" if r.get("one_stable_interval", True) else " *")
        rows.append([r["kernel"], lowest, _fmt(r["first_unstable_courant"]), why, _again(r),
                     "yes" if r["fourier"]["nonnegative"] else f"no ({r['fourier']['min']:.3g})",
                     f"{r['criterion2']['dw0']:.4g}"])
    head = ["kernel", "max stable C", "first unstable C", "failure there", "stable above edge", "FT >= 0", "w'(0+)"]
    lines = [table(rows, head),
             f"(C = c_max dt / h, c_max = {data['c_max']:.4f}; t = {data['t_end']:g}, N = {data['particles']}, "
             f"placement {data.get('placement', 'cell')}; "
             f"'-' = none on the grid {data['grid'][0]:g}-{data['grid'][-1]:g}; the scene's own dt, "
             f"C = {data['scene_courant']:.4f}, is run too)"]
    if any(not r.get("one_stable_interval", True) for r in data["kernels"]):
        lines.append("* stable above its first unstable C too, or unstable below its max stable C (column "
                     "'stable above edge'): the stable Courant numbers are not one interval, so 'max stable C' is "
                     "only the top of the lowest stable interval (the bisection assumes one)")
    return "\n".join(lines)


def run(args) -> int:
    from sph.studies.stability import stability

    data = stability(kernels_from(args, DEFAULT), placement=args.placement)
    from sph import charts

    return finish_study(args, data, "stability", charts.stability, _human)
