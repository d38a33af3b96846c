"""Exact analysis against the paper's Table 1 and literature values (Price 2012; Dehnen & Aly 2012)."""

import mpmath
import pytest
import sympy as sp

from kernelsym import catalogue
from kernelsym.analysis import (
    analyse,
    is_numeric,
    normalisation,
    normalisation_status,
    normalised,
    radial_integral,
    sigma,
    to_json,
)
from kernelsym.analysis.companions import companions
from kernelsym.analysis.exact import tidy
from kernelsym.catalogue import TABLE1, get
from kernelsym.errors import KernelError
from kernelsym.kernel import Kernel
from kernelsym.symbols import q

R = sp.Rational
pi = sp.pi


def _same(a, b) -> bool:
    """a == b exactly: ``cancel`` first (exact for rational functions of pi, Si(3 pi), log 2, ... as generators, and
    fast), ``simplify`` only when that leaves something (radicals)."""
    difference = sp.expand_log(sp.sympify(a) - sp.sympify(b), force=True)
    return difference == 0 or sp.cancel(difference) == 0 or sp.simplify(difference) == 0


def _shape(text, support):
    return Kernel.from_expression(text, support, name=f"shape {text}")


M4 = _shape("Piecewise(((2-q)**3/4 - (1-q)**3, q < 1), ((2-q)**3/4, q < 2), (0, True))", 2)
M6 = _shape("Piecewise(((3-q)**5 - 6*(2-q)**5 + 15*(1-q)**5, q < 1), ((3-q)**5 - 6*(2-q)**5, q < 2),"
            " ((3-q)**5, q < 3), (0, True))", 3)


# -- Eq. (1): normalisation and sigma_d -------------------------------------------------------

@pytest.mark.parametrize("kernel", TABLE1, ids=lambda k: k.id)
def test_table1_kernels_integrate_to_one_in_1d_exactly(kernel):
    assert normalisation(kernel, 1) == 1
    assert sigma(kernel, 1) == 1


@pytest.mark.parametrize("kernel, expected", [
    (M4, (R(2, 3), 10 / (7 * pi), 1 / pi)),
    (M6, (R(1, 120), 7 / (478 * pi), 1 / (120 * pi))),
    (get("m5-quartic-spline"), (R(1, 24), 96 / (1199 * pi), 1 / (20 * pi))),
    (get("wendland-c2-3d"), (R(3, 4), 7 / (4 * pi), 21 / (16 * pi))),
    (get("wendland-c4-3d"), (R(27, 32), 9 / (4 * pi), 495 / (256 * pi))),
    (get("wendland-c6-3d"), (R(15, 16), 39 / (14 * pi), 1365 / (512 * pi))),
    (get("gaussian"), (1, 1 / sp.sqrt(pi), 1 / pi)),
], ids=lambda v: getattr(v, "id", ""))
def test_sigma_matches_the_literature(kernel, expected):
    assert tuple(sigma(kernel, d) for d in (1, 2, 3)) == expected


@pytest.mark.parametrize("kernel_id, expected", [
    ("wendland-c2-1d", R(5, 8)), ("wendland-c4-1d", R(3, 4)), ("wendland-c6-1d", R(55, 64))])
def test_sigma_1_of_the_1d_wendland_forms(kernel_id, expected):
    assert sigma(get(kernel_id), 1) == expected


def test_normalisation_of_a_dimension_is_the_radial_integral_of_its_measure():
    kernel = get("cosine")
    assert _same(normalisation(kernel, 3), radial_integral(kernel, 4 * pi * q**2))
    assert _same(radial_integral(kernel, 1 + q), radial_integral(kernel, 1) + radial_integral(kernel, q))
    value = mpmath.quad(sp.lambdify(q, kernel.pieces[0].expr * (1 + q), "mpmath"), [0, 2])
    assert abs(float(radial_integral(kernel, 1 + q)) - float(value)) < 1e-14


def test_inverse_x_2_sigma_keeps_the_logarithm_exact():
    s2 = sigma(get("inverse-x-2"), 2)
    assert s2.has(sp.log) and not is_numeric(s2)
    # \int_0^2 q (1/(2+q) + (q-6)/16) dq = 17/12 - 2 log 2
    assert _same(1 / s2, 2 * pi * (R(17, 12) - 2 * sp.log(2)) / (sp.log(4) - R(5, 4)))


def test_user_kernel_normalised_on_request():
    text = "(1-q/2)**3*(3*q/2+1)"
    assert sigma(Kernel.from_expression(text, "2"), 1) == R(5, 8)
    kernel = normalised(Kernel.from_expression(text, "2"), 1)
    assert normalisation(kernel, 1) == 1 and sigma(kernel, 1) == 1
    assert sp.expand(kernel.w - R(5, 8) * (1 - q / 2)**3 * (3 * q / 2 + 1)) == 0


def test_super_gaussian_is_not_normalisable_in_3d():
    kernel = get("super-gaussian")
    status = normalisation_status(kernel, 3)
    assert status.integral == 0 and status.sigma is None and not status.normalisable
    assert "is 0" in status.reason
    with pytest.raises(KernelError, match="3D"):
        sigma(kernel, 3)
    data = to_json(analyse(kernel), 3)["sigma"]["3"]
    assert data["exact"] is None and data["value"] is None and data["normalisable"] is False and data["reason"]


@pytest.mark.parametrize("text", ["1/(q+1)", "1/(1+q**2)**(1/2)"])
def test_divergent_1d_normalisation_is_a_kernel_error(text):
    with pytest.raises(KernelError, match="diverges"):
        analyse(Kernel.from_expression(text, "inf"))


def test_divergence_in_higher_dimensions_is_reported_not_raised():
    a = analyse(Kernel.from_expression("1/(1+q**2)", "inf"))
    assert a.sigma(1) == 1 / pi
    assert not a.normalisations[2].normalisable and "diverges" in a.normalisations[3].reason
    assert a.variance == sp.oo and a.std is None


def test_numeric_fallback_when_sympy_finds_no_closed_form():
    kernel = Kernel.from_expression("1/(1+q**2+q**5)", "inf", name="no closed form")
    status = normalisation_status(kernel, 1)
    assert status.numeric and isinstance(status.integral, sp.Float)
    with mpmath.workdps(30):
        reference = 2 * mpmath.quad(lambda x: 1 / (1 + x**2 + x**5), [0, mpmath.inf])
        assert abs(mpmath.mpf(status.integral._mpf_) - reference) < mpmath.mpf(10) ** -27
    data = to_json(analyse(kernel), 1)
    assert data["normalisation"]["numeric"] is True and data["numeric"] is True
    assert abs(float(sp.sympify(data["normalisation"]["exact"])) - float(reference)) < 1e-15
    assert data["moments"]["4"]["exact"] == "oo" and data["moments"]["4"]["value"] is None


def test_complex_values_inside_the_support_are_refused():
    kernel = Kernel.from_expression("acos(q)", "2")  # real on [0, 1], complex on (1, 2)
    assert "not real" in normalisation_status(kernel, 1).reason and not normalisation_status(kernel, 3).normalisable
    with pytest.raises(KernelError, match="not real"):
        analyse(kernel)
    assert analyse(Kernel.from_expression("acos(q/2)", "2")).positive.holds  # real on [0, 2]


def test_exact_forms_factor_exponentials_as_opaque_atoms():
    """tidy must not read exp(-1000) as E**(-1000) and factor 1 - exp(-1000) into cyclotomic polynomials."""
    value = tidy(1 - sp.exp(-1000))
    assert value == 1 - sp.exp(-1000) and sp.count_ops(value) < 5
    truncated = Kernel.from_expression("q*exp(-q**2)", "1000")  # I_0 = (1 - exp(-10**6))/2
    assert sp.sympify(str(normalisation(truncated, 1))) == 1 - sp.exp(-10**6)


# -- moments, Eq. (3) --------------------------------------------------------------------------

@pytest.mark.parametrize("kernel_id, variance, fourth", [
    ("b-spline", R(1, 3), R(3, 10)),  # sum of 4 uniform variables on [-1/2, 1/2]: 4/12, 4/80 + 3*4*3/144
    ("q-spline", R(1, 2), R(7, 10)),  # sum of 6: 6/12, 6/80 + 3*6*5/144
    ("m5-quartic-spline", R(5, 12), R(23, 48)),  # sum of 5: 5/12, 5/80 + 3*5*4/144
    ("gaussian", R(1, 2), R(3, 4)),
])
def test_moments_match_probability_distributions(kernel_id, variance, fourth):
    a = analyse(get(kernel_id))
    assert a.moments == (1, 0, variance, 0, fourth)
    assert a.variance == variance and a.std == sp.sqrt(variance)


def test_error_order_is_4_only_for_the_super_gaussian():
    assert analyse(get("super-gaussian")).moments[2] == 0
    orders = {k.id: analyse(k).error_order for k in catalogue.CATALOGUE}
    assert orders.pop("super-gaussian") == 4
    assert set(orders.values()) == {2}


def test_moments_agree_with_direct_quadrature():
    for kernel_id in ("cosine", "inverse-x-2", "double-b-spline"):
        kernel, a = get(kernel_id), analyse(get(kernel_id))
        for k in (2, 4):
            total = sum(mpmath.quad(sp.lambdify(q, 2 * q**k * p.expr, "mpmath"), [float(p.lo), float(p.hi)])
                        for p in kernel.pieces)
            assert abs(float(a.moments[k]) - float(total)) < 1e-13


# -- Eq. (8): criterion 2 -----------------------------------------------------------------------

def test_dwdq_at_zero_is_table_1():
    values = {k.id: analyse(k).dwdq_at_0 for k in TABLE1}
    assert values.pop("quadric-1") == R(-3, 4)
    inverse = values.pop("inverse-x-2")
    assert _same(inverse, -3 / (16 * (sp.log(4) - R(5, 4))))
    assert round(float(inverse), 2) == -1.38
    assert set(values.values()) == {0}
    assert [k.id for k in TABLE1 if not analyse(k).criterion2] == ["quadric-1", "inverse-x-2"]


def test_derivatives_per_piece_and_w0():
    a = analyse(get("b-spline"))
    assert [sp.expand(d) for d in a.dw] == [R(3, 2) * q**2 - 2 * q, sp.expand(-(2 - q)**2 / 2)]
    assert [sp.expand(d) for d in a.d2w] == [3 * q - 2, 2 - q]
    assert a.w0 == R(2, 3) and a.support == 2
    assert analyse(get("gaussian")).support is None


# -- continuity ---------------------------------------------------------------------------------

def _jumps(kernel_id):
    return [(n.q, n.kind, n.jump_order) for n in analyse(get(kernel_id)).knots]


def test_b_spline_third_derivative_jumps_class_c2():
    assert _jumps("b-spline") == [(0, "origin", 3), (1, "interior", 3), (2, "edge", 3)]
    assert analyse(get("b-spline")).continuity_class == 2


def test_q_spline_is_c4_and_m5_is_c3():
    assert _jumps("q-spline") == [(0, "origin", 5), (1, "interior", 5), (2, "interior", 5), (3, "edge", 5)]
    assert analyse(get("q-spline")).continuity_class == 4
    assert analyse(get("m5-quartic-spline")).continuity_class == 3


def test_continuity_class_of_every_table_1_kernel():
    """C^k by hand: the odd power at 0 (q^3 in B-spline, Thrice, Quartic; q^5 in Double B-spline, Q-spline), the
    order of the zero at R ((2 - q)^3, (2 - q)^2 for Thrice, a simple zero for Quadric 2), the cusp of Quadric 1
    and 1/X, 2 at 0; the Gaussian is smooth."""
    classes = {k.id: analyse(k).continuity_class for k in TABLE1}
    assert classes == {"gaussian": None, "b-spline": 2, "double-b-spline": 2, "q-spline": 4, "quadric-1": 0,
                       "quadric-2": 0, "thrice": 1, "quartic": 2, "cosine": 2, "inverse-x-2": 0}
    assert [n.jump_order for n in analyse(get("quadric-2")).knots] == [None, 1]
    assert [n.jump_order for n in analyse(get("thrice")).knots] == [3, 2]
    assert [n.jump_order for n in analyse(get("double-b-spline")).knots] == [5, 3, 3]


def test_quadric_1_has_a_cusp_at_the_origin():
    a = analyse(get("quadric-1"))
    assert a.origin_odd_order == 1 and a.continuity_class == 0


@pytest.mark.parametrize("family, smoothness", [("c2", 2), ("c4", 4), ("c6", 6)])
def test_wendland_classes(family, smoothness):
    one, three = analyse(get(f"wendland-{family}-1d")), analyse(get(f"wendland-{family}-3d"))
    assert one.continuity_class == three.continuity_class == smoothness
    # the 1D form meets zero with the same order at the edge, the 3D form one order smoother there
    assert [n.jump_order for n in one.knots] == [smoothness + 1] * 2
    assert [n.jump_order for n in three.knots] == [smoothness + 1, smoothness + 2]


def test_smooth_kernels_and_a_discontinuous_one():
    assert analyse(get("gaussian")).continuity_class is None
    assert analyse(get("cosine")).continuity_class == 2  # (1 - q^2/4)(1 + cos(pi q/2)) has a triple zero at 2
    steps = analyse(Kernel.from_expression("Piecewise((1, q < 1), (1/2, q < 2), (0, True))", "2"))
    assert [n.jump_order for n in steps.knots] == [None, 0, 0] and steps.continuity_class == -1
    root = analyse(Kernel.from_expression("q**(3/2)*(2-q)", "2"))
    assert root.knots[0].jump_order == 2  # the second derivative is infinite at 0+


# -- sign ---------------------------------------------------------------------------------------

def test_double_b_spline_rises_then_falls():
    a = analyse(get("double-b-spline"))
    assert a.w0 == 0 and a.positive.holds
    assert not a.monotone.holds and not a.monotone.numeric
    assert 0 < a.monotone.counterexample < 1


def test_super_gaussian_goes_negative_beyond_sqrt_3_2():
    a = analyse(get("super-gaussian"))
    assert not a.positive.holds and not a.positive.numeric
    assert a.positive.counterexample > sp.sqrt(R(3, 2))
    assert not a.monotone.holds


@pytest.mark.parametrize("kernel", TABLE1, ids=lambda k: k.id)
def test_table1_kernels_are_positive(kernel):
    a = analyse(kernel)
    assert a.positive.holds
    assert a.monotone.holds == (kernel.id != "double-b-spline")


def test_positivity_decided_numerically_where_roots_are_out_of_reach():
    a = analyse(get("cosine"))
    assert a.monotone.holds and a.monotone.numeric
    wiggle = analyse(Kernel.from_expression("(2 - q)**2*(2 + cos(5*q))", "2"))
    assert wiggle.positive.holds and not wiggle.positive.numeric  # 2 + cos(5q) has no root: solveset says so
    assert not wiggle.monotone.holds and wiggle.monotone.numeric
    assert wiggle.dw[0].subs(q, wiggle.monotone.counterexample) > 0


# -- exact strings read back --------------------------------------------------------------------

def _values(data):
    if isinstance(data, dict):
        if "exact" in data and "value" in data:
            yield data
        for value in data.values():
            yield from _values(value)
    elif isinstance(data, list):
        for value in data:
            yield from _values(value)


@pytest.mark.parametrize("kernel", catalogue.CATALOGUE, ids=lambda k: k.id)
def test_exact_strings_read_back_with_sympify(kernel):
    a = analyse(kernel)
    data = to_json(a, 2)
    exprs = [a.normalisations[2].integral, a.variance, a.dwdq_at_0, *a.moments]
    exprs += [n.sigma for n in a.normalisations.values() if n.sigma is not None]
    for expr in exprs:
        assert _same(sp.sympify(str(expr)), expr)
    for value in _values(data):
        if value["exact"] is not None and value["value"] is not None:
            assert abs(float(sp.sympify(value["exact"])) - value["value"]) <= 1e-15 * max(1, abs(value["value"]))


def _exact_fields(a, dim):
    """Every {"exact", "value"} field of ``to_json(a, dim)`` by its path, with the SymPy value it prints."""
    fields = {("normalisation",): a.normalisations[dim].integral, ("variance",): a.variance, ("std",): a.std,
              ("w0",): a.w0, ("dwdq_at_0",): a.dwdq_at_0}
    fields |= {("sigma", str(d)): n.sigma for d, n in a.normalisations.items()}
    fields |= {("moments", str(k)): m for k, m in enumerate(a.moments)}
    c = companions(a.kernel)
    fields |= {("companions", key): getattr(c, attr) for key, attr in (
        ("sigma_3", "sigma_3"), ("softening_potential_at_0", "potential_at_0"), ("dphidh_at_0", "dphidh_at_0"),
        ("sigma_drag", "sigma_drag"), ("viscosity_factor", "viscosity_factor"))}
    for d in (1, 2, 3):
        fields[("companions", "std_dev", str(d))] = c.std_dev[d]
        fields[("companions", "hfact_equivalent", str(d))] = c.hfact[d]
        fields[("companions", "hfact_equivalent", str(d), "neighbours")] = c.neighbours[d]
    return fields


def _paths(data, path=()):
    if isinstance(data, dict):
        if "exact" in data and "value" in data:
            yield path, data
        for key, value in data.items():
            yield from _paths(value, (*path, key))


@pytest.mark.parametrize("kernel", catalogue.CATALOGUE, ids=lambda k: k.id)
def test_every_exact_field_reads_back_to_the_same_sympy_value(kernel):
    """sympify(exact) is the very SymPy value (structurally), in every field, 1-3 D; the pieces read back too."""
    a = analyse(kernel)
    for dim in (1, 2, 3):
        data, expected = to_json(a, dim), _exact_fields(a, dim)
        found = dict(_paths(data))
        assert set(found) == set(expected)
        for path, field in found.items():
            if expected[path] is None:
                assert field["exact"] is None and field["value"] is None, path
                continue
            back = sp.sympify(field["exact"])
            assert back == expected[path] or _same(back, expected[path]), (path, field["exact"])
            if field["value"] is not None:
                assert abs(float(back) - field["value"]) <= 1e-15 * max(1.0, abs(field["value"])), path
    for piece, text in zip(a.pieces, data["pieces"], strict=True):
        assert sp.sympify(text["lo"]) == piece.lo and sp.sympify(text["hi"]) == piece.hi
        assert sp.sympify(text["w"], locals={"q": q}) == piece.expr
