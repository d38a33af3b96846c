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

HELP = "measure the solver's speed: speed-up over the reference, ns per pair up to N = 4e6, threads"


def add_arguments(parser) -> None:
    """Size cap, steps, repeats, JSON."""
    parser.add_argument("--max-particles", type=int, metavar="N", help="leave out the sizes above N")
    parser.add_argument("--steps", type=int, default=5, metavar="S", help="steps of the scaled runs (default 5)")
    parser.add_argument("--repeats", type=int, default=3, metavar="R", help="runs per figure, median (default 3)")
    add_kernel_arguments(parser, many=False)  # one kernel (default b-spline): an id, --expr or --file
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
    lines.append(f"medians of {data['repeats']} runs; the machine may be shared (compare cpu_s with run_s)")
    return "\n".join(lines)


def run(args) -> int:
    """Measure and print (or write JSON)."""
    from sph.studies.bench import measure

    for name in ("max_particles", "steps", "repeats"):
        value = getattr(args, name)
        if value is not None and value < 1:
            raise UsageError(f"--{name.replace('_', '-')} must be >= 1, got {value}")
    kernel = selected_kernels(args, default=("b-spline",), one=True)[0]
    progress(f"sph bench: timing {kernel.id} (numba vs reference, then N up to "
             f"{args.max_particles or 'the largest size'}); this takes a minute or more")
    data = measure(kernel, steps=args.steps, max_particles=args.max_particles, repeats=args.repeats)
    emit_json(data, args.json)
    if args.json != "-":
        print(text(data))
    return EXIT_OK
