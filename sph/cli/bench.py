"""``sph bench``: speed of the solver (numba vs reference, scaling with N, 1 vs 2 threads)."""

from __future__ import annotations

from kernelsym.cli.common import (
    EXIT_OK,
    UsageError,
    add_json_argument,
    add_kernel_arguments,
    emit_json,
    progress,
    selected_kernels,
    table,
)

HELP = ("measure the solver's speed: speed-up over the reference, ns per pair up to N = 4e6, 1 and 2 threads, "
        "against a hand-written fixed-window loop, compile stages, machine load; --dim 2|3: the periodic box")


def add_arguments(parser) -> None:
    """Size cap, steps, repeats, JSON."""
    parser.add_argument("--dim", type=int, choices=(1, 2, 3), default=1,
                        help="1: the shock tube (default); 2 or 3: the periodic box solver (N = 1e4 .. 1e6 on 1 and 2 "
                             "threads, cost against N and against the neighbour number, the hand-written yardstick)")
    parser.add_argument("--max-particles", type=int, metavar="N", help="leave out the sizes above N")
    parser.add_argument("--steps", type=int, default=5, metavar="S", help="steps of the scaled runs (default 5)")
    parser.add_argument("--repeats", type=int, default=3, metavar="R", help="runs per figure, median (default 3)")
    add_kernel_arguments(parser, many=False)  # one kernel (default b-spline): an id, --expr or --file
    parser.add_argument("--yardstick-particles", type=int, default=400_000, metavar="N",
                        help="N of the 1/2-thread runs and of the fixed-window yardstick (default 400000; "
                             "capped by --max-particles)")
    parser.add_argument("--no-yardstick", action="store_true", help="leave out the 1/2-thread runs and the yardstick")
    parser.add_argument("--no-compile", action="store_true",
                        help="leave out the compile stages and the whole-command timings with and without the compile "
                             "helper (fresh processes with empty caches, about a minute)")
    add_json_argument(parser)


def text(data: dict) -> str:
    """The measurements as a readable report."""
    p = data["paper"]
    lines = [f"paper scene (N = 400, 50 steps): numba {p['numba_run_s'] * 1e3:.2f} ms, reference "
             f"{p['reference_run_s'] * 1e3:.1f} ms: speed-up {data['speedup_vs_reference']:.0f}x "
             f"(compile {data['compile_s']:.2f} s, excluded)"]
    rows = [[str(r["particles"]), str(r["steps"]), f"{r['run_s']:.4f}", f"{r['cpu_s']:.4f}", f"{r['ns_per_pair']:.2f}",
             f"{r['ns_per_particle_step']:.1f}", str(r["threads"])] for r in data["runs"]]
    lines.append(table(rows, ["particles", "steps", "run_s", "cpu_s", "ns/pair", "ns/particle-step", "threads"]))
    par = data["parallel"]
    if par:
        lines.append(f"parallel, N = {par['particles']}: 1 thread {par['run_s_1_thread']:.3f} s, 2 threads "
                     f"{par['run_s_2_threads']:.3f} s: speed-up {par['speedup']:.2f}")
    for t, r in (data.get("threads") or {}).items():
        lines.append(f"N = {r['particles']}, {t} thread(s): {r['ns_per_pair']:.2f} ns/pair, "
                     f"{r['us_per_particle_step']:.4f} us/particle-step (cpu_s/run_s {r['cpu_over_run']:.2f})")
    yard = data.get("yardstick")
    if yard:
        for key in ("1_thread", "2_threads"):
            y = yard.get(key)
            if y:
                worst = max(y["max_relative_difference"].values())
                lines.append(f"pair loops vs fixed-window yardstick, N = {yard['particles']}, {y['threads']} "
                             "thread(s): "
                             f"{y['solver_ns_per_pair']:.2f} vs {y['yardstick_ns_per_pair']:.2f} ns/pair, ratio "
                             f"{y['ratio']:.3f} (CPU-time ratio {y['cpu_ratio'] or float('nan'):.3f}; rho, a, de "
                             f"agree to {worst:.1e})")
    comp = data.get("compile")
    if comp:
        for label, key in (("empty caches", "cold"), (f"new kernel ({comp['new_kernel']})", "new_kernel_run"),
                           ("warm", "warm")):
            st = comp[key]
            parts = ", ".join(f"{name} {st[name]['wall_s']:.2f}/{st[name]['cpu_s']:.2f}" for name in comp["stages"])
            lines.append(f"compile, {label}: {st['process_wall_s']:.2f} s wall, {st['process_cpu_s']:.2f} s CPU for "
                         f"the process (stages wall/CPU s: {parts})")
        cmd = comp.get("commands")
        for label, key in (("empty caches", "cold"), (f"new kernel ({comp['new_kernel']})", "new_kernel"),
                           ("warm", "warm")):
            if cmd:
                a, b = cmd[key]["helper"], cmd[key]["no_helper"]
                lines.append(f"sph shocktube, {label}: {a['median_wall_s']:.2f} s wall ({a['median_cpu_s']:.2f} s CPU) "
                             f"with the compile helper, {b['median_wall_s']:.2f} s ({b['median_cpu_s']:.2f} s CPU) "
                             f"without; ratio {cmd[key]['ratio']:.3f} (medians of {cmd['repeats']})")
    load = data.get("load")
    if load:
        lines.append(f"load averages {load['before']} before, {load['after']} after, on {load['cpu_count']} cores")
    lines.append(f"medians of {data['repeats']} runs; the machine may be shared (compare cpu_s with run_s)")
    return "\n".join(lines)


def run(args) -> int:
    """Measure and print (or write JSON)."""
    from sph.studies.bench import measure

    for name in ("max_particles", "steps", "repeats", "yardstick_particles"):
        value = getattr(args, name)
        if value is not None and value < 1:
            raise UsageError(f"--{name.replace('_', '-')} must be >= 1, got {value}")
    kernel = selected_kernels(args, default=("b-spline",), one=True)[0]
    if args.dim > 1:
        return _run_box(args, kernel)
    from sph.studies.bench import SIZES

    progress(f"sph bench: timing {kernel.id} (numba vs reference, then N up to "
             f"{_cap(args.max_particles, SIZES)}); this takes a minute or more")
    data = measure(kernel, steps=args.steps, max_particles=args.max_particles, repeats=args.repeats,
                   yardstick_particles=None if args.no_yardstick else args.yardstick_particles,
                   compile_stages=not args.no_compile)
    return _emit(args, data, SIZES, text)


def _emit(args, data: dict, sizes, render) -> int:
    """Add the cap's keys, write the JSON, print the text."""
    data["max_particles"] = args.max_particles
    data["max_particles_capped"] = args.max_particles is not None and args.max_particles > max(sizes)
    emit_json(data, args.json)
    if args.json != "-":
        print(render(data))
    return EXIT_OK


def _cap(max_particles, sizes) -> str:
    """The largest size run, and a note when ``--max-particles`` asks for more than the bench has."""
    largest = max(sizes)
    if max_particles is None:
        return f"{largest}"
    if max_particles > largest:
        return (f"{largest} (--max-particles {max_particles} is above the largest size the bench runs, {largest}: "
                "capped)")
    return f"{max(n for n in sizes if n <= max_particles) if min(sizes) <= max_particles else 'none'}"


def box_text(data: dict) -> str:
    """The box measurements as a readable report."""
    rows = [[str(r["particles"]), str(r["threads"]), f"{r['alpha']:g}", f"{r['neighbours']:.1f}", f"{r['run_s']:.3f}",
             f"{r['ns_per_pair']:.1f}", f"{r['us_per_particle_step']:.3f}", f"{r['cpu_us_per_particle_step']:.3f}",
             f"{r['builds']:g}", f"{r['search_share']:.3f}", f"{r['search_share_rebuilt']:.3f}",
             f"{r['distance_tests_per_pair']:.2f}"] for r in data["runs"] + data["neighbours"]]
    lines = [f"{data['dim']}D periodic box, {data['kernel']}, {data['steps']} steps per run "
             f"({data['memory_per_particle_bytes']} bytes per particle); neighbour lists with a skin of "
             f"{data['skin']:g} c h, built again once a particle has moved {data['keep']:g} skins",
             table(rows, ["particles", "threads", "alpha", "neighbours", "run_s", "ns/pair", "us/particle-step",
                          "CPU us/particle-step", "builds", "search share", "search share (build step)",
                          "tests/pair (build)"])]
    sc = data.get("scaling_n")
    if sc:
        lines.append(f"cost per particle-step at N = {sc['to']} over N = {sc['from']}: "
                     f"{sc['us_per_particle_step_ratio']:.3f} (1 = linear in N)")
    for y in (data.get("yardstick") or {}).values():
        worst = max(y["max_relative_difference"].values())
        lines.append(f"box loops vs hand-written cell-list yardstick, N = {y['particles']}, {y['threads']} thread(s): "
                     f"{y['solver_ns_per_pair']:.1f} vs {y['yardstick_ns_per_pair']:.1f} ns/pair, "
                     f"ratio {y['ratio']:.3f}"
                     f" (CPU-time ratio {y['cpu_ratio'] or float('nan'):.3f}; rho, a, de agree to {worst:.1e}); "
                     f"an evaluation that builds the lists: ratio {y['rebuilt_ratio']:.3f}")
    load = data["load"]
    lines.append(f"load averages {load['before']} before, {load['after']} after, on {load['cpu_count']} cores")
    return "\n".join(lines)


def _run_box(args, kernel) -> int:
    from sph.studies.bench import BOX_SIZES, measure_box

    progress(f"sph bench --dim {args.dim}: timing {kernel.id} in the periodic box, N up to "
             f"{_cap(args.max_particles, BOX_SIZES)}; this takes a few minutes")
    data = measure_box(kernel, dim=args.dim, steps=args.steps, max_particles=args.max_particles,
                       repeats=args.repeats, yardstick_particles=None if args.no_yardstick else 100_000)
    return _emit(args, data, BOX_SIZES, box_text)

