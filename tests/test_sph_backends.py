"""The numba pair loops against the numpy all-pairs reference, and serial against threaded."""

from functools import cache

import numpy as np
import pytest

from sph.run import run_shocktube

FIELDS = ("x", "rho", "v", "e", "p")


@cache
def paper(backend, boundary="ghost", kernel="b-spline"):
    return run_shocktube(kernel, backend=backend, boundary=boundary)


def relative(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@pytest.mark.parametrize(("kernel", "boundary"), [("b-spline", "ghost"), ("b-spline", "none"), ("gaussian", "ghost")])
def test_numba_agrees_with_the_reference_after_50_steps(kernel, boundary):
    fast, slow = paper("numba", boundary, kernel), paper("reference", boundary, kernel)
    assert fast.status == slow.status == "ok"
    for name in FIELDS:
        assert relative(getattr(fast, name), getattr(slow, name)) <= 1e-12, name
    # the same pairs (up to those exactly at r = c h on the lattice: round-off decides them)
    assert abs(fast.summary["timing"]["pairs"] - slow.summary["timing"]["pairs"]) <= 51


def test_block_halos_agree_with_the_reference():
    """N = 1250: two blocks of the pair loops, so pairs crossing a block end go through a halo."""
    fast = run_shocktube("b-spline", particles=1250, steps=10)
    slow = run_shocktube("b-spline", particles=1250, steps=10, backend="reference")
    for name in FIELDS:
        assert relative(getattr(fast, name), getattr(slow, name)) <= 1e-12, name


def test_threads_do_not_change_the_result():
    """Fixed blocks: 1 or 2 threads give bit-identical results (deterministic output)."""
    one = run_shocktube("b-spline", particles=2500, steps=5, threads=1)
    two = run_shocktube("b-spline", particles=2500, steps=5, threads=2)
    assert two.summary["threads"] == 2
    for name in FIELDS:
        assert np.array_equal(getattr(one, name), getattr(two, name)), name
    assert one.summary["timing"]["pairs"] == two.summary["timing"]["pairs"]


def test_parallel_backend_starts_the_thread_pool_itself():
    """A fresh process calling the cached parallel passes directly (no set_num_threads first)."""
    import subprocess
    import sys

    code = """
from kernelsym import catalogue
from kernelsym.numeric.codegen import numeric
from sph.solver import backends
from sph.scenes import shocktube as scene
params = scene.scaled({})
p = scene.init_particles(params, 2.0)
physics = backends.Physics(params["h"], 2 * params["h"], 1.4, 1.0, 1.0)
d = backends.make("numba", numeric(catalogue.get("b-spline"), 1), physics, p.x.size, parallel=True)
print(d(p))
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert int(done.stdout.split()[-1]) == 5239
