"""The whitelist of the expression parser: the names, functions, operators and comparisons it accepts.

Only what is listed here can reach SymPy (:mod:`kernelsym.parse.astbuild` builds these and refuses the
rest, naming it with :func:`describe`): a new function or operator is allowed by adding it here.
"""

import ast
import keyword
import operator
import re

import sympy as sp

from kernelsym.symbols import q

NAMES = {"q": q, "pi": sp.pi, "E": sp.E}
#: name -> (SymPy function, least and most number of arguments)
FUNCTIONS = {
    **{name: (getattr(sp, name), 1, 1) for name in ("exp", "log", "sqrt", "cbrt", "sin", "cos", "tan")},
    **{name: (getattr(sp, name), 1, 1) for name in ("sinh", "cosh", "tanh", "asin", "acos", "atan", "Abs")},
    "ln": (sp.log, 1, 1),
    "abs": (sp.Abs, 1, 1),
    "Min": (sp.Min, 1, 4),
    "Max": (sp.Max, 1, 4),
}
COSTLY = {sp.Abs, sp.Min, sp.Max}  # slow sign queries: at most parselimits.MAX_COSTLY_CALLS calls
ALLOWED = (
    "only the symbol q, the constants pi and E, numbers, + - * / ** and the functions "
    + ", ".join(sorted(FUNCTIONS, key=str.lower))
    + " and Piecewise((expr, condition), ...) are allowed"
)
#: a declared parameter name (e.g. ``a``, ``b2``, ``beta``): letters and digits, a letter first
PARAMETER_NAME = re.compile(r"[A-Za-z][A-Za-z0-9]{0,15}")
MAX_PARAMETERS = 8


def allowed(params: tuple[str, ...] = ()) -> str:
    """The whitelist sentence of error messages, naming the declared parameters if there are any."""
    if not params:
        return ALLOWED
    return ALLOWED.replace("only the symbol q,", f"only the symbol q, the declared parameters {', '.join(params)},")


def reserved(name: str) -> bool:
    """True for names a parameter may not take: q, pi, E, the functions, Piecewise and Python's keywords."""
    return (name in NAMES or name in FUNCTIONS or name in ("Piecewise", "True", "False", "None")
            or keyword.iskeyword(name))


ARITHMETIC = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv}
BAD_OPERATORS = {ast.FloorDiv: "//", ast.Mod: "%", ast.MatMult: "@", ast.LShift: "<<", ast.RShift: ">>"}
COMPARISONS = {ast.Lt: sp.Lt, ast.LtE: sp.Le, ast.Gt: sp.Gt, ast.GtE: sp.Ge}
#: names of refused syntax elements, for error messages
_DESCRIPTIONS = {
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


def describe(node: ast.AST) -> str:
    """Name a refused syntax element for an error message."""
    return _DESCRIPTIONS.get(type(node), type(node).__name__.lower())
