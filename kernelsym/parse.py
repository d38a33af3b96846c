"""Safe parsing of kernel expressions and support radii typed by users or read from files.

Security design
---------------
``sympy.sympify`` and ``sympy.parsing.sympy_parser.parse_expr`` run ``eval`` on the text they
are given, so a kernel file containing ``__import__('os').system(...)`` would run that command.
This module never evaluates user text.  It only lets Python's parser build a syntax tree
(``ast.parse(text, mode="eval")``, which executes nothing) and then walks that tree with an
explicit whitelist, building SymPy objects directly: the symbol ``q``, the constants ``pi`` and
``E``, int and decimal literals (made exact: ``0.5`` becomes ``1/2``), ``+ - * / **``, calls of a
fixed set of functions, and ``Piecewise((expr, condition), ...)`` with comparisons in the
conditions.  Every other node (attributes, subscripts, lambdas, comprehensions, strings, keyword
arguments, ...) is refused with a one-line :class:`~kernelsym.errors.KernelError` naming the token
and its column.

SymPy computes eagerly, so ``9**9**9**9`` or ``exp(10**9*log(10))`` could run for ever.  The
text length, the nesting depth, decimal exponents, numeric exponents (at most 64 in absolute
value), the size of every number a power or root could produce, the magnitude of constants, the
number of Piecewise comparisons (SymPy turns merged conditions into normal forms that grow
exponentially) and of Abs/Min/Max calls (slow sign queries) are all bounded before SymPy is
called.  Some SymPy assumption queries stay slow even on short input (the sign of
``1/(q**64 - q - 1)`` factors the polynomial), so building also has a wall-clock limit of a few
seconds, enforced with SIGALRM when parsing runs in the main thread of a POSIX process.
"""

import ast
import cmath
import contextlib
import math
import operator
import re
import signal
import threading
import warnings

import sympy as sp

from kernelsym.errors import KernelError
from kernelsym.symbols import q

__all__ = ["parse_expression", "parse_support"]

_MAX_LENGTH = 2000
_MAX_DEPTH = 100
_MAX_EXPONENT = 64
_MAX_POWER_BITS = 10_000
_MAX_ROOT_BITS = 1_000
_MAX_DECIMAL_EXPONENT = 300
_MAX_MAGNITUDE = 1e300  # SymPy's numerical sign tests on larger constants, e.g. cos(exp(1e264)), never end
_MAX_SECONDS = 5.0  # wall-clock limit on building, for SymPy's slow assumption queries (main thread only)
_MAX_COMPARISONS = 12  # SymPy merges Piecewise conditions into normal forms that grow exponentially

_NAMES = {"q": q, "pi": sp.pi, "E": sp.E}
#: name -> (SymPy function, least and most number of arguments)
_FUNCTIONS = {
    **{name: (getattr(sp, name), 1, 1) for name in ("exp", "log", "sqrt", "cbrt", "sin", "cos", "tan")},
    **{name: (getattr(sp, name), 1, 1) for name in ("sinh", "cosh", "tanh", "asin", "acos", "atan", "Abs")},
    "ln": (sp.log, 1, 1),
    "abs": (sp.Abs, 1, 1),
    "Min": (sp.Min, 1, 4),
    "Max": (sp.Max, 1, 4),
}
#: SymPy decides signs of the arguments of these with slow assumption queries: allow only a few calls
_COSTLY = {sp.Abs, sp.Min, sp.Max}
_MAX_COSTLY_CALLS = 8
_ALLOWED = (
    "only the symbol q, the constants pi and E, numbers, + - * / ** and the functions "
    + ", ".join(sorted(_FUNCTIONS, key=str.lower))
    + " and Piecewise((expr, condition), ...) are allowed"
)
_ARITHMETIC = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv}
_BAD_OPERATORS = {ast.FloorDiv: "//", ast.Mod: "%", ast.MatMult: "@", ast.LShift: "<<", ast.RShift: ">>"}
_COMPARISONS = {ast.Lt: sp.Lt, ast.LtE: sp.Le, ast.Gt: sp.Gt, ast.GtE: sp.Ge}
#: complex floating-point shadows of the constants and functions, to estimate constants cheaply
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
_DECIMAL = re.compile(r"(\d*)(?:\.(\d*))?(?:[eE]([+-]?\d+))?")
_NOT_FINITE = (sp.zoo, sp.nan, sp.oo, -sp.oo, sp.I)


def parse_expression(text: str) -> sp.Expr:
    """Parse a kernel expression in ``q`` without evaluating any code.

    Parameters
    ----------
    text : str
        Python-syntax expression such as ``"2/3 - q**2 + 0.5*q**3"`` or
        ``"Piecewise((1 - q, 0 <= q < 1), (0, True))"``.

    Returns
    -------
    sympy.Expr
        The exact expression; decimal literals become rationals.

    Raises
    ------
    KernelError
        If the text is not valid, uses anything outside the whitelist, is too long or too
        deeply nested, or would produce numbers too large to compute.
    """
    if not isinstance(text, str):
        raise KernelError(f"an expression must be text, got {type(text).__name__}")
    source = text.strip()
    if not source:
        raise KernelError("the expression is empty: write a formula in q, e.g. 1 - q**2")
    if len(source) > _MAX_LENGTH:
        raise KernelError(f"the expression has {len(source)} characters: at most {_MAX_LENGTH} are allowed")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            tree = ast.parse(source, mode="eval")
    except SyntaxError as exc:
        where = f" at column {exc.offset}" if exc.offset else ""
        raise KernelError(f"cannot parse expression: {exc.msg}{where}".replace("\n", " ")) from None
    except ValueError:
        raise KernelError("the expression contains a null byte: remove it") from None
    except (RecursionError, MemoryError):
        raise KernelError(f"the expression is nested too deeply: at most {_MAX_DEPTH} levels") from None
    try:
        with _time_limit(_MAX_SECONDS):
            expr = _Builder(source).build(tree.body)
            powers = _rational_powers(expr)
            too_large = _bits(expr) > _MAX_POWER_BITS or any(abs(p.exp) > _MAX_EXPONENT for p in powers)
    except _Timeout:
        raise KernelError(f"'{_short(source)}' took over {_MAX_SECONDS:g} s to build: write it more simply") from None
    if not isinstance(expr, sp.Expr) or not expr.free_symbols <= {q}:
        raise KernelError(f"'{_short(source)}' is not an expression in q: {_ALLOWED}")
    if too_large:
        raise KernelError(f"'{_short(source)}' makes numbers or powers too large: write it in a simpler form")
    if expr.has(*_NOT_FINITE):
        raise KernelError(
            f"'{_short(source)}' is not finite and real (it is {_short(expr)}): look for a division by zero, "
            "log(0), the root of a negative number or a Piecewise with no true condition"
        )
    return expr


def parse_support(text: str) -> sp.Expr:
    """Parse a support radius: a positive constant, or infinity.

    Parameters
    ----------
    text : str
        ``"2"``, ``"2.5"`` (exactly 5/2), a constant expression such as ``"sqrt(2)"``, or
        ``"inf"``, ``"infinity"`` or ``"oo"`` (any case) for an unbounded kernel.  An int or a
        float is accepted too.

    Returns
    -------
    sympy.Expr
        A positive exact constant, or ``sympy.oo``.

    Raises
    ------
    KernelError
        If the value is not a positive constant or infinity.
    """
    if isinstance(text, int | float) and not isinstance(text, bool):
        text = repr(text)
    if not isinstance(text, str):
        raise KernelError(f"a support must be a number or inf, got {type(text).__name__}")
    hint = "the support must be a positive number such as 2 or 2.5, or inf"
    if text.strip().lower().lstrip("+") in ("inf", "infinity", "oo"):
        return sp.oo
    try:
        value = parse_expression(text)
    except KernelError as exc:
        raise KernelError(f"{hint}, got '{text.strip()}': {exc}") from None
    if value.free_symbols:
        raise KernelError(f"{hint}, got '{text.strip()}', which depends on q")
    if value.is_extended_positive is not True:
        raise KernelError(f"{hint}, got '{text.strip()}' = {value}, which is not positive")
    return value


class _Builder:
    """Turn a whitelisted ``ast`` tree into SymPy objects; see the module docstring."""

    def __init__(self, source: str):
        self.source = source
        self.lines = source.splitlines() or [""]
        self.depth = 0
        self.comparisons = 0
        self.costly_calls = 0
        self.in_condition = False
        self.approximations: dict[ast.AST, complex | None] = {}

    def where(self, node: ast.AST, offset: int | None = None) -> str:
        """Return ``'column C'`` (1-based characters, with the line if there are several)."""
        line = self.lines[node.lineno - 1] if node.lineno <= len(self.lines) else ""
        col = node.col_offset if offset is None else offset
        column = len(line.encode()[:col].decode(errors="ignore")) + 1
        return f"line {node.lineno}, column {column}" if len(self.lines) > 1 else f"column {column}"

    def at_operator(self, node: ast.BinOp, symbol: str) -> str:
        """Locate the operator ``symbol`` of ``node`` between its operands (for messages)."""
        left, right = node.left, node.right
        if left.end_lineno == right.lineno and left.end_col_offset is not None:
            gap = self.lines[right.lineno - 1].encode()[left.end_col_offset : right.col_offset]
            found = gap.find(symbol.encode())
            if found >= 0:
                return self.where(right, left.end_col_offset + found)
        return self.where(node)

    def token(self, node: ast.AST) -> str:
        return _short(ast.get_source_segment(self.source, node) or type(node).__name__)

    def refuse(self, node: ast.AST, what: str, why: str = _ALLOWED) -> KernelError:
        return KernelError(f"{what} at {self.where(node)} is not allowed: {why}")

    def build(self, node: ast.AST, condition: bool = False):
        """Build ``node``; comparisons and ``&``/``|``/and/or only if ``condition``."""
        self.depth += 1
        if self.depth > _MAX_DEPTH:
            raise KernelError(f"the expression is nested too deeply at {self.where(node)}: at most {_MAX_DEPTH} levels")
        try:
            if condition:
                return self.condition(node)
            method = getattr(self, "on_" + type(node).__name__, None)
            if method is None:
                raise self.refuse(node, f"{_describe(node)} '{self.token(node)}'")
            result = method(node)
            self.check_magnitude(node)
            return result
        except KernelError:
            raise
        except RecursionError:
            raise KernelError(f"the expression is nested too deeply: at most {_MAX_DEPTH} levels") from None
        except Exception as exc:  # SymPy refusing the input (TypeError, ValueError, NotImplementedError, ...)
            message = _short(f"{type(exc).__name__}: {exc}".replace("\n", " "), 120)
            raise KernelError(f"cannot build '{self.token(node)}' at {self.where(node)}: {message}") from None
        finally:
            self.depth -= 1

    def check_magnitude(self, node: ast.AST) -> None:
        """Estimate a constant ``node`` in floating point (from its children) and refuse huge ones."""
        value = _approximate(node, self.approximations)
        self.approximations[node] = value
        if value is not None and not (cmath.isfinite(value) and abs(value) <= _MAX_MAGNITUDE):
            raise KernelError(
                f"the constant '{self.token(node)}' at {self.where(node)} is too large: constants must stay "
                f"below {_MAX_MAGNITUDE:g} in absolute value"
            )

    def on_Name(self, node: ast.Name):
        if node.id in _NAMES:
            return _NAMES[node.id]
        if node.id in _FUNCTIONS or node.id == "Piecewise":
            raise self.refuse(node, f"function name '{node.id}' without a call", f"call it, e.g. {node.id}(q)")
        raise KernelError(f"unknown name '{node.id}' at {self.where(node)}: {_ALLOWED}")

    def on_Constant(self, node: ast.Constant):
        value = node.value
        if isinstance(value, bool):
            raise self.refuse(node, f"'{value!r}'", "True is only allowed as a Piecewise condition")
        if isinstance(value, int):
            return sp.Integer(value)
        if isinstance(value, float):
            return self.decimal(node)
        if value is None or value is Ellipsis:
            raise self.refuse(node, f"constant '{self.token(node)}'")
        kind = {str: "string", bytes: "bytes", complex: "complex number"}.get(type(value), "constant")
        raise self.refuse(node, f"{kind} {self.token(node)}", "write real numbers and the symbol q only")

    def decimal(self, node: ast.Constant) -> sp.Rational:
        """Turn the literal's source text exactly into a Rational (``1.25`` -> ``5/4``)."""
        text = (ast.get_source_segment(self.source, node) or repr(node.value)).replace("_", "")
        match = _DECIMAL.fullmatch(text)
        if match is None:
            raise self.refuse(node, f"number '{text}'", "write decimals like 1.25 or 1e-3")
        whole, fraction, exponent = match.group(1), match.group(2) or "", int(match.group(3) or 0)
        if abs(exponent) > _MAX_DECIMAL_EXPONENT:
            raise self.refuse(node, f"number '{text}'", f"decimal exponents are limited to {_MAX_DECIMAL_EXPONENT}")
        shift = exponent - len(fraction)
        mantissa = int(whole + fraction or "0")
        return sp.Rational(mantissa * 10 ** max(shift, 0), 10 ** max(-shift, 0))

    def on_UnaryOp(self, node: ast.UnaryOp):
        if isinstance(node.op, ast.USub):
            return -self.build(node.operand)
        if isinstance(node.op, ast.UAdd):
            return self.build(node.operand)
        symbol = "not" if isinstance(node.op, ast.Not) else "~"
        raise self.refuse(node, f"operator '{symbol}'", "use - or + in front of a number, or a Piecewise")

    def on_BinOp(self, node: ast.BinOp):
        op = type(node.op)
        if op is ast.BitXor:
            raise KernelError(f"'^' at {self.at_operator(node, '^')} is not power: write '**'")
        if op in (ast.BitAnd, ast.BitOr):
            symbol = "&" if op is ast.BitAnd else "|"
            raise KernelError(f"'{symbol}' at {self.at_operator(node, symbol)} only joins conditions inside Piecewise")
        if op in _BAD_OPERATORS:
            symbol = _BAD_OPERATORS[op]
            raise KernelError(f"operator '{symbol}' at {self.at_operator(node, symbol)} is not allowed: use + - * / **")
        left, right = self.build(node.left), self.build(node.right)
        if op in (ast.Mult, ast.Div) and _root_bits(left) + _root_bits(right) > _MAX_ROOT_BITS:
            # SymPy merges sqrt(a)*sqrt(b) into sqrt(a*b) and factors a*b: keep a*b small
            where = self.at_operator(node, "*" if op is ast.Mult else "/")
            raise KernelError(f"the product at {where} combines roots of numbers too large to compute")
        if op is ast.Pow:
            self.check_power(self.at_operator(node, "**"), left, right)
            if left is sp.E:
                self.check_exp(self.at_operator(node, "**"), right)
            return left**right
        return _ARITHMETIC[op](left, right)

    def check_power(self, where: str, base: sp.Expr, exponent: sp.Expr) -> None:
        """Refuse a power whose exponent or result SymPy could not compute in reasonable time."""
        if not isinstance(exponent, sp.Rational):
            return
        if abs(exponent) > _MAX_EXPONENT:
            raise KernelError(
                f"exponent {_short(exponent)} at {where} is too large: numeric exponents are limited "
                f"to {_MAX_EXPONENT} in absolute value"
            )
        bits = _bits(base)
        if bits * abs(exponent) > _MAX_POWER_BITS or (not exponent.is_integer and bits > _MAX_ROOT_BITS):
            raise KernelError(f"the power at {where} would make a number too large to compute")

    def on_Call(self, node: ast.Call):
        if not isinstance(node.func, ast.Name):
            self.build(node.func)  # refuses attributes, subscripts, lambdas, ... with their own message
            raise self.refuse(node, f"calling '{self.token(node.func)}'", "only named functions can be called")
        name = node.func.id
        if node.keywords:
            keyword = node.keywords[0]
            label = f"keyword argument '{keyword.arg}='" if keyword.arg else "'**' unpacking"
            raise self.refuse(keyword, label, f"call {name} with positional arguments only")
        starred = [arg for arg in node.args if isinstance(arg, ast.Starred)]
        if starred:
            raise self.refuse(starred[0], "'*' unpacking", f"call {name} with plain arguments only")
        if name == "Piecewise":
            if self.in_condition:  # SymPy would rewrite the condition with its slow set machinery
                raise self.refuse(node, "Piecewise inside a condition", "compare q with plain expressions")
            return self.piecewise(node)
        if name not in _FUNCTIONS:
            if name in _NAMES:
                raise self.refuse(node, f"calling '{name}'", f"'{name}' is not a function")
            raise KernelError(f"unknown function '{name}' at {self.where(node)}: {_ALLOWED}")
        function, least, most = _FUNCTIONS[name]
        if not least <= len(node.args) <= most:
            count = f"{least}" if least == most else f"{least} to {most}"
            raise KernelError(f"{name} at {self.where(node)} takes {count} argument(s), got {len(node.args)}")
        if function in _COSTLY:
            self.costly_calls += 1
            if self.costly_calls > _MAX_COSTLY_CALLS:
                where, most_calls = self.where(node), _MAX_COSTLY_CALLS
                raise KernelError(f"too many calls of Abs, Min and Max at {where}: at most {most_calls} are allowed")
        args = [self.build(arg) for arg in node.args]
        if function is sp.exp:
            self.check_exp(self.where(node), args[0])
        if function in (sp.sqrt, sp.cbrt):
            self.check_power(self.where(node), args[0], sp.Rational(1, 2 if function is sp.sqrt else 3))
        return function(*args)

    def check_exp(self, where: str, arg: sp.Expr) -> None:
        """SymPy turns ``exp(c*log(x))`` into ``x**c``: bound that power too."""
        for term in sp.Add.make_args(arg):
            factors = sp.Mul.make_args(term)
            logs = [f for f in factors if isinstance(f, sp.log)]
            if len(logs) == 1:
                self.check_power(where, logs[0].args[0], sp.Mul(*[f for f in factors if f is not logs[0]]))

    def piecewise(self, node: ast.Call):
        if not node.args:
            raise KernelError(f"Piecewise at {self.where(node)} needs at least one (expression, condition) pair")
        pieces = []
        for number, arg in enumerate(node.args, start=1):
            if not (isinstance(arg, ast.Tuple) and len(arg.elts) == 2):
                raise KernelError(
                    f"Piecewise argument {number} '{self.token(arg)}' at {self.where(arg)} must be a pair "
                    "(expression, condition), e.g. Piecewise((1 - q, q < 1), (0, True))"
                )
            pieces.append((self.build(arg.elts[0]), self.build(arg.elts[1], condition=True)))
        return sp.Piecewise(*pieces)

    def condition(self, node: ast.AST):
        """Build a Piecewise condition: comparisons, joined by and/or/&/|, or ``True``."""
        if isinstance(node, ast.Constant) and node.value is True:
            return sp.true
        if isinstance(node, ast.BoolOp):
            parts = [self.build(value, condition=True) for value in node.values]
            return sp.And(*parts) if isinstance(node.op, ast.And) else sp.Or(*parts)
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.BitAnd | ast.BitOr):
            left, right = self.build(node.left, condition=True), self.build(node.right, condition=True)
            return sp.And(left, right) if isinstance(node.op, ast.BitAnd) else sp.Or(left, right)
        if not isinstance(node, ast.Compare):
            raise KernelError(
                f"the Piecewise condition '{self.token(node)}' at {self.where(node)} is not a comparison: "
                "write e.g. q < 1, 0 <= q < 2, or True"
            )
        self.comparisons += len(node.ops)
        if self.comparisons > _MAX_COMPARISONS:
            raise KernelError(
                f"too many comparisons at {self.where(node)}: the conditions may use at most {_MAX_COMPARISONS}"
            )
        self.in_condition = True
        try:
            terms = [self.build(node.left)] + [self.build(c) for c in node.comparators]
        finally:
            self.in_condition = False
        parts = []
        for op, left, right in zip(node.ops, terms, terms[1:], strict=False):
            if type(op) not in _COMPARISONS:
                raise self.refuse(node, f"comparison '{self.token(node)}'", "use <, <=, > or >= in conditions")
            parts.append(_COMPARISONS[type(op)](left, right))
        return sp.And(*parts)

    def on_Compare(self, node: ast.Compare):
        raise self.refuse(node, f"comparison '{self.token(node)}'", "it is only allowed as a Piecewise condition")

    def on_Attribute(self, node: ast.Attribute):
        dot = max(node.col_offset, (node.end_col_offset or 0) - len(node.attr) - 1)
        raise KernelError(f"attribute access '.{node.attr}' at {self.where(node, dot)} is not allowed: {_ALLOWED}")


def _describe(node: ast.AST) -> str:
    """Name a refused syntax element for an error message."""
    names = {
        ast.Lambda: "lambda",
        ast.Subscript: "subscript",
        ast.ListComp: "list comprehension",
        ast.SetComp: "set comprehension",
        ast.DictComp: "dict comprehension",
        ast.GeneratorExp: "generator expression",
        ast.JoinedStr: "f-string",
        ast.NamedExpr: "assignment ':='",
        ast.IfExp: "conditional expression (use Piecewise)",
        ast.BoolOp: "'and'/'or' outside a Piecewise condition",
        ast.Tuple: "tuple outside Piecewise",
    }
    return names.get(type(node), type(node).__name__.lower())


class _Timeout(BaseException):
    """Raised by the handler of :func:`_time_limit`; not an Exception, so SymPy cannot swallow it."""


@contextlib.contextmanager
def _time_limit(seconds: float):
    """Interrupt the body with :class:`_Timeout` after ``seconds`` (then every 0.1 s until it ends).

    Only possible in the main thread on POSIX and when no other interval timer runs; elsewhere the
    body runs unlimited and only the static bounds apply.
    """
    usable = hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()
    if not usable or signal.getitimer(signal.ITIMER_REAL) != (0.0, 0.0):
        yield
        return
    active = [True]

    def handler(signum, frame):
        if active[0]:
            raise _Timeout

    previous = signal.signal(signal.SIGALRM, handler)
    signal.setitimer(signal.ITIMER_REAL, seconds, 0.1)
    try:
        yield
    finally:
        active[0] = False
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _approximate(node: ast.AST, known: dict) -> complex | None:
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
            function = {**_ARITHMETIC, ast.Pow: operator.pow}[type(node.op)]
            return None if left is None or right is None else complex(function(left, right))
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in _APPROXIMATE_FUNCTIONS:
            args = [known.get(arg) for arg in node.args]
            return None if None in args else complex(_APPROXIMATE_FUNCTIONS[node.func.id](*args))
    except OverflowError:
        return complex(math.inf)
    except (ZeroDivisionError, ValueError):
        return None
    return None


def _bits(expr: sp.Basic) -> int:
    """Bound the size in bits of the numbers in ``expr`` (numerators plus denominators)."""
    return sum(int(r.p).bit_length() + int(r.q).bit_length() for r in expr.atoms(sp.Rational)) + 1


def _rational_powers(expr: sp.Basic) -> list[sp.Pow]:
    """The powers in ``expr`` whose exponents are rational numbers."""
    return [p for p in expr.atoms(sp.Pow) if p.exp.is_Rational]


def _root_bits(expr: sp.Basic) -> int:
    """Bits of the rational numbers under fractional powers in ``expr``, e.g. 2 in ``sqrt(2)``."""
    return sum(_bits(p.base) for p in _rational_powers(expr) if p.base.is_Rational and not p.exp.is_integer)


def _short(value: object, limit: int = 40) -> str:
    """Shorten a number or token for an error message."""
    text = str(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
