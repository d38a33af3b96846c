"""Exact analysis of a kernel: normalisation, sigma_d, moments, derivatives, continuity, sign.

Everything is derived from a :class:`~kernelsym.kernel.Kernel` and cached per kernel
(``lru_cache`` on functions of the hashable kernel); nothing is integrated twice: the radial
integrals I_n = \\int_0^R q^n w dq are the only integrals, and

.. math:: \\int w \\, dV_d = 2 I_0,\\ 2 \\pi I_1,\\ 4 \\pi I_2 \\quad (d = 1, 2, 3),
          \\qquad \\int x^k W dx = 2 \\sigma_1 I_k \\ (k \\text{ even}).

Exact until proven impossible: every integral is taken piece by piece over the piece's
interval (never a whole ``Piecewise``), term by term after pulling out constant factors,
polynomials by ``Poly.integrate``. Where SymPy leaves an unevaluated ``Integral`` or needs
more than :data:`SYMPY_SECONDS`, the piece is integrated by ``mpmath.quad`` at :data:`DPS`
digits and the value is a ``sympy.Float``: a value is *numeric* exactly when it contains a
``Float`` (:func:`is_numeric`; the parser makes every decimal literal exact, so exact input
never yields one otherwise).

Smoothness (:func:`continuity`: the first derivative that jumps at the origin, each knot and
the support edge) and sign (:func:`positivity`, :func:`monotonicity`: exact roots where SymPy
finds them, else a DPS-digit grid) complete the picture. :func:`analyse` gathers everything in
an :class:`Analysis`; :func:`to_json` turns one into plain data.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cache

import mpmath
import sympy as sp

from kernelsym.errors import KernelError
from kernelsym.kernel import Kernel, Piece
from kernelsym.symbols import q

#: digits of the mpmath fallback (quadrature and sign grids)
DPS = 30
#: wall-clock budget of one SymPy integration or equation solve before the numeric fallback
SYMPY_SECONDS = 5.0
#: highest derivative order checked for jumps at knots
MAX_ORDER = 8
#: points per piece of the numeric sign grid
GRID = 1000

_NOT_FINITE = (sp.oo, sp.S.NegativeInfinity, sp.zoo, sp.nan)


# -- exactness helpers ------------------------------------------------------------------------

def is_numeric(value) -> bool:
    """True when ``value`` came from the mpmath fallback (it holds a ``sympy.Float``)."""
    return isinstance(value, sp.Basic) and value.has(sp.Float)


def is_finite_number(value) -> bool:
    """True for a finite real constant (no infinity, NaN or unevaluated ``Integral``)."""
    value = sp.sympify(value)
    return bool(value.is_number) and not value.has(sp.Integral, *_NOT_FINITE) and value.is_real is not False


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


def _tidy(value: sp.Expr) -> sp.Expr:
    """A canonical exact form: logs expanded (so log(4) meets 2 log(2)), then factored; numeric: one Float."""
    value = sp.sympify(value)
    if is_numeric(value) and is_finite_number(value):
        return sp.N(value, DPS)
    if value.is_Rational or is_numeric(value) or value.has(*_NOT_FINITE) or not value.is_number:
        return value
    value = sp.expand_log(value, force=True)
    return sp.factor(value) if sp.count_ops(value) < 400 else value


class _OutOfTime(BaseException):
    """Raised by the alarm inside a SymPy call over its budget (BaseException: SymPy cannot swallow it)."""


@contextmanager
def _time_limit(seconds: float):
    """Interrupt the body after ``seconds`` (SIGALRM; only in the main thread, without another timer)."""
    usable = (hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()
              and signal.getitimer(signal.ITIMER_REAL)[0] == 0)
    if not usable:
        yield
        return
    armed = [True]

    def on_alarm(signum, frame):
        if armed[0]:
            raise _OutOfTime

    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        armed[0] = False
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _constant_factor(expr: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """``expr = c * f`` with c free of q (c = 1 unless expr is a product)."""
    return expr.as_independent(q, as_Mul=True) if expr.is_Mul else (sp.Integer(1), expr)


def _mpf(value: sp.Expr):
    """A SymPy constant (or oo) as an mpmath number at the working precision."""
    return mpmath.inf if value == sp.oo else mpmath.mpf(sp.N(value, DPS + 5))


def _value_at(expr: sp.Expr, point: sp.Expr, side: str = "+") -> sp.Expr:
    """``expr`` at ``q = point``; the one-sided limit from ``side`` where substitution fails."""
    value = expr.subs(q, point)
    if is_finite_number(value):
        return value
    try:
        with _time_limit(SYMPY_SECONDS):
            return sp.limit(expr, q, point, side)
    except (_OutOfTime, NotImplementedError, ValueError):
        return sp.nan


# -- integration ------------------------------------------------------------------------------

def ball_measure(dim: int) -> sp.Expr:
    """dV_d / dq for a radial function: 2 (1D, both sides), 2 pi q (2D), 4 pi q^2 (3D)."""
    if dim not in (1, 2, 3):
        raise KernelError(f"dimension must be 1, 2 or 3, got {dim}")
    return (sp.Integer(2), 2 * sp.pi * q, 4 * sp.pi * q**2)[dim - 1]


@cache
def _sympy_integral(f: sp.Expr, lo: sp.Expr, hi: sp.Expr) -> sp.Expr | None:
    """SymPy's definite integral of ``f`` over [lo, hi]; None without a closed form in time."""
    try:
        with _time_limit(SYMPY_SECONDS):
            value = sp.integrate(f, (q, lo, hi))
    except _OutOfTime:
        return None
    return None if value.has(sp.Integral) else value


def _numeric_integral(f: sp.Expr, lo: sp.Expr, hi: sp.Expr) -> sp.Expr:
    """mpmath.quad of ``f`` over [lo, hi] at DPS digits; oo where the tail visibly diverges (q f -> c != 0)."""
    if hi == sp.oo:
        try:
            with _time_limit(SYMPY_SECONDS):
                tail = sp.limit(q * f, q, sp.oo)
            if not is_zero(tail):
                return sp.oo
        except (_OutOfTime, NotImplementedError, ValueError):
            pass
    func = sp.lambdify(q, f, modules="mpmath")
    with mpmath.workdps(DPS):
        try:
            value = mpmath.quad(func, [_mpf(lo), _mpf(hi)])
        except (ArithmeticError, ValueError, TypeError):
            return sp.nan
        if isinstance(value, mpmath.mpc):
            if abs(value.imag) > abs(value) * mpmath.mpf(10) ** (5 - DPS):
                return sp.nan
            value = value.real
        return sp.Float(value, DPS) if mpmath.isfinite(value) else sp.nan


_LINEAR_FUNCTIONS = (sp.exp, sp.sin, sp.cos, sp.sinh, sp.cosh)


def _power_times_function(g: sp.Expr) -> tuple[int, sp.Expr] | None:
    """(n, f) when g = q^n f(a q + b) with f one of exp, sin, cos, sinh, cosh; else None."""
    n, rest = 0, []
    for factor in sp.Mul.make_args(g):
        base, exponent = factor.as_base_exp()
        if base == q and exponent.is_Integer and exponent > 0:
            n += int(exponent)
        else:
            rest.append(factor)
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
        c, g = _constant_factor(term)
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
    coeff, f = _constant_factor(expr)
    f = sp.expand(f)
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
def _power_integral(kernel: Kernel, n: int) -> sp.Expr:
    """I_n = \\int_0^R q^n w(q) dq, summed over the pieces."""
    total = sp.Integer(0)
    for piece in kernel.pieces:
        total += _piece_integral(q**n * piece.expr, piece.lo, piece.hi)
    return _tidy(total)


@cache
def radial_integral(kernel: Kernel, weight: sp.Expr) -> sp.Expr:
    """Exact sum over pieces of the integral of ``weight * w(q)`` over [lo, hi).

    A monomial weight c q^n reuses the cached I_n; any other weight is integrated piece by piece.
    """
    weight = sp.sympify(weight)
    coeff, monomial = _constant_factor(weight)
    if monomial == 1:
        return _tidy(coeff * _power_integral(kernel, 0))
    if monomial == q or (monomial.is_Pow and monomial.base == q and monomial.exp.is_Integer and monomial.exp > 0):
        return _tidy(coeff * _power_integral(kernel, int(sp.degree(monomial, q))))
    total = sp.Integer(0)
    for piece in kernel.pieces:
        total += _piece_integral(weight * piece.expr, piece.lo, piece.hi)
    return _tidy(total)


# -- normalisation, Eq. (1) -------------------------------------------------------------------

@dataclass(frozen=True)
class Normalisation:
    """Eq. (1) in ``dim`` dimensions: the integral of w over R^d (h = 1) and sigma_d = 1 / integral.

    Attributes
    ----------
    dim : int
    integral : sympy.Expr
        \\int w dV_d, exact (a ``Float`` when numeric); may be 0, ``oo`` or ``nan`` when not normalisable.
    sigma : sympy.Expr or None
        1 / integral, or None when the kernel is not normalisable in ``dim`` D.
    reason : str or None
        Why it is not normalisable (None when it is).
    """

    dim: int
    integral: sp.Expr
    sigma: sp.Expr | None
    reason: str | None = None

    @property
    def normalisable(self) -> bool:
        return self.sigma is not None

    @property
    def numeric(self) -> bool:
        return is_numeric(self.integral)


@cache
def normalisation_status(kernel: Kernel, dim: int = 1) -> Normalisation:
    """Eq. (1) in ``dim`` D without raising: a :class:`Normalisation` that says why when it fails."""
    integral = radial_integral(kernel, ball_measure(dim))
    reason = None
    if integral.has(sp.nan) or (integral.is_number and not integral.has(*_NOT_FINITE) and integral.is_real is False):
        reason = f"the normalisation integral (Eq. 1) in {dim}D diverges or is undefined ({integral})"
    elif not is_finite_number(integral):
        reason = f"the normalisation integral (Eq. 1) in {dim}D diverges ({integral})"
    elif is_zero(integral):
        reason = f"the normalisation integral (Eq. 1) in {dim}D is 0"
    inverse = None if reason else _tidy(1 / integral)
    return Normalisation(dim, integral, inverse, reason)


def normalisation(kernel: Kernel, dim: int = 1) -> sp.Expr:
    """Eq. (1): the integral of w over the whole support in ``dim`` dimensions (h = 1).

    Raises
    ------
    KernelError
        When the integral is zero, divergent or cannot be computed.
    """
    status = normalisation_status(kernel, dim)
    if status.reason:
        raise KernelError(f"kernel {kernel.id!r}: {status.reason}; w must be integrable with a non-zero integral")
    return status.integral


def sigma(kernel: Kernel, dim: int = 1) -> sp.Expr:
    """sigma_d = 1 / \\int w dV_d, exact, so that W = sigma_d w(r/h) / h^d integrates to 1 (Eq. 1)."""
    normalisation(kernel, dim)
    return normalisation_status(kernel, dim).sigma


def normalised(kernel: Kernel, dim: int = 1) -> Kernel:
    """The kernel with w multiplied by its exact sigma_d (integrates to 1 in ``dim`` D)."""
    return kernel.scaled(sigma(kernel, dim))


# -- smoothness: derivatives and jumps at knots -----------------------------------------------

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
        coeff, f = _constant_factor(expr)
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
        :data:`MAX_ORDER`. At the origin: the first odd derivative non-zero at 0+
        (d^n/dx^n w(|x|) flips sign across x = 0), or the first one infinite there. At the
        edge: the first derivative non-zero from the left, since w = 0 beyond R.
    """

    q: sp.Expr
    kind: str
    jump_order: int | None


def _side(kernel: Kernel, order: int, index: int | None, point: sp.Expr, direction: str) -> sp.Expr:
    """d^order w / dq^order of piece ``index`` at ``point`` (0 for index None: beyond R, or the mirror at 0)."""
    if index is None:
        return sp.Integer(0)
    return _value_at(derivatives(kernel, order)[index], point, direction)


def _first_jump(kernel: Kernel, point: sp.Expr, left: int | None, right: int | None) -> int | None:
    """The first order n <= MAX_ORDER whose derivative differs between pieces ``left`` and ``right`` at ``point``.

    ``left = None`` is the origin: d^n/dx^n w(|x|) flips sign across x = 0 for odd n, so there an odd
    derivative jumps unless it is 0, and an even one only when it is infinite.
    """
    for n in range(MAX_ORDER + 1):
        right_value = _side(kernel, n, right, point, "+")
        if left is None and n % 2 == 0:
            jump = sp.Integer(0) if is_finite_number(right_value) else sp.oo
        else:
            jump = _side(kernel, n, left, point, "-") - right_value
        if not is_finite_number(jump) or not is_zero(jump):
            return n
    return None


@cache
def continuity(kernel: Kernel) -> tuple[Knot, ...]:
    """The origin, every interior knot and (compact kernels) the support edge, with their jump orders."""
    knots = [Knot(sp.Integer(0), "origin", _first_jump(kernel, sp.Integer(0), None, 0))]
    for i, piece in enumerate(kernel.pieces[1:], start=1):
        knots.append(Knot(piece.lo, "interior", _first_jump(kernel, piece.lo, i - 1, i)))
    if kernel.compact:
        last = len(kernel.pieces) - 1
        knots.append(Knot(kernel.support, "edge", _first_jump(kernel, kernel.support, last, None)))
    return tuple(knots)


def continuity_class(knots: tuple[Knot, ...]) -> int | None:
    """k of C^k: min over knots of the jump order, minus 1 (-1 = discontinuous); None = smooth to MAX_ORDER."""
    orders = [k.jump_order for k in knots if k.jump_order is not None]
    return min(orders) - 1 if orders else None


# -- sign: positivity and monotone decrease ---------------------------------------------------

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
        with _time_limit(SYMPY_SECONDS):
            found = sp.solveset(f, q, sp.Interval.open(lo, hi))
    except (_OutOfTime, NotImplementedError, ValueError, TypeError):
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
        a = _mpf(lo)
        if hi == sp.oo:
            nodes = [a + mpmath.mpf(i) / (GRID - i) for i in range(GRID)]
        else:
            nodes = [a + (_mpf(hi) - a) * i / GRID for i in range(GRID)]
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
        rise = s1 * (_value_at(w[i], p.lo, "+") - _value_at(w[i - 1], p.lo, "-"))
        verdicts.append(Verdict(False, False, p.lo) if sp.N(rise, DPS) > 0 else Verdict(True))
    return _combine(verdicts)


# -- everything at once -----------------------------------------------------------------------

@dataclass(frozen=True)
class Analysis:
    """The exact analysis of one kernel (SymPy values; numeric ones hold a ``Float``, see :func:`is_numeric`).

    Functions of q refer to the 1D-normalised kernel W(q) = sigma_1 w(q) (h = 1); multiply by
    sigma_d / sigma_1 for the d-dimensional one.

    Attributes
    ----------
    kernel : Kernel
        The kernel as given.
    normalisations : dict of int to Normalisation
        Eq. (1) in 1, 2 and 3 D: ``normalisations[d].integral``, ``.sigma`` (None if not normalisable), ``.reason``.
    support : sympy.Expr or None
        R, or None for infinite support.
    pieces : tuple of Piece
        W on each piece [lo, hi).
    dw, d2w : tuple of sympy.Expr
        dW/dq and d^2W/dq^2 on each piece.
    w0 : sympy.Expr
        W(0).
    dwdq_at_0 : sympy.Expr
        dW/dq at q = 0+ (Eq. 8; Table 1 of the paper).
    criterion2 : bool
        Eq. (8) holds: dW/dq(0+) = 0.
    moments : tuple of sympy.Expr
        \\int x^k W(|x|) dx over the real line, k = 0..4 (units h^k). k = 0 is 1 by construction of
        sigma_1 and the odd ones are 0 by symmetry of the even extension: neither is integrated.
    error_order : int
        Eq. (3): 4 when the second moment vanishes, else 2 (the error of the function estimate is O(h^order)).
    variance : sympy.Expr
        The second moment; std = sqrt(variance) (None if the variance is negative or infinite).
    knots : tuple of Knot
        The origin, the interior knots and the support edge with their jump orders.
    continuity_class : int or None
        k in C^k of w(|x|) on the real line (min jump order - 1); None when no jump up to MAX_ORDER.
    positive, monotone : Verdict
        W >= 0 on [0, R); W non-increasing on [0, R).
    """

    kernel: Kernel
    normalisations: dict
    support: sp.Expr | None
    pieces: tuple[Piece, ...]
    dw: tuple[sp.Expr, ...]
    d2w: tuple[sp.Expr, ...]
    w0: sp.Expr
    dwdq_at_0: sp.Expr
    criterion2: bool
    moments: tuple[sp.Expr, ...]
    error_order: int
    variance: sp.Expr
    std: sp.Expr | None
    knots: tuple[Knot, ...]
    continuity_class: int | None
    positive: Verdict
    monotone: Verdict

    @property
    def origin_odd_order(self) -> int | None:
        """The first odd derivative order non-zero at 0+ (1 = a cusp at x = 0, criterion 2 fails)."""
        return self.knots[0].jump_order

    def sigma(self, dim: int) -> sp.Expr | None:
        """sigma_d, or None when w is not normalisable in ``dim`` D."""
        return self.normalisations[dim].sigma


@cache
def analyse(kernel: Kernel) -> Analysis:
    """Normalisation in 1-3 D, moments, Eq. (3) and (8), derivatives, continuity and sign of ``kernel``.

    Raises
    ------
    KernelError
        When w is not normalisable in 1D (e.g. 1/(1 + q) on infinite support).
    """
    norms = {d: normalisation_status(kernel, d) for d in (1, 2, 3)}
    s1 = sigma(kernel, 1)
    pieces = tuple(Piece(p.lo, p.hi, s1 * p.expr) for p in kernel.pieces)
    dw = tuple(sp.diff(p.expr, q) for p in pieces)
    m2, m4 = (_tidy(2 * s1 * _power_integral(kernel, k)) for k in (2, 4))
    moments = (sp.Integer(1), sp.Integer(0), m2, sp.Integer(0), m4)
    dwdq_at_0 = _value_at(dw[0], sp.Integer(0), "+")
    knots = continuity(kernel)
    std = sp.sqrt(m2) if is_finite_number(m2) and not sp.N(m2, DPS) < 0 else None
    return Analysis(
        kernel=kernel, normalisations=norms, support=kernel.support if kernel.compact else None, pieces=pieces,
        dw=dw, d2w=tuple(sp.diff(e, q) for e in dw), w0=_value_at(pieces[0].expr, sp.Integer(0), "+"),
        dwdq_at_0=dwdq_at_0, criterion2=is_zero(dwdq_at_0), moments=moments, error_order=4 if is_zero(m2) else 2,
        variance=m2, std=std, knots=knots, continuity_class=continuity_class(knots),
        positive=positivity(kernel), monotone=monotonicity(kernel),
    )


# -- plain data -------------------------------------------------------------------------------

def value_json(value) -> dict:
    """``{"exact": str, "value": float, "numeric": bool}``; ``sympy.sympify(exact)`` reads the value back."""
    if value is None:
        return {"exact": None, "value": None, "numeric": False}
    value = sp.sympify(value)
    number = float(value) if is_finite_number(value) else None
    return {"exact": str(value), "value": number, "numeric": is_numeric(value)}


def _sigma_json(norm: Normalisation) -> dict:
    if norm.normalisable:
        return {**value_json(norm.sigma), "normalisable": True}
    return {"exact": None, "value": None, "numeric": norm.numeric, "normalisable": False, "reason": norm.reason}


def _verdict_json(verdict: Verdict) -> dict:
    example = None if verdict.counterexample is None else float(verdict.counterexample)
    return {"holds": verdict.holds, "numeric": verdict.numeric, "counterexample": example}


def to_json(analysis: Analysis, dim: int = 1) -> dict:
    """The analysis as plain data (JSON-ready); ``normalisation`` is the one of ``dim`` D."""
    ball_measure(dim)  # validates dim
    a, k = analysis, analysis.kernel
    norm = a.normalisations[dim]
    normalisation_data = value_json(norm.integral)
    normalisation_data["normalisable"] = norm.normalisable
    if not norm.normalisable:
        normalisation_data["reason"] = norm.reason
    return {
        "kernel": k.id, "name": k.name, "number": k.number, "dim": dim,
        "support": None if a.support is None else float(a.support),
        "support_exact": None if a.support is None else str(a.support),
        "compact": k.compact,
        "normalisation": normalisation_data,
        "sigma": {str(d): _sigma_json(n) for d, n in a.normalisations.items()},
        "moments": {str(i): value_json(m) for i, m in enumerate(a.moments)},
        "moments_note": "moment 0 is 1 by the choice of sigma_1; odd moments are 0 by symmetry (not integrated)",
        "error_order": a.error_order,
        "variance": value_json(a.variance),
        "std": value_json(a.std),
        "w0": value_json(a.w0),
        "dwdq_at_0": value_json(a.dwdq_at_0),
        "criterion2": a.criterion2,
        "continuity": [{"q": str(n.q), "value": float(n.q), "kind": n.kind, "jump_order": n.jump_order}
                       for n in a.knots],
        "continuity_class": a.continuity_class,
        "origin_odd_order": a.origin_odd_order,
        "positive": _verdict_json(a.positive),
        "monotone": _verdict_json(a.monotone),
        "pieces": [{"lo": str(p.lo), "hi": str(p.hi), "w": str(p.expr), "dw": str(d1), "d2w": str(d2)}
                   for p, d1, d2 in zip(a.pieces, a.dw, a.d2w, strict=True)],
        "numeric": any(is_numeric(v) for v in (norm.integral, a.variance, a.moments[4], a.dwdq_at_0))
        or a.positive.numeric or a.monotone.numeric,
    }
