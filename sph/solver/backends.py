"""The two ways of evaluating the SPH equations (Eqs. 13-15): ``numba`` and ``reference``.

A backend is a callable ``derivatives(p) -> pairs`` that fills ``p.rho``, ``p.a`` and
``p.de`` of a :class:`sph.solver.particles.Particles` and returns the number of pairs it evaluated.

* ``numba``: the pair loops of :mod:`sph.solver.loops` rendered for the kernel (:mod:`sph.solver.loopgen`),
  O(N) sorted sweep, each pair once per pass, multi-threaded over fixed blocks.
* ``reference``: :mod:`sph.solver.reference`, numpy over all N x N pairs (tests, small N).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import numpy as np

from kernelsym.errors import KernelError

BACKENDS = ("numba", "reference")


@dataclass(frozen=True)
class Physics:
    """Constants of the equations: smoothing length, cut-off reach c h, gamma, viscosity a, b."""

    h: float
    reach: float
    gamma: float
    alpha: float
    beta: float


class NumbaDerivatives:
    """The numba backend bound to one kernel's loop module and one particle count."""

    def __init__(self, loops, physics: Physics, size: int, parallel: bool):
        self.physics = physics
        self.run = loops.derivatives_parallel if parallel else loops.derivatives_serial
        if parallel:
            import numba

            # starts numba's thread pool: a cached serial driver calling parallel passes does not,
            # and without the pool those passes crash (segfault)
            numba.get_num_threads()
        self.P, self.c = np.empty(size), np.empty(size)
        self.end = np.empty(size, dtype=np.int64)

    def __call__(self, p) -> int:
        k = self.physics
        return self.run(p.x, p.v, p.e, p.m, p.rho, p.rho_fixed, p.a, p.de, self.P, self.c,
                                      self.end, p.lo, p.hi, k.h, k.reach, k.gamma, k.alpha, k.beta)


def make(name: str, nk, physics: Physics, size: int, parallel: bool = False):
    """The ``derivatives(p)`` callable of backend ``name`` for ``size`` particles (ghosts included).

    ``parallel`` selects numba's multi-threaded passes (compiled on first use).
    """
    if name == "numba":
        from sph.solver.loopgen import loop_module

        return NumbaDerivatives(loop_module(nk), physics, size, parallel)
    if name == "reference":
        from sph.solver import reference

        k = physics
        return partial(reference.derivatives, nk=nk, h=k.h, reach=k.reach, gamma=k.gamma, alpha=k.alpha,
                       beta=k.beta)
    raise KernelError(f"backend must be one of {', '.join(BACKENDS)}, got {name!r}")
