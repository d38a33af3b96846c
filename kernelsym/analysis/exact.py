"""Exact values: when a value is numeric, zero or finite, its canonical form, and SymPy's time budget.

The analysis is exact until proven impossible. Where SymPy gives no closed form (or needs more than
:data:`SYMPY_SECONDS`), a value is computed by mpmath at :data:`DPS` digits and held as a
``sympy.Float``: a value is *numeric* exactly when it contains a ``Float`` (:func:`is_numeric`; the
parser makes every decimal literal exact, so exact input never yields one otherwise).
"""

from __future__ import annotations

from functools import cache

import mpmath
import sympy as sp

from kernelsym.parse.timelimit import OutOfTime, time_limit  # re-exported: the analysis modules import them from here
from kernelsym.symbols import q

#: digits of the mpmath fallback (quadrature and sign grids)
DPS = 30
#: wall-clock budget of one SymPy integration or equation solve before the numeric fallback
SYMPY_SECONDS = 5.0

NOT_FINITE = (sp.oo, sp.S.NegativeInfinity, sp.zoo, sp.nan)


def is_numeric(value) -> bool:
    """True when ``value`` came from the mpmath fallback (it holds a ``sympy.Float``)."""
    return isinstance(value, sp.Basic) and value.has(sp.Float)


def is_finite_number(value) -> bool:
    """True for a finite real constant (no infinity, NaN or unevaluated ``Integral``)."""
    value = sp.sympify(value)
    return bool(value.is_number) and not value.has(sp.Integral, *NOT_FINITE) and value.is_real is not False


def float_constants(expr: sp.Expr) -> sp.Expr:
    """``expr`` with every constant in Si/Ci (an exact sinc normalisation) as a 30-digit Float: NumPy has no Si."""
    return expr.replace(lambda e: e.is_number and e.has(sp.Si, sp.Ci) and not e.is_Float,
                        lambda e: sp.Float(sp.N(e, 30), 30))


def is_zero(value) -> bool:
    """Decide ``value == 0``: structurally, by SymPy's ``is_zero``, else at 50 digits (below 1e-45).

    Numeric values (30-digit ``Float``) count as zero below 1e-25.
    """
    value = sp.sympify(value)
    if is_numeric(value):
        return bool(abs(value) < sp.Float("1e-25"))
    if value == 0 or value.is_zero:
        return True
    if value.is_zero is False or not is_finite_number(value):
        return False
    return bool(abs(sp.N(value, 50)) < sp.Float("1e-45"))


def tidy(value: sp.Expr) -> sp.Expr:
    """A canonical exact form: logs expanded (so log(4) meets 2 log(2)), then factored; numeric: one Float.

    ``exp(...)`` and ``erf(...)``-like atoms are factored as opaque symbols: SymPy would otherwise read
    exp(-n) as E**(-n) and factor 1 - exp(-n) into cyclotomic polynomials of degree n (a truncated
    Gaussian on [0, 1000] holds exp(-10**6)); the factoring also has SymPy's time budget.
    """
    value = sp.sympify(value)
    if is_numeric(value) and is_finite_number(value):
        return sp.N(value, DPS)
    if value.is_Rational or is_numeric(value) or value.has(*NOT_FINITE) or not value.is_number:
        return value
    value = sp.expand_log(value, force=True)
    if sp.count_ops(value) >= 400:
        return value
    # in a fixed order (atoms() is a set, hash-ordered): the Dummies' order decides factor's sign and arrangement,
    # so the same value prints the same in every process (Si(pi), Si(3 pi) of the sinc kernels)
    atoms = sorted((a for a in value.atoms(sp.Function) if not isinstance(a, sp.log)), key=sp.default_sort_key)
    opaque = {atom: sp.Dummy() for atom in atoms}
    try:
        with time_limit(SYMPY_SECONDS):
            factored = sp.factor(value.xreplace(opaque))
    except OutOfTime:
        return value
    return factored.xreplace({d: atom for atom, d in opaque.items()})


@cache
def as_float(value: sp.Expr) -> float:
    """float(value), cached: Si, Ci and erf of exact arguments take SymPy ~0.1 s each to evaluate, and the
    JSON of an analysis prints the same values for every dimension."""
    return float(value)


def constant_factor(expr: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """``expr = c * f`` with c free of q (c = 1 unless expr is a product)."""
    return expr.as_independent(q, as_Mul=True) if expr.is_Mul else (sp.Integer(1), expr)


def mpf(value: sp.Expr):
    """A SymPy constant (or oo) as an mpmath number at the working precision."""
    return mpmath.inf if value == sp.oo else mpmath.mpf(sp.N(value, DPS + 5))


def value_at(expr: sp.Expr, point: sp.Expr, side: str = "+") -> sp.Expr:
    """``expr`` at ``q = point``; where substitution fails (0/0), the constant term of its one-sided series
    when that is a Taylor series (a removable singularity, e.g. sin^3(q)/q^3 or its derivative at 0: exact and
    fast), else the one-sided limit from ``side``; ``nan`` when the limit times out or SymPy cannot take it
    (undecided, not infinite)."""
    value = expr.subs(q, point)
    if is_finite_number(value):
        return value
    coeff, f = constant_factor(expr)
    try:
        with time_limit(SYMPY_SECONDS):
            series = sp.series(f, q, point, 1, dir=side).removeO()
        if series.is_number and is_finite_number(series):
            return coeff * series
    except (OutOfTime, NotImplementedError, ValueError, TypeError, sp.PoleError):
        pass
    try:
        with time_limit(SYMPY_SECONDS):
            return sp.limit(expr, q, point, side)
    except (OutOfTime, NotImplementedError, ValueError):
        return sp.nan
