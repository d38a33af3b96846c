"""``kernelsym design``: the best kernel of a symbolic family under exact constraints (see docs/design.md).

The work is :func:`kernelsym.design.design`; this module parses the options (the dispatcher checks the
output paths before computing), prints a summary or the JSON and writes the kernel file.
"""

from __future__ import annotations

from kernelsym.cli.common import EXIT_OK, add_json_argument, add_output_argument, emit_json, table, write_atomic
from kernelsym.errors import KernelError

HELP = "kernel design: the best kernel of a family w(q; a, b, ...) under exact constraints, by l1/l2"


def add_arguments(parser) -> None:
    parser.add_argument("--family", metavar="TEXT", required=True,
                        help="the family w(q; params), e.g. '(1 - q/2)**3*(1 + 3*q/2 + b*q**2)'")
    parser.add_argument("--support", metavar="R", required=True, help="the support radius R (finite)")
    parser.add_argument("--params", metavar="A,B", required=True, help="the parameter names used in --family")
    parser.add_argument("--bounds", metavar="A=LO:HI,...", help="search bounds of the parameters left free")
    parser.add_argument("--require", metavar="C", action="append", default=[],
                        help="constraints (repeatable or comma-separated): normalised (always), criterion2, "
                             "continuity=Ck, moment2=0, positive, fourier-nonnegative=D, dispersion-stable=A:B")
    parser.add_argument("--objective", metavar="EXPR", default="l1",
                        help="l1, l2, l1+l2, a simulation (gresho: Gresho-Chan L1 of v_phi at t_end, 2D; glass: "
                             "the relaxed glass's E0, 2D/3D) or an expression in them, e.g. 'gresho + 10*l1' "
                             "(default l1)")
    sim = parser.add_argument_group("simulation objectives (gresho, glass: docs/design.md, 'Design against dynamics')")
    sim.add_argument("--dim", type=int, choices=(2, 3), default=None, help="the simulations' dimension (gresho: 2)")
    sim.add_argument("--neighbours", metavar="N", type=float, default=None,
                     help="the neighbour number the kernel is designed for, N = V_D (R alpha)^D (required)")
    sim.add_argument("--particles", metavar="P", type=int, default=None,
                     help="particles (gresho: a square, default 1600; glass: default 1024 in 2D, 4096 in 3D)")
    sim.add_argument("--t-end", metavar="T", type=float, default=None, help="gresho's end time (default 1)")
    sim.add_argument("--seeds", metavar="S", type=int, default=1,
                     help="seeds 1..S of every candidate's start, averaged (common random numbers; default 1)")
    sim.add_argument("--spread-seeds", metavar="M", type=int, default=3,
                     help="seeds 1..M at the optimum and the compared kernels: the objective's spread (default 3)")
    sim.add_argument("--budget", metavar="N", type=int, default=None,
                     help="at most N candidate evaluations (each --seeds simulations per objective; default 40)")
    sim.add_argument("--time", metavar="SECONDS", type=float, default=None,
                     help="stop the search after SECONDS (between batches), keeping the best so far")
    sim.add_argument("--compare", metavar="K1,K2", default=None,
                     help="catalogue ids or kernel files to evaluate at the same settings and seeds (the family's "
                          "catalogue members always are)")
    sim.add_argument("--workers", metavar="K", type=int, default=1,
                     help="worker processes for the simulations (default 1)")
    sim.add_argument("--scheduler", metavar="HOST:PORT", default=None,
                     help="run the simulations on a Dask cluster (the dask extra)")
    parser.add_argument("--step", metavar="DELTA", type=float, default=0.01,
                        help="grid spacing of the criteria, as in 'kernelsym criteria' (default 0.01)")
    parser.add_argument("--name", metavar="NAME", default="designed kernel", help="name of the designed kernel")
    parser.add_argument("--time-limit", metavar="SECONDS", type=float, default=None,
                        help="wall-clock limit of the whole run: equations, compile, search, exact checks "
                             "(default 300)")
    add_output_argument(parser, "--out", kind="file", suffixes=(".toml",), metavar="FILE.toml",
                        help="write the designed kernel as a kernel file (TOML)")
    add_json_argument(parser)


def summary(data: dict, out: str | None) -> str:
    """The human-readable result."""
    rows = []
    for name, p in data["params"].items():
        if p["role"] == "optimised":
            edge = " (at a bound)" if p.get("at_bound") else ""
            how = f"optimised in [{', '.join(p['bounds'])}]{edge}"
        elif p["role"] == "fixed":
            how = f"fixed by {' and '.join(p['fixed_by']) or 'the equations'}"
        else:
            how = f"= {p['expression']} ({' and '.join(p['fixed_by']) or 'the equations'})"
        rows.append([name, p["written"], how])
    checks = [[c["name"], c["kind"], "holds" if c["holds"] else "FAILS", c["check"]] for c in data["constraints"]]
    search = data["search"]
    rate = data["evaluations_per_second"]
    lines = [f"family w(q) = {data['family']} on [0, {data['support']})", "",
             table(rows, ["parameter", "value", "how"]), "",
             f"objective {data['objective_name']} = {data['objective']:.6e} (l1 = {data['l1']:.6e}, "
             f"l2 = {data['l2']:.6e}; kernelsym criteria of the result)" if not data.get("dynamics") else
             f"l1 = {data['l1']:.6e}, l2 = {data['l2']:.6e} (kernelsym criteria of the result)", "",
             table(checks, ["constraint", "kind", "result", "checked by"]), "",
             *(_search_lines(data, search, rate) if not data.get("dynamics") else [f"search: {search['method']}"]),
             *_dynamics_lines(data)]
    if out:
        lines.append(f"wrote {out}")
    return "\n".join(lines)


def _search_lines(data: dict, search: dict, rate) -> list[str]:
    """How the search went: nothing to optimise, or its method, agreement, cost and the degenerate values met."""
    if data.get("nothing_to_optimise"):
        return ["search: nothing was left to optimise: the constraints fix every parameter (one kernel)"]
    lines = [f"search: {search['method']}; {search['agreed']} of {search['starts']} starts agreed",
             f"{data['evaluations']} evaluations" + (f", {rate:.0f} per second" if rate else "")
             + f"; family compiled once in {data['compile_seconds']:.2f} s"]
    degenerate = search.get("degenerate") or {}
    if degenerate:
        lines.append(f"{sum(degenerate.values())} evaluations met a degenerate family, counted infeasible: "
                     + ", ".join(f"{why} {n}" for why, n in degenerate.items()))
    return lines


def _compare(text: str | None) -> tuple:
    """--compare K1,K2: catalogue ids as they are, kernel files (.toml) read into kernels."""
    if not text:
        return ()
    out = []
    for item in (t.strip() for t in text.split(",")):
        if not item:
            continue
        if item.endswith(".toml"):
            from kernelsym.kernelfile import read

            out.append(read(item))
        else:
            from kernelsym import catalogue

            catalogue.get(item)  # an unknown id is refused before any simulation
            out.append(item)
    return tuple(out)


def _dynamics_lines(data: dict) -> list[str]:
    """The simulation objectives' result: spread, the compared kernels, the cost."""
    dyn = data.get("dynamics")
    if not dyn:
        return []
    spread = data["objective_spread"]
    lines = ["", *[f"{n}: {text}" for n, text in dyn["described"].items()],
             f"objective {data['objective_name']} = {data['objective']:.6e} at seed(s) "
             f"{', '.join(map(str, dyn['seeds']))}; over seeds {', '.join(dyn['objective_seeds'])}: mean "
             f"{dyn['objective_mean']:.6e}, spread (standard deviation) {spread:.2e}"]
    rows = []
    for kid, e in dyn["compare_detail"].items():
        ratio = e["objective"] / data["objective"] if data["objective"] else float("nan")
        real = "yes" if abs(e["mean"] - dyn["objective_mean"]) > 2 * max(spread, e["spread"]) else "no"
        member = "" if e["member"] is None else " (family member)"
        rows.append([kid + member, f"{e['objective']:.6e}", f"{e['mean']:.6e}", f"{e['spread']:.2e}",
                     f"{ratio:.3f}", real])
    if rows:
        lines += ["", table(rows, ["kernel", "objective", "mean over seeds", "spread", "/ optimum",
                                   "differs by > 2 spreads"])]
    s = dyn["search"]
    lines += ["", f"{data['evaluations']} evaluations ({dyn['simulations']} simulations, "
                  f"median {dyn['seconds_per_simulation']:.3g} s each); {s['agreed']} of {s['starts']} local "
                  f"searches agreed; search wall time {s['wall_s']:.1f} s on {dyn['workers']} worker(s)"]
    return lines


def run(args) -> int:
    from kernelsym.cli.analyse import record
    from kernelsym.design import design
    from kernelsym.design.dynamics import DEFAULT_BUDGET, SIM_SECONDS, Settings
    from kernelsym.design.objectives import parse
    from kernelsym.design.result import kernel_file, to_json
    from kernelsym.design.run import DESIGN_SECONDS

    simulated = bool(parse(args.objective).simulations)  # a bad expression: its one error line, here
    if not simulated:
        given = [f for f, v in (("--dim", args.dim), ("--neighbours", args.neighbours),
                                ("--particles", args.particles), ("--t-end", args.t_end), ("--budget", args.budget),
                                ("--time", args.time), ("--compare", args.compare),
                                ("--scheduler", args.scheduler)) if v is not None]
        if given:
            raise KernelError(f"{given[0]} is for a simulation objective (--objective gresho or glass, or an "
                              "expression naming one)")
    settings = Settings(dim=args.dim, neighbours=args.neighbours, particles=args.particles, t_end=args.t_end,
                        seeds=args.seeds, spread_seeds=args.spread_seeds,
                        budget=DEFAULT_BUDGET if args.budget is None else args.budget, seconds=args.time,
                        workers=args.workers, scheduler=args.scheduler, compare=_compare(args.compare))
    default = SIM_SECONDS if simulated else DESIGN_SECONDS
    seconds = default if args.time_limit is None else args.time_limit
    result = design(args.family, args.support, args.params, bounds=args.bounds, require=args.require,
                    objective=args.objective, name=args.name, step=args.step, seconds=seconds,
                    dynamics=settings if simulated else None)
    data = to_json(result)
    data["kernel"] = record(result.kernel, 1)
    data["out"] = args.out
    failed = [c["name"] for c in data["constraints"] if not c["holds"]]
    if failed:
        raise KernelError(f"infeasible constraints: the best kernel found fails the exact check of "
                          f"{', '.join(failed)} (see --json for the values); relax the bounds or the constraints")
    if args.out:
        try:
            write_atomic(args.out, kernel_file(result))
        except OSError as exc:
            raise KernelError(f"cannot write {args.out!r}: {exc.strerror or exc}") from None
    emit_json(data, args.json)
    if args.json != "-":
        print(summary(data, args.out))
    return EXIT_OK
