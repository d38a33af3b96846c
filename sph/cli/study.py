"""``sph study glass|gresho|pairing-onset``: E0 of a glass, the Gresho-Chan L1, or where a 3D lattice starts to
clump, against neighbour number for several kernels."""

from __future__ import annotations

from kernelsym.cli.common import (
    EXIT_OK,
    EXIT_UNSTABLE,
    UsageError,
    _version,
    add_json_argument,
    add_kernel_arguments,
    add_output_argument,
    add_quiet_argument,
    emit_json,
    selected_kernels,
)

HELP = ("Dehnen & Aly's studies: glass E0, Gresho-Chan L1 or the 3D pairing onset against neighbour number, per "
        "kernel (--json, --plot)")


STUDIES = {"glass": "density noise E0 of a relaxed glass against neighbour number, per kernel (2D or 3D)",
           "gresho": "Gresho-Chan L1(v_phi) against neighbour number (and particle number: the order), per kernel",
           "pairing-onset": "where a perturbed 3D lattice (sc, bcc, fcc) starts to clump against neighbour number, "
                            "by simulation, beside the onset the zone-wide relation predicts, per kernel"}


def add_arguments(parser) -> None:
    """``sph study glass|gresho`` as sub-commands, so that kernel ids may follow the options."""
    sub = parser.add_subparsers(dest="study", metavar="STUDY", parser_class=type(parser), required=True)
    for name, text in STUDIES.items():
        (_onset_arguments if name == "pairing-onset" else _study_arguments)(
            sub.add_parser(name, help=text, description=text))


def _study_arguments(parser) -> None:
    add_kernel_arguments(parser)
    parser.add_argument("--dim", type=int, choices=(2, 3), default=2, help="2 (default) or 3 (glass only)")
    parser.add_argument("--neighbours", metavar="N1,N2,...",
                        help="neighbour numbers N = V_D (R alpha)^D (default 2D 12,20,30,45,60; 3D 32,50,80,120)")
    parser.add_argument("--particles", metavar="P1,P2,...",
                        help="particles per run (default glass 1024 (2D) / 4096 (3D), gresho 1600); gresho: several "
                             "give the convergence order at each neighbour number")
    parser.add_argument("--ic", choices=("lattice", "glass"), default="lattice", help="gresho: initial conditions")
    parser.add_argument("--t-end", type=float, default=1.0, metavar="T", help="gresho: end time (default 1)")
    parser.add_argument("--seed", type=int, default=1, metavar="S", help="seed of the glasses' random starts")
    parser.add_argument("--max-steps", type=int, metavar="S", help="glass: relaxation steps at most (default 3000)")
    parser.add_argument("--workers", type=int, default=1, metavar="K",
                        help="processes (default 1: the machine is shared; each run is serial)")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler (tcp://host:port) instead")
    add_output_argument(parser, "--plot", suffixes=(".png", ".pdf", ".svg"), help="the figure")
    add_output_argument(parser, "--plot-cost", suffixes=(".png", ".pdf", ".svg"),
                        help="gresho: L1 against wall time per step, every run, with the Pareto front")
    add_json_argument(parser)
    add_quiet_argument(parser)
    parser.add_argument("--version", action="version", version=_version("sph"))


def _onset_arguments(parser) -> None:
    from sph.studies import pairingonset as P

    add_kernel_arguments(parser)
    parser.add_argument("--lattices", metavar="L1,L2", default=",".join(P.LATTICES),
                        help="3D lattices (default sc,bcc,fcc)")
    parser.add_argument("--neighbours", metavar="N1,N2,...",
                        help="simulated neighbour numbers N = V_3 (R alpha)^3 (default "
                             f"{','.join(f'{n:g}' for n in P.DEFAULT_NEIGHBOURS)})")
    parser.add_argument("--relation-neighbours", metavar="N1,N2,...",
                        help=f"the relation's grid of N (default {len(P.RELATION_NEIGHBOURS)} values "
                             f"{P.RELATION_NEIGHBOURS[0]:g}-{P.RELATION_NEIGHBOURS[-1]:.0f}, 15 %% apart)")
    parser.add_argument("--no-relation", action="store_true", help="simulate only (no zone-wide relation)")
    parser.add_argument("--t-end", type=float, default=P.T_END, metavar="T",
                        help=f"end time of each run, units of d sqrt(rho/p) (default {P.T_END:g}; d/c = 0.85)")
    parser.add_argument("--noise", type=float, default=P.NOISE, metavar="EPS",
                        help=f"rms random displacement per component, units of d (default {P.NOISE:g})")
    parser.add_argument("--particles", type=int, default=P.PARTICLES, metavar="P",
                        help=f"target particles per box (default {P.PARTICLES}; a box is always wider than twice "
                             "the kernel's reach)")
    parser.add_argument("--seed", type=int, default=1, metavar="S", help="seed of the displacements (default 1)")
    parser.add_argument("--backend", choices=("numba", "reference"), default="numba",
                        help="the box solver's pair loops (default numba)")
    parser.add_argument("--workers", type=int, default=1, metavar="K",
                        help="processes (default 1: the machine is shared; each run is serial)")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler (tcp://host:port) instead")
    add_output_argument(parser, "--plot", suffixes=(".png", ".pdf", ".svg"),
                        help="the figure: each run clumped or not against N, the relation's pairing ranges beside")
    add_json_argument(parser)
    add_quiet_argument(parser)
    parser.add_argument("--version", action="version", version=_version("sph"))


def _numbers(text, flag, kind=float):
    if text is None:
        return None
    try:
        values = tuple(kind(v) for v in text.split(","))
    except ValueError:
        raise UsageError(f"{flag} needs {'integers' if kind is int else 'numbers'} separated by commas, e.g. "
                         f"{'400,900,1600' if kind is int else '20,30,40'}; got {text!r}") from None
    if not all(v > 0 for v in values):
        raise UsageError(f"{flag} must be positive, got {text!r}")
    return values


def summary_text(r: dict) -> str:
    width = max([len("kernel"), *map(len, r["by_kernel"])]) + 2
    lines = [r["title"], "kernel".ljust(width) + "".join(f"{n:>10g}" for n in r["neighbours"])]
    for kernel, rows in r["by_kernel"].items():
        cells = "".join(f"{v['value']:>10.3g}" if v["value"] is not None else f"{'-':>10}" for v in rows)
        lines.append(kernel.ljust(width) + cells)
    for c in r.get("convergence", []):
        lines.append(f"convergence {c['kernel']} at {c['neighbours']:g} neighbours: L1 ~ d^{c['order']:.2f}")
    if r.get("pareto"):
        lines.append("Pareto front (L1 against wall time per step): " + "; ".join(
            f"{p['kernel']} N_ngb {p['neighbours']:g} N {p['particles']}: {p['L1_v']:.3g} at "
            f"{p['wall_s_per_step'] * 1e3:.3g} ms" for p in r["pareto"]))
    errors = [f"{row['kernel']} at {row['neighbours']:g}: {row['error']}" for row in r["rows"] if row.get("error")]
    return "\n".join(lines + [f"not run: {e}" for e in errors])


def onset_text(r: dict) -> str:
    """The pairing-onset study as a table: per kernel and lattice the simulated onset and the relation's."""
    lines = [r["title"], f"{'kernel':<20}{'lattice':<9}{'simulation: clumps from N':<32} relation: pairs from N"]
    for o in r["onsets"]:
        s, rel = o["simulation"], o["relation"]
        if s["onset"] is None:
            sim = f"none up to {s['largest']:g}" if s["largest"] is not None else "no run"
            if s["clumped"]:
                sim += " (clumped at " + ", ".join(f"{n:g}" for n in s["clumped"]) + ")"
        else:
            sim = f"{s['onset']:g}" + (f" (not at {s['below']:g})" if s["below"] is not None else " (all)")
        if o["relation_pairs_ranges"] is None:
            pred = "-"
        elif rel is None:
            pred = "never on the grid"
        else:
            pred = ("below " if rel["below_grid"] else "") + f"{rel['neighbours']:.1f} (alpha {rel['alpha']:.3f})"
        lines.append(f"{o['kernel']:<20}{o['lattice']:<9}{sim:<32} {pred}")
    errors = [f"{row['kernel']} {row['lattice']} at {row['neighbours']:g}: {row['error']}" for row in r["rows"]
              if row.get("error")]
    lines.append(f"{len(r['rows'])} runs, {r['run_s']:.1f} s in the time loops")
    return "\n".join(lines + [f"not run: {e}" for e in errors])


def onset_figure(r: dict):
    """One panel per lattice: each run as a filled (clumped) or open (not) marker at its N, one row per kernel,
    the relation's pairing ranges as bars behind them."""
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kernels, lattices = r["kernels"], r["lattices"]
    fig, axes = plt.subplots(1, len(lattices), figsize=(3.2 * len(lattices), 0.5 * len(kernels) + 1.6),
                             sharey=True, squeeze=False)
    for ax, lat in zip(axes[0], lattices, strict=True):
        for y, kid in enumerate(kernels):
            rel = (r.get("relation") or {}).get(kid, {}).get(lat)
            ranges = [list(x) for x in (rel or {}).get("pairs_ranges", [])]
            if ranges and rel.get("onset"):  # the first range from the bisected onset, not its grid point
                ranges[0][0] = rel["onset"]["neighbours"]
            for a, b in ranges:
                ax.plot([a, b], [y, y], "-", color="0.75", lw=6, solid_capstyle="butt", zorder=1)
            for row in r["rows"]:
                if row["kernel"] == kid and row["lattice"] == lat and row.get("clumped") is not None:
                    ax.plot([row["neighbours"]], [y], "o", ms=6, mec="k", zorder=2,
                            mfc="C3" if row["clumped"] else "white")
        ax.set_xscale("log")
        ax.set_xticks([20, 50, 100, 200, 400], ["20", "50", "100", "200", "400"])
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel(r"neighbours $N$")
        ax.set_title(lat)
        ax.grid(True, axis="x", lw=0.3)
    axes[0][0].set_yticks(range(len(kernels)), kernels)
    axes[0][0].set_ylim(-0.6, len(kernels) - 0.4)
    fig.suptitle("filled: the run clumped; grey bars: the relation's longitudinal branch negative", fontsize=8)
    fig.tight_layout()
    return fig


def _run_onset(args) -> int:
    from sph.studies.pairingonset import RELATION_NEIGHBOURS
    from sph.studies.pairingonset import run_study as onset_study

    kernels = selected_kernels(args) if (args.kernels or args.kernel_ids or args.kernel_lists or args.expr
                                         or args.file or args.all) else []
    lattices = tuple(x.strip() for x in args.lattices.split(",") if x.strip())
    relation = _numbers(args.relation_neighbours, "--relation-neighbours")
    result = onset_study(kernels, lattices=lattices, neighbours=_numbers(args.neighbours, "--neighbours"),
                         relation_neighbours=RELATION_NEIGHBOURS if relation is None else relation,
                         t_end=args.t_end, noise=args.noise, seed=args.seed, particles=args.particles,
                         backend=args.backend, workers=args.workers, scheduler=args.scheduler,
                         relation=not args.no_relation)
    return _finish(args, result, [(args.plot, onset_figure)], onset_text)


def _finish(args, result: dict, figures, text) -> int:
    """Draw each (path, figure(result)) asked for, the JSON, then the readable text; exit 3 when incomplete."""
    from sph.plotting import save

    for path, figure in figures:
        if path:
            save(figure(result), path)
    emit_json(result, args.json)
    if args.json != "-":
        print(text(result))
    return EXIT_OK if result["status"] == "ok" else EXIT_UNSTABLE


def run(args) -> int:
    from sph.studies.kernelstudies import run_study

    if args.study == "pairing-onset":
        return _run_onset(args)

    if args.study == "gresho" and args.dim != 2:
        raise UsageError("sph study gresho is 2D: leave out --dim or give --dim 2")
    if args.study == "glass" and args.plot_cost:
        raise UsageError("--plot-cost is for sph study gresho")
    kernels = selected_kernels(args) if (args.kernels or args.kernel_ids or args.kernel_lists or args.expr
                                         or args.file or args.all) else []
    result = run_study(args.study, kernels, dim=args.dim, neighbours=_numbers(args.neighbours, "--neighbours"),
                       particles=_numbers(args.particles, "--particles", int), ic=args.ic, t_end=args.t_end,
                       seed=args.seed, max_steps=args.max_steps, workers=args.workers, scheduler=args.scheduler)
    def study(data):
        from sph.gresho_plot import study_figure

        return study_figure(data)

    def cost(data):
        from sph.gresho_plot import cost_figure

        return cost_figure(data)

    return _finish(args, result, [(args.plot, study), (args.plot_cost, cost)], summary_text)
