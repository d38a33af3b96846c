"""``kernelsym dispersion``: omega^2 / (c^2 k^2) of the solver's scheme on a lattice (pairing stability)."""

from __future__ import annotations

import math

from kernelsym.cli.common import add_json_argument, add_kernel_arguments, emit_json, selected_kernels, table
from kernelsym.errors import KernelError

HELP = "linear dispersion relation of the SPH scheme on a 1D/2D/3D lattice: where the lattice pairs (omega^2 < 0)"
DEFAULT_ALPHA = 1.3
MAX_ALPHAS = 2000


def add_arguments(parser) -> None:
    add_kernel_arguments(parser, many=True)
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--alpha", metavar="A", help=f"h/d (default {DEFAULT_ALPHA})")
    group.add_argument("--alpha-range", metavar="A:B:STEP", help="alpha from A to B (inclusive) in steps of STEP")
    parser.add_argument("--dim", type=int, choices=(1, 2, 3), default=1,
                        help="lattice dimension: 1, 2 (square) or 3 (simple cubic)")
    parser.add_argument("--gamma", metavar="G", default="1.4", help="adiabatic index, > 1 (default 1.4)")
    parser.add_argument("--direction", metavar="X,Y[,Z]",
                        help="direction of k on the 2D/3D lattice (default the x axis)")
    add_json_argument(parser)


def _number(text: str, option: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise KernelError(f"{option} {text!r}: give a finite number")
    return value


def parse_alphas(alpha: str | None, alpha_range: str | None) -> list[float]:
    """The alpha values of ``--alpha A`` or ``--alpha-range A:B:STEP`` (grid points rounded to 12 digits)."""
    if alpha_range is None:
        values = [_number(alpha, "--alpha") if alpha is not None else DEFAULT_ALPHA]
    else:
        parts = alpha_range.split(":")
        if len(parts) != 3:
            raise KernelError(f"--alpha-range {alpha_range!r}: give A:B:STEP, e.g. --alpha-range 0.8:3:0.05")
        a, b, step = (_number(p, "--alpha-range") for p in parts)
        if step <= 0 or b < a:
            raise KernelError(f"--alpha-range {alpha_range!r}: needs A <= B and STEP > 0, e.g. 0.8:3:0.05")
        count = math.floor((b - a) / step + 1e-9) + 1
        if count > MAX_ALPHAS:
            raise KernelError(f"--alpha-range {alpha_range!r} has {count} points: at most {MAX_ALPHAS}; "
                              "use a larger STEP")
        values = [round(a + i * step, 12) for i in range(count)]
    if values[0] <= 0:
        raise KernelError(f"alpha = h/d must be positive, got {values[0]:g}")
    return values


def _direction(text: str | None, dim: int):
    if text is None:
        return None
    if dim == 1:
        raise KernelError("--direction goes with --dim 2 or 3 (in 1D k is along the line)")
    parts = text.split(",")
    if len(parts) != dim:
        raise KernelError(f"--direction {text!r}: give {dim} numbers separated by a comma, e.g. "
                          f"--direction {','.join(['1'] * dim)}")
    return [_number(p, "--direction") for p in parts]


def render(results, intervals, dim: int, gamma: float, refined=None) -> str:
    """One row per kernel and alpha (or per kernel, with the unstable ranges, for an alpha range)."""
    head = (f"omega^2/(c^2 k^2) of the scheme on a {dim}D lattice, gamma = {gamma:g}, k d in (0, pi]; "
            "< 0: the lattice is unstable (pairing)")
    if intervals is None or refined is None:
        rows = [[r.kernel, f"{r.alpha:g}", f"{r.long_wave:+.4f}", f"{r.min_ratio:+.4e}",
                 f"{r.k_d_at_min / math.pi:.4f}", "yes" if r.stable else "NO"]
                + ([f"{r.min_transverse:+.3e}"] if dim > 1 else [])
                for r in results]
        header = ["kernel", "alpha", "k->0", "min ratio", "k d/pi at min", "stable"]
        return "\n".join([head, "", table(rows, header + (["min transverse"] if dim > 1 else []))])
    rows = []
    for kernel_id, runs in intervals.items():
        mine = [r for r in results if r.kernel == kernel_id]
        worst = min(mine, key=lambda r: r.min_ratio)
        text = ", ".join(f"[{lo:g}, {hi:g}]" for lo, hi in runs) or "none"
        sharp = ", ".join(f"[{lo:.4f}, {hi:.4f}]" for lo, hi in refined[kernel_id]) or "none"
        rows.append([kernel_id, text, sharp, f"{worst.min_ratio:+.3e} at alpha {worst.alpha:g}"])
    return "\n".join([head, "", table(rows, ["kernel", "unstable alpha (grid points)", "edges bisected to 1e-4",
                                              "lowest min ratio"])])


def run(args) -> int:
    from kernelsym.cli.criteria import _normalisable
    from kernelsym.numeric.codegen import numeric
    from kernelsym.numeric.dispersion import dispersion, refined_intervals, unstable_intervals

    alphas = parse_alphas(args.alpha, args.alpha_range)
    gamma = _number(args.gamma, "--gamma")
    if gamma <= 1:
        raise KernelError(f"--gamma {args.gamma!r}: the adiabatic index must be > 1")
    direction = _direction(args.direction, args.dim)
    kernels, skipped = _normalisable(selected_kernels(args), args)
    results, intervals, refined = [], ({} if args.alpha_range is not None else None), {}
    for kernel in kernels:
        nk = numeric(kernel, args.dim)
        mine = [dispersion(nk, a, args.dim, gamma, direction) for a in alphas]
        results += mine
        if intervals is not None:
            intervals[kernel.id] = unstable_intervals(alphas, [1.0 if r.stable else -1.0 for r in mine])
            refined[kernel.id] = refined_intervals(nk, alphas, [r.stable for r in mine], args.dim, gamma, direction)
    if args.json != "-":
        print(render(results, intervals, args.dim, gamma, refined))
        for kernel_id, reason in skipped:
            print(f"skipped {kernel_id}: {reason}")
    data = {"dim": args.dim, "gamma": gamma, "alphas": alphas, "results": [r.to_json() for r in results],
            "skipped": [{"kernel": kernel_id, "reason": reason} for kernel_id, reason in skipped]}
    if intervals is not None:
        data["unstable_alpha"] = intervals
        data["unstable_alpha_refined"] = refined
    emit_json(data, args.json)
    return 0
