"""Catalogue additions: the M6 quintic spline and the 2D Wendland kernels as aliases, the sinc kernels S_n."""

import math

import mpmath
import pytest
import sympy as sp

from kernelsym import catalogue
from kernelsym.analysis import sigma
from kernelsym.errors import KernelError
from kernelsym.symbols import q

R = sp.Rational


def test_aliases_resolve_to_the_one_catalogue_row():
    assert catalogue.get("m6") is catalogue.get("m6-quintic-spline") is catalogue.get("q-spline")
    for d in (2,):
        for c in (2, 4, 6):
            assert catalogue.get(f"wendland-c{c}-{d}d") is catalogue.get(f"wendland-c{c}-3d")
    assert len(catalogue.CATALOGUE) == 21 and not set(catalogue.ALIASES) & set(catalogue.ids())
    with pytest.raises(KernelError, match="m6"):
        catalogue.get("m6-quintic")


def _m6(x):
    """Schoenberg's centred quintic B-spline, sum_j (-1)^j C(6, j) (x + 3 - j)_+^5 / 120 (Schoenberg 1946)."""
    return sum((-1) ** j * math.comb(6, j) * max(x + 3 - j, 0) ** 5 for j in range(7)) / 120


def test_q_spline_is_schoenbergs_m6_with_phantoms_constants():
    m6 = catalogue.get("m6")
    assert m6.support == 3
    for x in (R(0), R(3, 10), R(1), R(17, 10), R(2), R(13, 5), R(2999, 1000)):
        assert m6.w.subs(q, x) == _m6(x)  # exact rationals
    # Price (2012), Table 1: sigma = 1/120, 7/(478 pi), 1/(120 pi) for (3-q)^5 - 6(2-q)^5 + 15(1-q)^5
    assert [sigma(m6, d) for d in (1, 2, 3)] == [1, 120 * R(7, 478) / sp.pi, 1 / sp.pi]
    # partition of unity on the unit lattice, exactly (B-splines)
    for x in (R(0), R(1, 7), R(1, 2)):
        total = sum(m6.w.subs(q, abs(x - j)) for j in range(-4, 5))
        assert sp.nsimplify(sp.expand(total)) == 1


def _wendland(d, k):
    """Wendland's phi_{l,k}(r) = I^k (1 - r)_+^l, l = floor(d/2) + k + 1, (I f)(r) = int_r^1 t f(t) dt."""
    r, t = sp.symbols("r t", nonnegative=True)
    f = (1 - r) ** (d // 2 + k + 1)
    for _ in range(k):
        f = sp.integrate((t * f.subs(r, t)), (t, r, 1))
    return sp.expand(f.subs(r, q / 2))


@pytest.mark.parametrize("k", [1, 2, 3])
def test_wendland_2d_equals_3d_as_functions(k):
    """The same l for d = 2 and 3, so one function; and it is the catalogue's 3D entry up to a constant."""
    assert sp.expand(_wendland(2, k) - _wendland(3, k)) == 0
    entry = catalogue.get(f"wendland-c{2 * k}-2d").pieces[0].expr
    ratio = sp.simplify(entry / _wendland(2, k))
    assert ratio.is_number and ratio > 0
    one_d = catalogue.get(f"wendland-c{2 * k}-1d").pieces[0].expr
    assert not sp.simplify(one_d / _wendland(3, k)).is_number  # 1D: l = k + 1 differs


def test_sinc_values_and_shape():
    s3 = catalogue.sinc(3)
    assert s3.support == 2 and s3.id == "sinc-3" and s3.references == catalogue.SINC_REFERENCES
    w = sp.lambdify(q, s3.pieces[0].expr, "mpmath")
    assert s3.w.subs(q, 1) == 8 / sp.pi**3  # sinc(pi/2) = 2/pi
    assert float(w(mpmath.mpf("1e-8"))) == pytest.approx(1.0, abs=1e-15)
    assert s3.w.subs(q, 2) == 0 and s3.w.subs(q, 3) == 0
    for n in (5, 7):
        assert sp.simplify(catalogue.sinc(n).w.subs(q, 1) - (2 / sp.pi) ** n) == 0
    for bad in (0, 2.5, True, 17):
        with pytest.raises(KernelError, match="1 <= n <= 16"):
            catalogue.sinc(bad)


def _sinc_integral(n, d):
    """int w dV_d for S_n by mpmath quadrature of (sin x / x)^n, x = pi q / 2 (independent of kernelsym)."""
    measure = (lambda r: 2, lambda r: 2 * mpmath.pi * r, lambda r: 4 * mpmath.pi * r**2)[d - 1]
    with mpmath.workdps(30):
        return mpmath.quad(lambda r: measure(r) * mpmath.sinc(mpmath.pi * r / 2) ** n, [0, 2])


def test_sinc3_normalisation_has_the_si_ci_closed_form():
    """sin^3 x = (3 sin x - sin 3x)/4 gives int_0^pi sin^3 x / x^m dx in Si and Ci: the exact norms, 1-3D."""
    si, ci, pi = mpmath.si, mpmath.ci, mpmath.pi
    with mpmath.workdps(30):
        exact = {1: 4 / pi * (9 * si(3 * pi) - 3 * si(pi)) / 8,
                 2: 8 / pi * 3 * (ci(pi) - ci(3 * pi) + mpmath.log(3)) / 4,
                 3: 32 / pi**2 * (3 * si(pi) - si(3 * pi)) / 4}
        for d, value in exact.items():
            assert abs(_sinc_integral(3, d) / value - 1) < 1e-25


@pytest.mark.parametrize("n", [3, 5, 7])
def test_sinc_normalised_kernels_integrate_to_one(n):
    """sigma_d from the kernel's own integrand (kernelsym's mpmath route) normalises it in 1-3D: quadrature vs
    quadrature on a different rule (Gauss-Legendre, 40 digits), so this catches a wrong measure or support."""
    kernel = catalogue.sinc(n)
    f = sp.lambdify(q, kernel.pieces[0].expr, "mpmath")
    for d in (1, 2, 3):
        with mpmath.workdps(40):
            measure = (2, 2 * mpmath.pi, 4 * mpmath.pi)[d - 1]
            own = mpmath.quad(lambda r, measure=measure, d=d: measure * r ** (d - 1) * f(r), [mpmath.mpf("1e-30"), 2],
                              method="gauss-legendre")
        assert abs(own / _sinc_integral(n, d) - 1) < 1e-20


def test_sinc_widens_with_falling_n():
    """Cabezon et al. (2008): larger n is more centrally peaked; at fixed q in (0, 2) w_n falls with n."""
    values = [float(catalogue.sinc(n).w.subs(q, R(3, 2))) for n in (3, 5, 7)]
    assert values[0] > values[1] > values[2] > 0
