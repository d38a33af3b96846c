"""Benchmarks of the numeric layer, measured in one run and returned as data (the CLI prints them).

* ``generated_vs_handwritten``: time per evaluation of the generated w(q) over the hand-written numba
  version (below), for the B-spline (M4) and the Q-spline (M6): median of repeats of one loop over
  10^6 q values in random order, both compiled first and inlined into the same loop. The value is the
  worse of the two ratios; ``per_kernel`` holds both.
* ``criteria_all_kernels_s``: l1 and l2 of the ten Table 1 kernels on the default grid, compiled.
* ``naive_baseline_s``: the same with SymPy ``lambdify(q, w, "numpy")`` called per grid point per lattice
  term; measured on every grid point when that takes under ~30 s, else on a stated fraction of the
  alpha columns and scaled up (``naive_baseline_fraction`` < 1).
* ``cold_s`` / ``warm_s``: a fresh process running :func:`kernelsym.numeric.codegen.numeric` and the criteria
  for the ten kernels, with empty code and numba caches, then again with them filled; ``cli_all_*``
  likewise for ``kernelsym criteria --all`` (every catalogue kernel).
"""

from __future__ import annotations

import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from numba import njit


@njit(cache=True)
def m4_handwritten(q):
    """Cubic B-spline M4 (Monaghan & Lattanzio 1985), sigma_1 = 1 form, as a careful person writes it."""
    if q < 1.0:
        return 2.0 / 3.0 - q * q + 0.5 * q * q * q
    elif q < 2.0:
        t = 2.0 - q
        return t * t * t * (1.0 / 6.0)
    return 0.0


@njit(cache=True)
def m6_handwritten(q):
    """Quintic B-spline M6 (the paper's Q-spline), sigma_1 = 1/120."""
    a = 3.0 - q
    b = 2.0 - q
    c = 1.0 - q
    if q < 1.0:
        a2, b2, c2 = a * a, b * b, c * c
        return (a2 * a2 * a - 6.0 * b2 * b2 * b + 15.0 * c2 * c2 * c) * (1.0 / 120.0)
    elif q < 2.0:
        a2, b2 = a * a, b * b
        return (a2 * a2 * a - 6.0 * b2 * b2 * b) * (1.0 / 120.0)
    elif q < 3.0:
        a2 = a * a
        return a2 * a2 * a * (1.0 / 120.0)
    return 0.0


@njit
def _loop(f, qs):
    total = 0.0
    for i in range(qs.shape[0]):
        total += f(qs[i])
    return total


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def generated_vs_handwritten(evaluations: int = 10**6, repeats: int = 7) -> dict:
    """Median ns per evaluation of generated and hand-written M4 and M6 (and their ratio)."""
    from kernelsym import catalogue
    from kernelsym.numeric.codegen import numeric

    out = {}
    for kernel_id, hand, R in (("b-spline", m4_handwritten, 2.0), ("q-spline", m6_handwritten, 3.0)):
        generated = numeric(catalogue.get(kernel_id), 1).w
        qs = np.random.default_rng(0).uniform(0.0, 1.1 * R, evaluations)
        assert abs(_loop(generated, qs) - _loop(hand, qs)) <= 1e-9 * evaluations  # same function, compiled
        t_gen = _median_time(lambda f=generated, x=qs: _loop(f, x), repeats)
        t_hand = _median_time(lambda f=hand, x=qs: _loop(f, x), repeats)
        out[kernel_id] = {"generated_ns": 1e9 * t_gen / evaluations, "handwritten_ns": 1e9 * t_hand / evaluations,
                          "ratio": t_gen / t_hand}
    return out


def criteria_time(repeats: int = 7) -> tuple[float, float]:
    """(wall, CPU) median seconds for l1, l2 of the ten Table 1 kernels on the default grid, compiled."""
    from kernelsym import catalogue
    from kernelsym.numeric.criteria import criteria, grid

    g = grid()
    [criteria(k, g) for k in catalogue.TABLE1]
    wall = _median_time(lambda: [criteria(k, g) for k in catalogue.TABLE1], repeats)
    cpu = []
    for _ in range(repeats):
        start = time.process_time()
        [criteria(k, g) for k in catalogue.TABLE1]
        cpu.append(time.process_time() - start)
    return wall, float(np.median(cpu))


def _naive_columns(kernels, s, alphas) -> float:
    """Sum of all M and N values, evaluated point by point with lambdified numpy (the naive way)."""
    total = 0.0
    for w, dw, R in kernels:
        for a in alphas:
            for x in s:
                m = n = 0.0
                for k in range(math.ceil(x - R * a), math.floor(x + R * a) + 1):
                    r = abs(x - k) / a
                    m += float(w(r))
                    n += float(dw(r)) * (1.0 if x - k >= 0 else -1.0)
                total += m / a + n / a
    return total


def naive_baseline(budget_s: float = 30.0) -> dict:
    """The naive lambdify-per-point time, on every grid point or on a fraction of the alpha columns."""
    import sympy as sp

    from kernelsym import catalogue
    from kernelsym.analysis import sigma
    from kernelsym.numeric.codegen import numeric
    from kernelsym.numeric.criteria import _q_cut, grid
    from kernelsym.symbols import q

    g = grid()
    kernels = []
    for kernel in catalogue.TABLE1:
        sig = sigma(kernel, 1)
        branches = [(sig * d, q < p.hi) for d, p in zip(kernel.derivative(1), kernel.pieces, strict=True)]
        dw = sp.Piecewise(*branches, (0, True))
        kernels.append((sp.lambdify(q, sig * kernel.w, "numpy"), sp.lambdify(q, dw, "numpy"),
                        _q_cut(numeric(kernel, 1))))
    pilot = _median_time(lambda: _naive_columns(kernels, g.s, g.alpha[-1:]), 1)  # the widest column
    stride = max(1, math.ceil(pilot * g.n / budget_s))
    columns = g.alpha[::stride]
    measured = _median_time(lambda: _naive_columns(kernels, g.s, columns), 1)
    fraction = columns.size / g.n
    return {"naive_baseline_s": measured / fraction, "naive_baseline_measured_s": measured,
            "naive_baseline_fraction": fraction}


_CHILD = """
import time
start = time.perf_counter()
from kernelsym import catalogue
from kernelsym.numeric.codegen import numeric
from kernelsym.numeric.criteria import criteria
for k in catalogue.TABLE1:
    numeric(k, 1)
results = [criteria(k) for k in catalogue.TABLE1]
print(time.perf_counter() - start)
"""
_CLI = """
import sys
from kernelsym.cli.common import dispatch
sys.exit(dispatch("kernelsym", {"criteria": "kernelsym.cli.criteria"}, ["criteria", "--all"]))
"""


def _process_time(code: str, env: dict) -> tuple[float, float]:
    """(wall, CPU) seconds of a fresh Python process running ``code``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def cold_and_warm() -> dict:
    """Wall seconds of fresh processes, first with empty caches (cold) then with them filled (warm)."""
    root = str(Path(__file__).resolve().parents[1])
    out = {}
    for key, code in (("", _CHILD), ("cli_all_", _CLI)):
        with tempfile.TemporaryDirectory(prefix="kernelsym-bench-") as tmp:
            env = {**os.environ, "KERNELSYM_CACHE": f"{tmp}/codegen", "NUMBA_CACHE_DIR": f"{tmp}/numba",
                   "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)}
            for state in ("cold", "warm"):  # the first run fills the caches
                out[f"{key}{state}_s"], out[f"{key}{state}_cpu_s"] = _process_time(code, env)
    return out


def run(repeats: int = 7, evaluations: int = 10**6, naive_budget_s: float = 30.0) -> dict:
    """All the measurements above, as one dict (pinned keys, see the module docstring)."""
    from kernelsym.progress import say

    say("bench: generated vs hand-written kernels")
    per_kernel = generated_vs_handwritten(evaluations, repeats)
    say("bench: criteria of the ten Table 1 kernels")
    wall, cpu = criteria_time(repeats)
    say(f"bench: the naive lambdify baseline (up to {naive_budget_s:g} s)")
    naive = naive_baseline(naive_budget_s)
    say("bench: cold and warm starts in fresh processes")
    processes = cold_and_warm()
    return {
        "generated_vs_handwritten": max(v["ratio"] for v in per_kernel.values()),
        "per_kernel": per_kernel,
        "criteria_all_kernels_s": wall,
        "criteria_all_kernels_cpu_s": cpu,
        **naive,
        "speedup_vs_naive": naive["naive_baseline_s"] / wall,
        **processes,
        "repeats": repeats,
        "evaluations": evaluations,
        "machine": {"cpus": os.cpu_count(), "load_average_1min": os.getloadavg()[0]},
    }
