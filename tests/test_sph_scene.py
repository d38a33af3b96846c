"""The shock-tube scene (paper Sect. 5) and the sorted-sweep neighbour search."""

import math

import numpy as np
import pytest

from kernelsym.errors import KernelError
from sph.scenes import shocktube as scene
from sph.solver import neighbours


def test_paper_scene_as_printed():
    params = scene.scaled({})
    p = scene.init_particles(params, cut=2.0)
    x, real = p.x, p.real
    xs = x[real]
    assert xs.size == 400
    left, right = xs[xs <= 0], xs[xs > 0]
    assert left.size == 320 and right.size == 80
    assert np.allclose(np.diff(left), 0.001875, rtol=0, atol=1e-15)
    assert np.allclose(np.diff(right), 0.0075, rtol=0, atol=1e-15)
    # cell-centred: the cells m/rho tile [-0.6, 0.6] and meet at x = 0
    assert left[0] == pytest.approx(-0.6 + 0.001875 / 2, abs=1e-15) and left[-1] == pytest.approx(-0.001875 / 2)
    assert right[0] == pytest.approx(0.0075 / 2) and right[-1] == pytest.approx(0.6 - 0.0075 / 2)
    assert np.all(p.m == 0.001875) and params["h"] == 0.015 and params["dt"] == 0.003
    e, rho = p.e[real], p.rho_fixed[real]
    assert np.all(e[xs <= 0] == 2.5) and np.all(rho[xs <= 0] == 1.0)
    assert np.all(e[xs > 0] == 1.795) and np.all(rho[xs > 0] == 0.25)
    (rl, ul, pl), (rr, ur, pr) = scene.initial_states(params)
    assert (rl, ul, pl) == (1.0, 0.0, pytest.approx(1.0)) and (rr, ur) == (0.25, 0.0)
    assert pr == pytest.approx(0.1795, rel=1e-15)


def test_edge_placement_ends_the_left_column_at_zero():
    p = scene.init_particles(scene.scaled({"placement": "edge"}), cut=2.0)
    xs = p.x[p.real]
    assert xs[319] == 0.0 and xs[320] == pytest.approx(0.0075) and xs[-1] == pytest.approx(0.6)


@pytest.mark.parametrize("cut", [2.0, 3.0])
def test_ghosts_cover_the_support_and_hold_the_initial_state(cut):
    params = scene.scaled({})
    p = scene.init_particles(params, cut=cut)
    reach = cut * params["h"]
    assert p.x[0] <= p.x[p.lo] - reach and p.x[-1] >= p.x[p.hi - 1] + reach
    assert np.all(np.diff(p.x) > 0)
    assert np.all(p.ids[: p.lo] == -1) and np.all(p.ids[p.hi:] == -1)
    assert np.all(p.rho_fixed[: p.lo] == 1.0) and np.all(p.rho_fixed[p.hi:] == 0.25)
    assert np.allclose(np.diff(p.x[: p.lo + 1]), 0.001875) and np.allclose(np.diff(p.x[p.hi - 1:]), 0.0075)
    none = scene.init_particles(scene.scaled({"boundary": "none"}), cut=cut)
    assert none.lo == 0 and none.hi == none.x.size == 400


def test_particles_scale_the_scene():
    params = scene.scaled({"particles": 4000})
    assert params["h"] == pytest.approx(0.0015) and params["dt"] == pytest.approx(0.0003)
    assert params["mass"] == pytest.approx(0.0001875)
    n_left, n_right, d_left, d_right = scene.spacings(params)
    assert (n_left, n_right) == (3200, 800) and d_left == pytest.approx(0.0001875) and d_right == pytest.approx(0.00075)
    assert scene.scaled({"particles": 4000, "h": 0.01})["h"] == 0.01


@pytest.mark.parametrize("bad", [{"particles": 7}, {"particles": 0}, {"particles": -5}, {"particles": 2.5},
                                 {"h": 0.0}, {"dt": -1.0}, {"dt": math.nan}, {"h": math.inf},
                                 {"placement": "x"}, {"boundary": "wall"}])
def test_bad_scene_parameters(bad):
    with pytest.raises(KernelError):
        scene.scaled(bad)


def test_pair_ends_matches_all_pairs():
    rng = np.random.default_rng(1)
    x = np.sort(rng.uniform(-1, 1, 300))
    lo, hi, reach = 20, 280, 0.05
    end = np.empty(x.size, dtype=np.int64)
    pairs, widest = neighbours.pair_ends(x, lo, hi, reach, end)
    real = (np.arange(x.size) >= lo) & (np.arange(x.size) < hi)
    near = (np.abs(x[:, None] - x[None, :]) < reach) & (real[:, None] | real[None, :])
    expected = {(i, j) for i, j in zip(*np.nonzero(np.triu(near, 1)), strict=True)}
    swept = {(i, j) for i in range(hi) for j in range(max(i + 1, lo), end[i])}
    assert swept == expected and pairs == len(expected)
    assert widest == max(end[i] - i - 1 for i in range(hi))


def test_insertion_sort_is_stable_and_moves_every_array():
    x = np.array([0.0, 1.0, 3.0, 2.0, 2.0, 5.0, 4.0, 9.0])
    tag = np.arange(8.0)
    assert neighbours.sort_real(x, 1, 7, (tag,))
    assert list(x) == [0.0, 1.0, 2.0, 2.0, 3.0, 4.0, 5.0, 9.0]
    assert list(tag) == [0, 1, 3, 4, 2, 6, 5, 7]
    assert not neighbours.sort_real(x, 1, 7, (tag,))
