"""The SPH equations (Eqs. 13-15) in a periodic box in D = 2 or 3: a template rendered per kernel, dimension and
threading (:mod:`sph.solver.boxgen`).

This module is not imported to run: :mod:`sph.solver.boxgen` writes a copy of its source next to the kernel's
generated module (``kernelsym.numeric.codegen.numeric(kernel, D)``, normalised in D) with the ``KERNEL-BINDING``
line replaced by a binding of that module's ``w`` and ``dw``, the ``DIM-BINDING`` line by ``DIM = D`` and the
``PARALLEL-BINDING`` line by ``PARALLEL = True`` or ``False``. The kernel, D and the threading are then
compile-time constants (numba inlines ``w``/``dw`` and unrolls the loops over the D components), and
``cache=True`` works as for the 1D pair loops (:mod:`sph.solver.loops`). With ``PARALLEL = False`` every
``prange`` is a plain ``range``: the serial and the threaded module are the same code.

The scheme is the 1D solver's (:mod:`sph.solver.passes`, :mod:`sph.solver.integrate`), with
W_ij = sigma_D w(q)/h^D, q = r_ij/h, and grad_i W_ij = sigma_D w'(q)/h^(D+1) x_ij/r_ij:

* summation density with the self term, rho_i = m_i W(0) + sum_j m_j W_ij (Eq. 13);
* the ideal gas, p = (gamma - 1) rho e, P_i = p_i/rho_i^2, c_i = sqrt(gamma p_i/rho_i);
* dv_i/dt = -sum_j m_j (P_i + P_j) grad_i W_ij, de_i/dt = 1/2 sum_j m_j (P_i + P_j) v_ij . grad_i W_ij
  (Eqs. 14-15 without viscosity: no periodic scene asks for one);
* the kick-drift-kick leapfrog of :mod:`sph.solver.integrate` (forces at the predicted v, e), positions wrapped
  back into the box after every drift.

Neighbours: Verlet lists built from a cell list. At a build the box [0, L_1) x ... is cut into
n_a = floor(SPAN L_a / (c h + skin)) >= 1 cells per axis (side >= (c h + skin) / SPAN, SPAN = 1:
:data:`sph.solver.box.SPAN` says why); the particles are ordered by cell (a counting sort, O(N)) and copied in
that order into contiguous work arrays (components first), so a cell's particles are adjacent in memory. Every
particle searches the (2 SPAN + 1)^D cells around its own, each with the periodic image offset that brings it
next to the particle's cell (x_ij = x_i - offset - x_j: the minimum image, cell by cell, no test per pair), for
the partners j after it in cell order within c h + skin: each pair once, with its image, nearest first (by shells)
(:func:`build_lists`). On an axis with fewer than 2 SPAN + 1 cells the same cell comes in under several offsets,
each a different image; the box must be wider than 2 c h on every axis (checked by the caller), so at most one
image of a particle is within reach. Between builds the state is copied into the build's cell order at every
evaluation (:func:`follow`: each position as the image nearest its position at the build, so the listed images
stay right), and the lists are built again once a particle has moved :data:`KEEP` skins since the last build.
The density and force passes go over the lists only (the pairs within c h of them): each pair is evaluated
once and summed into both particles, in a fixed order: the cell order is cut into blocks of whole rows of cells
(:func:`_blocks`, fixed by the cells alone), a block sums its particles' own pairs and their partners inside the
block directly and the partners beyond it (the next block's first row, and across the box for block 0) into a
halo row, and the halos are added after the pass in block order; the blocks are shared out over the threads,
so one or two threads give bit-identical results. A particle whose list did not fit has it searched again
(:func:`_listed_again`: the same entries in the same order). ``pairs`` counts each unordered pair with
r < c h once.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

kernel_w = kernel_dw = None  # KERNEL-BINDING
DIM = 3  # DIM-BINDING
PARALLEL = False  # PARALLEL-BINDING

SPAN = 1
"""A cell's side is at least c h / SPAN; a particle gathers over the (2 SPAN + 1)^D cells around its own
(:data:`sph.solver.box.SPAN`, the same number)."""
IMAGES = 32
"""An entry of the neighbour list is j IMAGES + image (:func:`_listed`): the 3^D images fit below 32, and a
bit shift and a mask decode it (an integer division per pair cost more than the search it saves)."""
SHELLS = 8
"""Shells of the neighbour lists' order by distance (:func:`_by_distance`)."""
BLOCKS = 64
"""At most this many blocks of rows of cells in the pair passes (:func:`_blocks`), shared out over the threads."""
STOPPED = 8
"""``code`` of :func:`advance` when a scene's stop condition (rms growth or a close pair) was met."""


@njit(cache=True, error_model="numpy", boundscheck=False)
def wrap(x, lengths):
    """Put every position back into [0, L_a) (a particle moves far less than a box length per step)."""
    for i in range(x.shape[0]):
        for a in range(DIM):
            La = lengths[a]
            xa = x[i, a]
            if xa >= La:
                xa -= La
            elif xa < 0.0:
                xa += La
                if xa >= La:  # -tiny + L rounds to L
                    xa = 0.0
            x[i, a] = xa


@njit(cache=True, error_model="numpy", boundscheck=False)
def bin_cells(x, lengths, ncell, cell, count, start, order):
    """Counting sort of the particles by cell: ``order[start[c]:start[c + 1]]`` are the particles of cell c.

    ``cell`` (N), ``count`` (cells), ``start`` (cells + 1) and ``order`` (N) are the caller's buffers.
    The cell of a particle is sum_a floor(x_a n_a / L_a) stride_a, its particles in index order.
    """
    n = x.shape[0]
    for c in range(count.size):
        count[c] = 0
    for i in range(n):
        c = 0
        for a in range(DIM):
            k = int(x[i, a] * ncell[a] / lengths[a])
            if k >= ncell[a]:
                k = ncell[a] - 1
            elif k < 0:
                k = 0
            c = c * ncell[a] + k
        cell[i] = c
        count[c] += 1
    start[0] = 0
    for c in range(count.size):
        start[c + 1] = start[c] + count[c]
        count[c] = start[c]
    for i in range(n):
        c = cell[i]
        order[count[c]] = i
        count[c] += 1


@njit(cache=True, error_model="numpy", boundscheck=False, parallel=PARALLEL)
def gather(x, v, e, m, order, xs, vs, es, ms):
    """Copy the state into cell order, components first: xs[a, s] = x[order[s], a], vs likewise, es, ms."""
    for s in prange(order.size):
        i = order[s]
        for a in range(DIM):
            xs[a, s] = x[i, a]
            vs[a, s] = v[i, a]
        es[s] = e[i]
        ms[s] = m[i]


@njit(cache=True, error_model="numpy", boundscheck=False, parallel=PARALLEL)
def follow(x, v, e, m, order, lengths, xref, xs, vs, es, ms, moved):
    """Copy the state into the cell order of the last build (:func:`gather`'s), each position as the image
    nearest its position at the build, ``xref`` (so the images the lists name stay right when a particle was
    wrapped across the box since); moved[s] = the squared displacement since the build."""
    for s in prange(order.size):
        i = order[s]
        total = 0.0
        for a in range(DIM):
            La = lengths[a]
            y = x[i, a]
            d = y - xref[a, s]
            if d > 0.5 * La:
                y -= La
                d -= La
            elif d < -0.5 * La:
                y += La
                d += La
            xs[a, s] = y
            vs[a, s] = v[i, a]
            total += d * d
        es[s] = e[i]
        ms[s] = m[i]
        moved[s] = total


@njit(cache=True, error_model="numpy", boundscheck=False, inline="always")
def _wrapped(j, n):
    """(cell index j mod n, the image number m with j = (j mod n) + m n): the cell next door across the box,
    whose particles come in at their position + m L."""
    m = 0
    while j < 0:
        j += n
        m -= 1
    while j >= n:
        j -= n
        m += 1
    return j, m


@njit(cache=True, error_model="numpy", boundscheck=False, inline="always")
def _grid(ncell, lengths):
    """(n0, n1, n2, L0, L1, L2, span of the third axis): the cells and lengths per axis, a third axis of one cell
    and no offsets in 2D."""
    if DIM == 3:
        return ncell[0], ncell[1], ncell[2], lengths[0], lengths[1], lengths[2], SPAN
    return ncell[0], ncell[1], 1, lengths[0], lengths[1], 0.0, 0


@njit(cache=True, error_model="numpy", boundscheck=False, inline="always")
def _cell_index(c, ncell):
    """The per-axis indices (i0, i1, i2) of cell c (the last axis fastest; i2 = 0 in 2D)."""
    if DIM == 3:
        n1, n2 = ncell[1], ncell[2]
        return c // (n1 * n2), (c // n2) % n1, c % n2
    n1 = ncell[1]
    return c // n1, c % n1, 0


@njit(cache=True, error_model="numpy", boundscheck=False, parallel=PARALLEL)
def build_lists(xs, start, ncell, lengths, radius, near, listed):
    """The neighbour lists (Verlet lists): near[s, :listed[s]] = every j != s with r_sj < ``radius`` (c h plus
    the skin) as an entry j IMAGES + image (:func:`_listed`), while they fit; listed[s] counts them all (a
    particle with more than the list holds is searched again when its list is read, :func:`_listed_again`).

    Cell by cell (over the threads), neighbour cell by neighbour cell (offsets -SPAN .. SPAN per axis, with the
    image offset that brings that cell next to this one: x_sj = x_s - offset - x_j, no test per pair), then
    particle by particle of the cell: the indices and offsets are worked out once per pair of cells.
    """
    radius2 = radius * radius
    scale = SHELLS / radius2
    slots = near.shape[1]
    n0, n1, n2, L0, L1, L2, span2 = _grid(ncell, lengths)
    for c in prange(n0 * n1 * n2):
        first, last = start[c], start[c + 1]
        if first == last:
            continue
        i0, i1, i2 = _cell_index(c, ncell)
        for s in range(first, last):
            listed[s] = 0
        shells = np.empty((last - first, slots), dtype=np.int8)
        for o0 in range(-SPAN, SPAN + 1):
            k0, m0 = _wrapped(i0 + o0, n0)
            for o1 in range(-SPAN, SPAN + 1):
                k1, m1 = _wrapped(i1 + o1, n1)
                for o2 in range(-span2, span2 + 1):
                    k2, m2 = _wrapped(i2 + o2, n2)
                    cc = (k0 * n1 + k1) * n2 + k2
                    j0, j1 = start[cc], start[cc + 1]
                    image = ((m0 + 1) * 3 + m1 + 1) * 3 + m2 + 1
                    for s in range(first, last):
                        y0 = xs[0, s] - m0 * L0
                        y1 = xs[1, s] - m1 * L1
                        y2 = xs[2, s] - m2 * L2 if DIM == 3 else 0.0
                        count = listed[s]
                        for j in range(max(j0, s + 1), j1):
                            d0 = y0 - xs[0, j]
                            d1 = y1 - xs[1, j]
                            r2 = d0 * d0 + d1 * d1
                            if DIM == 3:
                                d2 = y2 - xs[2, j]
                                r2 += d2 * d2
                            if r2 < radius2:
                                if count < slots:
                                    near[s, count] = j * IMAGES + image
                                    shells[s - first, count] = min(int(r2 * scale), SHELLS - 1)
                                count += 1
                        listed[s] = count
        scratch = np.empty(slots, dtype=np.int32)
        tally = np.empty(SHELLS + 1, dtype=np.int64)
        for s in range(first, last):
            if listed[s] <= slots:
                _by_distance(near[s], listed[s], shells[s - first], scratch, tally)


@njit(cache=True, error_model="numpy", boundscheck=False)
def _by_distance(entries, count, shell, scratch, tally):
    """Order entries[:count] by their shell (``shell[k]``: r^2 in :data:`SHELLS` shells of equal width out to the
    lists' reach, noted by the search) in a stable counting sort (O(count), the order of finding kept inside a
    shell): the passes then meet the pairs nearest first, and the branches of the kernel's pieces and of the
    reach follow a pattern the processor predicts (a change of piece or two per particle, not one every few
    pairs; 10-20 % off the passes in 3D). ``scratch`` (>= count int32) and ``tally`` (SHELLS + 1 int64) are the
    caller's buffers."""
    for q in range(SHELLS + 1):
        tally[q] = 0
    for k in range(count):
        tally[shell[k] + 1] += 1
        scratch[k] = entries[k]
    for q in range(SHELLS):
        tally[q + 1] += tally[q]
    for k in range(count):
        q = shell[k]
        entries[tally[q]] = scratch[k]
        tally[q] += 1


@njit(cache=True, error_model="numpy", boundscheck=False)
def image_shifts(lengths):
    """shifts[image] = (m0 L0, m1 L1, m2 L2): the offsets of the 27 images an entry names (:func:`_listed`)."""
    shifts = np.zeros((IMAGES, 3))
    for image in range(27):
        shifts[image, 0] = (image // 9 - 1) * lengths[0]
        shifts[image, 1] = ((image // 3) % 3 - 1) * lengths[1]
        if DIM == 3:
            shifts[image, 2] = (image % 3 - 1) * lengths[2]
    return shifts


@njit(cache=True, error_model="numpy", boundscheck=False, inline="always")
def _blocks(ncell, start):
    """(blocks, rows, particles per row's first index stride): the pair passes' fixed partition of the cell order
    into blocks of whole rows of cells along the first axis (at least 2 rows each, at most :data:`BLOCKS`; one
    block below 4 rows): it depends on the cells only, never on the threads."""
    n0 = ncell[0]
    per_row = ncell[1] * ncell[2] if DIM == 3 else ncell[1]
    blocks = min(n0 // 2, BLOCKS) if n0 >= 4 else 1
    return blocks, n0, per_row


@njit(cache=True, error_model="numpy", boundscheck=False, inline="always")
def _block_range(b, blocks, n0, per_row, start):
    """(first, end, end of the next row, first of the last row) of block b: its particles are first .. end - 1;
    its pairs reach beyond it only into the next block's first row (end .. next row's end - 1) and, for block 0,
    into the last row across the box (last row's first .. N - 1)."""
    row0 = b * n0 // blocks
    row1 = (b + 1) * n0 // blocks
    first = start[row0 * per_row]
    end = start[row1 * per_row]
    nxt = start[(row1 + 1) * per_row] if b + 1 < blocks else end
    return first, end, nxt, start[(n0 - 1) * per_row]


@njit(cache=True, error_model="numpy", boundscheck=False, parallel=PARALLEL)
def density_pass(xs, ms, near, listed, xref, start, ncell, lengths, shifts, h, reach, radius, rhos, halo, tally):
    """Eq. (13) in cell order over the (half) neighbour lists: rhos[s] = m_s W(0) + sum_j m_j W_sj over the
    pairs within c h. Each pair (s, j > s) is evaluated once and summed into both particles, block by block
    (:func:`_blocks`): s first, in list order, into its own sum, the partner into its sum (or the block's halo
    row, added after the pass in block order), so the sums' order is fixed by the cells, whatever the threads.
    tally[b] = (pairs within c h, the smallest r^2 of them) of block b."""
    hinv = 1.0 / h
    norm = hinv ** DIM
    w0 = kernel_w(0.0) * norm
    reach2 = reach * reach
    slots = near.shape[1]
    blocks, n0, per_row = _blocks(ncell, start)
    for b in prange(blocks):
        first, end, nxt, wrap = _block_range(b, blocks, n0, per_row, start)
        for s in range(first, end):
            rhos[s] = 0.0
        for s in range(nxt - end):
            halo[b, s, 0] = 0.0
        if b == 0:
            for s in range(start[n0 * per_row] - wrap):
                halo[blocks, s, 0] = 0.0
        pairs = 0
        close = math.inf
        for s in range(first, end):
            entries = near[s] if listed[s] <= slots else _listed_again(s, xref, start, ncell, lengths, radius,
                                                                        listed[s])
            x0, x1 = xs[0, s], xs[1, s]
            x2 = xs[2, s] if DIM == 3 else 0.0
            mi = ms[s]
            rho = 0.0
            for k in range(listed[s]):
                j, image = _listed(entries[k])
                d0 = (x0 - shifts[image, 0]) - xs[0, j]
                d1 = (x1 - shifts[image, 1]) - xs[1, j]
                r2 = d0 * d0 + d1 * d1
                if DIM == 3:
                    d2 = (x2 - shifts[image, 2]) - xs[2, j]
                    r2 += d2 * d2
                if r2 < reach2:
                    wij = kernel_w(math.sqrt(r2) * hinv)
                    rho += ms[j] * wij
                    # the partner's share: written out here, not through a helper (an inlined function's
                    # array arguments cost two reference counts per pair: three times the pass)
                    if j < end:
                        rhos[j] += mi * wij
                    elif j < nxt:
                        halo[b, j - end, 0] += mi * wij
                    else:
                        halo[blocks, j - wrap, 0] += mi * wij
                    pairs += 1
                    close = min(close, r2)
            rhos[s] += rho
        tally[b, 0] = pairs
        tally[b, 1] = close
    _add_halo(blocks, n0, per_row, start, halo, 0, rhos)
    for s in prange(xs.shape[1]):
        rhos[s] = ms[s] * w0 + rhos[s] * norm


@njit(cache=True, error_model="numpy", boundscheck=False)
def _add_halo(blocks, n0, per_row, start, halo, k, own):
    """own[j] += the halo rows' component k, block by block (each row of cells receives one halo at most)."""
    for b in range(blocks):
        first, end, nxt, wrap = _block_range(b, blocks, n0, per_row, start)
        for j in range(end, nxt):
            own[j] += halo[b, j - end, k]
        if b == 0 and blocks > 1:
            for j in range(wrap, start[n0 * per_row]):
                own[j] += halo[blocks, j - wrap, k]


@njit(cache=True, error_model="numpy", boundscheck=False, parallel=PARALLEL)
def eos(rhos, es, Ps, css, gamma):
    """P = p / rho^2, c = sqrt(gamma p / rho) (NaN where p < 0: the check reports it), p = (gamma - 1) rho e."""
    for s in prange(rhos.size):
        p = (gamma - 1.0) * rhos[s] * es[s]
        Ps[s] = p / (rhos[s] * rhos[s])
        css[s] = math.sqrt(gamma * p / rhos[s]) if p >= 0.0 else math.nan


@njit(cache=True, error_model="numpy", boundscheck=False, inline="always")
def _listed(entry):
    """(j, image) of an entry of the neighbour list, j IMAGES + image: the neighbour's cell-order index and
    its image ((m0 + 1) 3 + m1 + 1) 3 + m2 + 1, m_a = -1, 0 or 1 the image number per axis (its offset is
    ``shifts[image]``, :func:`image_shifts`)."""
    return entry >> 5, entry & 31


@njit(cache=True, error_model="numpy", boundscheck=False, parallel=PARALLEL)
def force_pass(xs, vs, ms, Ps, near, listed, xref, start, ncell, lengths, shifts, h, reach, radius, accs, des,
               halo):
    """Eqs. (14)-(15) in cell order: accs[:, s] = -sum_j m_j (P_s + P_j) grad_s W_sj,
    des[s] = 1/2 sum_j m_j (P_s + P_j) v_sj . grad_s W_sj, each pair within c h evaluated once (f = (P_s + P_j)
    w'(r/h)/r) and summed into both particles as in :func:`density_pass` (the same blocks and halos, the same
    fixed order); a particle whose list did not fit has it searched again (:func:`_listed_again`)."""
    hinv = 1.0 / h
    gnorm = hinv ** (DIM + 1)
    reach2 = reach * reach
    slots = near.shape[1]
    blocks, n0, per_row = _blocks(ncell, start)
    for b in prange(blocks):
        first, end, nxt, wrap = _block_range(b, blocks, n0, per_row, start)
        for s in range(first, end):
            for a in range(DIM):
                accs[a, s] = 0.0
            des[s] = 0.0
        for s in range(nxt - end):
            for a in range(DIM + 1):
                halo[b, s, a] = 0.0
        if b == 0:
            for s in range(start[n0 * per_row] - wrap):
                for a in range(DIM + 1):
                    halo[blocks, s, a] = 0.0
        for s in range(first, end):
            entries = near[s] if listed[s] <= slots else _listed_again(s, xref, start, ncell, lengths, radius,
                                                                        listed[s])
            x0, x1 = xs[0, s], xs[1, s]
            x2 = xs[2, s] if DIM == 3 else 0.0
            v0, v1 = vs[0, s], vs[1, s]
            v2 = vs[2, s] if DIM == 3 else 0.0
            Psi = Ps[s]
            mi = ms[s]
            a0 = a1 = a2 = 0.0
            de = 0.0
            for k in range(listed[s]):
                j, image = _listed(entries[k])
                d0 = (x0 - shifts[image, 0]) - xs[0, j]
                d1 = (x1 - shifts[image, 1]) - xs[1, j]
                r2 = d0 * d0 + d1 * d1
                d2 = 0.0
                if DIM == 3:
                    d2 = (x2 - shifts[image, 2]) - xs[2, j]
                    r2 += d2 * d2
                if r2 < reach2 and r2 > 0.0:
                    r = math.sqrt(r2)
                    f = (Psi + Ps[j]) * kernel_dw(r * hinv) / r
                    vdx = (v0 - vs[0, j]) * d0 + (v1 - vs[1, j]) * d1
                    if DIM == 3:
                        vdx += (v2 - vs[2, j]) * d2
                    fj = ms[j] * f
                    a0 -= fj * d0
                    a1 -= fj * d1
                    de += fj * vdx
                    fi = mi * f
                    if DIM == 3:
                        a2 -= fj * d2
                    if j < end:  # the partner's share, as in density_pass
                        accs[0, j] += fi * d0
                        accs[1, j] += fi * d1
                        if DIM == 3:
                            accs[2, j] += fi * d2
                        des[j] += fi * vdx
                    elif j < nxt:  # (two branches: the block index is unsigned under prange, the last signed)
                        halo[b, j - end, 0] += fi * d0
                        halo[b, j - end, 1] += fi * d1
                        if DIM == 3:
                            halo[b, j - end, 2] += fi * d2
                        halo[b, j - end, DIM] += fi * vdx
                    else:
                        halo[blocks, j - wrap, 0] += fi * d0
                        halo[blocks, j - wrap, 1] += fi * d1
                        if DIM == 3:
                            halo[blocks, j - wrap, 2] += fi * d2
                        halo[blocks, j - wrap, DIM] += fi * vdx
            accs[0, s] += a0
            accs[1, s] += a1
            if DIM == 3:
                accs[2, s] += a2
            des[s] += de
    for a in range(DIM):
        _add_halo(blocks, n0, per_row, start, halo, a, accs[a])  # one view per component and pass
    _add_halo(blocks, n0, per_row, start, halo, DIM, des)
    for s in prange(xs.shape[1]):
        for a in range(DIM):
            accs[a, s] *= gnorm
        des[s] *= 0.5 * gnorm


@njit(cache=True, error_model="numpy", boundscheck=False)
def _listed_again(s, xref, start, ncell, lengths, radius, count):
    """The ``count`` entries of particle s's neighbour list, searched again as :func:`build_lists` found them
    (at the positions of the build, ``xref``; its cell found by bisection of ``start``), for a particle whose
    list did not fit."""
    radius2 = radius * radius
    n0, n1, n2, L0, L1, L2, span2 = _grid(ncell, lengths)
    lo, hi = 0, n0 * n1 * n2
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if start[mid] <= s:
            lo = mid
        else:
            hi = mid
    i0, i1, i2 = _cell_index(lo, ncell)
    entries = np.empty(count, dtype=np.int32)
    shell = np.empty(count, dtype=np.int8)
    scale = SHELLS / radius2
    k = 0
    for o0 in range(-SPAN, SPAN + 1):
        k0, m0 = _wrapped(i0 + o0, n0)
        for o1 in range(-SPAN, SPAN + 1):
            k1, m1 = _wrapped(i1 + o1, n1)
            for o2 in range(-span2, span2 + 1):
                k2, m2 = _wrapped(i2 + o2, n2)
                cc = (k0 * n1 + k1) * n2 + k2
                image = ((m0 + 1) * 3 + m1 + 1) * 3 + m2 + 1
                for j in range(max(start[cc], s + 1), start[cc + 1]):
                    d0 = (xref[0, s] - m0 * L0) - xref[0, j]
                    d1 = (xref[1, s] - m1 * L1) - xref[1, j]
                    r2 = d0 * d0 + d1 * d1
                    if DIM == 3:
                        d2 = (xref[2, s] - m2 * L2) - xref[2, j]
                        r2 += d2 * d2
                    if r2 < radius2:
                        entries[k] = j * IMAGES + image
                        shell[k] = min(int(r2 * scale), SHELLS - 1)
                        k += 1
    _by_distance(entries, count, shell, np.empty(count, dtype=np.int32), np.empty(SHELLS + 1, dtype=np.int64))
    return entries


KEEP = 0.45
"""The lists are kept while every particle has moved less than KEEP times the skin since they were built: no
pair can then have come from beyond c h + skin to within c h (two particles close by at most 2 KEEP < 1 skins;
the 10 % left over is far more than the round-off of the distances)."""


@njit(cache=True, error_model="numpy", boundscheck=False)
def rebuild(x, v, e, m, work, near, lengths, ncell, radius):
    """Bin the particles into cells, copy the state into cell order and build the neighbour lists afresh."""
    xs, vs, accs, es, ms, rhos, Ps, css, des, cell, count, start, order, xref, moved, listed, meta = work
    bin_cells(x, lengths, ncell, cell, count, start, order)
    gather(x, v, e, m, order, xs, vs, es, ms)
    xref[:, :] = xs
    build_lists(xs, start, ncell, lengths, radius, near, listed)
    meta[0] = 1
    meta[1] += 1


@njit(cache=True, error_model="numpy", boundscheck=False, parallel=PARALLEL)
def derivatives(x, v, e, m, rho, acc, de, work, near, lengths, ncell, h, reach, radius, gamma):
    """rho, dv/dt, de/dt of every particle at (x, v, e) (original order; positions inside the box).

    ``work`` = (xs, vs, accs, es, ms, rhos, Ps, css, des, nearest, cell, count, start, order, npair, xref,
    moved, listed, meta), the buffers of :func:`sph.solver.box.work_arrays`; ``near`` (N, slots) int32, the
    neighbour lists (:func:`sph.solver.box.neighbour_list`) of the pairs within ``radius`` = c h + skin. The
    lists (and the cell order) are built afresh when ``meta[0]`` is 0 or a particle has moved more than
    :data:`KEEP` skins since the last build (``meta[1]`` counts the builds); the sums go over the listed pairs
    within c h. Returns (pairs, smallest pair distance).
    """
    xs, vs, accs, es, ms, rhos, Ps, css, des, cell, count, start, order, xref, moved, listed, meta = work
    fresh = meta[0] == 0
    if not fresh:
        follow(x, v, e, m, order, lengths, xref, xs, vs, es, ms, moved)
        worst = 0.0
        for s in range(moved.size):
            worst = max(worst, moved[s])
        keep = KEEP * (radius - reach)
        fresh = not worst < keep * keep
    if fresh:
        rebuild(x, v, e, m, work, near, lengths, ncell, radius)
    shifts = image_shifts(lengths)
    blocks, n0, per_row = _blocks(ncell, start)
    widest = 0
    for r in range(n0):
        widest = max(widest, start[(r + 1) * per_row] - start[r * per_row])
    halo = np.empty((blocks + 1, widest, DIM + 1))
    tally = np.empty((blocks, 2))
    density_pass(xs, ms, near, listed, xref, start, ncell, lengths, shifts, h, reach, radius, rhos, halo, tally)
    eos(rhos, es, Ps, css, gamma)
    force_pass(xs, vs, ms, Ps, near, listed, xref, start, ncell, lengths, shifts, h, reach, radius, accs, des,
               halo)
    pairs = 0
    close = math.inf
    for b in range(blocks):
        pairs += int(tally[b, 0])
        close = min(close, tally[b, 1])
    n = x.shape[0]
    for s in prange(n):
        i = order[s]
        rho[i] = rhos[s]
        de[i] = des[s]
        for a in range(DIM):
            acc[i, a] = accs[a, s]
    return pairs, math.sqrt(close)


@njit(cache=True, error_model="numpy", boundscheck=False)
def _check(x, v, e, rho):
    """(first failing particle, reason code of :data:`sph.solver.integrate.REASONS`) or (-1, 0)."""
    for i in range(x.shape[0]):
        for a in range(DIM):
            if not math.isfinite(x[i, a]):
                return i, 1
        for a in range(DIM):
            if not math.isfinite(v[i, a]):
                return i, 2
        if not math.isfinite(e[i]):
            return i, 3
        if not math.isfinite(rho[i]):
            return i, 4
        if not rho[i] > 0.0:
            return i, 5
        if not e[i] > 0.0:
            return i, 6
    return -1, 0


@njit(cache=True, error_model="numpy", boundscheck=False)
def _observe(x, x0, lengths, bases, row):
    """row[k] = sum_i xi_i . bases[k, i] for the displacement xi = x - x0 (minimum image); row[-1] = rms |xi|."""
    nb = bases.shape[0]
    for k in range(nb + 1):
        row[k] = 0.0
    n = x.shape[0]
    total = 0.0
    for i in range(n):
        for a in range(DIM):
            d = x[i, a] - x0[i, a]
            La = lengths[a]
            if d > 0.5 * La:
                d -= La
            elif d < -0.5 * La:
                d += La
            total += d * d
            for k in range(nb):
                row[k] += d * bases[k, i, a]
    row[nb] = math.sqrt(total / n)


@njit(cache=True, error_model="numpy", boundscheck=False, parallel=PARALLEL)
def advance(x, v, e, m, rho, acc, de, vh, eh, work, near, lengths, ncell, h, reach, radius, gamma, dt, steps,
            x0, bases,
            record, stop_rms, stop_near, state):
    """The leapfrog of :mod:`sph.solver.integrate` in the box, all in compiled code, until ``steps`` steps are done.

    ``state`` = (steps done, pairs, smallest distance seen, phase): phase 0 starts a run (the evaluation at
    t = 0, recorded in ``record[0]``), phase 2 resumes after ``done`` steps (a caller goes on in chunks).
    After step n, ``record[n, :K]`` holds the projections of the displacement on ``bases`` (K, N, D),
    ``record[n, K]`` its rms and ``record[n, K + 1]`` the smallest pair distance. The run stops early,
    ``code`` = :data:`STOPPED`, when the rms reaches ``stop_rms`` or a pair comes closer than ``stop_near``;
    a failing particle stops it with that particle and the reason. Returns (index, code, state).
    """
    done, pairs, lowest, phase = state
    n = x.shape[0]
    nb = bases.shape[0]
    if phase == 0:
        more, close = derivatives(x, v, e, m, rho, acc, de, work, near, lengths, ncell, h, reach, radius, gamma)
        pairs += more
        lowest = min(lowest, close)
        _observe(x, x0, lengths, bases, record[0])
        record[0, nb + 1] = close
        index, code = _check(x, v, e, rho)
        if code:
            return index, code, (done, pairs, lowest, 2)
    while done < steps:
        for i in prange(n):
            for a in range(DIM):
                vh[i, a] = v[i, a] + 0.5 * dt * acc[i, a]
                x[i, a] += dt * vh[i, a]
                v[i, a] = vh[i, a] + 0.5 * dt * acc[i, a]
            eh[i] = e[i] + 0.5 * dt * de[i]
            e[i] = eh[i] + 0.5 * dt * de[i]
        wrap(x, lengths)
        more, close = derivatives(x, v, e, m, rho, acc, de, work, near, lengths, ncell, h, reach, radius, gamma)
        for i in prange(n):
            for a in range(DIM):
                v[i, a] = vh[i, a] + 0.5 * dt * acc[i, a]
            e[i] = eh[i] + 0.5 * dt * de[i]
        done += 1
        pairs += more
        lowest = min(lowest, close)
        _observe(x, x0, lengths, bases, record[done])
        record[done, nb + 1] = close
        index, code = _check(x, v, e, rho)
        if code:
            return index, code, (done, pairs, lowest, 2)
        if record[done, nb] >= stop_rms or close < stop_near:
            return -1, STOPPED, (done, pairs, lowest, 2)
    return -1, 0, (done, pairs, lowest, 2)
