"""Resource limits of the expression parser, and the cheap measures checked against them before SymPy computes.

SymPy computes eagerly, so ``9**9**9**9`` or ``exp(10**9*log(10))`` could run for ever.  The
builder (:mod:`kernelsym.parse.astbuild`) bounds the nesting depth, decimal exponents, numeric exponents
(at most :data:`MAX_EXPONENT` in absolute value), the size in bits of every number a power or root
could produce, the magnitude of constants (estimated in complex floating point from the syntax tree,
:func:`approximate`), the number of Piecewise comparisons (SymPy turns merged conditions into normal
forms that grow exponentially) and of Abs/Min/Max calls (slow sign queries).  The text length and
the wall-clock limit are applied by :mod:`kernelsym.parse`.
"""

import ast
import cmath
import math
import operator

import sympy as sp

from kernelsym.errors import KernelError

MAX_DEPTH = 100
MAX_EXPONENT = 64
MAX_POWER_BITS = 10_000
MAX_ROOT_BITS = 1_000
MAX_DECIMAL_EXPONENT = 300
MAX_MAGNITUDE = 1e300  # SymPy's numerical sign tests on larger constants, e.g. cos(exp(1e264)), never end
MAX_COMPARISONS = 12  # SymPy merges Piecewise conditions into normal forms that grow exponentially
MAX_COSTLY_CALLS = 8  # SymPy decides the signs of the arguments of Abs, Min, Max with slow assumption queries

#: complex floating-point shadows of the operators, constants and functions, to estimate constants cheaply
_APPROXIMATE_OPERATORS = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}
_APPROXIMATE_NAMES = {"pi": math.pi, "E": math.e}
_APPROXIMATE_FUNCTIONS = {
    **{name: getattr(cmath, name) for name in ("exp", "log", "sqrt", "sin", "cos", "tan", "sinh", "cosh", "tanh")},
    **{name: getattr(cmath, name) for name in ("asin", "acos", "atan")},
    "ln": cmath.log,
    "cbrt": lambda z: z ** (1 / 3),
    "Abs": abs,
    "abs": abs,
    "Min": lambda *zs: min(zs, key=lambda z: z.real),
    "Max": lambda *zs: max(zs, key=lambda z: z.real),
}


def check_power(where: str, base: sp.Expr, exponent: sp.Expr) -> None:
    """Refuse a power whose exponent or result SymPy could not compute in reasonable time."""
    if not isinstance(exponent, sp.Rational):
        return
    if abs(exponent) > MAX_EXPONENT:
        raise KernelError(
            f"exponent {short(exponent)} at {where} is too large: numeric exponents are limited "
            f"to {MAX_EXPONENT} in absolute value"
        )
    size = bits(base)
    if size * abs(exponent) > MAX_POWER_BITS or (not exponent.is_integer and size > MAX_ROOT_BITS):
        raise KernelError(f"the power at {where} would make a number too large to compute")


def check_exp(where: str, arg: sp.Expr) -> None:
    """SymPy turns ``exp(c*log(x))`` into ``x**c``: bound that power too."""
    for term in sp.Add.make_args(arg):
        factors = sp.Mul.make_args(term)
        logs = [f for f in factors if isinstance(f, sp.log)]
        if len(logs) == 1:
            check_power(where, logs[0].args[0], sp.Mul(*[f for f in factors if f is not logs[0]]))


def too_large(expr: sp.Basic) -> bool:
    """True if the built ``expr`` holds too many bits of numbers or a numeric exponent over the limit."""
    return bits(expr) > MAX_POWER_BITS or any(abs(p.exp) > MAX_EXPONENT for p in rational_powers(expr))


def approximate(node: ast.AST, known: dict) -> complex | None:
    """Value of a constant node in complex floating point, from the values ``known`` for its children.

    None if the node depends on q, is a Piecewise, or has no finite value (e.g. 1/0: SymPy's zoo is
    refused later); infinity if the value overflows.
    """
    try:
        if isinstance(node, ast.Constant):
            return complex(node.value)
        if isinstance(node, ast.Name):
            value = _APPROXIMATE_NAMES.get(node.id)
            return None if value is None else complex(value)
        if isinstance(node, ast.UnaryOp):
            value = known.get(node.operand)
            return None if value is None else (-value if isinstance(node.op, ast.USub) else value)
        if isinstance(node, ast.BinOp):
            left, right = known.get(node.left), known.get(node.right)
            function = _APPROXIMATE_OPERATORS[type(node.op)]
            return None if left is None or right is None else complex(function(left, right))
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in _APPROXIMATE_FUNCTIONS:
            args = [known.get(arg) for arg in node.args]
            return None if None in args else complex(_APPROXIMATE_FUNCTIONS[node.func.id](*args))
    except OverflowError:
        return complex(math.inf)
    except (ZeroDivisionError, ValueError):
        return None
    return None


def bits(expr: sp.Basic) -> int:
    """Bound the size in bits of the numbers in ``expr`` (numerators plus denominators)."""
    return sum(int(r.p).bit_length() + int(r.q).bit_length() for r in expr.atoms(sp.Rational)) + 1


def rational_powers(expr: sp.Basic) -> list[sp.Pow]:
    """The powers in ``expr`` whose exponents are rational numbers."""
    return [p for p in expr.atoms(sp.Pow) if p.exp.is_Rational]


def root_bits(expr: sp.Basic) -> int:
    """Bits of the rational numbers under fractional powers in ``expr``, e.g. 2 in ``sqrt(2)``."""
    return sum(bits(p.base) for p in rational_powers(expr) if p.base.is_Rational and not p.exp.is_integer)


def short(value: object, limit: int = 40) -> str:
    """Shorten a number or token for an error message."""
    text = str(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
