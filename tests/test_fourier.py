"""Fourier transforms of the kernels (kernelsym.analysis.fourier) against exact closed forms.

References are computed independently of the module: SymPy integrates each polynomial
piece times cos / sin exactly and mpmath evaluates the closed form at 50 digits (2D:
mpmath.quad with besselj); the Gaussian family and the B-splines (sinc^n) are known
in closed form. Tolerances are per quantity: the double-precision quadrature is good to
~1e-15 relative to W_hat(0), so values are compared to 1e-12 (1e-10 relative for the
Gaussian's decaying tail, as briefed).
"""

import math

import mpmath as mp
import numpy as np
import pytest
import sympy as sp

from kernelsym import catalogue
from kernelsym.analysis import normalisation
from kernelsym.analysis.fourier import TOL, fourier_sign, j0, scan_range, transform
from kernelsym.errors import KernelError
from kernelsym.symbols import q

K = sp.Symbol("k", positive=True)
KS = np.linspace(0.0, 60.0, 1201)


def exact_transform(kernel, dim):
    """\\hat W_d(k) (1D, 3D) for polynomial pieces, exactly, as an mpmath function of k > 0.

    Repeated integration by parts: \\int p e^{ikq} dq = e^{ikq} sum_n (-1)^n p^(n)(q) / (ik)^(n+1);
    1D takes 2 Re of it for p = w, 3D (4 pi / k) Im for p = q w.
    """
    polys = [(float(p.lo), float(p.hi), sp.Poly(p.expr * (q if dim == 3 else 1), q)) for p in kernel.pieces]
    derivs = [(lo, hi, [[mp.mpf(sp.Rational(c).p) / sp.Rational(c).q for c in poly.diff((q, n)).all_coeffs()]
                        for n in range(poly.degree() + 1)]) for lo, hi, poly in polys]

    def integral(k):
        total = 0
        for lo, hi, ds in derivs:
            for end, sign in ((hi, 1), (lo, -1)):
                x = mp.mpf(end)
                total += sign * mp.expj(k * x) * sum((-1) ** n * mp.polyval(d, x) / (1j * k) ** (n + 1)
                                                     for n, d in enumerate(ds))
        return 2 * total.real if dim == 1 else 4 * mp.pi / k * total.imag

    return integral


def exact_2d(kernel, k):
    """2 pi sum over pieces of \\int w q J0(kq) dq by mpmath.quad at 30 digits."""
    total = 0
    with mp.workdps(30):
        for p in kernel.pieces:
            w = sp.lambdify(q, p.expr, "mpmath")
            total += mp.quad(lambda x, w=w: w(x) * x * mp.besselj(0, k * x), [float(p.lo), float(p.hi)])
        return 2 * mp.pi * total


def check_exact_minimum(kernel, dim, expected):
    """The module's minimum is a local minimum of the exact transform, with the same value."""
    result = fourier_sign(kernel, dim)
    w0 = float(normalisation(kernel, dim))
    with mp.workdps(50):
        f = exact_transform(kernel, dim) if dim != 2 else (lambda k: exact_2d(kernel, k))
        at = [float(f(mp.mpf(result["k_min"]) + dk)) / w0 for dk in (-1e-3, 0, 1e-3)]
    assert result["min"] == pytest.approx(at[1], abs=1e-12)
    assert at[0] > at[1] < at[2]
    assert result["min"] == pytest.approx(expected, rel=1e-6)
    assert result["nonnegative"] is False


def test_j0_matches_mpmath_besselj():
    x = np.concatenate([np.linspace(0.0, 30.0, 301), np.linspace(30.0, 400.0, 371), [19.999, 20.0, 20.001]])
    reference = np.array([float(mp.besselj(0, mp.mpf(v))) for v in x])
    assert np.abs(j0(x) - reference).max() < 5e-15


@pytest.mark.parametrize("dim, closed", [
    (1, lambda k: np.exp(-k**2 / 4)),
    (2, lambda k: np.sqrt(np.pi) * np.exp(-k**2 / 4)),
    (3, lambda k: np.pi * np.exp(-k**2 / 4)),
])
def test_gaussian_transforms_are_gaussians(dim, closed):
    k = np.linspace(0.0, 5.0, 101)
    np.testing.assert_allclose(transform(catalogue.get("gaussian"), dim, k), closed(k), rtol=1e-10, atol=0)
    result = fourier_sign(catalogue.get("gaussian"), dim)
    assert result["nonnegative"] is True
    assert result["min"] == 0.0  # exp(-k^2/4) -> 0 from above; below tol it is reported as 0
    assert result["w_hat_0"] == pytest.approx(closed(0.0), rel=1e-14)


@pytest.mark.parametrize("dim, closed", [
    (1, lambda k: (1 + k**2 / 4) * np.exp(-k**2 / 4)),
    (2, lambda k: np.sqrt(np.pi) * (0.5 + k**2 / 4) * np.exp(-k**2 / 4)),
    (3, lambda k: np.pi * k**2 / 4 * np.exp(-k**2 / 4)),
])
def test_super_gaussian_transforms(dim, closed):
    # (3/2 - q^2) e^{-q^2} / sqrt(pi): the Gaussian's transform G_d times (3/2 + nabla_k^2 G_d / G_d)
    k = np.linspace(0.0, 5.0, 101)
    # atol: at k = 0 in 3D the positive and negative parts of w cancel, to ~1e-15 of their size ~1
    np.testing.assert_allclose(transform(catalogue.get("super-gaussian"), dim, k), closed(k),
                               rtol=1e-10, atol=1e-14)


def test_super_gaussian_3d_has_no_relative_sign():
    assert fourier_sign(catalogue.get("super-gaussian"), 1)["nonnegative"] is True
    assert fourier_sign(catalogue.get("super-gaussian"), 2)["nonnegative"] is True
    with pytest.raises(KernelError, match="vanishes at k = 0"):
        fourier_sign(catalogue.get("super-gaussian"), 3)  # W_hat_3(0) = 0: the normalisation integral


@pytest.mark.parametrize("kernel_id, power, scale", [("b-spline", 4, 1), ("q-spline", 6, 1),
                                                     ("m5-quartic-spline", 5, 24)])
def test_b_splines_in_1d_are_sinc_powers(kernel_id, power, scale):
    # M_n with unit knot spacing: the n-fold convolution of the unit box, transform sinc^n(k/2)
    closed = scale * np.sinc(KS / (2 * np.pi)) ** power
    np.testing.assert_allclose(transform(catalogue.get(kernel_id), 1, KS), closed, rtol=0, atol=1e-12 * scale)


@pytest.mark.parametrize("kernel_id", ["b-spline", "q-spline"])
def test_even_b_splines_touch_zero_but_are_nonnegative_in_1d(kernel_id):
    result = fourier_sign(catalogue.get(kernel_id), 1)
    assert result["min"] == 0.0 and result["nonnegative"] is True
    # the first zero of sinc^n(k/2), located to within the band |k - 2 pi| < 2 pi TOL^(1/n) where it is below TOL
    n = {"b-spline": 4, "q-spline": 6}[kernel_id]
    assert abs(result["k_min"] - 2 * np.pi) < 2 * np.pi * TOL ** (1 / n)


def test_m5_in_1d_is_negative_at_the_first_minimum_of_sinc():
    x = float(mp.findroot(lambda t: mp.tan(t) - t, 4.49))  # sinc'(x) = 0 where tan x = x
    result = fourier_sign(catalogue.get("m5-quartic-spline"), 1)
    assert result["nonnegative"] is False
    assert result["min"] == pytest.approx(math.cos(x) ** 5, abs=1e-12)  # sinc(x) = cos(x) there
    assert result["k_min"] == pytest.approx(2 * x, abs=1e-5)


def test_m4_has_negative_modes_in_3d():
    check_exact_minimum(catalogue.get("b-spline"), 3, -5.991421e-4)


def test_m4_has_negative_modes_in_2d():
    check_exact_minimum(catalogue.get("b-spline"), 2, -6.410709e-4)


def test_quadric_2_is_negative_in_1d():
    k = KS[1:]  # 2 \int_0^2 3 (4 - q^2) / 32 cos(kq) dq = 3 (sin 2k - 2k cos 2k) / (8 k^3)
    closed = 3 * (np.sin(2 * k) - 2 * k * np.cos(2 * k)) / (8 * k**3)
    np.testing.assert_allclose(transform(catalogue.get("quadric-2"), 1, k), closed, rtol=0, atol=1e-12)
    check_exact_minimum(catalogue.get("quadric-2"), 1, -8.617089e-2)


def test_wendland_c2_1d_form_is_negative_in_3d():
    check_exact_minimum(catalogue.get("wendland-c2-1d"), 3, -1.741937e-3)


@pytest.mark.parametrize("kernel_id, dims", [("wendland-c2-3d", (1, 2, 3)), ("wendland-c4-3d", (1, 2, 3)),
                                             ("wendland-c6-3d", (1, 2, 3)), ("wendland-c2-1d", (1,)),
                                             ("wendland-c4-1d", (1,)), ("wendland-c6-1d", (1,))])
def test_wendland_kernels_are_positive_definite_where_built(kernel_id, dims):
    for dim in dims:
        result = fourier_sign(catalogue.get(kernel_id), dim)
        assert result["nonnegative"] is True and result["min"] > 0.0


@pytest.mark.parametrize("one_d, three_d", [("quartic", "quadric-1"), ("wendland-c4-1d", "wendland-c2-3d")])
def test_dimension_walk(one_d, three_d):
    # Wendland's montee: the 1D transform of \int_q^oo t phi(t) dt is proportional to the 3D transform of phi
    a, b = catalogue.get(one_d), catalogue.get(three_d)
    relative = [transform(kernel, dim, KS) / transform(kernel, dim, [0.0]) for kernel, dim in ((a, 1), (b, 3))]
    np.testing.assert_allclose(*relative, rtol=0, atol=1e-13)


@pytest.mark.parametrize("kernel", catalogue.TABLE1, ids=lambda k: k.id)
def test_transform_at_zero_is_one_in_1d_for_table_1(kernel):
    assert transform(kernel, 1, [0.0])[0] == pytest.approx(1.0, abs=1e-14)


@pytest.mark.parametrize("kernel_id", ["b-spline", "q-spline", "quartic", "cosine", "wendland-c4-3d"])
@pytest.mark.parametrize("dim", [2, 3])
def test_transform_at_zero_is_the_normalisation(kernel_id, dim):
    kernel = catalogue.get(kernel_id)
    exact = float(normalisation(kernel, dim))
    assert transform(kernel, dim, [0.0])[0] == pytest.approx(exact, rel=1e-14)
    assert fourier_sign(kernel, dim)["w_hat_0"] == pytest.approx(exact, rel=1e-14)


# nonnegative in 1D, 2D, 3D, as computed (and checked above where a closed form exists). Wendland's 1D
# forms are built positive definite in 1D only; C6 (1D) in 2D nevertheless stays above -tol on the scan
# (min +6e-12 at k = 61.6; |W_hat| / W_hat(0) < 1e-15 for 60 <= k <= 1000), so it counts as non-negative.
SIGNS = {
    "gaussian": (True, True, True), "b-spline": (True, False, False), "double-b-spline": (False, False, False),
    "q-spline": (True, False, False), "quadric-1": (True, True, True), "quadric-2": (False, False, False),
    "thrice": (False, False, False), "quartic": (True, False, False), "cosine": (False, False, False),
    "inverse-x-2": (True, True, True), "m5-quartic-spline": (False, False, False),
    "wendland-c2-1d": (True, False, False), "wendland-c4-1d": (True, False, False),
    "wendland-c6-1d": (True, True, False), "wendland-c2-3d": (True, True, True),
    "wendland-c4-3d": (True, True, True), "wendland-c6-3d": (True, True, True), "super-gaussian": (True, True, None),
    "sinc-3": (False, False, False), "sinc-5": (False, False, False), "sinc-7": (False, False, False),
}


@pytest.mark.parametrize("kernel", catalogue.CATALOGUE, ids=lambda k: k.id)
def test_catalogue_signs(kernel):
    for dim, expected in zip((1, 2, 3), SIGNS[kernel.id], strict=True):
        if expected is None:
            continue
        result = fourier_sign(kernel, dim)
        assert set(result) == {"min", "nonnegative", "k_min", "k_max", "method", "tol", "w_hat_0"}
        assert result["nonnegative"] is expected
        assert result["nonnegative"] == (result["min"] >= -TOL)
        assert 0.0 <= result["k_min"] <= result["k_max"] <= scan_range(kernel)
        assert all(math.isfinite(result[key]) for key in ("min", "k_min", "k_max", "w_hat_0"))


def test_result_is_a_fresh_dict():
    kernel = catalogue.get("thrice")
    first = fourier_sign(kernel, 1)
    first["min"] = 99.0
    assert fourier_sign(kernel, 1)["min"] < 0.0


def test_bad_input_raises_kernel_error():
    kernel = catalogue.get("b-spline")
    with pytest.raises(KernelError, match="dimension"):
        fourier_sign(kernel, 4)
    with pytest.raises(KernelError, match="dimension"):
        transform(kernel, 0, [1.0])
    with pytest.raises(KernelError, match="finite"):
        transform(kernel, 1, [np.nan])
