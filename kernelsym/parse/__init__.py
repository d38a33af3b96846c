"""Safe parsing of kernel expressions and support radii typed by users or read from files.

Security design
---------------
``sympy.sympify`` and ``sympy.parsing.sympy_parser.parse_expr`` run ``eval`` on the text they
are given, so a kernel file containing ``__import__('os').system(...)`` would run that command.
This module never evaluates user text.  It only lets Python's parser build a syntax tree
(``ast.parse(text, mode="eval")``, which executes nothing) and then walks that tree
(:mod:`kernelsym.parse.astbuild`) with an explicit whitelist (:mod:`kernelsym.parse.whitelist`), building SymPy
objects directly: the symbol ``q``, the constants ``pi`` and ``E``, int and decimal literals (made
exact: ``0.5`` becomes ``1/2``), parameter names the caller declares (``params``), ``+ - * / **``,
calls of a fixed set of functions, and
``Piecewise((expr, condition), ...)`` with comparisons in the conditions.  Every other node
(attributes, subscripts, lambdas, comprehensions, strings, keyword arguments, ...) is refused with
a one-line :class:`~kernelsym.errors.KernelError` naming the token and its column.

SymPy computes eagerly, so ``9**9**9**9`` or ``exp(10**9*log(10))`` could run for ever.  The
text length (here), the nesting depth, decimal exponents, numeric exponents, the size of every
number a power or root could produce, the magnitude of constants, the number of Piecewise
comparisons and of Abs/Min/Max calls (:mod:`kernelsym.parse.limits`) are all bounded before SymPy is
called.  Some SymPy assumption queries stay slow even on short input (the sign of
``1/(q**64 - q - 1)`` factors the polynomial), so building also has a wall-clock limit of a few
seconds (:mod:`kernelsym.parse.timelimit`), enforced with SIGALRM when parsing runs in the main thread of
a POSIX process.
"""

import ast
import warnings

import sympy as sp

from kernelsym.errors import KernelError
from kernelsym.parse.astbuild import build
from kernelsym.parse.limits import MAX_DEPTH, short, too_large
from kernelsym.parse.timelimit import OutOfTime, time_limit
from kernelsym.parse.whitelist import MAX_PARAMETERS, PARAMETER_NAME, allowed, reserved
from kernelsym.symbols import parameter, q

__all__ = ["parse_expression", "parse_parameters", "parse_support"]

_MAX_LENGTH = 2000
_MAX_SECONDS = 5.0  # wall-clock limit on building, for SymPy's slow assumption queries (main thread only)
_NOT_FINITE = (sp.zoo, sp.nan, sp.oo, -sp.oo, sp.I)


def parse_expression(text: str, params=()) -> sp.Expr:
    """Parse a kernel expression in ``q`` (and declared parameters) without evaluating any code.

    Parameters
    ----------
    text : str
        Python-syntax expression such as ``"2/3 - q**2 + 0.5*q**3"`` or
        ``"Piecewise((1 - q, 0 <= q < 1), (0, True))"``.
    params : str or sequence of str, optional
        Names of family parameters allowed beside ``q``, e.g. ``"a,b"`` or ``("a", "b")``: they become
        real symbols (:func:`kernelsym.symbols.parameter`). Any other name is still refused.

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
    names = parse_parameters(params)
    symbols = {name: parameter(name) for name in names}
    source = _checked_text(text)
    tree = _syntax_tree(source)
    try:
        with time_limit(_MAX_SECONDS):
            expr = build(tree.body, source, symbols)
            oversized = too_large(expr)
    except OutOfTime:
        raise KernelError(f"'{short(source)}' took over {_MAX_SECONDS:g} s to build: write it more simply") from None
    if not isinstance(expr, sp.Expr) or not expr.free_symbols <= {q, *symbols.values()}:
        raise KernelError(f"'{short(source)}' is not an expression in q: {allowed(names)}")
    if oversized:
        raise KernelError(f"'{short(source)}' makes numbers or powers too large: write it in a simpler form")
    if expr.has(*_NOT_FINITE):
        raise KernelError(
            f"'{short(source)}' is not finite and real (it is {short(expr)}): look for a division by zero, "
            "log(0), the root of a negative number or a Piecewise with no true condition"
        )
    return expr


def parse_parameters(params) -> tuple[str, ...]:
    """Check declared parameter names (``"a,b"`` or a sequence) and return them as a tuple.

    A name is a letter followed by letters or digits (at most 16 characters), not ``q``, ``pi``, ``E``,
    a whitelisted function, ``Piecewise`` or a Python keyword; at most :data:`MAX_PARAMETERS`, no repeats.
    """
    if isinstance(params, str):
        params = [p.strip() for p in params.split(",")] if params.strip() else []
    if not isinstance(params, list | tuple) or not all(isinstance(p, str) for p in params):
        raise KernelError("parameters must be names, e.g. 'a,b'")
    names = tuple(params)
    for name in names:
        if not PARAMETER_NAME.fullmatch(name):
            raise KernelError(f"parameter name '{short(name)}' is not allowed: use a letter followed by letters or "
                              "digits (at most 16), e.g. a, b2, beta")
        if reserved(name):
            raise KernelError(f"parameter name '{name}' is reserved (q, pi, E, the functions, Piecewise and "
                              "Python keywords): choose another name")
    if len(set(names)) != len(names):
        twice = next(n for n in names if names.count(n) > 1)
        raise KernelError(f"parameter '{twice}' is declared twice: declare each name once")
    if len(names) > MAX_PARAMETERS:
        raise KernelError(f"{len(names)} parameters declared: at most {MAX_PARAMETERS} are allowed")
    return names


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


def _checked_text(text: str) -> str:
    """The stripped text, if it is a non-empty string of at most :data:`_MAX_LENGTH` characters."""
    if not isinstance(text, str):
        raise KernelError(f"an expression must be text, got {type(text).__name__}")
    source = text.strip()
    if not source:
        raise KernelError("the expression is empty: write a formula in q, e.g. 1 - q**2")
    if len(source) > _MAX_LENGTH:
        raise KernelError(f"the expression has {len(source)} characters: at most {_MAX_LENGTH} are allowed")
    return source


def _syntax_tree(source: str) -> ast.Expression:
    """Python's syntax tree of ``source`` (``ast.parse`` executes nothing), or a one-line KernelError."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return ast.parse(source, mode="eval")
    except SyntaxError as exc:
        where = f" at column {exc.offset}" if exc.offset else ""
        raise KernelError(f"cannot parse expression: {exc.msg}{where}".replace("\n", " ")) from None
    except ValueError:
        raise KernelError("the expression contains a null byte: remove it") from None
    except (RecursionError, MemoryError):
        raise KernelError(f"the expression is nested too deeply: at most {MAX_DEPTH} levels") from None
