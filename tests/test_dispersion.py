"""The lattice dispersion relation (kernelsym.numeric.dispersion) against a direct linear response.

The direct computation perturbs a periodic lattice by one mode, evaluates Eqs. (13)-(14) by a plain numpy
sum over periodic images (adiabatic energies, e = e0 (rho/rho0)^(gamma-1)), and takes -delta a / delta x by
central differences: omega^2 = -(a(+eps) - a(-eps)) . xi / (2 eps |xi|^2), eps = 1e-7 d. Central
differences of the exact scheme err by O(eps^2), or O(eps) where a lattice point sits on the support edge
(w' ~ (R - q)^2 on one side, 0 on the other), and round-off by ~1e-16 / eps; the tolerance on the ratio
omega^2 / (c^2 k^2) is 1e-7 absolute.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from kernelsym import catalogue
from kernelsym.errors import KernelError
from kernelsym.numeric.codegen import numeric
from kernelsym.numeric.dispersion import K_D, dispersion, ratio_from_derivatives, unstable_intervals
from kernelsym.numeric.lattice import cutoff, lattice_sums

GAMMA = 1.4


def _accelerations(x0, xi, n, alpha, nk, gamma):
    """Accelerations of Eqs. (13)-(14) on the periodic n^D lattice (d = 1, m = 1) displaced by xi."""
    dim = x0.shape[1]
    h = alpha
    idx = np.rint(x0).astype(int)
    x = x0 + xi
    reach = int(math.ceil(cutoff(nk.w, nk.support) * alpha)) + 1
    axis = np.arange(-reach, reach + 1)
    offsets = np.stack([g.ravel() for g in np.meshgrid(*[axis] * dim, indexing="ij")], axis=-1)
    offsets = offsets[np.any(offsets != 0, axis=1)]
    strides = n ** np.arange(dim)[::-1]
    pairs = []
    for o in offsets:
        target = idx + o
        j = (target % n) @ strides
        dx = x - (x[j] + n * (target // n))
        r = np.sqrt(np.sum(dx**2, axis=1))
        pairs.append((j, dx, r))
    rho = nk.w(0.0) / h**dim + sum(nk.w_array(r / h) for _, _, r in pairs) / h**dim
    rho0 = nk.w(0.0) / h**dim + sum(nk.w_array(np.sqrt(np.sum(o**2)) / h * np.ones(1))[0] for o in offsets) / h**dim
    e = (rho / rho0) ** (gamma - 1.0) / ((gamma - 1.0) * rho0)  # p0 = 1, adiabatic
    big_p = (gamma - 1.0) * rho * e / rho**2
    a = np.zeros_like(x)
    for j, dx, r in pairs:
        dw = nk.dw_array(r / h) / h ** (dim + 1)
        a -= ((big_p + big_p[j]) * dw / r)[:, None] * dx
    return a, rho0


def _direct_ratio(kernel_id, alpha, dim, n, j, polarisation, eps=1e-7, along=None, gamma=GAMMA):
    """(ratio, |k| d) of the mode k = 2 pi j along / n (``along`` integer, default the x axis)."""
    nk = numeric(catalogue.get(kernel_id), dim)
    axis = np.arange(n, dtype=float)
    x0 = np.stack([g.ravel() for g in np.meshgrid(*[axis] * dim, indexing="ij")], axis=-1)
    along = np.eye(dim)[0] if along is None else np.asarray(along, float)
    kvec = 2 * np.pi * j * along / n
    k = float(np.linalg.norm(kvec))
    mode = np.cos(x0 @ kvec)[:, None] * np.asarray(polarisation, float)[None, :]
    plus, rho0 = _accelerations(x0, eps * mode, n, alpha, nk, gamma)
    minus, _ = _accelerations(x0, -eps * mode, n, alpha, nk, gamma)
    omega2 = -np.sum((plus - minus) * mode) / (2 * eps * np.sum(mode**2))
    c2 = gamma * 1.0 / rho0
    return omega2 / (c2 * k**2), k


@pytest.mark.parametrize("kernel_id,alpha,j", [
    ("b-spline", 1.3, 2), ("b-spline", 1.3, 8), ("quadric-2", 1.3, 1), ("double-b-spline", 1.3, 6),
    ("thrice", 1.3, 15), ("gaussian", 1.1, 5), ("b-spline", 1.0, 3),  # alpha = 1: points on the knots q = 1, 2
])
def test_1d_matches_direct_linear_response(kernel_id, alpha, j):
    n = 32
    direct, k = _direct_ratio(kernel_id, alpha, 1, n, j, [1.0])
    res = dispersion(catalogue.get(kernel_id), alpha, 1, GAMMA, k_d=[k])
    assert abs(res.ratio[0] - direct) < 1e-7


@pytest.mark.parametrize("kernel_id,alpha,dim,n,j", [
    ("b-spline", 1.3, 2, 12, 3), ("wendland-c2-3d", 1.2, 2, 12, 6), ("quadric-2", 1.3, 2, 12, 1),
    ("b-spline", 1.3, 3, 8, 2), ("wendland-c2-3d", 1.1, 3, 8, 4),
])
def test_2d_3d_longitudinal_and_transverse_match_direct(kernel_id, alpha, dim, n, j):
    res_pol = np.zeros(dim)
    res_pol[0] = 1.0
    longitudinal, k = _direct_ratio(kernel_id, alpha, dim, n, j, res_pol)
    trans_pol = np.zeros(dim)
    trans_pol[1] = 1.0
    transverse, _ = _direct_ratio(kernel_id, alpha, dim, n, j, trans_pol)
    res = dispersion(catalogue.get(kernel_id), alpha, dim, GAMMA, k_d=[k])
    assert abs(res.ratio[0] - longitudinal) < 1e-7
    assert abs(res.transverse[0] - transverse) < 1e-7


@pytest.mark.parametrize("gamma", [1.1, 5 / 3, 3.0])
def test_other_gammas_match_direct(gamma):
    """gamma enters through c^2 and the (gamma - 2) term: above gamma = 2 that term turns stabilising."""
    direct, k = _direct_ratio("thrice", 1.3, 1, 32, 15, [1.0], gamma=gamma)
    assert abs(dispersion(catalogue.get("thrice"), 1.3, 1, gamma, k_d=[k]).ratio[0] - direct) < 1e-7


def test_2d_diagonal_direction_matches_direct():
    """k along (1, 1): the eigenvectors are (1, 1) and (1, -1) by the lattice's symmetry."""
    s = 1 / math.sqrt(2)
    longitudinal, k = _direct_ratio("b-spline", 1.3, 2, 12, 2, [s, s], along=[1, 1])
    transverse, _ = _direct_ratio("b-spline", 1.3, 2, 12, 2, [s, -s], along=[1, 1])
    res = dispersion(catalogue.get("b-spline"), 1.3, 2, GAMMA, direction=[1, 1], k_d=[k])
    assert abs(res.ratio[0] - longitudinal) < 1e-7 and abs(res.transverse[0] - transverse) < 1e-7


def test_3d_body_diagonal_matches_direct():
    """k along (1, 1, 1): longitudinal (1, 1, 1)/sqrt 3, transverse (1, -1, 0)/sqrt 2 (degenerate pair)."""
    lon = np.ones(3) / math.sqrt(3)
    tra = np.array([1.0, -1.0, 0.0]) / math.sqrt(2)
    longitudinal, k = _direct_ratio("wendland-c2-3d", 1.2, 3, 8, 1, lon, along=[1, 1, 1])
    transverse, _ = _direct_ratio("wendland-c2-3d", 1.2, 3, 8, 1, tra, along=[1, 1, 1])
    res = dispersion(catalogue.get("wendland-c2-3d"), 1.2, 3, GAMMA, direction=[1, 1, 1], k_d=[k])
    assert abs(res.ratio[0] - longitudinal) < 1e-7 and abs(res.transverse[0] - transverse) < 1e-7


def test_quadric_2_at_alpha_1_by_hand():
    """Quadric 2 at alpha = 1: lattice points q = 1 and q = 2 (the edge, where w' jumps: the mean is used).

    w = 3(4 - q^2)/32: w(0) = 3/8, w(1) = 9/32, w'(1) = -3/16, w''= -3/16; at q = 2: w = 0, mean w' = -3/16,
    mean w'' = -3/32. S0 = 3/8 + 2 (9/32) = 15/16; S1 = 2 (w'(1) sin k + w'(2) sin 2k);
    S2 = 2 (w''(1)(1 - cos k) + w''(2)(1 - cos 2k)).
    """
    k = np.pi / 3
    s0 = float(Fraction(15, 16))
    s1 = 2 * (-3 / 16 * math.sin(k) - 3 / 16 * math.sin(2 * k))
    s2 = 2 * (-3 / 16 * (1 - math.cos(k)) - 3 / 32 * (1 - math.cos(2 * k)))
    expected = ((GAMMA - 2) * (s1 / s0) ** 2 + 2 * s2 / s0) / (GAMMA * k**2)
    res = dispersion(catalogue.get("quadric-2"), 1.0, 1, GAMMA, k_d=[k])
    assert abs(res.ratio[0] - expected) < 1e-8
    assert res.singular == (2.0,)
    assert dispersion(catalogue.get("b-spline"), 1.0).singular == ()  # w' is continuous at its knots


def test_long_wave_limit_is_criterion_1s_m():
    """k -> 0: the ratio at k d = pi/256 is within (k d)^2 of long_wave, and long_wave is the closed form in
    M(0, alpha) of criterion 1 (Eq. 6; lattice.py's sums, differentiated in alpha by central differences):
    mu_1 = 1 + a M'/M, mu_2 = 1 + 2 a M'/M + a^2 M''/(2M), long_wave = ((gamma-2) mu_1^2 + 2 mu_2)/gamma."""
    for kernel_id, a in (("b-spline", 1.3), ("thrice", 1.3), ("quartic", 1.7), ("double-b-spline", 1.45)):
        nk = numeric(catalogue.get(kernel_id), 1)
        res = dispersion(nk, a)
        assert abs(res.ratio[0] - res.long_wave) < res.k_d[0] ** 2
        da = 1e-3
        m0, m, m1 = (lattice_sums(nk, [0.0], [x])[0][0, 0] for x in (a - da, a, a + da))
        d1, d2 = (m1 - m0) / (2 * da), (m1 - 2 * m + m0) / da**2
        mu1, mu2 = 1 + a * d1 / m, 1 + 2 * a * d1 / m + a**2 * d2 / (2 * m)
        assert abs(res.long_wave - ((GAMMA - 2) * mu1**2 + 2 * mu2) / GAMMA) < 1e-5


def test_continuum_limit_and_quadric_2():
    """Large alpha, small k h: the ratio tends to 1 for a kernel with w'(R) = 0, to (gamma-3)/gamma for Quadric 2."""
    k_d = [np.pi / 4096]
    assert abs(dispersion(catalogue.get("b-spline"), 40.5, k_d=k_d).ratio[0] - 1) < 1e-3
    assert abs(dispersion(catalogue.get("wendland-c4-1d"), 40.5, k_d=k_d).ratio[0] - 1) < 1e-3
    assert abs(dispersion(catalogue.get("quadric-2"), 40.5, k_d=k_d).ratio[0] - (GAMMA - 3) / GAMMA) < 1e-2


def test_issue_claims_at_alpha_1_3():
    """Quadric 2 unstable at long wavelengths, the double B-spline from k d ~ 0.41 pi, Thrice and Cosine only
    near k d = pi; the B-splines, Q-spline, Quadric 1 and the quartic stable."""
    def r(kernel_id):
        return dispersion(catalogue.get(kernel_id), 1.3)

    assert r("quadric-2").ratio[0] < 0
    for kernel_id in ("b-spline", "m5-quartic-spline", "q-spline", "quadric-1", "quartic"):
        assert r(kernel_id).stable, kernel_id
    for kernel_id, first in (("double-b-spline", 0.40), ("thrice", 0.78), ("cosine", 0.88)):
        res = r(kernel_id)
        unstable = res.k_d[res.ratio < 0] / np.pi
        assert not res.stable and res.ratio[0] > 0
        assert first < unstable.min() < first + 0.02, (kernel_id, unstable.min())


def test_dehnen_aly_3d_in_kind():
    """Dehnen & Aly (2012): the M4 spline pairs at large h (here from alpha = 1.8 along a lattice axis),
    Wendland C2 never (every alpha tested)."""
    m4 = catalogue.get("b-spline")
    assert all(dispersion(m4, a, 3).stable for a in (0.8, 1.0, 1.3, 1.6))
    assert not any(dispersion(m4, a, 3).stable for a in (1.9, 2.1, 2.6, 3.0))
    c2 = catalogue.get("wendland-c2-3d")
    assert all(dispersion(c2, a, 3).stable for a in np.arange(0.8, 3.01, 0.1))


def test_default_grid_and_json_keys():
    res = dispersion(catalogue.get("b-spline"), 1.3, 2)
    data = res.to_json()
    assert np.allclose(data["k_d"], [np.pi * j / 256 for j in range(1, 257)], rtol=0, atol=0)
    assert {"kernel", "dim", "alpha", "gamma", "k_d", "ratio", "min_ratio", "k_d_at_min", "stable",
            "transverse"} <= set(data)
    assert len(data["ratio"]) == len(data["transverse"]) == 256 == K_D.size
    assert data["min_ratio"] == min(data["ratio"])


def test_ratio_from_derivatives_vectorised_callables():
    """The design interface: numpy callables of a B-spline written out by hand give the catalogue's numbers."""
    def dw(q):
        q = np.asarray(q, float)
        return np.where(q < 1, -2 * q + 1.5 * q**2, np.where(q < 2, -0.5 * (2 - q) ** 2, 0.0)) * 2 / 3

    def d2w(q):
        q = np.asarray(q, float)
        return np.where(q < 1, -2 + 3 * q, np.where(q < 2, 2 - q, 0.0)) * 2 / 3

    def w(q):
        q = np.asarray(q, float)
        return np.where(q < 1, 2 / 3 - q**2 + q**3 / 2, np.where(q < 2, (2 - q) ** 3 / 6, 0.0)) * 2 / 3

    res = ratio_from_derivatives(dw, d2w, 2.0, 1.3, 1, K_D, 1.4, w=w, knots=(1.0,))
    ref = dispersion(catalogue.get("b-spline"), 1.3)
    assert np.max(np.abs(res.longitudinal - ref.ratio)) < 1e-12
    no_w = ratio_from_derivatives(dw, d2w, 2.0, 1.3, 1, K_D, 1.4)  # continuum density m/d
    assert np.all(np.isfinite(no_w.longitudinal)) and no_w.transverse is None


def test_bad_input():
    k = catalogue.get("b-spline")
    with pytest.raises(KernelError, match="alpha"):
        dispersion(k, 0.0)
    with pytest.raises(KernelError, match="alpha"):
        dispersion(k, -1.0)
    with pytest.raises(KernelError, match="W''"):
        ratio_from_derivatives(lambda q: -q, lambda q: np.full_like(q, np.inf), 2.0, 1.3, 1, K_D, 1.4)
    with pytest.raises(KernelError, match="too far"):
        dispersion(catalogue.get("gaussian"), 5.0, 3)


def test_refined_edges_bracket_the_sign_change():
    from kernelsym.numeric.dispersion import refined_intervals

    cosine = catalogue.get("cosine")
    alphas = [1.1, 1.15, 1.2, 1.25, 1.3]
    [[start, end]] = refined_intervals(cosine, alphas, [dispersion(cosine, a).stable for a in alphas])
    assert 1.2 < start < 1.25 and end == 1.3
    assert not dispersion(cosine, start).stable and dispersion(cosine, start - 1e-4).stable


def test_unstable_intervals():
    assert unstable_intervals([1, 2, 3, 4, 5], [1, -1, -1, 1, -1]) == [[2, 3], [5, 5]]
    assert unstable_intervals([1, 2], [1, 1]) == []


def test_pairing_somewhere_iff_a_negative_fourier_mode():
    """1D, alpha = 0.8 ... 3 (step 0.05): a catalogue kernel pairs at some alpha exactly when its Fourier
    transform is somewhere negative (Dehnen & Aly 2012), for all 21 (docs/stability.md)."""
    from kernelsym.analysis.fourier import fourier_sign

    alphas = [round(0.8 + 0.05 * i, 12) for i in range(55)]
    for kernel in catalogue.CATALOGUE:
        nk = numeric(kernel, 1)
        pairs = any(not dispersion(nk, a).stable for a in alphas)
        assert pairs == (not fourier_sign(kernel, 1)["nonnegative"]), kernel.id


def test_edges_bisected_together_are_those_bisected_one_by_one():
    """bisected_runs_together (one call per round for all open edges, what the CLI asks zones()) gives the
    runs of bisected_runs exactly: each edge sees the same answers. The bad set: three intervals of alpha, one
    running off each end of the grid."""
    from kernelsym.numeric.dispersion import bisected_runs, bisected_runs_together

    def bad(a):
        return a < 0.8123 or 1.4441 <= a <= 1.9007 or a > 2.6661

    alphas = [round(0.7 + 0.1 * i, 12) for i in range(23)]
    flags = [bad(a) for a in alphas]
    asked = []

    def bad_all(values):
        asked.append(len(values))
        return [bad(a) for a in values]

    runs = bisected_runs_together(bad_all, alphas, flags, 1e-4)
    assert runs == bisected_runs(bad, alphas, flags, 1e-4)
    assert [[round(lo, 3), round(hi, 3)] for lo, hi in runs] == [[0.7, 0.812], [1.444, 1.901], [2.666, 2.9]]
    assert max(asked) == 4 and len(asked) == 10  # four inner edges side by side, ten rounds (0.1 -> 1e-4)
