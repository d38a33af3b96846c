"""``kernelsym bench``: generated vs hand-written kernels, criteria speed, naive baseline, cold/warm starts."""

from __future__ import annotations

from kernelsym.cli.common import add_json_argument, emit_json

HELP = "benchmark the generated numba kernels and the criteria (takes about a minute)"


def add_arguments(parser) -> None:
    parser.add_argument("--repeats", type=int, default=7, help="timing repeats; the median is reported (default 7)")
    add_json_argument(parser)


def render(data: dict) -> str:
    """A short readable summary of :func:`kernelsym.numeric.bench.run`."""
    lines = ["generated vs hand-written numba kernel, time per evaluation (median):"]
    for kernel_id, v in data["per_kernel"].items():
        lines.append(f"  {kernel_id:10s} generated {v['generated_ns']:.2f} ns, "
                     f"hand-written {v['handwritten_ns']:.2f} ns, ratio {v['ratio']:.3f}")
    naive = "" if data["naive_baseline_fraction"] == 1 else \
        f" (measured on {data['naive_baseline_fraction']:.0%} of the grid, scaled up)"
    lines += [
        f"  worse ratio (generated_vs_handwritten): {data['generated_vs_handwritten']:.3f}",
        f"l1, l2 of the ten Table 1 kernels on the 51 x 71 grid: {1e3 * data['criteria_all_kernels_s']:.2f} ms "
        f"(CPU {1e3 * data['criteria_all_kernels_cpu_s']:.2f} ms)",
        f"naive baseline (lambdify per point): {data['naive_baseline_s']:.1f} s{naive}; "
        f"speed-up {data['speedup_vs_naive']:.0f}x",
        f"fresh process, numeric() + criteria for ten kernels: cold {data['cold_s']:.2f} s "
        f"(CPU {data['cold_cpu_s']:.2f} s), warm {data['warm_s']:.2f} s (CPU {data['warm_cpu_s']:.2f} s)",
        f"fresh process, 'kernelsym criteria --all': cold {data['cli_all_cold_s']:.2f} s "
        f"(CPU {data['cli_all_cold_cpu_s']:.2f} s), warm {data['cli_all_warm_s']:.2f} s "
        f"(CPU {data['cli_all_warm_cpu_s']:.2f} s)",
        f"machine: {data['machine']['cpus']} CPUs, load average {data['machine']['load_average_1min']:.2f}",
    ]
    return "\n".join(lines)


def run(args) -> int:
    from kernelsym.errors import KernelError
    from kernelsym.numeric import bench

    if args.repeats < 1:
        raise KernelError(f"--repeats must be at least 1, got {args.repeats}")
    data = bench.run(repeats=args.repeats)
    if args.json != "-":
        print(render(data))
    emit_json(data, args.json)
    return 0
