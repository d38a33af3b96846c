"""The one symbol every kernel is written in: the dimensionless distance q = r/h >= 0."""

import sympy as sp

#: q = r/h, the dimensionless distance; non-negative, so ``Abs(q)`` simplifies to ``q``.
q = sp.Symbol("q", nonnegative=True)


def parameter(name: str) -> sp.Symbol:
    """The symbol of a declared family parameter (real; see :func:`kernelsym.parse.parse_parameters`)."""
    return sp.Symbol(name, real=True)
