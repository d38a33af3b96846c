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
left as SymPy prints it, with Taylor polynomials at the ends where it cancels (:mod:`kernelsym.export.series`).
Near R the softening is printed as the point mass plus a correction that vanishes there. Constants are
folded to 40-digit floats (:func:`fold`) just before printing.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from kernelsym.analysis.companions import BEYOND, companions
from kernelsym.analysis.exact import is_finite_number, value_at
from kernelsym.analysis.normalise import normalisation_status
from kernelsym.errors import KernelError
from kernelsym.export import series
from kernelsym.export.series import rational_over_q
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


def _function(name: str, kernel: Kernel, exprs, beyond, zero: bool = True) -> Function:
    """The pieces of one function; on the upper half of the last piece of :data:`EDGE` functions, the point
    mass plus a correction that vanishes at R as a power of (R - q), factored (M(q)/q^2 near R is
    1/q^2 minus a small difference: printed directly it loses up to 7 digits near R)."""
    pieces = [(p.hi, stable(e, p.lo, p.hi)) for p, e in zip(kernel.pieces, exprs, strict=True)]
    last = kernel.pieces[-1]
    if name in EDGE and kernel.compact:
        correction = sp.expand(exprs[-1] - beyond)
        if rational_over_q(correction):
            mid = (last.lo + last.hi) / 2
            pieces[-1] = (mid, stable(exprs[-1], last.lo, mid))
            pieces.append((last.hi, sp.Add(beyond, stable(correction, mid, last.hi), evaluate=False)))
    return Function(name, tuple(pieces), beyond if kernel.compact else None, _zero_limit(exprs[0]) if zero else None)


def _polynomial(coeffs: list, x: sp.Expr = q) -> sp.Expr:
    """sum coeffs[k] x^k (ascending; mpf or exact) in Horner form with 40-digit Float coefficients, unevaluated;
    in x^2 when only every other power (after the lowest) appears. ``x`` may be an unevaluated q - R."""
    cs = [sp.Float(sp.N(c, 40) if isinstance(c, sp.Basic) else c, 40) for c in coeffs]
    nonzero = [i for i, c in enumerate(cs) if not c.is_zero]
    if not nonzero:
        return sp.Integer(0)
    low, top = nonzero[0], nonzero[-1]
    step = 2 if all((i - low) % 2 == 0 for i in nonzero) else 1
    var = sp.Pow(x, 2, evaluate=False) if step == 2 else x
    body = cs[low:top + 1:step]
    expr = body[-1]
    for c in reversed(body[:-1]):
        product = sp.Mul(var, expr, evaluate=False)
        expr = product if c.is_zero else sp.Add(c, product, evaluate=False)
    if low == 0:
        return expr
    return sp.Mul(sp.Pow(x, low, evaluate=False) if low > 1 else x, expr, evaluate=False)


def _near_support(point: sp.Expr, terms: dict, support: sp.Expr) -> sp.Expr:
    """point + sum_j poly_j(q - R) / q^j, unevaluated (see :func:`kernelsym.export.series.at_support`);
    also about an interior centre (:func:`kernelsym.export.series.in_middle`)."""
    shift = sp.Add(q, -support, evaluate=False)
    parts = [] if point == 0 else [point]
    for j, coeffs in sorted(terms.items()):
        poly = _polynomial(coeffs, shift)
        parts.append(poly if j == 0 else sp.Mul(poly, sp.Pow(q, -j, evaluate=False), evaluate=False))
    return parts[0] if len(parts) == 1 else sp.Add(*parts, evaluate=False)


@cache
def functions(kernel: Kernel) -> dict[str, Function]:
    """Every exported function of ``kernel`` by name (see the module docstring).

    Where the softening is not a rational function, every function starts with its Taylor polynomial on
    [0, q_s) and the softening ends with the point mass plus polynomials in q - R on [q_e, R)
    (:mod:`kernelsym.export.series`), so that nothing loses digits at either end.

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
    start = series.at_zero(kernel)
    out = {n: _function(n, kernel, columns[n], outside.get(n, sp.Integer(0)), zero=start is None) for n in NAMES}
    if start is not None:
        end, polys = start
        out = {n: Function(n, ((end, _polynomial(polys[n])), *f.pieces), f.beyond, None) for n, f in out.items()}
    edge = series.at_support(kernel, start[0] if start else sp.Integer(0))
    if edge is not None:
        q_e, parts = edge
        near = {n: _near_support(*parts[n], kernel.support) for n in parts}
        out = {n: Function(n, (*f.pieces[:-1], (q_e, f.pieces[-1][1]), (kernel.support, near.get(n, f.pieces[-1][1]))),
                           f.beyond, f.at_zero) for n, f in out.items()}
        middle = series.in_middle(kernel, start[0], q_e) if start is not None and len(kernel.pieces) == 1 else None
        if middle is not None:
            inner = {n: _near_support(*middle["parts"][n], middle["centre"]) for n in middle["parts"]}
            out = {n: Function(n, (f.pieces[0], (q_e, inner.get(n, f.pieces[1][1])), *f.pieces[2:]), f.beyond,
                               f.at_zero) for n, f in out.items()}
    return out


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
