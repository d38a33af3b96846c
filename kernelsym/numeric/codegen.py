"""Code generation: a kernel's exact pieces printed as a numba module, written to a cache and imported.

For a kernel and a dimension d the generated module holds scalar ``@njit(cache=True)`` functions of
the dim-normalised kernel (sigma_d from :func:`kernelsym.analysis.normalise.sigma`)

.. math:: w_d(q) = \\sigma_d w(q), \\qquad w_d'(q), \\qquad w_d''(q), \\qquad q \\ge 0,

one ``if q < k1: ... elif q < k2: ... else: return 0.0`` chain over the pieces (the form
``lambdify(..., "math")`` prints and numba compiles well), plus loops over float64 arrays.
At q = 0 the first piece is used, so ``dw(0.0)`` is the one-sided limit q -> 0+ (criterion 2,
Eq. (8) of the paper). Where the first piece has a removable singularity at 0 (f(q)/q^n with f analytic,
e.g. the sinc kernels sin^n(pi q/2)/(pi q/2)^n) its exact Taylor polynomial of degree :data:`TAYLOR_DEGREE`
(in q2 = q*q when even or odd) is printed for q < q_s, q_s chosen where the polynomial has converged to
double precision: the direct formula cancels there (terms ~ q^-n for w' ~ q); elsewhere a singular first
piece gets its exact one-sided value at q = 0.0 only.

Printing, piece by piece:

* a rational function of q with rational coefficients is factored over Q; each linear factor is
  printed as ``b - a*q`` to the power m, oriented positive on its interval, so values near a zero at a
  knot or at the support keep their relative accuracy ((3 - q)^5 near q = 3); other factors are
  printed in Horner form in t = q - c, with the centre c in {lo, mid, hi} of the piece that
  minimises the worst ratio sum_k |b_k t^k| / |p(q)| over the piece (no cancellation);
* an integer power m >= 2 of such a factor (held in a local ``t_b1``, ``t_b2``...) or of the variable is
  written as the products numba's ``**`` computes for an integer exponent, binary powering:
  ``t_b1*((t_b1*t_b1)*(t_b1*t_b1))`` for m = 5. The same multiplications in the same order give the
  same bits, but numba no longer compiles its integer-power helper for every function that has a
  ``**`` (about 0.07 s each, measured; a kernel's ``w``, ``dw`` and ``wdw`` compile for every new kernel);
* anything else goes through :class:`sympy.printing.pycode.PythonCodePrinter` (``math.exp``,
  ``math.cos``...) after every numeric sub-expression is folded to a float;
* constants are folded exactly (SymPy, 40 digits) and printed with ``repr(float(...))``: 17
  significant digits, an exact round trip.

The source is deterministic (no timestamps, object ids or hash-ordered iteration), so it names
its own file: ``k_<id>_d<dim>_<sha256[:12]>.py`` in ``$KERNELSYM_CACHE`` (default
``~/.cache/kernelsym/codegen``), written atomically (tempfile + ``os.replace``; processes may
race) and imported with importlib, so that numba's ``cache=True`` finds it again in the next
process. A small index file, keyed by the kernel's exact data (and the sources of this module,
:mod:`kernelsym.kernel`, the normalisation modules and the SymPy version), points to the module, so
a warm process skips SymPy altogether. This cache directory (:func:`kernelsym.numeric.generated.cache_dir`)
is the only place the library writes to, and only this module writes there.
"""

from __future__ import annotations

import hashlib
import math
import re
import sys
from dataclasses import dataclass
from functools import cache, lru_cache
from pathlib import Path

import sympy as sp
from sympy.printing.codeprinter import PrintMethodNotImplementedError
from sympy.printing.pycode import PythonCodePrinter

from kernelsym.errors import KernelError
from kernelsym.kernel import Kernel
from kernelsym.numeric.generated import _cache_dir, cache_dir, is_module_file  # noqa: F401
from kernelsym.numeric.generated import load as _load
from kernelsym.numeric.generated import module_name as _module_name
from kernelsym.outfiles import digest, read_verified, write_atomic, write_generated
from kernelsym.symbols import q

__all__ = ["NumericKernel", "cache_dir", "generate_source", "numeric"]

_NAMES = ("w", "dw", "d2w")
#: wall-clock budget of generating one module (exact sigma_d, derivatives, printing); catalogue kernels take < 1 s
GENERATE_SECONDS = 20.0


@dataclass(frozen=True)
class NumericKernel:
    """Compiled callables of the dim-normalised kernel sigma_d w(q) (see the module docstring)."""

    kernel_id: str
    name: str
    dim: int
    w: object
    dw: object
    d2w: object
    wdw: object
    w_array: object
    dw_array: object
    d2w_array: object
    support: float
    sigma: float
    knots: tuple[float, ...]
    source: str
    module_path: str


def _lit(value) -> str:
    """An exact SymPy number as a float literal with 17 significant digits (exact round trip)."""
    value = float(sp.N(value, 40))
    return repr(value) if math.isfinite(value) else ("-" if value < 0 else "") + "math.inf"


# -- rational functions: factored, Horner in a well-chosen variable ------------------------------

def _center(coeffs: list, lo: sp.Expr, hi: sp.Expr) -> sp.Expr:
    """The expansion point in {lo, mid, hi} that minimises cancellation in Horner form.

    The measure is max over the piece of sum_k |b_k t^k| / |p(q)|, t = q - c (points where
    |p| < 1e-8 max |p| are left out: no centre helps at an interior zero).
    """
    if hi == sp.oo:
        return lo
    fc = [float(c) for c in coeffs]
    xs = [float(lo) + (float(hi) - float(lo)) * i / 64 for i in range(65)]
    values = [abs(sum(c * x**k for k, c in enumerate(fc))) for x in xs]
    if not all(math.isfinite(v) for v in values) or not max(values) > 0:
        raise OverflowError("the factor's coefficients overflow double precision")  # _print_piece prints it as is
    floor = 1e-8 * max(values)
    best, best_cond = lo, math.inf
    for c in (lo, (lo + hi) / 2, hi):
        cf = float(c)
        b = _shifted(fc, cf)
        cond = max(sum(abs(bk * (x - cf)**k) for k, bk in enumerate(b)) / v
                   for x, v in zip(xs, values, strict=True) if v > floor)
        if cond < best_cond / 2:  # prefer the lower end (t = q on the first piece) unless clearly worse
            best, best_cond = c, cond
    return best


def _shifted(coeffs: list, c) -> list:
    """Coefficients of p(t + c) from those of p(q), low to high (Taylor shift; exact for exact input)."""
    res = list(coeffs)
    for i in range(len(res)):
        for j in range(len(res) - 2, i - 1, -1):
            res[j] = res[j] + c * res[j + 1]
    return res


def _ipow(v: str, m: int) -> str:
    """``v**m`` for a name ``v`` and m >= 1 as the products of binary powering, parenthesised as one operand.

    numba computes ``x**m`` (float x, integer m) as ``r = 1.0; while m: if m & 1: r *= x; x *= x; m >>= 1``:
    the operands joined here, left to right, are the squares that loop multiplies into r, so the value is
    the same to the last bit (1.0 * x is exact), without the helper numba compiles for ``**``.
    """
    factors, square = [], v
    while True:
        if m & 1:
            factors.append(square)
        m >>= 1
        if not m:
            break
        square = f"({square}*{square})"
    return factors[0] if len(factors) == 1 else f"({'*'.join(factors)})"


def _horner(coeffs: list, v: str) -> str:
    """``b0 + v*(b1 + v*(...))`` from exact coefficients (low to high), zero runs as powers."""
    def power(m):
        return _ipow(v, m)

    def nested(cs):
        head = _lit(cs[0])
        rest = cs[1:]
        if not any(rest):
            return head
        m = next(i for i, c in enumerate(rest) if c != 0)
        tail = rest[m:]
        if len(tail) == 1:
            term = {1: "", -1: "-"}.get(tail[0], f"{_lit(tail[0])}*") + power(m + 1)
        else:
            term = f"{power(m + 1)}*({nested(tail)})"
        return f"{head} - {term[1:]}" if term.startswith("-") else f"{head} + {term}"

    m = next(i for i, c in enumerate(coeffs) if c != 0)
    body = nested(coeffs[m:])
    if m == 0:
        return body
    return f"{power(m)}*({body})" if len(coeffs) - m > 1 else f"{body}*{power(m)}"


def _linear(a: sp.Integer, b: sp.Integer, sign: int) -> str:
    """``sign * (a q + b)`` printed as ``2.0 - q``, ``3.0*q + 2.0``, ``q``..."""
    a, b = sign * a, sign * b
    aq = "q" if abs(a) == 1 else f"{_lit(abs(a))}*q"
    if b == 0:
        return aq if a > 0 else f"-{aq}"
    return f"{aq} {'+' if b > 0 else '-'} {_lit(abs(b))}" if a > 0 else f"{_lit(b)} - {aq}"


def _product(total: sp.Expr, top: list[tuple[str, int]], bottom: list[tuple[str, int]]) -> str:
    """``total * prod(top) / prod(bottom)`` from (text, power) factors, parenthesised as needed
    (a factor with a power > 1 is a name: :func:`_rational` holds it in a local)."""
    def factor(text, mult, alone=False):
        if alone and mult == 1:
            return text
        text = f"({text})" if " " in text or text.startswith("-") else text
        return text if mult == 1 else _ipow(text, mult)

    alone = total == 1 and len(top) == 1 and not bottom
    parts = [factor(t, m, alone) for t, m in top]
    if abs(total) != 1 or not parts:
        parts.insert(0, _lit(total))
    text = ("-" if total == -1 and top else "") + "*".join(parts)
    if bottom:
        den = "*".join(factor(t, m) for t, m in bottom)
        text += "/" + (den if len(bottom) == 1 else f"({den})")
    return text


def _factors(poly: sp.Poly) -> tuple[sp.Expr, list[tuple[list, int]]]:
    """(content, [(coefficients low to high, multiplicity), ...]) of an irreducible factorisation over Q."""
    content, factors = poly.factor_list()
    return content, [(list(reversed(f.all_coeffs())), m) for f, m in factors]


def _representable(total: sp.Expr, factors, lo: sp.Expr, hi: sp.Expr) -> bool:
    """False when the factored form leaves double precision: the content ``total`` under- or overflows, or a
    factor's power may exceed 1e300 on the piece ((241000675261 q + 10^13)^64 with the content 10^-832: 0 * inf).
    The piece is then printed as written (:class:`_Printer`), where the numbers stay moderate."""
    if total != 0 and not 1e-300 < abs(float(total)) < 1e300:
        return False
    reach = max(abs(float(lo)), 1.0 if hi == sp.oo else abs(float(hi)), 1.0)
    for coeffs, mult in factors:
        size = sum(abs(float(c)) * reach**k for k, c in enumerate(coeffs))
        if not math.isfinite(size) or (size > 0 and mult * math.log10(size) > 300):
            return False
    return True


def _rational(expr: sp.Expr, const: sp.Expr, lo: sp.Expr, hi: sp.Expr, t: str) -> tuple[list[str], str] | None:
    """``const * expr`` as (setup lines, expression), or None if expr is not rational over Q."""
    if expr.is_polynomial(q):
        polys = (sp.Poly(expr, q), sp.Poly(1, q))
    else:
        num, den = sp.fraction(sp.cancel(sp.together(expr)))
        polys = (sp.Poly(num, q), sp.Poly(den, q))
    if any(p.domain not in (sp.ZZ, sp.QQ) for p in polys):
        return None
    mid = lo + 1 if hi == sp.oo else (lo + hi) / 2
    (cn, top), (cd, bottom) = (_factors(p) for p in polys)
    total = const * cn / cd
    if not _representable(total, top + bottom, lo, hi):
        return None
    fold = next((i for i, (c, m) in enumerate(top) if m == 1 and len(c) > 2), None)
    setup, centres, parts = [], [], ([], [])
    for side, factors in enumerate((top, bottom)):
        for i, (coeffs, mult) in enumerate(factors):
            if len(coeffs) == 2:
                sign = 1 if coeffs[1] * mid + coeffs[0] > 0 else -1
                total *= sign**mult
                parts[side].append((_linear(coeffs[1], coeffs[0], sign), mult))
                continue
            if side == 0 and i == fold:
                coeffs, total = [total * c for c in coeffs], sp.Integer(1)
            c = _center(coeffs, lo, hi)
            if c != 0 and c not in centres:
                centres.append(c)
                setup.append(f"{t}{len(centres) if len(centres) > 1 else ''} = q - {_lit(c)}")
            var = "q" if c == 0 else t + (str(centres.index(c) + 1) if centres.index(c) else "")
            parts[side].append((_horner(_shifted(coeffs, c), var), mult))
    for side in parts:  # a factor raised to a power > 1 is computed once, into a local t_b1, t_b2...
        for i, (text, mult) in enumerate(side):
            if mult > 1 and not text.isidentifier():
                name = f"{t}_b{sum(line.startswith(f'{t}_b') for line in setup) + 1}"
                setup.append(f"{name} = {text}")
                side[i] = (name, mult)
    return setup, _product(total, *parts)


# -- everything else: SymPy's Python printer on constant-folded expressions -----------------------

class _Printer(PythonCodePrinter):
    """``PythonCodePrinter`` with floats printed as exact 17-digit literals, integer powers kept."""

    def _print_Float(self, expr):
        return repr(float(expr))

    def _print_Integer(self, expr):
        return repr(float(expr))

    def _print_Rational(self, expr):
        return _lit(expr)

    def _print_Pow(self, expr, rational=False):
        if expr.exp.is_Integer and expr.exp > 1 and expr.base.is_Symbol:  # q**2 -> (q*q): see _ipow
            return _ipow(self._print(expr.base), int(expr.exp))
        if expr.exp.is_Integer:  # other integer powers stay integer (numba's integer power: the same bits)
            base = self.parenthesize(expr.base, sp.printing.precedence.PRECEDENCE["Pow"])
            return f"{base}**{int(expr.exp)}" if expr.exp > 0 else f"(1.0/{base}**{-int(expr.exp)})"
        return super()._print_Pow(expr, rational=rational)


def _fold(expr: sp.Expr) -> sp.Expr:
    """Every numeric sub-expression replaced by a 40-digit Float (integers kept for powers)."""
    if expr.is_Integer or not expr.args and not expr.is_number:
        return expr
    if expr.is_number:
        return sp.Float(sp.N(expr, 40), 40)
    return expr.func(*[_fold(a) for a in expr.args])


@cache
def _print_piece(expr: sp.Expr, lo: sp.Expr, hi: sp.Expr) -> tuple[tuple[str, ...], str]:
    """(setup lines, expression text) for one piece of w, w' or w'' (shifted variables named t, t2...)."""
    if expr == 0:
        return (), "0.0"
    if not expr.has(q):
        return (), _lit(expr)
    const, rest = expr.as_independent(q, as_Add=False)
    if rest.is_rational_function(q):
        try:
            printed = _rational(rest, const, lo, hi, "t")
        except OverflowError:  # coefficients beyond double precision, e.g. (1 + b q)**64 expanded: print as written
            printed = None
        if printed is not None and "math.inf" not in printed[1] and not any("math.inf" in s for s in printed[0]):
            return tuple(printed[0]), printed[1]
    try:
        return (), _Printer().doprint(_fold(expr))
    except PrintMethodNotImplementedError:
        raise KernelError(f"no numeric code for {expr}: it uses a function outside Python's math module") from None


def _renamed(printed: tuple[tuple[str, ...], str], name: str) -> tuple[list[str], str]:
    """The printed piece with its locals t, t2..., t_b1... renamed (to share a function body)."""
    def rename(text):
        return re.sub(r"\bt(\d*(?:_\w+)?)\b", name + r"\1", text)

    setup, text = printed
    return [rename(line) for line in setup], rename(text)


# -- the module ---------------------------------------------------------------------------------

# -- a removable singularity at q = 0 (f(q)/q^n, f analytic: sin^n(q)/q^n): the Taylor polynomial near 0 ------

#: degree of the Taylor polynomial printed near a removable singularity at q = 0
TAYLOR_DEGREE = 40
#: the polynomial is used for q < q_s, the largest q (<= half the first piece) where its last term is below
#: TAYLOR_TOLERANCE and the sum of its terms' sizes below TAYLOR_CONDITION times the column's size: beyond it
#: the direct formula, whose cancellation (terms ~ q^-n for a value ~ 1) costs about eps / q_s^2 there
TAYLOR_TOLERANCE = 1e-18
TAYLOR_CONDITION = 16.0


def _singular_at_zero(expr: sp.Expr) -> bool:
    return expr.subs(q, 0).has(sp.nan, sp.zoo, sp.oo, -sp.oo)


def _taylor_coefficients(expr: sp.Expr) -> list | None:
    """Exact Taylor coefficients a_0..a_TAYLOR_DEGREE of expr at 0+, or None when it has no Taylor series there."""
    const, rest = expr.as_independent(q, as_Add=False)
    series = sp.expand(sp.series(rest, q, 0, TAYLOR_DEGREE + 1).removeO())
    if not series.is_polynomial(q) or series.has(sp.nan, sp.zoo, sp.oo, -sp.oo):
        return None
    coeffs = [const * c for c in sp.Poly(series, q).all_coeffs()[::-1]]
    return coeffs + [sp.Integer(0)] * (TAYLOR_DEGREE + 1 - len(coeffs))


def _derived(coeffs: list, order: int) -> list:
    """Coefficients of the order-th derivative of the polynomial with these coefficients (low to high)."""
    for _ in range(order):
        coeffs = [k * c for k, c in enumerate(coeffs)][1:]
    return coeffs


def _floats(coeffs: list) -> list[float]:
    return [float(sp.N(c, 20)) for c in coeffs]


def _converged(coeffs: list, x: float) -> bool:
    """The Taylor polynomial is good to double precision up to q = x: its last term is below TAYLOR_TOLERANCE
    and the sum of its terms' sizes below TAYLOR_CONDITION times the column's size on [0, x] (Horner's
    rounding error is about eps times that ratio)."""
    fc = _floats(coeffs)
    sizes = [abs(sum(c * (x * j / 16) ** k for k, c in enumerate(fc))) for j in range(1, 17)]
    scale = max(sizes)
    if scale == 0:
        return True
    last = max(k for k, c in enumerate(fc) if c != 0)
    terms = sum(abs(c) * x**k for k, c in enumerate(fc))
    return abs(fc[last]) * x**last <= TAYLOR_TOLERANCE * scale and terms <= TAYLOR_CONDITION * scale


def _taylor_cut(columns: list[list], hi: sp.Expr) -> float | None:
    """q_s: the largest q = (hi/2) 2^(-j/16) where every column's polynomial has converged (:func:`_converged`);
    None below 1e-3 (the direct formula would lose too many digits beyond it)."""
    top = 1.0 if hi == sp.oo else float(hi) / 2
    for j in range(240):
        x = float(f"{top * 2 ** (-j / 16):.2g}")
        if x < 1e-3:
            return None
        if all(_converged(c, x) for c in columns):
            return x
    return None


def _even_odd_horner(coeffs: list) -> str:
    """The polynomial in Horner form in q2 = q*q when it is even or odd (q*(...)), else in q."""
    if not any(coeffs[1::2]):
        return _horner(coeffs[0::2], "q2")
    if not any(coeffs[0::2]):
        return f"q*({_horner(coeffs[1::2], 'q2')})"
    return _horner(coeffs, "q")


@cache
def _near_zero(expr: sp.Expr, hi: sp.Expr) -> tuple[float, tuple[str, str, str]] | None:
    """(q_s, the printed Taylor polynomials of expr, expr', expr'') when expr (the first piece, sigma_d included)
    has a removable singularity at q = 0; None when it is regular there or has no Taylor series."""
    if not _singular_at_zero(expr):
        return None
    coeffs = _taylor_coefficients(expr)
    if coeffs is None:
        return None
    columns = [_derived(coeffs, order) for order in range(3)]
    cut = _taylor_cut(columns, hi)
    if cut is None:
        return None
    return cut, tuple(_even_odd_horner(_trimmed(c, cut)) for c in columns)


def _trimmed(coeffs: list, cut: float) -> list:
    """The coefficients without the trailing terms below TAYLOR_TOLERANCE / 100 of the value at q = cut."""
    value = abs(sum(c * cut**k for k, c in enumerate(_floats(coeffs))))
    floor = TAYLOR_TOLERANCE / 100 * value
    while len(coeffs) > 1 and abs(float(sp.N(coeffs[-1], 20)) * cut ** (len(coeffs) - 1)) < floor:
        coeffs = coeffs[:-1]
    return coeffs


def _function(name: str, columns: list[list[sp.Expr]], pieces, label: str, support: sp.Expr,
              near_zero=None) -> str:
    """One scalar njit function: an if/elif/else chain over the pieces, returning one value per column.

    ``near_zero`` = (q_s, texts) puts the first piece's Taylor polynomials (texts[order] for column ``order``)
    before the chain for q < q_s: a removable singularity at 0 (:func:`_near_zero`).
    """
    from kernelsym.analysis.exact import value_at

    lines = ["@njit(cache=True)", f"def {name}(q):", f'    """{label} for q >= 0."""']
    firsts = [col[0] for col in columns]
    if near_zero is not None:
        cut, texts = near_zero
        orders = [0, 1] if len(columns) == 2 else [_NAMES.index(name)]
        lines += [f"    if q < {_lit(cut)}:  # Taylor polynomial of degree {TAYLOR_DEGREE}: w is f(q)/q^n there",
                  "        q2 = q*q", "        return " + ", ".join(texts[o] for o in orders)]
    elif any(_singular_at_zero(e) for e in firsts):
        values = [_lit(value_at(e, sp.Integer(0), "+")) for e in firsts]
        lines += ["    if q == 0.0:", "        return " + ", ".join(values)]
    for i, piece in enumerate(pieces):
        printed = [_renamed(_print_piece(col[i], piece.lo, piece.hi), name)
                   for col, name in zip(columns, ("t", "u"), strict=False)]
        body = [s for setup, _ in printed for s in setup] + ["return " + ", ".join(text for _, text in printed)]
        if piece.hi == sp.oo and i == 0:  # one piece on [0, oo): no condition
            lines += [f"    {b}" for b in body]
            break
        test = f"q < {_lit(piece.hi)}:"
        head = "else:" if piece.hi == sp.oo else (f"if {test}" if i == 0 else f"elif {test}")
        lines += [f"    {head}"] + [f"        {b}" for b in body]
    if support != sp.oo:
        lines += ["    else:", "        return " + ", ".join("0.0" for _ in columns)]
    return "\n".join(lines)


_ARRAY = '''@njit(cache=True)
def {name}_array(qs):
    """{name}(q) over a float64 array."""
    out = np.empty(qs.shape[0])
    for i in range(qs.shape[0]):
        out[i] = {name}(qs[i])
    return out'''


def _plain(text: str) -> str:
    """``text`` safe inside a comment or a docstring: one line, no backslashes or double quotes."""
    return " ".join(str(text).split()).replace("\\", "/").replace('"', "'")


def generate_source(kernel: Kernel, dim: int = 1) -> str:
    """The Python source of the numeric module of ``kernel`` in ``dim`` dimensions (deterministic)."""
    from kernelsym.analysis.normalise import sigma as exact_sigma

    sig = exact_sigma(kernel, dim)
    name = _plain(kernel.name)
    header = [
        "# Generated by kernelsym.numeric.codegen from the exact kernel: do not edit.",
        f"# kernel: {_plain(kernel.id)} ({name}), dim = {dim}",
        f"# w(q) = {sp.sstr(kernel.w)}",
        f"# support R = {sp.sstr(kernel.support)}, sigma_{dim} = {sp.sstr(sig)}",
        "import math  # noqa: F401",
        "",
        "import numpy as np",
        "from numba import njit",
        "",
        f"KERNEL_ID = {kernel.id!r}",
        f"NAME = {kernel.name!r}",
        f"DIM = {dim}",
        f"SUPPORT = {'math.inf' if kernel.support == sp.oo else _lit(kernel.support)}",
        f"SIGMA = {_lit(sig)}",
        f"KNOTS = {tuple(float(sp.N(k, 40)) for k in kernel.knots)!r}",
    ]
    blocks = ["\n".join(header)]
    columns = [[sig * e for e in (kernel.derivative(n) if n else [p.expr for p in kernel.pieces])] for n in range(3)]
    near_zero = _near_zero(columns[0][0], kernel.pieces[0].hi)
    for order, function in enumerate(_NAMES):
        label = f"sigma_{dim} * w{chr(39) * order}(q) of {name}"
        blocks.append(_function(function, [columns[order]], kernel.pieces, label, kernel.support, near_zero))
    label = f"(w(q), w'(q)) of {name} in one call (for lattice sums)"
    blocks.append(_function("wdw", columns[:2], kernel.pieces, label, kernel.support, near_zero))
    blocks += [_ARRAY.format(name=function) for function in _NAMES]
    return "\n\n\n".join(blocks) + "\n"


@lru_cache(maxsize=1)
def _generator_digest() -> str:
    """A digest of everything the generated source depends on besides the kernel's data."""
    import kernelsym.analysis.exact
    import kernelsym.analysis.integrals
    import kernelsym.analysis.normalise
    import kernelsym.analysis.trig
    import kernelsym.kernel

    digest = hashlib.sha256(sp.__version__.encode())
    for module in (sys.modules[__name__], kernelsym.kernel, kernelsym.analysis.normalise,
                   kernelsym.analysis.integrals, kernelsym.analysis.trig, kernelsym.analysis.exact):
        digest.update(Path(module.__file__).read_bytes())
    return digest.hexdigest()


def _index_path(kernel: Kernel, dim: int) -> Path:
    """The index entry for the kernel's exact data (and this generator's source)."""
    key = "\n".join([_generator_digest(), kernel.id, kernel.name, sp.srepr(kernel.w), sp.srepr(kernel.support),
                     str(dim)])
    return cache_dir() / "index" / f"{hashlib.sha256(key.encode()).hexdigest()[:24]}.txt"


def _indexed(index: Path, kernel: Kernel, dim: int) -> tuple[Path, str] | None:
    """The module the index entry names, when it is intact and is this kernel's (else None: regenerate)."""
    try:
        entry = index.read_text(encoding="utf-8").strip()
    except (OSError, UnicodeDecodeError):
        return None
    if not is_module_file(entry, kernel.id, dim):
        return None
    path = cache_dir() / entry
    text = read_verified(path)
    if text is None or f"\nKERNEL_ID = {kernel.id!r}\n" not in text or f"\nDIM = {dim}\n" not in text:
        return None
    return path, text


def _module(kernel: Kernel, dim: int) -> tuple[Path, str]:
    """The cached module file and its verified text for (kernel, dim): found through the index, else generated.

    A module whose text does not match the digest in its name (truncated, garbage, edited) is
    regenerated, never imported (:func:`kernelsym.outfiles.read_verified`).
    """
    index = _index_path(kernel, dim)
    found = _indexed(index, kernel, dim)
    if found is not None:
        return found
    from kernelsym.parse.timelimit import OutOfTime, time_limit

    try:
        with time_limit(GENERATE_SECONDS):
            source = generate_source(kernel, dim)
    except OutOfTime:
        raise KernelError(f"kernel {kernel.id!r}: generating its numeric code (w, w', w'' printed piece by piece) took "
                          f"over {GENERATE_SECONDS:g} s: simplify w") from None
    path = cache_dir() / f"{_module_name(kernel.id, dim, digest(source))}.py"
    write_generated(path, source)
    index.parent.mkdir(exist_ok=True)
    write_atomic(index, path.name + "\n")
    return path, source


def generated(kernel: Kernel, dim: int = 1) -> bool:
    """True when the cache holds the kernel's generated module: :func:`numeric` will not run SymPy."""
    return _indexed(_index_path(kernel, dim), kernel, dim) is not None


def _module_path(kernel: Kernel, dim: int) -> Path:
    """The cached module file for (kernel, dim) (see :func:`_module`)."""
    return _module(kernel, dim)[0]


@cache
def numeric(kernel: Kernel, dim: int = 1) -> NumericKernel:
    """The compiled numeric kernel of ``kernel`` normalised in ``dim`` dimensions (cached).

    Raises :class:`~kernelsym.errors.KernelError` when w is not normalisable in ``dim`` D.
    Functions compile on first call (or load from numba's cache).
    """
    path, text = _module(kernel, dim)
    mod = _load(path, text)  # its numba cache files are checked on load (kernelsym.numeric.numbacache)
    return NumericKernel(kernel.id, kernel.name, dim, mod.w, mod.dw, mod.d2w, mod.wdw, mod.w_array, mod.dw_array,
                         mod.d2w_array, float(mod.SUPPORT), float(mod.SIGMA), tuple(mod.KNOTS), text, str(path))
