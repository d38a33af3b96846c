"""One design run against simulation objectives (:mod:`kernelsym.design.dynamics` says how it searches).

The family, bounds, constraints and exact equations go through the same steps as the lattice design
(:mod:`kernelsym.design.run`); the search is :func:`kernelsym.design.dynamics.noisy_search`; the designed kernel
is finished and checked exactly by :func:`kernelsym.design.result.finish`, then evaluated again, with the
compared kernels, through the simulations' ordinary kernel path at the same settings and seeds.
"""

from __future__ import annotations

import dataclasses
import math
from collections import Counter

import numpy as np

from kernelsym.design.dynamics import Settings, members, noisy_search
from kernelsym.errors import KernelError

__all__ = ["design_dynamics"]

MARGIN = 0.0  # no floor on the sampled inequalities (a floor of 1e-10 excludes Wendland C4, whose tail is ~1e-11)


def _plugins(objective, settings: Settings) -> dict:
    """{name: (plug-in, its validated settings)} of the simulation objectives named."""
    from kernelsym.design.objectives import load

    out = {}
    for name in objective.simulations:
        plugin = load(name)
        out[name] = (plugin, plugin.settings(settings.dim, settings.neighbours, settings.particles, settings.t_end))
    dims = {s["dim"] for _, s in out.values()}
    if len(dims) > 1:
        raise KernelError(f"the objectives run in different dimensions ({sorted(dims)}): give --dim")
    return out


def _compared(compare, found: dict) -> dict:
    """{id: Kernel} of the family's catalogue members, then the --compare kernels (catalogue ids, or Kernel objects
    the CLI read from kernel files)."""
    from kernelsym import catalogue

    out = {kid: catalogue.get(kid) for kid in found}
    for item in compare:
        kernel = catalogue.get(item) if isinstance(item, str) else item
        out.setdefault(kernel.id, kernel)
    return out


def _lattice(kernel, g) -> dict:
    from kernelsym.analysis import normalised
    from kernelsym.numeric.criteria import criteria

    crit = criteria(normalised(kernel, 1), g)
    return {"l1": crit.l1, "l2": crit.l2}


def design_dynamics(text, support, params, bounds, require, objective_text, name, step, settings: Settings, stage):
    """The design (a :class:`kernelsym.design.result.Design` with ``dynamics``) for an objective that names a
    simulation."""
    from kernelsym.design import run
    from kernelsym.design.constraints import equations, parse_requirements
    from kernelsym.design.family import family
    from kernelsym.design.familykernel import spec_from
    from kernelsym.design.objectives import parse
    from kernelsym.design.result import finish
    from kernelsym.design.search import SearchResult
    from kernelsym.design.solve import solve_equations
    from kernelsym.design.stability import pairing_guard
    from kernelsym.numeric.criteria import grid

    settings.check()
    fam = family(text, support, params)
    box = run.parse_bounds(bounds, fam)
    reqs = parse_requirements(require)
    objective = parse(objective_text)
    plugins = _plugins(objective, settings)
    dim = next(iter(plugins.values()))[1]["dim"]
    # dispersion-stable in D: the zone-wide relation on the lattices of D, not the 1D one (kernelsym.design.stability)
    reqs = tuple(dataclasses.replace(r, name=f"{r.name} ({dim}D)", dim=dim) if r.key == "dispersion-stable" else r
                 for r in reqs)
    if not math.isfinite(float(fam.support)):
        raise KernelError("a simulation objective needs a family with a finite support")
    g = grid(step)
    with stage("solving the equation constraints exactly (SymPy)"):
        groups = {r.name: equations(r, fam.pieces, fam.support) for r in reqs if r.kind == "equation"}
        branches = solve_equations(groups, fam.params, set(box))
    usable = [b for b in branches if run._check_branch(b, box) is None]
    if not usable:
        raise KernelError(f"infeasible constraints: {run._check_branch(branches[0], box)}")
    branch = usable[0]
    unbounded = [s.name for s in branch.free if s not in box]
    if unbounded:
        raise KernelError(f"parameter(s) {', '.join(unbounded)} are not fixed by the equations: give --bounds "
                          f"{unbounded[0]}=LO:HI for the search")
    if not branch.free:
        raise KernelError("nothing to optimise against the simulations: the constraints fix every parameter (run "
                          "'sph gresho --file' or 'sph glass --file' on that kernel)")
    with stage("checking where the family is degenerate and its normalisation"):
        points, counts = run._feasible_points(fam, branch, box)
        if not points.shape[0]:
            raise KernelError(f"infeasible: {run._no_kernel(branch, counts, sum(counts.values()))}")
        run._check_normalisation(run._reduced(fam, branch)[1], branch.free, box, points)
    inequalities = [r for r in reqs if r.kind == "inequality" and r.key != "dispersion-stable"]
    counter = {"n": 0, "seconds": 0.0, "degenerate": Counter()}
    problem, code, _, compiled = run._problem(fam, branch, box, inequalities, lambda l1, l2: l1, g,
                                              MARGIN if inequalities else 0.0, counter, stage)
    pieces, _ = run._reduced(fam, branch)
    spec = spec_from("design", pieces, branch.free, fam.support, dim, dim)
    s_arr, alpha = np.ascontiguousarray(g.s), np.ascontiguousarray(g.alpha)
    reach = float(fam.support) * alpha

    guards = [pairing_guard(code, pieces, fam.support, r.alpha, dim) for r in reqs if r.key == "dispersion-stable"]

    def feasible(x):
        if not math.isfinite(problem.objective(x)):
            return False
        if not all(float(np.min(c(x))) >= -1e-12 for c in problem.constraints.values()):
            return False
        return all(guard(x) for guard in guards)  # the costly zone-wide relation last

    with stage("finding the catalogue kernels the family contains"):
        found = members(code, problem.lo, problem.hi, problem.names)
    seeds = tuple(range(1, settings.seeds + 1))

    def lattice_parts(x):
        if not objective.lattice:
            return {}
        l1, l2 = code.deviations(np.asarray(x, dtype=float), s_arr, alpha, reach)
        return {"l1": float(l1), "l2": float(l2)}

    from contextlib import ExitStack

    with ExitStack() as stack:
        runs = {n: stack.enter_context(p.executor(settings.workers, settings.scheduler)) for n, (p, _) in
                plugins.items()}
        sim_count = {"n": 0, "seconds": 0.0, "unstable": 0, "each": []}

        def simulate(what_list, xs, seed_list):
            """{(i, name, seed): result} for every (what, x) of the lists, objective and seed."""
            out = {}
            for n, (_, s) in plugins.items():
                tasks = [(n, w, x, seed, s) for w, x in zip(what_list, xs, strict=True) for seed in seed_list]
                keys = [(i, n, seed) for i in range(len(xs)) for seed in seed_list]
                results = runs[n](tasks)
                for key, r in zip(keys, results, strict=True):
                    out[key] = r
                    sim_count["n"] += 1
                    sim_count["seconds"] += r.get("seconds", 0.0)
                    sim_count["each"].append(r.get("seconds", 0.0))
                    sim_count["unstable"] += r["status"] != "ok"
            return out

        def evaluate(xs):
            sims = simulate([spec] * len(xs), xs, seeds)
            out = []
            for i, x in enumerate(xs):
                parts = lattice_parts(x)
                for n in plugins:
                    parts[n] = float(np.mean([sims[(i, n, seed)]["value"] for seed in seeds]))
                value = objective(parts) if all(math.isfinite(v) for v in parts.values()) else math.inf
                out.append((value if math.isfinite(value) else math.inf, parts))
            return out

        extra = list(found.values())
        with stage("searching " + ", ".join(problem.names) + " against the simulations"):
            found_best = noisy_search(problem.lo, problem.hi, feasible, evaluate, settings.budget, settings.seconds,
                                      extra=[np.array(v) for v in extra], names=problem.names)
        if not math.isfinite(found_best["value"]):
            raise KernelError("no candidate gave a finite objective: every simulation went unstable or failed "
                              f"({sim_count['unstable']} of {sim_count['n']}); try other bounds or neighbours")
        result = SearchResult(found_best["x"], found_best["value"], _method(found_best), found_best["scan_points"],
                              found_best["scan_points"], found_best["starts"], found_best["agreed"])

        class _Cand:
            pass

        cand = _Cand()
        cand.branch, cand.result, cand.margin, cand.code = branch, result, MARGIN if inequalities else 0.0, code
        cand.problem, cand.free, cand.counter, cand.compile_seconds = problem, branch.free, counter, compiled
        with stage("checking the designed kernel exactly"):
            done = finish(fam, reqs, box, objective.text, g, cand, len(branches), groups, name, lambda l1, l2: l1)
        compare = _compared(settings.compare, found)
        spread_seeds = tuple(range(1, settings.spread_seeds + 1))
        kernels = {"__optimum__": done.kernel, **compare}
        # the optimum through the family path at the written (exact, 12-digit) values: the same kernel as the
        # kernel file's (tested to 1e-10 against the ordinary path), without a compile of its own box loops
        written = np.array([float(done.values[v]) for v in branch.free])
        with stage(f"evaluating the optimum and {len(compare)} compared kernels at {len(spread_seeds)} seeds"):
            sims = simulate([spec, *compare.values()], [written, *[None] * len(compare)], spread_seeds)
    table = {}
    for i, (kid, kernel) in enumerate(kernels.items()):
        lat = _lattice(kernel, g) if objective.lattice else {}
        per_seed = []
        for seed in spread_seeds:
            per_seed.append(objective({**lat, **{n: sims[(i, n, seed)]["value"] for n in plugins}}))
        at_search = objective({**lat, **{n: float(np.mean([sims[(i, n, seed)]["value"] for seed in seeds]))
                                         for n in plugins}})
        table[kid] = {"name": kernel.name, "objective": at_search, "per_seed": dict(zip(map(str, spread_seeds),
                                                                                         per_seed, strict=True)),
                      "mean": float(np.mean(per_seed)),
                      "spread": float(np.std(per_seed, ddof=1)) if len(per_seed) > 1 else 0.0,
                      "parts": {**lat, **{n: [sims[(i, n, seed)]["value"] for seed in spread_seeds] for n in plugins}},
                      "member": found.get(kid)}
    optimum = table.pop("__optimum__")
    done.objective = optimum["objective"]
    done.evaluations = len(found_best["done"].points)
    done.dynamics = _dynamics(found_best, optimum, table, plugins, settings, seeds, spread_seeds, sim_count,
                              problem.names, objective, found)
    _provenance(done, fam, optimum, plugins, settings, seeds, found_best)
    return done


def _method(found) -> str:
    members_text = (f" and the {found['members_evaluated']} catalogue kernels the family contains"
                    if found["members_evaluated"] else "")
    return (f"scan of {found['scan']}{members_text} (common random numbers: every candidate from the same seeds); "
            f"then Nelder-Mead (scipy, bounds, unit box) from the {found['starts']} best scan points a tenth of the "
            "bounds apart, in lockstep batches; the optimum is the best point evaluated")


def _dynamics(found, optimum, table, plugins, settings, seeds, spread_seeds, sims, names, objective, members_found):
    history = [{"x": dict(zip(names, map(float, x), strict=True)), "objective": v, "parts": p}
               for x, v, p in zip(found["done"].points, found["done"].values, found["done"].parts, strict=True)]
    best_member = min(((kid, e) for kid, e in table.items() if e["member"] is not None),
                      key=lambda kv: kv[1]["objective"], default=(None, None))
    return {
        "objective_spread": optimum["spread"], "objective_mean": optimum["mean"],
        "objective_seeds": optimum["per_seed"],
        "objective_parts": optimum["parts"],
        "compare": {kid: e["objective"] for kid, e in table.items()},
        "compare_detail": table,
        "settings": {n: s for n, (_, s) in plugins.items()},
        "described": {n: p.describe(s) for n, (p, s) in plugins.items()},
        "seeds": list(seeds), "spread_seeds": list(spread_seeds), "budget": settings.budget, "time": settings.seconds,
        "workers": settings.workers, "scheduler": settings.scheduler,
        "members": members_found,
        "best_member": best_member[0],
        "search": {"scan": found["scan"], "scan_points": found["scan_points"],
                   "members_evaluated": found["members_evaluated"], "starts": found["starts"],
                   "agreed": found["agreed"], "local": found["local"], "wall_s": found["wall_s"]},
        "simulations": sims["n"], "simulation_seconds": sims["seconds"], "unstable": sims["unstable"],
        "seconds_per_simulation": float(np.median(sims["each"])) if sims["each"] else None,
        "seconds_per_simulation_note": "the median (the first run of a kernel in a process also compiles or loads "
                                       "its box loops and relaxes the start glass)",
        "history": history,
        "objective_name": objective.text,
    }


def simulations_text(plugins, seeds, spread) -> str:
    """The settings of the simulations, machine-readable (``name: key = value, ...; ...``), for the kernel file and
    the report's designed-kernel section (:mod:`kernelsym.report.designed` runs them again)."""
    parts = []
    for name, (_, s) in plugins.items():
        keys = [k for k in ("dim", "neighbours", "particles", "t_end") if k in s]
        parts.append(f"{name}: " + ", ".join(f"{k} = {s[k]:g}" for k in keys))
    return "; ".join(parts) + f"; seeds = {len(seeds)}, spread_seeds = {spread}"


def _provenance(done, fam, optimum, plugins, settings, seeds, found) -> None:
    """The kernel file's [design] table: the objective line says which simulations, at which settings."""
    from kernelsym.analysis import normalised

    described = "; ".join(p.describe(s) for p, s in plugins.values())
    seeds_text = f"seed{'s' if len(seeds) > 1 else ''} {', '.join(map(str, seeds))}"
    line = (f"{done.objective_name} = {optimum['objective']:.6e} ({described}; {seeds_text}); spread over "
            f"{len(optimum['per_seed'])} seeds {optimum['spread']:.2e}")
    compare = done.dynamics["compare"]
    if compare:
        line += "; compared: " + ", ".join(f"{kid} {v:.6e}" for kid, v in compare.items())
    prov = [(k, v) for k, v in done.bare.provenance if k not in ("objective", "search")]
    prov += [("objective", line),
             ("simulations", simulations_text(plugins, seeds, len(optimum["per_seed"]))),
             ("search", f"{done.search.method}; {found['agreed']} of {found['starts']} starts agreed; "
                        f"{len(found['done'].points)} evaluations")]
    done.bare = fam.kernel(done.values, done.bare.name, id=done.bare.id, provenance=tuple(prov))
    done.kernel = normalised(done.bare, 1)
