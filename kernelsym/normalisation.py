"""Normalisation, Eq. (1): the integral of w over R^d and sigma_d = 1 / integral, exact.

.. math:: \\sigma_d^{-1} = \\int w(|x|) \\, d^d x = 2 I_0,\\ 2 \\pi I_1,\\ 4 \\pi I_2 \\quad (d = 1, 2, 3),

with I_n = \\int_0^R q^n w dq (:func:`~kernelsym.integrals.radial_integral`), so that
W = sigma_d w(r/h) / h^d integrates to 1.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from kernelsym.errors import KernelError
from kernelsym.exact import NOT_FINITE, is_finite_number, is_numeric, is_zero, tidy
from kernelsym.integrals import ball_measure, radial_integral
from kernelsym.kernel import Kernel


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
        return self.sigma is not None

    @property
    def numeric(self) -> bool:
        return is_numeric(self.integral)


@cache
def normalisation_status(kernel: Kernel, dim: int = 1) -> Normalisation:
    """Eq. (1) in ``dim`` D without raising: a :class:`Normalisation` that says why when it fails."""
    integral = radial_integral(kernel, ball_measure(dim))
    reason = None
    if integral.has(sp.nan) or (integral.is_number and not integral.has(*NOT_FINITE) and integral.is_real is False):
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
        raise KernelError(f"kernel {kernel.id!r}: {status.reason}; w must be integrable with a non-zero integral")
    return status.integral


def sigma(kernel: Kernel, dim: int = 1) -> sp.Expr:
    """sigma_d = 1 / \\int w dV_d, exact, so that W = sigma_d w(r/h) / h^d integrates to 1 (Eq. 1)."""
    normalisation(kernel, dim)
    return normalisation_status(kernel, dim).sigma


def normalised(kernel: Kernel, dim: int = 1) -> Kernel:
    """The kernel with w multiplied by its exact sigma_d (integrates to 1 in ``dim`` D)."""
    return kernel.scaled(sigma(kernel, dim))
