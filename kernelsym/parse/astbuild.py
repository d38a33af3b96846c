"""Build SymPy objects from a whitelisted Python syntax tree, never evaluating any code.

:func:`build` walks the tree of ``ast.parse(text, mode="eval")`` and dispatches on the node type through one
table, :data:`_HANDLERS`: a node type without a handler there is refused. Allowed are the names ``q``,
``pi`` and ``E`` (and the parameters the caller declares), int and decimal literals (made exact: ``0.5``
becomes ``1/2``), ``+ - * / **``, calls of the whitelisted functions, and ``Piecewise((expr, condition),
...)`` whose conditions are comparisons joined by and/or/&/|, or ``True``. Every refusal is a one-line
:class:`~kernelsym.errors.KernelError` naming the token and its column. What is allowed is listed in
:mod:`kernelsym.parse.whitelist`, how much of it in :mod:`kernelsym.parse.limits`.
"""

import ast
import cmath
import re

import sympy as sp

from kernelsym.errors import KernelError
from kernelsym.parse import limits, whitelist
from kernelsym.parse.limits import short

__all__ = ["build"]

_DECIMAL = re.compile(r"(\d*)(?:\.(\d*))?(?:[eE]([+-]?\d+))?")


def build(node: ast.AST, source: str, parameters: dict | None = None):
    """Build the SymPy object of ``node``, the body of ``ast.parse(source, mode="eval")``.

    ``parameters`` maps declared parameter names to their SymPy symbols (names beside ``q``, ``pi``, ``E``).
    """
    return _Builder(source, parameters or {}).build(node)


class _Builder:
    """The state of one build: the source (for messages) and the counts the limits bound."""

    def __init__(self, source: str, parameters: dict):
        self.source = source
        self.names = {**whitelist.NAMES, **parameters}
        self.allowed = whitelist.allowed(tuple(parameters))
        self.lines = source.splitlines() or [""]
        self.depth = 0
        self.comparisons = 0
        self.costly_calls = 0
        self.in_condition = False
        self.approximations: dict[ast.AST, complex | None] = {}

    # --- locations and messages ---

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
        return short(ast.get_source_segment(self.source, node) or type(node).__name__)

    def refuse(self, node: ast.AST, what: str, why: str | None = None) -> KernelError:
        return KernelError(f"{what} at {self.where(node)} is not allowed: {why or self.allowed}")

    # --- dispatch ---

    def build(self, node: ast.AST, condition: bool = False):
        """Build ``node``; comparisons and ``&``/``|``/and/or only if ``condition``."""
        self.depth += 1
        if self.depth > limits.MAX_DEPTH:
            raise KernelError(
                f"the expression is nested too deeply at {self.where(node)}: at most {limits.MAX_DEPTH} levels"
            )
        try:
            if condition:
                return self.condition(node)
            handler = _HANDLERS.get(type(node))
            if handler is None:
                raise self.refuse(node, f"{whitelist.describe(node)} '{self.token(node)}'")
            result = handler(self, node)
            self.check_magnitude(node)
            return result
        except KernelError:
            raise
        except RecursionError:
            raise KernelError(f"the expression is nested too deeply: at most {limits.MAX_DEPTH} levels") from None
        except Exception as exc:  # SymPy refusing the input (TypeError, ValueError, NotImplementedError, ...)
            message = short(f"{type(exc).__name__}: {exc}".replace("\n", " "), 120)
            raise KernelError(f"cannot build '{self.token(node)}' at {self.where(node)}: {message}") from None
        finally:
            self.depth -= 1

    def check_magnitude(self, node: ast.AST) -> None:
        """Estimate a constant ``node`` in floating point (from its children) and refuse huge ones."""
        value = limits.approximate(node, self.approximations)
        self.approximations[node] = value
        if value is not None and not (cmath.isfinite(value) and abs(value) <= limits.MAX_MAGNITUDE):
            raise KernelError(
                f"the constant '{self.token(node)}' at {self.where(node)} is too large: constants must stay "
                f"below {limits.MAX_MAGNITUDE:g} in absolute value"
            )

    # --- one handler per allowed node type ---

    def on_name(self, node: ast.Name):
        if node.id in self.names:
            return self.names[node.id]
        if node.id in whitelist.FUNCTIONS or node.id == "Piecewise":
            raise self.refuse(node, f"function name '{node.id}' without a call", f"call it, e.g. {node.id}(q)")
        raise KernelError(f"unknown name '{node.id}' at {self.where(node)}: {self.allowed}")

    def on_constant(self, node: ast.Constant):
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
        if abs(exponent) > limits.MAX_DECIMAL_EXPONENT:
            most = limits.MAX_DECIMAL_EXPONENT
            raise self.refuse(node, f"number '{text}'", f"decimal exponents are limited to {most}")
        shift = exponent - len(fraction)
        mantissa = int(whole + fraction or "0")
        return sp.Rational(mantissa * 10 ** max(shift, 0), 10 ** max(-shift, 0))

    def on_unary(self, node: ast.UnaryOp):
        if isinstance(node.op, ast.USub):
            return -self.build(node.operand)
        if isinstance(node.op, ast.UAdd):
            return self.build(node.operand)
        symbol = "not" if isinstance(node.op, ast.Not) else "~"
        raise self.refuse(node, f"operator '{symbol}'", "use - or + in front of a number, or a Piecewise")

    def on_binary(self, node: ast.BinOp):
        op = type(node.op)
        if op is ast.BitXor:
            raise KernelError(f"'^' at {self.at_operator(node, '^')} is not power: write '**'")
        if op in (ast.BitAnd, ast.BitOr):
            symbol = "&" if op is ast.BitAnd else "|"
            raise KernelError(f"'{symbol}' at {self.at_operator(node, symbol)} only joins conditions inside Piecewise")
        if op in whitelist.BAD_OPERATORS:
            symbol = whitelist.BAD_OPERATORS[op]
            raise KernelError(f"operator '{symbol}' at {self.at_operator(node, symbol)} is not allowed: use + - * / **")
        left, right = self.build(node.left), self.build(node.right)
        if op in (ast.Mult, ast.Div) and limits.root_bits(left) + limits.root_bits(right) > limits.MAX_ROOT_BITS:
            # SymPy merges sqrt(a)*sqrt(b) into sqrt(a*b) and factors a*b: keep a*b small
            where = self.at_operator(node, "*" if op is ast.Mult else "/")
            raise KernelError(f"the product at {where} combines roots of numbers too large to compute")
        if op is ast.Pow:
            limits.check_power(self.at_operator(node, "**"), left, right)
            if left is sp.E:
                limits.check_exp(self.at_operator(node, "**"), right)
            return left**right
        return whitelist.ARITHMETIC[op](left, right)

    def on_call(self, node: ast.Call):
        name = self.callee(node)
        if name == "Piecewise":
            if self.in_condition:  # SymPy would rewrite the condition with its slow set machinery
                raise self.refuse(node, "Piecewise inside a condition", "compare q with plain expressions")
            return self.piecewise(node)
        function = self.function(node, name)
        args = [self.build(arg) for arg in node.args]
        if function is sp.exp:
            limits.check_exp(self.where(node), args[0])
        if function in (sp.sqrt, sp.cbrt):
            limits.check_power(self.where(node), args[0], sp.Rational(1, 2 if function is sp.sqrt else 3))
        return function(*args)

    def callee(self, node: ast.Call) -> str:
        """The name a call calls, if it is a plain name called with plain positional arguments."""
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
        return name

    def function(self, node: ast.Call, name: str):
        """The whitelisted SymPy function ``name``, after checking the number of arguments and costly calls."""
        if name not in whitelist.FUNCTIONS:
            if name in self.names:
                raise self.refuse(node, f"calling '{name}'", f"'{name}' is not a function")
            raise KernelError(f"unknown function '{name}' at {self.where(node)}: {self.allowed}")
        function, least, most = whitelist.FUNCTIONS[name]
        if not least <= len(node.args) <= most:
            count = f"{least}" if least == most else f"{least} to {most}"
            raise KernelError(f"{name} at {self.where(node)} takes {count} argument(s), got {len(node.args)}")
        if function in whitelist.COSTLY:
            self.costly_calls += 1
            if self.costly_calls > limits.MAX_COSTLY_CALLS:
                where, most_calls = self.where(node), limits.MAX_COSTLY_CALLS
                raise KernelError(f"too many calls of Abs, Min and Max at {where}: at most {most_calls} are allowed")
        return function

    def on_compare(self, node: ast.Compare):
        raise self.refuse(node, f"comparison '{self.token(node)}'", "it is only allowed as a Piecewise condition")

    def on_attribute(self, node: ast.Attribute):
        dot = max(node.col_offset, (node.end_col_offset or 0) - len(node.attr) - 1)
        raise KernelError(
            f"attribute access '.{node.attr}' at {self.where(node, dot)} is not allowed: {self.allowed}"
        )

    # --- Piecewise and its conditions ---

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
        return self.comparison(node)

    def comparison(self, node: ast.Compare):
        """Build ``a < b <= c ...`` as ``And(a < b, b <= c, ...)``, counting the comparisons."""
        self.comparisons += len(node.ops)
        if self.comparisons > limits.MAX_COMPARISONS:
            raise KernelError(
                f"too many comparisons at {self.where(node)}: the conditions may use at most {limits.MAX_COMPARISONS}"
            )
        self.in_condition = True
        try:
            terms = [self.build(node.left)] + [self.build(c) for c in node.comparators]
        finally:
            self.in_condition = False
        parts = []
        for op, left, right in zip(node.ops, terms, terms[1:], strict=False):
            if type(op) not in whitelist.COMPARISONS:
                raise self.refuse(node, f"comparison '{self.token(node)}'", "use <, <=, > or >= in conditions")
            parts.append(whitelist.COMPARISONS[type(op)](left, right))
        return sp.And(*parts)


#: the whitelist of node types outside conditions, and the handler of each
_HANDLERS = {
    ast.Name: _Builder.on_name,
    ast.Constant: _Builder.on_constant,
    ast.UnaryOp: _Builder.on_unary,
    ast.BinOp: _Builder.on_binary,
    ast.Call: _Builder.on_call,
    ast.Compare: _Builder.on_compare,
    ast.Attribute: _Builder.on_attribute,
}
