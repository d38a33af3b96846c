"""Exact radial integrals of a kernel, piece by piece.

The radial integrals I_n = \\int_0^R q^n w dq are the only integrals of the analysis (cached per
kernel, so nothing is integrated twice):

.. math:: \\int w \\, dV_d = 2 I_0,\\ 2 \\pi I_1,\\ 4 \\pi I_2 \\quad (d = 1, 2, 3),
          \\qquad \\int x^k W dx = 2 \\sigma_1 I_k \\ (k \\text{ even}).

Every integral is taken piece by piece over the piece's interval (never a whole ``Piecewise``),
term by term after pulling out constant factors: polynomials by ``Poly.integrate``, q^n f(a q + b)
(f = exp, sin, cos, sinh, cosh) by parts, powers and products of sines and cosines over any power of q
(sin^n(a q)/q^m: the sinc kernels) after product-to-sum in Si and Ci (:mod:`kernelsym.analysis.trig`, the whole
piece at once, so terms divergent alone at q = 0 cancel), the rest by ``sympy.integrate`` within
:data:`~kernelsym.analysis.exact.SYMPY_SECONDS`. Where SymPy gives no closed form the piece is integrated by
``mpmath.quad`` at :data:`~kernelsym.analysis.exact.DPS` digits (a numeric value, see
:func:`~kernelsym.analysis.exact.is_numeric`).
"""

from __future__ import annotations

from functools import cache

import mpmath
import sympy as sp

from kernelsym.analysis import trig
from kernelsym.analysis.exact import (
    DPS,
    SYMPY_SECONDS,
    OutOfTime,
    constant_factor,
    is_finite_number,
    is_zero,
    mpf,
    tidy,
    time_limit,
)
from kernelsym.errors import KernelError
from kernelsym.kernel import Kernel
from kernelsym.symbols import q


def ball_measure(dim: int) -> sp.Expr:
    """dV_d / dq for a radial function: 2 (1D, both sides), 2 pi q (2D), 4 pi q^2 (3D)."""
    if dim not in (1, 2, 3):
        raise KernelError(f"dimension must be 1, 2 or 3, got {dim}")
    return (sp.Integer(2), 2 * sp.pi * q, 4 * sp.pi * q**2)[dim - 1]


@cache
def _sympy_integral(f: sp.Expr, lo: sp.Expr, hi: sp.Expr) -> sp.Expr | None:
    """SymPy's definite integral of ``f`` over [lo, hi]; None without a closed form in time."""
    try:
        with time_limit(SYMPY_SECONDS):
            value = sp.integrate(f, (q, lo, hi))
    except OutOfTime:
        return None
    return None if value.has(sp.Integral) else value


def _numeric_integral(f: sp.Expr, lo: sp.Expr, hi: sp.Expr) -> sp.Expr:
    """mpmath.quad of ``f`` over [lo, hi] at DPS digits; oo where the tail visibly diverges (q f -> c != 0)."""
    if hi == sp.oo:
        try:
            with time_limit(SYMPY_SECONDS):
                tail = sp.limit(q * f, q, sp.oo)
            if not is_zero(tail):
                return sp.oo
        except (OutOfTime, NotImplementedError, ValueError):
            pass
    func = sp.lambdify(q, f, modules="mpmath")
    with mpmath.workdps(DPS):
        try:
            value = mpmath.quad(func, [mpf(lo), mpf(hi)])
        except (ArithmeticError, ValueError, TypeError):
            return sp.nan
        if isinstance(value, mpmath.mpc):
            if abs(value.imag) > abs(value) * mpmath.mpf(10) ** (5 - DPS):
                return sp.nan
            value = value.real
        return sp.Float(value, DPS) if mpmath.isfinite(value) else sp.nan


_LINEAR_FUNCTIONS = (sp.exp, sp.sin, sp.cos, sp.sinh, sp.cosh)


def power_and_rest(g: sp.Expr) -> tuple[int, list[sp.Expr]]:
    """(n, the other factors) of a product g = q^n * (the others), n >= 0."""
    n, rest = 0, []
    for factor in sp.Mul.make_args(g):
        base, exponent = factor.as_base_exp()
        if base == q and exponent.is_Integer and exponent > 0:
            n += int(exponent)
        else:
            rest.append(factor)
    return n, rest


def _power_times_function(g: sp.Expr) -> tuple[int, sp.Expr] | None:
    """(n, f) when g = q^n f(a q + b) with f one of exp, sin, cos, sinh, cosh; else None."""
    n, rest = power_and_rest(g)
    if len(rest) != 1 or not isinstance(rest[0], _LINEAR_FUNCTIONS):
        return None
    argument = rest[0].args[0]
    return (n, rest[0]) if argument.is_polynomial(q) and sp.degree(argument, q) == 1 else None


@cache
def _antiderivatives(f: sp.Expr, count: int) -> tuple[sp.Expr, ...]:
    r"""F_1 .. F_count: F_1 = \int f dq, F_{j+1} = \int F_j dq (trivial for f of a linear argument)."""
    previous = () if count == 1 else _antiderivatives(f, count - 1)
    return previous + (sp.integrate(previous[-1] if previous else f, q),)


def _by_parts(n: int, f: sp.Expr, lo: sp.Expr, hi: sp.Expr) -> sp.Expr:
    r"""\int_lo^hi q^n f dq by repeated integration by parts: sum_j (-1)^j n!/(n-j)! q^(n-j) F_(j+1)."""
    F = _antiderivatives(f, n + 1)
    primitive = sum((-1)**j * sp.ff(n, j) * q**(n - j) * F[j] for j in range(n + 1))
    return primitive.subs(q, hi) - primitive.subs(q, lo)


def _polynomial_integral(poly: sp.Expr, lo: sp.Expr, hi: sp.Expr) -> sp.Expr:
    """\\int_lo^hi poly dq by ``Poly.integrate``; +-oo for a non-zero polynomial on [lo, oo)."""
    if poly == 0:
        return sp.Integer(0)
    if hi == sp.oo:
        return sp.oo * sp.sign(sp.Poly(poly, q).LC())
    antiderivative = sp.Poly(poly, q).integrate().as_expr()
    return antiderivative.subs(q, hi) - antiderivative.subs(q, lo)


def _termwise_integral(terms: tuple[sp.Expr, ...], lo: sp.Expr, hi: sp.Expr) -> sp.Expr | None:
    """Sum of the integrals of ``terms``: polynomials by ``Poly``, q^n f(a q + b) by parts, the rest by SymPy.

    None when one term has no closed form (in time).
    """
    total = _polynomial_integral(sp.Add(*[t for t in terms if t.is_polynomial(q)]), lo, hi)
    for term in terms:
        if term.is_polynomial(q):
            continue
        c, g = constant_factor(term)
        simple = _power_times_function(g) if hi != sp.oo else None
        value = _by_parts(*simple, lo, hi) if simple else _sympy_integral(g, lo, hi)
        if value is None:
            return None
        total += c * value
    return total


@cache
def _piece_integral(expr: sp.Expr, lo: sp.Expr, hi: sp.Expr) -> sp.Expr:
    """\\int_lo^hi expr dq: constant factors out, then term by term (:func:`_termwise_integral`).

    When term-wise integrals diverge the whole sum is tried once more (divergences may cancel);
    mpmath is used only where SymPy gives no answer at all, never to overrule its infinity.
    """
    coeff, f = constant_factor(expr)
    f = sp.expand(f)
    if trig.applies(f):  # powers and products of sin/cos, over powers of q: Si/Ci closed forms, all terms at once
        total = trig.definite(f, lo, hi)
        if total is not None:
            return coeff * total
    terms = sp.Add.make_args(f)
    total = _termwise_integral(terms, lo, hi)
    if len(terms) > 1 and (total is None or not is_finite_number(total)):
        whole = _sympy_integral(f, lo, hi)  # divergent terms may cancel in the sum
        if whole is not None:
            total = whole
        elif total is not None and total.has(sp.nan):
            total = None  # oo - oo between terms: let the quadrature decide
    return coeff * (_numeric_integral(f, lo, hi) if total is None else total)


@cache
def power_integral(kernel: Kernel, n: int) -> sp.Expr:
    """I_n = \\int_0^R q^n w(q) dq, summed over the pieces."""
    total = sp.Integer(0)
    for piece in kernel.pieces:
        total += _piece_integral(q**n * piece.expr, piece.lo, piece.hi)
    return tidy(total)


@cache
def radial_integral(kernel: Kernel, weight: sp.Expr) -> sp.Expr:
    """Exact sum over pieces of the integral of ``weight * w(q)`` over [lo, hi).

    A monomial weight c q^n reuses the cached I_n; any other weight is integrated piece by piece.
    """
    weight = sp.sympify(weight)
    coeff, monomial = constant_factor(weight)
    if monomial == 1:
        return tidy(coeff * power_integral(kernel, 0))
    if monomial == q or (monomial.is_Pow and monomial.base == q and monomial.exp.is_Integer and monomial.exp > 0):
        return tidy(coeff * power_integral(kernel, int(sp.degree(monomial, q))))
    total = sp.Integer(0)
    for piece in kernel.pieces:
        total += _piece_integral(weight * piece.expr, piece.lo, piece.hi)
    return tidy(total)
