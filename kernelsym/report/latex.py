"""LaTeX for one piece of the report's data: escaped text, floats, exact values, SymPy expressions.

Text from the data is escaped (:func:`escape`); exact values and expressions, stored as SymPy
strings, are read back by the safe parser (:func:`kernelsym.parse.parse_expression`, never ``eval``)
and typeset by ``sympy.latex``. Floats are printed with :data:`DIGITS` significant digits, so the same
data gives the same bytes.
"""

from __future__ import annotations

import math
import re

import sympy as sp

DIGITS = 4
_SPECIAL = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_", "{": r"\{",
            "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}", "<": r"\textless{}",
            ">": r"\textgreater{}", "|": r"\textbar{}"}
_ESCAPE = re.compile("|".join(re.escape(c) for c in _SPECIAL))
_OPENING_QUOTE = re.compile(r"(^|[\s(])'")
#: the template's colour for each verdict of :mod:`kernelsym.report.claims`
VERDICT_COLOUR = {"reproduced": "ok", "partly": "partly", "not reproduced": "bad", "not checkable": "na"}


def escape(text) -> str:
    """``text`` with LaTeX's special characters escaped; ``--`` kept as two hyphens (no en-dash ligature)."""
    text = _ESCAPE.sub(lambda m: _SPECIAL[m.group()], str(text)).replace("--", "-{}-")
    return _OPENING_QUOTE.sub(r"\1`", text)


def num(x, digits: int = DIGITS) -> str:
    """A float in math mode (no ``$``): fixed significant digits, ``a \\times 10^{b}`` outside [1e-3, 1e4)."""
    if x is None:
        return r"\text{--}"
    if isinstance(x, bool):
        return r"\text{yes}" if x else r"\text{no}"
    x = float(x)
    if math.isnan(x):
        return r"\text{--}"
    if math.isinf(x):
        return r"\infty" if x > 0 else r"-\infty"
    if x == 0:
        return "0"
    if 1e-3 <= abs(x) < 1e4:
        return f"{x:.{digits}g}"
    mantissa, exponent = f"{x:.{digits - 1}e}".split("e")
    return rf"{mantissa} \times 10^{{{int(exponent)}}}"


def m(x, digits: int = DIGITS) -> str:
    """:func:`num` wrapped in ``$...$``."""
    return f"${num(x, digits)}$"


def expr(text: str | None) -> str:
    """A SymPy string typeset by ``sympy.latex`` (math mode content); ``\\texttt`` when it does not parse."""
    from kernelsym.errors import KernelError
    from kernelsym.parse import parse_expression

    if text is None:
        return r"\text{--}"
    if text in ("oo", "inf"):
        return r"\infty"
    try:
        return sp.latex(parse_expression(text))
    except KernelError:
        return r"\text{\texttt{" + escape(text) + "}}"


def value(v: dict | None, decimal: bool = True) -> str:
    """An exact value ``{"exact", "value", "numeric"}``: typeset, shortened by factor(together()) when that helps.

    A numeric value (the mpmath fallback) is shown as its decimal only, marked with ``\\approx``.
    """
    from kernelsym.errors import KernelError
    from kernelsym.parse import parse_expression

    if v is None or v.get("exact") is None:
        return r"$\text{--}$"
    if v.get("numeric"):
        return rf"$\approx {num(v['value'], 10)}$"
    try:
        e = parse_expression(v["exact"])
    except KernelError:
        return r"\texttt{" + escape(v["exact"]) + "}"
    short = sp.factor(sp.together(e))
    e = short if sp.count_ops(short) < sp.count_ops(e) else e
    if e.is_Rational or not decimal or v.get("value") is None:
        return f"${sp.latex(e)}$"
    return rf"${sp.latex(e)} \approx {num(v['value'])}$"
