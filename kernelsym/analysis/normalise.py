"""Normalisation, Eq. (1): the integral of w over R^d and sigma_d = 1 / integral, exact.

.. math:: \\sigma_d^{-1} = \\int w(|x|) \\, d^d x = 2 I_0,\\ 2 \\pi I_1,\\ 4 \\pi I_2 \\quad (d = 1, 2, 3),

with I_n = \\int_0^R q^n w dq (:func:`~kernelsym.analysis.integrals.radial_integral`), so that
W = sigma_d w(r/h) / h^d integrates to 1. A kernel is normalisable in d D when the integral is finite,
real and non-zero; a w that is not real somewhere on [0, R) (e.g. acos(q) beyond q = 1) is refused first
(:func:`complex_point`), since SymPy happily integrates it to a complex number.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import mpmath
import sympy as sp

from kernelsym.analysis.exact import DPS, NOT_FINITE, is_finite_number, is_numeric, is_zero, tidy
from kernelsym.analysis.integrals import ball_measure, radial_integral
from kernelsym.errors import KernelError
from kernelsym.kernel import Kernel
from kernelsym.symbols import q


@dataclass(frozen=True)
class Normalisation:
    """Eq. (1) in ``dim`` dimensions: the integral of w over R^d (h = 1) and sigma_d = 1 / integral.

    Attributes
    ----------
    dim : int
    integral : sympy.Expr
        \\int w dV_d, exact (a ``Float`` when numeric); may be 0, ``oo`` or ``nan`` when not normalisable.
    sigma : sympy.Expr or None
        1 / integral, or None when the kernel is not normalisable in ``dim`` D.
    reason : str or None
        Why it is not normalisable (None when it is).
    """

    dim: int
    integral: sp.Expr
    sigma: sp.Expr | None
    reason: str | None = None

    @property
    def normalisable(self) -> bool:
        """True when sigma_d exists (a finite, non-zero, real integral)."""
        return self.sigma is not None

    @property
    def numeric(self) -> bool:
        """True when the integral came from the mpmath fallback."""
        return is_numeric(self.integral)


_SAMPLES = 16  # points per piece of the check that w is real


@cache
def complex_point(kernel: Kernel) -> float | None:
    """A q in [0, R) where w(q) is not real (e.g. acos(q) beyond 1), or None: sampled on every piece.

    Midpoints of _SAMPLES equal cells of each finite piece; q = lo, lo + 1/4, ..., lo + 16 on an
    infinite one. Points where w cannot be evaluated (poles) are left to the integral.
    """
    for piece in kernel.pieces:
        f = sp.lambdify(q, piece.expr, modules="mpmath")
        lo = float(piece.lo)
        if piece.hi == sp.oo:
            points = [lo + j / 4 for j in range(4 * _SAMPLES + 1)]
        else:
            points = [lo + (float(piece.hi) - lo) * (2 * j + 1) / (2 * _SAMPLES) for j in range(_SAMPLES)]
        with mpmath.workdps(20):
            for x in points:
                try:
                    value = mpmath.mpmathify(f(mpmath.mpf(x)))
                except (ArithmeticError, ValueError, TypeError):
                    continue
                if isinstance(value, mpmath.mpc) and abs(value.imag) > mpmath.mpf(10) ** -15 * abs(value):
                    return x
    return None


def _not_real(integral: sp.Expr) -> bool:
    """A finite constant with a non-zero imaginary part (SymPy's ``is_real`` is often None for these)."""
    if integral.has(*NOT_FINITE) or not integral.is_number:
        return False
    if integral.is_real is False:
        return True
    value = sp.N(integral, DPS)
    return bool(abs(sp.im(value)) > sp.Float("1e-20") * abs(value))


@cache
def normalisation_status(kernel: Kernel, dim: int = 1) -> Normalisation:
    """Eq. (1) in ``dim`` D without raising: a :class:`Normalisation` that says why when it fails.

    A degenerate w (:func:`kernelsym.analysis.degenerate.degeneracy`: poles, singularities, values beyond
    double precision, a tail that is not absolutely integrable) and a w that is not real somewhere on
    [0, R) (:func:`complex_point`) are refused before integrating.
    """
    from kernelsym.analysis.degenerate import degeneracy

    bad = degeneracy(kernel)
    if bad is not None:
        return Normalisation(dim, sp.nan, None, bad)
    where = complex_point(kernel)
    if where is not None:
        reason = f"w(q) is not real at q = {where:g} (a root or log of a negative number?): it must be real on [0, R)"
        return Normalisation(dim, sp.nan, None, reason)
    integral = radial_integral(kernel, ball_measure(dim))
    reason = None
    if integral.has(sp.nan) or _not_real(integral):
        reason = f"the normalisation integral (Eq. 1) in {dim}D diverges or is undefined ({integral})"
    elif not is_finite_number(integral):
        reason = f"the normalisation integral (Eq. 1) in {dim}D diverges ({integral})"
    elif is_zero(integral):
        reason = f"the normalisation integral (Eq. 1) in {dim}D is 0"
    inverse = None if reason else tidy(1 / integral)
    return Normalisation(dim, integral, inverse, reason)


def normalisation(kernel: Kernel, dim: int = 1) -> sp.Expr:
    """Eq. (1): the integral of w over the whole support in ``dim`` dimensions (h = 1).

    Raises
    ------
    KernelError
        When the integral is zero, divergent or cannot be computed.
    """
    status = normalisation_status(kernel, dim)
    if status.reason:
        tail = "" if status.reason.startswith(("w has", "w is", "w(q)", "w cannot")) else \
            "; w must be integrable with a non-zero integral"
        raise KernelError(f"kernel {kernel.id!r}: {status.reason}{tail}")
    return status.integral


def sigma(kernel: Kernel, dim: int = 1) -> sp.Expr:
    """sigma_d = 1 / \\int w dV_d, exact, so that W = sigma_d w(r/h) / h^d integrates to 1 (Eq. 1)."""
    normalisation(kernel, dim)
    return normalisation_status(kernel, dim).sigma


def normalised(kernel: Kernel, dim: int = 1) -> Kernel:
    """The kernel with w multiplied by its exact sigma_d (integrates to 1 in ``dim`` D)."""
    return kernel.scaled(sigma(kernel, dim))
