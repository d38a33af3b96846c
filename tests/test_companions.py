"""Companion functions: literature values pinned exactly, Poisson's equation checked piece by piece."""

import mpmath
import pytest
import sympy as sp

from kernelsym import catalogue
from kernelsym.analysis.companions import BEYOND, companions, softening, to_json
from kernelsym.kernel import Kernel
from kernelsym.symbols import q

R = sp.Rational
pi = sp.pi

#: Phantom's M4 cubic shape (Monaghan & Lattanzio 1985 without the 2/3)
M4 = Kernel.from_expression("Piecewise((1 - 3*q**2/2 + 3*q**3/4, q < 1), ((2 - q)**3/4, q < 2), (0, True))", 2,
                            name="M4 cubic")
WC4 = catalogue.get("wendland-c4-3d")
#: the sinc rows: simplify cannot show sin^5 = (10 sin x - 5 sin 3x + sin 5x)/16; tests/test_sinc.py decides the same
#: identities exactly (in exponentials)
COMPACT = [k for k in catalogue.CATALOGUE if k.compact and not k.id.startswith("sinc-")]


def test_m4_literature_values():
    c = companions(M4)
    assert c.sigma_3 == 1 / pi
    assert c.dphidh_at_0 == R(7, 5) and c.potential_at_0 == -R(7, 5)
    assert c.sigma_drag == 10 / (9 * pi)
    assert c.viscosity_factor == R(124, 105)
    assert c.hfact == {1: R(6, 5), 2: R(6, 5), 3: R(6, 5)}
    assert c.neighbours[3] == R(4, 3) * pi * R(12, 5) ** 3  # 57.9, Phantom's default neighbour number
    assert c.neighbours[1] == R(24, 5) and c.neighbours[2] == pi * R(12, 5) ** 2


def test_wendland_c4_literature_values():
    c = companions(WC4)
    assert (c.sigma_3, c.dphidh_at_0, c.sigma_drag, c.viscosity_factor) == (
        495 / (256 * pi), R(55, 32), 6435 / (2048 * pi), R(35, 36))


def test_m4_softening_is_phantoms():
    """The pieces of Phantom's kernel_cubic.f90 (Price & Monaghan 2007), written out by hand here as the answer."""
    inner, outer = softening(M4)
    assert sp.expand(inner.potential - (q**5 / 10 - 3 * q**4 / 10 + 2 * q**2 / 3 - R(7, 5))) == 0
    assert sp.expand(inner.force - q * (15 * q**3 - 36 * q**2 + 40) / 30) == 0
    assert sp.expand(outer.potential - (q * (-q**5 + 9 * q**4 - 30 * q**3 + 40 * q**2 - 48) + 2) / (30 * q)) == 0
    assert sp.expand(outer.force - (-5 * q**6 + 36 * q**5 - 90 * q**4 + 80 * q**3 - 2) / (30 * q**2)) == 0
    assert sp.expand(inner.dphidh - (-R(3, 5) * q**5 + R(3, 2) * q**4 - 2 * q**2 + R(7, 5))) == 0
    assert sp.expand(inner.gsoft - 3 * q**3 * (5 * q - 8) / 10) == 0


@pytest.mark.parametrize("kernel", COMPACT, ids=lambda k: k.id)
def test_poisson_equation_and_point_mass_beyond(kernel):
    """On every piece (exactly): phi' = f, (q^2 f)'/q^2 = 4 pi sigma_3 w, dphi/dh = -phi - q phi', g = q f' - f;
    phi and f continuous at every knot and equal to -1/q, 1/q^2 at R."""
    c = companions(kernel)
    rho = 4 * pi * c.sigma_3
    pieces = c.softening
    for p, piece in zip(pieces, kernel.pieces, strict=True):
        assert sp.simplify(sp.diff(p.potential, q) - p.force) == 0
        assert sp.simplify(sp.diff(q**2 * p.force, q) / q**2 - rho * piece.expr) == 0
        assert sp.simplify(p.dphidh - (-p.potential - q * sp.diff(p.potential, q))) == 0
        assert sp.simplify(p.gsoft - (q * sp.diff(p.force, q) - p.force)) == 0
    for left, right in zip(pieces, (*pieces[1:], BEYOND), strict=True):
        k = left.hi
        for name in ("potential", "force", "dphidh"):
            a, b = getattr(left, name).subs(q, k), getattr(right, name).subs(q, k)
            assert sp.simplify(sp.expand_log(a - b, force=True)) == 0, (name, k)
    assert sp.limit(pieces[0].force, q, 0) == 0
    assert sp.simplify(sp.limit(pieces[0].potential, q, 0, "+") - c.potential_at_0) == 0


def test_potential_by_quadrature():
    """phi(q) = -int_q^oo f by mpmath from the kernel alone (M(q) by quadrature of w), Wendland C4."""
    w = sp.lambdify(q, WC4.pieces[0].expr, "mpmath")
    s3 = float(companions(WC4).sigma_3)

    def mass(x):
        return 4 * mpmath.pi * s3 * mpmath.quad(lambda s: s * s * w(s), [0, min(x, 2)])

    phi = sp.lambdify(q, softening(WC4)[0].potential, "mpmath")
    for x in (0.3, 1.1, 1.9):
        tail = mpmath.quad(lambda s: mass(s) / s**2, [x, 2]) + mpmath.mpf(1) / 2
        assert abs(-tail - phi(x)) < 1e-13


def test_gaussian_potential_is_erf_over_q():
    c = companions(catalogue.get("gaussian"))
    (piece,) = c.softening
    assert sp.simplify(piece.potential + sp.erf(q) / q) == 0
    assert c.dphidh_at_0 == 2 / sp.sqrt(pi)
    assert c.neighbours == {1: None, 2: None, 3: None}
    assert "infinite support" in c.reasons["neighbours_3"]
    assert to_json(c)["softening"]["beyond"] is None


def test_not_normalisable_in_3d_says_why():
    c = companions(catalogue.get("super-gaussian"))
    data = to_json(c)
    assert c.sigma_3 is None and c.softening is None
    assert data["dphidh_at_0"]["defined"] is False and "3D is 0" in data["dphidh_at_0"]["reason"]
    assert data["softening"] == {"defined": False, "reason": c.reasons["softening"]}


def test_std_dev_is_the_full_second_moment():
    """M4 in 1D: the variance of the (normalised) cubic B-spline is 1/3 (four uniform(-1/2, 1/2) in h = 1/2 ... h:
    sum of 4 uniforms of width 1 has variance 4/12)."""
    c = companions(M4)
    assert c.std_dev[1] == sp.sqrt(R(1, 3))
    # 3D: 4 pi sigma_3 int q^4 w = 3 * the 1D variance of the 3D-normalised kernel along one axis
    assert c.std_dev[3] ** 2 == 4 * pi * c.sigma_3 * sp.integrate(q**4 * (1 - R(3, 2) * q**2 + R(3, 4) * q**3),
                                                                   (q, 0, 1)) + 4 * pi * c.sigma_3 * sp.integrate(
        q**4 * (2 - q)**3 / 4, (q, 1, 2))


def test_json_values_read_back():
    data = to_json(companions(WC4))
    for key in ("sigma_3", "softening_potential_at_0", "dphidh_at_0", "sigma_drag", "viscosity_factor"):
        assert abs(float(sp.sympify(data[key]["exact"])) - data[key]["value"]) <= 1e-15 * abs(data[key]["value"])
    assert data["hfact_equivalent"]["3"]["exact"] == "9*sqrt(65)/50"
    assert len(data["softening"]["pieces"]) == 1 and data["softening"]["beyond"]["potential"] == "-1/q"
