"""The benchmark's yardstick: a hand-written numba evaluation of Eqs. (13)-(15) over a fixed window.

Used only by :mod:`sph.studies.bench` to say how close the solver's pair loops
(:mod:`sph.solver.loops`, :mod:`sph.solver.passes`) come to what a loop written for speed alone
reaches on this machine. The same physics as the solver (summation density with the self term,
Eq. 13; the ideal-gas EOS; the symmetric momentum and energy equations with Monaghan's viscosity,
Eqs. 14-15; pairs with r < c h) for the real particles of a sorted state, written the way LLVM
vectorises best:

* every particle gathers over the same window of 2K + 1 neighbours (K the widest one-sided
  neighbour count of the state, a compile-time constant), so the trip count is constant;
* the arrays are padded with K far-away massless particles on each side: no bounds, no tests;
* the inner loop has no branch (the cut r < c h, sign(x_ij) and the viscosity are selects) and
  indexes with unsigned integers (no negative-index wraparound), so the loads are vector loads;
* the viscosity's divisions are skipped for a particle with no approaching neighbour;
* ``fastmath`` lets LLVM reorder the sums (so results agree with the solver to round-off only).

Each pair is evaluated from both sides (a gather), and the fixed window also visits the pairs
beyond c h on the sparse side: that is the price of the regular loop. The closures are compiled
per call of :func:`make` (not cached): compile time is not part of what the yardstick measures.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from sph.solver.eos import ideal_gas_parallel, ideal_gas_serial

FAR = 1e6  # position of the padding particles (beyond any reach from the tube)


def window(x, lo: int, hi: int, reach: float) -> int:
    """K: the most neighbours (r < reach) any real particle of the sorted ``x`` has on one side."""
    real = x[lo:hi]
    right = np.searchsorted(x, real + reach, side="left") - np.arange(lo, hi) - 1
    left = np.arange(lo, hi) - np.searchsorted(x, real - reach, side="right")
    return int(max(right.max(), left.max())) + 1  # + 1: the two tests round differently at r = reach


def padded(arr, K: int, value: float):
    """``arr`` with K copies of ``value`` on each side."""
    out = np.full(arr.size + 2 * K, value)
    out[K:K + arr.size] = arr
    return out


def make(nk, K: int, parallel: bool):
    """``evaluate(x, v, e, m, rho, P, c, a, de, lo, hi, h, reach, gamma, alpha, beta)`` over padded arrays.

    All arrays are padded by K (:func:`padded`: x with ``FAR``, m, v, e, P, c with 0, rho with 1);
    ``rho`` holds the ghosts' fixed densities on entry; rho, P, c, a, de of the real particles
    [lo, hi) are filled (indices before padding).
    """
    w, dw = nk.w, nk.dw
    KU, width = np.uint64(K), np.uint64(2 * K + 1)  # unsigned: u + KU stays an unsigned index
    loop = prange if parallel else range
    ideal_gas = ideal_gas_parallel if parallel else ideal_gas_serial
    jit = njit(error_model="numpy", boundscheck=False, fastmath=True, parallel=parallel)

    @jit
    def density(x, m, rho, lo, hi, h, reach):
        hinv = 1.0 / h
        for i in loop(lo, hi):
            u = np.uint64(i)
            xi = x[u + KU]
            s = 0.0
            for k in range(width):
                r = abs(x[u + k] - xi)
                s += m[u + k] * (w(r * hinv) * hinv if r < reach else 0.0)
            rho[u + KU] = s

    @jit
    def forces(x, v, m, rho, P, c, a, de, lo, hi, h, reach, alpha, beta):
        hinv = 1.0 / h
        hinv2 = hinv * hinv
        eta2 = 0.01 * h * h
        for i in loop(lo, hi):
            u = np.uint64(i)
            ui = u + KU
            xi, vi, rhoi, Pi, ci = x[ui], v[ui], rho[ui], P[ui], c[ui]
            approaching = 0
            for k in range(width):
                approaching += (vi - v[u + k]) * (xi - x[u + k]) < 0.0
            sa = 0.0
            se = 0.0
            if approaching == 0:
                for k in range(width):
                    j = u + k
                    x_ij = xi - x[j]
                    r = abs(x_ij)
                    sign = 1.0 if x_ij > 0.0 else (-1.0 if x_ij < 0.0 else 0.0)
                    dw_ij = dw(r * hinv) * hinv2 * sign if r < reach else 0.0
                    f = m[j] * (Pi + P[j]) * dw_ij
                    sa += f
                    se += f * (vi - v[j])
            else:
                for k in range(width):
                    j = u + k
                    x_ij = xi - x[j]
                    r = abs(x_ij)
                    sign = 1.0 if x_ij > 0.0 else (-1.0 if x_ij < 0.0 else 0.0)
                    dw_ij = dw(r * hinv) * hinv2 * sign if r < reach else 0.0
                    v_ij = vi - v[j]
                    vx = v_ij * x_ij
                    mu = h * vx / (r * r + eta2)
                    visc = (beta * mu - alpha * 0.5 * (ci + c[j])) * mu / (0.5 * (rhoi + rho[j]))
                    f = m[j] * (Pi + P[j] + (visc if vx < 0.0 else 0.0)) * dw_ij
                    sa += f
                    se += f * v_ij
            a[ui] = -sa
            de[ui] = 0.5 * se

    def evaluate(x, v, e, m, rho, P, c, a, de, lo, hi, h, reach, gamma, alpha, beta):
        density(x, m, rho, lo, hi, h, reach)
        ideal_gas(rho, e, P, c, gamma)
        forces(x, v, m, rho, P, c, a, de, lo, hi, h, reach, alpha, beta)

    return evaluate
