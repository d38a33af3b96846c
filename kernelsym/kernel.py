"""The kernel model: a kernel is data.

A :class:`Kernel` holds a name, the dimensionless shape w(q) (a SymPy expression in
q = r/h >= 0, usually a ``Piecewise``) and the support radius R (in units of h, a
positive number or ``sympy.oo``). Everything else -- sigma_d, derivatives, moments,
numeric code -- is derived from it by later stages and never restated.

The dimensional kernel in d dimensions is

.. math:: W(r, h) = \\frac{\\sigma_d}{h^d} w(r/h),

with sigma_d = 1 / \\int w dV_d (see :mod:`kernelsym.analysis`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cached_property

import sympy as sp

from kernelsym.errors import KernelError
from kernelsym.symbols import q


@dataclass(frozen=True)
class Piece:
    """One smooth piece of a kernel: ``w(q) = expr`` for ``lo <= q < hi``."""

    lo: sp.Expr
    hi: sp.Expr
    expr: sp.Expr


#: the range of finite support radii, in units of h (kernels reach 1-3 h; the numeric stages scale with R and 1/R)
SUPPORT_RANGE = (sp.Rational(1, 100), sp.Integer(1000))


def _as_support(support) -> sp.Expr:
    value = _support_value(support)
    lo, hi = SUPPORT_RANGE
    if value != sp.oo and not (bool(value >= lo) and bool(value <= hi)):
        raise KernelError(f"support R = {support} is out of range: give {lo} <= R <= {hi} (in units of h), or 'inf'")
    return value


def _support_value(support) -> sp.Expr:
    if isinstance(support, str):
        from kernelsym.parse import parse_support

        return parse_support(support)
    if support is None:
        raise KernelError("a kernel needs a support radius R (in units of h): give a number, or 'inf'")
    try:
        value = sp.oo if support in (float("inf"), sp.oo) else sp.nsimplify(support, rational=True)
    except (TypeError, ValueError, sp.SympifyError) as exc:
        raise KernelError(f"support {support!r} is not a number: give R > 0 or 'inf'") from exc
    if value.free_symbols or not value.is_extended_real or not value.is_extended_positive:
        raise KernelError(f"support must be a positive number or 'inf', got {support!r}")
    return value


#: wall-clock budget for splitting w into pieces (nested Abs/Min/Max multiply the branches)
PIECES_SECONDS = 5.0


def _knots(w: sp.Expr, support: sp.Expr) -> list[sp.Expr]:
    """The breakpoints of the conditions in ``w`` that fall strictly inside (0, R)."""
    knots = set()
    for rel in w.atoms(sp.core.relational.Relational):
        try:
            roots = sp.solve(sp.Eq(rel.lhs, rel.rhs), q)
        except NotImplementedError:
            raise KernelError(f"the condition {sp.sstr(rel)} cannot be solved for q exactly: write its breakpoint "
                              "as a number (e.g. q < 0.739085 instead of q < cos(q))") from None
        for root in roots:
            if root.is_real and root.is_positive and bool(root < support):
                knots.add(sp.nsimplify(root))
    return sorted(knots, key=lambda k: float(k))


def _branch_at(w: sp.Expr, point: sp.Expr) -> sp.Expr:
    """The branch of a top-level ``Piecewise`` that holds at ``q = point``."""
    if not isinstance(w, sp.Piecewise):
        return w
    for expr, cond in w.args:
        if bool(cond.subs(q, point)):
            return expr
    raise KernelError(f"the kernel is not defined at q = {point}: give a Piecewise branch for every q >= 0")


def _same(a: sp.Expr, b: sp.Expr) -> bool:
    """a == b as functions of q: ``expand`` decides for polynomials, ``simplify`` only otherwise (it is slow)."""
    difference = sp.expand(a - b)
    return difference == 0 or (not difference.is_polynomial(q) and sp.simplify(difference) == 0)


def slug(text: str) -> str:
    """A kernel id from a display name: lower case, words joined by '-'."""
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "user"


@dataclass(frozen=True)
class Kernel:
    """A smoothing kernel: the shape w(q), q = r/h >= 0, with support radius R.

    Parameters
    ----------
    id : str
        Unique identifier, e.g. ``"b-spline"``.
    name : str
        Display name, e.g. ``"B-spline"``.
    w : sympy.Expr
        The shape in the symbol :data:`kernelsym.symbols.q`.
    support : sympy.Expr
        Support radius R in units of h; ``sympy.oo`` for infinite support.
    number : int, optional
        The kernel's number in the paper's Table 1 (1-10), if it is one of them.
    references : tuple of str
        Where the kernel comes from.
    provenance : tuple of (str, str)
        How a designed kernel was made (``kernelsym design``: family, constraints, objective, search),
        as (key, text) pairs; empty for other kernels.
    """

    id: str
    name: str
    w: sp.Expr
    support: sp.Expr
    number: int | None = None
    references: tuple[str, ...] = ()
    provenance: tuple[tuple[str, str], ...] = ()

    def __post_init__(self):
        object.__setattr__(self, "support", _as_support(self.support))
        object.__setattr__(self, "w", sp.sympify(self.w))
        object.__setattr__(self, "references", tuple(self.references))
        object.__setattr__(self, "provenance", tuple((str(k), str(v)) for k, v in self.provenance))
        extra = self.w.free_symbols - {q}
        if extra:
            names = ", ".join(sorted(str(s) for s in extra))
            raise KernelError(f"kernel {self.id!r} uses symbols other than q: {names}")
        value = self.pieces[0].expr.subs(q, 0)
        if value is sp.nan:  # 0/0, e.g. sin(q)/q: the limit q -> 0+ decides
            from kernelsym.parse.timelimit import OutOfTime, time_limit

            try:
                with time_limit(PIECES_SECONDS):
                    value = sp.limit(self.pieces[0].expr, q, 0, "+")
            except (OutOfTime, NotImplementedError, ValueError):
                value = sp.nan
        finite = value.is_finite and value.is_extended_real
        if finite is None and value.is_number:  # e.g. a normalisation in Si(pi): SymPy cannot decide, digits can
            digits = sp.N(value, 30)
            finite = bool(digits.is_finite and digits.is_extended_real)
        if not finite:
            raise KernelError(f"kernel {self.id!r} is not defined at q = 0 (w(0) = {value}): "
                              "it must be finite and real")

    @classmethod
    def from_expression(cls, text: str, support, name: str | None = None, id: str | None = None,
                        references=(), provenance=()) -> Kernel:
        """A user kernel from the text of w(q), parsed safely (never ``eval``-ed).

        To normalise the shape, pass the result to :func:`kernelsym.analysis.normalised`
        (e.g. ``(1-q/2)**3*(3*q/2+1)`` gets sigma_1 = 5/8).
        """
        from kernelsym.parse import parse_expression

        name = name or "user kernel"
        return cls(id or slug(name), name, parse_expression(text), support, references=references,
                   provenance=provenance)

    @property
    def compact(self) -> bool:
        """True where the support radius is finite."""
        return self.support.is_finite

    @cached_property
    def pieces(self) -> tuple[Piece, ...]:
        """The smooth pieces covering [0, R), in order; adjacent equal pieces merged.

        Raises KernelError when the split takes over PIECES_SECONDS (e.g. eight nested Abs: 2^8 branches).
        """
        from kernelsym.parse.timelimit import OutOfTime, time_limit

        try:
            with time_limit(PIECES_SECONDS):
                return self._split()
        except OutOfTime:
            raise KernelError(f"kernel {self.id!r}: splitting w into smooth pieces took over {PIECES_SECONDS:g} s "
                              "(nested Abs, Min or Max multiply the branches): write w as a Piecewise of its "
                              "pieces") from None

    def _split(self) -> tuple[Piece, ...]:
        w = sp.piecewise_fold(self.w.rewrite(sp.Piecewise))
        edges = [sp.Integer(0), *_knots(w, self.support), self.support]
        pieces: list[Piece] = []
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            mid = lo + 1 if hi == sp.oo else (lo + hi) / 2
            expr = _branch_at(w, mid)
            if pieces and _same(pieces[-1].expr, expr):
                pieces[-1] = Piece(pieces[-1].lo, hi, pieces[-1].expr)
            else:
                pieces.append(Piece(lo, hi, expr))
        return tuple(pieces)

    @cached_property
    def knots(self) -> tuple[sp.Expr, ...]:
        """The interior breakpoints between pieces, 0 < k < R."""
        return tuple(p.lo for p in self.pieces[1:])

    def derivative(self, order: int = 1) -> tuple[sp.Expr, ...]:
        """d^n w / dq^n on each piece (one expression per piece)."""
        return tuple(sp.diff(p.expr, q, order) for p in self.pieces)

    def scaled(self, factor: sp.Expr, id: str | None = None, name: str | None = None) -> Kernel:
        """The same kernel with w multiplied by ``factor`` (e.g. its sigma_d)."""
        return Kernel(id or self.id, name or self.name, factor * self.w, self.support,
                      self.number, self.references, self.provenance)

    def __str__(self) -> str:
        return f"{self.name} [{self.id}]"
