"""The kernel as the solver uses it: the cut radius c and the mass its truncation loses.

A compact kernel is used over its whole support, c = R. An infinite-support kernel (the
Gaussian) is truncated at c = 3 unless told otherwise (``cutoff``); pairs with r >= c h are
dropped, which loses the fraction

.. math:: \\epsilon = 1 - \\int_{-c}^{c} \\sigma_1 w(|q|)\\, dq = 1 - 2 \\int_0^c \\sigma_1 w(q)\\, dq

of the kernel's unit mass (Eq. 1); for the Gaussian at c = 3, erfc(3) = 2.2e-5.
The integral is taken numerically once, with Gauss-Legendre rules on each smooth piece.
"""

from __future__ import annotations

import math

import numpy as np

from kernelsym.errors import KernelError

DEFAULT_CUTOFF = 3.0


def cut_radius(nk, cutoff: float | None = None) -> float:
    """The radius c (in units of h) beyond which pairs are dropped: min(cutoff, R), default R or 3."""
    if cutoff is None:
        return nk.support if math.isfinite(nk.support) else DEFAULT_CUTOFF
    if not (isinstance(cutoff, (int, float)) and math.isfinite(cutoff) and cutoff > 0):
        raise KernelError(f"cutoff must be a positive number (in units of h), got {cutoff!r}")
    return min(float(cutoff), nk.support)


def lost_mass(nk, cut: float, panels: int = 64, order: int = 16) -> float:
    """epsilon = 1 - 2 int_0^c sigma_1 w(q) dq (0 exactly when c >= R: the kernel is normalised)."""
    if cut >= nk.support:
        return 0.0
    edges = sorted({0.0, cut, *(k for k in nk.knots if 0.0 < k < cut)})
    nodes, weights = np.polynomial.legendre.leggauss(order)
    total = 0.0
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        grid = np.linspace(lo, hi, panels + 1)
        mid, half = 0.5 * (grid[1:] + grid[:-1]), 0.5 * (grid[1:] - grid[:-1])
        q = (mid[:, None] + half[:, None] * nodes[None, :]).ravel()
        total += float(np.sum(nk.w_array(q).reshape(panels, order) * weights[None, :] * half[:, None]))
    return 1.0 - 2.0 * total
