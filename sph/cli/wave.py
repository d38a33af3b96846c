"""``sph wave``: one sound mode on the periodic lattice; its measured frequency against the dispersion relation."""

from __future__ import annotations

from kernelsym.cli.common import EXIT_OK, EXIT_UNSTABLE, emit_json, selected_kernels
from sph.cli.periodic import add_lattice_arguments

HELP = "a sound wave on the periodic lattice: measured omega/(c k) against 'kernelsym dispersion'"


def add_arguments(parser) -> None:
    add_lattice_arguments(parser, _wave_arguments)


def _wave_arguments(parser) -> None:
    parser.add_argument("--mode", type=int, default=8, metavar="J", help="the mode, k = 2 pi J (default 8: k d = pi/4)")
    parser.add_argument("--amplitude", type=float, default=1e-4, metavar="EPS",
                        help="displacement amplitude in units of d (default 1e-4)")
    parser.add_argument("--periods", type=float, default=4, metavar="P", help="periods to run (default 4)")


def summary_text(r: dict) -> str:
    w = r["omega_over_ck"]
    head = (f"{r['kernel']}: alpha = {r['alpha']:g}, N = {r['particles']}, mode {r['mode']} (k d = {r['k_d']:.6g}), "
            f"{r['steps']} steps")
    if r["status"] != "ok":
        return head + f"\nunstable: omega^2/(c^2 k^2) predicted {r['ratio_predicted']:+.6g} (< 0: the mode grows)"
    rel = (w["measured"] / w["predicted"] - 1) if w["measured"] and w["predicted"] else float("nan")
    return head + (f"\nomega/(c k): measured {w['measured']:.6f}, predicted {w['predicted']:.6f} "
                   f"(relative difference {rel:+.2e})")


def run(args) -> int:
    from sph.studies.wave import run_wave

    [kernel] = selected_kernels(args, default=("b-spline",), one=True)
    result = run_wave(kernel, alpha=args.alpha, particles=args.particles, mode=args.mode, amplitude=args.amplitude,
                      periods=args.periods, backend=args.backend)
    emit_json(result, args.json)
    if args.json != "-":
        print(summary_text(result))
    return EXIT_OK if result["status"] == "ok" else EXIT_UNSTABLE
