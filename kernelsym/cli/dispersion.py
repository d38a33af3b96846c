"""``kernelsym dispersion``: the scheme's stability on a lattice over the whole Brillouin zone (docs/stability.md)."""

from __future__ import annotations

import math
import time

from kernelsym.cli.common import add_json_argument, add_kernel_arguments, emit_json, progress, selected_kernels, table
from kernelsym.errors import KernelError

HELP = ("linear dispersion relation of the SPH scheme on a 1D/2D/3D lattice over the whole Brillouin zone: where the "
        "lattice pairs or shears (omega^2 < 0)")
DEFAULT_ALPHA = 1.3
MAX_ALPHAS = 2000
LINE_POINTS = 256
PROGRESS_AFTER = 2.0  # seconds of work before the per-kernel progress lines start


def add_arguments(parser) -> None:
    add_kernel_arguments(parser, many=True)
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--alpha", metavar="A", help=f"h/d (default {DEFAULT_ALPHA}); d = (volume per particle)^(1/D)")
    group.add_argument("--alpha-range", metavar="A:B:STEP", help="alpha from A to B (inclusive) in steps of STEP")
    group.add_argument("--neighbours", metavar="N",
                       help="the neighbour number N = V_D (R alpha)^D instead of alpha (per kernel: its R)")
    parser.add_argument("--dim", type=int, choices=(1, 2, 3), default=1, help="lattice dimension: 1, 2 or 3")
    parser.add_argument("--lattice", metavar="L",
                        help="line (1D); square (default) or hex (2D); sc (default), bcc or fcc (3D)")
    parser.add_argument("--gamma", metavar="G", default="1.4", help="adiabatic index, > 1 (default 1.4)")
    parser.add_argument("--direction", metavar="X,Y[,Z]",
                        help="also the relation along this line of k, out to the zone boundary (default the x axis)")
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


def parse_neighbours(text: str) -> float:
    """``--neighbours N``: a positive finite number."""
    value = _number(text, "--neighbours")
    if value <= 0:
        raise KernelError(f"--neighbours {text!r}: the neighbour number must be positive, e.g. --neighbours 57.9")
    return value


def parse_direction(text: str | None, dim: int):
    """``--direction X,Y[,Z]`` as a unit vector (scaled by its largest component first: no overflow), or None."""
    from kernelsym.numeric.lattices import unit_direction

    if text is None:
        return None
    if dim == 1:
        raise KernelError("--direction goes with --dim 2 or 3 (in 1D k is along the line)")
    parts = text.split(",")
    if len(parts) != dim:
        raise KernelError(f"--direction {text!r}: give {dim} numbers separated by a comma, e.g. "
                          f"--direction {','.join(['1'] * dim)}")
    return [float(x) for x in unit_direction([_number(p, "--direction") for p in parts], dim)]


def line(nk, alpha: float, lattice, direction, gamma: float) -> dict:
    """The relation along k = t e, t in (0, t_max], t_max where the line leaves the first zone (LINE_POINTS)."""
    import numpy as np

    from kernelsym.numeric.dispersion import modes

    e = np.zeros(lattice.dim)
    e[0] = 1.0
    if direction is not None:
        e = np.asarray(direction, float)
    t_max = lattice.zone_exit(e)
    t = t_max * np.arange(1, LINE_POINTS + 1) / LINE_POINTS
    m = modes(nk, alpha, lattice, t[:, None] * e[None, :], gamma)
    lon, i = m.longitudinal_ratio, int(np.argmin(m.longitudinal_ratio))
    tiny = modes(nk, alpha, lattice, [1e-6 * e], gamma).longitudinal_ratio[0]
    out = {"direction": [float(x) for x in e], "k_d": [float(x) for x in t], "k_d_max": float(t_max),
           "ratio": [float(x) for x in lon], "min_ratio": float(lon[i]), "k_d_at_min": float(t[i]),
           "long_wave_ratio": float(tiny)}
    if lattice.dim > 1:
        out["transverse"] = [float(x) for x in m.transverse_ratio]
        out["min_transverse"] = float(np.min(m.transverse_ratio))
    return out


def _vector(k) -> str:
    return "(" + ", ".join(f"{x / math.pi:.3f}" for x in k) + ") pi"


def _where(z: dict) -> str:
    if z["long_wave_at_min"]:
        norm = math.sqrt(sum(x * x for x in z["k_at_min"])) or 1.0
        return "k->0 along (" + ", ".join(f"{x / norm:.3f}" for x in z["k_at_min"]) + ")"
    return _vector(z["k_at_min"])


def _yes(flag: bool) -> str:
    return "YES" if flag else "no"


def render(results, dim: int, lattice: str, gamma: float, ranges=None, with_line: bool = False) -> str:
    """One row per kernel and alpha (or per kernel, with the unstable alpha ranges, for --alpha-range)."""
    head = (f"omega^2/(c^2 k^2) of the scheme over the whole Brillouin zone of the {lattice} lattice ({dim}D), "
            f"gamma = {gamma:g}; < 0 anywhere: unstable (pairs: the longitudinal branch, the particles clump; "
            "shears: a transverse branch)")
    if ranges is None:
        rows = []
        for r in results:
            g = r["fastest_growth"]
            rows.append([r["kernel"], f"{r['alpha']:g}", "-" if r["neighbours"] is None else f"{r['neighbours']:.4g}",
                         "yes" if r["stable"] else "NO", _yes(r["pairs"]), _yes(r["shear_unstable"]),
                         f"{r['min_ratio']:+.4e} {r['branch_at_min'][:4]}.", _where(r),
                         "-" if g is None else f"{g['sigma']:.4g} at {_vector(g['k'])}"])
        lines = [head, "", table(rows, ["kernel", "alpha", "N", "stable", "pairs", "shears", "min ratio (branch)",
                                        "at k d", "fastest growth sigma d/c"])]
        if with_line:
            lrows = [[r["kernel"], f"{r['alpha']:g}", f"{r['line']['long_wave_ratio']:+.4f}",
                      f"{r['line']['min_ratio']:+.4e}", f"{r['line']['k_d_at_min'] / math.pi:.4f}",
                      f"{r['line']['k_d_max'] / math.pi:.4f}"]
                     + ([f"{r['line']['min_transverse']:+.3e}"] if dim > 1 else []) for r in results]
            e = ", ".join(f"{x:.4g}" for x in results[0]["line"]["direction"]) if results else ""
            lines += ["", f"along k = |k| ({e}), out to the zone boundary:",
                      table(lrows, ["kernel", "alpha", "k->0", "min longitudinal", "|k| d/pi at min",
                                    "|k| d/pi at boundary"] + (["min transverse"] if dim > 1 else []))]
        return "\n".join(lines)
    rows = []
    for kernel_id, info in ranges.items():
        defined = [r for r in results if r["kernel"] == kernel_id and r.get("defined", True)]
        worst = min(defined, key=lambda r: r["min_ratio"]) if defined else None
        undefined = ", ".join(f"{a:g}" for a, _ in info["undefined"]) or "-"
        rows.append([kernel_id, _runs(info["unstable"]), _runs(info["unstable_refined"], 4),
                     _runs(info["pairs_refined"], 4), undefined,
                     "-" if worst is None else f"{worst['min_ratio']:+.3e} at alpha {worst['alpha']:g}"])
    return "\n".join([head, "", table(rows, ["kernel", "unstable alpha (grid)", "unstable (edges to 1e-4)",
                                              "pairs (edges to 1e-4)", "undefined alpha", "lowest min ratio"])])


def _runs(runs, digits: int | None = None) -> str:
    if not runs:
        return "none"
    fmt = (lambda x: f"{x:.{digits}f}") if digits else (lambda x: f"{x:g}")
    return ", ".join(f"[{fmt(lo)}, {fmt(hi)}]" for lo, hi in runs)


class _Ticker:
    """Progress lines at most every PROGRESS_AFTER seconds, the first after PROGRESS_AFTER seconds of work."""

    def __init__(self):
        self.start = self.last = time.monotonic()

    def __call__(self, text: str) -> None:
        now = time.monotonic()
        if now - self.last >= PROGRESS_AFTER:
            progress(f"dispersion: {text}, {now - self.start:.0f} s so far")
            self.last = now


def _scan(nk, alphas, dim, lattice, gamma, tick=lambda text: None):
    """Zone results over the alphas: (results, ranges) with undefined alphas reported, not raised."""
    from kernelsym.numeric.dispersion import UndefinedRelation, bisected_runs_together, unstable_intervals, zones

    results, good = [], []
    undefined = []
    for a, z in zip(alphas, zones(nk, alphas, dim, lattice, gamma, progress=lambda text: tick(f"{nk.kernel_id} "
                                                                                            f"{text}")),
                    strict=True):
        if isinstance(z, UndefinedRelation):
            undefined.append((a, z.reason))
            results.append({"kernel": nk.kernel_id, "alpha": a, "lattice": lattice.name, "defined": False,
                            "undefined": z.reason})
            continue
        good.append(z)
        results.append({**z.to_json(), "defined": True})

    def verdict(attribute):
        def bad(values):  # one zones() call per round of the bisection: every open edge's midpoint
            found = zones(nk, values, dim, lattice, gamma, decide="stable" if attribute == "unstable" else attribute,
                          progress=lambda text: tick(f"{nk.kernel_id} {attribute} edges: {text}"))
            return [True if isinstance(z, UndefinedRelation)  # no relation: never called stable
                    else not z.stable if attribute == "unstable" else getattr(z, attribute) for z in found]
        return bad

    ga = [z.alpha for z in good]
    info = {"unstable": unstable_intervals(ga, [1.0 if z.stable else -1.0 for z in good]),
            "unstable_refined": bisected_runs_together(verdict("unstable"), ga, [not z.stable for z in good]),
            "pairs": unstable_intervals(ga, [-1.0 if z.pairs else 1.0 for z in good]),
            "pairs_refined": (bisected_runs_together(verdict("pairs"), ga, [z.pairs for z in good])
                              if dim > 1 else None),
            "shear": unstable_intervals(ga, [-1.0 if z.shear_unstable else 1.0 for z in good]),
            "undefined": undefined}
    if dim == 1:  # one branch: pairing is instability, the same runs
        info["pairs_refined"] = info["unstable_refined"]
    return results, info


def run(args) -> int:
    from kernelsym.cli.criteria import _normalisable
    from kernelsym.numeric.codegen import numeric
    from kernelsym.numeric.lattices import alpha_for_neighbours, get

    lattice = get(args.lattice, args.dim)
    neighbours = None if args.neighbours is None else parse_neighbours(args.neighbours)
    alphas = parse_alphas(args.alpha, args.alpha_range) if neighbours is None else None
    gamma = _number(args.gamma, "--gamma")
    if gamma <= 1:
        raise KernelError(f"--gamma {args.gamma!r}: the adiabatic index must be > 1")
    direction = parse_direction(args.direction, args.dim)
    kernels, skipped = _normalisable(selected_kernels(args), args)
    if neighbours is not None:
        infinite = [k for k in kernels if not math.isfinite(float(k.support))]
        if infinite and not args.all:
            raise KernelError(f"--neighbours needs a finite support: {infinite[0].id} has none; give --alpha")
        skipped += [(k.id, "--neighbours needs a finite support") for k in infinite]
        kernels = [k for k in kernels if math.isfinite(float(k.support))]
    results, ranges = [], ({} if args.alpha_range is not None else None)
    tick = _Ticker()
    for i, kernel in enumerate(kernels):
        tick(f"{kernel.id} ({i + 1}/{len(kernels)} kernels)")
        nk = numeric(kernel, args.dim)
        mine = alphas if neighbours is None else [alpha_for_neighbours(nk.support, args.dim, neighbours)]
        if ranges is not None:
            found, ranges[kernel.id] = _scan(nk, mine, args.dim, lattice, gamma,
                                             lambda text, i=i: tick(f"{text}, kernel {i + 1}/{len(kernels)}"))
            results += found
            continue
        results += [_one(nk, a, args.dim, lattice, gamma, direction) for a in mine]
    if args.json != "-":
        print(render(results, args.dim, lattice.name, gamma, ranges, with_line=args.direction is not None))
        for kernel_id, reason in skipped:
            print(f"skipped {kernel_id}: {reason}")
    data = {"dim": args.dim, "lattice": lattice.name, "gamma": gamma, "alphas": alphas,
            "neighbours": neighbours, "results": results,
            "skipped": [{"kernel": kernel_id, "reason": reason} for kernel_id, reason in skipped]}
    if ranges is not None:
        data["unstable_alpha"] = {k: v["unstable"] for k, v in ranges.items()}
        data["unstable_alpha_refined"] = {k: v["unstable_refined"] for k, v in ranges.items()}
        data["pairs_alpha"] = {k: v["pairs"] for k, v in ranges.items()}
        data["pairs_alpha_refined"] = {k: v["pairs_refined"] for k, v in ranges.items()}
        data["shear_alpha"] = {k: v["shear"] for k, v in ranges.items()}
        data["undefined_alpha"] = {k: [{"alpha": a, "reason": why} for a, why in v["undefined"]]
                                   for k, v in ranges.items()}
    emit_json(data, args.json)
    return 0


def _one(nk, alpha, dim, lattice, gamma, direction) -> dict:
    """One (kernel, alpha): the zone's verdict (an undefined relation is the command's error) and the line."""
    from kernelsym.numeric.dispersion import zone

    out = zone(nk, alpha, dim, lattice, gamma).to_json()
    out["line"] = line(nk, alpha, lattice, direction, gamma)
    return out
