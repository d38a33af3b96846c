"""Periodic images instead of fixed ghosts: a periodic box of length L around the real particles.

The particles outside ``[lo, hi)`` are images: the ``lo`` left of the box are the last ``lo`` real
particles shifted by -L, the ones right of ``hi`` the first real particles shifted by +L, with the
same v, e, m and density. :func:`refresh` copies them from their sources; the particle order stays
sorted as long as the real particles are.

Why a wrapper of the backend and not a call inside the integrator: an image must carry its source's
density *at the same positions*, which is known only after a density pass. :class:`Periodic` therefore
wraps any backend ``derivatives(p)``: refresh the images (x, v, e), one pass (the real densities are now
right), refresh again (the images take them), a second pass (forces with the right image densities;
its densities are the same numbers). A periodic scene costs two passes per evaluation; no other scene
pays anything, and the integrator does not change.
"""

from __future__ import annotations

from sph.solver.particles import Particles


def refresh(p: Particles, period: float) -> None:
    """Set every image from its source: x -+ L, v, e, m, and the density (as ``rho_fixed``)."""
    lo, hi, n = p.lo, p.hi, p.x.size
    left, right = slice(hi - lo, hi), slice(lo, lo + n - hi)
    p.x[:lo] = p.x[left] - period
    p.x[hi:] = p.x[right] + period
    for target, source in ((p.v, p.v), (p.e, p.e), (p.m, p.m), (p.rho_fixed, p.rho)):
        target[:lo] = source[left]
        target[hi:] = source[right]


class Periodic:
    """``derivatives(p)`` of a backend on a periodic box of length ``period`` (see the module docstring)."""

    def __init__(self, derivatives, period: float):
        self.inner = derivatives
        self.period = float(period)

    def __call__(self, p: Particles) -> int:
        refresh(p, self.period)
        pairs = self.inner(p)
        refresh(p, self.period)
        return pairs + self.inner(p)
