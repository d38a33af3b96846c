"""What an export holds, language-free: the kernel's functions piece by piece in a form fit for floating point.

:func:`functions` gathers, from the exact kernel and its companions (:mod:`kernelsym.analysis.companions`),

==========  ======================================================  =====================
name        on each piece [lo, hi) of the kernel                    beyond the support R
==========  ======================================================  =====================
``w``       the shape w(q) as stored (not normalised)               0
``dw``      w'(q)                                                   0
``d2w``     w''(q)                                                  0
``phi``     softening potential phi(q) (3D, unit mass, G = h = 1)   -1/q
``force``   softening force f(q) = phi'(q) = M(q)/q^2               1/q^2
``dphidh``  dphi/dh = -phi - q phi'                                 0
``gsoft``   q f'(q) - f(q)                                          -3/q^2
``drag``    the double-hump shape q^2 w(q)                          0
==========  ======================================================  =====================

Each piece is put in a form that keeps its relative accuracy (:func:`stable`): a rational function with
rational coefficients is factored over Q, linear factors oriented positive on the piece, as ``(2 - q)**3``
(so w and dphi/dh keep their digits as they vanish at R), other factors in Horner form in q - c with the
centre c chosen as the numba code generator chooses it; anything else is
left as SymPy prints it. Constants are folded to 40-digit floats (:func:`fold`) just before printing.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import mpmath
import sympy as sp

from kernelsym.analysis.companions import BEYOND, companions
from kernelsym.analysis.exact import SYMPY_SECONDS, OutOfTime, is_finite_number, time_limit, value_at
from kernelsym.analysis.normalise import normalisation_status
from kernelsym.errors import KernelError
from kernelsym.kernel import Kernel
from kernelsym.numeric.codegen import _center, _shifted
from kernelsym.symbols import q

NAMES = ("w", "dw", "d2w", "phi", "force", "dphidh", "gsoft", "drag")


@dataclass(frozen=True)
class Function:
    """One function of q: ``pieces`` [(hi, expr)] in order from q = 0, ``beyond`` for q >= R (None: infinite R).

    ``at_zero`` is the limit q -> 0+ where the first piece cannot be evaluated at 0 (e.g. sin(q)/q), else None.
    """

    name: str
    pieces: tuple[tuple[sp.Expr, sp.Expr], ...]
    beyond: sp.Expr | None
    at_zero: sp.Expr | None


def _oriented(a: sp.Expr, b: sp.Expr, mid: sp.Expr) -> tuple[int, sp.Expr]:
    """(sign, factor) with sign * factor = a q + b and factor > 0 on the piece (e.g. 2 - q on [1, 2))."""
    sign = 1 if a * mid + b > 0 else -1
    return sign, sp.Add(sign * b, sign * a * q, evaluate=False) if b != 0 else sign * a * q


def _horner(coeffs: list, lo: sp.Expr, hi: sp.Expr) -> sp.Expr:
    """Horner form in t = q - c, with the centre c in {lo, mid, hi} that the numba code generator picks
    (least cancellation over the piece, :func:`kernelsym.numeric.codegen._center`), unevaluated."""
    c = _center(coeffs, lo, hi)
    var = q if c == 0 else sp.Add(q, -c, evaluate=False)
    b = _shifted(coeffs, c)
    expr = b[-1]
    for coeff in reversed(b[:-1]):
        product = sp.Mul(var, expr, evaluate=False) if expr != 1 else var
        expr = product if coeff == 0 else sp.Add(coeff, product, evaluate=False)
    return expr


def _factored(poly: sp.Poly, lo: sp.Expr, hi: sp.Expr) -> tuple[sp.Expr, list[sp.Expr]]:
    """(content, factors) of ``poly`` over Q: linear ones oriented, the others in centred Horner form."""
    mid = lo + 1 if hi == sp.oo else (lo + hi) / 2
    content, factors = poly.factor_list()
    out = []
    for f, m in factors:
        if f.degree() == 1:
            a, b = f.all_coeffs()
            sign, lin = _oriented(a, b, mid)
            content *= sign**m
            out.append(lin if m == 1 else sp.Pow(lin, m, evaluate=False))
        else:
            h = _horner(list(reversed(f.all_coeffs())), lo, hi)
            out.append(h if m == 1 else sp.Pow(h, m, evaluate=False))
    return content, out


def stable(expr: sp.Expr, lo: sp.Expr, hi: sp.Expr) -> sp.Expr:
    """``expr`` in a form that keeps its relative accuracy on [lo, hi) (see the module docstring)."""
    expr = sp.sympify(expr)
    if not expr.has(q):
        return expr
    const, rest = expr.as_independent(q, as_Add=False)
    if not rest.is_rational_function(q):
        return expr
    num, den = (sp.Poly(part, q) for part in sp.fraction(sp.cancel(sp.together(rest))))
    if any(p.domain not in (sp.ZZ, sp.QQ) for p in (num, den)):
        return expr
    (cn, top), (cd, bottom) = _factored(num, lo, hi), _factored(den, lo, hi)
    total = const * cn / cd
    parts = ([total] if total != 1 or not top else []) + top
    product = parts[0] if len(parts) == 1 else sp.Mul(*parts, evaluate=False)
    if not bottom:
        return product
    return sp.Mul(product, sp.Pow(bottom[0] if len(bottom) == 1 else sp.Mul(*bottom, evaluate=False), -1,
                                  evaluate=False), evaluate=False)


def fold(expr: sp.Expr) -> sp.Expr:
    """Numeric sub-expressions as 40-digit Floats, the numbers of a sum or product combined into one first.

    Integer exponents are kept (printed as powers or products).
    """
    if expr.is_Integer or not expr.args and not expr.is_number:
        return expr
    if expr.is_number:
        return sp.Float(sp.N(expr, 40), 40)
    if expr.is_Pow and expr.exp.is_Integer:
        return sp.Pow(fold(expr.base), expr.exp, evaluate=False)
    if expr.is_Mul or expr.is_Add:
        numbers = [a for a in expr.args if a.is_number]
        rest = [fold(a) for a in expr.args if not a.is_number]
        if numbers:
            c = expr.func(*numbers)
            if c != (1 if expr.is_Mul else 0):
                number = c if c == -1 else sp.Float(sp.N(c, 40), 40)
                rest.insert(0 if expr.is_Mul else len(rest), number)
        return rest[0] if len(rest) == 1 else expr.func(*rest, evaluate=False)
    return expr.func(*[fold(a) for a in expr.args], evaluate=False)


def _zero_limit(expr: sp.Expr) -> sp.Expr | None:
    value = expr.subs(q, 0)
    if is_finite_number(value):
        return None
    value = value_at(expr, sp.Integer(0), "+")
    if not is_finite_number(value):
        raise KernelError(f"{expr} has no finite limit at q = 0: it cannot be exported")
    return value


#: functions that tend to a point mass's beyond R: near R they are printed as the point mass plus a correction
EDGE = ("phi", "force", "gsoft")


def _rational_over_q(expr: sp.Expr) -> bool:
    """True when ``expr`` is a constant times a rational function of q with rational coefficients."""
    rest = expr.as_independent(q, as_Add=False)[1]
    if not rest.is_rational_function(q):
        return False
    parts = sp.fraction(sp.cancel(sp.together(rest)))
    return all(sp.Poly(p, q).domain in (sp.ZZ, sp.QQ) for p in parts)


def _function(name: str, kernel: Kernel, exprs, beyond) -> Function:
    """The pieces of one function; on the upper half of the last piece of :data:`EDGE` functions, the point
    mass plus a correction that vanishes at R as a power of (R - q), factored (M(q)/q^2 near R is
    1/q^2 minus a small difference: printed directly it loses up to 7 digits near R)."""
    pieces = [(p.hi, stable(e, p.lo, p.hi)) for p, e in zip(kernel.pieces, exprs, strict=True)]
    last = kernel.pieces[-1]
    if name in EDGE and kernel.compact:
        correction = sp.expand(exprs[-1] - beyond)
        if _rational_over_q(correction):
            mid = (last.lo + last.hi) / 2
            pieces[-1] = (mid, stable(exprs[-1], last.lo, mid))
            pieces.append((last.hi, sp.Add(beyond, stable(correction, mid, last.hi), evaluate=False)))
    return Function(name, tuple(pieces), beyond if kernel.compact else None, _zero_limit(exprs[0]))


#: terms of the Taylor series used near q = 0 for kernels whose first piece is not a rational function
SERIES_TERMS = 40
#: the series is used on [0, q_s) for the largest q_s here where every series is within 1e-17 of its closed form
_SERIES_ENDS = tuple(sp.Rational(k, 20) for k in range(12, 1, -1))


def _taylor(kernel: Kernel) -> tuple[sp.Expr, list] | None:
    """(q_s, [a_k]) with w = sum a_k q^k on [0, q_s) to below 1e-18, or None (rational first piece, no series).

    Near q = 0 the closed forms of M(q)/q^2 and of q f' - f are differences of O(1) terms (for the cosine
    kernel, sin(pi q/2)/q^2 against q^-1): they lose about log10(1/q^4) digits. The series are exact term
    by term (module docstring of :mod:`kernelsym.analysis.companions`): with c = 4 pi sigma_3 and
    T0 = dphi/dh(0), f = c sum a_k q^(k+1)/(k+3), phi = -T0 + c sum a_k q^(k+2)/((k+2)(k+3)),
    dphi/dh = T0 - c sum a_k q^(k+2)/(k+2), q f' - f = c sum k a_k q^(k+1)/(k+3).
    """
    first = kernel.pieces[0]
    soft = companions(kernel).softening
    if all(_rational_over_q(e) for e in (first.expr, soft[0].potential, soft[0].force)):
        return None
    try:
        with time_limit(SYMPY_SECONDS):
            series = sp.series(first.expr, q, 0, SERIES_TERMS + 1).removeO()
            coeffs = [series.coeff(q, k) for k in range(SERIES_TERMS + 1)]
    except (OutOfTime, NotImplementedError, ValueError, TypeError):
        return None
    if any(not is_finite_number(a) for a in coeffs):
        return None
    series = _series_columns(kernel, coeffs)
    exact = _first_columns(kernel)
    for end in _SERIES_ENDS:
        if end < first.hi and _series_error(series, exact, end) <= 1e-17:
            return end, coeffs
    return None


def _series_error(series: dict, exact: dict, end: sp.Expr) -> float:
    """The largest relative difference between each series and its closed form at q = end (30 digits)."""
    worst = 0.0
    with mpmath.workdps(30):
        x = mpmath.mpf(sp.N(end, 35))
        for name, poly in series.items():
            a = sp.lambdify(q, poly, "mpmath")(x)
            b = sp.lambdify(q, exact[name], "mpmath")(x)
            worst = max(worst, float(abs(a - b) / abs(b)) if b != 0 else float(abs(a)))
    return worst


def _first_columns(kernel: Kernel) -> dict:
    """Every function's closed form on the first piece."""
    p, soft = kernel.pieces[0], companions(kernel).softening[0]
    return {"w": p.expr, "dw": sp.diff(p.expr, q), "d2w": sp.diff(p.expr, q, 2), "phi": soft.potential,
            "force": soft.force, "dphidh": soft.dphidh, "gsoft": soft.gsoft, "drag": q**2 * p.expr}


def _series_columns(kernel: Kernel, coeffs: list) -> dict:
    c = companions(kernel)
    rho = 4 * sp.pi * c.sigma_3
    t0 = c.dphidh_at_0
    n = range(len(coeffs))
    return {
        "w": sum(coeffs[k] * q**k for k in n),
        "dw": sum(k * coeffs[k] * q**(k - 1) for k in n if k),
        "d2w": sum(k * (k - 1) * coeffs[k] * q**(k - 2) for k in n if k > 1),
        "phi": -t0 + rho * sum(coeffs[k] * q**(k + 2) / ((k + 2) * (k + 3)) for k in n),
        "force": rho * sum(coeffs[k] * q**(k + 1) / (k + 3) for k in n),
        "dphidh": t0 - rho * sum(coeffs[k] * q**(k + 2) / (k + 2) for k in n),
        "gsoft": rho * sum(k * coeffs[k] * q**(k + 1) / (k + 3) for k in n),
        "drag": sum(coeffs[k] * q**(k + 2) for k in n),
    }


def _float_horner(poly: sp.Expr) -> sp.Expr:
    """A polynomial with exact constant coefficients in Horner form, coefficients as 40-digit Floats;
    in q^2 when only even powers (after the lowest) appear."""
    coeffs = [sp.Float(sp.N(a, 40), 40) for a in reversed(sp.Poly(sp.expand(poly), q).all_coeffs())]
    nonzero = [i for i, a in enumerate(coeffs) if not a.is_zero]
    if not nonzero:
        return sp.Integer(0)
    low = nonzero[0]
    step = 2 if all((i - low) % 2 == 0 for i in nonzero) else 1
    var = sp.Pow(q, 2, evaluate=False) if step == 2 else q
    body = coeffs[low::step]
    expr = body[-1]
    for coeff in reversed(body[:-1]):
        product = sp.Mul(var, expr, evaluate=False)
        expr = product if coeff.is_zero else sp.Add(coeff, product, evaluate=False)
    return expr if low == 0 else sp.Mul(sp.Pow(q, low, evaluate=False) if low > 1 else q, expr, evaluate=False)


@cache
def functions(kernel: Kernel) -> dict[str, Function]:
    """Every exported function of ``kernel`` by name (see the module docstring).

    Where the first piece is not a rational function, every function starts with its Taylor polynomial
    on [0, q_s) (:func:`_taylor`), so that nothing loses digits as q -> 0.

    Raises
    ------
    KernelError
        When the kernel is not normalisable in 3D or its softening has no closed form (the reason says which).
    """
    c = companions(kernel)
    if c.softening is None:
        raise KernelError(f"cannot export {kernel.id!r}: {c.reasons.get('softening', 'no softening')}")
    soft = c.softening
    shapes = [p.expr for p in kernel.pieces]
    columns = {"w": shapes, "dw": list(kernel.derivative(1)), "d2w": list(kernel.derivative(2)),
               "phi": [p.potential for p in soft], "force": [p.force for p in soft],
               "dphidh": [p.dphidh for p in soft], "gsoft": [p.gsoft for p in soft],
               "drag": [q**2 * e for e in shapes]}
    outside = {"phi": BEYOND.potential, "force": BEYOND.force, "dphidh": BEYOND.dphidh, "gsoft": BEYOND.gsoft}
    out = {n: _function(n, kernel, columns[n], outside.get(n, sp.Integer(0))) for n in NAMES}
    taylor = _taylor(kernel)
    if taylor is None:
        return out
    end, coeffs = taylor
    series = _series_columns(kernel, coeffs)
    return {n: Function(n, ((end, _float_horner(series[n])), *f.pieces), f.beyond, None) for n, f in out.items()}


@dataclass(frozen=True)
class Constants:
    """The exact scalars an export states (None where not defined)."""

    support: sp.Expr
    sigma: dict
    w0: sp.Expr
    dphidh0: sp.Expr
    sigma_drag: sp.Expr | None
    viscosity_factor: sp.Expr | None
    hfact3: sp.Expr | None


@cache
def constants(kernel: Kernel) -> Constants:
    c = companions(kernel)
    return Constants(kernel.support, {d: normalisation_status(kernel, d).sigma for d in (1, 2, 3)},
                     value_at(kernel.pieces[0].expr, sp.Integer(0), "+"), c.dphidh_at_0, c.sigma_drag,
                     c.viscosity_factor, c.hfact[3])
