"""Sign of the 1D-normalised kernel W = sigma_1 w on [0, R): positivity and monotone decrease.

W >= 0 (:func:`positivity`) and dW/dq <= 0 with no upward jump at a knot (:func:`monotonicity`)
are decided piece by piece: exactly from the real zeros and poles inside the piece (real roots of
polynomial factors, else ``solveset`` within :data:`~kernelsym.analysis.exact.SYMPY_SECONDS`) and the sign at
one point between each pair of them; where the zeros cannot be listed, on :data:`GRID` points at
:data:`~kernelsym.analysis.exact.DPS` digits, and the :class:`Verdict` says ``numeric``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import mpmath
import sympy as sp

from kernelsym.analysis.exact import DPS, SYMPY_SECONDS, OutOfTime, mpf, time_limit, value_at
from kernelsym.analysis.normalise import sigma
from kernelsym.analysis.smoothness import derivatives
from kernelsym.kernel import Kernel
from kernelsym.symbols import q

#: points per piece of the numeric sign grid
GRID = 1000


@dataclass(frozen=True)
class Verdict:
    """Whether a property holds on [0, R); ``numeric`` when decided on a DPS-digit grid, not exactly.

    ``counterexample`` is a q where it fails (None when it holds).
    """

    holds: bool
    numeric: bool = False
    counterexample: sp.Expr | None = None


def _roots_in(f: sp.Expr, lo: sp.Expr, hi: sp.Expr) -> list | None:
    """Real zeros of one factor strictly inside (lo, hi), exactly; None when SymPy cannot list them."""
    if f.is_polynomial(q):
        try:
            roots = set(sp.real_roots(sp.Poly(f, q)))
            return [r for r in roots if bool(r > lo) and bool(r < hi)]
        except (NotImplementedError, sp.PolynomialError, ValueError, TypeError):
            pass
    try:
        with time_limit(SYMPY_SECONDS):
            found = sp.solveset(f, q, sp.Interval.open(lo, hi))
    except (OutOfTime, NotImplementedError, ValueError, TypeError):
        return None
    if found is sp.S.EmptySet:
        return []
    return list(found) if isinstance(found, sp.FiniteSet) and all(r.is_real for r in found) else None


def _sign_points(expr: sp.Expr, lo: sp.Expr, hi: sp.Expr) -> list | None:
    """Zeros and poles of ``expr`` inside (lo, hi), sorted; None when they cannot be found exactly."""
    if not expr.has(q):
        return []
    points = []
    for part in sp.fraction(sp.together(expr)):
        for factor in sp.Mul.make_args(sp.factor_terms(part)):
            base = factor.base if factor.is_Pow and not factor.exp.has(q) else factor
            if not base.has(q) or isinstance(base, sp.exp):
                continue
            roots = _roots_in(base, lo, hi)
            if roots is None:
                return None
            points.extend(roots)
    unique = {sp.N(r, DPS): r for r in points}  # the same root may come from two factors, in two forms
    return [unique[key] for key in sorted(unique)]


def _midpoint(a: sp.Expr, b: sp.Expr) -> sp.Expr:
    if b == sp.oo:
        return a + 1
    mid = (a + b) / 2
    return mid if mid.is_Rational else sp.N(mid, DPS)


def _nonnegative_piece(expr: sp.Expr, lo: sp.Expr, hi: sp.Expr) -> Verdict:
    """Is expr >= 0 on (lo, hi)? Exactly from its zeros and the sign between them, else on a grid."""
    points = _sign_points(expr, lo, hi)
    if points is None:
        return _nonnegative_grid(expr, lo, hi)
    edges = [lo, *points, hi]
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        mid = _midpoint(a, b)
        if sp.N(expr.subs(q, mid), DPS) < 0:
            return Verdict(False, False, mid)
    return Verdict(True)


def _real_or_nan(func, x):
    try:
        return mpmath.re(func(x))
    except (ArithmeticError, ValueError):
        return mpmath.nan


def _nonnegative_grid(expr: sp.Expr, lo: sp.Expr, hi: sp.Expr) -> Verdict:
    """expr >= 0 on GRID points of [lo, hi) (t/(1-t) mapped for hi = oo), at DPS digits."""
    func = sp.lambdify(q, expr, modules="mpmath")
    with mpmath.workdps(DPS):
        a = mpf(lo)
        if hi == sp.oo:
            nodes = [a + mpmath.mpf(i) / (GRID - i) for i in range(GRID)]
        else:
            nodes = [a + (mpf(hi) - a) * i / GRID for i in range(GRID)]
        values = [_real_or_nan(func, x) for x in nodes]
        worst = min(range(GRID), key=lambda i: values[i] if mpmath.isfinite(values[i]) else mpmath.inf)
        scale = max((abs(v) for v in values if mpmath.isfinite(v)), default=mpmath.mpf(0))
        if values[worst] < -scale * mpmath.mpf(10) ** (10 - DPS):
            return Verdict(False, True, sp.Float(nodes[worst], DPS))
    return Verdict(True, True)


def _combine(verdicts) -> Verdict:
    verdicts = list(verdicts)
    numeric = any(v.numeric for v in verdicts)
    failed = next((v for v in verdicts if not v.holds), None)
    return Verdict(True, numeric) if failed is None else Verdict(False, numeric, failed.counterexample)


@cache
def positivity(kernel: Kernel) -> Verdict:
    """w >= 0 on [0, R) (of the 1D-normalised W = sigma_1 w)."""
    s1 = sigma(kernel, 1)
    return _combine(_nonnegative_piece(s1 * p.expr, p.lo, p.hi) for p in kernel.pieces)


@cache
def monotonicity(kernel: Kernel) -> Verdict:
    """W non-increasing on [0, R): dW/dq <= 0 on each piece and no upward jump at interior knots."""
    s1, w, dw = sigma(kernel, 1), derivatives(kernel, 0), derivatives(kernel, 1)
    verdicts = [_nonnegative_piece(-s1 * d, p.lo, p.hi) for d, p in zip(dw, kernel.pieces, strict=True)]
    for i, p in enumerate(kernel.pieces[1:], start=1):
        rise = s1 * (value_at(w[i], p.lo, "+") - value_at(w[i - 1], p.lo, "-"))
        verdicts.append(Verdict(False, False, p.lo) if sp.N(rise, DPS) > 0 else Verdict(True))
    return _combine(verdicts)
