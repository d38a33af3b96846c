"""The one symbol every kernel is written in: the dimensionless distance q = r/h >= 0."""

import sympy as sp

#: q = r/h, the dimensionless distance; non-negative, so ``Abs(q)`` simplifies to ``q``.
q = sp.Symbol("q", nonnegative=True)
