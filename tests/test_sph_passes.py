"""The solver's passes and compiled time loop: against the reference, the Python loop, the yardstick; buffers."""

import ast
from pathlib import Path

import numpy as np
import pytest

from kernelsym import catalogue
from kernelsym.numeric.codegen import numeric
from sph.scenes import shocktube as scene
from sph.solver import passes, reference
from sph.solver.backends import Physics, make
from sph.solver.integrate import integrate
from sph.solver.particles import Particles
from sph.solver.truncation import cut_radius


def _scene(kernel="b-spline", particles=400, steps=20):
    """The paper scene after ``steps`` steps: a shock with approaching pairs (viscosity on)."""
    nk = numeric(catalogue.get(kernel), 1)
    params = scene.scaled({"particles": particles})
    cut = cut_radius(nk)
    p = scene.init_particles(params, cut)
    physics = Physics(params["h"], cut * params["h"], params["gamma"], 1.0, 1.0)
    integrate(p, make("numba", nk, physics, p.x.size), params["dt"], steps)
    return nk, p, physics, params


def _copy(p):
    q = Particles(p.x.copy(), p.v.copy(), p.e.copy(), p.m.copy(), p.rho_fixed.copy(), p.ids.copy(), p.lo, p.hi)
    q.rho, q.a, q.de = p.rho.copy(), p.a.copy(), p.de.copy()
    return q


def _relative(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


@pytest.mark.parametrize("kernel", ["b-spline", "gaussian", "quadric-1"])
def test_one_evaluation_agrees_with_the_reference_to_1e_13(kernel):
    """rho, a, de of the real particles, viscosity active: the all-pairs numpy sums to 1e-13 relative."""
    nk, p, physics, _ = _scene(kernel)
    assert np.any(np.diff(p.v[p.real]) < 0.0)  # a compression: approaching pairs exist
    fast, slow = _copy(p), _copy(p)
    make("numba", nk, physics, p.x.size)(fast)
    reference.derivatives(slow, nk, physics.h, physics.reach, physics.gamma, physics.alpha, physics.beta)
    for name in ("rho", "a", "de"):
        assert _relative(getattr(fast, name)[p.real], getattr(slow, name)[p.real]) <= 1e-13, name


def test_the_compiled_time_loop_is_the_python_loop_bit_for_bit():
    """integrate() with the numba backend runs advance_serial; hiding ``advance`` runs the Python loop."""
    nk, p, physics, params = _scene(steps=0)
    compiled, stepped = _copy(p), _copy(p)
    a = integrate(compiled, make("numba", nk, physics, p.x.size), params["dt"], 50)
    backend = make("numba", nk, physics, p.x.size)
    b = integrate(stepped, lambda q: backend(q), params["dt"], 50)
    assert (a.steps, a.pairs, a.impulse, a.heat, a.failure) == (b.steps, b.pairs, b.impulse, b.heat, b.failure)
    for name in ("x", "v", "e", "rho", "a", "de", "ids"):
        assert np.array_equal(getattr(compiled, name), getattr(stepped, name)), name


def test_widening_the_buffers_mid_run_changes_nothing(monkeypatch):
    """With no slack the buffers are replaced whenever the widest neighbour range grows (phase-1 resumes too):
    quadric-2 clumps, so this happens during the run; the result is bit-identical."""
    nk = numeric(catalogue.get("quadric-2"), 1)
    params = scene.scaled({"particles": 400})
    cut = cut_radius(nk)
    physics = Physics(params["h"], cut * params["h"], params["gamma"], 1.0, 1.0)
    runs = []
    for slack in (passes.SLACK, 0):
        monkeypatch.setattr(passes, "SLACK", slack)
        p = scene.init_particles(params, cut)
        backend = make("numba", nk, physics, p.x.size)
        outcome = integrate(p, backend, params["dt"], 60)
        runs.append((p, outcome, backend.widened))
    (p1, o1, w1), (p2, o2, w2) = runs
    assert w2 > w1 >= 1 and w2 >= 3
    assert o1 == o2 and o1.failure is not None  # quadric-2 leaves through the ghosts at step 51
    for name in ("x", "v", "e", "rho"):
        assert np.array_equal(getattr(p1, name), getattr(p2, name)), name


def test_the_yardstick_computes_the_same_physics():
    """The fixed-window loop of the benchmark gives the solver's rho, a, de (fastmath reorders: 1e-13)."""
    from sph.studies import yardstick as ys

    nk, p, physics, _ = _scene()
    backend = make("numba", nk, physics, p.x.size)
    backend(p)
    K = ys.window(p.x, p.lo, p.hi, physics.reach)
    x, v, e, m, rho = (ys.padded(a, K, value) for a, value in ((p.x, ys.FAR), (p.v, 0.0), (p.e, 0.0), (p.m, 0.0),
                                                              (p.rho_fixed, 1.0)))
    P, c, a, de = (np.zeros(x.size) for _ in range(4))
    ys.make(nk, K, False)(x, v, e, m, rho, P, c, a, de, p.lo, p.hi, physics.h, physics.reach, physics.gamma,
                          physics.alpha, physics.beta)
    shifted = slice(p.lo + K, p.hi + K)
    assert K == 17  # 16 neighbours on the dense side at h = 8 d, reach 2 h, plus one
    for name, theirs in (("rho", rho), ("a", a), ("de", de)):
        assert _relative(theirs[shifted], getattr(p, name)[p.real]) <= 1e-13, name


def test_the_kernel_specific_template_has_no_slices_and_no_array_library_calls():
    """What is compiled per kernel stays small: no slice, no numpy call but the unsigned-index casts."""
    tree = ast.parse(Path(passes.__file__).with_name("loops.py").read_text(encoding="utf-8"))
    assert not [n for n in ast.walk(tree) if isinstance(n, ast.Slice)]
    calls = {ast.unparse(n.func) for n in ast.walk(tree) if isinstance(n, ast.Call)}
    assert {c for c in calls if c.startswith("np.")} == {"np.uint64"}
    functions = [n.name for n in tree.body if isinstance(n, ast.FunctionDef)]
    assert functions == ["density_block", "force_block"]


def test_the_compiled_entry_points_are_keyed_by_every_solver_source():
    """numba re-validates a cached function by its own file only: the time loop and the driver carry a digest of
    every solver file they inline in their cache name (editing neighbours.py recompiles them)."""
    import hashlib

    from sph.solver.integrate import advancer

    folder = Path(passes.__file__).parent
    expected = hashlib.sha256(b"".join((folder / name).read_bytes() for name in
                                       ("passes.py", "neighbours.py", "eos.py", "integrate.py"))).hexdigest()
    assert passes.sources_digest() == expected
    for parallel in (False, True):
        for entry in (advancer(parallel), passes.driver(parallel)):
            assert entry.py_func.__qualname__.endswith("_" + expected[:16])
            assert entry._cache._impl._filename_base.startswith(entry.py_func.__module__.split(".")[-1] + "."
                                                                + entry.py_func.__qualname__)


@pytest.mark.parametrize(("kernel", "steps"), [("b-spline", 50), ("quadric-2", 60)])
def test_the_compiled_loop_in_chunks_of_one_step_changes_nothing(monkeypatch, kernel, steps):
    """The loop returns to Python every CHUNK particle-steps (signals); one step per call gives the same bits,
    the same pair count, impulse, heat and failure (quadric-2 leaves through the ghosts at step 51)."""
    from sph.solver import backends

    nk = numeric(catalogue.get(kernel), 1)
    params = scene.scaled({"particles": 400})
    cut = cut_radius(nk)
    physics = Physics(params["h"], cut * params["h"], params["gamma"], 1.0, 1.0)
    runs = []
    for chunk in (backends.CHUNK, 1):
        monkeypatch.setattr(backends, "CHUNK", chunk)
        p = scene.init_particles(params, cut)
        runs.append((p, integrate(p, make("numba", nk, physics, p.x.size), params["dt"], steps)))
    (p1, o1), (p2, o2) = runs
    assert o1 == o2 and (o1.failure is None) == (kernel == "b-spline")
    for name in ("x", "v", "e", "rho", "a", "de"):
        assert np.array_equal(getattr(p1, name), getattr(p2, name)), name
