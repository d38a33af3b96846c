"""The sign of a kernel's d-dimensional Fourier transform (Dehnen & Aly 2012).

Dehnen & Aly (2012, MNRAS 425, 1068) tie the SPH pairing instability to
negative Fourier modes: a kernel whose transform goes negative for some k is prone
to pairing. For a radial shape w(q) with support R (h = 1) the transforms are

.. math::

    \\hat W_1(k) = 2 \\int_0^R w(q) \\cos(kq)\\, dq, \\qquad
    \\hat W_2(k) = 2\\pi \\int_0^R w(q) J_0(kq)\\, q\\, dq, \\qquad
    \\hat W_3(k) = 4\\pi \\int_0^R w(q)\\, \\frac{\\sin kq}{kq}\\, q^2\\, dq,

so that \\hat W_d(0) is the normalisation integral, Eq. (1) (1 in 1D for the Table 1
kernels). They are evaluated by Gauss-Legendre quadrature at double precision, piece
by piece (``kernel.pieces``), each piece cut into sub-intervals short enough that the
oscillating factor is resolved up to the largest k asked for; the 3D factor is written
as sinc(kq), so nothing cancels at small k. J_0 is evaluated by :func:`j0`. Infinite
supports are truncated where w has decayed below double precision. The tests check
the values against exact closed forms (Gaussian family, B-splines' sinc^n, polynomial
pieces integrated by parts, mpmath Bessel quadrature in 2D) to 1e-12 of \\hat W_d(0).
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import sympy as sp

from kernelsym.analysis.exact import float_constants
from kernelsym.errors import KernelError
from kernelsym.kernel import Kernel
from kernelsym.symbols import q

TOL = 1e-12  # relative to \hat W_d(0): the quadrature is good to ~1e-15, so smaller values are noise
NODES = 32  # Gauss-Legendre nodes per sub-interval
PHASE = 16.0  # largest k * (sub-interval length): (e PHASE / 4 NODES)^(2 NODES) ~ 1e-30
DK = 0.05  # scan step in k; lobes are ~pi/R ~ 1.5 wide, the minima are then refined
BLOCK = 8.0  # the scan goes block by block in k, each with a quadrature rule resolving its largest k
_J0_TRAPEZOID = 64  # points per period of the J0 integral; exact to 1e-15 for x <= _J0_SPLIT
_J0_SPLIT = 20.0
_J0_TERMS = 10  # terms of the Hankel expansion, accurate to 1e-15 for x >= _J0_SPLIT


def _hankel_coefficients(n: int) -> np.ndarray:
    """a_k(0) of DLMF 10.17.1: a_k = a_{k-1} * (-(2k - 1)^2) / (8k), a_0 = 1."""
    a = [1.0]
    for k in range(1, n):
        a.append(a[-1] * -((2 * k - 1) ** 2) / (8 * k))
    return np.array(a)


_A = _hankel_coefficients(2 * _J0_TERMS)
_LEGENDRE = np.polynomial.legendre.leggauss(NODES)
_SINES = np.sin(2 * np.pi * np.arange(1, _J0_TRAPEZOID // 4) / _J0_TRAPEZOID)


def j0(x: np.ndarray) -> np.ndarray:
    """The Bessel function J_0(x) for x >= 0, absolute error ~1e-15.

    For x <= 20, the trapezoidal rule on J_0(x) = (1/2pi) \\int_0^{2pi} cos(x sin t) dt
    (spectrally accurate: its error is 2 J_N(x) for N points); beyond, the Hankel
    expansion (DLMF 10.17.3) J_0(x) ~ sqrt(2/(pi x)) (P cos(x - pi/4) - Q sin(x - pi/4)).
    """
    x = np.asarray(x, dtype=float)
    out = np.empty_like(x)
    small = x <= _J0_SPLIT
    xs = x[small]
    total = 2 + 2 * np.cos(xs)
    for s in _SINES:  # a loop, not an outer product, so that memory stays ~ x.size
        total += 4 * np.cos(s * xs)
    out[small] = total / _J0_TRAPEZOID
    xl = x[~small]
    inv2 = 1.0 / xl**2
    sign = (-1.0) ** np.arange(_J0_TERMS)
    p = np.polynomial.polynomial.polyval(inv2, sign * _A[0::2])
    qq = np.polynomial.polynomial.polyval(inv2, sign * _A[1::2]) / xl
    phase = xl - np.pi / 4
    out[~small] = np.sqrt(2 / (np.pi * xl)) * (p * np.cos(phase) - qq * np.sin(phase))
    return out


def _truncation(f, lo: float) -> float:
    """Where an infinite piece starting at ``lo`` has decayed: |w| (1 + q)^2 < 1e-20 max|w| beyond."""
    grid = lo + np.linspace(0.0, 128.0, 4097)
    with np.errstate(all="ignore"):
        size = np.abs(np.broadcast_to(f(grid), grid.shape)) * (1 + grid) ** 2
    for cut in lo + np.arange(1.0, 65.0, 0.5):
        if size[grid >= cut].max() < 1e-20 * size.max():
            return float(cut)
    raise KernelError("w decays too slowly for its Fourier transform to be scanned: "
                      "give a compact support or a kernel that decays like a Gaussian")


@cache  # functools.lru_cache without a bound
def _pieces(kernel: Kernel) -> tuple[tuple[float, float, object], ...]:
    """(lo, hi, numpy w) per piece; an infinite piece ends where w has decayed."""
    out = []
    for piece in kernel.pieces:
        f = sp.lambdify(q, float_constants(piece.expr), modules="numpy")
        lo = float(piece.lo)
        out.append((lo, _truncation(f, lo) if piece.hi == sp.oo else float(piece.hi), f))
    return tuple(out)


@cache
def _rule(kernel: Kernel, k_max: float) -> tuple[np.ndarray, np.ndarray]:
    """Nodes q_j and weights c_j w(q_j): \\int_0^R w f dq ~ sum c_j w(q_j) f(q_j) for |k| <= k_max."""
    x, c = _LEGENDRE
    nodes, weights = [], []
    for lo, hi, f in _pieces(kernel):
        cuts = np.linspace(lo, hi, max(1, math.ceil(k_max * (hi - lo) / PHASE)) + 1)
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            qj = (a + b) / 2 + (b - a) / 2 * x
            nodes.append(qj)
            values = np.asarray(np.broadcast_to(f(qj), qj.shape), dtype=float)  # a constant 2**64 is a Python int
            weights.append((b - a) / 2 * c * values)
    nodes, weights = np.concatenate(nodes), np.concatenate(weights)
    if not np.all(np.isfinite(weights)):
        raise KernelError(f"kernel {kernel.id!r}: w is not finite on its support, so it has no Fourier transform")
    return nodes, weights


def _values(rule: tuple[np.ndarray, np.ndarray], dim: int, k: np.ndarray) -> np.ndarray:
    """\\hat W_d at the (flat) wavenumbers k from a quadrature rule."""
    nodes, weights = rule
    out = np.empty(k.shape)
    step = max(1, 2**20 // nodes.size)  # bounded memory: k rows per block
    for start in range(0, k.size, step):
        kq = np.multiply.outer(k[start:start + step], nodes)
        if dim == 1:
            factor = 2 * np.cos(kq)
        elif dim == 2:
            factor = 2 * np.pi * nodes * j0(kq)
        else:
            factor = 4 * np.pi * nodes**2 * np.sinc(kq / np.pi)
        out[start:start + step] = factor @ weights
    return out


def _check_dim(dim: int) -> None:
    if dim not in (1, 2, 3):
        raise KernelError(f"dimension must be 1, 2 or 3, got {dim}")


def _bucket(k: float) -> float:
    """k rounded up to a multiple of BLOCK (at least BLOCK), so quadrature rules are reused."""
    return BLOCK * max(1, math.ceil(k / BLOCK - 1e-12))


def transform(kernel: Kernel, dim: int, k) -> np.ndarray:
    """The unnormalised transform \\hat W_d(k) of the bare shape w (module docstring), k >= 0.

    \\hat W_d(0) is the normalisation integral (Eq. 1); divide by it (or multiply by
    sigma_d) for the transform of the normalised kernel. Returns an array shaped like k.
    """
    _check_dim(dim)
    k = np.abs(np.asarray(k, dtype=float))
    if not np.all(np.isfinite(k)):
        raise KernelError("wavenumbers k must be finite numbers")
    return _values(_rule(kernel, _bucket(float(k.max(initial=0.0)))), dim, k.ravel()).reshape(k.shape)


def scan_range(kernel: Kernel) -> float:
    """k_max = 40 max(3, number of pieces) / R, rounded up to a multiple of 8: 64 for R = 2.

    Beyond it a compact kernel's transform is a power-law tail ~ k^-(p + 1) from the jumps
    of its p-th derivative, shallower than the lobes inside (checked for the catalogue in
    1D and 3D against the exact closed forms up to k = 1500). Infinite supports take R = 2.
    """
    return _bucket(40.0 * max(3, len(kernel.pieces)) / (float(kernel.support) if kernel.compact else 2.0))


def _scan(kernel: Kernel, dim: int, w0: float) -> tuple[np.ndarray, np.ndarray]:
    """\\hat W_d / \\hat W_d(0) on the grid k = 0, DK, ..., block by block up to :func:`scan_range`.

    An infinite support stops after a block in which the transform stayed within TOL of
    zero: a w that decays like a Gaussian has a transform decaying at least as fast.
    """
    ks, vs = [], []
    for lo in np.arange(0.0, scan_range(kernel), BLOCK):
        k = np.linspace(lo, lo + BLOCK, round(BLOCK / DK) + 1)[int(lo > 0):]  # blocks share their end points
        ks.append(k)
        vs.append(_values(_rule(kernel, lo + BLOCK), dim, k) / w0)
        if not kernel.compact and lo > 0 and np.abs(vs[-1]).max() <= TOL:
            break
    return np.concatenate(ks), np.concatenate(vs)


def _local_minima(v: np.ndarray) -> np.ndarray:
    """Interior grid indices of local minima: the deepest four and the first."""
    i = np.flatnonzero((v[1:-1] <= v[:-2]) & (v[1:-1] <= v[2:])) + 1
    return np.unique(np.concatenate([i[np.argsort(v[i], kind="stable")[:4]], i[:1]]))


def _refine(rule, dim: int, w0: float, centres: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Zoom on each bracket [c - DK, c + DK] five times, 33 points each (to ~5e-8 in k)."""
    offsets, half = np.linspace(-1.0, 1.0, 33), DK
    for _ in range(5):
        k = np.maximum(centres[:, None] + half * offsets, 0.0)
        v = _values(rule, dim, k.ravel()).reshape(k.shape) / w0
        rows, best = np.arange(k.shape[0]), np.argmin(v, axis=1)
        centres, values, half = k[rows, best], v[rows, best], half / 16.0
    return centres, values


@cache  # functools.lru_cache without a bound
def _sign(kernel: Kernel, dim: int) -> dict:
    _check_dim(dim)
    nodes, weights = rule = _rule(kernel, BLOCK)
    measure = (np.full_like(nodes, 2.0), 2 * np.pi * nodes, 4 * np.pi * nodes**2)[dim - 1]
    w0 = float(_values(rule, dim, np.zeros(1))[0])
    if abs(w0) <= 1e-10 * float(measure @ np.abs(weights)):
        raise KernelError(f"kernel {kernel.id!r}: its {dim}D transform vanishes at k = 0 (the normalisation "
                          "integral is 0), so its sign relative to W_hat(0) is undefined")
    grid, v = _scan(kernel, dim, w0)
    ks, vs = _refine(_rule(kernel, _bucket(grid[-1])), dim, w0, grid[_local_minima(v)])
    ks, vs = np.append(ks, grid), np.append(vs, v)
    vs = np.where(np.abs(vs) <= TOL, 0.0, vs)
    best = np.lexsort((ks, vs))[0]  # the least value; among ties (zeros) the first k
    return {"min": float(vs[best]), "nonnegative": bool(vs[best] >= -TOL), "k_min": float(ks[best]),
            "k_max": float(grid[-1]), "method": "quadrature", "tol": TOL, "w_hat_0": w0}


def fourier_sign(kernel: Kernel, dim: int) -> dict:
    """The sign of the kernel's ``dim``-D Fourier transform \\hat W_d (module docstring).

    A kernel with \\hat W_d < 0 for some k is prone to the pairing instability
    (Dehnen & Aly 2012). \\hat W_d / \\hat W_d(0) is scanned on 0 <= k <= ``k_max`` with
    step 0.05; its deepest four local minima and its first are then refined by five
    zooms of 33 points each (k to ~5e-8). Pure; cached per (kernel, dim).

    Returns
    -------
    dict
        A new dict each call, with

        - ``min``: the minimum over the scan of \\hat W_d(k) / \\hat W_d(0). Values within
          ``tol`` of zero (the quadrature is good to ~1e-15) are reported as 0.0. As
          \\hat W_d -> 0 for k -> oo, the infimum over all k >= 0 is min(``min``, 0): a
          positive transform reports its small tail value, usually at ``k_max``.
        - ``nonnegative``: ``min >= -tol``. A transform that only touches zero, like the
          M4 B-spline's sinc^4(k/2) in 1D at k = 2 pi m, is non-negative.
        - ``k_min``: where the minimum sits; among zeros the first k within ``tol`` of
          zero (for M4 in 1D: 2 pi, to within the band |k - 2 pi| < 2 pi tol^(1/4)).
        - ``k_max``: the end of the scan, :func:`scan_range`; an infinite support stops
          earlier once the transform has decayed below ``tol`` (24 for the Gaussian).
        - ``method``: "quadrature" (double-precision Gauss-Legendre); ``tol``: 1e-12,
          relative to \\hat W_d(0); ``w_hat_0``: \\hat W_d(0), the normalisation integral.

    Raises
    ------
    KernelError
        For ``dim`` not 1, 2 or 3, when \\hat W_d(0) = 0 (the super-Gaussian in 3D), or
        when w is not finite or decays too slowly (slower than ~1e-20 by q = 64).
    """
    return dict(_sign(kernel, dim))
