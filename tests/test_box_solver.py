"""The 2D/3D periodic box solver (sph.solver.box): the cell-list loops against the all-pairs reference, threads,
conservation, the box's limits."""

from __future__ import annotations

import numpy as np
import pytest

from kernelsym import catalogue
from kernelsym.errors import KernelError
from kernelsym.numeric.codegen import numeric
from sph.solver.box import BoxState, bytes_per_particle, cells, make, neighbour_table


def _state(dim, n1, seed=1, jitter=0.05):
    grid = np.stack(np.meshgrid(*[np.arange(n1) + 0.5] * dim, indexing="ij"), -1).reshape(-1, dim)
    rng = np.random.default_rng(seed)
    lengths = np.full(dim, float(n1))
    x = np.mod(grid + jitter * rng.standard_normal(grid.shape), lengths)
    return BoxState(x=x, v=0.01 * rng.standard_normal(grid.shape), e=1 + 0.01 * rng.standard_normal(len(grid)),
                    m=1 + 0.1 * rng.random(len(grid)), lengths=lengths)


def _copy(p):
    return BoxState(p.x.copy(), p.v.copy(), p.e.copy(), p.m.copy(), p.lengths.copy())


@pytest.mark.parametrize("dim,kernel_id,n1,alpha", [
    (3, "b-spline", 8, 1.3),         # 3 cells per axis
    (3, "b-spline", 6, 1.3),         # 2 cells per axis: one cell under two of the three offsets
    (3, "wendland-c4-3d", 7, 1.5),   # 2 cells
    (3, "b-spline", 11, 1.0),        # 5 cells: every one of the 27 is distinct
    (2, "b-spline", 12, 1.5),
    (2, "wendland-c4-3d", 7, 1.3),   # 2 cells per axis in 2D
])
def test_cell_lists_agree_with_all_pairs(dim, kernel_id, n1, alpha):
    """rho, a and de of every particle to 1e-12 relative (of the largest |value|), the pair count and the
    smallest pair distance exactly: the minimum image and the cells' offsets find every pair once."""
    nk = numeric(catalogue.get(kernel_id), dim)
    p = _state(dim, n1)
    reach = nk.support * alpha
    out = {}
    for backend in ("numba", "reference"):
        q = _copy(p)
        out[backend] = (q, make(backend, nk, q.lengths, alpha, reach, 1.4, len(q.x))(q))
    (a, (pairs_a, near_a)), (b, (pairs_b, near_b)) = out["numba"], out["reference"]
    assert pairs_a == pairs_b > len(p.x) and near_a == pytest.approx(near_b, rel=1e-14)
    for name in ("rho", "a", "de"):
        mine, ref = getattr(a, name), getattr(b, name)
        assert np.max(np.abs(mine - ref)) <= 1e-12 * np.max(np.abs(ref)), name


def test_neighbour_table_offsets():
    around, shift = neighbour_table(np.array([3, 1]), np.array([6.0, 2.0]), span=1)
    assert around.shape == (3, 9) and shift.shape == (3, 9, 2)
    # cell 0 (the first of three along x, the only one along y): its left neighbour is cell 2 one box to the left
    assert around[0, 0] == 2 and list(shift[0, 0]) == [-6.0, -2.0]
    assert sorted(set(around[1])) == [0, 1, 2] and np.all(shift[1, 3:6, 0] == 0)
    around, shift = neighbour_table(np.array([2, 6]), np.array([4.0, 12.0]), span=2)  # 25 cells, x under 5 offsets
    assert around.shape == (12, 25) and len({(a, tuple(s)) for a, s in zip(around[0], shift[0], strict=True)}) == 25


def test_box_too_small_is_refused():
    with pytest.raises(KernelError, match="wider than twice"):
        cells([5.0, 8.0], 2.6)
    assert list(cells([8.0, 5.3], 2.6)) == [3, 2]


def test_threads_give_identical_results():
    nk = numeric(catalogue.get("b-spline"), 3)
    p = _state(3, 8)
    runs = []
    for parallel in (False, True):
        q = _copy(p)
        solver = make("numba", nk, q.lengths, 1.3, 2.6, 1.4, len(q.x), parallel)
        outcome, record = solver.advance(q, 0.05, 5, p.x.copy(), np.zeros((0, len(q.x), 3)))
        runs.append((q, outcome, record))
    (a, oa, ra), (b, ob, rb) = runs
    assert oa == ob and np.array_equal(ra, rb, equal_nan=True)
    assert all(np.array_equal(getattr(a, name), getattr(b, name)) for name in ("x", "v", "e", "rho", "a", "de"))


def test_time_loop_matches_the_reference_and_conserves():
    """The compiled leapfrog and the reference stepped from Python follow one trajectory (to round-off grown over
    20 steps); momentum is conserved to round-off and energy to the scheme's O(dt^2)."""
    nk = numeric(catalogue.get("b-spline"), 2)
    p = _state(2, 10, jitter=0.1)
    p.v[:] = 0.1 * np.random.default_rng(2).standard_normal(p.v.shape)
    x0 = p.x.copy()
    out = []
    for backend in ("numba", "reference"):
        q = _copy(p)
        solver = make(backend, nk, q.lengths, 1.3, 2.6, 1.4, len(q.x))
        solver(q)
        energy0 = np.sum(q.m * (0.5 * np.sum(q.v**2, axis=1) + q.e))
        outcome, record = solver.advance(q, 0.02, 20, x0, (q.v * 0).reshape(1, -1, 2))
        out.append((q, outcome, record, energy0))
    (a, oa, ra, e0), (b, ob, rb, _) = out
    assert oa.steps == ob.steps == 20 and oa.failure is None and oa.pairs == ob.pairs
    assert np.max(np.abs(a.x - b.x)) < 1e-12 and np.max(np.abs(ra[:, -2:] - rb[:, -2:])) < 1e-12
    momentum = np.sum(a.m[:, None] * a.v, axis=0) - np.sum(p.m[:, None] * p.v, axis=0)
    assert np.max(np.abs(momentum)) < 1e-13
    energy = np.sum(a.m * (0.5 * np.sum(a.v**2, axis=1) + a.e))
    assert abs(energy / e0 - 1) < 1e-6


def test_failure_is_reported_not_a_nan():
    nk = numeric(catalogue.get("b-spline"), 2)
    p = _state(2, 8)
    p.e[5] = -1.0  # a negative pressure: c = NaN, the check names the particle
    solver = make("numba", nk, p.lengths, 1.3, 2.6, 1.4, len(p.x))
    outcome, _ = solver.advance(p, 0.01, 3, p.x.copy(), np.zeros((0, len(p.x), 2)))
    assert outcome.failure is not None and outcome.failure["particle"] == 5 and outcome.steps == 0


def test_memory_per_particle_is_stated():
    assert bytes_per_particle(3) > bytes_per_particle(2) > 100
    assert bytes_per_particle(3) < 1000


@pytest.mark.parametrize("dim,n1,slots", [(2, 12, 5), (2, 12, 0), (3, 8, 5), (3, 8, 0)])
def test_overflowing_neighbour_lists_give_the_same_bits(dim, n1, slots):
    """A particle with more neighbours than its list holds is searched again in the force pass: rho, a and
    de are bit for bit those of lists that hold every neighbour (lists of 5 and of 0 entries)."""
    nk = numeric(catalogue.get("b-spline"), dim)
    p = _state(dim, n1)
    out = []
    for short in (False, True):
        q = _copy(p)
        solver = make("numba", nk, q.lengths, 1.3, 2.6, 1.4, len(q.x))
        if short:
            solver.near = np.empty((len(q.x), slots), np.int32)
        out.append((q, solver(q)))
    (a, ra), (b, rb) = out
    assert ra == rb
    assert all(np.array_equal(getattr(a, name), getattr(b, name)) for name in ("rho", "a", "de"))


@pytest.mark.parametrize("dim,n1", [(2, 10), (3, 6)])
def test_lists_built_again_follow_the_reference(dim, n1):
    """Particles fast enough that the neighbour lists are built again several times in the run (and cross the
    box): the trajectory, the pair counts and the closest pairs are the all-pairs reference's to round-off, and
    lists built at every step (skin 0) give the same pairs."""
    nk = numeric(catalogue.get("b-spline"), dim)
    p = _state(dim, n1, jitter=0.1)
    p.v[:] = 0.6 * np.random.default_rng(3).standard_normal(p.v.shape)
    x0 = p.x.copy()
    out = {}
    for name, backend, skin in (("lists", "numba", 0.1), ("every step", "numba", 0.0), ("reference", "reference", 0.1)):
        q = _copy(p)
        solver = make(backend, nk, q.lengths, 1.3, 2.6, 1.4, len(q.x), skin=skin)
        outcome, record = solver.advance(q, 0.02, 24, x0, np.zeros((0, len(q.x), dim)))
        out[name] = (q, outcome, record, getattr(solver, "builds", None))
    (a, oa, ra, builds), (c, oc, rc, every), (b, ob, rb, _) = out["lists"], out["every step"], out["reference"]
    assert 3 <= builds < 25 and every == 25  # the first evaluation and the 24 steps
    assert oa.steps == ob.steps == 24 and oa.failure is None and oa.pairs == ob.pairs == oc.pairs
    assert np.max(np.abs(a.x - b.x)) < 1e-11 and np.max(np.abs(c.x - b.x)) < 1e-11
    assert np.max(np.abs(ra[:, -1] - rb[:, -1])) < 1e-11 and np.max(np.abs(rc[:, -1] - rb[:, -1])) < 1e-11
