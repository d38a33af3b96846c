"""Degenerate kernels, refused with the reason before they are analysed into nonsense.

A kernel w(q) given as text can be finite at q = 0 and still be no kernel: a pole inside the
support (``1/(q**3 - q - 1)`` at q = 1.3247...), a logarithmic singularity (``log(Abs(q - 1))``),
values that are not real (``sqrt(1 - q)`` beyond q = 1), values beyond double precision
(``exp(exp(exp(q)))`` on support 2 reaches e^1618, so sigma_1 ~ 1e-699 underflows and every
numeric stage would be wrong), or an infinite tail whose integral diverges or converges only
conditionally (``sin(q)/q``: SymPy integrates it to pi/2, but the integral of |w| diverges, and
so do the moments and the lattice sums). :func:`degeneracy` finds these, in this order:

1. poles: real roots of a polynomial denominator in [lo, hi] of each piece (Sturm sequences,
   exact: :meth:`sympy.Poly.intervals`) where the numerator does not vanish;
2. other singularities and non-real stretches: :func:`sympy.calculus.util.continuous_domain` of
   each non-rational piece (a removable point, e.g. sin(q)/q at 0, is accepted when the one-sided
   limits are finite), under a time limit: an expression it cannot decide in time is left to 3;
3. double precision: w sampled in float64 inside every piece (and on [lo, lo + 64] of an infinite
   one) must be finite and real;
4. the tail of an infinite support: the envelope max |w| per octave q in [2^k, 2^(k+1)) (k = 4..40,
   mpmath where float64 overflows) must decay faster than 1/q (exponent fitted over the last ten
   octaves), so that w is absolutely integrable.

Each test is a sufficient sign of a bad kernel; none can reject a kernel of the catalogue.
"""

from __future__ import annotations

import math
import warnings
from functools import cache

import mpmath
import numpy as np
import sympy as sp

from kernelsym.analysis.exact import OutOfTime, float_constants, time_limit, value_at
from kernelsym.kernel import Kernel
from kernelsym.symbols import q

#: wall-clock budget of the symbolic checks (1, 2) of one kernel
CHECK_SECONDS = 4.0
#: points per finite piece of the float64 check
SAMPLES = 257
#: the tail must decay like q^-p with p above this (absolute integrability in 1D needs p > 1)
TAIL_EXPONENT = 1.05


def _g(x) -> str:
    return f"{float(x):.6g}"


def _poles(expr: sp.Expr, lo: sp.Expr, hi: sp.Expr) -> str | None:
    """A real root of the denominator in [lo, hi] (hi finite) where the numerator is not 0, as text; else None."""
    num, den = sp.fraction(sp.together(expr))
    if den.is_number or not den.is_polynomial(q):
        return None
    if num.is_polynomial(q):  # cancel common factors: (q - 1)/(q**2 - 1) has no pole at 1
        common = sp.gcd(num, den)
        num, den = sp.cancel(num / common), sp.cancel(den / common)
        if den.is_number:
            return None
    top = hi if hi.is_finite else None
    for root in _real_roots(sp.Poly(den, q), lo, top):
        value = sp.N(num.subs(q, root), 30)
        if value.is_number and abs(value) > sp.Float("1e-20"):
            return f"w has a pole at q = {_g(root)} inside the support (its denominator {sp.sstr(den)} vanishes there)"
    return None


def _real_roots(poly: sp.Poly, lo: sp.Expr, top: sp.Expr | None) -> list:
    """The real roots of ``poly`` in [lo, top] (top None: no upper end): exact isolation over Q, else numeric."""
    try:
        return [sp.nsimplify((a + b) / 2) if a != b else a
                for (a, b), _ in poly.intervals(inf=lo, sup=top, eps=sp.Rational(1, 10**9))]
    except (sp.PolynomialError, sp.polys.polyerrors.DomainError):
        coeffs = [complex(sp.N(c, 30)) for c in poly.all_coeffs()]
        hi = math.inf if top is None else float(top)
        return [sp.Float(r.real, 17) for r in np.roots(coeffs)
                if abs(r.imag) <= 1e-9 * max(1.0, abs(r)) and float(lo) - 1e-12 <= r.real <= hi + 1e-12]


def _singular(expr: sp.Expr, lo: sp.Expr, hi: sp.Expr) -> str | None:
    """Where ``expr`` is not continuous on [lo, hi) (continuous_domain), unless the gap is a removable point."""
    from sympy.calculus.util import continuous_domain

    if expr.is_polynomial(q) or (expr.is_rational_function(q)):
        return None
    span = sp.Interval.Ropen(lo, hi)
    try:
        domain = continuous_domain(expr, q, span)
    except (NotImplementedError, ValueError, TypeError):
        return None
    gap = span - domain
    if gap is sp.S.EmptySet:
        return None
    points = list(gap) if isinstance(gap, sp.FiniteSet) else None
    if points is not None:
        for x in points:
            sides = [value_at(expr, x, "+")] + ([value_at(expr, x, "-")] if bool(x > lo) else [])
            if any(v.has(sp.oo, -sp.oo, sp.zoo, sp.nan) or v.is_extended_real is False for v in sides):
                return f"w is singular at q = {_g(x)} (infinite or undefined there: a pole, or a log of 0?)"
        return None
    return f"w is not real or not continuous for q in {_interval(gap)} (a root or log of a negative number, or " \
           "a pole?)"


def _interval(s: sp.Set) -> str:
    """(1, 2], [0, 1) ... for an interval; SymPy's text otherwise."""
    if isinstance(s, sp.Interval):
        return f"{'(' if s.left_open else '['}{_g(s.start)}, {_g(s.end)}{')' if s.right_open else ']'}"
    return sp.sstr(s)


def _floats(f, qs: np.ndarray) -> np.ndarray:
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            values = np.asarray(f(qs))
        except (ArithmeticError, ValueError, TypeError):
            values = np.array([_one(f, x) for x in qs])
    return np.broadcast_to(values, qs.shape)


def _one(f, x: float):
    try:
        return complex(f(x))
    except (ArithmeticError, ValueError, TypeError):
        return math.nan


def _double(expr: sp.Expr, lo: float, hi: float) -> str | None:
    """Float64 values inside the piece must be finite and real.

    (``modules=[np]``: SymPy's NumPy printer with the namespace of the numpy module itself; the string
    ``"numpy"`` would run ``from numpy import *`` once per process, which imports every lazily loaded
    numpy submodule, f2py and testing included: 245 modules, 0.1 s, for the same functions.)
    """
    f = sp.lambdify(q, float_constants(expr), modules=[np])
    end = lo + 64.0 if math.isinf(hi) else hi
    qs = lo + (end - lo) * (np.arange(SAMPLES) + 0.5731) / SAMPLES  # off the rationals: 0/0 points stay unsampled
    values = _floats(f, qs)
    if np.iscomplexobj(values):
        bad = np.abs(values.imag) > 1e-12 * np.maximum(np.abs(values.real), 1e-300)
        if bad.any():
            return f"w(q) is not real at q = {_g(qs[bad][0])} (a root or log of a negative number?)"
        values = values.real
    values = values.astype(float) if values.dtype == object else values
    nan = np.isnan(values)
    if nan.any():
        return f"w(q) is undefined at q = {_g(qs[nan][0])} (not a real number: a root or log of a negative number?)"
    big = np.isinf(values)
    if big.any():
        return (f"w(q) overflows double precision at q = {_g(qs[big][0])} (|w| > 1.8e308), so its normalisation "
                "underflows and the numeric stages cannot represent it: rescale or simplify w")
    return None


def _envelope(expr: sp.Expr, lo: float) -> tuple[list[float], list[bool]]:
    """max |w| and whether w changes sign, per octave q in [lo + 2^k, lo + 2^(k+1)), k = 4..40."""
    f = sp.lambdify(q, float_constants(expr), modules=[np])
    g = sp.lambdify(q, expr, modules="mpmath")
    envelope, flips = [], []
    for k in range(4, 41):
        qs = lo + 2.0**k * (1 + (np.arange(64) + 0.5) / 64)
        values = np.real_if_close(_floats(f, qs)).astype(complex).real
        bad = ~np.isfinite(values)
        if bad.any():  # overflow in an intermediate (cosh(q) exp(-q^2)): mpmath has no such limit
            with mpmath.workdps(15):
                values = values.copy()
                for i in np.flatnonzero(bad):
                    try:
                        values[i] = float(mpmath.re(g(mpmath.mpf(qs[i]))))
                    except (ArithmeticError, ValueError, TypeError, OverflowError):
                        values[i] = math.inf
        envelope.append(float(np.max(np.abs(values))))
        flips.append(bool(np.any(values > 0) and np.any(values < 0)))
    return envelope, flips


def _tail(expr: sp.Expr, lo: float) -> str | None:
    """The envelope of |w| must decay faster than q^-TAIL_EXPONENT over the last ten octaves (k = 31..40)."""
    envelope, flips = _envelope(expr, lo)
    if not all(math.isfinite(e) for e in envelope):
        return "w grows without bound in its tail, so its integral over the infinite support diverges"
    last = envelope[-11:]
    if last[-1] == 0.0 or max(last) < 1e-300:
        return None
    floor = 1e-300
    ks = np.arange(len(last), dtype=float)
    slope = np.polyfit(ks, np.log2(np.maximum(last, floor)), 1)[0]
    exponent = -slope
    if exponent > TAIL_EXPONENT:
        return None
    oscillates = any(flips[-11:])
    what = ("its sign oscillates and |w| decays only like q^-%.2f, so the integral over the infinite support "
            "converges at best conditionally (the integral of |w|, the moments and the lattice sums diverge)"
            if oscillates else "|w| decays only like q^-%.2f, so its integral over the infinite support diverges")
    return f"w is not absolutely integrable: {what % max(exponent, 0.0)}; give it a faster-decaying tail or a " \
           "finite support"


@cache
def degeneracy(kernel: Kernel) -> str | None:
    """Why ``kernel`` is degenerate (see the module docstring), or None when no test finds a problem."""
    try:
        with time_limit(CHECK_SECONDS):
            for piece in kernel.pieces:
                hi = piece.hi if piece.hi.is_finite else sp.oo
                found = _poles(piece.expr, piece.lo, hi) or _singular(piece.expr, piece.lo, hi)
                if found:
                    return found
    except OutOfTime:
        pass  # too hard to decide symbolically: the float checks below still run
    for piece in kernel.pieces:
        found = _double(piece.expr, float(piece.lo), float(piece.hi))
        if found:
            return found
    last = kernel.pieces[-1]
    if not last.hi.is_finite:
        try:
            with time_limit(CHECK_SECONDS):
                return _tail(last.expr, float(last.lo))
        except OutOfTime:
            return "w cannot be evaluated in its tail within the time limit (it grows too fast?), so its " \
                   "integral over the infinite support cannot be checked: give it a finite support"
    return None
