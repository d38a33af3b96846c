"""Exact integrals of trigonometric polynomials over powers of q: sin^n(a q)/q^m and their kin, in Si and Ci.

A sum of terms c q^p prod_i f_i(a_i q + b_i)^(e_i) (p any integer, f_i = sin or cos, a_i q + b_i linear, e_i >= 1)
is first reduced to sines and cosines of multiples of q by product-to-sum (each factor written in exponentials
e^(+-i(a q + b)), multiplied out, the pairs e^(+-i w q) joined again),

.. math:: \\sum_k c_k q^{p_k} \\{\\sin, \\cos\\}(\\omega_k q), \\qquad \\omega_k \\ge 0,

e.g. sin^3 x = (3 sin x - sin 3x) / 4, and each term is integrated by parts down to elementary terms or to

.. math:: \\int \\frac{\\sin \\omega q}{q} dq = \\mathrm{Si}(\\omega q), \\qquad
          \\int \\frac{\\cos \\omega q}{q} dq = \\mathrm{Ci}(\\omega q)

(Abramowitz & Stegun 5.2.1, 5.2.2; the reduction ∫ sin(w q) q^-m = -sin(w q) q^(1-m)/(m-1) + w/(m-1) ∫ cos(w q)
q^(1-m), and its cosine twin). The primitive is kept as a list of atoms, so that its value at q = 0+, where
single terms diverge but their sum need not (sin^3(q)/q^3 is finite there), is taken from each atom's Laurent
expansion: Ci(w q) = gamma + log w + log q + O(q^2), Si(w q) = O(q), q^k sin(w q) and q^k cos(w q) by their
series. The negative powers and the log q must cancel; when they do not, the integral diverges and None is
returned (the caller decides). At q = oo only decaying atoms are evaluated (Si(oo) = pi/2, Ci(oo) = 0).

This is what lets the sinc kernels of Cabezon, Garcia-Senz & Relano (2008, J. Comput. Phys. 227, 8523) and any
user kernel of the same shape be normalised in closed form in milliseconds, where ``sympy.integrate`` takes
11-33 s per integral.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from kernelsym.analysis.exact import constant_factor
from kernelsym.symbols import q

#: largest total trigonometric degree expanded (2^degree exponential terms before they are gathered)
MAX_DEGREE = 24

_TRIG = (sp.sin, sp.cos)


@dataclass(frozen=True)
class Atom:
    """One term of a primitive: ``kind`` in {"pow", "sin", "cos", "Si", "Ci", "log"} (see :meth:`expr`)."""

    kind: str
    omega: sp.Expr = sp.Integer(0)
    power: int = 0

    def expr(self) -> sp.Expr:
        """q^power, q^power sin(omega q), q^power cos(omega q), Si(omega q), Ci(omega q) or log(q)."""
        x = self.omega * q
        return {"pow": lambda: q**self.power, "sin": lambda: q**self.power * sp.sin(x),
                "cos": lambda: q**self.power * sp.cos(x), "Si": lambda: sp.Si(x), "Ci": lambda: sp.Ci(x),
                "log": lambda: sp.log(q)}[self.kind]()


Primitive = dict  # Atom -> exact coefficient


def _linear(argument: sp.Expr) -> tuple[sp.Expr, sp.Expr] | None:
    """(a, b) when argument = a q + b with constants a != 0, b; else None."""
    if not argument.is_polynomial(q) or sp.degree(argument, q) != 1:
        return None
    poly = sp.Poly(argument, q)
    a, b = poly.coeff_monomial(q), poly.coeff_monomial(1)
    return (a, b) if a.is_number and b.is_number else None


def _spectrum(factor: sp.Expr) -> dict | None:
    """sin or cos of a q + b as {frequency: coefficient} of e^(i frequency q); None for any other factor."""
    if not isinstance(factor, _TRIG):
        return None
    ab = _linear(factor.args[0])
    if ab is None:
        return None
    a, b = ab
    plus, minus = sp.exp(sp.I * b), sp.exp(-sp.I * b)
    if isinstance(factor, sp.sin):
        return {a: plus / (2 * sp.I), -a: -minus / (2 * sp.I)}
    return {a: plus / 2, -a: minus / 2}


def _times(x: dict, y: dict) -> dict:
    out: dict = {}
    for fx, cx in x.items():
        for fy, cy in y.items():
            f = fx + fy
            out[f] = out.get(f, sp.Integer(0)) + cx * cy
    return out


def _signed(frequency: sp.Expr) -> int:
    """+1, 0 or -1: the sign of a real constant frequency."""
    if frequency == 0:
        return 0
    return 1 if sp.N(frequency, 30) > 0 else -1


def _term(term: sp.Expr) -> list[tuple[sp.Expr, int, str, sp.Expr]] | None:
    """c q^p prod trig^e as [(coefficient, p, "sin"|"cos", omega >= 0)], or None when it is not of that shape."""
    c, g = constant_factor(term)
    p, spectrum, degree = 0, {sp.Integer(0): sp.Integer(1)}, 0
    for factor in sp.Mul.make_args(g):
        base, exponent = factor.as_base_exp()
        if not exponent.is_Integer:
            return None
        if base == q:
            p += int(exponent)
            continue
        single = _spectrum(base)
        if single is None or exponent < 1:
            return None
        degree += int(exponent)
        if degree > MAX_DEGREE:
            return None
        for _ in range(int(exponent)):
            spectrum = _times(spectrum, single)
    out = []
    for frequency in sorted({f for f in spectrum if _signed(f) >= 0}, key=lambda f: sp.N(f, 30)):
        plus = sp.expand(spectrum.get(frequency, 0))
        minus = sp.expand(spectrum.get(-frequency, 0)) if frequency != 0 else sp.Integer(0)
        for kind, coefficient in (("cos", plus + minus), ("sin", sp.I * (plus - minus))):
            coefficient = sp.expand(sp.expand_complex(coefficient))
            if coefficient != 0 and not (kind == "sin" and frequency == 0):
                out.append((c * coefficient, p, kind, frequency))
    return out


def _add(primitive: Primitive, atom: Atom, coefficient: sp.Expr) -> None:
    primitive[atom] = primitive.get(atom, sp.Integer(0)) + coefficient


def _integrate_term(primitive: Primitive, c: sp.Expr, p: int, kind: str, omega: sp.Expr) -> None:
    """Add c ∫ q^p kind(omega q) dq to ``primitive`` (by parts, down to Si, Ci or an elementary term)."""
    while c != 0:
        if omega == 0:  # cos(0 q) = 1
            _add(primitive, Atom("log") if p == -1 else Atom("pow", power=p + 1), c if p == -1 else c / (p + 1))
            return
        if p == -1:
            _add(primitive, Atom("Si" if kind == "sin" else "Ci", omega), c)
            return
        other = "cos" if kind == "sin" else "sin"
        if p >= 0:  # ∫ q^p sin = -q^p cos / w + p/w ∫ q^(p-1) cos;  ∫ q^p cos = q^p sin / w - p/w ∫ q^(p-1) sin
            sign = -1 if kind == "sin" else 1
            _add(primitive, Atom(other, omega, p), sign * c / omega)
            c, p, kind = -sign * c * p / omega, p - 1, other
        else:  # m = -p >= 2: ∫ f q^-m = -f q^(1-m)/(m-1) +- w/(m-1) ∫ f' q^(1-m)
            m = -p
            _add(primitive, Atom(kind, omega, 1 - m), -c / (m - 1))
            c, p, kind = (c if kind == "sin" else -c) * omega / (m - 1), 1 - m, other


@cache
def primitive(f: sp.Expr) -> Primitive | None:
    """An antiderivative of ``f`` as atoms (see the module docstring), or None when f is not of that shape."""
    terms = [_term(t) for t in sp.Add.make_args(sp.expand(f))]
    if any(t is None for t in terms):
        return None
    out: Primitive = {}
    for parts in terms:
        for c, p, kind, omega in parts:
            _integrate_term(out, c, p, kind, omega)
    return {a: c for a, c in out.items() if c != 0}


def expression(prim: Primitive) -> sp.Expr:
    """The primitive as one SymPy expression in q."""
    ordered = sorted(prim.items(), key=lambda item: sp.default_sort_key(item[0].expr()))
    return sp.Add(*[c * a.expr() for a, c in ordered])


def _laurent_at_zero(atom: Atom) -> dict:
    """{power k <= 0 or "log": coefficient} of the atom's expansion at q = 0+ (terms vanishing there dropped)."""
    if atom.kind == "pow":
        return {atom.power: sp.Integer(1)} if atom.power <= 0 else {}
    if atom.kind == "log":
        return {"log": sp.Integer(1)}
    if atom.kind == "Si":
        return {}
    if atom.kind == "Ci":
        return {0: sp.EulerGamma + sp.log(atom.omega), "log": sp.Integer(1)}
    out = {}
    start = 1 if atom.kind == "sin" else 0  # sin: odd powers of omega q, cos: even
    for j in range(start, -atom.power + 1, 2):
        k = atom.power + j
        sign = (-1) ** ((j - start) // 2)
        out[k] = sign * atom.omega**j / sp.factorial(j)
    return out


def _vanishes(value: sp.Expr) -> bool:
    from kernelsym.analysis.exact import is_zero

    return sp.expand(value) == 0 or is_zero(value)


def value_at(prim: Primitive, point: sp.Expr) -> sp.Expr | None:
    """The primitive at q = ``point`` (0 as the limit 0+, oo as the limit); None where it has no finite limit."""
    if point == 0:
        gathered: dict = {}
        for atom, c in prim.items():
            for k, coefficient in _laurent_at_zero(atom).items():
                gathered[k] = gathered.get(k, sp.Integer(0)) + c * coefficient
        if any(not _vanishes(v) for k, v in gathered.items() if k != 0):
            return None  # a negative power or log q survives: the integral diverges at 0
        return gathered.get(0, sp.Integer(0))
    if point == sp.oo:
        total = sp.Integer(0)
        for atom, c in prim.items():
            if atom.kind == "Si":
                total += c * sp.pi / 2
            elif atom.kind in ("sin", "cos", "pow") and atom.power < 0:
                continue
            elif atom.kind != "Ci":
                return None  # grows or oscillates without decay
        return total
    return expression(prim).subs(q, point)


def definite(f: sp.Expr, lo: sp.Expr, hi: sp.Expr) -> sp.Expr | None:
    """∫_lo^hi f dq exactly, for f of the shape in the module docstring with 0 <= lo < hi <= oo; else None."""
    prim = primitive(f)
    if prim is None:
        return None
    top, bottom = value_at(prim, hi), value_at(prim, lo)
    return None if top is None or bottom is None else top - bottom


def applies(f: sp.Expr) -> bool:
    """True when f holds a power or product of sines and cosines, or one over a power of q (what this module is
    for); plain polynomial times sin/cos terms are left to :mod:`kernelsym.analysis.integrals`' by-parts route."""
    for term in sp.Add.make_args(sp.expand(f)):
        _, g = constant_factor(term)
        trig, negative = 0, False
        for factor in sp.Mul.make_args(g):
            base, exponent = factor.as_base_exp()
            if isinstance(base, _TRIG):
                trig += int(exponent) if exponent.is_Integer else 99
            elif base == q and exponent.is_Integer and exponent < 0:
                negative = True
        if trig > 1 or (trig and negative):
            return True
    return False
