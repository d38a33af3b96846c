"""The periodic box in 2D and 3D: the particle state, the two backends, the time loop, the memory they need.

One scheme with the 1D solver (see :mod:`sph.solver.boxloops` for the equations): fixed h, summation density
with the self term, the symmetric P_i/rho_i^2 + P_j/rho_j^2 momentum equation, the energy equation, the
kick-drift-kick leapfrog, no viscosity. A scene (:mod:`sph.scenes.boxlattice`) fills a :class:`BoxState`;
the solver imports no scene.

* ``numba``: the cell-list loops of :mod:`sph.solver.boxloops` rendered for the kernel (:mod:`sph.solver.boxgen`),
  serial or over numba's threads (bit-identical results), the whole time loop compiled: no Python per step
  (it returns to Python every :data:`CHUNK` particle-steps, for signals and progress lines).
* ``reference``: :mod:`sph.solver.boxreference`, numpy over all N x N pairs with the minimum image (tests, small N),
  stepped from Python with the same arithmetic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from kernelsym.errors import KernelError

BACKENDS = ("numba", "reference")
CHUNK = 2_000_000
"""Particle-steps per call of the compiled time loop."""
STOPPED = 8
"""``code`` of a run stopped by its scene's condition (:data:`sph.solver.boxloops.STOPPED`)."""


def bytes_per_particle(dim: int, neighbours: float | None = None) -> int:
    """Memory of the numba backend per particle: the state x, v, a, vh (D each), e, m, rho, de, eh and the
    cell-ordered copies xs, vs, accs, xref (D each), es, ms, rhos, Ps, cs, des, moved (float64); cell, order,
    listed (int64); x0 and one projection basis (D each, the scenes' observers); the neighbour list
    (:func:`neighbour_slots` int32 entries at the neighbour number within c h + skin) at ``neighbours`` per
    particle within c h (default: the M4 spline's at alpha = 1.3, the benchmarks' scene: 21.2 in 2D, 73.6 in
    3D). The passes' halo rows (one row of cells per block) are a few per cent of the copies."""
    floats = 4 * dim + 5 + 4 * dim + 7 + 2 * dim
    if neighbours is None:
        neighbours = _BALL[dim] * 2.6 ** dim
    return 8 * (floats + 3) + CELL_BYTES + 4 * neighbour_slots(neighbours * (1 + SKIN) ** dim)


CELL_BYTES = 8
"""The cells' counts and starts (16 bytes per cell), per particle at 2 or more particles per cell (a cell holds
(c alpha)^D particles on average: 6.8 in 2D, 17.6 in 3D at alpha = 1.3)."""


def reference_bytes(n: int, dim: int) -> float:
    """Memory of the reference backend: about 10 float64 N x N arrays and the N x N x D separations (twice)."""
    return 8.0 * n * n * (10 + 2 * dim)


@dataclass
class BoxState:
    """Positions (N, D) inside the box [0, L_1) x ... x [0, L_D), velocities (N, D), energies and masses (N).

    ``rho``, ``a`` (N, D) and ``de`` are filled by a backend.
    """

    x: np.ndarray
    v: np.ndarray
    e: np.ndarray
    m: np.ndarray
    lengths: np.ndarray
    rho: np.ndarray = field(init=False)
    a: np.ndarray = field(init=False)
    de: np.ndarray = field(init=False)

    def __post_init__(self):
        self.x = np.ascontiguousarray(self.x, dtype=float)
        self.v = np.ascontiguousarray(self.v, dtype=float)
        self.e = np.ascontiguousarray(self.e, dtype=float)
        self.m = np.ascontiguousarray(self.m, dtype=float)
        self.lengths = np.ascontiguousarray(self.lengths, dtype=float)
        self.rho = np.zeros(len(self.x))
        self.a = np.zeros_like(self.x)
        self.de = np.zeros(len(self.x))

    @property
    def dim(self) -> int:
        return self.x.shape[1]


@dataclass(frozen=True)
class Outcome:
    """How a run ended: ``steps`` done, ``pairs`` summed over its evaluations, the smallest pair distance seen,
    ``stopped`` (the scene's condition was met) and ``failure`` None or (step, time, particle, reason)."""

    steps: int
    pairs: int
    nearest: float
    stopped: bool
    failure: dict | None


SPAN = 1
"""Cells per reach: a cell's side is at least c h / SPAN, and a particle gathers over the (2 SPAN + 1)^D cells
around its own. SPAN = 2 tests fewer pairs (3.7 per pair within reach in 3D instead of 6.4) but leaves about
2 particles per cell at alpha = 1.3, and the loops' work per pair of cells then dominates: measured on one
evaluation (alternating, load ~10), span 1 took 3.1-4.0 us per particle against 4.2-5.8 with span 2 in 2D
(10^4 particles), 8.6-10.4 against 10.1-12.8 in 3D (27 000). The loops (:mod:`sph.solver.boxloops`) work the
neighbour cells out per pair of cells; :func:`neighbour_table` writes them down (the yardstick's way, and the
tests')."""


def cells(lengths, reach: float, radius: float | None = None) -> np.ndarray:
    """Cells per axis, floor(SPAN L_a / radius) >= 1 (radius: the neighbour lists' reach, c h + skin; default
    ``reach``); refuses a box not wider than 2 reach (one image within reach)."""
    lengths = np.asarray(lengths, dtype=float)
    if not np.all(lengths > 2 * reach):
        raise KernelError(f"the box ({' x '.join(f'{x:.4g}' for x in lengths)}) must be wider than twice the "
                          f"kernel's reach c h = {reach:.4g} on every axis: give more particles or a smaller alpha")
    return np.maximum(np.floor(SPAN * lengths / (reach if radius is None else radius)), 1).astype(np.int64)


SKIN = 0.1
"""The neighbour lists' skin, a fraction of c h: they hold the pairs within (1 + SKIN) c h and are built again
only once a particle has moved :data:`sph.solver.boxloops.KEEP` skins (0.045 c h) since the last build (a
Verlet list). The cells' side is then at least (1 + SKIN) c h, and the lists are (1 + SKIN)^D longer than the
pairs within reach (1.21 in 2D, 1.33 in 3D)."""


_BALL = {2: math.pi, 3: 4 * math.pi / 3}


def neighbour_slots(neighbours: float) -> int:
    """Entries of a particle's neighbour list: 0.9 times the mean neighbour number plus 8. A list holds each
    pair once (the partners after the particle in cell order: half the neighbours on average, up to about
    half plus a cell's worth for the first particle of a cell, 24 of a mean of 26.5 on the 2D benchmark
    lattice); a particle with more is searched again when its list is read (the same sums, only slower)."""
    return int(0.9 * neighbours) + 8


def neighbour_list(n: int, dim: int, lengths, reach: float) -> np.ndarray:
    """The (N, slots) int32 neighbour lists of :func:`sph.solver.boxloops.build_lists` for n particles in the
    box at the lists' reach (c h + skin; mean neighbours V_D reach^D n / volume)."""
    if n * 32 >= 2 ** 31:
        raise KernelError(f"the box solver's neighbour lists hold at most {2 ** 31 // 32} particles, got {n}")
    mean = _BALL[dim] * reach ** dim * n / float(np.prod(lengths))
    return np.empty((n, neighbour_slots(mean)), dtype=np.int32)


WORK = ("xs", "vs", "accs", "es", "ms", "rhos", "Ps", "css", "des", "cell", "count", "start", "order", "xref",
        "moved", "listed", "meta")
"""The names of :func:`work_arrays`' buffers, in their order."""


def work_arrays(n: int, dim: int, ncell: np.ndarray) -> tuple:
    """The buffers of :func:`sph.solver.boxloops.derivatives` (:data:`WORK`), allocated once per run (xs, vs,
    accs, xref are (D, N)); ``meta`` = (lists built, builds so far, 0) starts at zero: the first evaluation
    builds the lists."""
    f = np.empty
    total = int(np.prod(ncell))
    return (f((dim, n)), f((dim, n)), f((dim, n)), f(n), f(n), f(n), f(n), f(n), f(n),
            f(n, dtype=np.int64), f(total, dtype=np.int64), f(total + 1, dtype=np.int64), f(n, dtype=np.int64),
            f((dim, n)), f(n), f(n, dtype=np.int64), np.zeros(3, dtype=np.int64))


def neighbour_table(ncell: np.ndarray, lengths: np.ndarray, span: int = SPAN) -> tuple[np.ndarray, np.ndarray]:
    """(around (cells, (2 span + 1)^D), shift (cells, (2 span + 1)^D, D)): the cells around each cell (offsets
    -span .. span per axis, the last axis fastest, as the cells are numbered) and the image offset of each, a
    multiple of L_a per axis, such that x_i - shift - x_j is the separation of the image of j next to i's cell.
    On an axis with fewer than 2 span + 1 cells a cell comes in under several offsets, each with its own image."""
    dim = len(ncell)
    index = np.stack(np.unravel_index(np.arange(int(np.prod(ncell))), tuple(ncell)), axis=1)
    offsets = np.stack(np.meshgrid(*[np.arange(-span, span + 1)] * dim, indexing="ij"), axis=-1).reshape(-1, dim)
    raw = index[:, None, :] + offsets[None, :, :]
    around = np.ravel_multi_index(tuple(np.mod(raw, ncell).transpose(2, 0, 1)), tuple(ncell))
    shift = np.floor_divide(raw, ncell) * np.asarray(lengths)
    return np.ascontiguousarray(around, dtype=np.int64), np.ascontiguousarray(shift, dtype=float)


class NumbaBox:
    """The numba backend bound to one kernel (normalised in D), box and particle count."""

    def __init__(self, nk, lengths, h: float, reach: float, gamma: float, n: int, parallel: bool = False,
                 skin: float = SKIN):
        from sph.solver.boxgen import box_module

        if parallel:
            import numba

            numba.get_num_threads()  # starts the thread pool (see sph.solver.backends)
        self.module = box_module(nk, parallel)
        self.lengths = np.ascontiguousarray(lengths, dtype=float)
        self.h, self.reach, self.gamma = float(h), float(reach), float(gamma)
        self.radius = self.reach * (1.0 + float(skin))
        if not 0.0 <= skin < 1.0:
            raise KernelError(f"the neighbour lists' skin must be in [0, 1) of c h, got {skin}")
        self.ncell = cells(self.lengths, self.reach, self.radius)
        self.work = work_arrays(n, nk.dim, self.ncell)
        self.near = neighbour_list(n, nk.dim, self.lengths, self.radius)

    @property
    def builds(self) -> int:
        """How many times the neighbour lists were built (the cell sort and the search: every evaluation with
        ``skin = 0``, rarely with the default :data:`SKIN`)."""
        return int(self.work[WORK.index("meta")][1])

    def __call__(self, p: BoxState) -> tuple[int, float]:
        """One evaluation: fills p.rho, p.a, p.de; returns (pairs, smallest pair distance)."""
        pairs, close = self.module.derivatives(p.x, p.v, p.e, p.m, p.rho, p.a, p.de, self.work, self.near,
                                               self.lengths, self.ncell, self.h, self.reach, self.radius,
                                               self.gamma)
        return int(pairs), float(close)

    def advance(self, p: BoxState, dt: float, steps: int, x0, bases, stop_rms=math.inf, stop_near=0.0,
                report=None) -> tuple[Outcome, np.ndarray]:
        """``steps`` leapfrog steps in compiled code; (outcome, record) as :func:`sph.solver.boxloops.advance`.

        ``report(done, steps)`` (optional) is called between chunks (progress lines).
        """
        n = len(p.x)
        vh, eh = np.empty_like(p.v), np.empty_like(p.e)
        bases = np.ascontiguousarray(bases, dtype=float).reshape(-1, n, p.dim)
        record = np.full((int(steps) + 1, bases.shape[0] + 2), np.nan)
        chunk = max(1, CHUNK // max(n, 1))
        state = (0, 0, math.inf, 0)
        while True:
            target = min(int(steps), state[0] + chunk)
            index, code, state = self.module.advance(p.x, p.v, p.e, p.m, p.rho, p.a, p.de, vh, eh, self.work,
                                                     self.near, self.lengths, self.ncell, self.h, self.reach,
                                                     self.radius, self.gamma, float(dt), target, x0, bases, record,
                                                     float(stop_rms), float(stop_near), state)
            if code != 0 or state[0] >= steps:
                break
            if report is not None:
                report(state[0], steps)
        return _outcome(state[0], state[1], state[2], index, code, dt), record[:state[0] + 1]


def _outcome(done, pairs, nearest, index, code, dt) -> Outcome:
    from sph.solver.integrate import REASONS

    failure = None
    if code and code != STOPPED:
        failure = {"step": int(done), "time": done * dt, "particle": int(index), "reason": REASONS[code]}
    return Outcome(int(done), int(pairs), float(nearest), code == STOPPED, failure)


class ReferenceBox:
    """The reference backend (:mod:`sph.solver.boxreference`) with the numba backend's interface."""

    def __init__(self, nk, lengths, h: float, reach: float, gamma: float, n: int, parallel: bool = False):
        self.nk = nk
        self.lengths = np.ascontiguousarray(lengths, dtype=float)
        cells(self.lengths, reach)
        self.h, self.reach, self.gamma = float(h), float(reach), float(gamma)

    def __call__(self, p: BoxState) -> tuple[int, float]:
        from sph.solver.boxreference import derivatives

        return derivatives(p, self.nk, self.h, self.reach, self.gamma)

    def advance(self, p: BoxState, dt: float, steps: int, x0, bases, stop_rms=math.inf, stop_near=0.0,
                report=None) -> tuple[Outcome, np.ndarray]:
        """The same leapfrog, stepped from Python."""
        from sph.solver.boxreference import check, observe

        n = len(p.x)
        bases = np.asarray(bases, dtype=float).reshape(-1, n, p.dim)
        record = np.full((int(steps) + 1, bases.shape[0] + 2), np.nan)
        pairs, close = self(p)
        record[0, :-1], record[0, -1] = observe(p, x0, bases), close
        lowest, done = close, 0
        index, code = check(p)
        while code == 0 and done < steps:
            vh = p.v + 0.5 * dt * p.a
            eh = p.e + 0.5 * dt * p.de
            p.x += dt * vh
            p.v[:] = vh + 0.5 * dt * p.a
            p.e[:] = eh + 0.5 * dt * p.de
            p.x[:] = np.where(p.x >= p.lengths, p.x - p.lengths, np.where(p.x < 0.0, p.x + p.lengths, p.x))
            p.x[:] = np.where(p.x >= p.lengths, 0.0, p.x)
            more, close = self(p)
            p.v[:] = vh + 0.5 * dt * p.a
            p.e[:] = eh + 0.5 * dt * p.de
            done += 1
            pairs += more
            lowest = min(lowest, close)
            record[done, :-1], record[done, -1] = observe(p, x0, bases), close
            index, code = check(p)
            if code == 0 and (record[done, -2] >= stop_rms or close < stop_near):
                code = STOPPED
            if report is not None and done % 100 == 0:
                report(done, steps)
        return _outcome(done, pairs, lowest, index, code, dt), record[:done + 1]


def make(backend: str, nk, lengths, h: float, reach: float, gamma: float, n: int, parallel: bool = False,
         skin: float = SKIN):
    """The box backend ``backend`` (``numba`` or ``reference``) for ``n`` particles in the box ``lengths``
    (``skin``: the numba backend's neighbour-list skin, a fraction of c h, :data:`SKIN`)."""
    if backend == "numba":
        return NumbaBox(nk, lengths, h, reach, gamma, n, parallel, skin)
    if backend == "reference":
        return ReferenceBox(nk, lengths, h, reach, gamma, n, parallel)
    raise KernelError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
