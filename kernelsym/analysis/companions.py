"""Companion functions of a kernel, exact: gravitational softening, the drag kernel, the viscosity factor, resolution.

What a production SPH code needs beside W and dW/dq, derived from the shape w(q) (3D unless stated;
sigma_3 = 1 / (4 pi I_2), I_n = \\int_0^R q^n w dq from :mod:`kernelsym.analysis.integrals`). With the
enclosed mass of a unit point smoothed by the 3D kernel and the tail integral

.. math:: M(q) = 4 \\pi \\sigma_3 \\int_0^q w(s) s^2 ds, \\qquad T(q) = 4 \\pi \\sigma_3 \\int_q^R w(s) s \\, ds,

Poisson's equation (G = 1, h = 1) gives the softened force and potential (Price & Monaghan 2007, MNRAS 374,
1347, Eqs. 22-24)

.. math:: f(q) = \\frac{M(q)}{q^2}, \\qquad \\phi(q) = -\\int_q^\\infty f = -\\frac{M(q)}{q} - T(q),

(by parts; f -> 1/q^2 and phi -> -1/q for q >= R), and

.. math:: \\frac{\\partial \\phi}{\\partial h} = -\\phi - q \\phi' = T(q), \\qquad
          g(q) = q f'(q) - f(q) = 4 \\pi \\sigma_3 q w(q) - 3 M(q)/q^2,

so phi(0) = -dphi/dh(0) = -4 pi sigma_3 I_1. The scalars:

- ``sigma_drag``: the 3D normalisation of the double-hump kernel q^2 w(q), 1 / (4 pi I_4) (Laibe & Price 2012);
- ``viscosity_factor``: \\int q^4 w' dq / \\int q^3 w' dq = (B_4 - 4 I_3) / (B_3 - 3 I_2) by parts, with
  B_n = sum over pieces of [q^n w] at their ends (0 for a kernel continuous and 0 at R): the ratio of the
  Monaghan (1997) to the Monaghan & Gingold (1983) dissipation normalisations (Phantom's ``av_factor``);
- ``std_dev[d]``: sqrt(\\int |r|^2 W dV_d) with W normalised in d dimensions = sqrt(I_{d+1} / I_{d-1}) (h = 1);
- ``hfact[d]``: the h/dx giving the standard deviation of the M4 cubic spline at h/dx = 6/5 (Dehnen & Aly 2012,
  MNRAS 425, 1068, Sect. 2.3), 6/5 std_M4[d] / std_dev[d]; ``neighbours[d]`` = V_d (R hfact[d])^d, the number of
  lattice cells of volume dx^d in the support ball (V_d = 2, pi, 4 pi / 3): 4 pi/3 2.4^3 = 57.9 for M4 in 3D.

The neighbour number needs a finite support: it is ``None`` with a reason for infinite support. The softening
of an infinite-support kernel is one piece on [0, oo) (the Gaussian's potential is -erf(q)/q); any softening is
``None`` with a reason where SymPy finds no closed form in time (:data:`~kernelsym.analysis.exact.SYMPY_SECONDS`
per antiderivative). Nothing here raises for a valid kernel: what is not defined says why in ``reasons``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from kernelsym.analysis import trig
from kernelsym.analysis.exact import (
    SYMPY_SECONDS,
    OutOfTime,
    as_float,
    constant_factor,
    is_finite_number,
    is_numeric,
    is_zero,
    tidy,
    time_limit,
    value_at,
)
from kernelsym.analysis.integrals import _antiderivatives, _power_times_function, power_and_rest, power_integral
from kernelsym.analysis.normalise import normalisation_status
from kernelsym.errors import KernelError
from kernelsym.kernel import Kernel
from kernelsym.symbols import q

__all__ = ["HFACT_M4", "Companions", "SofteningPiece", "companions", "softening", "to_json"]

#: the M4 cubic spline's h/dx that other kernels are matched to (Phantom's default, Dehnen & Aly 2012)
HFACT_M4 = sp.Rational(6, 5)
#: the volume of the unit ball in 1, 2, 3 D
BALL_VOLUME = {1: sp.Integer(2), 2: sp.pi, 3: sp.Rational(4, 3) * sp.pi}
_s = sp.Dummy("s", nonnegative=True)


@dataclass(frozen=True)
class SofteningPiece:
    """The softening on one piece [lo, hi) of the kernel (3D-normalised, G = h = 1, unit mass).

    Attributes
    ----------
    force : f(q) = M(q)/q^2, the magnitude of the (attractive) softened force.
    potential : phi(q) = -M(q)/q - T(q).
    dphidh : dphi/dh = -phi - q phi' = T(q).
    gsoft : q f'(q) - f(q).
    """

    lo: sp.Expr
    hi: sp.Expr
    force: sp.Expr
    potential: sp.Expr
    dphidh: sp.Expr
    gsoft: sp.Expr


#: beyond the support: a point mass
BEYOND = SofteningPiece(sp.Integer(0), sp.oo, 1 / q**2, -1 / q, sp.Integer(0), -3 / q**2)


@dataclass(frozen=True)
class Companions:
    """The companion quantities of one kernel (exact SymPy values; ``None`` where not defined, see ``reasons``).

    Attributes
    ----------
    kernel : Kernel
    sigma_3 : 3D normalisation of w as stored (Phantom's ``cnormk``).
    softening : tuple of SofteningPiece over [0, R) (beyond R: :data:`BEYOND`), or None.
    potential_at_0, dphidh_at_0 : phi(0) and dphi/dh(0) = -phi(0).
    sigma_drag : 3D normalisation of q^2 w(q) (Phantom's ``cnormk_drag``).
    viscosity_factor : \\int q^4 w' / \\int q^3 w' (Phantom's ``av_factor``).
    std_dev, hfact, neighbours : dicts d -> value, d = 1, 2, 3.
    reasons : dict key -> why that key is None.
    """

    kernel: Kernel
    sigma_3: sp.Expr | None
    softening: tuple[SofteningPiece, ...] | None
    potential_at_0: sp.Expr | None
    dphidh_at_0: sp.Expr | None
    sigma_drag: sp.Expr | None
    viscosity_factor: sp.Expr | None
    std_dev: dict
    hfact: dict
    neighbours: dict
    reasons: dict


# -- exact antiderivatives, piece by piece ---------------------------------------------------------

#: antiderivatives built by kernelsym.analysis.trig, with their atoms (for exact values at q = 0+ and oo)
_TRIG_PRIMITIVES: dict = {}


def _antiderivative(f: sp.Expr) -> sp.Expr:
    """An antiderivative in q of ``f``, term by term: ``Poly`` for the polynomial part, q^n g(a q + b)
    (g = exp, sin, cos, sinh, cosh) by parts as :mod:`~kernelsym.analysis.integrals` does, powers and products
    of sin/cos over powers of q in Si/Ci (:mod:`~kernelsym.analysis.trig`), the rest by SymPy within its time
    budget."""
    f = sp.expand(f)
    if trig.applies(f):  # sin^n(a q)/q^m and kin: product-to-sum, then Si/Ci (kernelsym.analysis.trig)
        found = trig.primitive(f)
        if found is not None:
            result = trig.expression(found)
            _TRIG_PRIMITIVES[result] = found  # its value at 0+ and oo from the atoms' expansions (_at)
            return result
    terms = sp.Add.make_args(f)
    poly = sp.Add(*[t for t in terms if t.is_polynomial(q)])
    total = sp.Poly(poly, q).integrate().as_expr() if poly != 0 else sp.Integer(0)
    for term in terms:
        if term.is_polynomial(q):
            continue
        c, g = constant_factor(term)
        simple = _power_times_function(g)
        if simple:
            n, fn = simple
            F = _antiderivatives(fn, n + 1)
            total += c * sum((-1)**j * sp.ff(n, j) * q**(n - j) * F[j] for j in range(n + 1))
            continue
        gauss = _power_times_gaussian(g)
        if gauss:
            total += c * _gaussian_antiderivative(*gauss)
            continue
        try:
            with time_limit(SYMPY_SECONDS):
                result = sp.integrate(g, q)
        except OutOfTime:
            result = None
        if result is None or result.has(sp.Integral):
            raise KernelError(f"no closed form for the antiderivative of {g}: the softening is not available")
        total += c * result
    return total


def _power_times_gaussian(g: sp.Expr) -> tuple[int, sp.Expr] | None:
    """(n, a) when g = q^n exp(a q^2) with a < 0 a constant; else None."""
    n, rest = power_and_rest(g)
    if len(rest) != 1 or not isinstance(rest[0], sp.exp):
        return None
    a = sp.expand(rest[0].args[0] / q**2)
    return (n, a) if not a.has(q) and a.is_negative else None


def _gaussian_antiderivative(n: int, a: sp.Expr) -> sp.Expr:
    """\\int q^n exp(a q^2) dq (a < 0): erf for n = 0, exp / (2a) for n = 1, then by parts
    (\\int q^n e = q^(n-1) e / (2a) - (n-1)/(2a) \\int q^(n-2) e)."""
    e = sp.exp(a * q**2)
    if n == 0:
        return sp.sqrt(sp.pi) / (2 * sp.sqrt(-a)) * sp.erf(sp.sqrt(-a) * q)
    if n == 1:
        return e / (2 * a)
    return q**(n - 1) * e / (2 * a) - sp.Rational(n - 1) / (2 * a) * _gaussian_antiderivative(n - 2, a)


def _at(expr: sp.Expr, point: sp.Expr, side: str) -> sp.Expr:
    """``expr`` at q = point, the one-sided limit where substitution fails (q -> oo: the limit); a primitive in
    Si/Ci from :mod:`~kernelsym.analysis.trig` at 0+ or oo from its atoms' expansions (None there: divergent)."""
    atoms = _TRIG_PRIMITIVES.get(expr)
    if atoms is not None and point in (0, sp.oo):
        value = trig.value_at(atoms, point)
        value = sp.nan if value is None else value
    elif point == sp.oo:
        try:
            with time_limit(SYMPY_SECONDS):
                value = sp.limit(expr, q, sp.oo)
        except (OutOfTime, NotImplementedError, ValueError):
            value = sp.nan
    else:
        value = value_at(expr, point, side)
    if not is_finite_number(value):
        raise KernelError(f"{expr} has no finite value at q = {point}: the softening is not available")
    return value


def _compact(expr: sp.Expr) -> sp.Expr:
    """A short exact form: expanded, then the terms with the same q-dependent factor gathered (their
    coefficients factored), so a Laurent polynomial stays one and cos(pi q/2) appears once."""
    expanded = sp.expand(expr)
    if expanded.is_polynomial(q) or sp.expand(expanded * q**8).is_polynomial(q):
        return expanded
    groups: dict = {}
    for term in sp.Add.make_args(expanded):
        coeff, dep = term.as_independent(q, as_Add=False)
        groups[dep] = groups.get(dep, sp.Integer(0)) + coeff
    return sp.Add(*[tidy(c) * dep for dep, c in groups.items()])


def _common_factor(kernel: Kernel) -> tuple[sp.Expr, list[sp.Expr]]:
    """(k, [g_i]) with every piece k g_i: a constant common to all pieces is kept out of the expansion."""
    split = [constant_factor(p.expr) for p in kernel.pieces]
    if len({k for k, _ in split}) == 1 and split[0][0].is_number:
        return split[0][0], [g for _, g in split]
    return sp.Integer(1), [p.expr for p in kernel.pieces]


@cache
def softening(kernel: Kernel) -> tuple[SofteningPiece, ...]:
    """The softened force, potential, dphi/dh and q f' - f on each piece of ``kernel`` (see the module docstring).

    Raises
    ------
    KernelError
        When w is not normalisable in 3D, or an antiderivative has no closed form in time.
    """
    norm = normalisation_status(kernel, 3)
    if not norm.normalisable:
        raise KernelError(f"kernel {kernel.id!r}: {norm.reason}; the softening needs sigma_3")
    factor, shapes = _common_factor(kernel)
    c = tidy(4 * sp.pi * norm.sigma * factor)
    pieces = kernel.pieces
    a2 = [_antiderivative(g * q**2) for g in shapes]
    a1 = [_antiderivative(g * q) for g in shapes]
    inner2 = [_at(a, p.hi, "-") - _at(a, p.lo, "+") for a, p in zip(a2, pieces, strict=True)]
    inner1 = [_at(a, p.hi, "-") - _at(a, p.lo, "+") for a, p in zip(a1, pieces, strict=True)]
    out = []
    for i, (p, g) in enumerate(zip(pieces, shapes, strict=True)):
        mass = sum(inner2[:i], sp.Integer(0)) + a2[i] - _at(a2[i], p.lo, "+")
        tail = _at(a1[i], p.hi, "-") - a1[i] + sum(inner1[i + 1:], sp.Integer(0))
        out.append(SofteningPiece(
            p.lo, p.hi, force=c * _compact(mass / q**2), potential=c * _compact(-mass / q - tail),
            dphidh=c * _compact(tail), gsoft=c * _compact(q * g - 3 * mass / q**2)))
    return tuple(out)


# -- the scalars ---------------------------------------------------------------------------------

def _boundary(kernel: Kernel, n: int) -> sp.Expr:
    """B_n: the sum over pieces of q^n w at the top minus at the bottom of each piece (one-sided)."""
    total = sp.Integer(0)
    for p in kernel.pieces:
        total += _at(q**n * p.expr, p.hi, "-") - _at(q**n * p.expr, p.lo, "+")
    return total


def _finite(value: sp.Expr, what: str, reasons: dict, key: str) -> sp.Expr | None:
    if is_finite_number(value) and not is_zero(value):
        return tidy(value)
    reasons[key] = f"{what} is {'0' if is_finite_number(value) else 'not finite'} ({value})"
    return None


def _m4_std() -> dict:
    from kernelsym.catalogue import get

    return {d: sp.sqrt(power_integral(get("b-spline"), d + 1) / power_integral(get("b-spline"), d - 1))
            for d in (1, 2, 3)}


def _resolution(kernel: Kernel, reasons: dict) -> tuple[dict, dict, dict]:
    std, hfact, neighbours = {}, {}, {}
    ref = _m4_std()
    for d in (1, 2, 3):
        lower, upper = power_integral(kernel, d - 1), power_integral(kernel, d + 1)
        ratio = upper / lower if is_finite_number(lower) and not is_zero(lower) else sp.nan
        if not is_finite_number(ratio) or bool(sp.N(ratio) <= 0):
            reasons[f"std_dev_{d}"] = reasons[f"hfact_{d}"] = reasons[f"neighbours_{d}"] = (
                f"the {d}D second moment is not a finite positive number ({ratio})")
            std[d] = hfact[d] = neighbours[d] = None
            continue
        std[d] = tidy(sp.sqrt(ratio))
        hfact[d] = tidy(HFACT_M4 * ref[d] / std[d])
        if kernel.compact:
            neighbours[d] = tidy(BALL_VOLUME[d] * (kernel.support * hfact[d]) ** d)
        else:
            neighbours[d] = None
            reasons[f"neighbours_{d}"] = "not defined: infinite support has no support ball to count neighbours in"
    return std, hfact, neighbours


@cache
def companions(kernel: Kernel) -> Companions:
    """Every companion quantity of ``kernel`` (see the module docstring); never raises for a valid kernel."""
    reasons: dict = {}
    norm = normalisation_status(kernel, 3)
    s3 = norm.sigma
    if s3 is None:
        reasons["sigma_3"] = norm.reason
    soft = None
    try:
        soft = softening(kernel)
    except KernelError as exc:
        reasons["softening"] = str(exc)
    phi0 = dphidh0 = None
    if s3 is not None:
        dphidh0 = _finite(4 * sp.pi * s3 * power_integral(kernel, 1), "4 pi sigma_3 I_1", reasons, "dphidh_at_0")
        phi0 = None if dphidh0 is None else -dphidh0
        if phi0 is None:
            reasons["softening_potential_at_0"] = reasons["dphidh_at_0"]
    else:
        reasons["dphidh_at_0"] = reasons["softening_potential_at_0"] = reasons["sigma_3"]
    drag = _finite(power_integral(kernel, 4), "I_4 = int q^4 w dq", reasons, "sigma_drag")
    drag = None if drag is None else tidy(1 / (4 * sp.pi * drag))
    try:
        top, bottom = _boundary(kernel, 4) - 4 * power_integral(kernel, 3), _boundary(kernel, 3) - 3 * power_integral(
            kernel, 2)
        ratio = top / bottom if is_finite_number(bottom) and not is_zero(bottom) else sp.nan
    except KernelError as exc:
        ratio = sp.nan
        reasons["viscosity_factor"] = str(exc)
    visc = _finite(ratio, "int q^4 w' dq / int q^3 w' dq", reasons, "viscosity_factor")
    std, hfact, neighbours = _resolution(kernel, reasons)
    return Companions(kernel, s3, soft, phi0, dphidh0, drag, visc, std, hfact, neighbours, reasons)


# -- plain data -----------------------------------------------------------------------------------

def _value(value, reason: str | None = None) -> dict:
    if value is None:
        return {"exact": None, "value": None, "numeric": False, "defined": False,
                "reason": reason or "not defined"}
    value = sp.sympify(value)
    return {"exact": str(value), "value": as_float(value), "numeric": is_numeric(value), "defined": True}


def _piece_json(p: SofteningPiece) -> dict:
    return {"lo": str(p.lo), "hi": str(p.hi), "force": str(p.force), "potential": str(p.potential),
            "dphidh": str(p.dphidh), "gsoft": str(p.gsoft)}


def to_json(c: Companions) -> dict:
    """The companions as plain data: each value ``{"exact": str, "value": float, "numeric", "defined"}``."""
    r = c.reasons
    soft = None
    if c.softening is not None:
        beyond = None
        if c.kernel.compact:
            beyond = {**_piece_json(BEYOND), "lo": str(c.kernel.support)}
        soft = {"pieces": [_piece_json(p) for p in c.softening], "beyond": beyond,
                "convention": "3D kernel, unit mass, G = h = 1: force = M(q)/q^2 (attractive), potential = "
                              "-int_q^oo force, dphidh = -potential - q dpotential/dq, gsoft = q dforce/dq - force"}
    return {
        "sigma_3": _value(c.sigma_3, r.get("sigma_3")),
        "softening_potential_at_0": _value(c.potential_at_0, r.get("softening_potential_at_0")),
        "dphidh_at_0": _value(c.dphidh_at_0, r.get("dphidh_at_0")),
        "sigma_drag": _value(c.sigma_drag, r.get("sigma_drag")),
        "viscosity_factor": _value(c.viscosity_factor, r.get("viscosity_factor")),
        "std_dev": {str(d): _value(c.std_dev[d], r.get(f"std_dev_{d}")) for d in (1, 2, 3)},
        "hfact_equivalent": {str(d): {**_value(c.hfact[d], r.get(f"hfact_{d}")),
                                      "neighbours": _value(c.neighbours[d], r.get(f"neighbours_{d}"))}
                             for d in (1, 2, 3)},
        "hfact_reference": "the h/dx giving the standard deviation of the M4 cubic spline at h/dx = 1.2; "
                           "neighbours = V_d (R h/dx)^d, V_d = 2, pi, 4 pi/3 (support-ball volume in units of dx^d)",
        "softening": soft if soft is not None else {"defined": False, "reason": r.get("softening")},
    }
