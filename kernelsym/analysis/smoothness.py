"""Smoothness of the even extension w(|x|): derivatives per piece and the first one that jumps at each knot.

A knot is the origin, an interior breakpoint or (compact kernels) the support edge R. At a knot
between pieces the first order n whose one-sided derivatives differ is the jump order; at the edge,
the first derivative non-zero from the left (w = 0 beyond R). At the origin d^n/dx^n w(|x|) flips
sign across x = 0 for odd n, so an odd derivative non-zero at 0+ is a cusp (n = 1: dW/dq(0+) != 0,
criterion 2, Eq. (8), fails) and an even one jumps only when infinite. The continuity class C^k of
w(|x|) is the least jump order minus 1 (:func:`continuity_class`).

Derivatives at a knot are exact: substituted where that gives a finite number; where it does not (0/0, as
for sin^n(q)/q^n at q = 0) read from the Taylor coefficients of the piece itself (``sympy.series``, exact and
fast for f(q)/q^n with f analytic, one series for all orders); only where there is no Taylor series (log or
fractional powers) from a one-sided limit within :data:`~kernelsym.analysis.exact.SYMPY_SECONDS`. A value no
method decides (a limit that timed out) makes the knot *undecided* at that order (:attr:`Knot.unknown_order`),
never a jump, and the continuity class is then only a lower bound (:func:`continuity_exact`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from kernelsym.analysis.exact import (
    NOT_FINITE,
    SYMPY_SECONDS,
    OutOfTime,
    constant_factor,
    is_finite_number,
    is_zero,
    time_limit,
    value_at,
)
from kernelsym.kernel import Kernel
from kernelsym.symbols import q

#: highest derivative order checked for jumps at knots
MAX_ORDER = 8


@cache
def _derivative(expr: sp.Expr, order: int) -> sp.Expr:
    """d^order expr / dq^order in a form that stays small.

    Polynomials by ``Poly``; a rational function c P/B by the quotient rule on polynomials,
    d/dq (P / B^m) = (P' B - m P B') / B^(m+1) (never cancelled: ``cancel`` is slow);
    otherwise ``diff`` of the previous order, expanded when a polynomial in exp(...).
    """
    if order == 0:
        return expr
    if expr.is_polynomial(q):
        return sp.Poly(expr, q).diff((q, order)).as_expr()
    if expr.is_rational_function(q):
        coeff, f = constant_factor(expr)
        top, bottom = (sp.Poly(part, q) for part in sp.fraction(sp.together(f)))
        for m in range(1, order + 1):
            top = top.diff(q) * bottom - m * top * bottom.diff(q)
        return coeff * top.as_expr() / bottom.as_expr() ** (order + 1)
    derivative = sp.diff(_derivative(expr, order - 1), q)
    if derivative.has(sp.exp) and derivative.is_polynomial(*derivative.atoms(sp.exp)):
        return sp.expand(derivative)
    return derivative


@cache
def derivatives(kernel: Kernel, order: int) -> tuple[sp.Expr, ...]:
    """d^order w / dq^order on each piece (of the shape w, unscaled), for the smoothness checks."""
    return tuple(_derivative(p.expr, order) for p in kernel.pieces)


@dataclass(frozen=True)
class Knot:
    """A point where the smoothness of the even extension w(|x|) is checked.

    Attributes
    ----------
    q : sympy.Expr
        Where (0, an interior breakpoint, or the support radius R).
    kind : str
        ``"origin"``, ``"interior"`` or ``"edge"``.
    jump_order : int or None
        Order of the first derivative that jumps there (0 = w itself), None when none up to
        :data:`MAX_ORDER` (or none before an undecided order). At the origin: the first odd derivative
        non-zero at 0+ (d^n/dx^n w(|x|) flips sign across x = 0), or the first one infinite there. At the
        edge: the first derivative non-zero from the left, since w = 0 beyond R.
    unknown_order : int or None
        The first order whose one-sided value could not be decided (a limit that timed out or that SymPy
        cannot take): no jump below it, nothing known from it on. None when every order was decided.
    """

    q: sp.Expr
    kind: str
    jump_order: int | None
    unknown_order: int | None = None

    @property
    def decided(self) -> bool:
        """True when every order up to the jump (or MAX_ORDER) was decided."""
        return self.unknown_order is None


@cache
def taylor(expr: sp.Expr, point: sp.Expr, direction: str = "+") -> tuple[sp.Expr, ...] | None:
    """d^k expr / dq^k at ``point``, k = 0..MAX_ORDER, from the Taylor series of expr there (``sympy.series``).

    For a removable singularity such as f(q)/q^n with f analytic (sin^3(q)/q^3 at 0) this is exact where
    substitution gives 0/0 and a limit of the k-th derivative is slow. None when expr has no Taylor series at
    the point (a log, a negative or fractional power: the derivative is infinite or undefined there) or SymPy
    needs more than SYMPY_SECONDS.
    """
    t = sp.Dummy("t")
    try:
        with time_limit(SYMPY_SECONDS):
            series = sp.series(expr, q, point, MAX_ORDER + 1, dir=direction).removeO()
            poly = sp.expand(series.subs(q, t + point))
    except (OutOfTime, NotImplementedError, ValueError, TypeError, sp.PoleError):
        return None
    if not poly.is_polynomial(t) or poly.has(*NOT_FINITE):
        return None
    coefficients = sp.Poly(poly, t).all_coeffs()[::-1] if poly.has(t) else [poly]
    coefficients += [sp.Integer(0)] * (MAX_ORDER + 1 - len(coefficients))
    return tuple(sp.factorial(k) * c for k, c in enumerate(coefficients[:MAX_ORDER + 1]))


def _side(kernel: Kernel, order: int, index: int | None, point: sp.Expr, direction: str) -> sp.Expr:
    """d^order w / dq^order of piece ``index`` at ``point`` (0 for index None: beyond R, or the mirror at 0).

    Substituted, else from the piece's Taylor series (:func:`taylor`), else a one-sided limit (``nan`` when
    that fails or times out: undecided).
    """
    if index is None:
        return sp.Integer(0)
    piece = kernel.pieces[index].expr
    if not is_finite_number(piece.subs(q, point)):  # 0/0: no derivative needs to be formed (they grow fast)
        coefficients = taylor(piece, point, direction)
        if coefficients is not None:
            return coefficients[order]
    value = derivatives(kernel, order)[index].subs(q, point)
    if is_finite_number(value):
        return value
    coefficients = taylor(piece, point, direction)
    if coefficients is not None:
        return coefficients[order]
    return value_at(derivatives(kernel, order)[index], point, direction)


def _undecided(value: sp.Expr) -> bool:
    """True for a value no method decided: nan, a bounded oscillation (AccumBounds), or not a number at all."""
    return value.has(sp.nan, sp.AccumBounds) or not value.is_number


def _first_jump(kernel: Kernel, point: sp.Expr, left: int | None, right: int | None) -> tuple[int | None, int | None]:
    """(jump order, undecided order): the first order n <= MAX_ORDER whose derivative differs between pieces
    ``left`` and ``right`` at ``point``, or the first one that cannot be decided (then no jump is reported).

    ``left = None`` is the origin: d^n/dx^n w(|x|) flips sign across x = 0 for odd n, so there an odd
    derivative jumps unless it is 0, and an even one only when it is infinite.
    """
    for n in range(MAX_ORDER + 1):
        right_value = _side(kernel, n, right, point, "+")
        left_value = sp.Integer(0) if left is None and n % 2 == 0 else _side(kernel, n, left, point, "-")
        if _undecided(right_value) or _undecided(left_value):
            return None, n
        if left is None and n % 2 == 0:
            jump = sp.Integer(0) if is_finite_number(right_value) else sp.oo
        else:
            jump = left_value - right_value
        if not is_finite_number(jump) or not is_zero(jump):
            return n, None
    return None, None


@cache
def continuity(kernel: Kernel) -> tuple[Knot, ...]:
    """The origin, every interior knot and (compact kernels) the support edge, with their jump orders."""
    knots = [Knot(sp.Integer(0), "origin", *_first_jump(kernel, sp.Integer(0), None, 0))]
    for i, piece in enumerate(kernel.pieces[1:], start=1):
        knots.append(Knot(piece.lo, "interior", *_first_jump(kernel, piece.lo, i - 1, i)))
    if kernel.compact:
        last = len(kernel.pieces) - 1
        knots.append(Knot(kernel.support, "edge", *_first_jump(kernel, kernel.support, last, None)))
    return tuple(knots)


def continuity_class(knots: tuple[Knot, ...]) -> int | None:
    """k of C^k: min over knots of the jump order, minus 1 (-1 = discontinuous); None = smooth to MAX_ORDER.

    An undecided order u counts as u here, so with an undecided knot the class is a lower bound (w is at least
    C^k) unless a decided jump comes first: :func:`continuity_exact` says which.
    """
    orders = [o for k in knots for o in (k.jump_order, k.unknown_order) if o is not None]
    return min(orders) - 1 if orders else None


def continuity_exact(knots: tuple[Knot, ...]) -> bool:
    """True when :func:`continuity_class` is exact: no knot is undecided below the least decided jump."""
    jumps = [k.jump_order for k in knots if k.jump_order is not None]
    unknown = [k.unknown_order for k in knots if k.unknown_order is not None]
    return not unknown or (bool(jumps) and min(jumps) <= min(unknown))
