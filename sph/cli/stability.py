"""``sph stability``: the largest stable Courant number of each kernel (scan + bisection)."""

from __future__ import annotations

from kernelsym.cli.common import EXIT_OK, add_json_argument, add_kernel_arguments, emit_json, table
from sph.cli.sweep import kernels_from

HELP = "largest stable Courant number per kernel on the paper's shock tube (scan 0.05-1.5, then bisection)"
DEFAULT = ("gaussian", "b-spline", "double-b-spline", "q-spline", "quadric-1", "quadric-2", "thrice", "quartic",
           "cosine", "inverse-x-2")  # Table 1


def add_arguments(parser) -> None:
    parser.add_argument("--kernels", metavar="A,B,C", help="catalogue ids (default: the ten Table 1 kernels)")
    add_kernel_arguments(parser, many=False)
    add_json_argument(parser)
    parser.add_argument("--out", metavar="DIR", help="write stability.json and stability.png there")


def _fmt(value) -> str:
    return "-" if value is None else f"{value:.4g}"


def _human(data: dict) -> str:
    rows = []
    for r in data["kernels"]:
        failure = r["failure"]
        why = "" if failure is None else f"step {failure['step']}, particle {failure['particle']}: {failure['reason']}"
        rows.append([r["kernel"], _fmt(r["max_stable_courant"]), _fmt(r["first_unstable_courant"]), why,
                     "yes" if r["fourier"]["nonnegative"] else f"no ({r['fourier']['min']:.3g})",
                     f"{r['criterion2']['dw0']:.4g}"])
    head = ["kernel", "max stable C", "first unstable C", "failure there", "FT >= 0", "w'(0+)"]
    return (table(rows, head) + f"\n(C = c_max dt / h, c_max = {data['c_max']:.4f}; t = {data['t_end']:g}, "
            f"N = {data['particles']}; '-' = none on the grid {data['grid'][0]:g}-{data['grid'][-1]:g})")


def run(args) -> int:
    from sph.stability import stability

    data = stability(kernels_from(args, DEFAULT))
    if args.out:
        from pathlib import Path

        from kernelsym.cli.common import dumps, write_atomic
        from sph import charts

        write_atomic(Path(args.out) / "stability.json", dumps(data))
        charts.stability(data, Path(args.out) / "stability.png")
    emit_json(data, args.json)
    if args.json != "-":
        print(_human(data))
    return EXIT_OK
