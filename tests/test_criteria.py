"""Criteria M, N, l1, l2 (Eqs. 5-12) against exact answers and against the numpy reference sums.

Tolerances: partition of unity and symmetry 1e-14 (a sum of <= 7 terms of size <= 1, rounding only);
Gaussian vs Poisson summation 1e-14; numba vs numpy reference 1e-13 (summation order differs).
"""

import math

import numpy as np
import pytest
import sympy as sp

from kernelsym import catalogue
from kernelsym.analysis import analyse, sigma
from kernelsym.errors import KernelError
from kernelsym.kernel import Kernel
from kernelsym.numeric.codegen import numeric
from kernelsym.numeric.criteria import _q_cut, criteria, deviations, grid, point_sums, sums
from kernelsym.numeric.lattice import cutoff, reference_sums
from kernelsym.symbols import q

S = np.linspace(0.0, 1.0, 41)
ALPHAS = np.array([0.8, 0.93, 1.0, 1.27, 1.5])


def _numpy_kernel(kernel, dim):
    """sigma_d w and sigma_d w' as numpy functions, straight from SymPy (independent of codegen)."""
    sig = sigma(kernel, dim)
    out = []
    for order in (0, 1):
        exprs = kernel.derivative(order) if order else [p.expr for p in kernel.pieces]
        branches = [(sig * e, q < p.hi) for e, p in zip(exprs, kernel.pieces, strict=True) if p.hi != sp.oo]
        tail = [(sig * exprs[-1], True)] if kernel.pieces[-1].hi == sp.oo else [(0, True)]
        f = sp.lambdify(q, sp.Piecewise(*branches, *tail), "numpy")
        out.append(lambda x, f=f: np.broadcast_to(f(x), np.shape(x)).astype(float))
    return out


def _gaussian_poisson(s, alpha, terms=12):
    """M = 1 + 2 sum exp(-pi^2 a^2 m^2) cos(2 pi m s), N = alpha dM/ds (Poisson summation)."""
    m = np.arange(1, terms + 1)[:, None, None]
    s, alpha = np.asarray(s)[None, :, None], np.asarray(alpha)[None, None, :]
    g = np.exp(-np.pi**2 * alpha**2 * m**2)
    M = 1 + 2 * np.sum(g * np.cos(2 * np.pi * m * s), axis=0)
    N = -4 * np.pi * alpha * np.sum(m * g * np.sin(2 * np.pi * m * s), axis=0)
    return M, N


@pytest.mark.parametrize("kernel_id", ["b-spline", "q-spline", "m5-quartic-spline"])
def test_b_splines_are_a_partition_of_unity_at_alpha_1(kernel_id):
    M, N = sums(catalogue.get(kernel_id), S, [1.0])
    assert np.max(np.abs(M - 1)) <= 1e-14
    assert np.max(np.abs(N)) <= 1e-14


def test_gaussian_equals_poisson_summation():
    M, N = sums(catalogue.get("gaussian"), S, ALPHAS)
    M_exact, N_exact = _gaussian_poisson(S, ALPHAS)
    assert np.max(np.abs(M - M_exact)) <= 1e-14
    assert np.max(np.abs(N - N_exact)) <= 1e-14
    assert np.max(np.abs(M - 1)) > 1e-4  # the test can fail: M != 1 at alpha = 0.8


@pytest.mark.parametrize("kernel", catalogue.TABLE1, ids=lambda k: k.id)
def test_n_vanishes_at_half_spacing_and_is_criterion_2_at_zero(kernel):
    """N(1/2, alpha) = 0 and N(0, alpha) = w_1'(0+)/alpha, with w_1'(0+) the exact value of the analysis (Eq. 8)."""
    nk = numeric(kernel, 1)
    _, N = sums(kernel, [0.0, 0.5], ALPHAS)
    assert np.max(np.abs(N[1])) <= 1e-14
    assert N[0] == pytest.approx(nk.dw(0.0) / ALPHAS, abs=1e-14)
    assert N[0] == pytest.approx(float(analyse(kernel).dwdq_at_0) / ALPHAS, abs=1e-14)


def test_n_at_zero_for_quadric_1_is_table_1_value_over_alpha():
    _, N = sums(catalogue.get("quadric-1"), [0.0], ALPHAS)
    assert N[0] == pytest.approx(-0.75 / ALPHAS, rel=1e-14)


@pytest.mark.parametrize("kernel", catalogue.TABLE1, ids=lambda k: k.id)
def test_numba_equals_numpy_reference_1d(kernel):
    w, dw = _numpy_kernel(kernel, 1)
    R = float(kernel.support) if kernel.compact else 7.0
    M_ref, N_ref = reference_sums(w, dw, 1, S, ALPHAS, R)
    M, N = sums(kernel, S, ALPHAS)
    assert np.max(np.abs(M - M_ref)) <= 1e-13 and np.max(np.abs(N - N_ref)) <= 1e-13


@pytest.mark.parametrize(("kernel_id", "dim", "direction"), [
    ("b-spline", 2, None), ("cosine", 2, (1.0, 2.0)), ("q-spline", 3, None), ("quartic", 3, (1.0, 1.0, 1.0))])
def test_numba_equals_numpy_reference_2d_3d(kernel_id, dim, direction):
    kernel = catalogue.get(kernel_id)
    w, dw = _numpy_kernel(kernel, dim)
    s, alphas = np.array([0.0, 0.13, 0.5]), np.array([0.8, 1.5])
    M_ref, N_ref = reference_sums(w, dw, dim, s, alphas, float(kernel.support), direction)
    M, N = sums(kernel, s, alphas, dim, direction)
    assert np.max(np.abs(M - M_ref)) <= 1e-13 and np.max(np.abs(N - N_ref)) <= 1e-13


@pytest.mark.parametrize("dim", [2, 3])
def test_gaussian_factorises_on_square_and_cubic_lattices(dim):
    gaussian = catalogue.get("gaussian")
    M1, N1 = sums(gaussian, S, ALPHAS)
    M0, _ = sums(gaussian, [0.0], ALPHAS)
    M, N = sums(gaussian, S, ALPHAS, dim)
    assert np.max(np.abs(M - M1 * M0 ** (dim - 1))) <= 1e-14
    assert np.max(np.abs(N - N1 * M0 ** (dim - 1))) <= 1e-14


def test_gaussian_along_the_diagonal_factorises():
    """Along (1, 1) each axis sees the offset s/sqrt 2: M = M1^2, grad = (N1 M1, N1 M1), N = grad . e = sqrt 2 N1 M1."""
    gaussian = catalogue.get("gaussian")
    M1, N1 = sums(gaussian, S / math.sqrt(2), ALPHAS)
    M, N, N_vec = sums(gaussian, S, ALPHAS, 2, (1.0, 1.0), vector=True)
    assert np.max(np.abs(M - M1**2)) <= 1e-14
    assert np.max(np.abs(N - math.sqrt(2) * N1 * M1)) <= 1e-14
    assert np.max(np.abs(N_vec[..., 0] - N1 * M1)) <= 1e-14 and np.max(np.abs(N_vec[..., 1] - N1 * M1)) <= 1e-14


def _loop_sum(w, dw, dim, s, alpha, e, R):
    """M, N . e and N by plain Python loops over the lattice points (independent of both implementations)."""
    e = np.asarray(e, dtype=float) / np.linalg.norm(e)
    p = s * e
    K = math.ceil(s + R * alpha) + 1
    m, grad = 0.0, np.zeros(dim)
    for k in np.ndindex(*([2 * K + 1] * dim)):
        d = p - (np.array(k, dtype=float) - K)
        r = math.sqrt(float(d @ d))
        if r >= R * alpha:
            continue
        m += float(w(np.array(r / alpha)))
        grad += float(dw(np.array(r / alpha))) * (d / r if r > 0 else e)
    return m / alpha**dim, float(grad @ e) / alpha**dim, grad / alpha**dim


@pytest.mark.parametrize(("kernel_id", "dim", "direction"), [
    ("b-spline", 2, (1.0, 0.0)), ("b-spline", 2, (0.0, 1.0)), ("b-spline", 2, (1.0, 1.0)),
    ("quartic", 3, (1.0, 1.0, 1.0)), ("q-spline", 3, (0.0, 0.0, 1.0))])
def test_N_is_the_component_along_the_direction(kernel_id, dim, direction):
    kernel = catalogue.get(kernel_id)
    w, dw = _numpy_kernel(kernel, dim)
    for u, a in ((0.25, 1.2), (0.4, 0.9), (0.0, 1.3)):
        M_ref, N_ref, vec_ref = _loop_sum(w, dw, dim, u, a, direction, float(kernel.support))
        [(_, _, M, N, vec)] = point_sums(kernel, [(u, a)], dim, direction)
        assert M == pytest.approx(M_ref, abs=1e-13) and N == pytest.approx(N_ref, abs=1e-13)
        assert np.max(np.abs(np.array(vec) - vec_ref)) <= 1e-13 and len(vec) == dim


def test_N_along_y_equals_N_along_x_on_the_square_lattice():
    """The audit's case: --dim 2 --direction 0,1 --at 0.25,1.2 gave N = 0 (the x component)."""
    b = catalogue.get("b-spline")
    [(_, _, _, n_x, vec_x)] = point_sums(b, [(0.25, 1.2)], 2, (1.0, 0.0))
    [(_, _, _, n_y, vec_y)] = point_sums(b, [(0.25, 1.2)], 2, (0.0, 1.0))
    assert abs(n_x) > 1e-3 and n_y == pytest.approx(n_x, rel=1e-13)
    assert vec_y[0] == pytest.approx(0.0, abs=1e-15) and vec_y[1] == pytest.approx(n_x, rel=1e-13)
    g = grid(0.05)
    assert criteria(b, g, 2, (0.0, 1.0)).l2 == pytest.approx(criteria(b, g, 2).l2, rel=1e-12)


def test_grid_of_the_paper():
    g = grid()
    assert (g.m, g.n, g.uniform) == (51, 71, True)
    assert g.s[0] == 0.0 and g.s[-1] == 0.5 and g.alpha[0] == 0.8 and g.alpha[-1] == 1.5
    assert g.alpha[3] == 0.83 and np.allclose(np.diff(g.alpha), 0.01, rtol=0, atol=1e-12)
    uneven = grid(0.03)
    assert not uneven.uniform and uneven.s[-2:].tolist() == [0.48, 0.5] and uneven.alpha[-2:].tolist() == [1.49, 1.5]


@pytest.mark.parametrize("step", [0.0, -0.01, 0.6, float("nan"), float("inf")])
def test_bad_step_is_an_error(step):
    with pytest.raises(KernelError):
        grid(step)


def test_deviations_are_rms_of_m_minus_1_and_n():
    l1, l2 = deviations(np.array([[1.0, 1.3], [0.6, 1.0]]), np.array([[0.0, 3.0], [4.0, 0.0]]))
    assert l1 == pytest.approx(0.25) and l2 == pytest.approx(2.5)


def test_criteria_result_and_worst_points():
    res = criteria(catalogue.get("quadric-1"), grid(0.05))
    l1, l2 = deviations(res.M, res.N)
    assert (res.l1, res.l2) == (l1, l2) and res.M.shape == (11, 15)
    assert res.worst_N.u == 0.0 and res.worst_N.alpha == 0.8 and res.worst_N.value == pytest.approx(-0.75 / 0.8)
    assert abs(res.worst_M.value - 1) == pytest.approx(np.max(np.abs(res.M - 1)))
    assert not res.normalised_for_criteria and res.sigma_1 == 1.0


def test_unnormalised_kernel_is_normalised_for_the_criteria():
    """Wendland C2 in 1D is the Quartic kernel without its 5/8: same M and N once normalised."""
    g = grid(0.05)
    wendland, quartic = criteria(catalogue.get("wendland-c2-1d"), g), criteria(catalogue.get("quartic"), g)
    assert wendland.normalised_for_criteria and wendland.sigma_1 == 0.625
    assert np.max(np.abs(wendland.M - quartic.M)) <= 1e-15 and wendland.l2 == pytest.approx(quartic.l2, rel=1e-13)


def test_point_sums_and_bad_alpha():
    [(u, a, M, N, vec)] = point_sums(catalogue.get("b-spline"), [(0.3, 1.0)])
    assert vec == [N]
    assert (u, a) == (0.3, 1.0) and M == pytest.approx(1.0, abs=1e-14) and N == pytest.approx(0.0, abs=1e-14)
    with pytest.raises(KernelError):
        sums(catalogue.get("b-spline"), [0.1], [0.0])
    with pytest.raises(KernelError):
        sums(catalogue.get("b-spline"), [0.1], [1.0], 2, (0.0, 0.0))


def test_infinite_support_cutoff():
    nk = numeric(catalogue.get("gaussian"), 1)
    qc = cutoff(nk.w, nk.support)
    assert nk.w(qc) < 1e-17 * nk.w(0.0) <= nk.w(qc - 0.25)
    slow = Kernel.from_expression("1/(1 + q**2)**2", "inf", name="slow tail")
    with pytest.raises(KernelError, match="decays too slowly"):
        sums(slow, [0.0], [1.0])


@pytest.mark.parametrize(("kernel_id", "dim"), [("gaussian", 1), ("gaussian", 2), ("gaussian", 3),
                                                ("super-gaussian", 1), ("super-gaussian", 2)])
def test_infinite_support_leaves_out_only_terms_below_1e_17_of_the_total(kernel_id, dim):
    """Every lattice term beyond the cutoff, |w_d(q)| / alpha^d for q >= q_c, is below 1e-17 of M on the grid."""
    kernel = catalogue.get(kernel_id)
    nk = numeric(kernel, dim)
    q_c = _q_cut(nk)
    tail = max(abs(nk.w(x)) for x in np.linspace(q_c, q_c + 20.0, 4001)) / 0.8**dim  # alpha >= 0.8
    M = criteria(kernel, grid(0.05), dim).M
    assert tail > 0.0 and tail < 1e-17 * np.min(np.abs(M))


def test_overflow_in_double_precision_is_a_kernel_error():
    overflow = Kernel.from_expression("cosh(q)*exp(-q**2)", "inf", name="overflow")  # inf * 0 beyond q = 710
    with pytest.raises(KernelError, match="not finite in double precision"):
        sums(overflow, [0.0], [1.0])
