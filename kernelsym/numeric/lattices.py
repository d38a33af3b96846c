"""The Bravais lattices of the stability analysis and the periodic scenes: line, square, hex, sc, bcc, fcc.

Every lattice is scaled to **one particle per unit volume**: the rows of ``basis`` are the primitive vectors
in units of d, |det basis| = 1, so d = (volume per particle)^(1/D) on every lattice and alpha = h/d means
the same neighbour number on all of them (:func:`neighbours_for_alpha`). Cartesian axes are the cubic axes
(sc, bcc, fcc), the square's axes, and for the hexagonal (triangular) lattice a_1 along x.

============  ===  =====================================================  =============  ==================
name          D    primitive vectors (rows, before scaling)               scale s        nearest / d
============  ===  =====================================================  =============  ==================
line          1    (1)                                                    1              1
square        2    (1, 0), (0, 1)                                         1              1
hex           2    (1, 0), (1/2, sqrt 3/2)                                (2/sqrt 3)^1/2 1.0746
sc            3    (1, 0, 0), (0, 1, 0), (0, 0, 1)                        1              1
bcc           3    (-1, 1, 1)/2, (1, -1, 1)/2, (1, 1, -1)/2               2^(1/3)        2^(1/3) sqrt 3/2
fcc           3    (0, 1, 1)/2, (1, 0, 1)/2, (1, 1, 0)/2                  4^(1/3)        4^(1/3)/sqrt 2
============  ===  =====================================================  =============  ==================

(s is the cubic cell's edge for bcc and fcc, the nearest-neighbour distance for hex.) numpy only: no SymPy.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import cache

import numpy as np

from kernelsym.errors import KernelError

__all__ = ["BALL_VOLUME", "LATTICES", "Lattice", "alpha_for_neighbours", "get", "neighbours_for_alpha",
           "unit_direction"]

BALL_VOLUME = {1: 2.0, 2: math.pi, 3: 4.0 * math.pi / 3.0}
"""V_D, the volume of the unit ball in D dimensions (kernelsym.analysis.companions.BALL_VOLUME, as floats)."""

DEFAULT = {1: "line", 2: "square", 3: "sc"}
_TOL = 1e-12
_SAFE = 0.2


@dataclass(frozen=True)
class Lattice:
    """A Bravais lattice with one particle per unit volume (module docstring): rows of ``basis`` in units of d."""

    name: str
    dim: int
    basis: np.ndarray

    def points(self, reach: float) -> np.ndarray:
        """The lattice vectors l != 0 with |l| <= reach (units of d), one per row.

        Deterministic order: by |l|, then lexicographically by the integer coordinates, so the points within a
        smaller reach are a prefix of those within a larger one. A point at |l| = reach (relative 1e-12) is in.
        """
        if not (math.isfinite(reach) and reach >= 0):
            raise KernelError(f"the reach of a lattice sum must be a finite number >= 0, got {reach!r}")
        return _points(self.name, float(reach))

    def reciprocal(self) -> np.ndarray:
        """The reciprocal basis (rows b_i, a_i . b_j = 2 pi delta_ij), in units of 1/d (read-only)."""
        if LATTICES.get(self.name) is self:  # the named lattices: computed once (the zone search calls it often)
            return _reciprocal(self.name)
        return 2.0 * np.pi * np.linalg.inv(self.basis).T

    def cell(self) -> tuple[np.ndarray, np.ndarray]:
        """(lengths, positions): the smallest rectangular periodic cell, in units of d, and its m particles.

        line/square/sc: the unit cell, m = 1; hex: s x s sqrt 3 with m = 2; bcc: the cube with m = 2; fcc: the
        cube with m = 4. lengths.prod() == m (one particle per unit volume).
        """
        return _CELLS[self.name]()

    def nearest(self) -> float:
        """The nearest-neighbour distance in units of d."""
        return float(np.min(np.linalg.norm(_shell(self.basis, 1), axis=1)))

    def point_group(self) -> np.ndarray:
        """The lattice's point group as (g, D, D) orthogonal matrices (Cartesian), identity first."""
        return _group(self.name)

    def wedge_representative(self, k) -> np.ndarray:
        """The image of the wave vector(s) k (rows) under the point group that is lexicographically largest:
        the representative in the irreducible wedge (cubic: k_x >= k_y >= k_z >= 0; square: k_x >= k_y >= 0;
        hex: 0 <= angle <= 30 degrees; line: k >= 0). Values within 1e-12 count as equal."""
        k = np.atleast_2d(np.asarray(k, dtype=float))
        images = np.einsum("gab,nb->gna", self.point_group(), k)  # (g, n, D)
        rounded = np.round(images, 12)
        alive = np.ones(images.shape[:2], dtype=bool)
        for a in range(self.dim):  # lexicographic: among the images tied so far, the largest coordinate a
            values = np.where(alive, rounded[:, :, a], -np.inf)
            alive &= values == values.max(axis=0)[None, :]
        best = np.argmax(alive, axis=0)
        return images[best, np.arange(k.shape[0])]

    def in_wedge(self, k, tol: float = 1e-9) -> np.ndarray:
        """Whether each row of k is in the irreducible wedge of :meth:`wedge_representative` (within tol)."""
        k = np.atleast_2d(np.asarray(k, dtype=float))
        if self.name == "hex":
            return (k[:, 1] >= -tol) & (k[:, 1] <= k[:, 0] / math.sqrt(3.0) + tol)
        return np.all(k[:, :-1] >= k[:, 1:] - tol, axis=1) & (k[:, -1] >= -tol)

    def zone_reduce(self, k) -> np.ndarray:
        """k (rows) moved by reciprocal lattice vectors into the first Brillouin zone (the shortest k - G)."""
        k = np.array(np.atleast_2d(np.asarray(k, dtype=float)))
        b = self.reciprocal()
        # the nearest point of the reciprocal lattice is within one cell of the rounded coordinates
        k -= np.round(k @ self.basis.T / (2 * np.pi)) @ b
        near = _near_shifts(self.name)
        # a k with |k|^2 < 0.2 min|G|^2 is strictly nearer 0 than any G (by >= 50 % in |k - G|^2): it stays
        todo = np.flatnonzero(np.sum(k**2, axis=1) >= _SAFE * np.min(np.sum(near[1:] ** 2, axis=1)))
        for _ in range(3):
            cand = k[todo, None, :] - near[None, :, :]
            # |k - G|^2 summed axis by axis in order: np.sum(cand**2, axis=2) to the bit, several times faster
            size = cand[:, :, 0] * cand[:, :, 0]
            for a in range(1, self.dim):
                size += cand[:, :, a] * cand[:, :, a]
            best = np.argmin(size, axis=1)
            moved = np.flatnonzero(best)
            if moved.size == 0:
                break
            k[todo[moved]] = cand[moved, best[moved]]
            todo = todo[moved]  # the others are where they stay (the nearest point is 0)
        return k

    def in_zone(self, k, tol: float = 1e-9) -> np.ndarray:
        """Whether each row of k is in the first Brillouin zone (k . G <= |G|^2/2 for every G, within tol)."""
        k = np.atleast_2d(np.asarray(k, dtype=float))
        g = _reciprocal_shells(self.name)[1:]
        return np.all(k @ g.T <= 0.5 * np.sum(g**2, axis=1)[None, :] * (1 + tol) + tol, axis=1)

    def zone_exit(self, e) -> float:
        """The t where the line k = t e (e a unit vector) leaves the first zone: min |G|^2 / (2 e . G), e . G > 0."""
        e = np.asarray(e, dtype=float).ravel()
        g = _reciprocal_shells(self.name)[1:]
        along = g @ e
        ahead = along > 1e-12
        return float(np.min(0.5 * np.sum(g[ahead] ** 2, axis=1) / along[ahead]))

    def zone_radius(self) -> float:
        """max |k| over the first Brillouin zone (its farthest vertex), in units of 1/d."""
        return _zone_radius(self.name)


def _scaled(name: str, rows, dim: int) -> Lattice:
    basis = np.array(rows, dtype=float).reshape(dim, dim)
    basis = basis / abs(np.linalg.det(basis)) ** (1.0 / dim)
    return Lattice(name, dim, basis)


_R3 = math.sqrt(3.0)
LATTICES = {
    "line": _scaled("line", [[1.0]], 1),
    "square": _scaled("square", [[1, 0], [0, 1]], 2),
    "hex": _scaled("hex", [[1, 0], [0.5, _R3 / 2]], 2),
    "sc": _scaled("sc", [[1, 0, 0], [0, 1, 0], [0, 0, 1]], 3),
    "bcc": _scaled("bcc", [[-0.5, 0.5, 0.5], [0.5, -0.5, 0.5], [0.5, 0.5, -0.5]], 3),
    "fcc": _scaled("fcc", [[0, 0.5, 0.5], [0.5, 0, 0.5], [0.5, 0.5, 0]], 3),
}
"""The lattices by name (one particle per unit volume)."""


def get(name: str | None, dim: int) -> Lattice:
    """The lattice ``name`` in ``dim`` D (None: line, square, sc); a KernelError naming the valid ones."""
    if dim not in (1, 2, 3):
        raise KernelError(f"dim must be 1, 2 or 3, got {dim!r}")
    valid = [n for n, lat in LATTICES.items() if lat.dim == dim]
    if name is None:
        return LATTICES[DEFAULT[dim]]
    lat = LATTICES.get(name)
    if lat is None or lat.dim != dim:
        where = f" (a {lat.dim}D lattice)" if lat is not None else ""
        raise KernelError(f"lattice {name!r}{where} is not a {dim}D lattice: use one of {', '.join(valid)}")
    return lat


def _cubic_cell(edge: float, fractions) -> tuple[np.ndarray, np.ndarray]:
    return np.full(3, edge), edge * np.array(fractions, dtype=float)


_CELLS = {
    "line": lambda: (np.ones(1), np.zeros((1, 1))),
    "square": lambda: (np.ones(2), np.zeros((1, 2))),
    "hex": lambda: (lambda s: (np.array([s, s * _R3]), np.array([[0.0, 0.0], [s / 2, s * _R3 / 2]])))(
        (2.0 / _R3) ** 0.5),
    "sc": lambda: (np.ones(3), np.zeros((1, 3))),
    "bcc": lambda: _cubic_cell(2.0 ** (1 / 3), [[0, 0, 0], [0.5, 0.5, 0.5]]),
    "fcc": lambda: _cubic_cell(4.0 ** (1 / 3), [[0, 0, 0], [0, 0.5, 0.5], [0.5, 0, 0.5], [0.5, 0.5, 0]]),
}


def _shell(basis: np.ndarray, n: int) -> np.ndarray:
    """The lattice vectors with integer coordinates in [-n, n]^D, 0 excluded."""
    dim = basis.shape[0]
    ints = np.array([c for c in itertools.product(range(-n, n + 1), repeat=dim) if any(c)], dtype=float)
    return ints @ basis


@cache
def _reciprocal(name: str) -> np.ndarray:
    b = 2.0 * np.pi * np.linalg.inv(LATTICES[name].basis).T
    b.setflags(write=False)
    return b


@cache
def _points_sorted(name: str, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(points, |points|) of the integer box [-n, n]^D (0 excluded), sorted by |l| then the integers."""
    lat = LATTICES[name]
    axis = np.arange(-n, n + 1)
    ints = np.stack([g.ravel() for g in np.meshgrid(*[axis] * lat.dim, indexing="ij")], axis=-1)
    ints = ints[np.any(ints != 0, axis=1)]
    x = ints @ lat.basis
    r = np.sqrt(np.sum(x**2, axis=1))
    order = np.lexsort(tuple(ints[:, a] for a in range(lat.dim - 1, -1, -1)) + (np.round(r, 9),))
    x, r = x[order], r[order]
    x.setflags(write=False)
    r.setflags(write=False)
    return x, r


def _points(name: str, reach: float) -> np.ndarray:
    lat = LATTICES[name]
    # every lattice vector with |l| <= reach has integer coordinates |n_i| <= reach |b_i| / (2 pi)
    bound = reach * np.linalg.norm(lat.reciprocal(), axis=1).max() / (2 * np.pi)
    n = max(1, math.floor(bound * (1 + _TOL)) + 1)
    x, r = _points_sorted(name, n)
    count = int(np.searchsorted(r, reach * (1 + _TOL), side="right"))
    return np.array(x[:count])


@cache
def _group(name: str) -> np.ndarray:
    lat = LATTICES[name]
    dim = lat.dim
    if name == "hex":
        mats = []
        for j in range(6):
            t = j * np.pi / 3
            rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
            mats += [rot, rot @ np.diag([1.0, -1.0])]
        g = np.array(mats)
    else:  # line, square and the cubic lattices: every signed permutation of the axes
        mats = [np.diag(signs)[list(perm)] for perm in itertools.permutations(range(dim))
                for signs in itertools.product((1.0, -1.0), repeat=dim)]
        g = np.array(mats, dtype=float)
    g = np.round(g, 15)
    g.setflags(write=False)
    return g


@cache
def _reciprocal_shells(name: str) -> np.ndarray:
    """0 and the reciprocal lattice vectors with integer coordinates in [-2, 2]^D (the Bragg planes that bound
    the first zone of these lattices are among them), 0 first."""
    b = LATTICES[name].reciprocal()
    g = np.vstack([np.zeros((1, b.shape[0])), _shell(b, 2)])
    g.setflags(write=False)
    return g


@cache
def _near_shifts(name: str) -> np.ndarray:
    """0 and the reciprocal lattice vectors with integer coordinates in [-1, 1]^D, 0 first."""
    b = LATTICES[name].reciprocal()
    g = np.vstack([np.zeros((1, b.shape[0])), _shell(b, 1)])
    g.setflags(write=False)
    return g


@cache
def _zone_radius(name: str) -> float:
    """The farthest vertex of the zone: each vertex is where D Bragg planes k . G = |G|^2/2 meet."""
    lat = LATTICES[name]
    g = _reciprocal_shells(name)[1:]
    g = g[np.sum(g**2, axis=1) <= 4.0 * np.min(np.sum(g**2, axis=1)) * (1 + 1e-9)]
    best = 0.0
    for rows in itertools.combinations(range(len(g)), lat.dim):
        a = g[list(rows)]
        if abs(np.linalg.det(a)) < 1e-9:
            continue
        v = np.linalg.solve(a, 0.5 * np.sum(a**2, axis=1))
        if lat.in_zone(v[None, :])[0]:
            best = max(best, float(np.linalg.norm(v)))
    return best


def _positive_finite(value, what: str) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise KernelError(f"{what} must be a positive finite number, got {value!r}")
    return value


def neighbours_for_alpha(support: float, dim: int, alpha: float) -> float:
    """N = V_D (R alpha)^D: the number of lattice cells of volume d^D in the support ball of radius R h.

    The definition of :mod:`kernelsym.analysis.companions` (``neighbours[d] = V_d (R hfact[d])^d`` with
    hfact = h/dx, V_d = 2, pi, 4 pi/3): with d = (volume per particle)^(1/D) it is the same number on every
    lattice, the mean count of particles inside the support (self included) of a uniform distribution.
    """
    if dim not in BALL_VOLUME:
        raise KernelError(f"dim must be 1, 2 or 3, got {dim!r}")
    support = _positive_finite(support, "the support R (the neighbour number needs a finite support)")
    alpha = _positive_finite(alpha, "alpha = h/d")
    return BALL_VOLUME[dim] * (support * alpha) ** dim


def alpha_for_neighbours(support: float, dim: int, n: float) -> float:
    """alpha = h/d with N = V_D (R alpha)^D neighbours (the inverse of :func:`neighbours_for_alpha`)."""
    if dim not in BALL_VOLUME:
        raise KernelError(f"dim must be 1, 2 or 3, got {dim!r}")
    support = _positive_finite(support, "the support R (the neighbour number needs a finite support)")
    n = _positive_finite(n, "the neighbour number N")
    return (n / BALL_VOLUME[dim]) ** (1.0 / dim) / support


def unit_direction(direction, dim: int, option: str = "--direction") -> np.ndarray:
    """``direction`` (dim numbers) as a unit vector, normalised without overflow or underflow.

    It is first divided by its largest |component| (so 1e-200 or 1e300 components are as good as 1), then by
    its length. Refused (KernelError) when a component is not finite, the count is wrong, or it is zero after
    that scaling (all components 0): no NaN or 0 reaches a result.
    """
    try:
        e = np.asarray(direction, dtype=float).ravel()
    except (TypeError, ValueError):
        raise KernelError(f"{option} needs {dim} numbers, got {direction!r}") from None
    if e.size != dim:
        raise KernelError(f"{option} needs {dim} components, got {e.size}")
    if not np.all(np.isfinite(e)):
        raise KernelError(f"{option} {[float(x) for x in e]}: every component must be a finite number")
    top = float(np.max(np.abs(e)))
    if not top > 0:
        raise KernelError(f"{option} {[float(x) for x in e]}: the components are all zero; give a direction such "
                          f"as {','.join(['1'] * dim)}")
    e = e / top
    norm = float(np.linalg.norm(e))
    e = e / norm
    if not (np.all(np.isfinite(e)) and abs(float(np.linalg.norm(e)) - 1.0) < 1e-12):
        raise KernelError(f"{option} {list(direction)}: cannot be normalised; give a direction such as "
                          f"{','.join(['1'] * dim)}")
    return e
