"""Speed measurements of the solver, returned as data (the ``sph bench`` command prints them).

* ``speedup_vs_reference``: on the paper scene (N = 400, 50 steps) the reference backend's
  run time over the numba backend's (the same steps; medians of ``repeats`` runs).
* ``runs``: the scaled scene (:mod:`sph.scenes.shocktube`) at N = 400 ... 4 000 000 for a few steps,
  from t = 0; ns per pair and per particle-step, with the library's default threads.
* ``parallel``: the largest case with 1 and with 2 threads (``numba.set_num_threads``).

A pair is an unordered pair (i, j) with r_ij < c h, counted once per derivative evaluation
(the leapfrog evaluates once at t = 0 and once per step; the density and force passes
count once). Compile time is excluded from run times and reported apart. The machine may
be shared: every figure is a median, and ``cpu_s`` (process CPU time) is given beside ``run_s``.
"""

from __future__ import annotations

import statistics

from sph.run import run_shocktube

SIZES = (400, 4_000, 40_000, 400_000, 4_000_000)


def _median_run(kernel, repeats, **options) -> dict:
    """Median over ``repeats`` runs of the timing dict (run_s, cpu_s; pairs of the last run)."""
    timings = [run_shocktube(kernel, **options).to_json()["timing"] for _ in range(repeats)]
    run_s = statistics.median(t["run_s"] for t in timings)
    return {"run_s": run_s, "cpu_s": statistics.median(t["cpu_s"] for t in timings), "pairs": timings[-1]["pairs"],
            "compile_s": max(t["compile_s"] for t in timings)}


def _entry(n, steps, timing, threads) -> dict:
    return {"particles": n, "steps": steps, "run_s": timing["run_s"],
            "ns_per_pair": timing["run_s"] * 1e9 / timing["pairs"],
            "ns_per_particle_step": timing["run_s"] * 1e9 / (n * steps), "threads": threads,
            "pairs": timing["pairs"], "cpu_s": timing["cpu_s"]}


def measure(kernel: str = "b-spline", steps: int = 5, max_particles: int | None = None, repeats: int = 3,
            sizes=SIZES) -> dict:
    """Every measurement in one process (see the module docstring); pure data out."""
    import numba

    from sph.run import SMALL

    compile_s = run_shocktube(kernel, steps=1).to_json()["timing"]["compile_s"]
    numba_paper = _median_run(kernel, repeats)
    reference_paper = _median_run(kernel, repeats, backend="reference")
    sizes = [n for n in sizes if max_particles is None or n <= max_particles]
    most = numba.config.NUMBA_NUM_THREADS
    runs = []
    for n in sizes:
        threads = 1 if n < SMALL else most
        runs.append(_entry(n, steps, _median_run(kernel, repeats, particles=n, steps=steps), threads))
    parallel = None
    if sizes and most >= 2:
        n = sizes[-1]
        one = _median_run(kernel, repeats, particles=n, steps=steps, threads=1)
        two = _median_run(kernel, repeats, particles=n, steps=steps, threads=2)
        parallel = {"particles": n, "steps": steps, "run_s_1_thread": one["run_s"], "run_s_2_threads": two["run_s"],
                    "speedup": one["run_s"] / two["run_s"], "cpu_s_1_thread": one["cpu_s"],
                    "cpu_s_2_threads": two["cpu_s"]}
    return {
        "kernel": getattr(kernel, "id", kernel),
        "speedup_vs_reference": reference_paper["run_s"] / numba_paper["run_s"],
        "paper": {"particles": 400, "steps": 50, "numba_run_s": numba_paper["run_s"],
                  "reference_run_s": reference_paper["run_s"], "pairs": numba_paper["pairs"],
                  "numba_ns_per_pair": numba_paper["run_s"] * 1e9 / numba_paper["pairs"]},
        "runs": runs,
        "parallel": parallel,
        "parallel_speedup": None if parallel is None else parallel["speedup"],
        "compile_s": compile_s,
        "repeats": repeats,
        "max_threads": most,
    }
