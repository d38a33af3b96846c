"""Exact analysis of a kernel: everything at once, and as plain data.

Everything is derived from a :class:`~kernelsym.kernel.Kernel` and cached per kernel (``cache`` on
functions of the hashable kernel), one module per concept:

- :mod:`kernelsym.analysis.exact`: when a value is numeric (mpmath fallback), zero or finite; SymPy's time budget;
- :mod:`kernelsym.analysis.integrals`: the radial integrals I_n = \\int_0^R q^n w dq, piece by piece, exact first;
- :mod:`kernelsym.analysis.trig`: powers and products of sin/cos over powers of q (the sinc kernels) in Si/Ci;
- :mod:`kernelsym.analysis.normalise`: Eq. (1), the normalisation and sigma_d in 1-3 D;
- :mod:`kernelsym.analysis.smoothness`: derivatives and the first derivative that jumps at each knot (C^k);
- :mod:`kernelsym.analysis.signs`: positivity and monotone decrease, exact where the zeros are found;
- :mod:`kernelsym.analysis.companions`: softening force and potential, dphi/dh, drag and viscosity factors,
  standard deviation and the h/dx matching the M4 spline (``to_json`` puts them under ``companions``).

Here the moments are taken from the same integrals,

.. math:: \\int x^k W dx = 2 \\sigma_1 I_k \\ (k \\text{ even}),

with Eq. (3) (error order) and Eq. (8) (dW/dq(0+) = 0); :func:`analyse` gathers everything in an
:class:`Analysis` and :func:`to_json` turns one into plain data. The names of the modules above
that other code imports are re-exported, so ``from kernelsym.analysis import sigma`` keeps working.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from kernelsym.analysis.companions import companions
from kernelsym.analysis.companions import to_json as companions_json
from kernelsym.analysis.exact import (
    DPS,
    SYMPY_SECONDS,
    as_float,
    is_finite_number,
    is_numeric,
    is_zero,
    tidy,
    value_at,
)
from kernelsym.analysis.integrals import ball_measure, power_integral, radial_integral
from kernelsym.analysis.normalise import Normalisation, normalisation, normalisation_status, normalised, sigma
from kernelsym.analysis.signs import GRID, Verdict, monotonicity, positivity
from kernelsym.analysis.smoothness import (
    MAX_ORDER,
    Knot,
    continuity,
    continuity_class,
    continuity_exact,
    derivatives,
    taylor,
)
from kernelsym.kernel import Kernel, Piece
from kernelsym.symbols import q

__all__ = [
    "DPS", "GRID", "MAX_ORDER", "SYMPY_SECONDS", "Analysis", "Knot", "Normalisation", "Verdict", "analyse",
    "ball_measure", "companions", "continuity", "continuity_class", "continuity_exact", "derivatives",
    "is_finite_number", "is_numeric", "is_zero",
    "monotonicity", "normalisation", "normalisation_status", "normalised", "positivity", "radial_integral", "sigma",
    "to_json", "value_json",
]


# -- everything at once -----------------------------------------------------------------------

@dataclass(frozen=True)
class Analysis:
    """The exact analysis of one kernel (SymPy values; numeric ones hold a ``Float``, see :func:`is_numeric`).

    Functions of q refer to the 1D-normalised kernel W(q) = sigma_1 w(q) (h = 1); multiply by
    sigma_d / sigma_1 for the d-dimensional one.

    Attributes
    ----------
    kernel : Kernel
        The kernel as given.
    normalisations : dict of int to Normalisation
        Eq. (1) in 1, 2 and 3 D: ``normalisations[d].integral``, ``.sigma`` (None if not normalisable), ``.reason``.
    support : sympy.Expr or None
        R, or None for infinite support.
    pieces : tuple of Piece
        W on each piece [lo, hi).
    dw, d2w : tuple of sympy.Expr
        dW/dq and d^2W/dq^2 on each piece.
    w0 : sympy.Expr
        W(0).
    dwdq_at_0 : sympy.Expr
        dW/dq at q = 0+ (Eq. 8; Table 1 of the paper).
    criterion2 : bool
        Eq. (8) holds: dW/dq(0+) = 0.
    moments : tuple of sympy.Expr
        \\int x^k W(|x|) dx over the real line, k = 0..4 (units h^k). k = 0 is 1 by construction of
        sigma_1 and the odd ones are 0 by symmetry of the even extension: neither is integrated.
    error_order : int
        Eq. (3): 4 when the second moment vanishes, else 2 (the error of the function estimate is O(h^order)).
    variance : sympy.Expr
        The second moment; std = sqrt(variance) (None if the variance is negative or infinite).
    knots : tuple of Knot
        The origin, the interior knots and the support edge with their jump orders.
    continuity_class : int or None
        k in C^k of w(|x|) on the real line (min jump order - 1); None when no jump up to MAX_ORDER.
        A lower bound when ``continuity_exact`` is False (a knot had an order no method decided).
    continuity_exact : bool
        True when every knot was decided up to its jump (:func:`~kernelsym.analysis.smoothness.continuity_exact`).
    positive, monotone : Verdict
        W >= 0 on [0, R); W non-increasing on [0, R).
    """

    kernel: Kernel
    normalisations: dict
    support: sp.Expr | None
    pieces: tuple[Piece, ...]
    dw: tuple[sp.Expr, ...]
    d2w: tuple[sp.Expr, ...]
    w0: sp.Expr
    dwdq_at_0: sp.Expr
    criterion2: bool
    moments: tuple[sp.Expr, ...]
    error_order: int
    variance: sp.Expr
    std: sp.Expr | None
    knots: tuple[Knot, ...]
    continuity_class: int | None
    positive: Verdict
    monotone: Verdict
    continuity_exact: bool = True

    @property
    def origin_odd_order(self) -> int | None:
        """The first odd derivative order non-zero at 0+ (1 = a cusp at x = 0, criterion 2 fails)."""
        return self.knots[0].jump_order

    def sigma(self, dim: int) -> sp.Expr | None:
        """sigma_d, or None when w is not normalisable in ``dim`` D."""
        return self.normalisations[dim].sigma


#: wall-clock budget of the whole exact analysis of one kernel (its SymPy calls have their own, shorter ones)
ANALYSIS_SECONDS = 15.0


@cache
def analyse(kernel: Kernel) -> Analysis:
    """Normalisation in 1-3 D, moments, Eq. (3) and (8), derivatives, continuity and sign of ``kernel``.

    The whole analysis runs under :data:`ANALYSIS_SECONDS` (:class:`~kernelsym.parse.timelimit.time_limit`;
    outside the main thread of a POSIX process it runs unlimited, with a warning).

    Raises
    ------
    KernelError
        When w is not normalisable in 1D (e.g. 1/(1 + q) on infinite support), is degenerate
        (:mod:`kernelsym.analysis.degenerate`), or its analysis takes over ANALYSIS_SECONDS.
    """
    from kernelsym.analysis.exact import OutOfTime, time_limit
    from kernelsym.errors import KernelError

    try:
        with time_limit(ANALYSIS_SECONDS):
            return _analyse(kernel)
    except OutOfTime:
        raise KernelError(f"kernel {kernel.id!r}: the exact analysis did not finish within {ANALYSIS_SECONDS:g} s "
                          "(w is too complex for SymPy): simplify w, or split it into a Piecewise") from None


def _at_zero(kernel: Kernel, s1: sp.Expr, expr: sp.Expr, order: int) -> sp.Expr:
    """``expr`` (d^order W/dq^order on the first piece) at 0+: substituted, else from the Taylor series of the
    shape's first piece (the one continuity already took, 0/0 as for sin^3(q)/q^3), else :func:`value_at`."""
    value = expr.subs(q, 0)
    if is_finite_number(value):
        return value
    coefficients = taylor(kernel.pieces[0].expr, sp.Integer(0), "+")  # the key continuity used: one series
    return s1 * coefficients[order] if coefficients is not None else value_at(expr, sp.Integer(0), "+")


def _analyse(kernel: Kernel) -> Analysis:
    norms = {d: normalisation_status(kernel, d) for d in (1, 2, 3)}
    s1 = sigma(kernel, 1)
    pieces = tuple(Piece(p.lo, p.hi, s1 * p.expr) for p in kernel.pieces)
    dw = tuple(sp.diff(p.expr, q) for p in pieces)
    m2, m4 = (tidy(2 * s1 * power_integral(kernel, k)) for k in (2, 4))
    moments = (sp.Integer(1), sp.Integer(0), m2, sp.Integer(0), m4)
    dwdq_at_0 = _at_zero(kernel, s1, dw[0], 1)
    knots = continuity(kernel)
    std = sp.sqrt(m2) if is_finite_number(m2) and not sp.N(m2, DPS) < 0 else None
    return Analysis(
        kernel=kernel, normalisations=norms, support=kernel.support if kernel.compact else None, pieces=pieces,
        dw=dw, d2w=tuple(sp.diff(e, q) for e in dw), w0=_at_zero(kernel, s1, pieces[0].expr, 0),
        dwdq_at_0=dwdq_at_0, criterion2=is_zero(dwdq_at_0), moments=moments, error_order=4 if is_zero(m2) else 2,
        variance=m2, std=std, knots=knots, continuity_class=continuity_class(knots),
        positive=positivity(kernel), monotone=monotonicity(kernel), continuity_exact=continuity_exact(knots),
    )


# -- plain data -------------------------------------------------------------------------------

def value_json(value) -> dict:
    """``{"exact": str, "value": float, "numeric": bool}``; ``sympy.sympify(exact)`` reads the value back."""
    if value is None:
        return {"exact": None, "value": None, "numeric": False}
    value = sp.sympify(value)
    number = as_float(value) if is_finite_number(value) else None
    return {"exact": str(value), "value": number, "numeric": is_numeric(value)}


def _sigma_json(norm: Normalisation) -> dict:
    if norm.normalisable:
        return {**value_json(norm.sigma), "normalisable": True}
    return {"exact": None, "value": None, "numeric": norm.numeric, "normalisable": False, "reason": norm.reason}


def _verdict_json(verdict: Verdict) -> dict:
    example = None if verdict.counterexample is None else float(verdict.counterexample)
    return {"holds": verdict.holds, "numeric": verdict.numeric, "counterexample": example}


def to_json(analysis: Analysis, dim: int = 1) -> dict:
    """The analysis as plain data (JSON-ready); ``normalisation`` is the one of ``dim`` D."""
    ball_measure(dim)  # validates dim
    a, k = analysis, analysis.kernel
    norm = a.normalisations[dim]
    normalisation_data = value_json(norm.integral)
    normalisation_data["normalisable"] = norm.normalisable
    if not norm.normalisable:
        normalisation_data["reason"] = norm.reason
    return {
        "kernel": k.id, "name": k.name, "number": k.number, "dim": dim,
        "support": None if a.support is None else float(a.support),
        "support_exact": None if a.support is None else str(a.support),
        "compact": k.compact,
        "normalisation": normalisation_data,
        "sigma": {str(d): _sigma_json(n) for d, n in a.normalisations.items()},
        "moments": {str(i): value_json(m) for i, m in enumerate(a.moments)},
        "moments_note": "moment 0 is 1 by the choice of sigma_1; odd moments are 0 by symmetry (not integrated)",
        "error_order": a.error_order,
        "variance": value_json(a.variance),
        "std": value_json(a.std),
        "w0": value_json(a.w0),
        "dwdq_at_0": value_json(a.dwdq_at_0),
        "criterion2": a.criterion2,
        "continuity": [{"q": str(n.q), "value": float(n.q), "kind": n.kind, "jump_order": n.jump_order,
                        "unknown_order": n.unknown_order} for n in a.knots],
        "continuity_class": a.continuity_class,
        "continuity_exact": a.continuity_exact,
        "origin_odd_order": a.origin_odd_order,
        "positive": _verdict_json(a.positive),
        "monotone": _verdict_json(a.monotone),
        "pieces": [{"lo": str(p.lo), "hi": str(p.hi), "w": str(p.expr), "dw": str(d1), "d2w": str(d2)}
                   for p, d1, d2 in zip(a.pieces, a.dw, a.d2w, strict=True)],
        "numeric": any(is_numeric(v) for v in (norm.integral, a.variance, a.moments[4], a.dwdq_at_0))
        or a.positive.numeric or a.monotone.numeric,
        "companions": companions_json(companions(k)),
    }
