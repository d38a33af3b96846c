"""Speed measurements of the solver, returned as data (the ``sph bench`` command prints them).

* ``speedup_vs_reference``: on the paper scene (N = 400, 50 steps) the reference backend's
  run time over the numba backend's (the same steps; medians of ``repeats`` runs).
* ``runs``: the scaled scene (:mod:`sph.scenes.shocktube`) at N = 400 ... 4 000 000 for a few steps,
  from t = 0; ns per pair and us per particle-step, with the library's default threads.
* ``parallel``: the largest case with 1 and with 2 threads (``numba.set_num_threads``).
* ``threads``: at ``yardstick_particles`` (default 400 000), full runs on 1 and on 2 threads.
* ``yardstick``: at the same N, one derivative evaluation of the solver (pair search, density,
  EOS, forces: what the pair loops do) against the hand-written fixed-window loop of
  :mod:`sph.studies.yardstick` on the same particle state (the scene after ``steps`` steps), on 1
  and 2 threads: ns per pair of each, their ratio, and how far their rho, a, de differ.
* ``compile``: the stages of :mod:`sph.studies.compile_time` in fresh interpreters with empty caches
  (``cold``), for a new kernel once the solver is cached (``new_kernel_run``), and ``warm``.
* ``load``: the machine's load averages (``os.getloadavg``) before and after.

A pair is an unordered pair (i, j) with r_ij < c h, counted once per derivative evaluation
(the leapfrog evaluates once at t = 0 and once per step; the density and force passes
count once). Compile time is excluded from run times and reported apart. The machine may
be shared: every figure is a median, and ``cpu_s`` (process CPU time) is given beside ``run_s``
(``cpu_s / run_s`` well below 1 on one thread means the process waited for a core).
"""

from __future__ import annotations

import os
import statistics
import time

import numpy as np

from sph.run import run_shocktube

SIZES = (400, 4_000, 40_000, 400_000, 4_000_000)
YARDSTICK_PARTICLES = 400_000


def _load() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def _median_run(kernel, repeats, **options) -> dict:
    """Median over ``repeats`` runs of the timing dict (run_s, cpu_s; pairs of the last run)."""
    timings = [run_shocktube(kernel, **options).to_json()["timing"] for _ in range(repeats)]
    run_s = statistics.median(t["run_s"] for t in timings)
    return {"run_s": run_s, "cpu_s": statistics.median(t["cpu_s"] for t in timings), "pairs": timings[-1]["pairs"],
            "compile_s": max(t["compile_s"] for t in timings)}


def _entry(n, steps, timing, threads) -> dict:
    return {"particles": n, "steps": steps, "run_s": timing["run_s"],
            "ns_per_pair": timing["run_s"] * 1e9 / timing["pairs"],
            "ns_per_particle_step": timing["run_s"] * 1e9 / (n * steps),
            "us_per_particle_step": timing["run_s"] * 1e6 / (n * steps), "threads": threads,
            "pairs": timing["pairs"], "cpu_s": timing["cpu_s"], "cpu_over_run": timing["cpu_s"] / timing["run_s"]}


def _timed(fn, repeats) -> tuple[float, float]:
    """Median wall and CPU seconds of ``fn()`` over ``repeats`` calls."""
    walls, cpus = [], []
    for _ in range(repeats):
        w, c = time.perf_counter(), time.process_time()
        fn()
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return statistics.median(walls), statistics.median(cpus)


def _state(kernel, n, steps, threads):
    """The scaled scene after ``steps`` steps (a shock with approaching pairs), its kernel, physics, backend."""
    import numba

    from kernelsym import catalogue
    from kernelsym.numeric.codegen import numeric
    from sph.scenes import shocktube as scene
    from sph.solver.backends import Physics, make
    from sph.solver.integrate import integrate
    from sph.solver.truncation import cut_radius

    nk = numeric(catalogue.get(kernel) if isinstance(kernel, str) else kernel, 1)
    params = scene.scaled({"particles": n})
    cut = cut_radius(nk)
    p = scene.init_particles(params, cut)
    physics = Physics(params["h"], cut * params["h"], params["gamma"], 1.0, 1.0)
    numba.set_num_threads(threads)
    derivatives = make("numba", nk, physics, p.x.size, threads > 1)
    integrate(p, derivatives, params["dt"], steps, threads > 1)
    return nk, p, physics, derivatives


def yardstick(kernel: str = "b-spline", particles: int = YARDSTICK_PARTICLES, steps: int = 5, repeats: int = 5,
              threads=(1, 2)) -> dict:
    """The solver's derivative evaluation against :mod:`sph.studies.yardstick` (see the module docstring)."""
    import numba

    from sph.studies import yardstick as ys

    saved = numba.get_num_threads()
    out = {"particles": particles, "steps_before": steps, "repeats": repeats}
    try:
        for t in (t for t in threads if t <= numba.config.NUMBA_NUM_THREADS):
            nk, p, physics, derivatives = _state(kernel, particles, steps, t)
            K = ys.window(p.x, p.lo, p.hi, physics.reach)
            arrays = [ys.padded(p.x, K, ys.FAR), ys.padded(p.v, K, 0.0), ys.padded(p.e, K, 0.0),
                      ys.padded(p.m, K, 0.0), ys.padded(p.rho_fixed, K, 1.0)]
            P, c, a, de = (np.zeros(p.x.size + 2 * K) for _ in range(4))
            evaluate = ys.make(nk, K, t > 1)
            args = (*arrays, P, c, a, de, p.lo, p.hi, physics.h, physics.reach, physics.gamma, physics.alpha,
                    physics.beta)
            evaluate(*args)  # compiles
            pairs = derivatives(p)
            real, shifted = slice(p.lo, p.hi), slice(p.lo + K, p.hi + K)
            diff = {name: float(np.max(np.abs(mine[real] - theirs[shifted])) / np.max(np.abs(mine[real])))
                    for name, mine, theirs in (("rho", p.rho, arrays[4]), ("a", p.a, a), ("de", p.de, de))}
            solver_s, solver_cpu = _timed(lambda: derivatives(p), repeats)  # noqa: B023
            yard_s, yard_cpu = _timed(lambda: evaluate(*args), repeats)  # noqa: B023
            out[f"{t}_thread" + ("s" if t > 1 else "")] = {
                "threads": t, "pairs": pairs, "window_K": K,
                "solver_ns_per_pair": solver_s * 1e9 / pairs, "yardstick_ns_per_pair": yard_s * 1e9 / pairs,
                "ratio": solver_s / yard_s, "cpu_ratio": solver_cpu / yard_cpu if yard_cpu > 0 else None,
                "solver_cpu_s": solver_cpu, "solver_run_s": solver_s,
                "yardstick_cpu_s": yard_cpu, "yardstick_run_s": yard_s, "max_relative_difference": diff}
    finally:
        numba.set_num_threads(saved)
    return out


def threads_runs(kernel: str, particles: int, steps: int, repeats: int) -> dict:
    """Full runs (:func:`sph.run.run_shocktube`) at ``particles`` on 1 and on 2 threads."""
    import numba

    out = {}
    for t in (1, 2):
        if t <= numba.config.NUMBA_NUM_THREADS:
            out[str(t)] = _entry(particles, steps, _median_run(kernel, repeats, particles=particles, steps=steps,
                                                               threads=t), t)
    return out


def measure(kernel="b-spline", steps: int = 5, max_particles: int | None = None, repeats: int = 3,
            sizes=SIZES, yardstick_particles: int | None = YARDSTICK_PARTICLES, compile_stages: bool = True) -> dict:
    """Every measurement (see the module docstring); pure data out.

    ``yardstick_particles=None`` leaves out ``threads`` and ``yardstick`` (capped by ``max_particles``);
    ``compile_stages=False`` leaves out ``compile`` (it takes fresh processes and empty caches).
    """
    import numba

    from kernelsym.progress import say
    from sph.run import SMALL

    load_before = _load()
    say("bench: compiling, then the paper scene with numba and with the reference backend")
    compile_s = run_shocktube(kernel, steps=1).to_json()["timing"]["compile_s"]
    numba_paper = _median_run(kernel, repeats)
    reference_paper = _median_run(kernel, repeats, backend="reference")
    sizes = [n for n in sizes if max_particles is None or n <= max_particles]
    most = numba.config.NUMBA_NUM_THREADS
    runs = []
    for n in sizes:
        threads = 1 if n < SMALL else most
        say(f"bench: N = {n} ({steps} steps x {repeats} runs)")
        runs.append(_entry(n, steps, _median_run(kernel, repeats, particles=n, steps=steps), threads))
    parallel = None
    if sizes and most >= 2:
        n = sizes[-1]
        say(f"bench: N = {n} with 1 and 2 threads")
        one = _median_run(kernel, repeats, particles=n, steps=steps, threads=1)
        two = _median_run(kernel, repeats, particles=n, steps=steps, threads=2)
        parallel = {"particles": n, "steps": steps, "run_s_1_thread": one["run_s"], "run_s_2_threads": two["run_s"],
                    "speedup": one["run_s"] / two["run_s"], "cpu_s_1_thread": one["cpu_s"],
                    "cpu_s_2_threads": two["cpu_s"]}
    n_yard = yardstick_particles
    if n_yard is not None and max_particles is not None:
        n_yard = min(n_yard, max_particles)
    data = {
        "kernel": getattr(kernel, "id", kernel),
        "speedup_vs_reference": reference_paper["run_s"] / numba_paper["run_s"],
        "paper": {"particles": 400, "steps": 50, "numba_run_s": numba_paper["run_s"],
                  "reference_run_s": reference_paper["run_s"], "pairs": numba_paper["pairs"],
                  "numba_ns_per_pair": numba_paper["run_s"] * 1e9 / numba_paper["pairs"],
                  "numba_us_per_particle_step": numba_paper["run_s"] * 1e6 / (400 * 50),
                  "numba_cpu_s": numba_paper["cpu_s"]},
        "runs": runs,
        "parallel": parallel,
        "parallel_speedup": None if parallel is None else parallel["speedup"],
        "compile_s": compile_s,
        "repeats": repeats,
        "max_threads": most,
        "threads": None if n_yard is None else threads_runs(kernel, n_yard, steps, repeats),
        "yardstick": None if n_yard is None else yardstick(kernel, n_yard, steps, max(repeats, 5)),
    }
    if compile_stages:
        from kernelsym import catalogue
        from sph.studies import compile_time

        first = data["kernel"] if data["kernel"] in catalogue.ids() else "b-spline"  # fresh processes: by id
        data["compile"] = compile_time.measure(first, "q-spline" if first != "q-spline" else "b-spline", repeats)
    data["load"] = {"before": load_before, "after": _load(), "cpu_count": os.cpu_count()}
    return data


# -- the 2D/3D box (sph bench --dim 2|3) ---------------------------------------------------------------------------

BOX_SIZES = (10_000, 100_000, 1_000_000)
BOX_ALPHAS = (1.0, 1.3, 1.6, 2.0)
BOX_YARDSTICK_PARTICLES = 100_000


def _box_scene(nk, dim: int, n: int, alpha: float, seed: int = 1):
    """The lattice box of about n particles (square/sc), displaced by 0.01 d at random, moving at 0.01 c."""
    from sph.scenes import boxlattice

    params = boxlattice.check({**boxlattice.LATTICE_PARAMS, "dim": dim, "particles": n, "alpha": alpha}, n)
    rng = np.random.default_rng(seed)
    p = boxlattice.state(params, 0.01 * rng.standard_normal((params["particles"], dim)), 2.5)
    p.v[:] = 0.01 * rng.standard_normal(p.v.shape)
    return params, p


def _box_solver(nk, params, threads: int, skin: float | None = None):
    import numba

    from sph.solver.box import SKIN, make
    from sph.solver.truncation import cut_radius

    numba.set_num_threads(threads)
    h = params["alpha"]
    return make("numba", nk, params["lengths"], h, cut_radius(nk) * h, params["gamma"], params["particles"],
                threads > 1, SKIN if skin is None else skin)


def _rebuilt(solver, p):
    """One evaluation that builds the neighbour lists afresh (as after a move of more than the skin allows)."""
    from sph.solver.box import WORK

    solver.work[WORK.index("meta")][0] = 0
    return solver(p)


def _candidates(solver) -> float:
    """Distance tests of one build of the (half) neighbour lists: every particle against the particles after it
    in cell order in the (2 SPAN + 1)^D cells around its own, each cell under every offset it comes in with."""
    from sph.solver.box import WORK, neighbour_table

    occupancy = np.diff(solver.work[WORK.index("start")]).astype(float)
    around, _ = neighbour_table(solver.ncell, solver.lengths)
    own = np.arange(len(occupancy))[:, None]
    tests = np.where(around > own, occupancy[:, None] * occupancy[around],
                     np.where(around == own, occupancy[:, None] * (occupancy[:, None] - 1) / 2, 0.0))
    return float(np.sum(tests))


def box_run(nk, dim: int, n: int, alpha: float, threads: int, steps: int, repeats: int) -> dict:
    """Full time steps of the box (the compiled loop) at about n particles: us per particle-step, ns per pair,
    the binning's share of an evaluation and the distance tests per pair."""
    from sph.solver.box import WORK

    params, p = _box_scene(nk, dim, n, alpha)
    solver = _box_solver(nk, params, threads)
    x0 = p.x.copy()
    none = np.zeros((0, len(p.x), dim))
    solver.advance(p, 0.01, 1, x0, none)  # compiles / loads, and fills the buffers
    walls, cpus, pairs, builds = [], [], 0, []
    for _ in range(repeats):
        before = solver.builds
        w, c = time.perf_counter(), time.process_time()
        outcome, _ = solver.advance(p, 0.01, steps, x0, none)
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
        pairs = outcome.pairs
        builds.append(solver.builds - before)
    run_s = statistics.median(walls)
    evaluations = steps + 1  # the loop evaluates once at its start
    module, work = solver.module, dict(zip(WORK, solver.work, strict=True))
    binning, _ = _timed(lambda: (module.bin_cells(p.x, solver.lengths, solver.ncell, work["cell"], work["count"],
                                                  work["start"], work["order"]),
                                 module.gather(p.x, p.v, p.e, p.m, work["order"], work["xs"], work["vs"],
                                               work["es"], work["ms"])), repeats)
    _rebuilt(solver, p)
    rebuild, _ = _timed(lambda: module.rebuild(p.x, p.v, p.e, p.m, solver.work, solver.near, solver.lengths,
                                               solver.ncell, solver.radius), repeats)
    one, _ = _timed(lambda: solver(p), repeats)
    n = params["particles"]
    per_evaluation = statistics.median(builds) / evaluations
    return {"particles": n, "dim": dim, "alpha": alpha, "threads": threads, "steps": steps,
            "neighbours": pairs / evaluations * 2 / n, "run_s": run_s, "cpu_s": statistics.median(cpus),
            "ns_per_pair": run_s * 1e9 / pairs, "us_per_particle_step": run_s * 1e6 / (n * evaluations),
            "cpu_us_per_particle_step": statistics.median(cpus) * 1e6 / (n * evaluations),
            "cpu_over_run": statistics.median(cpus) / run_s,
            "binning_share": binning / (one + rebuild),
            "distance_tests_per_pair": _candidates(solver) / (pairs / evaluations),
            "list_entries_per_pair": float(np.sum(work["listed"])) / (pairs / evaluations),
            "builds": statistics.median(builds), "rebuild_s": rebuild,
            "search_share_rebuilt": rebuild / (one + rebuild),
            "search_share": rebuild * per_evaluation / (one + rebuild * per_evaluation),
            "evaluation_s": one}


def box_yardstick(nk, dim: int, n: int, threads: int, repeats: int) -> dict:
    """One evaluation of the solver against :mod:`sph.studies.boxyardstick` on the same state (M4 only)."""
    from sph.studies import boxyardstick

    params, p = _box_scene(nk, dim, n, 1.3)
    solver = _box_solver(nk, params, threads)
    pairs, _ = solver(p)
    evaluate = boxyardstick.make(dim, threads > 1)
    rho, acc, de = np.empty_like(p.rho), np.empty_like(p.a), np.empty_like(p.de)
    from sph.solver.box import cells, neighbour_table

    ncell = cells(solver.lengths, solver.reach)  # the yardstick's own cells, of side >= c h (no skin)
    around, shift = neighbour_table(ncell, solver.lengths)
    args = (p.x, p.v, p.e, p.m, rho, acc, de, solver.lengths, ncell, around, shift, solver.h, solver.gamma)
    yard_pairs = evaluate(*args)  # compiles
    diff = {name: float(np.max(np.abs(mine - theirs)) / np.max(np.abs(mine)))
            for name, mine, theirs in (("rho", p.rho, rho), ("a", p.a, acc), ("de", p.de, de))}
    solver_s, solver_cpu = _timed(lambda: solver(p), repeats)
    yard_s, yard_cpu = _timed(lambda: evaluate(*args), repeats)
    built_s, built_cpu = _timed(lambda: _rebuilt(solver, p), repeats)
    return {"particles": params["particles"], "threads": threads, "pairs": pairs, "yardstick_pairs": int(yard_pairs),
            "solver_ns_per_pair": solver_s * 1e9 / pairs, "yardstick_ns_per_pair": yard_s * 1e9 / pairs,
            "ratio": solver_s / yard_s, "cpu_ratio": solver_cpu / yard_cpu if yard_cpu > 0 else None,
            "rebuilt_ns_per_pair": built_s * 1e9 / pairs, "rebuilt_ratio": built_s / yard_s,
            "rebuilt_cpu_ratio": built_cpu / yard_cpu if yard_cpu > 0 else None,
            "max_relative_difference": diff}


def measure_box(kernel="b-spline", dim: int = 3, steps: int = 3, max_particles: int | None = None,
                repeats: int = 3, sizes=BOX_SIZES, alphas=BOX_ALPHAS,
                yardstick_particles: int | None = BOX_YARDSTICK_PARTICLES) -> dict:
    """``sph bench --dim 2|3``: the box solver's speed (pure data).

    * ``runs``: N = 1e4, 1e5, 1e6 (square/sc lattice at alpha = 1.3) on 1 and 2 threads: us per particle-step
      (wall, and ``cpu_us_per_particle_step`` from the process's CPU time: on a loaded machine the wall figure is
      the wait for a core), ns per pair, the binning's share of an evaluation (the rest of the neighbour search
      is the distance tests inside the pair loops: ``distance_tests_per_pair`` of them per pair within reach);
    * ``scaling_n``: us per particle-step at the largest N over the smallest (fixed neighbour number: 1 = linear);
    * ``neighbours``: at N = 1e5, alpha = 1.0 ... 2.0 (the neighbour number) on the default threads;
    * ``yardstick``: one evaluation against the hand-written M4 cell-list loop (:mod:`sph.studies.boxyardstick`)
      on 1 and 2 threads (only for the b-spline);
    * ``load``: the machine's load averages before and after.
    """
    import numba

    from kernelsym.progress import say
    from sph.studies.boxstudy import numeric_kernel

    load_before = _load()
    nk = numeric_kernel(kernel, dim)
    most = min(2, numba.config.NUMBA_NUM_THREADS)
    sizes = [n for n in sizes if max_particles is None or n <= max_particles]
    runs = []
    for n in sizes:
        for t in sorted({1, most}):
            say(f"bench: {dim}D box, N = {n}, {t} thread(s), {steps} steps x {repeats}")
            runs.append(box_run(nk, dim, n, 1.3, t, steps, repeats))
    scaling = None
    if len(sizes) >= 2:
        first = [r for r in runs if r["particles"] == runs[0]["particles"] and r["threads"] == most][0]
        last = [r for r in runs if r["particles"] == runs[-1]["particles"] and r["threads"] == most][0]
        scaling = {"from": first["particles"], "to": last["particles"],
                   "us_per_particle_step_ratio": last["us_per_particle_step"] / first["us_per_particle_step"]}
    n_mid = min(BOX_YARDSTICK_PARTICLES, max_particles or BOX_YARDSTICK_PARTICLES)
    neighbours = []
    for alpha in alphas:
        say(f"bench: {dim}D box, N = {n_mid}, alpha = {alpha}")
        neighbours.append(box_run(nk, dim, n_mid, alpha, most, steps, repeats))
    yard = None
    if yardstick_particles is not None and nk.kernel_id == "b-spline":
        n_yard = min(yardstick_particles, max_particles or yardstick_particles)
        yard = {}
        for t in sorted({1, most}):
            say(f"bench: {dim}D box against the hand-written yardstick, N = {n_yard}, {t} thread(s)")
            yard[f"{t}_thread" + ("s" if t > 1 else "")] = box_yardstick(nk, dim, n_yard, t, max(repeats, 3))
    from sph.solver.box import SKIN, bytes_per_particle
    from sph.solver.boxloops import KEEP

    return {"kernel": nk.kernel_id, "dim": dim, "runs": runs, "scaling_n": scaling, "neighbours": neighbours,
            "yardstick": yard, "repeats": repeats, "steps": steps,
            "memory_per_particle_bytes": bytes_per_particle(dim), "skin": SKIN, "keep": KEEP,
            "load": {"before": load_before, "after": _load(), "cpu_count": os.cpu_count()}}
