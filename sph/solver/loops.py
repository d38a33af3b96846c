"""The SPH pair loops (Eqs. 13-15) of one block of particles: a template rendered once per kernel.

This module is not imported to run: :mod:`sph.solver.loopgen` writes a copy of its source next to
the kernel's generated module (``kernelsym.numeric.codegen``), with the ``KERNEL-BINDING`` line
replaced by a binding of that module's ``w`` and ``dw`` to ``kernel_w`` and ``kernel_dw``.
The kernel then is a compile-time global that numba inlines, and ``cache=True`` works (a
dispatcher passed as an argument makes numba recompile in every process).

Only what depends on the kernel is here: the two block functions, nothing else (no slices, no
allocation, no calls into numba's array library), so that a new kernel compiles in about a
second. Everything around them (neighbour search, the EOS, the halos, the threads, the time
loop) is kernel-independent and compiled once: :mod:`sph.solver.passes` calls these functions
through typed first-class function arguments (:data:`sph.solver.passes.DENSITY_BLOCK`,
:data:`sph.solver.passes.FORCE_BLOCK`), one call per block.

Pairs: particles are sorted; the pair (i, j), i < j < end[i], is visited once, from i
(:mod:`sph.solver.neighbours`). The 1D kernel is W_ij = sigma_1 w(q)/h, q = r_ij/h, and

.. math:: \\frac{\\partial W_{ij}}{\\partial x_i} = \\frac{\\sigma_1 w'(q)}{h^2}\\,\\mathrm{sign}(x_i - x_j)

(``kernel_w``/``kernel_dw`` already include sigma_1). Block b holds the particles
[b block, min((b + 1) block, hi)) (``block``: :data:`sph.solver.passes.BLOCK`); it writes its own
particles' sums directly and the part of
its pairs that lands after the block into its halo row (added afterwards, serially, in block
order: :func:`sph.solver.passes.add_halo`). No pair is evaluated twice.

Speed: for one particle i the pair quantities over its neighbours j are first computed into a
row (a loop with no stores but the row and no reduction, over unsigned indices: LLVM
vectorises it, the kernel's ``if/elif`` chain becoming selects), then summed into i in the same
order as a plain loop would (a scalar chain: the result is bit for bit that of one fused loop),
then scattered onto the j (vectorised). The viscosity's divisions are only computed for a
particle that has an approaching neighbour.
"""

from __future__ import annotations

import numpy as np
from numba import njit

kernel_w = kernel_dw = None  # KERNEL-BINDING


@njit(cache=True, error_model="numpy", boundscheck=False)
def density_block(b, x, m, rho, halo, rows, end, lo, hi, h, block):
    """Eq. (13) for the pairs starting in block b, self term m_i W(0) included.

    ``rho`` of the block's particles is overwritten; ``halo[b, k]`` receives the sums of particle
    t + k (t the end of the block); ``rows[b]`` is scratch (at least the widest neighbour range).
    """
    s, t = b * block, min((b + 1) * block, hi)
    hinv = 1.0 / h
    w0 = kernel_w(0.0) * hinv
    tail = halo[b]
    row = rows[b]
    for k in range(tail.size):
        tail[k] = 0.0
    for i in range(s, t):
        rho[i] = 0.0
    for i in range(s, t):
        xi, mi = x[i], m[i]
        j0 = max(i + 1, lo)
        n = np.uint64(max(end[i] - j0, 0))
        u = np.uint64(j0)
        for k in range(n):
            row[k] = kernel_w((x[u + k] - xi) * hinv) * hinv
        rho_i = mi * w0
        for k in range(n):
            rho_i += m[u + k] * row[k]
        inside = np.uint64(max(min(end[i], t) - j0, 0))
        for k in range(inside):
            rho[u + k] += mi * row[k]
        for k in range(inside, n):
            tail[u + k - np.uint64(t)] += mi * row[k]
        rho[i] += rho_i


@njit(cache=True, error_model="numpy", boundscheck=False)
def force_block(b, x, v, m, rho, P, c, a, de, halo_a, halo_e, rows_f, rows_g, end, lo, hi, h, alpha, beta, block):
    """Eqs. (14)-(15) for the pairs (i, j) starting in block b (layout as :func:`density_block`).

    A_ij = p_i/rho_i^2 + p_j/rho_j^2 + Pi_ij, Monaghan's viscosity
    Pi_ij = (-alpha c_ij mu_ij + beta mu_ij^2) / rho_ij when v_ij x_ij < 0, else 0, with
    mu_ij = h v_ij x_ij / (r_ij^2 + (0.1 h)^2), c_ij and rho_ij the pair means.
    f = A_ij dW_ij/dx_i and g = f v_ij / 2 go to i (dv_i/dt -= m_j f, de_i/dt += m_j g) and, with
    dW_ji/dx_j = -dW_ij/dx_i and v_ji dW_ji/dx_j = v_ij dW_ij/dx_i, to j (+= m_i f, += m_i g).
    """
    s, t = b * block, min((b + 1) * block, hi)
    hinv = 1.0 / h
    hinv2 = hinv * hinv
    eta2 = 0.01 * h * h
    tail_a, tail_e = halo_a[b], halo_e[b]
    row_f, row_g = rows_f[b], rows_g[b]
    for k in range(tail_a.size):
        tail_a[k] = 0.0
        tail_e[k] = 0.0
    for i in range(s, t):
        a[i] = 0.0
        de[i] = 0.0
    for i in range(s, t):
        xi, vi, mi, rhoi, Pi, ci = x[i], v[i], m[i], rho[i], P[i], c[i]
        j0 = max(i + 1, lo)
        n = np.uint64(max(end[i] - j0, 0))
        u = np.uint64(j0)
        approaching = 0
        for k in range(n):
            approaching += (vi - v[u + k]) * (xi - x[u + k]) < 0.0
        if approaching == 0:
            for k in range(n):
                j = u + k
                r = x[j] - xi  # >= 0: x is sorted
                dw_ij = -kernel_dw(r * hinv) * hinv2 if r > 0.0 else 0.0  # dW_ij/dx_i, sign(x_ij) = -1
                f = (Pi + P[j]) * dw_ij
                row_f[k] = f
                row_g[k] = 0.5 * f * (vi - v[j])
        else:
            for k in range(n):
                j = u + k
                x_ij = xi - x[j]
                r = -x_ij
                dw_ij = -kernel_dw(r * hinv) * hinv2 if r > 0.0 else 0.0
                v_ij = vi - v[j]
                vx = v_ij * x_ij
                mu = h * vx / (r * r + eta2)
                visc = (beta * mu - alpha * 0.5 * (ci + c[j])) * mu / (0.5 * (rhoi + rho[j]))
                f = (Pi + P[j] + (visc if vx < 0.0 else 0.0)) * dw_ij
                row_f[k] = f
                row_g[k] = 0.5 * f * v_ij
        a_i = 0.0
        e_i = 0.0
        for k in range(n):
            a_i -= m[u + k] * row_f[k]
            e_i += m[u + k] * row_g[k]
        inside = np.uint64(max(min(end[i], t) - j0, 0))
        for k in range(inside):
            a[u + k] += mi * row_f[k]
            de[u + k] += mi * row_g[k]
        for k in range(inside, n):
            tail_a[u + k - np.uint64(t)] += mi * row_f[k]
            tail_e[u + k - np.uint64(t)] += mi * row_g[k]
        a[i] += a_i
        de[i] += e_i
