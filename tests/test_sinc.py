"""The sinc kernels S_n (Cabezon, Garcia-Senz & Relano 2008) as catalogue rows: exact analysis, generated code.

w = [sin(pi q/2) / (pi q/2)]^n on [0, 2) (their v = q = r/h, support 2h, w(0) = 1, B_n = sigma_d). Exact answers:
sin^3 x = (3 sin x - sin 3x)/4 gives the S_3 normalisations in Si and Ci (docs/glass-gresho.md, "Catalogue"); w is
even and analytic at 0 (every odd derivative 0); at q = 2, with t = 2 - q, w = (sin(pi t/2)/(pi q/2))^n = (t/2)^n
(1 + O(t)), so the first non-zero derivative from the left is the n-th, (-1)^n n!/2^n: C^(n-1).
"""

import math

import mpmath
import numpy as np
import pytest
import sympy as sp

from kernelsym import catalogue
from kernelsym.analysis import analyse, continuity, sigma, smoothness, to_json
from kernelsym.analysis.smoothness import MAX_ORDER, taylor
from kernelsym.kernel import Kernel
from kernelsym.numeric.codegen import numeric
from kernelsym.symbols import q

ROWS = [f"sinc-{n}" for n in catalogue.SINC_ROWS]
Si, Ci, pi = sp.Si, sp.Ci, sp.pi


def _same(a, b) -> bool:
    """Exact equality of two constants in pi, Si, Ci, log: ``cancel`` with those as generators."""
    return sp.cancel(sp.expand_log(sp.sympify(a) - sp.sympify(b), force=True)) == 0


def _quad(n, d, dps=40):
    """int w dV_d of S_n by mpmath (tanh-sinh on (0, 2)), independent of kernelsym."""
    measure = (lambda r: 2, lambda r: 2 * mpmath.pi * r, lambda r: 4 * mpmath.pi * r**2)[d - 1]
    with mpmath.workdps(dps):
        return mpmath.quad(lambda r: measure(r) * mpmath.sinc(mpmath.pi * r / 2) ** n, [0, 2])


def _rel(value, reference) -> float:
    """|value / reference - 1| at 40 digits (value a SymPy constant, reference an mpmath number)."""
    with mpmath.workdps(40):
        return float(abs(mpmath.mpf(sp.N(value, 45)) / reference - 1))


def test_the_rows_are_in_the_catalogue_with_their_reference():
    for n, kernel_id in zip(catalogue.SINC_ROWS, ROWS, strict=True):
        kernel = catalogue.get(kernel_id)
        assert kernel == catalogue.sinc(n) and kernel in catalogue.CATALOGUE
        assert kernel.support == 2 and kernel.number is None and kernel.knots == ()
        assert "Cabezon, Garcia-Senz & Relano (2008), J. Comput. Phys. 227, 8523" in kernel.references
    assert catalogue.same_as("sinc-3") == []


def test_s3_normalisation_is_the_si_ci_closed_form_in_1_2_3d():
    """The docs' closed forms, exactly: (4/pi)(9 Si(3pi) - 3 Si(pi))/8, (6/pi)(Ci(pi) - Ci(3pi) + ln 3),
    (8/pi^2)(3 Si(pi) - Si(3pi))."""
    a = analyse(catalogue.get("sinc-3"))
    closed = {1: 4 / pi * (9 * Si(3 * pi) - 3 * Si(pi)) / 8, 2: 6 / pi * (Ci(pi) - Ci(3 * pi) + sp.log(3)),
              3: 8 / pi**2 * (3 * Si(pi) - Si(3 * pi))}
    for d, value in closed.items():
        norm = a.normalisations[d]
        assert not norm.numeric and _same(norm.integral, value) and _same(norm.sigma, 1 / value)
        assert _rel(norm.integral, _quad(3, d)) < 1e-30


@pytest.mark.parametrize("kernel_id", ROWS)
def test_normalisation_is_exact_and_agrees_with_quadrature(kernel_id):
    """Every sigma_d and moment in closed form (no mpmath fallback), equal to quadrature to 30 digits."""
    kernel = catalogue.get(kernel_id)
    n = int(kernel_id.split("-")[1])
    a = analyse(kernel)
    for d in (1, 2, 3):
        norm = a.normalisations[d]
        assert not norm.numeric and (norm.integral.has(Si) or norm.integral.has(Ci))
        assert _rel(norm.integral, _quad(n, d)) < 1e-30
    with mpmath.workdps(40):
        m2 = 2 * mpmath.quad(lambda r: r**2 * mpmath.sinc(mpmath.pi * r / 2) ** n, [0, 2]) / _quad(n, 1)
    assert not a.variance.has(sp.Float) and _rel(a.variance, m2) < 1e-30
    assert a.error_order == 2


@pytest.mark.parametrize("kernel_id", ROWS)
def test_value_and_slope_at_zero(kernel_id):
    a = analyse(catalogue.get(kernel_id))
    assert a.w0 == a.sigma(1)  # w(0) = 1 exactly: W(0) = sigma_1
    assert a.dwdq_at_0 == 0 and a.criterion2


@pytest.mark.parametrize("kernel_id", ROWS)
def test_continuity_analytic_at_zero_order_n_at_the_edge(kernel_id):
    kernel = catalogue.get(kernel_id)
    n = int(kernel_id.split("-")[1])
    origin, edge = continuity(kernel)
    assert (origin.kind, origin.jump_order, origin.unknown_order) == ("origin", None, None)
    assert (edge.kind, edge.q, edge.jump_order, edge.unknown_order) == ("edge", 2, n, None)
    a = analyse(kernel)
    assert a.continuity_class == n - 1 and a.continuity_exact
    at_zero = taylor(kernel.pieces[0].expr, sp.Integer(0))
    assert all(at_zero[k] == 0 for k in range(1, MAX_ORDER + 1, 2)) and at_zero[0] == 1
    assert at_zero[2] == -n * pi**2 / 12  # sinc^n(x) = 1 - n x^2/6 + ..., x = pi q/2
    at_edge = taylor(kernel.pieces[0].expr, sp.Integer(2), "-")
    assert all(at_edge[k] == 0 for k in range(n)) and sp.simplify(at_edge[n] - (-1) ** n * sp.factorial(n) / 2**n) == 0


@pytest.mark.parametrize("kernel_id", ROWS)
def test_the_whole_analysis_is_exact_within_its_budget(kernel_id):
    """analyse() enforces ANALYSIS_SECONDS itself (a KernelError past it): that it returns is the budget check;
    every value is closed-form but the monotonicity verdict (dW/dq has no zeros SymPy lists: a 1000-point grid)."""
    a = analyse(catalogue.get(kernel_id))
    data = to_json(a, 3)
    assert a.positive.holds and not a.positive.numeric and a.monotone.holds and a.monotone.numeric
    assert data["numeric"] and not any(v["numeric"] for v in data["sigma"].values())
    assert not data["normalisation"]["numeric"] and not data["variance"]["numeric"]
    companions = data["companions"]
    for key in ("sigma_3", "softening_potential_at_0", "dphidh_at_0", "sigma_drag", "viscosity_factor"):
        assert companions[key]["defined"] and not companions[key]["numeric"], key
    assert companions["softening"]["pieces"][0]["force"].count("Si(") >= 2


def test_a_user_kernel_of_the_same_shape_gets_the_same_treatment():
    """Not special-cased: (sin q / q)^4 on [0, 3) from text (as --expr gives it): closed forms, the Taylor series at
    0 (analytic), a jump of w itself at q = 3 (w(3) != 0)."""
    kernel = Kernel.from_expression("Piecewise(((sin(q)/q)**4, q < 3), (0, True))", 3, name="sinc4 on 3")
    a = analyse(kernel)
    with mpmath.workdps(40):
        exact = 4 * mpmath.pi * mpmath.quad(lambda r: r**2 * mpmath.sinc(r) ** 4, [0, 3])
    assert not a.normalisations[3].numeric and _rel(a.normalisations[3].integral, exact) < 1e-30
    assert a.dwdq_at_0 == 0 and [(k.jump_order, k.unknown_order) for k in a.knots] == [(None, None), (0, None)]
    assert a.continuity_class == -1 and a.continuity_exact


def test_an_undecided_limit_is_unknown_not_a_jump(monkeypatch):
    """Where neither substitution nor a Taylor series gives d^3w/dq^3 at 0 and the limit times out (value_at's nan),
    the origin is undecided from order 3 on: no jump is reported and the class is a lower bound."""
    kernel = Kernel.from_expression("Piecewise(((sin(pi*q/2)/(pi*q/2))**5, q < 2), (0, True))", 2, name="undecided")
    third = smoothness.derivatives(kernel, 3)[0]
    real_taylor = smoothness.taylor

    def fake_value_at(expr, point, side="+"):
        return sp.nan if expr == third else real_taylor(expr, point, side)[0]

    monkeypatch.setattr(smoothness, "taylor", lambda expr, point, side="+": None)
    monkeypatch.setattr(smoothness, "value_at", fake_value_at)
    origin, edge = smoothness.continuity.__wrapped__(kernel)
    assert (origin.jump_order, origin.unknown_order, origin.decided) == (None, 3, False)
    assert (edge.jump_order, edge.unknown_order) == (5, None)
    assert smoothness.continuity_class((origin, edge)) == 2 and not smoothness.continuity_exact((origin, edge))
    assert smoothness.continuity_exact((edge,)) and smoothness.continuity_class((edge,)) == 4
    data = to_json(analyse(kernel))  # the analysis (and its JSON) say so too
    assert data["continuity_class"] == 2 and data["continuity_exact"] is False
    assert [(c["kind"], c["jump_order"], c["unknown_order"]) for c in data["continuity"]] == [
        ("origin", None, 3), ("edge", 5, None)]


def _exact_column(kernel, dim, order):
    """x -> sigma_d w^(order)(x) at 50 digits; at x = 0 (0/0 there) the value from the exact Taylor series."""
    expr = sp.diff(sigma(kernel, dim) * kernel.pieces[0].expr, q, order)
    f = sp.lambdify(q, expr, "mpmath")
    at_zero = mpmath.mpf(sp.N(sp.series(expr, q, 0, 1).removeO(), 60))
    return lambda x: at_zero if x == 0 else (f(mpmath.mpf(x)) if x < 2 else mpmath.mpf(0))


@pytest.mark.parametrize(("kernel_id", "dim"), [(i, 1) for i in ROWS] + [("sinc-3", 3), ("sinc-7", 3)])
def test_generated_code_matches_mpmath(kernel_id, dim):
    """tests/test_codegen.py's tolerance, never loosened: |generated - exact| <= 1e-14 |exact| where |exact| >= max/10,
    <= 1e-14 max elsewhere, for w, w', w''; with points at 0, inside the Taylor branch near 0, at its end, and at the
    edge. dw(0) is exactly 0 and w(0) is sigma_d."""
    kernel = catalogue.get(kernel_id)
    nk = numeric(kernel, dim)
    cut = float(nk.source.split("if q < ")[1].split(":")[0])
    xs = np.concatenate([np.linspace(0.0, 2.04, 205), [1e-12, 1e-6, 1e-3, np.nextafter(cut, 0.0), cut,
                                                       np.nextafter(cut, 3.0), np.nextafter(2.0, 0.0), 2.0]])
    assert nk.dw(0.0) == 0.0 and nk.w(0.0) == pytest.approx(float(sigma(kernel, dim)), rel=2e-16)
    assert nk.w(1e-300) == nk.w(0.0) and nk.d2w(1e-300) == nk.d2w(0.0) and abs(nk.dw(1e-300)) < 1e-299
    with mpmath.workdps(50):
        for order, f in enumerate((nk.w, nk.dw, nk.d2w)):
            exact_f = _exact_column(kernel, dim, order)
            exact = np.array([float(exact_f(x)) for x in xs])
            err = np.abs(np.array([f(x) for x in xs]) - exact)
            scale = np.abs(exact).max()
            tol = np.where(np.abs(exact) >= scale / 10, 1e-14 * np.abs(exact), 1e-14 * scale)
            bad = np.flatnonzero(err > tol)
            assert bad.size == 0, f"order {order}: q = {xs[bad[:3]]}, error {err[bad[:3]]}, tol {tol[bad[:3]]}"
    assert all(nk.wdw(x) == (nk.w(x), nk.dw(x)) for x in xs)


def test_generated_source_is_deterministic_and_says_where_the_taylor_branch_is():
    from kernelsym.numeric.codegen import generate_source

    kernel = catalogue.get("sinc-5")
    source = generate_source(kernel, 2)
    assert source == generate_source(kernel, 2)
    assert "Taylor polynomial of degree 40" in source and "q2 = q*q" in source
    assert "if q == 0.0" not in source and math.isfinite(float(source.split("if q < ")[1].split(":")[0]))


def _zero(expr) -> bool:
    """expr == 0 exactly for a sum of sin, cos (of multiples of q), Si, Ci and powers of q: in exponentials, expanded
    (``simplify`` cannot show sin^5 x = (10 sin x - 5 sin 3x + sin 5x)/16)."""
    expanded = sp.expand(sp.expand(expr).rewrite(sp.exp))
    return expanded == 0 or sp.cancel(expanded) == 0  # cancel: denominators equal up to their sign


@pytest.mark.parametrize("kernel_id", ROWS)
def test_softening_solves_poissons_equation_and_meets_the_point_mass(kernel_id):
    """tests/test_companions.py's identities, decided exactly: phi' = f, (q^2 f)'/q^2 = 4 pi sigma_3 w,
    dphi/dh = -phi - q phi', g = q f' - f; phi, f, dphi/dh equal -1/q, 1/q^2, 0 at R = 2; phi(0) = -4 pi sigma_3 I_1."""
    from kernelsym.analysis.companions import BEYOND, companions

    kernel = catalogue.get(kernel_id)
    c = companions(kernel)
    (p,), piece = c.softening, kernel.pieces[0]
    assert _zero(sp.diff(p.potential, q) - p.force)
    assert _zero(sp.diff(q**2 * p.force, q) / q**2 - 4 * pi * c.sigma_3 * piece.expr)
    assert _zero(p.dphidh - (-p.potential - q * sp.diff(p.potential, q)))
    assert _zero(p.gsoft - (q * sp.diff(p.force, q) - p.force))
    for name in ("potential", "force", "dphidh"):
        assert _same(getattr(p, name).subs(q, 2), getattr(BEYOND, name).subs(q, 2)), name
    phi = sp.lambdify(q, p.potential, "mpmath")
    with mpmath.workdps(60):  # phi(q) = phi(0) + O(q^2); the printed form cancels ~ q^-4 terms near 0
        assert abs(phi(mpmath.mpf("1e-8")) - mpmath.mpf(sp.N(c.potential_at_0, 65))) < 1e-13


def test_the_fourier_transform_is_negative_somewhere_as_the_scan_finds():
    """fourier_sign's minimum for S_3 in 1D against a direct quadrature of 2 sigma_1 int_0^2 w(q) cos(k q) dq."""
    from kernelsym.analysis.fourier import fourier_sign

    kernel = catalogue.get("sinc-3")
    result = fourier_sign(kernel, 1)
    with mpmath.workdps(30):
        s1 = mpmath.mpf(sp.N(sigma(kernel, 1), 35))
        direct = 2 * s1 * mpmath.quad(lambda r: mpmath.sinc(mpmath.pi * r / 2) ** 3 * mpmath.cos(result["k_min"] * r),
                                      [0, 2])
    assert not result["nonnegative"] and direct < 0 and abs(float(direct) - result["min"]) < 1e-10


def test_exports_refuse_with_their_reason():
    """The softening is exact in Si and Ci, which Fortran, C and Python's math lack: Phantom, C and Python exports
    are refused (KernelError naming the function), SWIFT refuses a non-polynomial piece."""
    from kernelsym.errors import KernelError
    from kernelsym.export import export

    kernel = catalogue.get("sinc-3")
    for fmt, reason in (("phantom", "needs Ci,"), ("c", "needs Ci, Si,"), ("python", "needs Ci, Si,"),
                        ("swift", "not a polynomial")):
        with pytest.raises(KernelError, match=reason):
            export(kernel, fmt)


def test_a_user_kernel_normalised_in_si_is_analysed_and_exported():
    """(sin q/q)^4 --normalise: sigma_1 is a constant in Si; the kernel is accepted (its w(0) is decided in
    digits), analysed (the numeric checks read the constant as a Float) and exported to PySPH (no 0/0 at q = 0)."""
    from kernelsym.analysis.normalise import normalised
    from kernelsym.export.pysph import render

    k = normalised(Kernel.from_expression("(sin(q)/q)**4", 3), 1)
    assert k.w.has(sp.Si)
    assert abs(float(sigma(k, 1)) - 1.0) < 1e-12
    assert analyse(k).w0 is not None
    assert "def get_deltap" in render(k, ["test"])
