"""``sph sweep``: accuracy against cost over kernels x particle counts (x time steps)."""

from __future__ import annotations

import sys

from kernelsym.cli.common import (
    EXIT_OK,
    EXIT_UNSTABLE,
    add_json_argument,
    add_kernel_arguments,
    add_output_argument,
    emit_json,
    table,
)
from kernelsym.errors import KernelError

HELP = "accuracy against cost: the shock tube over kernels x particle counts (x dt), Pareto front, convergence order"


def comma_list(text: str, what: str, convert=str) -> list:
    """``a,b,c`` -> [convert(a), ...]; a KernelError naming ``what`` when an item is bad."""
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise KernelError(f"{what} needs at least one value, e.g. --{what} a,b")
    try:
        return [convert(t) for t in items]
    except ValueError:
        raise KernelError(f"--{what} takes comma-separated {convert.__name__} values, got {text!r}") from None


def kernels_from(args, default) -> list:
    """Catalogue kernels named (ids, ``--kernels a,b``, ``--all``; default ``default``) plus --expr / --file kernels."""
    from kernelsym.cli.common import selected_kernels

    return selected_kernels(args, default=tuple(default))


def add_placement_argument(parser) -> None:
    """``--placement {cell,edge,liu}`` of the shock-tube scene (:mod:`sph.scenes.shocktube`)."""
    from sph.scenes.shocktube import PLACEMENTS

    parser.add_argument("--placement", choices=PLACEMENTS, default="cell",
                        help="particle layout: cell centres (default); edge (the left column ends at x = 0); liu "
                             "(Liu & Liu's code, the paper's set-up: left at -0.6 + i d_L, i = 0..319, right at "
                             "i d_R, i = 1..80)")


def add_study_arguments(parser, name: str, default: str) -> None:
    """The options of a per-kernel study (``sph stability``, ``sph predict``): kernels, JSON, --out DIR."""
    from kernelsym.cli.common import add_json_argument, add_kernel_arguments, add_output_argument

    add_kernel_arguments(parser, many=True)
    add_json_argument(parser)
    add_output_argument(parser, "--out", kind="dir", contains=(f"{name}.json", f"{name}.png"),
                        help=f"write {name}.json and {name}.png there")
    if name == "stability":
        add_placement_argument(parser)


def finish_study(args, data: dict, name: str, draw, human) -> int:
    """Write ``data`` (DIR/name.json and its chart ``draw(data, path)``), the JSON, then the readable form."""
    from kernelsym.cli.common import EXIT_OK, dumps, emit_json, write_atomic
    from kernelsym.outfiles import whole_folder

    if args.out:
        with whole_folder(args.out) as out:
            write_atomic(out / f"{name}.json", dumps(data))
            draw(data, out / f"{name}.png")
    emit_json(data, args.json)
    if args.json != "-":
        print(human(data))
    return EXIT_OK


def add_arguments(parser) -> None:
    from sph.studies.sweep import PARTICLES

    add_kernel_arguments(parser, many=True)  # default: the KERNELS below
    parser.add_argument("--particles", metavar="N,N,...", default=",".join(map(str, PARTICLES)),
                        help="particle counts, multiples of 5 (default %(default)s)")
    parser.add_argument("--dt", metavar="DT,...", help="fixed time steps to sweep (default: the scene's 0.003 x 400/N)")
    add_placement_argument(parser)
    add_output_argument(parser, "--out", kind="dir",
                        contains=("sweep.json", "sweep.csv", "accuracy-cost.png", "convergence.png"),
                        help="write sweep.json, sweep.csv, accuracy-cost.png, convergence.png there")
    add_json_argument(parser)
    parser.add_argument("--workers", metavar="K", type=int, help="worker processes (default: all CPUs; 1 = in-process)")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="run on this Dask scheduler (tcp://host:port)")


def progress(total: int, quiet: bool):
    """The on_result callback: one stderr line per finished run."""
    done = [0]

    def show(r):
        done[0] += 1
        if quiet:
            return
        what = f"L1 {r['L1_density']:.4g}, {r['wall_s']:.3g} s" if r["status"] == "ok" else \
            (r["message"] or (r["failure"] and f"step {r['failure']['step']}: {r['failure']['reason']}"))
        dt = f" dt={r['dt']:g}" if r["dt"] is not None else ""
        print(f"[{done[0]}/{total}] {r['kernel']} N={r['particles']}{dt}: {r['status']} ({what})", file=sys.stderr)

    return show


def _human(data: dict) -> str:
    rows = [[r["kernel"], str(r["particles"]), "" if r["dt"] is None else f"{r['dt']:.3g}", r["status"],
             "" if r["L1_density"] is None else f"{r['L1_density']:.4g}",
             "" if r["wall_s"] is None else f"{r['wall_s']:.3g}"] for r in data["runs"]]
    lines = [table(rows, ["kernel", "N", "dt", "status", "L1 density", "wall s"]), "",
             "convergence order p (L1 ~ N^-p, least squares): "
             + (", ".join(f"{k} {v:.3f}" for k, v in data["convergence_order"].items())
                or "none (a fit needs ok runs at two particle counts at least)"),
             *_region_lines(data),
             "Pareto front (by time): " + ", ".join(f"{p['kernel']} N={p['particles']}" for p in data["pareto"]),
             f"({data['timing']})"]
    return "\n".join(lines)


def _region_lines(data: dict) -> list[str]:
    """Per series: the local orders between neighbouring N and the fitted order of each region's L1 share."""
    lines = []
    for s in data["convergence"]:
        if not s.get("region_orders"):
            continue
        local = ", ".join("-" if p is None else f"{p:.2f}" for p in s["local_order"])
        regions = ", ".join(f"{n} {'-' if p is None else f'{p:.2f}'}" for n, p in s["region_orders"].items())
        dt = "" if s["dt"] is None else f" dt={s['dt']:g}"
        lines.append(f"  {s['kernel']}{dt}: local orders [{local}]; order by region: {regions}")
    return lines


def write_outputs(data: dict, out: str) -> None:
    """sweep.json, sweep.csv and the two charts into ``out``."""
    from kernelsym.cli.common import dumps, write_atomic
    from kernelsym.outfiles import whole_folder
    from sph import charts
    from sph.studies.sweep import to_csv

    with whole_folder(out) as folder:  # a Ctrl-C while writing leaves no half-written folder
        write_atomic(folder / "sweep.json", dumps(data))
        write_atomic(folder / "sweep.csv", to_csv(data["runs"]))
        charts.accuracy_cost(data, folder / "accuracy-cost.png")
        charts.convergence(data, folder / "convergence.png")


def check_sizes(kernels, particles, dts) -> None:
    """Every planned run's size checked before any starts (:func:`sph.limits.check`), with its estimate."""
    from sph import limits
    from sph.scenes.shocktube import PARAMS, scaled

    cuts = {float(k.support) if k.compact else 3.0 for k in kernels}  # 3 h: the default cut-off of infinite kernels
    for n in particles:
        for dt in dts:
            params = scaled({"particles": n, "dt": dt})
            steps = max(1, round(PARAMS["t_end"] / params["dt"]))
            for cut in cuts:
                try:
                    limits.check(params, cut, steps=steps)
                except KernelError as exc:
                    raise KernelError(f"N = {n}{'' if dt is None else f', dt = {dt:g}'}: {exc}") from None


def run(args) -> int:
    import warnings

    from sph.scenes.shocktube import scaled
    from sph.studies.sweep import KERNELS, distinct, plan, sweep

    kernels = kernels_from(args, KERNELS)
    if args.workers is not None and args.workers < 1:
        raise KernelError(f"--workers must be at least 1, got {args.workers}")
    particles, repeated = distinct(comma_list(args.particles, "particles", int))
    for n in particles:
        scaled({"particles": n})
    dts, repeated_dt = distinct(comma_list(args.dt, "dt", float) if args.dt else [None])
    for dt in dts:
        scaled({"dt": dt})
    for what, values in (("--particles", repeated), ("--dt", repeated_dt)):
        if values:  # the same run twice is no second point of a fit: each value runs once (JSON: deduplicated)
            warnings.warn(f"{what} repeats {', '.join(f'{v:g}' for v in values)}: each value runs once "
                          f"(the JSON's {'deduplicated' if what == '--particles' else 'deduplicated_dt'})",
                          stacklevel=1)
    check_sizes(kernels, particles, dts)
    tasks = plan(kernels, particles, dts, args.placement)
    data = sweep(tasks, workers=args.workers, scheduler=args.scheduler, on_result=progress(len(tasks), args.quiet),
                 deduplicated=repeated, deduplicated_dt=repeated_dt)
    if args.out:
        write_outputs(data, args.out)
    emit_json(data, args.json)
    if args.json != "-":
        print(_human(data))
    return EXIT_OK if all(r["status"] == "ok" for r in data["runs"]) else EXIT_UNSTABLE


def target_choice(args) -> dict | None:
    """``sph shocktube --target-error E [--sweep FILE]``: choose kernel, N and dt, set them on ``args``.

    None without --target-error. The sweep is loaded from FILE (``sph sweep --json FILE``) or
    measured now with the default sweep (progress on stderr).
    """
    from pathlib import Path

    from sph.studies import target

    if args.target_error is None:
        if args.sweep:
            raise KernelError("--sweep FILE goes with --target-error E")
        return None
    from kernelsym.cli.common import catalogue_ids

    given = [name for name, value in (("a kernel id", catalogue_ids(args)), ("--expr", args.expr),
                                      ("--file", args.file),
                                      ("--paper", args.paper), ("--h", args.h), ("--dt", args.dt),
                                      ("--steps", args.steps)) if value]
    if given:
        raise KernelError(f"--target-error chooses the kernel, N and dt itself: leave out {', '.join(given)}")
    error = target.check_target(args.target_error)
    if args.sweep:
        try:
            text = Path(args.sweep).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            reason = getattr(exc, "strerror", None) or exc
            raise KernelError(f"cannot read the sweep {args.sweep!r}: {reason}") from None
        runs = target.loads(text, args.sweep)
    else:
        from sph.studies.sweep import KERNELS, PARTICLES

        runs = target.measure(on_result=progress(len(KERNELS) * len(PARTICLES), quiet=False))
    choice = target.choose(runs, error)
    args.kernels, args.kernel_ids, args.kernel_lists = [choice["kernel"]], [], []
    args.particles, args.dt = choice["particles"], choice["dt"]
    return choice
