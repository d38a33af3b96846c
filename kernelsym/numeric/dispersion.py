"""The linear dispersion relation of the solver's own SPH scheme on a lattice (pairing / clumping stability).

The scheme (the one :mod:`sph.solver` integrates): fixed h, summation density with the self term (Eq. 13),
the symmetric momentum equation (Eq. 14) with A_ij = p_i/rho_i^2 + p_j/rho_j^2, no viscosity, and the
energy equation de_i/dt = 1/2 sum_j m_j A_ij v_ij . grad_i W_ij, which to first order is
de_i/dt = (p/rho^2) drho_i/dt: the perturbations are adiabatic, delta p = c^2 delta rho with
c^2 = gamma p / rho and rho = m sum_l W(x_l) the *lattice* density (not the continuum one).

Particles sit on the lattice x_l = d l, l in Z^D (spacing d, h = alpha d), all of mass m, and are displaced
by xi_j = xi exp(i k . x_j). Linearising Eqs. (13)-(14) (the zeroth-order force sum_l grad W(x_l) vanishes by
symmetry, and so does delta P_i sum_l grad W(x_l)) gives a_i = -D(k) xi_i with (docs/stability.md)

.. math::

    \\frac{D(k)}{p/\\rho} = (\\gamma - 2)\\,\\frac{S_1 S_1^T}{S_0^2} + 2\\,\\frac{S_2}{S_0},
    \\qquad S_0 = \\sum_l W(x_l), \\quad S_1 = \\sum_{l \\ne 0} \\nabla W(x_l) \\sin(k \\cdot x_l),
    \\quad S_2 = \\sum_{l \\ne 0} H(x_l) (1 - \\cos k \\cdot x_l),

with H = W'' r^ r^T + (W'/r)(I - r^ r^T) the Hessian of W(|x|). The eigenvalues of D are omega^2; this module
reports them as ``ratio = omega^2 / (c^2 k^2)``, which is 1 for sound waves in the continuum. In 1D,
D = (p/rho) [(gamma - 2) (S_1/S_0)^2 + 2 S_2/S_0] with S_1 = 2 sum_{l>=1} W'(ld) sin(kld) and
S_2 = 2 sum_{l>=1} W''(ld) (1 - cos kld). The ratio depends on the kernel's shape only (a factor in W
cancels), on alpha, gamma and k d.

Long waves (k -> 0 at fixed alpha): ratio -> [(gamma - 2) mu_1^2 + 2 mu_2] / gamma with the lattice moments
mu_1 = -sum_l (x_l . e)(grad W . e) / S_0 and mu_2 = sum_l e^T H e (x_l . e)^2 / (2 S_0), both 1 for the
integrals (by parts) when W and W' vanish at the support; in 1D mu_1 = 1 + dlnM/dln(alpha) with M = M(0, alpha)
of criterion 1 (Eq. 6), so the long-wave ratio is 1 exactly where M does not vary with alpha. A kernel whose
W' does not vanish at the support edge (Quadric 2: w'(2) = -3/8) keeps mu_2 -> -1/2 as alpha -> oo: its
long-wave ratio tends to (gamma - 3)/gamma < 0, never to 1.

Other lattices (:mod:`kernelsym.numeric.lattices`: line, square, hex, sc, bcc, fcc, one particle per unit
volume so d = (volume per particle)^(1/D)): the same D(k), the sums over that lattice's vectors x_l (every
Bravais lattice is symmetric under x -> -x, so the zeroth-order force vanishes there too), at any wave
vector k: :func:`lattice_modes` (callables of q) and :func:`modes` (a kernel) return :class:`Modes`, all D
branches with their eigenvectors; :func:`dispersion` is the relation along one line of the square / cubic
lattice. 1 - cos(k . x) is computed as 2 sin^2(k . x / 2), so the ratio keeps its accuracy as k -> 0.

Lattice points at a knot or at the support edge: where a lattice point lies exactly (relative 1e-12) on a knot
of the pieces or on q = R, W' and W'' are the mean of the two one-sided limits (evaluated at q (1 -+ 1e-9)).
That is the response of the solver to a displacement of either sign, averaged; where W' itself jumps there
(the force is discontinuous, e.g. Quadric 2 at alpha = 1, 1.5, 2, ...) the linearisation does not exist and
the (alpha, q) pair is listed in ``singular`` so that no one mistakes the mean for a derivative.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache as _lru_cache

import numpy as np

from kernelsym.errors import KernelError

__all__ = ["Dispersion", "Modes", "Ratio", "K_D", "dispersion", "lattice_modes", "modes", "ratio_from_derivatives",
           "bisected_runs", "bisected_runs_together", "refined_intervals", "unstable_intervals", "zone", "zones",
           "Zone", "UndefinedRelation"]

K_D = np.pi * np.arange(1, 257) / 256
"""The default wavenumbers k d = pi j / 256, j = 1..256 (k d = pi: neighbours move in antiphase)."""

STABLE_TOL = 1e-9
"""|ratio| below this is round-off of the lattice sums (relative 1e-16 of sum |W''| over k^2 >= (pi/256)^2)."""

_AT_KNOT = 1e-12
_SIDE = 1e-9
_MAX_REACH = {1: 4096.0, 2: 96.0, 3: 24.0}


@dataclass(frozen=True)
class Ratio:
    """omega^2 / (c^2 k^2) at each k d: the longitudinal branch, and in 2D/3D the lowest transverse one.

    The longitudinal branch is the eigenvector of D(k) closest to k (exactly k along a lattice axis).

    ``long_wave`` is the k -> 0 limit of the longitudinal ratio (the lattice moments, see the module
    docstring); ``singular`` lists the q = r/h of lattice points on a knot where w' jumps.
    """

    longitudinal: np.ndarray
    transverse: np.ndarray | None
    long_wave: float
    singular: tuple[float, ...] = ()

    def minimum(self) -> tuple[float, int]:
        """(min longitudinal ratio, index of k d where it occurs)."""
        i = int(np.argmin(self.longitudinal))
        return float(self.longitudinal[i]), i


@dataclass(frozen=True)
class Dispersion:
    """The relation for one kernel, dimension and alpha (pinned JSON keys in :meth:`to_json`)."""

    kernel: str
    name: str
    dim: int
    alpha: float
    gamma: float
    direction: tuple[float, ...]
    k_d: np.ndarray = field(repr=False)
    ratio: np.ndarray = field(repr=False)
    transverse: np.ndarray | None = field(repr=False)
    min_ratio: float
    k_d_at_min: float
    long_wave: float
    singular: tuple[float, ...] = ()

    @property
    def stable(self) -> bool:
        """omega^2 >= 0 on the longitudinal branch at every k d (to round-off, :data:`STABLE_TOL`)."""
        return self.min_ratio >= -STABLE_TOL

    @property
    def min_transverse(self) -> float | None:
        """The lowest transverse ratio (2D/3D), None in 1D."""
        return None if self.transverse is None else float(np.min(self.transverse))

    def to_json(self) -> dict:
        data = {"kernel": self.kernel, "name": self.name, "dim": self.dim, "alpha": self.alpha, "gamma": self.gamma,
                "k_d": [float(x) for x in self.k_d], "ratio": [float(x) for x in self.ratio],
                "min_ratio": self.min_ratio, "k_d_at_min": self.k_d_at_min, "stable": self.stable,
                "long_wave_ratio": self.long_wave, "singular_q": list(self.singular)}
        if self.dim > 1:
            data["transverse"] = [float(x) for x in self.transverse]
            data["min_transverse"] = self.min_transverse
            data["direction"] = list(self.direction)
        return data


def _direction(direction, dim: int) -> np.ndarray:
    """The unit direction (default the x axis), normalised safely (:func:`.lattices.unit_direction`)."""
    from kernelsym.numeric.lattices import unit_direction

    if direction is None:
        e = np.zeros(dim)
        e[0] = 1.0
        return e
    return unit_direction(direction, dim)


def _points(reach: float, dim: int) -> np.ndarray:
    """The lattice vectors l != 0 with |l| <= reach (units of d), one per row (deterministic order)."""
    n = math.floor(reach * (1 + _AT_KNOT))
    axis = np.arange(-n, n + 1, dtype=float)
    grid = np.stack([g.ravel() for g in np.meshgrid(*[axis] * dim, indexing="ij")], axis=-1)
    r2 = np.sum(grid**2, axis=1)
    keep = (r2 > 0) & (r2 <= (reach * (1 + _AT_KNOT)) ** 2)
    return grid[keep]


def _one_sided(f, qk: np.ndarray, side: int) -> np.ndarray:
    """lim f(q) as q -> qk from one side (side = -1 or +1), taken at qk (1 + side 1e-9).

    Refused (KernelError) where the limit does not exist: the differences between the values at the relative
    offsets 1e-3, 1e-6 and 1e-9 do not shrink (a finite one-sided limit of a smooth piece makes them shrink
    1000-fold; w'' ~ (R - q)^(-1/2) makes them grow).
    """
    near, mid, far = (np.asarray(f(qk * (1 + side * t)), dtype=float) for t in (_SIDE, 1e-6, 1e-3))
    d_near, d_far = np.abs(near - mid), np.abs(mid - far)
    bad = ~np.isfinite(near) | ((d_near > 0.01 * d_far) & (d_near > 1e-8 * (1.0 + np.abs(mid))))
    if np.any(bad):
        q0 = float(qk[bad][0])
        raise KernelError(f"the kernel has no {'left' if side < 0 else 'right'} limit of W' or W'' at q = {q0:.6g} "
                          "(it diverges there) and a lattice point sits there: the dispersion relation needs W' and "
                          "W'' at every lattice point; choose another alpha")
    return near


def _evaluate(f, q: np.ndarray, knots: np.ndarray) -> np.ndarray:
    """f(q), with the mean of the one-sided limits where q sits on a knot (module docstring)."""
    values = np.asarray(f(q), dtype=float)
    if knots.size:
        on = np.any(np.abs(q[:, None] - knots[None, :]) <= _AT_KNOT * knots[None, :], axis=1)
        if np.any(on):
            qk = q[on]
            values = values.copy()
            values[on] = 0.5 * (_one_sided(f, qk, -1) + _one_sided(f, qk, +1))
    return values


def _singular(dw, q: np.ndarray, knots: np.ndarray) -> tuple[float, ...]:
    """The knots hit by lattice points where w' jumps (relative jump > 1e-6 of max|w'| there)."""
    hit = [k for k in knots if np.any(np.abs(q - k) <= _AT_KNOT * k)]
    if not hit:
        return ()
    hit = np.array(hit)
    left, right = np.asarray(dw(hit * (1 - _SIDE)), float), np.asarray(dw(hit * (1 + _SIDE)), float)
    scale = max(float(np.max(np.abs(dw(np.linspace(0, float(hit.max()), 257))))), 1e-300)
    return tuple(float(k) for k, a, b in zip(hit, left, right, strict=True) if abs(a - b) > 1e-6 * scale)


def ratio_from_derivatives(dw, d2w, support: float, alpha: float, dim: int, k_d, gamma: float, w=None,
                           direction=None, knots=(), q_cut: float | None = None) -> Ratio:
    """omega^2 / (c^2 k^2) of the scheme on a D-dimensional lattice (module docstring) from callables of q.

    Parameters
    ----------
    dw, d2w : callables, numpy array of q = r/h >= 0 -> array
        w'(q) and w''(q) of the kernel (any constant factor: it cancels when ``w`` is given).
    support : float
        R (math.inf for an infinite kernel: then ``w`` or ``dw`` must decay, see
        :func:`kernelsym.numeric.lattice.cutoff`).
    alpha : float
        h / d > 0.
    dim : 1, 2 or 3
        Square / cubic lattice.
    k_d : array
        Wavenumbers times d, in (0, pi] along ``direction`` (default the x axis).
    gamma : float
        Adiabatic index (c^2 = gamma p / rho).
    w : callable, optional
        w(q); the density is then the lattice sum m sum_l W(x_l). Without it the density is taken as
        the continuum one, m / d^D, which assumes ``dw``, ``d2w`` belong to a kernel normalised in ``dim`` D.
    knots : sequence of float
        Interior knots of the pieces (the support edge is added): lattice points there take the mean of the
        one-sided limits.
    q_cut : float, optional
        For an infinite kernel, the q up to which the lattice is summed (default: where |w| (or |w'|) falls
        below 1e-17 of its maximum, :func:`kernelsym.numeric.lattice.cutoff`, sampled anew on every call).
    """
    k_d = np.asarray(k_d, dtype=float).ravel()
    if not (k_d.size and np.all(np.isfinite(k_d)) and np.all(k_d > 0)):
        raise KernelError("k d must be positive finite numbers")
    if dim not in (1, 2, 3):
        raise KernelError(f"dim must be 1, 2 or 3, got {dim!r}")
    e = _direction(direction, dim)
    t = _terms(dw, d2w, support, alpha, dim, gamma, w, knots, q_cut, lambda reach: _points(reach, dim))
    return _ratios(t.x, t.r, t.w1, t.w2, t.s0, k_d, e, gamma, t.singular)


@dataclass(frozen=True, eq=False)
class _Terms:
    """The kernel's part of the lattice sums at one alpha: points x (P, D), |x|, W'(|x|), W''(|x|) (units of
    d, h = alpha d), S_0 = sum_l W(x_l) (1 without ``w``), the singular knots, and how many points lie
    strictly inside the support (0: the particles do not interact)."""

    x: np.ndarray
    r: np.ndarray
    w1: np.ndarray
    w2: np.ndarray
    s0: float
    singular: tuple[float, ...]
    inside: int


def _terms(dw, d2w, support, alpha, dim, gamma, w, knots, q_cut, points) -> _Terms:
    """Validate and evaluate the kernel at the lattice points ``points(reach)`` (module docstring)."""
    if not (isinstance(alpha, (int, float)) and math.isfinite(alpha) and alpha > 0):
        raise KernelError(f"alpha = h/d must be a positive number, got {alpha!r}")
    if dim not in (1, 2, 3):
        raise KernelError(f"dim must be 1, 2 or 3, got {dim!r}")
    if not (isinstance(gamma, (int, float)) and math.isfinite(gamma) and gamma > 1):
        raise KernelError(f"gamma must be a number > 1, got {gamma!r}")
    alpha = float(alpha)
    if math.isfinite(support):
        q_cut = float(support)
    elif q_cut is None:
        from kernelsym.numeric.lattice import cutoff

        q_cut = cutoff(lambda x: float(np.asarray((w or dw)(np.array([x])))[0]), support, "the kernel")
    reach = q_cut * alpha
    if reach > _MAX_REACH[dim]:
        raise KernelError(f"the kernel reaches {reach:g} particle spacings at alpha = {alpha:g}: too far for a "
                          f"{dim}D lattice sum (at most {_MAX_REACH[dim]:g}); use a smaller alpha")
    edges = np.array(sorted({float(k) for k in knots if 0 < float(k) < q_cut} |
                            ({q_cut} if math.isfinite(support) else set())))
    x = points(reach)
    r = np.sqrt(np.sum(x**2, axis=1))
    q = r / alpha
    w1 = _evaluate(dw, q, edges) / alpha ** (dim + 1)
    w2 = _evaluate(d2w, q, edges) / alpha ** (dim + 2)
    bad = ~(np.isfinite(w1) & np.isfinite(w2))
    if np.any(bad):
        raise KernelError(f"the kernel has no finite W' and W'' at q = {q[bad][0]:.6g} (a lattice point at alpha = "
                          f"{alpha:g}): the dispersion relation needs both there")
    if w is None:
        s0 = 1.0
    else:
        s0 = (float(np.asarray(w(np.zeros(1)), float)[0]) + float(np.sum(_evaluate(w, q, edges)))) / alpha**dim
        if not (math.isfinite(s0) and s0 > 0):
            raise KernelError(f"the lattice density sum_l W(x_l) is {s0:g} at alpha = {alpha:g}: it must be "
                              "positive (is the kernel positive near q = 0?)")
    inside = int(np.sum(q < support * (1 - _AT_KNOT))) if math.isfinite(support) else int(q.size)
    return _Terms(x, r, w1, w2, s0, _singular(dw, q, edges), inside)


def _ratios(x, r, w1, w2, s0, k_d, e, gamma, singular) -> Ratio:
    """The eigen-decomposition of D(k) / (c^2 k^2) along e (see the module docstring)."""
    dim = x.shape[1]
    u = x / r[:, None]
    grad = w1[:, None] * u
    phase = np.outer(k_d, x @ e)  # (k, points)
    s1 = np.sin(phase) @ grad / s0  # (k, dim)
    c1 = (1.0 - np.cos(phase)) / s0
    xe = x @ e
    if dim == 1:
        s2 = c1 @ w2
        ratio = ((gamma - 2.0) * s1[:, 0] ** 2 + 2.0 * s2) / (gamma * k_d**2)
        mu1 = -float(np.sum(xe * grad[:, 0])) / s0
        mu2 = float(np.sum(w2 * xe**2)) / (2.0 * s0)
        return Ratio(ratio, None, ((gamma - 2.0) * mu1**2 + 2.0 * mu2) / gamma, singular)
    w1r = w1 / r
    # Hessian of W(|x|) at each point: W'' u u^T + (W'/r)(I - u u^T)
    hess = (w2 - w1r)[:, None, None] * u[:, :, None] * u[:, None, :] + w1r[:, None, None] * np.eye(dim)[None]
    s2 = np.einsum("kp,pab->kab", c1, hess)
    d = (gamma - 2.0) * s1[:, :, None] * s1[:, None, :] + 2.0 * s2
    values, vectors = np.linalg.eigh(d)
    along = np.abs(np.einsum("kai,a->ki", vectors, e))
    lon = np.argmax(along, axis=1)
    rows = np.arange(k_d.size)
    longitudinal = values[rows, lon]
    others = np.where(np.arange(dim)[None, :] == lon[:, None], np.inf, values)
    scale = gamma * k_d**2
    mu1 = -float(np.sum(xe * (grad @ e))) / s0
    mu2 = float(np.einsum("p,pab,a,b->", xe**2, hess, e, e)) / (2.0 * s0)
    return Ratio(longitudinal / scale, others.min(axis=1) / scale, ((gamma - 2.0) * mu1**2 + 2.0 * mu2) / gamma,
                 singular)


@dataclass(frozen=True)
class Modes:
    """The eigenmodes of D(k) at wave vectors k on a lattice (:func:`lattice_modes`).

    ``k`` (n, D) in units of 1/d; ``ratio`` (n, D) omega^2 / (c^2 |k|^2), ascending per row; ``vectors``
    (n, D, D) the unit eigenvectors as columns (``vectors[i, :, j]`` belongs to ``ratio[i, j]``);
    ``longitudinal`` (n,) the index of the branch whose eigenvector is most nearly along k (the others are
    transverse); ``singular`` the q of lattice points on a knot where w' jumps (no linearisation there);
    ``inside`` the number of lattice points strictly inside the support (0: no neighbour, no relation).
    """

    k: np.ndarray
    ratio: np.ndarray
    vectors: np.ndarray
    longitudinal: np.ndarray
    singular: tuple[float, ...] = ()
    inside: int = 0

    @property
    def longitudinal_ratio(self) -> np.ndarray:
        """(n,) the longitudinal branch's ratio."""
        return self.ratio[np.arange(self.ratio.shape[0]), self.longitudinal]

    @property
    def transverse_ratio(self) -> np.ndarray:
        """(n,) the lowest transverse ratio (+inf in 1D: there is none)."""
        others = np.where(np.arange(self.ratio.shape[1])[None, :] == self.longitudinal[:, None], np.inf, self.ratio)
        return others.min(axis=1)


_CHUNK = 512  # wave vectors per block of the phase matrix (k . x_l): blocks of 512 x P doubles


@_lru_cache(maxsize=4)
def _triu(dim: int) -> tuple[np.ndarray, np.ndarray]:
    """The upper triangle's (rows, cols) of a dim x dim matrix (cached: called in the search's inner loop)."""
    return np.triu_indices(dim)


def _sum_parts(t: _Terms):
    """(x, grad, hess) of the lattice sums over half the points: every Bravais lattice holds -x_l with x_l and
    both terms are even under x -> -x (grad W sin and H (1 - cos)), so the points whose first non-zero
    coordinate is positive are kept with weight 2. grad W(x_l) (P/2, D) and the Hessian's upper triangle
    (P/2, D(D+1)/2), divided by S_0."""
    dim = t.x.shape[1]
    first = t.x[np.arange(t.x.shape[0]), np.argmax(np.abs(t.x) > 1e-12 * (1 + t.r[:, None]), axis=1)]
    half = first > 0
    x, r, w1, w2 = t.x[half], t.r[half], t.w1[half], t.w2[half]
    u = x / r[:, None]
    grad = 2.0 * w1[:, None] * u / t.s0
    w1r = w1 / r
    hess = (w2 - w1r)[:, None, None] * u[:, :, None] * u[:, None, :] + w1r[:, None, None] * np.eye(dim)[None]
    rows, cols = _triu(dim)
    return np.ascontiguousarray(x), np.asfortranarray(grad), np.asfortranarray(2.0 * hess[:, rows, cols] / t.s0)


def _columns(m: np.ndarray, cols: np.ndarray, out: np.ndarray) -> None:
    """out = m @ cols as one matrix-vector product per column: BLAS's threaded matrix-matrix product with so few
    columns is up to 30 times slower on a loaded machine (measured: 15 ms against 0.5 ms for 312 x 257 x 12)."""
    for j in range(cols.shape[1]):
        out[:, j] = m @ cols[:, j]


def _sums(parts, k: np.ndarray, s1: np.ndarray, s2u: np.ndarray) -> None:
    """S_1 and the upper triangle of S_2 (both / S_0) at the wave vectors k (n, D), into s1 (n, D) and s2u
    (n, D(D+1)/2): matrix products over the lattice points, _CHUNK rows at a time.

    With s, c = sin, cos of half the phase: sin(k . x) = 2 s c and 1 - cos(k . x) = 2 s^2, exact to round-off
    also as |k| -> 0 (the long-wave limit)."""
    x, grad, hess = parts
    for i in range(0, k.shape[0], _CHUNK):
        half = 0.5 * (k[i:i + _CHUNK] @ x.T)
        s, c = np.sin(half), np.cos(half)
        _columns(2.0 * s * c, grad, s1[i:i + _CHUNK])
        _columns(2.0 * s * s, hess, s2u[i:i + _CHUNK])


def _matrices(s1: np.ndarray, s2u: np.ndarray, k: np.ndarray, gamma: float) -> np.ndarray:
    """D(k) / (c^2 |k|^2) (n, D, D) from the sums (row by row: the same bits in any batch)."""
    rows, cols = _triu(s1.shape[1])
    d = (gamma - 2.0) * s1[:, :, None] * s1[:, None, :]
    d[:, rows, cols] += 2.0 * s2u
    d[:, cols, rows] = d[:, rows, cols]
    return d / (gamma * np.sum(k**2, axis=1))[:, None, None]


def _scaled_matrix(parts, k: np.ndarray, gamma: float) -> np.ndarray:
    """D(k) / (c^2 |k|^2) (n, D, D) for wave vectors k (n, D): matrix products over the lattice points
    (:func:`_sums`, :func:`_matrices`)."""
    return _scaled_blocks([parts], k, ((0, k.shape[0]),), gamma)


def _scaled_blocks(parts: list, k: np.ndarray, blocks, gamma: float, line: np.ndarray | None = None) -> np.ndarray:
    """:func:`_scaled_matrix` for the blocks of several zones' rows (``blocks``: (zone, rows) in row order).

    The sums over the points (BLAS, whose last bit depends on the call's shape) run per block on a fresh copy
    of exactly the block's rows, so each zone's numbers are those of that zone alone; the matrices are then
    formed for all rows at once. ``line`` (1D only): the longest zone's points when every zone's points are a
    prefix of them; the phases k x_l (one product each: exact in any batch), their sines and cosines are then
    formed for all rows at once, and only the two matrix-vector products run per block."""
    n, dim = k.shape
    s1, s2u = np.empty((n, dim)), np.empty((n, dim * (dim + 1) // 2))
    batched = line is not None and all(rows <= _CHUNK for _, rows in blocks)
    if batched:
        half = 0.5 * (k @ line.T)
        s, c = np.sin(half), np.cos(half)
        sc, ss = 2.0 * s * c, 2.0 * s * s
    lo = 0
    for z, rows in blocks:
        if rows and batched:
            _, grad, hess = parts[z]
            p = grad.shape[0]
            s1[lo:lo + rows, 0] = sc[lo:lo + rows, :p].copy() @ grad[:, 0]
            s2u[lo:lo + rows, 0] = ss[lo:lo + rows, :p].copy() @ hess[:, 0]
        elif rows:
            _sums(parts[z], k[lo:lo + rows].copy(), s1[lo:lo + rows], s2u[lo:lo + rows])
        lo += rows
    return _matrices(s1, s2u, k, gamma)


def _decompose(m: np.ndarray, k: np.ndarray):
    """(ratio, vectors, longitudinal) of the scaled matrices m at k."""
    values, vectors = np.linalg.eigh(m)
    khat = k / np.linalg.norm(k, axis=1)[:, None]
    lon = np.argmax(np.abs(np.einsum("nai,na->ni", vectors, khat)), axis=1)
    return values, vectors, lon


def _wave_vectors(k, dim: int) -> np.ndarray:
    k = np.asarray(k, dtype=float)
    if k.ndim == 1 and dim == 1:
        k = k[:, None]
    k = np.atleast_2d(k)
    if k.shape[1] != dim or k.shape[0] == 0:
        raise KernelError(f"k must be wave vectors of {dim} components (an array n x {dim}), got shape {k.shape}")
    if not np.all(np.isfinite(k)):
        raise KernelError("k must be finite wave vectors")
    if np.any(np.sum(k**2, axis=1) == 0):
        raise KernelError("k must be non-zero wave vectors (omega^2/(c^2 k^2) is a limit at k = 0)")
    return k


def lattice_modes(dw, d2w, support: float, alpha: float, lattice, k, gamma: float, w=None, knots=(),
                  q_cut: float | None = None) -> Modes:
    """The modes of the scheme on ``lattice`` (a :class:`~kernelsym.numeric.lattices.Lattice`) at the wave
    vectors k (n, D), in units of 1/d, from callables of q: the linearisation of
    :func:`ratio_from_derivatives` (module docstring), the sums running over that lattice's points.

    The arguments are those of :func:`ratio_from_derivatives`; d = (volume per particle)^(1/D).
    """
    k = _wave_vectors(k, lattice.dim)
    t = _terms(dw, d2w, support, alpha, lattice.dim, gamma, w, knots, q_cut, lattice.points)
    ratio, vectors, lon = _decompose(_scaled_matrix(_sum_parts(t), k, float(gamma)), k)
    return Modes(k, ratio, vectors, lon, t.singular, t.inside)


def _numeric_for(kernel, dim: int):
    from kernelsym.numeric.codegen import numeric

    nk = kernel if hasattr(kernel, "dw_array") else numeric(kernel, dim)
    if nk.dim != dim:
        raise KernelError(f"{nk.kernel_id}: its numeric kernel is normalised in {nk.dim}D, the lattice is {dim}D")
    return nk


def _lattice(lattice, dim: int | None = None):
    from kernelsym.numeric.lattices import Lattice, get

    if isinstance(lattice, Lattice):
        if dim is not None and lattice.dim != dim:
            raise KernelError(f"lattice {lattice.name!r} is {lattice.dim}D, not {dim}D")
        return lattice
    if dim is None:
        raise KernelError(f"give a Lattice, or a lattice name with dim, not {lattice!r}")
    return get(lattice, dim)


def modes(kernel, alpha: float, lattice, k, gamma: float = 1.4) -> Modes:
    """:func:`lattice_modes` of ``kernel`` (a Kernel or its NumericKernel of the lattice's dimension)."""
    lat = _lattice(lattice, getattr(kernel, "dim", None) if hasattr(kernel, "dw_array") else None)
    nk = _numeric_for(kernel, lat.dim)
    try:
        return lattice_modes(nk.dw_array, nk.d2w_array, nk.support, alpha, lat, k, gamma, w=nk.w_array,
                             knots=nk.knots, q_cut=_q_cut(nk))
    except KernelError as exc:
        raise KernelError(f"{nk.kernel_id}: {exc}") from None


_Q_CUT: dict[str, float] = {}


def _q_cut(nk) -> float:
    """The lattice-sum radius of a numeric kernel (its support, or :func:`lattice.cutoff`), once per kernel."""
    if math.isfinite(nk.support):
        return nk.support
    if nk.module_path not in _Q_CUT:
        from kernelsym.numeric.lattice import cutoff

        _Q_CUT[nk.module_path] = cutoff(nk.w, nk.support, nk.kernel_id)
    return _Q_CUT[nk.module_path]


def dispersion(kernel, alpha: float, dim: int = 1, gamma: float = 1.4, direction=None, k_d=None) -> Dispersion:
    """The dispersion relation of ``kernel`` (a Kernel or its NumericKernel) on the D-lattice at h = alpha d.

    Evaluated from the generated numeric kernel (:func:`kernelsym.numeric.codegen.numeric`, normalised in
    ``dim`` D: the normalisation cancels, but a kernel that cannot be normalised there is refused).
    """
    from kernelsym.numeric.codegen import numeric

    if dim not in (1, 2, 3):
        raise KernelError(f"dim must be 1, 2 or 3, got {dim!r}")
    nk = kernel if hasattr(kernel, "dw_array") else numeric(kernel, dim)
    k_d = K_D if k_d is None else np.asarray(k_d, dtype=float)
    try:
        res = ratio_from_derivatives(nk.dw_array, nk.d2w_array, nk.support, alpha, dim, k_d, gamma, w=nk.w_array,
                                     direction=direction, knots=nk.knots, q_cut=_q_cut(nk))
    except KernelError as exc:
        raise KernelError(f"{nk.kernel_id}: {exc}") from None
    low, i = res.minimum()
    e = _direction(direction, dim)
    return Dispersion(nk.kernel_id, nk.name, dim, float(alpha), float(gamma), tuple(float(c) for c in e), k_d,
                      res.longitudinal, res.transverse, low, float(k_d[i]), res.long_wave, res.singular)


def unstable_intervals(alphas, min_ratios) -> list[list[float]]:
    """The runs of consecutive grid alphas with min_ratio < 0, as [first, last] (grid resolution).

    Pass +1/-1 for stable/unstable to apply :data:`STABLE_TOL` (what the CLI does)."""
    runs, start, prev = [], None, None
    for a, m in zip(alphas, min_ratios, strict=True):
        if m < 0 and start is None:
            start = a
        if m >= 0 and start is not None:
            runs.append([start, prev])
            start = None
        prev = a
    if start is not None:
        runs.append([start, prev])
    return runs


def refined_intervals(kernel, alphas, stable, dim: int = 1, gamma: float = 1.4, direction=None,
                      tol: float = 1e-4) -> list[list[float]]:
    """The unstable runs of the grid with each inner edge bisected to ``tol`` in alpha.

    ``stable`` holds the grid's verdicts. An edge between a stable grid value a_s and an unstable one a_u
    is bisected; the interval then starts (ends) at the unstable end of the last bracket, within ``tol`` of
    the sign change. An edge at the end of the grid stays there. Assumes one sign change between
    neighbouring grid values (an island narrower than the grid step is not seen).
    """
    return bisected_runs(lambda a: not dispersion(kernel, a, dim, gamma, direction).stable, list(alphas),
                         [not s for s in stable], tol)


def bisected_runs(bad, alphas: list[float], flags, tol: float = 1e-4) -> list[list[float]]:
    """The runs of grid alphas where ``flags`` is true, each inner edge bisected to ``tol`` with ``bad(alpha)``
    (true on the runs' side); the edges are the run's ends of the last brackets (:func:`refined_intervals`)."""
    return bisected_runs_together(lambda values: [bad(a) for a in values], alphas, flags, tol)


def bisected_runs_together(bad_all, alphas: list[float], flags, tol: float = 1e-4) -> list[list[float]]:
    """:func:`bisected_runs` with all edges bisected side by side: ``bad_all(alphas)`` answers one midpoint of
    every edge still open per round (e.g. one :func:`zones` call). The same brackets and edges: each edge's
    bisection sees the same answers, only asked in another order."""
    alphas = list(alphas)
    runs, edges = [], []  # edges: [run, side, good, worse]
    for lo, hi in unstable_intervals(alphas, [-1.0 if f else 1.0 for f in flags]):
        i, j = alphas.index(lo), alphas.index(hi)
        runs.append([lo, hi])
        if i > 0:
            edges.append([len(runs) - 1, 0, alphas[i - 1], lo])
        if j + 1 < len(alphas):
            edges.append([len(runs) - 1, 1, alphas[j + 1], hi])
    while True:
        open_ = [e for e in edges if abs(e[3] - e[2]) > tol]
        if not open_:
            break
        mids = [round(0.5 * (e[2] + e[3]), 12) for e in open_]
        for e, mid, worse in zip(open_, mids, bad_all(mids), strict=True):
            e[3 if worse else 2] = mid
    for run, side, _, worse in edges:
        runs[run][side] = worse
    return runs


# -- the whole Brillouin zone --------------------------------------------------------------------------------

class UndefinedRelation(KernelError):
    """The relation does not exist at this alpha: a lattice point where W' jumps, or no neighbour inside the
    support (the particles do not interact). Never a verdict; ``reason`` says which."""

    def __init__(self, message: str, reason: str):
        super().__init__(message)
        self.reason = reason


SCAN_PER_REACH = 4
"""The scan's grid spacing dk (1/d) satisfies dk reach <= pi/4: the fastest term of the lattice sums,
cos(k . x_l) with |x_l| <= reach (the kernel's effective reach), turns by at most pi/4 between grid points."""
_SCAN_MIN = {1: 512, 2: 32, 3: 16}      # DFT points per axis, at least (1D: k d = pi j / 256 as before)
_SCAN_MAX = {1: 1 << 16, 2: 1024, 3: 128}  # ... at most (3D: 128^3 / 2 complex numbers per sum)
_SCAN_SIZES = {dim: np.array(sorted(n for n in {2**i * f for i in range(3, 17) for f in (1, 3)}
                                    if _SCAN_MIN[dim] <= n <= _SCAN_MAX[dim])) for dim in _SCAN_MIN}
"""The DFT sizes used (powers of 2 and 3 x powers of 2): a few sizes, so the wedge's samples are cached."""
_REACH_LEVEL = 1e-4
_SEARCH_LEVEL = 1e-10
_STARTS = 2
_LONG_WAVE = 1e-6
_REFINE_MARGIN = 0.05
BRANCHES = ("longitudinal", "transverse")


@dataclass(frozen=True)
class Zone:
    """The most unstable modes of the scheme over the whole first Brillouin zone of one lattice (:func:`zone`).

    ``min_ratio`` is the lowest omega^2/(c^2 |k|^2) of any branch, at ``k_at_min`` (1/d, in the irreducible
    wedge; the long-wave limit along it when ``long_wave_at_min``) on ``branch_at_min``; ``min_longitudinal``
    and ``min_transverse`` the lowest of each kind (``pairs``: the longitudinal one < -1e-9, the particles
    clump; ``shear_unstable``: a transverse one < -1e-9, the lattice shears). ``fastest_growth`` is the mode
    with the largest growth rate sigma = c |k| sqrt(-ratio) (it maximises -ratio (k d)^2, not -ratio):
    ``{"sigma", "k", "branch", "ratio"}`` with sigma in units of c/d, or None when nothing grows.
    """

    kernel: str
    name: str
    dim: int
    lattice: str
    alpha: float
    gamma: float
    neighbours: float | None
    min_ratio: float
    k_at_min: tuple[float, ...]
    branch_at_min: str
    long_wave_at_min: bool
    min_longitudinal: float
    k_at_min_longitudinal: tuple[float, ...]
    min_transverse: float | None
    k_at_min_transverse: tuple[float, ...] | None
    fastest_growth: dict | None
    scan: dict = field(repr=False)

    @property
    def stable(self) -> bool:
        """No eigenvalue of D(k) below -1e-9 (in units of c^2 k^2) anywhere in the zone."""
        return self.min_ratio >= -STABLE_TOL

    @property
    def pairs(self) -> bool:
        """The longitudinal branch goes negative somewhere: the particles clump (pairing)."""
        return self.min_longitudinal < -STABLE_TOL

    @property
    def shear_unstable(self) -> bool:
        """A transverse branch goes negative somewhere: the lattice is no stable arrangement and shears."""
        return self.min_transverse is not None and self.min_transverse < -STABLE_TOL

    def to_json(self) -> dict:
        return {"kernel": self.kernel, "name": self.name, "dim": self.dim, "lattice": self.lattice,
                "alpha": self.alpha, "gamma": self.gamma, "neighbours": self.neighbours, "stable": self.stable,
                "pairs": self.pairs, "shear_unstable": self.shear_unstable, "min_ratio": self.min_ratio,
                "k_at_min": list(self.k_at_min), "branch_at_min": self.branch_at_min,
                "long_wave_at_min": self.long_wave_at_min, "min_longitudinal": self.min_longitudinal,
                "k_at_min_longitudinal": list(self.k_at_min_longitudinal),
                "min_transverse": self.min_transverse,
                "k_at_min_transverse": None if self.k_at_min_transverse is None else list(self.k_at_min_transverse),
                "fastest_growth": self.fastest_growth, "scan": self.scan}


@_lru_cache(maxsize=16)
def _dft_wedge(name: str, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(flat indices into the real DFT's output, their wave vectors) for the n^D DFT of a lattice's sums.

    Sample j (integer vector, the last axis 0..n/2) is the wave vector k = (j/n) B (rows of B the reciprocal
    basis), moved into the first zone; kept are those in the irreducible wedge (0 excluded). Cached per
    (lattice, n) in memory."""
    from kernelsym.numeric.lattices import LATTICES

    lat = LATTICES[name]
    dim = lat.dim
    shape = (n,) * (dim - 1) + (n // 2 + 1,)
    j = np.stack([g.ravel() for g in np.meshgrid(*[np.arange(c) for c in shape], indexing="ij")], axis=-1)
    flat, ks = [], []
    for lo in range(0, j.shape[0], 65536):
        k = lat.zone_reduce((j[lo:lo + 65536] / n) @ lat.reciprocal())
        keep = lat.in_wedge(k) & np.any(np.abs(k) > 1e-12, axis=1)
        flat.append(lo + np.flatnonzero(keep))
        ks.append(k[keep])
    flat, ks = np.concatenate(flat), np.vstack(ks)
    flat.setflags(write=False)
    ks.setflags(write=False)
    return flat, ks


@_lru_cache(maxsize=16)
def _long_wave_samples(name: str) -> np.ndarray:
    """Wave vectors of length 1e-6 along the wedge's directions of the 24^D DFT grid within 3 spacings of 0."""
    _, k = _dft_wedge(name, 24)
    near = k[np.linalg.norm(k, axis=1) <= 3 * np.min(np.linalg.norm(k, axis=1)) * (1 + 1e-9)]
    out = _LONG_WAVE * near / np.linalg.norm(near, axis=1)[:, None]
    out.setflags(write=False)
    return out


def _effective_reach(t: _Terms, level: float = _REACH_LEVEL) -> float:
    """The largest |x_l| whose terms (|W'| + |W''| |x_l|) reach ``level`` of the largest: beyond it the sums'
    faster terms cannot move a minimum by more than that fraction."""
    size = np.abs(t.w1) + np.abs(t.w2) * t.r
    keep = size >= level * float(size.max()) if size.size else np.zeros(0, bool)
    return float(t.r[keep].max()) if np.any(keep) else float(t.r.max())


def _truncated(t: _Terms, level: float) -> _Terms:
    """The terms without the outermost ones whose sizes (|W'| + |W''| |x_l|) add up to at most ``level`` of all
    (the refinement's search runs on these; its results are re-evaluated with every term)."""
    size = np.abs(t.w1) + np.abs(t.w2) * t.r
    order = np.argsort(t.r, kind="stable")
    tail = np.cumsum(size[order][::-1])[::-1]  # the sizes from each point outwards
    keep = np.zeros(t.r.size, dtype=bool)
    keep[order] = tail > level * float(size.sum())
    return _Terms(t.x[keep], t.r[keep], t.w1[keep], t.w2[keep], t.s0, t.singular, t.inside)


def _dft_size(t: _Terms, lattice) -> int:
    """Points per axis of the scan's DFT: enough for the spacing rule (SCAN_PER_REACH), for no aliasing (n >
    twice the largest integer coordinate of a lattice point) and for the dimension's minimum."""
    dim = lattice.dim
    b = float(np.linalg.norm(lattice.reciprocal(), axis=1).max())
    ints = np.rint(t.x @ np.linalg.inv(lattice.basis))
    need = max(_SCAN_MIN[dim], 2 * int(np.abs(ints).max()) + 2,
               math.ceil(SCAN_PER_REACH * _effective_reach(t) * b / np.pi))
    n = _SCAN_SIZES[dim][int(np.searchsorted(_SCAN_SIZES[dim], need))] if need <= _SCAN_MAX[dim] else need
    if n > _SCAN_MAX[dim]:
        raise KernelError(f"the kernel reaches too far for the zone scan on {lattice.name} at this alpha ({n} DFT "
                          f"points per axis needed, at most {_SCAN_MAX[dim]}); use a smaller alpha")
    return n


def _dft_scan(t: _Terms, lattice, n: int, gamma: float):
    """D(k) / (c^2 |k|^2) at the wedge's DFT samples: S_1 and S_2 of every sample from one real DFT of each
    component of grad W / S_0 and H / S_0 placed at the points' integer coordinates (mod n):
    sum_l c_l exp(-i k . x_l) = sum_l c_l exp(-2 pi i j . n_l / n). Returns (k, matrices)."""
    from scipy.fft import rfftn

    dim = lattice.dim
    flat, k = _dft_wedge(lattice.name, n)
    ints = np.rint(t.x @ np.linalg.inv(lattice.basis)).astype(np.int64) % n
    u = t.x / t.r[:, None]
    grad = t.w1[:, None] * u / t.s0
    w1r = t.w1 / t.r
    hess = ((t.w2 - w1r)[:, None, None] * u[:, :, None] * u[:, None, :]
            + w1r[:, None, None] * np.eye(dim)[None]) / t.s0
    rows, cols = _triu(dim)
    coeff = np.concatenate([grad, hess[:, rows, cols]], axis=1)  # (P, D + D(D+1)/2)
    arrays = np.zeros((coeff.shape[1],) + (n,) * dim)
    np.add.at(arrays, (slice(None),) + tuple(ints.T), coeff.T)  # (one point per cell: n > 2 max|n_i|)
    spectrum = rfftn(arrays, axes=tuple(range(1, dim + 1))).reshape(coeff.shape[1], -1)[:, flat]
    s1 = -spectrum[:dim].imag.T                                  # sum grad W sin(k . x)
    s2u = (coeff[:, dim:].sum(axis=0)[:, None] - spectrum[dim:].real).T  # sum H (1 - cos k . x)
    d = (gamma - 2.0) * s1[:, :, None] * s1[:, None, :]
    d[:, rows, cols] += 2.0 * s2u
    d[:, cols, rows] = d[:, rows, cols]
    return np.array(k), d / (gamma * np.sum(k**2, axis=1))[:, None, None]


def _dft_scans_line(ts: list[_Terms], lattice, n: int, gamma: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """:func:`_dft_scan` of several 1D zones with the same n, their DFTs in one call: the terms are formed for
    all points at once (elementwise: the same bits), each zone's sum of H over its points and its transform
    (one row of the batch) are those of the zone alone."""
    from scipy.fft import rfft

    flat, k = _dft_wedge(lattice.name, n)
    size = [t.x.shape[0] for t in ts]
    x, r = np.concatenate([t.x for t in ts]), np.concatenate([t.r for t in ts])
    w1, w2 = np.concatenate([t.w1 for t in ts]), np.concatenate([t.w2 for t in ts])
    s0 = np.repeat([t.s0 for t in ts], size)
    ints = np.rint(x @ np.linalg.inv(lattice.basis)).astype(np.int64) % n
    u = x / r[:, None]
    grad = w1[:, None] * u / s0[:, None]
    w1r = w1 / r
    hess = ((w2 - w1r)[:, None, None] * u[:, :, None] * u[:, None, :] + w1r[:, None, None] * np.eye(1)[None]) \
        / s0[:, None, None]
    coeff = np.concatenate([grad, hess[:, :, 0]], axis=1)  # (points, 2)
    arrays = np.zeros((len(ts), 2, n))
    np.add.at(arrays, (np.repeat(np.arange(len(ts)), size)[:, None], np.arange(2)[None, :], ints), coeff)
    spectrum = rfft(arrays, axis=2)[:, :, flat]
    edges = np.concatenate([[0], np.cumsum(size)])
    total = np.array([coeff[lo:hi][:, 1:].sum(axis=0)[0] for lo, hi in zip(edges[:-1], edges[1:], strict=True)])
    s1 = -spectrum[:, 0].imag
    d = (gamma - 2.0) * s1 * s1 + 2.0 * (total[:, None] - spectrum[:, 1].real)
    d = d / (gamma * np.sum(k**2, axis=1))[None, :]
    return [(np.array(k), row[:, None, None]) for row in d]


def _quantities(m: np.ndarray, k: np.ndarray) -> dict:
    """The scan's quantities from the scaled matrices m at k: lowest ratio, longitudinal, lowest transverse
    (+inf in 1D), ratio |k|^2 (omega^2 d^2 / c^2, whose minimum is the fastest growth)."""
    ratio, vectors, lon = _decompose(m, k)
    rows = np.arange(k.shape[0])
    others = np.where(np.arange(ratio.shape[1])[None, :] == lon[:, None], np.inf, ratio)
    low = ratio[:, 0]
    return {"lowest": low, "longitudinal": ratio[rows, lon], "transverse": others.min(axis=1),
            "growth": low * np.sum(k**2, axis=1)}


def _unit_rows(k: np.ndarray) -> np.ndarray:
    """k / |k| per row (the x axis for k = 0)."""
    norm = np.linalg.norm(k, axis=1)[:, None]
    e = np.zeros_like(k)
    e[:, 0] = 1.0
    return np.where(norm > 0, k / np.where(norm > 0, norm, 1.0), e)


_QUANTITIES = ("lowest", "longitudinal", "transverse", "growth")


class _Objective:
    """The scan's quantities at many k at once, for one zone or several (one lattice, one gamma): lowest ratio,
    longitudinal, lowest transverse, ratio |k|^2.

    ``parts`` holds each zone's lattice sums (:func:`_sum_parts`). The rows of k come in blocks, one per zone
    (``blocks``: (zone, rows) in row order; default all rows the first zone's). The sums are matrix products,
    one call per block on a fresh copy of its rows: BLAS's sums depend on how many rows a call has and where a
    row sits in it (a row's dot product changes in the last bit), so each zone's numbers are bit for bit those
    of that zone computed alone. What runs on all blocks at once works row by row (the zone reduction, the
    eigen-decompositions: the same bits in any batch)."""

    def __init__(self, parts: list, gamma, lattice):
        self.parts, self.gamma, self.lattice = parts, gamma, lattice
        self.line = None  # 1D: the longest zone's points, when the others' are a prefix of them
        if lattice.dim == 1:
            points = [p[0] for p in parts if p is not None]
            longest = max(points, key=len, default=None)
            if longest is not None and all(np.array_equal(x, longest[:len(x)]) for x in points):
                self.line = longest

    def all(self, k: np.ndarray, blocks=None) -> dict:
        """The quantities at k (rows), each k first moved into the first zone: D(k) is periodic in the
        reciprocal lattice, the ratio (divided by |k|^2) and the longitudinal label are those of the zone's k."""
        k = self.lattice.zone_reduce(k)
        k = np.where(np.sum(k**2, axis=1)[:, None] >= _LONG_WAVE**2, k,  # near the origin: the long-wave limit
                     _LONG_WAVE * _unit_rows(k))
        blocks = ((0, k.shape[0]),) if blocks is None else blocks
        return _quantities(_scaled_blocks(self.parts, k, blocks, self.gamma, self.line), k)

    def stacked(self, k: np.ndarray, blocks=None) -> np.ndarray:
        """:meth:`all` as one array (4, rows), the quantities in the order of _QUANTITIES."""
        out = self.all(k, blocks)
        return np.stack([out[name] for name in _QUANTITIES])


def _blocks(owner: np.ndarray, size: int = 1) -> list[tuple[int, int]]:
    """(zone, rows) for each run of equal zone indices in ``owner`` (``size`` rows per entry)."""
    if owner.size == 0:
        return []
    cut = np.flatnonzero(np.diff(owner)) + 1
    starts, ends = np.concatenate([[0], cut]), np.concatenate([cut, [owner.size]])
    return [(int(owner[s]), int(e - s) * size) for s, e in zip(starts, ends, strict=True)]


def _starts(values: np.ndarray, k: np.ndarray, spacing: float, count: int) -> list[np.ndarray]:
    """The best grid points, each more than 1.5 grid spacings from the ones chosen before (distinct valleys)."""
    chosen = []
    for i in np.argsort(values, kind="stable"):
        if not np.isfinite(values[i]):
            break
        if all(np.linalg.norm(k[i] - c) > 1.5 * spacing for c in chosen):
            chosen.append(k[i])
            if len(chosen) == count:
                break
    return chosen


_STEP_TOL = 1e-6


@_lru_cache(maxsize=3)
def _stencil(dim: int) -> tuple[np.ndarray, np.ndarray]:
    """The 3^D - 1 neighbours of a point (units of the step) and the least-squares fit of a quadratic to the
    values at the point and its neighbours: (stencil, pinv) with coefficients = pinv @ [f(0), f(stencil)]
    ordered 1, the D gradients, the D(D+1)/2 products s_a s_b (a <= b)."""
    stencil = np.array([c for c in np.ndindex(*[3] * dim) if any(v != 1 for v in c)], dtype=float) - 1.0
    points = np.vstack([np.zeros((1, dim)), stencil])
    rows, cols = _triu(dim)
    design = np.hstack([np.ones((points.shape[0], 1)), points, points[:, rows] * points[:, cols]])
    return stencil, np.linalg.pinv(design)


def _newton(coef: np.ndarray, dim: int) -> np.ndarray:
    """The minimum of each fitted quadratic (rows of coef), in units of the step; NaN where it has none."""
    rows, cols = _triu(dim)
    g = coef[:, 1:1 + dim]
    h = np.zeros((coef.shape[0], dim, dim))
    h[:, rows, cols] = coef[:, 1 + dim:]
    h = h + np.swapaxes(h, 1, 2)  # the diagonal doubles: d^2/ds^2 of c s^2 is 2c
    out = np.full(g.shape, np.nan)
    values = np.linalg.eigvalsh(h)
    ok = values[:, 0] > 1e-12 * np.maximum(1.0, np.abs(values[:, -1]))
    if np.any(ok):
        out[ok] = -np.linalg.solve(h[ok], g[ok][:, :, None])[:, :, 0]
    return out


def _refine(objective: _Objective, jobs: list[tuple[int, str, np.ndarray]], spacings, progress=None) -> list[tuple]:
    """Local minima of each job's quantity (key, start k), all jobs in one batch per step.

    Each job evaluates the 3^D - 1 neighbours of its point at its step (first half a grid spacing) and the
    minimum of the quadratic fitted to them (a Newton step, where the fit is convex and the step within 2
    steps); it moves to the lowest of these when that is lower (by more than 1e-9, the truncated sums'
    noise, and for a positive value by more than 1e-3 of it), the step then shrinking to the Newton step's
    length, and quarters its step when none is, until the step is below 1e-6 / d: a negative minimum is
    found to ~1e-9 absolute, a positive one to 1e-3 relative. (Stopping as soon as the fitted minimum lies
    inside the stencil halves the cost in 1D but stopped up to 1.7e-5 short of the minima in 3D: not done.)
    Where branches cross (the lowest eigenvalue
    has a kink) the fit fails and the neighbours still lead down. The quantities are evaluated at the zone's
    image of k (:meth:`_Objective.all`) and are symmetric under the point group, so the search is
    unconstrained.
    ``jobs`` are (zone, key, start k), ordered by zone, ``spacings`` each zone's grid spacing: the zones of one
    :func:`zones` call refine in lockstep, every step's wave vectors evaluated in one batch, each zone's
    arithmetic that of the zone alone (:class:`_Objective`; the quadratic fits one matrix product per zone).
    ``progress(text)``, if given, is called every step. Returns (k, value) per job.
    """
    if not jobs:
        return []
    dim = jobs[0][2].size
    stencil, pinv = _stencil(dim)
    size = stencil.shape[0]
    owner = np.array([z for z, _, _ in jobs])
    kind = np.array([_QUANTITIES.index(key) for _, key, _ in jobs])
    pos = np.array([k for _, _, k in jobs], dtype=float)
    val = objective.stacked(pos, _blocks(owner))[kind, np.arange(len(jobs))]
    step = np.array([0.5 * spacings[z] for z in owner])
    for _ in range(200):
        active = np.flatnonzero(step > _STEP_TOL)
        if active.size == 0:
            break
        if progress is not None:
            progress(f"refining, {active.size} of {len(jobs)} minima still moving")
        blocks, rows = _blocks(owner[active]), np.arange(active.size)
        cand = pos[active][:, None, :] + step[active][:, None, None] * stencil[None, :, :]
        out = objective.stacked(cand.reshape(-1, dim), [(z, n * size) for z, n in blocks])
        values = out.reshape(len(_QUANTITIES), active.size, size)[kind[active], rows]
        fit = np.hstack([val[active][:, None], values])
        coef = np.empty((active.size, pinv.shape[0]))
        lo = 0
        for _, n in blocks:  # one product per zone, on a fresh copy: the zone's own bits (see _Objective)
            coef[lo:lo + n] = fit[lo:lo + n].copy() @ pinv.T
            lo += n
        delta = _newton(coef, dim)
        usable = np.all(np.isfinite(delta), axis=1) & (np.max(np.abs(np.nan_to_num(delta, nan=9.0)), axis=1) <= 2)
        newton = pos[active] + step[active][:, None] * np.nan_to_num(delta)
        nval = np.where(usable, objective.stacked(newton, blocks)[kind[active], rows], np.inf)
        j = np.argmin(values, axis=1)
        low = values[rows, j]
        for row, i in enumerate(active):
            # less is round-off or the truncation (1e-10 of the terms); a positive minimum is wanted to 1e-3 only
            gain = 1e-9 + (1e-3 if val[i] > 0 else 1e-12) * abs(val[i])
            if nval[row] < min(low[row], val[i] - gain):
                pos[i], val[i] = newton[row], nval[row]
                step[i] = min(step[i], max(float(np.max(np.abs(delta[row]))) * step[i], 0.5 * _STEP_TOL))
            elif low[row] < val[i] - gain:
                pos[i], val[i] = cand[row, j[row]], low[row]
            else:
                step[i] *= 0.25
    return [(pos[i], float(val[i])) for i in range(len(jobs))]


def _report_k(lattice, k: np.ndarray) -> tuple[float, ...]:
    """k moved into the first zone and its irreducible wedge (rounded to 12 digits, -0 as 0)."""
    return _report_ks(lattice, k[None, :])[0]


def _report_ks(lattice, ks: np.ndarray) -> list[tuple[float, ...]]:
    """:func:`_report_k` of each row of ``ks`` (both steps work row by row: the same bits in any batch)."""
    k = lattice.wedge_representative(lattice.zone_reduce(ks))
    return [tuple(float(v) + 0.0 for v in row) for row in np.round(k, 12)]


def _check_defined(t: _Terms, nk, alpha: float, lattice) -> None:
    if t.singular:
        q0 = t.singular[0]
        raise UndefinedRelation(
            f"{nk.kernel_id}: at alpha = {alpha:g} a lattice point sits at q = {q0:g} where W' jumps: the force is "
            "discontinuous there and has no linearisation (the response grows as 1/displacement); choose another "
            "alpha", f"W' jumps at a lattice point (q = {q0:g})")
    if t.inside == 0:
        near = lattice.nearest()
        raise UndefinedRelation(
            f"{nk.kernel_id}: at alpha = {alpha:g} no neighbour lies inside the support (R h = "
            f"{nk.support * alpha:g} d <= the nearest-neighbour distance {near:.6g} d on the {lattice.name} "
            "lattice): the "
            f"particles do not interact; use alpha > {near / nk.support:.6g}",
            f"no neighbour inside the support (R alpha = {nk.support * alpha:g} <= {near:.6g})")


def zone(kernel, alpha: float, dim: int, lattice=None, gamma: float = 1.4, decide: str | None = None) -> Zone:
    """The most unstable modes over the whole first Brillouin zone of ``lattice`` (a name or Lattice; default
    line, square, sc) for ``kernel`` (a Kernel or its NumericKernel normalised in ``dim`` D), h = alpha d.

    Scan (docs/stability.md): a grid of spacing pi/m (1/d) over the irreducible wedge of the zone (the lattice's
    point group: 1/48 of the cubic zones, 1/12 of the hexagonal, 1/8 of the square), m = 4 x the kernel's
    effective reach in d (clipped to [8, 32] in 3D, [16, 128] in 2D, [256, 4096] in 1D), plus long-wave
    samples; every branch at every point (one eigen-decomposition of D(k) per point, the lattice sums as
    matrix products). Refinement (:func:`_refine`) from the 3 best distinct grid points of the longitudinal
    and of the transverse branch (where its scan minimum is below 0.05) and of the growth rate (where it is
    negative); a branch whose scan is flat (its values within 1e-12 of each other: round-off) is not refined.
    Raises :class:`UndefinedRelation` where the relation does not exist (item 2 of issue 19).

    ``decide="stable"`` or ``"pairs"`` (the CLI's bisection of alpha edges): only that verdict is wanted, so a
    branch is refined only where the scan has not decided it (its minimum in [-1e-9, 0.05)); the other values
    of such a Zone may be the scan's. Many alphas at once: :func:`zones` (the same numbers, faster).
    """
    [out] = zones(kernel, [alpha], dim, lattice, gamma, decide)
    if isinstance(out, UndefinedRelation):
        raise out
    return out


@dataclass(eq=False)
class _Work:
    """One alpha's share of a :func:`zones` call: its terms, scan and the best values found so far."""

    index: int
    alpha: float
    t: _Terms
    n: int
    spacing: float
    grid: np.ndarray = None
    scan: dict = None
    best: dict = field(default_factory=dict)
    jobs: int = 0


def zones(kernel, alphas, dim: int, lattice=None, gamma: float = 1.4, decide: str | None = None,
          progress=None) -> list:
    """:func:`zone` at each of ``alphas``, computed together: per alpha its :class:`Zone`, or the
    :class:`UndefinedRelation` (returned, not raised) that :func:`zone` raises there. Any other KernelError is
    raised, that of the first alpha where one occurs (as a loop of :func:`zone` calls would).

    The numbers are bit for bit those of one :func:`zone` call per alpha: the same scan and refinement, but the
    zones refine in lockstep, each step's wave vectors of all zones evaluated in one batch (:class:`_Objective`),
    so the Python and numpy overhead of a step (about 1 ms, most of a 1D zone's time) is paid once for all
    alphas. ``progress(text)``, if given, is called per alpha while scanning and per refinement round.
    The alphas go in consecutive groups of at most _LOCKSTEP_POINTS lattice points (estimated as
    V_D (R alpha)^D each), which bounds the memory (a 3D Gaussian has 29 000 points at alpha = 3).
    """
    from kernelsym.numeric.lattices import BALL_VOLUME

    lat = _lattice(lattice, dim)
    nk = _numeric_for(kernel, dim)
    alphas = list(alphas)
    out, group, points = [], [], 0.0
    for i, alpha in enumerate(alphas):
        ok = isinstance(alpha, (int, float)) and math.isfinite(alpha) and alpha > 0
        size = BALL_VOLUME[dim] * min(_q_cut(nk) * alpha, 1e6) ** dim if ok and dim in BALL_VOLUME else 0.0
        if group and points + size > _LOCKSTEP_POINTS:
            out += _zones_together(nk, lat, group, dim, gamma, decide, progress, i - len(group), len(alphas))
            group, points = [], 0.0
        group.append(alpha)
        points += size
    return out + _zones_together(nk, lat, group, dim, gamma, decide, progress, len(alphas) - len(group),
                                 len(alphas))


_LOCKSTEP_POINTS = 60000


def _zones_together(nk, lat, alphas, dim, gamma, decide, progress, first: int, total: int) -> list:
    """:func:`zones` for one group of alphas (the ``first``-th of ``total`` onwards, for the progress lines)."""
    keys = [b for b in BRANCHES if dim > 1 or b == "longitudinal"] + ["growth"]
    wanted = {None: keys, "stable": BRANCHES, "pairs": ("longitudinal",)}[decide]
    out: list = [None] * len(alphas)
    work: list[_Work] = []
    pending = []
    b_max = float(np.linalg.norm(lat.reciprocal(), axis=1).max())
    for i, alpha in enumerate(alphas):
        if progress is not None:
            progress(f"alpha = {alpha:g} ({first + i + 1}/{total})")
        try:
            t = _terms(nk.dw_array, nk.d2w_array, nk.support, alpha, dim, gamma, nk.w_array, nk.knots,
                       _q_cut(nk), lat.points)
        except KernelError as exc:
            raise KernelError(f"{nk.kernel_id}: {exc}") from None
        try:
            _check_defined(t, nk, float(alpha), lat)
        except UndefinedRelation as exc:
            out[i] = exc
            continue
        n = _dft_size(t, lat)
        work.append(_Work(i, float(alpha), t, n, b_max / n))
        if dim > 1:
            pending.append((work[-1], _dft_scan(t, lat, n, float(gamma))))
            if len(pending) == _SCAN_BATCH:
                _scan_quantities(pending)
                pending = []
    if dim == 1:  # the 1D scans are small: all of one size in one transform
        for n in sorted({w.n for w in work}):
            group = [w for w in work if w.n == n]
            _scan_quantities(list(zip(group, _dft_scans_line([w.t for w in group], lat, n, float(gamma)),
                                      strict=True)))
    _scan_quantities(pending)
    if not work:
        return out
    gamma = float(gamma)
    exact = _Objective([_sum_parts(w.t) for w in work], gamma, lat)
    long_wave = _long_wave_samples(lat.name)
    size = long_wave.shape[0]
    lw = exact.all(np.tile(long_wave, (len(work), 1)), [(z, size) for z in range(len(work))])
    for z, w in enumerate(work):
        w.grid = np.vstack([long_wave, w.grid])
        w.scan = {key: np.concatenate([lw[key][z * size:(z + 1) * size], w.scan[key]]) for key in _QUANTITIES}
    jobs = []
    for z, w in enumerate(work):
        for key in keys:
            values = w.scan[key]
            i = int(np.argmin(values))
            w.best[key] = (w.grid[i], float(values[i]))
            flat = float(np.max(values) - values[i]) <= 1e-12
            low = values[i] < (0.0 if key == "growth" else _REFINE_MARGIN)
            undecided = decide is None or values[i] >= -STABLE_TOL
            if key in wanted and low and undecided and not flat:
                starts = _starts(values, w.grid, w.spacing, _STARTS)
                jobs += [(z, key, k0) for k0 in starts]
                w.jobs += len(starts)
    search = _Objective([_sum_parts(_truncated(w.t, _SEARCH_LEVEL)) if w.jobs else None for w in work], gamma,
                        lat)
    refined = _refine(search, jobs, [w.spacing for w in work], progress)
    if refined:  # the search ran on truncated sums (1e-10 of the terms left out): re-evaluate with all
        owner = np.array([z for z, _, _ in jobs])
        values = exact.all(np.array([k1 for k1, _ in refined]), _blocks(owner))
        for i, ((z, key, _), (k1, _)) in enumerate(zip(jobs, refined, strict=True)):
            if values[key][i] < work[z].best[key][1]:
                work[z].best[key] = (k1, float(values[key][i]))
    growing = [z for z, w in enumerate(work) if w.best["growth"][1] < 0]
    g_at = exact.all(np.array([work[z].best["growth"][0] for z in growing]), [(z, 1) for z in growing]) \
        if growing else {}
    growth = {z: {"sigma": math.sqrt(-float(work[z].best["growth"][1])),
                  "branch": "longitudinal" if g_at["longitudinal"][i] <= g_at["lowest"][i] else "transverse",
                  "ratio": float(g_at["lowest"][i])} for i, z in enumerate(growing)}
    choices = [_choice(w, growth.get(z)) for z, w in enumerate(work)]
    reported = _report_ks(lat, np.array([k for c in choices for k in c[3]]))  # all zones at once: row by row
    lows = lat.zone_reduce(np.array([c[1] for c in choices]))
    start = 0
    for z, w in enumerate(work):
        stop = start + len(choices[z][3])
        out[w.index] = _assemble(w, nk, lat, gamma, growth.get(z), reported[start:stop],
                                 bool(np.linalg.norm(lows[z]) < 1e-4))
        start = stop
    return out


_SCAN_BATCH = 16  # zones per eigen-decomposition call of the scans (3D: up to ~20 000 wedge points each)


def _scan_quantities(pending: list) -> None:
    """The scan's quantities of several zones ((work, (k, matrices)) pairs) from one :func:`_quantities` call
    (it works row by row: the same bits as one call per zone), kept on each work as grid and scan."""
    if not pending:
        return
    q = _quantities(np.concatenate([m for _, (_, m) in pending]), np.concatenate([k for _, (k, _) in pending]))
    start = 0
    for w, (k, _) in pending:
        w.grid, stop = k, start + k.shape[0]
        w.scan = {key: q[key][start:stop] for key in _QUANTITIES}
        start = stop


def _choice(w: _Work, growth: dict | None) -> tuple:
    """(min_ratio, k_at_min, branch, the wave vectors to report: k_at_min, longitudinal, [transverse], [growth])
    of one alpha from its best values."""
    k_lon, min_lon = w.best["longitudinal"]
    k_tra, min_tra = w.best.get("transverse", (None, None))
    transverse_lowest = min_tra is not None and min_tra < min_lon
    low, k_low = (min_tra, k_tra) if transverse_lowest else (min_lon, k_lon)
    ks = [k_low, k_lon] + ([] if k_tra is None else [k_tra]) + ([] if growth is None else [w.best["growth"][0]])
    return low, k_low, "transverse" if transverse_lowest else "longitudinal", ks


def _assemble(w: _Work, nk, lat, gamma: float, growth: dict | None, reported: list, long_wave: bool) -> Zone:
    """The :class:`Zone` of one alpha from its best values (``growth`` without its k: added here), the reported
    wave vectors of :func:`_choice` and whether the minimum is the long-wave limit."""
    from kernelsym.numeric.lattices import neighbours_for_alpha

    low, _, branch, _ = _choice(w, growth)
    min_lon, min_tra = w.best["longitudinal"][1], w.best.get("transverse", (None, None))[1]
    if growth is not None:
        growth = {"sigma": growth["sigma"], "k": list(reported[-1]), "branch": growth["branch"],
                  "ratio": growth["ratio"]}
    neighbours = neighbours_for_alpha(nk.support, lat.dim, w.alpha) if math.isfinite(nk.support) else None
    return Zone(nk.kernel_id, nk.name, lat.dim, lat.name, w.alpha, gamma, neighbours, float(low), reported[0],
                branch, long_wave, float(min_lon), reported[1], None if min_tra is None else float(min_tra),
                None if min_tra is None else reported[2],
                growth, {"spacing": float(w.spacing), "dft": int(w.n), "points": int(w.grid.shape[0]),
                         "reach": float(_effective_reach(w.t)), "lattice_points": int(w.t.x.shape[0]),
                         "refined": w.jobs})
