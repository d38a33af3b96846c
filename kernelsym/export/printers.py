"""SymPy's Fortran, C and Python code printers, with the conventions of the exports.

Every constant is printed as a 17-significant-digit floating literal (an exact round trip of the double,
never an integer division such as ``1/30``); integer powers stay integer: ``(2.0 - q)**3`` in Fortran and
Python, ``pow(2.0 - q, 3)`` in C, and small powers of a symbol as products (``q*q*q``; in Fortran, as
Phantom writes them, powers of ``q2``: ``q2*q2*q`` for q^5). The Fortran printer assumes Phantom's
``-fdefault-real-8`` (plain literals are double precision then).
"""

from __future__ import annotations

import math
import re

import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.codeprinter import PrintMethodNotImplementedError
from sympy.printing.fortran import FCodePrinter
from sympy.printing.precedence import PRECEDENCE
from sympy.printing.pycode import PythonCodePrinter

from kernelsym.errors import KernelError
from kernelsym.export.forms import fold
from kernelsym.symbols import q

#: the Fortran module's second argument, q^2
q2 = sp.Symbol("q2", positive=True)
_PRODUCT_UP_TO = 4  # x**n with x a symbol is printed as a product up to this n


def literal(value) -> str:
    """A float literal with 17 significant digits (``repr`` of the double), '.0' kept."""
    x = float(sp.N(value, 40))
    if not math.isfinite(x):
        raise KernelError(f"the constant {value} is not finite: it cannot be exported")
    return repr(x)


class _Literals:
    """Numbers as float literals; integer powers kept, small powers of a symbol as products."""

    power = "**"

    def _print_Float(self, expr):
        return literal(expr)

    def _print_Integer(self, expr):
        return literal(expr)

    def _print_Rational(self, expr):
        return literal(expr)

    def _print_NegativeOne(self, expr):
        return "-1.0"

    def _print_One(self, expr):
        return "1.0"

    def _print_Zero(self, expr):
        return "0.0"

    def _print_Half(self, expr):
        return "0.5"

    def _integer_power(self, base: str, n: int) -> str:
        return f"{base}{self.power}{n}"

    def _print_Pow(self, expr, rational=False):
        if expr.exp.is_Integer:
            n = int(expr.exp)
            if n < 0:
                denominator = expr.base if n == -1 else sp.Pow(expr.base, -n, evaluate=False)
                return f"1.0/{self.parenthesize(denominator, PRECEDENCE['Mul'])}"
            return self._integer_power(self.parenthesize(expr.base, PRECEDENCE["Pow"]), n)
        return super()._print_Pow(expr, rational=rational)


class FortranPrinter(_Literals, FCodePrinter):
    def __init__(self):
        super().__init__({"source_format": "free", "standard": 2008})


class CPrinter(_Literals, C99CodePrinter):
    def _integer_power(self, base: str, n: int) -> str:
        return f"pow({base[1:-1] if base.startswith('(') and base.endswith(')') else base}, {n})"


class PythonPrinter(_Literals, PythonCodePrinter):
    pass


_PRINTERS = {"fortran": FortranPrinter, "c": CPrinter, "python": PythonPrinter}


def _with_q2(expr: sp.Expr) -> sp.Expr:
    """q^n written with q2 = q^2: q^(2k) -> q2^k, q^(2k+1) -> q2^k q (Phantom's style)."""
    def swap(p):
        n = int(p.exp)
        k, odd = divmod(abs(n), 2)
        parts = ([sp.Pow(q2, k, evaluate=False) if k > 1 else q2] if k else []) + ([q] if odd else [])
        body = parts[0] if len(parts) == 1 else sp.Mul(*parts, evaluate=False)
        return body if n > 0 else sp.Pow(body, -1, evaluate=False)

    if expr.is_Pow and expr.base == q and expr.exp.is_Integer and abs(expr.exp) >= 2:
        return swap(expr)
    if not expr.args:
        return expr
    return expr.func(*[_with_q2(a) for a in expr.args], evaluate=False)


def _products(expr: sp.Expr) -> sp.Expr:
    """x**n with x a symbol and 2 <= |n| <= 4 as the unevaluated product x*x*... (1/(x*x) for n < 0)."""
    if expr.is_Pow and expr.base.is_Symbol and expr.exp.is_Integer and 2 <= abs(expr.exp) <= _PRODUCT_UP_TO:
        product = sp.Mul(*[expr.base] * abs(int(expr.exp)), evaluate=False)
        return product if expr.exp > 0 else sp.Pow(product, -1, evaluate=False)
    if not expr.args:
        return expr
    return expr.func(*[_products(a) for a in expr.args], evaluate=False)


def _unprintable(expr: sp.Expr, language: str) -> list[str]:
    """The names of the functions in ``expr`` that ``language``'s printer cannot print."""
    out = set()
    for f in expr.atoms(sp.Function):
        try:
            _PRINTERS[language]()._print(f.func(sp.Symbol("x")))
        except PrintMethodNotImplementedError:
            out.add(type(f).__name__)
    return sorted(out) or ["a function"]


def code(expr: sp.Expr, language: str) -> str:
    """``expr`` (in q) as one expression in ``language`` ("fortran", "c" or "python"); constants folded first."""
    expr = fold(sp.sympify(expr))
    if language == "fortran":
        expr = _with_q2(expr)
    expr = _products(expr)
    try:
        text = _PRINTERS[language]()._print(expr)
    except PrintMethodNotImplementedError:
        raise KernelError(f"no {language} code for this kernel: it needs {', '.join(_unprintable(expr, language))}, "
                          "which the language's maths lacks (an exact softening in Si/Ci, for instance): "
                          "export a polynomial kernel here; --format pysph (no softening) takes this one") from None
    return re.sub(r"\(\(([A-Za-z0-9_.*]+)\)\)", r"(\1)", text)


def wrap_fortran(line: str, width: int = 132, indent: str = "    ") -> list[str]:
    """A free-form statement split into lines of at most ``width`` columns with '&' continuation.

    Breaks at a space before '+' or '-' (SymPy prints binary operators with spaces), else after a '*'.
    """
    lines = []
    while len(line) > width:
        cut = max(line.rfind(" + ", 0, width - 2), line.rfind(" - ", 0, width - 2))
        if cut <= len(indent):
            cut = line.rfind("*", 0, width - 2) + 1
        if cut <= len(indent):
            raise KernelError("a Fortran token is longer than 132 columns: the expression cannot be wrapped")
        lines.append(line[:cut].rstrip() + " &")
        line = indent + "   & " + line[cut:].lstrip()
    return [*lines, line]
