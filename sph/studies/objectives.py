"""Simulation objectives for ``kernelsym design`` (the plug-ins of :mod:`kernelsym.design.objectives`).

Registered as the entry points ``gresho`` and ``glass`` of the group ``kernelsym.objectives`` (pyproject.toml),
so kernelsym finds them by name without importing sph (sph imports kernelsym, never the reverse).

* ``gresho`` (2D): the Gresho-Chan vortex of :mod:`sph.scenes.gresho` on the box solver, the L1 of v_phi at t_end
  (:func:`sph.studies.gresho.l1_velocity`, the same steps and outputs as ``sph gresho``). The start is a glass
  of the same particle and neighbour number relaxed once per seed with a *fixed* kernel (:data:`GLASS_KERNEL`):
  every candidate then starts from the same positions (common random numbers), and the seed is the noise.
* ``glass`` (2D or 3D): E0, the density noise of the glass relaxed with the candidate kernel itself
  (:func:`sph.studies.glass.relax`, the rule of ``sph glass``) from the seed's random start (the same start for
  every candidate).

A candidate of a family runs on the family's box loops compiled once (:mod:`kernelsym.design.familykernel`,
the family binding of :mod:`sph.solver.boxgen`): its sigma and parameters travel in the carrier array, so an
evaluation costs one simulation, no code generation. A catalogue or designed kernel runs through the solver's
ordinary path (its own generated module, normalised exactly in D). A run that goes unstable gives an infinite
objective (the candidate is infeasible; ``status`` says why).
"""

from __future__ import annotations

import math
import time
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from kernelsym.errors import KernelError

GLASS_KERNEL = "wendland-c4-2d"
"""The kernel that relaxes the Gresho objective's start glasses (the same for every candidate)."""


def _box(nk, lengths, h, reach, gamma, n, x=None):
    """The numba box backend for a kernel, or for a family kernel at parameters x (the carrier)."""
    from sph.solver.box import NumbaBox

    box = NumbaBox(nk, lengths, h, reach, gamma, n, False)
    if getattr(nk, "family_carrier", False):
        box.lengths = nk.carrier(box.lengths, x)
    return box


def _kernel(kernel_or_spec, x, dim):
    """(what the solver is fed, its support) for a Kernel, a catalogue id or a family spec at x."""
    from kernelsym.design.familykernel import FamilySpec, family_kernel

    if isinstance(kernel_or_spec, FamilySpec):
        fk = family_kernel(kernel_or_spec)
        return fk, fk.support
    from sph.studies.boxstudy import numeric_kernel

    kernel = kernel_or_spec
    if isinstance(kernel, str):
        from kernelsym.catalogue import get

        kernel = get(kernel)
    nk = numeric_kernel(kernel, dim)
    if not math.isfinite(nk.support):
        raise KernelError(f"{nk.name}: a simulation objective needs a kernel of finite support")
    return nk, nk.support


@lru_cache(maxsize=16)
def start_glass(particles: int, neighbours: float, seed: int) -> np.ndarray:
    """The Gresho start: a glass relaxed with :data:`GLASS_KERNEL` in [0, 1)^2 (cached per process)."""
    from sph.studies.glass import run_glass

    g = run_glass(GLASS_KERNEL, dim=2, particles=particles, neighbours=neighbours, seed=seed, threads=1)
    if g["status"] != "ok":
        raise KernelError(f"the start glass (seed {seed}) went unstable")
    return g["state"].x / g["box"][0]


def _gresho(nk, support, x, seed, s) -> dict:
    from sph.scenes import gresho as scene
    from sph.studies.gresho import l1_velocity, timestep

    params = scene.scaled({"particles": s["particles"], "neighbours": s["neighbours"], "t_end": s["t_end"],
                           "seed": seed, "ic": "glass"}, support)
    dt0 = timestep(params)
    outputs = params["outputs"]
    per_output = max(1, math.ceil(params["t_end"] / outputs / dt0 - 1e-9))
    dt = params["t_end"] / (outputs * per_output)
    p = scene.init_state(params, start_glass(params["particles"], s["neighbours"], seed))
    solver = _box(nk, params["lengths"], params["h"], support * params["h"], params["gamma"], params["particles"], x)
    solver(p)
    scene.set_pressure(params, p)
    x0, bases = p.x.copy(), np.zeros((0, len(p.x), 2))
    for _ in range(outputs):
        outcome, _ = solver.advance(p, dt, per_output, x0, bases)
        if outcome.failure is not None:
            return {"value": math.inf, "status": f"unstable ({outcome.failure['reason']})"}
    value, _ = l1_velocity(p.x, p.v, params["bins"])
    return {"value": value if math.isfinite(value) else math.inf, "status": "ok" if math.isfinite(value) else
            "not finite", "steps": outputs * per_output}


def _glass(nk, support, x, seed, s) -> dict:
    from sph.scenes import glass as scene
    from sph.studies.glass import density_noise, relax

    params = scene.scaled({"dim": s["dim"], "particles": s["particles"], "neighbours": s["neighbours"],
                           "seed": seed}, support)
    p = scene.init_state(params, scene.random_positions(params))
    solver = _box(nk, params["lengths"], params["h"], support * params["h"], params["gamma"], params["particles"], x)
    run = relax(solver, p, params)
    if run["stopped_by"] == "not finite":
        return {"value": math.inf, "status": "unstable (not finite)"}
    return {"value": density_noise(p.rho)["E0"], "status": "ok", "steps": run["steps"]}


def run_task(task) -> dict:
    """One simulation: task = (objective name, Kernel | catalogue id | FamilySpec, parameters or None, seed,
    settings); {"value", "status", "seconds", ...}. Module level: it runs in pool and Dask workers."""
    name, what, x, seed, settings = task
    started = time.perf_counter()
    objective = OBJECTIVES[name]
    nk, support = _kernel(what, x, settings["dim"])
    try:
        with np.errstate(all="ignore"):
            out = objective.simulate(nk, support, x, seed, settings)
    except KernelError as exc:
        out = {"value": math.inf, "status": f"refused: {exc}"}
    out["seconds"] = time.perf_counter() - started
    return out


@dataclass(frozen=True)
class SimulationObjective:
    """One simulation objective (the interface of :class:`kernelsym.design.objectives.Objective`)."""

    name: str
    dims: tuple[int, ...]
    description: str
    simulate: object
    default_particles: dict

    def settings(self, dim=None, neighbours=None, particles=None, t_end=None) -> dict:
        """The validated settings of a run: dim, neighbours, particles, t_end (KernelError on bad input)."""
        if dim is None:
            dim = self.dims[0]
        if dim not in self.dims:
            raise KernelError(f"--objective {self.name} runs in {' or '.join(map(str, self.dims))}D, not --dim {dim}")
        if neighbours is None:
            raise KernelError(f"--objective {self.name} needs --neighbours N (the neighbour number it is designed "
                              "for, e.g. 32)")
        if not (isinstance(neighbours, (int, float)) and math.isfinite(neighbours) and 4 <= neighbours <= 1000):
            raise KernelError(f"--neighbours must be a number from 4 to 1000, got {neighbours!r}")
        particles = self.default_particles[dim] if particles is None else particles
        out = {"objective": self.name, "dim": int(dim), "neighbours": float(neighbours), "particles": int(particles)}
        if self.name == "gresho":
            out["t_end"] = 1.0 if t_end is None else float(t_end)
            out["glass_kernel"] = GLASS_KERNEL
        elif t_end is not None:
            raise KernelError("--t-end is for --objective gresho (the glass relaxes until it is still)")
        self.check(out)
        return out

    def check(self, s) -> None:
        """Refuse settings the scene refuses (particles, t_end, a box narrower than the kernel's reach), at once."""
        from sph.scenes import glass, gresho
        from sph.solver.box import cells

        if self.name == "gresho":
            params = gresho.scaled({"particles": s["particles"], "neighbours": s["neighbours"], "t_end": s["t_end"]},
                                   2.0)
        else:
            params = glass.scaled({"dim": s["dim"], "particles": s["particles"], "neighbours": s["neighbours"]}, 2.0)
        cells(params["lengths"], 2.0 * params["h"])

    def describe(self, s) -> str:
        if self.name == "gresho":
            return (f"Gresho-Chan L1 of v_phi at t = {s['t_end']:g} (2D, {s['particles']} particles, "
                    f"{s['neighbours']:g} neighbours, glass start relaxed with {s['glass_kernel']} per seed)")
        return (f"glass E0 ({s['dim']}D, {s['particles']} particles, {s['neighbours']:g} neighbours, relaxed from "
                "the seed's random start)")

    @contextmanager
    def executor(self, workers: int = 1, scheduler: str | None = None):
        """A map of :func:`run_task` over a batch of tasks, kept open over many batches (the pool's workers start
        once): ``with objective.executor(2) as run: run(tasks) -> [result, ...]`` (task order)."""
        from sph.studies import pool

        if scheduler is not None:
            client, _ = pool._client(scheduler)
            with client:
                yield lambda tasks: client.gather(client.map(run_task, list(tasks), pure=False))
            return
        if workers <= 1:
            yield lambda tasks: [run_task(t) for t in tasks]
            return
        with pool.process_pool(workers) as executor:
            yield lambda tasks: [f.result() for f in pool.submit_all(executor, run_task, list(tasks))]


OBJECTIVES = {
    "gresho": SimulationObjective("gresho", (2,), "Gresho-Chan vortex: L1 of v_phi at t_end", _gresho, {2: 1600}),
    "glass": SimulationObjective("glass", (2, 3), "glass density noise E0", _glass, {2: 1024, 3: 4096}),
}
GRESHO = OBJECTIVES["gresho"]
GLASS = OBJECTIVES["glass"]
