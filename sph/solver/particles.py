"""The particle state every backend and the integrator work on (a scene fills it, the solver never builds one)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Particles:
    """The state of every particle, real ones in ``[lo, hi)``, fixed ghosts outside.

    Arrays are float64 and contiguous; ``ids`` labels the real particles 0..N-1 from the
    left (ghosts get -1) so that results can be returned in the initial order after sorting.
    ``rho``, ``a`` and ``de`` are filled by a backend; ``rho_fixed`` holds the ghosts' density.
    """

    x: np.ndarray
    v: np.ndarray
    e: np.ndarray
    m: np.ndarray
    rho_fixed: np.ndarray
    ids: np.ndarray
    lo: int
    hi: int
    rho: np.ndarray = field(init=False)
    a: np.ndarray = field(init=False)
    de: np.ndarray = field(init=False)

    def __post_init__(self):
        self.rho = self.rho_fixed.copy()
        self.a = np.zeros_like(self.x)
        self.de = np.zeros_like(self.x)

    @property
    def real(self) -> slice:
        """The slice of the real (moving) particles."""
        return slice(self.lo, self.hi)
