"""The SPH pair loops (Eqs. 13-15), a template rendered once per kernel.

This module is not imported to run: :mod:`sph.solver.loopgen` writes a copy of its source next to
the kernel's generated module (``kernelsym.numeric.codegen``), with the ``KERNEL-BINDING`` line
replaced by a binding of that module's ``w`` and ``dw`` to ``kernel_w`` and ``kernel_dw``.
The kernel then is a compile-time global that numba inlines, and ``cache=True`` works (a
dispatcher passed as an argument makes numba recompile in every process).

Pairs: particles are sorted; the pair (i, j), i < j < end[i], is visited once, from i
(:mod:`sph.solver.neighbours`). The 1D kernel is W_ij = sigma_1 w(q)/h, q = r_ij/h, and

.. math:: \\frac{\\partial W_{ij}}{\\partial x_i} = \\frac{\\sigma_1 w'(q)}{h^2}\\,\\mathrm{sign}(x_i - x_j)

(``kernel_w``/``kernel_dw`` already include sigma_1). Threads: the particles are cut into
blocks of ``BLOCK`` (a constant, so that the result does not depend on the thread count);
a block adds its pairs into an accumulator of its own covering its particles and the
``widest`` after them; its own part is then stored, the tail becomes a halo row added
serially afterwards. No pair is evaluated twice. Each pass has a serial and a parallel
driver over the same block function (the serial one compiles faster and has no thread
start-up cost on small scenes). The pair loops are written out inside the block functions:
a numba call with array arguments costs reference counting (~50 ns here), so no such call
is made per particle or per pair.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from sph.solver.eos import ideal_gas_parallel, ideal_gas_serial
from sph.solver.neighbours import pair_ends

kernel_w = kernel_dw = None  # KERNEL-BINDING

BLOCK = 1024
SPREAD = 16


@njit(cache=True, error_model="numpy")
def _density_block(b, x, m, rho, acc, halo, end, lo, hi, h):
    """Eq. (13) for the pairs starting in block b, self term m_i W(0) included.

    ``acc[b]`` covers the particles [s, t + widest]: the block's own go to rho, the tail to ``halo[b]``.
    """
    s, t = b * BLOCK, min((b + 1) * BLOCK, hi)
    hinv = 1.0 / h
    w0 = kernel_w(0.0) * hinv
    local = acc[b]
    local[:] = 0.0
    for i in range(s, t):
        xi, mi = x[i], m[i]
        rho_i = mi * w0
        for j in range(max(i + 1, lo), end[i]):
            w_ij = kernel_w((x[j] - xi) * hinv) * hinv
            rho_i += m[j] * w_ij
            local[j - s] += mi * w_ij
        local[i - s] += rho_i
    for i in range(s, t):
        rho[i] = local[i - s]
    halo[b, :] = local[t - s: t - s + halo.shape[1]]


@njit(cache=True, error_model="numpy")
def _force_block(b, x, v, m, rho, P, c, a, de, acc_a, acc_e, halo_a, halo_e, end, lo, hi, h, alpha, beta):
    """Eqs. (14)-(15) for the pairs (i, j) starting in block b (layout as :func:`_density_block`).

    A_ij = p_i/rho_i^2 + p_j/rho_j^2 + Pi_ij, Monaghan's viscosity
    Pi_ij = (-alpha c_ij mu_ij + beta mu_ij^2) / rho_ij when v_ij x_ij < 0, else 0, with
    mu_ij = h v_ij x_ij / (r_ij^2 + (0.1 h)^2), c_ij and rho_ij the pair means.
    """
    s, t = b * BLOCK, min((b + 1) * BLOCK, hi)
    hinv = 1.0 / h
    hinv2 = hinv * hinv
    eta2 = 0.01 * h * h
    la, le = acc_a[b], acc_e[b]
    la[:] = 0.0
    le[:] = 0.0
    for i in range(s, t):
        xi, vi, mi, rhoi, Pi, ci = x[i], v[i], m[i], rho[i], P[i], c[i]
        a_i = 0.0
        e_i = 0.0
        for j in range(max(i + 1, lo), end[i]):
            x_ij = xi - x[j]  # <= 0: x is sorted
            r = -x_ij
            dw_ij = -kernel_dw(r * hinv) * hinv2 if r > 0.0 else 0.0  # dW_ij/dx_i, sign(x_ij) = -1
            v_ij = vi - v[j]
            vx = v_ij * x_ij
            pi_ij = 0.0
            if vx < 0.0:  # approaching: rare, so the branch is predictable and the divisions are skipped
                mu = h * vx / (r * r + eta2)
                pi_ij = (beta * mu - alpha * 0.5 * (ci + c[j])) * mu / (0.5 * (rhoi + rho[j]))
            f = (Pi + P[j] + pi_ij) * dw_ij
            g = 0.5 * f * v_ij
            a_i -= m[j] * f
            e_i += m[j] * g
            la[j - s] += mi * f  # dW_ji/dx_j = -dW_ij/dx_i
            le[j - s] += mi * g  # v_ji dW_ji/dx_j = v_ij dW_ij/dx_i
        la[i - s] += a_i
        le[i - s] += e_i
    for i in range(s, t):
        a[i] = la[i - s]
        de[i] = le[i - s]
    halo_a[b, :] = la[t - s: t - s + halo_a.shape[1]]
    halo_e[b, :] = le[t - s: t - s + halo_e.shape[1]]


@njit(cache=True, error_model="numpy")
def _add_halo(target, halo, hi):
    """Add each block's halo row to the particles after the block (serial, fixed order)."""
    n = target.size
    for b in range(halo.shape[0]):
        t = min((b + 1) * BLOCK, hi)
        for k in range(min(halo.shape[1], n - t)):
            target[t + k] += halo[b, k]


@njit(cache=True, error_model="numpy")
def _spread(nblocks):
    """The blocks in the order 0, 16, 32, ..., 1, 17, ...: numba hands each thread a contiguous
    share of a prange, so every thread gets blocks from all over the tube (the left side has
    4x the pairs per particle of the right; contiguous shares measured a 1.65x speed-up on 2
    threads). The order does not change the result: blocks write to disjoint places."""
    order = np.empty(nblocks, dtype=np.int64)
    k = 0
    for r in range(SPREAD):
        for b in range(r, nblocks, SPREAD):
            order[k] = b
            k += 1
    return order


@njit(cache=True, error_model="numpy")
def _buffers(hi, widest):
    """(block accumulators, halo rows) for the blocks of [0, hi)."""
    nblocks = (hi + BLOCK - 1) // BLOCK
    return np.empty((nblocks, BLOCK + widest + 1)), np.zeros((nblocks, widest + 1))


@njit(cache=True, error_model="numpy")
def density_serial(x, m, rho, end, lo, hi, h, widest):
    """Eq. (13), summation density with the self term: rho_i = sum_j m_j W_ij (i real)."""
    acc, halo = _buffers(hi, widest)
    for b in range(acc.shape[0]):
        _density_block(b, x, m, rho, acc, halo, end, lo, hi, h)
    _add_halo(rho, halo, hi)


@njit(cache=True, parallel=True, error_model="numpy")
def density_parallel(x, m, rho, end, lo, hi, h, widest):
    """:func:`density_serial` with the blocks spread over the threads."""
    acc, halo = _buffers(hi, widest)
    order = _spread(acc.shape[0])
    for k in prange(acc.shape[0]):
        _density_block(order[k], x, m, rho, acc, halo, end, lo, hi, h)
    _add_halo(rho, halo, hi)


@njit(cache=True, error_model="numpy")
def forces_serial(x, v, m, rho, P, c, a, de, end, lo, hi, h, alpha, beta, widest):
    """Eqs. (14)-(15) with sigma = -p: dv_i/dt = -sum_j m_j A_ij dW_ij/dx_i and
    de_i/dt = 1/2 sum_j m_j A_ij v_ij dW_ij/dx_i (ghosts receive the reactions)."""
    acc_a, halo_a = _buffers(hi, widest)
    acc_e, halo_e = _buffers(hi, widest)
    a[hi:] = 0.0
    de[hi:] = 0.0
    for b in range(acc_a.shape[0]):
        _force_block(b, x, v, m, rho, P, c, a, de, acc_a, acc_e, halo_a, halo_e, end, lo, hi, h, alpha, beta)
    _add_halo(a, halo_a, hi)
    _add_halo(de, halo_e, hi)


@njit(cache=True, parallel=True, error_model="numpy")
def forces_parallel(x, v, m, rho, P, c, a, de, end, lo, hi, h, alpha, beta, widest):
    """:func:`forces_serial` with the blocks spread over the threads."""
    acc_a, halo_a = _buffers(hi, widest)
    acc_e, halo_e = _buffers(hi, widest)
    a[hi:] = 0.0
    de[hi:] = 0.0
    order = _spread(acc_a.shape[0])
    for k in prange(acc_a.shape[0]):
        _force_block(order[k], x, v, m, rho, P, c, a, de, acc_a, acc_e, halo_a, halo_e, end, lo, hi, h, alpha, beta)
    _add_halo(a, halo_a, hi)
    _add_halo(de, halo_e, hi)


@njit(cache=True, error_model="numpy")
def derivatives_serial(x, v, e, m, rho, rho_fixed, a, de, P, c, end, lo, hi, h, reach, gamma, alpha, beta):
    """rho, dv/dt and de/dt of every particle at (x, v, e); returns the number of pairs.

    The ghosts (outside [lo, hi)) keep ``rho_fixed``; their a and de receive the reactions
    of the forces on the real particles (used for the momentum/energy bookkeeping).
    """
    pairs, widest = pair_ends(x, lo, hi, reach, end)
    density_serial(x, m, rho, end, lo, hi, h, widest)
    rho[:lo] = rho_fixed[:lo]
    rho[hi:] = rho_fixed[hi:]
    ideal_gas_serial(rho, e, P, c, gamma)
    forces_serial(x, v, m, rho, P, c, a, de, end, lo, hi, h, alpha, beta, widest)
    return pairs


@njit(cache=True, error_model="numpy")
def derivatives_parallel(x, v, e, m, rho, rho_fixed, a, de, P, c, end, lo, hi, h, reach, gamma, alpha, beta):
    """:func:`derivatives_serial` with every pass multi-threaded."""
    pairs, widest = pair_ends(x, lo, hi, reach, end)
    density_parallel(x, m, rho, end, lo, hi, h, widest)
    rho[:lo] = rho_fixed[:lo]
    rho[hi:] = rho_fixed[hi:]
    ideal_gas_parallel(rho, e, P, c, gamma)
    forces_parallel(x, v, m, rho, P, c, a, de, end, lo, hi, h, alpha, beta, widest)
    return pairs
