"""A kernel family: a shape w(q; p) with declared parameters p, on a fixed support [0, R).

The family is parsed like a kernel (:mod:`kernelsym.parse`, never ``eval``-ed) with the declared
parameter names allowed beside ``q``. Its pieces are split at the knots of its ``Piecewise``
conditions exactly as a :class:`~kernelsym.kernel.Kernel`'s are, so the conditions (the knots) must
be numbers: a parameter may appear in the pieces, never in a condition. Giving the parameters values
(:meth:`Family.kernel`) makes an ordinary kernel.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import sympy as sp

from kernelsym.errors import KernelError
from kernelsym.kernel import Kernel, Piece, _branch_at, _knots, _same
from kernelsym.parse import parse_expression, parse_parameters, parse_support
from kernelsym.symbols import parameter, q

__all__ = ["Family", "family"]


@dataclass(frozen=True)
class Family:
    """w(q; p) on [0, R): the text it was parsed from, the exact expression and the parameter symbols."""

    text: str
    w: sp.Expr
    support: sp.Expr
    params: tuple[sp.Symbol, ...]

    @cached_property
    def pieces(self) -> tuple[Piece, ...]:
        """The smooth pieces covering [0, R), split and merged as :attr:`Kernel.pieces` does."""
        w = sp.piecewise_fold(self.w.rewrite(sp.Piecewise))
        edges = [sp.Integer(0), *_knots(w, self.support), self.support]
        pieces: list[Piece] = []
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            expr = _branch_at(w, (lo + hi) / 2)
            if pieces and _same(pieces[-1].expr, expr):
                pieces[-1] = Piece(pieces[-1].lo, hi, pieces[-1].expr)
            else:
                pieces.append(Piece(lo, hi, expr))
        return tuple(pieces)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.params)

    def kernel(self, values: dict, name: str, id: str | None = None, provenance=()) -> Kernel:
        """The (bare, unnormalised) kernel with every parameter replaced by an exact value."""
        w = self.w.subs({s: sp.sympify(values[s]) for s in self.params})
        return Kernel(id or _slug(name), name, w, self.support, provenance=tuple(provenance))


def _slug(name: str) -> str:
    from kernelsym.kernel import slug

    return slug(name)


def family(text: str, support, params) -> Family:
    """Parse a family ``text`` in q and the declared ``params`` (``"a,b"`` or a sequence) on [0, R).

    Raises
    ------
    KernelError
        When no parameter is declared, the text uses an undeclared name, a declared parameter does not
        appear in it, a parameter appears in a Piecewise condition, or the support is not finite.
    """
    names = parse_parameters(params)
    if not names:
        raise KernelError("declare the family's parameters with --params, e.g. --params a,b")
    w = parse_expression(text, names)
    R = parse_support(support) if isinstance(support, str) else sp.nsimplify(support)
    if R == sp.oo:
        raise KernelError("kernel design needs a finite support R (the lattice sums and constraints live on [0, R))")
    Kernel("family-support-check", "family", sp.Integer(1), R)  # the support range check of every kernel
    symbols = tuple(parameter(n) for n in names)
    unused = [n for n, s in zip(names, symbols, strict=True) if not w.has(s)]
    if unused:
        raise KernelError(f"the family does not depend on the declared parameter(s) {', '.join(unused)}: "
                          "use them in the expression or leave them out of --params")
    for cond in w.atoms(sp.core.relational.Relational):
        inside = cond.free_symbols & set(symbols)
        if inside:
            raise KernelError(f"parameter {sorted(s.name for s in inside)[0]} appears in the condition {cond}: "
                              "knots must be numbers (put parameters in the pieces only)")
    fam = Family(" ".join(text.split()), w, R, symbols)
    first = fam.pieces[0].expr.subs(q, 0)
    if first.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
        raise KernelError(f"the family is not finite at q = 0 (w(0) = {first})")
    return fam
