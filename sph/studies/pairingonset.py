"""``sph study pairing-onset``: where a 3D lattice of SPH particles starts to clump, by simulation and by relation.

Dehnen & Aly (2012, MNRAS 425, 1068) state that each B-spline pairs beyond a critical neighbour number while the
Wendland kernels never do. Per kernel and per lattice (sc, bcc, fcc) this study

* **simulates**: the randomly displaced lattice of ``sph pairing --dim 3`` (:func:`sph.studies.boxstudy.
  run_box_pairing`: the periodic box solver, fixed h, no viscosity, displacements of ``noise`` d per component)
  at each neighbour number N = V_3 (R alpha)^3 of ``neighbours``, to ``t_end``; a run **clumps** when two particles
  come closer than half the lattice's nearest-neighbour distance (the run stops there). The simulated onset is
  the smallest N of the grid from which every run clumps, bracketed by the largest N below it that did not;
* **predicts**: the zone-wide relation (:func:`kernelsym.numeric.dispersion.zones`, every branch over the whole
  first Brillouin zone, verdict only) on a finer grid of N (``relation_neighbours``): where the longitudinal
  branch goes negative (``pairs``: the particles clump) and where any branch does (``unstable``: pairs or shears),
  and the first pairing onset bisected to ``ONSET_TOL`` in alpha.

A finite run measures an onset later than the relation's: near the onset the growth rate sigma tends to 0 and a
mode needs ln(0.5 nearest / noise) / sigma to grow (about 6 / sigma for the defaults), and the box holds only its
own wave vectors. A lattice that only shears (a transverse branch unstable) also disorders and may bring two
particles close: ``fastest_branch`` says which branch of the box the relation makes grow fastest.
"""

from __future__ import annotations

import math

import numpy as np

from kernelsym.errors import KernelError
from kernelsym.progress import say

DEFAULT_KERNELS = ("b-spline", "m5-quartic-spline", "q-spline", "wendland-c2-3d", "wendland-c4-3d", "wendland-c6-3d")
"""M4, M5, M6 (the paper's Q-spline), Wendland C2, C4, C6: the kernels of :mod:`sph.studies.kernelstudies`."""
LATTICES = ("sc", "bcc", "fcc")
DEFAULT_NEIGHBOURS = (40.0, 60.0, 90.0, 135.0)
"""The simulated neighbour numbers (M4's relation onsets are 41 on sc, 64 on fcc, 68 on bcc)."""
RELATION_NEIGHBOURS = tuple(round(20.0 * 1.15 ** i, 6) for i in range(23))
"""The relation's grid of N: 20 to 433, 15 % apart."""
ONSET_TOL = 1e-3
"""The relation's onset is bisected to this width in alpha."""
T_END, NOISE, PARTICLES = 80.0, 1e-3, 512
"""The pairing scene's defaults: t_end in d sqrt(rho/p) (d/c = 0.85), displacements in d, the box's target N."""


def one_line(exc: BaseException, limit: int = 300) -> str:
    """An exception as one line of at most ``limit`` characters (a numba typing error spans dozens of lines, with
    terminal colour codes)."""
    import re

    text = " ".join(re.sub(r"\x1b\[[0-9;]*m", "", str(exc)).split()) or type(exc).__name__
    if not isinstance(exc, KernelError):
        text = f"{type(exc).__name__}: {text}"
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _kernel(kernel):
    from kernelsym import catalogue

    return catalogue.get(kernel) if isinstance(kernel, str) else kernel


def _kernel_id(kernel) -> str:
    return kernel if isinstance(kernel, str) else kernel.id


def _numeric(kernel):
    from kernelsym.numeric.codegen import numeric

    nk = numeric(_kernel(kernel), 3)
    if not math.isfinite(nk.support):
        raise KernelError(f"{nk.kernel_id}: the neighbour number N = V_3 (R alpha)^3 needs a finite support R "
                          "(give alpha instead: sph pairing --dim 3 --alpha A)")
    return nk


def box_cells(support: float, alpha: float, lattice: str, particles: int = PARTICLES) -> tuple[int, int, int]:
    """The cubic box of whole lattice cells nearest to ``particles`` that is wider than twice the kernel's reach
    R alpha d by at least one cell (the box solver needs more than twice)."""
    from kernelsym.numeric.lattices import get

    lat = get(lattice, 3)
    edge, basis = lat.cell()
    edge = float(edge[0])
    n = max(1, round((particles / len(basis)) ** (1.0 / 3.0)))
    n = max(n, math.floor(2.0 * support * alpha / edge) + 2)
    return n, n, n


# -- the relation ---------------------------------------------------------------------------------------------

def _runs(grid, flags) -> list[list[float]]:
    """The runs of consecutive True in ``flags`` as [first, last] grid values."""
    out, start = [], None
    for i, f in enumerate(list(flags) + [False]):
        if f and start is None:
            start = i
        elif not f and start is not None:
            out.append([grid[start], grid[i - 1]])
            start = None
    return out


def relation_onset(kernel, lattice: str, neighbours=RELATION_NEIGHBOURS, tol: float = ONSET_TOL,
                   zone_cache: dict | None = None) -> dict:
    """The zone-wide relation on ``lattice`` at each N of ``neighbours``: ``pairs`` (longitudinal branch negative)
    and ``unstable`` (any branch), None where undefined; the N runs where each holds; and ``onset``: the first N
    that pairs with the grid point before it not pairing, bisected to ``tol`` in alpha (``{"alpha", "neighbours"}``;
    ``"below_grid": true`` when the first grid point already pairs; None when nothing pairs).

    ``zone_cache`` (a dict; None: a new one) keeps every zone under (kernel id, alpha, lattice, decide), the
    pattern of :func:`kernelsym.report.stability.cached_zone`."""
    from kernelsym.numeric.dispersion import UndefinedRelation, zones
    from kernelsym.numeric.lattices import alpha_for_neighbours, neighbours_for_alpha

    nk = _numeric(kernel)
    cache = {} if zone_cache is None else zone_cache
    grid = [float(n) for n in neighbours]
    alphas = [alpha_for_neighbours(nk.support, 3, n) for n in grid]

    def verdicts(values, decide):
        todo = [a for a in values if (nk.kernel_id, a, lattice, decide) not in cache]
        if todo:
            for a, z in zip(todo, zones(nk, todo, 3, lattice, decide=decide), strict=True):
                cache[(nk.kernel_id, a, lattice, decide)] = z
        out = []
        for a in values:
            z = cache[(nk.kernel_id, a, lattice, decide)]
            out.append(None if isinstance(z, UndefinedRelation) else bool(z.pairs if decide == "pairs" else
                                                                         not z.stable))
        return out

    pairs, unstable = verdicts(alphas, "pairs"), verdicts(alphas, "stable")
    onset = None
    first = next((i for i, p in enumerate(pairs) if p), None)
    if first == 0:
        onset = {"alpha": alphas[0], "neighbours": grid[0], "below_grid": True}
    elif first is not None:
        good, bad = alphas[first - 1], alphas[first]
        while bad - good > tol:
            mid = round(0.5 * (good + bad), 12)
            flag = verdicts([mid], "pairs")[0]
            good, bad = (good, mid) if flag else (mid, bad)  # undefined counts as pairing: never a false "stable"
        onset = {"alpha": bad, "neighbours": neighbours_for_alpha(nk.support, 3, bad), "below_grid": False}
    undefined = [n for n, p in zip(grid, pairs, strict=True) if p is None]
    return {"kernel": nk.kernel_id, "lattice": lattice, "neighbours": grid, "alpha": alphas, "pairs": pairs,
            "unstable": unstable, "pairs_ranges": _runs(grid, [bool(p) for p in pairs]),
            "unstable_ranges": _runs(grid, [bool(u) for u in unstable]), "undefined": undefined, "onset": onset}


# -- the simulation -------------------------------------------------------------------------------------------

def run_task(task: dict) -> dict:
    """One perturbed-lattice run (module level: picklable for the pool): the study's row."""
    from sph.studies.boxstudy import run_box_pairing

    nk = _numeric(task["kernel"])
    from kernelsym.numeric.lattices import alpha_for_neighbours

    alpha = alpha_for_neighbours(nk.support, 3, task["neighbours"])
    cells = box_cells(nk.support, alpha, task["lattice"], task["particles"])
    r = run_box_pairing(task["kernel"], dim=3, lattice=task["lattice"], alpha=alpha, cells=cells,
                        noise=task["noise"], t_end=task["t_end"], seed=task["seed"], backend=task["backend"])
    g = r["growth_rate"]
    return {"kernel": r["kernel"], "lattice": task["lattice"], "neighbours": task["neighbours"], "alpha": alpha,
            "particles": r["particles"], "cells": list(cells), "clumped": bool(r["paired"]),
            "clumped_at": r["paired_at"], "min_separation_over_nearest": r["min_separation_over_nearest"],
            "fastest_branch": g["branch"], "growth_predicted": g["predicted"], "growth_measured": g["measured"],
            "pairs_predicted": r["pairs_predicted"], "failure": r["failure"], "steps": r["steps"],
            "t_end": r["t_end"], "run_s": r["run_s"],
            "wall_s_per_step": r["run_s"] / r["steps"] if r["steps"] else None, "status": "ok", "error": None}


def simulated_onset(rows: list[dict]) -> dict:
    """From one (kernel, lattice)'s runs: ``onset`` = the smallest N from which every run clumps, ``below`` = the
    largest N under it that did not (None: it clumped at the smallest N), ``clumped`` = the N that clumped;
    ``onset`` None when the largest N did not clump (``clumped`` may still hold smaller N)."""
    done = sorted((r for r in rows if r.get("error") is None), key=lambda r: r["neighbours"])
    clumped = [r["neighbours"] for r in done if r["clumped"]]
    onset = below = None
    if done and done[-1]["clumped"]:
        i = len(done) - 1
        while i > 0 and done[i - 1]["clumped"]:
            i -= 1
        onset = done[i]["neighbours"]
        below = done[i - 1]["neighbours"] if i > 0 else None
    return {"onset": onset, "below": below, "clumped": clumped, "runs": len(done),
            "largest": done[-1]["neighbours"] if done else None}


def _warm(kernels, backend: str) -> None:
    """Compile (or load) each kernel's 3D box loops here, once, before a pool's workers load them from the cache."""
    from sph.studies.boxstudy import run_box_pairing

    for k in kernels:
        run_box_pairing(k, dim=3, lattice="sc", alpha=1.0, cells=(5, 5, 5), t_end=0.2, backend=backend)


def run_study(kernels=(), *, lattices=LATTICES, neighbours=None, relation_neighbours=RELATION_NEIGHBOURS,
              t_end: float = T_END, noise: float = NOISE, seed: int = 1, particles: int = PARTICLES,
              backend: str = "numba", workers: int = 1, scheduler=None, relation: bool = True) -> dict:
    """The study's JSON dict: ``rows`` (one run per kernel, lattice and N), ``relation`` and ``onsets`` per kernel
    and lattice (``{kernel, lattice, relation, relation_unstable, simulation}``), the set-up, ``status``."""
    from kernelsym.numeric.lattices import get
    from sph.studies.pool import execute

    neighbours = tuple(DEFAULT_NEIGHBOURS if neighbours is None else neighbours)
    for name, values in (("neighbours", neighbours), ("relation neighbours", tuple(relation_neighbours))):
        if not values or not all(isinstance(n, (int, float)) and not isinstance(n, bool) and math.isfinite(n)
                                 and n > 0 for n in values):
            raise KernelError(f"{name} must be positive numbers, got {values!r}")
    for name, value in (("t_end", t_end), ("noise", noise)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise KernelError(f"{name} must be a positive number, got {value!r}")
    lattices = tuple(lattices)
    for lat in lattices:
        get(lat, 3)  # a KernelError naming the lattices for an unknown one
    kernels = list(DEFAULT_KERNELS if not kernels else kernels)
    for k in kernels:
        _numeric(k)  # an infinite support or a kernel not normalisable in 3D: refused before any run
    ids = [_kernel_id(k) for k in kernels]
    tasks = [{"kernel": k, "lattice": lat, "neighbours": float(n), "t_end": float(t_end), "noise": float(noise),
              "seed": seed, "particles": int(particles), "backend": backend}
             for k in kernels for lat in lattices for n in sorted(neighbours)]
    if workers > 1 or scheduler is not None:
        _warm(kernels, backend)
    done = [0]

    def on_result(row):
        done[0] += 1
        what = "clumped" if row.get("clumped") else "error" if row.get("error") else "no clumping"
        say(f"sph study pairing-onset: {done[0]} of {len(tasks)} runs done ({row['kernel']}, {row['lattice']}, "
            f"N = {row['neighbours']:g}: {what})")

    def on_error(task, exc):
        return {"kernel": _kernel_id(task["kernel"]), "lattice": task["lattice"], "neighbours": task["neighbours"],
                "clumped": None, "status": "error", "error": one_line(exc)}

    rows = execute(run_task, tasks, workers=workers, scheduler=scheduler, on_result=on_result, on_error=on_error)
    rel = {}
    if relation:
        for k, kid in zip(kernels, ids, strict=True):
            cache: dict = {}
            for lat in lattices:
                say(f"sph study pairing-onset: the relation for {kid} on {lat}")
                rel.setdefault(kid, {})[lat] = relation_onset(k, lat, relation_neighbours, zone_cache=cache)
    onsets = []
    for kid in ids:
        for lat in lattices:
            sim = simulated_onset([r for r in rows if r["kernel"] == kid and r["lattice"] == lat])
            r = rel.get(kid, {}).get(lat)
            onsets.append({"kernel": kid, "lattice": lat, "simulation": sim,
                           "relation": None if r is None else r["onset"],
                           "relation_pairs_ranges": None if r is None else r["pairs_ranges"],
                           "relation_unstable_ranges": None if r is None else r["unstable_ranges"]})
    steps_s = [r["wall_s_per_step"] for r in rows if r.get("wall_s_per_step")]
    return {"study": "pairing-onset", "quantity": "clumped", "dim": 3, "kernels": ids, "lattices": list(lattices),
            "neighbours": sorted(float(n) for n in neighbours),
            "relation_neighbours": [float(n) for n in relation_neighbours] if relation else None,
            "t_end": float(t_end), "noise": float(noise), "seed": seed, "particles": int(particles),
            "backend": backend, "rows": rows, "relation": rel, "onsets": onsets,
            "run_s": float(np.sum([r.get("run_s") or 0.0 for r in rows])),
            "median_wall_s_per_step": float(np.median(steps_s)) if steps_s else None,
            "title": f"pairing onset against neighbours: 3D, {', '.join(lattices)}, t_end = {t_end:g}, "
                     f"noise {noise:g} d",
            "status": "ok" if all(r.get("error") is None for r in rows) else "incomplete"}
