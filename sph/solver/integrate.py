"""Time stepping (leapfrog, second order) and the per-step stability checks.

The leapfrog of Liu & Liu (2003; written in kick-drift-kick form), with v and e kept
synchronised with x so that every step ends with a consistent state:

.. math::

    v^{n+1/2} = v^n + \\tfrac{\\Delta t}{2} a^n, \\quad e^{n+1/2} = e^n + \\tfrac{\\Delta t}{2} \\dot e^n,
    \\quad x^{n+1} = x^n + \\Delta t\\, v^{n+1/2},

    (a, \\dot e)^{n+1} = F(x^{n+1}, v^{n+1/2} + \\tfrac{\\Delta t}{2} a^n, e^{n+1/2} + \\tfrac{\\Delta t}{2} \\dot e^n),

    v^{n+1} = v^{n+1/2} + \\tfrac{\\Delta t}{2} a^{n+1},
    \\quad e^{n+1} = e^{n+1/2} + \\tfrac{\\Delta t}{2} \\dot e^{n+1}.

The forces depend on v (viscosity, Eq. 15), so they are evaluated at the predicted
v^{n+1} = v^n + dt a^n (error O(dt^2), hence O(dt^3) per step after the half kick):
exactly the trajectory of Liu & Liu's scheme, one force evaluation per step (plus one
at t = 0). Fixed ghosts are never kicked; the impulse and heat they absorb (their
``a`` and ``de`` are the reactions) are summed for the conservation diagnostics.

After every step the real particles are checked (inside numba): x, v, e and rho finite,
rho > 0, e > 0; and after every drift, that no real particle has passed the fixed ghosts.
The first failing particle stops the run.

With the numba backend the whole time loop is compiled (:func:`advancer`: ``advance_serial``,
``advance_parallel``, kernel-independent, cached once for every kernel; the kernel's block
functions come in as first-class functions, see :mod:`sph.solver.passes`): no Python runs per
step, which at N = 400 was most of the time. Any other backend (a Python callable, e.g. the
reference) runs the same steps from Python (:func:`integrate`). Both do, per step, exactly:
half kick and drift, sort, ghost-crossing check, derivatives, closing half kick, bookkeeping,
check. A boundary update (e.g. periodic images) belongs right after the sort, in both loops.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

from numba import njit, prange, types

from sph.solver import passes, precompile
from sph.solver.neighbours import fill_insertion_order, is_sorted, sort_real
from sph.solver.particles import Particles

REASONS = ("", "non-finite position", "non-finite velocity", "non-finite energy", "non-finite density",
           "density <= 0", "energy <= 0", "a particle crossed the boundary ghosts")


@dataclass(frozen=True)
class Outcome:
    """How an integration ended: ``failure`` is None or (step, time, particle, reason)."""

    steps: int
    pairs: int
    impulse: float
    heat: float
    failure: dict | None


@njit(cache=True, inline="always")
def kick_drift_serial(dt, x, v, e, a, de, vh, eh, lo, hi):
    """Half kick, drift, and the predicted v, e at the new positions (stored in v, e)."""
    for i in range(lo, hi):
        vh[i] = v[i] + 0.5 * dt * a[i]
        eh[i] = e[i] + 0.5 * dt * de[i]
        x[i] += dt * vh[i]
        v[i] = vh[i] + 0.5 * dt * a[i]
        e[i] = eh[i] + 0.5 * dt * de[i]


@njit(cache=True, parallel=True)
def kick_drift_parallel(dt, x, v, e, a, de, vh, eh, lo, hi):
    """:func:`kick_drift_serial` over the threads."""
    for i in prange(lo, hi):
        vh[i] = v[i] + 0.5 * dt * a[i]
        eh[i] = e[i] + 0.5 * dt * de[i]
        x[i] += dt * vh[i]
        v[i] = vh[i] + 0.5 * dt * a[i]
        e[i] = eh[i] + 0.5 * dt * de[i]


@njit(cache=True, inline="always")
def kick_serial(dt, v, e, a, de, vh, eh, lo, hi):
    """The closing half kick: v = v^{n+1/2} + dt/2 a^{n+1}, e likewise."""
    for i in range(lo, hi):
        v[i] = vh[i] + 0.5 * dt * a[i]
        e[i] = eh[i] + 0.5 * dt * de[i]


@njit(cache=True, parallel=True)
def kick_parallel(dt, v, e, a, de, vh, eh, lo, hi):
    """:func:`kick_serial` over the threads."""
    for i in prange(lo, hi):
        v[i] = vh[i] + 0.5 * dt * a[i]
        e[i] = eh[i] + 0.5 * dt * de[i]


@njit(cache=True, inline="always")
def _reason(x, v, e, rho, i):
    if not math.isfinite(x[i]):
        return 1
    if not math.isfinite(v[i]):
        return 2
    if not math.isfinite(e[i]):
        return 3
    if not math.isfinite(rho[i]):
        return 4
    if not rho[i] > 0.0:
        return 5
    if not e[i] > 0.0:
        return 6
    return 0


@njit(cache=True, inline="always")
def _verdict(first, x, v, e, rho, lo, hi):
    if first < hi:
        return first, _reason(x, v, e, rho, first)
    return -1, 0


@njit(cache=True, inline="always")
def crossed(x, lo, hi):
    """(index, 7) when a real particle has passed the fixed ghosts (x sorted on [lo, hi)), else (-1, 0).

    Checked before the derivatives: the sweep assumes the whole array sorted.
    """
    if lo > 0 and x[lo] <= x[lo - 1]:
        return lo, 7
    if hi < x.size and x[hi - 1] >= x[hi]:
        return hi - 1, 7
    return -1, 0


@njit(cache=True, inline="always")
def check_serial(x, v, e, rho, lo, hi):
    """(index, reason code) of the first failing real particle, or (-1, 0).

    z = sum of (f - f) over x, v, e, rho is 0 exactly when all four are finite, NaN otherwise.
    """
    first = hi
    for i in range(lo, hi):
        z = (x[i] - x[i]) + (v[i] - v[i]) + (e[i] - e[i]) + (rho[i] - rho[i])
        if not (z == 0.0 and rho[i] > 0.0 and e[i] > 0.0):
            first = i
            break
    return _verdict(first, x, v, e, rho, lo, hi)


@njit(cache=True, parallel=True)
def check_parallel(x, v, e, rho, lo, hi):
    """:func:`check_serial` over the threads (a min-reduction finds the first failure)."""
    first = hi
    for i in prange(lo, hi):
        z = (x[i] - x[i]) + (v[i] - v[i]) + (e[i] - e[i]) + (rho[i] - rho[i])
        if not (z == 0.0 and rho[i] > 0.0 and e[i] > 0.0):
            first = min(first, i)
    return _verdict(first, x, v, e, rho, lo, hi)


@njit(cache=True, inline="always")
def fixed_sums(m, a, de, lo, hi):
    """sum over the ghosts of m a and m de (the reactions of the forces on the real particles)."""
    sa = 0.0
    se = 0.0
    for i in range(lo):
        sa += m[i] * a[i]
        se += m[i] * de[i]
    for i in range(hi, m.size):
        sa += m[i] * a[i]
        se += m[i] * de[i]
    return sa, se


@njit(cache=True, inline="always")
def sort_segment(x, v, e, vh, eh, m, ids, lo, hi, order, tmp):
    """:func:`sph.solver.neighbours.sort_real` of (x, v, e, vh, eh, m, ids) in compiled code.

    The same stable insertion sort (:func:`sph.solver.neighbours.fill_insertion_order`) without allocating:
    ``order`` (int64, at least 2 (hi - lo)) and ``tmp`` (float64, at least hi - lo) are scratch.
    """
    if is_sorted(x, lo, hi):
        return
    n = hi - lo
    fill_insertion_order(x, lo, hi, order)
    for arr in (x, v, e, vh, eh, m):
        for k in range(n):
            tmp[k] = arr[lo + order[k]]
        for k in range(n):
            arr[lo + k] = tmp[k]
    for k in range(n):
        order[n + k] = ids[lo + order[k]]
    for k in range(n):
        ids[lo + k] = order[n + k]


WIDEN = -1
"""``code`` of :func:`advance_serial` when the work buffers must be widened before it can go on."""


def advance_serial(density_block, force_block, x, v, e, m, rho, rho_fixed, a, de, P, c, vh, eh, ids, end, buf,
                   order, tmp, lo, hi, h, reach, gamma, alpha, beta, dt, steps, state):
    """The leapfrog of the module docstring, all in compiled code (one thread), until ``steps`` steps are done.

    ``state`` = (steps done, pairs, impulse, heat, sa, se, phase) (:data:`STATE`: the counters and the phase
    are integers, so that no float-int conversion is compiled) carries a run across calls: phase 0
    starts it (the evaluation at t = 0), phase 1 resumes the step after ``done`` steps at its
    evaluation (after the drift), phase 2 at its start (returned when ``steps`` are done, so that a
    caller may go on in chunks of steps). When the buffers are too narrow for the particles' widest
    neighbour range the loop stops before evaluating and returns ``code`` = :data:`WIDEN` with
    the widest range in ``index`` and the state to resume from; otherwise (index, code) say how it
    ended (code 0: all steps done; else the failing particle and the reason, :data:`REASONS`).
    One call site per pass (numba compiles what it inlines once per site).
    """
    done, pairs, impulse, heat, sa, se, phase = state
    while True:
        if phase == 2:  # a new step: half kick, drift, sort, ghost check
            if done >= steps:
                return -1, 0, (done, pairs, impulse, heat, sa, se, 2)
            sa, se = fixed_sums(m, a, de, lo, hi)
            kick_drift_serial(dt, x, v, e, a, de, vh, eh, lo, hi)
            sort_segment(x, v, e, vh, eh, m, ids, lo, hi, order, tmp)
            index, code = crossed(x, lo, hi)
            if code:
                return index, code, (done + 1, pairs, impulse, heat, sa, se, 0)
            phase = 1
        more, widest = passes.derivatives_serial(density_block, force_block, x, v, e, m, rho, rho_fixed, a, de, P, c,
                                                 end, buf, lo, hi, h, reach, gamma, alpha, beta)
        if more < 0:
            return widest, WIDEN, (done, pairs, impulse, heat, sa, se, phase)
        pairs += more
        if phase == 1:  # the closing half kick and the bookkeeping of the step
            kick_serial(dt, v, e, a, de, vh, eh, lo, hi)
            sb, sf = fixed_sums(m, a, de, lo, hi)
            impulse += 0.5 * dt * (sa + sb)
            heat += 0.5 * dt * (se + sf)
            done += 1
        index, code = check_serial(x, v, e, rho, lo, hi)
        if code:
            return index, code, (done, pairs, impulse, heat, sa, se, 0)
        phase = 2


def advance_parallel(density_block, force_block, x, v, e, m, rho, rho_fixed, a, de, P, c, vh, eh, ids, end, buf,
                     order, tmp, lo, hi, h, reach, gamma, alpha, beta, dt, steps, state):
    """:func:`advance_serial` with every pass over the threads (the same steps, bit-identical results)."""
    done, pairs, impulse, heat, sa, se, phase = state
    while True:
        if phase == 2:  # a new step: half kick, drift, sort, ghost check
            if done >= steps:
                return -1, 0, (done, pairs, impulse, heat, sa, se, 2)
            sa, se = fixed_sums(m, a, de, lo, hi)
            kick_drift_parallel(dt, x, v, e, a, de, vh, eh, lo, hi)
            sort_segment(x, v, e, vh, eh, m, ids, lo, hi, order, tmp)
            index, code = crossed(x, lo, hi)
            if code:
                return index, code, (done + 1, pairs, impulse, heat, sa, se, 0)
            phase = 1
        more, widest = passes.derivatives_parallel(density_block, force_block, x, v, e, m, rho, rho_fixed, a, de, P,
                                                   c, end, buf, lo, hi, h, reach, gamma, alpha, beta)
        if more < 0:
            return widest, WIDEN, (done, pairs, impulse, heat, sa, se, phase)
        pairs += more
        if phase == 1:  # the closing half kick and the bookkeeping of the step
            kick_parallel(dt, v, e, a, de, vh, eh, lo, hi)
            sb, sf = fixed_sums(m, a, de, lo, hi)
            impulse += 0.5 * dt * (sa + sb)
            heat += 0.5 * dt * (se + sf)
            done += 1
        index, code = check_parallel(x, v, e, rho, lo, hi)
        if code:
            return index, code, (done, pairs, impulse, heat, sa, se, 0)
        phase = 2


_F8, _I8, _A, _IA = types.float64, types.int64, types.float64[::1], types.int64[::1]
STATE = types.Tuple((_I8, _I8, _F8, _F8, _F8, _F8, _I8))
ADVANCE = types.Tuple((_I8, _I8, STATE))(
    passes.DENSITY_BLOCK, passes.FORCE_BLOCK, *([_A] * 12), _IA, _IA, passes.BUFFERS, _IA, _A, _I8, _I8,
    *([_F8] * 6), _I8, STATE)
"""The signature of :func:`advance_serial` / :func:`advance_parallel`."""


def _keyed_advance(parallel: bool):
    return passes.keyed(advance_parallel if parallel else advance_serial, passes.sources_digest())


def advancer_cached(parallel: bool) -> bool:
    """True when numba's cache index holds the time loop (:func:`sph.solver.precompile.cached`)."""
    return precompile.cached(_keyed_advance(parallel), ADVANCE.args)


@cache
def advancer(parallel: bool):
    """The compiled time loop (:data:`ADVANCE`; compiled, or loaded from numba's cache, on first use).

    When a compile helper was sent the time loop (:mod:`sph.solver.precompile`), its answer is
    awaited first, and numba then finds the loop in its cache.
    """
    precompile.wait(precompile.advance_job(parallel))
    return njit(ADVANCE, cache=True, error_model="numpy")(_keyed_advance(parallel))


def integrate(p: Particles, derivatives, dt: float, steps: int, parallel: bool = False) -> Outcome:
    """Advance ``p`` by ``steps`` leapfrog steps of ``dt`` in place.

    ``derivatives(p) -> pairs`` fills ``p.rho``, ``p.a``, ``p.de`` (a backend); ``parallel``
    runs the per-particle updates over the numba threads. A backend with an ``advance`` method
    (the numba one) runs the whole loop in compiled code instead.
    """
    if hasattr(derivatives, "advance"):
        done, pairs, impulse, heat, index, code = derivatives.advance(p, dt, steps)
        return _outcome(p, done, pairs, impulse, heat, index, code, dt)
    return _integrate_python(p, derivatives, dt, steps, parallel)


def _outcome(p, done, pairs, impulse, heat, index, code, dt) -> Outcome:
    failure = None
    if code:
        failure = {"step": int(done), "time": done * dt, "particle": int(p.ids[index]), "reason": REASONS[code]}
    return Outcome(int(done), int(pairs), float(impulse), float(heat), failure)


def _integrate_python(p: Particles, derivatives, dt: float, steps: int, parallel: bool = False) -> Outcome:
    """:func:`integrate` stepped from Python (any ``derivatives`` callable)."""
    kick_drift, kick, check = (kick_drift_parallel, kick_parallel, check_parallel) if parallel else \
        (kick_drift_serial, kick_serial, check_serial)
    lo, hi = p.lo, p.hi
    vh, eh = p.v.copy(), p.e.copy()
    pairs = derivatives(p)
    impulse = heat = 0.0
    index, code = check(p.x, p.v, p.e, p.rho, lo, hi)
    done = 0
    while code == 0 and done < steps:
        sa, se = fixed_sums(p.m, p.a, p.de, lo, hi)
        kick_drift(dt, p.x, p.v, p.e, p.a, p.de, vh, eh, lo, hi)
        sort_real(p.x, lo, hi, (p.v, p.e, vh, eh, p.m, p.ids))
        index, code = crossed(p.x, lo, hi)
        if code:
            done += 1
            break
        pairs += derivatives(p)
        kick(dt, p.v, p.e, p.a, p.de, vh, eh, lo, hi)
        sb, sf = fixed_sums(p.m, p.a, p.de, lo, hi)
        impulse += 0.5 * dt * (sa + sb)
        heat += 0.5 * dt * (se + sf)
        done += 1
        index, code = check(p.x, p.v, p.e, p.rho, lo, hi)
    return _outcome(p, done, pairs, impulse, heat, index, code, dt)
