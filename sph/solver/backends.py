"""The two ways of evaluating the SPH equations (Eqs. 13-15): ``numba`` and ``reference``.

A backend is a callable ``derivatives(p) -> pairs`` that fills ``p.rho``, ``p.a`` and
``p.de`` of a :class:`sph.solver.particles.Particles` and returns the number of pairs it evaluated.

* ``numba``: the pair loops of :mod:`sph.solver.loops` rendered for the kernel (:mod:`sph.solver.loopgen`),
  O(N) sorted sweep, each pair once per pass, multi-threaded over fixed blocks.
* ``reference``: :mod:`sph.solver.reference`, numpy over all N x N pairs (tests, small N).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from functools import partial

import numpy as np

from kernelsym.errors import KernelError
from sph.solver import precompile

BACKENDS = ("numba", "reference")
CHUNK = 2_000_000
"""Particle-steps per call of the compiled time loop (it returns to Python in between: signals)."""


@dataclass(frozen=True)
class Physics:
    """Constants of the equations: smoothing length, cut-off reach c h, gamma, viscosity a, b."""

    h: float
    reach: float
    gamma: float
    alpha: float
    beta: float


def _first_class(dispatcher, ftype):
    """``dispatcher`` compiled for ``ftype`` as a first-class function value whose address is looked up once.

    (Passing the dispatcher itself makes numba look the address up on every call: ~0.1 ms each.)
    """
    from numba.core.types.function_type import CompileResultWAP

    args = ftype.signature.args
    dispatcher.compile(args)
    return CompileResultWAP(dispatcher.overloads[args])


class NumbaDerivatives:
    """The numba backend bound to one kernel's block functions and one particle count.

    Holds the work arrays (P, c, end, the halo and scratch rows of :mod:`sph.solver.passes`),
    allocated once and reused by every evaluation and step.
    """

    def __init__(self, loops, physics: Physics, size: int, parallel: bool):
        from sph.solver import passes

        self.physics = physics
        self.parallel = parallel
        density = _first_class(loops.density_block, passes.DENSITY_BLOCK)
        precompile.wait(_force_job(loops))  # when a compile helper has the force block (prepare_kernel)
        self.blocks = (density, _first_class(loops.force_block, passes.FORCE_BLOCK))
        if parallel:
            import numba

            # starts numba's thread pool: a cached serial driver calling parallel passes does not,
            # and without the pool those passes crash (segfault)
            numba.get_num_threads()
        self.P, self.c = np.empty(size), np.empty(size)
        self.end = np.empty(size, dtype=np.int64)
        self.buffers = None
        self.widened = 0  # how often the buffers had to be replaced by wider ones (tests)
        self._fresh = passes.buffers

    def _buffers(self, p):
        if self.buffers is None:
            self.buffers = self._fresh(p.hi, 0)
        return self.buffers

    def __call__(self, p) -> int:
        """One evaluation: fills p.rho, p.a, p.de; returns the number of pairs."""
        from sph.solver.passes import driver

        k = self.physics
        run = driver(self.parallel)
        while True:
            pairs, widest = run(*self.blocks, p.x, p.v, p.e, p.m, p.rho, p.rho_fixed, p.a, p.de, self.P, self.c,
                                self.end, self._buffers(p), p.lo, p.hi, k.h, k.reach, k.gamma, k.alpha, k.beta)
            if pairs >= 0:
                return pairs
            self.buffers = self._fresh(p.hi, widest)
            self.widened += 1

    def advance(self, p, dt: float, steps: int):
        """The whole time loop in compiled code (:func:`sph.solver.integrate.advancer`).

        Returns (steps done, pairs, impulse, heat, failing particle or -1, reason code). The compiled
        loop comes back to Python to have its buffers widened, and after every :data:`CHUNK`
        particle-steps (about 0.1-0.2 s), so that Ctrl-C and SIGTERM are handled within a fraction
        of a second (compiled code does not see signals); it then resumes where it stopped, with the
        same arithmetic (the results do not depend on the chunks).
        """
        from sph.solver.integrate import WIDEN, advancer

        k = self.physics
        vh, eh = p.v.copy(), p.e.copy()
        order, tmp = np.empty(2 * (p.hi - p.lo), dtype=np.int64), np.empty(p.hi - p.lo)
        run = advancer(self.parallel)
        chunk = max(1, CHUNK // max(p.hi - p.lo, 1))
        state = (0, 0, 0.0, 0.0, 0.0, 0.0, 0)
        while True:
            target = min(int(steps), state[0] + chunk)
            index, code, state = run(*self.blocks, p.x, p.v, p.e, p.m, p.rho, p.rho_fixed, p.a, p.de, self.P, self.c,
                                     vh, eh, p.ids, self.end, self._buffers(p), order, tmp, p.lo, p.hi, k.h, k.reach,
                                     k.gamma, k.alpha, k.beta, float(dt), target, state)
            if code == WIDEN:
                self.buffers = self._fresh(p.hi, index)
                self.widened += 1
            elif code != 0 or state[0] >= steps:
                done, pairs, impulse, heat = state[:4]
                return int(done), int(pairs), impulse, heat, index, code


def _force_job(loops) -> str:
    return precompile.force_job(sys.modules[loops.kernel_w.py_func.__module__].__file__, loops.__file__)


def prepare_solver(parallel: bool) -> None:
    """In a compile session (:mod:`sph.solver.precompile`): send the time loop to a helper process
    when numba has not cached it, so that it compiles while this process compiles the kernel."""
    from sph.solver.integrate import advancer_cached

    if precompile.enabled() and not advancer_cached(parallel):
        precompile.submit(precompile.advance_job(parallel))


def prepare_kernel(nk) -> None:
    """In a compile session: send the kernel's force block to an idle helper when numba has not cached
    it (this process then compiles ``w`` and the density block meanwhile)."""
    from sph.solver import passes
    from sph.solver.loopgen import loop_module

    if not precompile.enabled():
        return
    loops = loop_module(nk)
    if not precompile.cached(loops.force_block.py_func, passes.FORCE_BLOCK.signature.args):
        precompile.submit(_force_job(loops), only_if_idle=True)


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
