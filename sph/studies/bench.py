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
