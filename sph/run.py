"""The library entry: :func:`run_shocktube` runs the paper's shock tube with one kernel.

A pure function of picklable inputs (a :class:`~kernelsym.kernel.Kernel` pickles; a
catalogue id works too), so it can run in a worker process. It returns a
:class:`ShockTubeResult`: the diagnostics (``to_json()``, the pinned JSON layout) and
the final particle arrays for plotting.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from kernelsym.errors import KernelError
from kernelsym.progress import say, waiting
from sph import limits
from sph.exact import norms
from sph.scenes import shocktube as scene
from sph.solver import precompile
from sph.solver.backends import BACKENDS, Physics, make, prepare_kernel, prepare_solver
from sph.solver.integrate import integrate
from sph.solver.truncation import cut_radius, lost_mass

SMALL = 2048  # below this many particles (two blocks of the pair loops) one thread is faster


@dataclass
class ShockTubeResult:
    """Diagnostics of one run (``to_json``), the exact solution (:class:`sph.exact.riemann.RiemannSolution`)
    and the real particles' final state, in their initial order (x, rho, v, p, e)."""

    summary: dict
    solution: object = field(repr=False)
    x: np.ndarray = field(repr=False)
    rho: np.ndarray = field(repr=False)
    v: np.ndarray = field(repr=False)
    p: np.ndarray = field(repr=False)
    e: np.ndarray = field(repr=False)

    @property
    def status(self) -> str:
        return self.summary["status"]

    def to_json(self) -> dict:
        """The pinned JSON dict (a deep copy; NaN never occurs, missing values are None)."""
        import copy

        return copy.deepcopy(self.summary)


def _kernel(kernel):
    from kernelsym import catalogue

    return catalogue.get(kernel) if isinstance(kernel, str) else kernel


def _steps(steps, t_end, dt) -> int:
    if steps is None:
        if not (isinstance(t_end, (int, float)) and math.isfinite(t_end) and t_end > 0):
            raise KernelError(f"t_end must be a positive number, got {t_end!r}")
        return max(1, round(t_end / dt))
    if not isinstance(steps, (int, np.integer)) or isinstance(steps, bool) or steps < 1:
        raise KernelError(f"steps must be an integer >= 1, got {steps!r}")
    return int(steps)


def _threads(threads, n):
    import numba

    if threads is None:
        return 1 if n < SMALL else numba.config.NUMBA_NUM_THREADS
    if not isinstance(threads, int) or not 1 <= threads <= numba.config.NUMBA_NUM_THREADS:
        raise KernelError(f"threads must be 1..{numba.config.NUMBA_NUM_THREADS}, got {threads!r}")
    return threads


def _warm_up(backend, nk, physics, params, parallel):
    """Compile (or load from numba's cache) every function on a tiny scene: 1 step."""
    tiny_params = scene.scaled({**params, "particles": 20, "h": None, "dt": None})
    cut = physics.reach / physics.h
    tiny = scene.init_particles(tiny_params, cut)
    tiny_physics = Physics(tiny_params["h"], cut * tiny_params["h"], physics.gamma, physics.alpha, physics.beta)
    integrate(tiny, make(backend, nk, tiny_physics, tiny.x.size, parallel), 1e-6, 1, parallel)


def run_shocktube(kernel, *, particles: int = 400, h: float | None = None, dt: float | None = None,
                  steps: int | None = None, t_end: float = 0.15, visc_alpha: float = 1.0, visc_beta: float = 1.0,
                  boundary: str = "ghost", placement: str = "cell", backend: str = "numba",
                  cutoff: float | None = None, window=norms.WINDOW, threads: int | None = None) -> ShockTubeResult:
    """Run the shock tube (paper Sect. 5) with ``kernel`` and return its diagnostics and final state.

    Parameters
    ----------
    kernel : Kernel or str
        The kernel, or a catalogue id.
    particles : int
        N, a positive multiple of 5; the scene is scaled by 400/N (see :mod:`sph.scenes.shocktube`).
    h, dt : float, optional
        Smoothing length and time step; default the paper's (0.015, 0.003) times 400/N.
    steps : int, optional
        Number of steps; default round(t_end / dt).
    visc_alpha, visc_beta : float
        Monaghan's viscosity coefficients a, b (Pi_ij).
    boundary : {"ghost", "none"}, placement : {"cell", "edge", "liu"}
        End treatment and particle placement (see :mod:`sph.scenes.shocktube`).
    backend : {"numba", "reference"}
    cutoff : float, optional
        Truncation radius (units of h) for infinite-support kernels (default 3).
    window : (float, float)
        Where the error norms are taken.
    threads : int, optional
        numba threads (default: 1 below 2048 particles, else all).
    """
    from kernelsym.numeric.codegen import numeric

    kernel = _kernel(kernel)
    params = scene.scaled({"particles": particles, "h": h, "dt": dt, "boundary": boundary,
                           "placement": placement})
    steps = _steps(steps, t_end, params["dt"])
    for name, value in (("visc_alpha", visc_alpha), ("visc_beta", visc_beta)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
            raise KernelError(f"{name} must be a number >= 0, got {value!r}")
    lo, hi = (tuple(window) + (None, None))[:2] if isinstance(window, (tuple, list)) else (None, None)
    if not (isinstance(lo, (int, float)) and isinstance(hi, (int, float)) and math.isfinite(lo)
            and math.isfinite(hi) and lo < hi and len(window) == 2):
        raise KernelError(f"window must be two finite numbers (lo, hi) with lo < hi, got {window!r}")
    if backend not in BACKENDS:
        raise KernelError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    t0 = time.perf_counter()
    helped = len(precompile.log())
    threads = _threads(threads, params["particles"])
    if backend == "numba" and precompile.enabled():
        from kernelsym.numeric.codegen import generated

        prepare_compile(threads > 1, new_kernel=not generated(kernel, 1))
    nk = numeric(kernel, 1)
    cut = cut_radius(nk, cutoff)
    est = limits.check(params, cut, backend, window, steps)  # sizes and ranges refused before anything is allocated
    if est["seconds"] > 10:
        say(f"shock tube {kernel.id}: {steps} steps of about {est['pairs']:.3g} pairs, roughly "
            f"{est['seconds']:.0f} s (estimate)")
    physics = Physics(params["h"], cut * params["h"], params["gamma"], float(visc_alpha), float(visc_beta))
    if backend == "numba":
        prepare_kernel(nk)
    result = _run(kernel, nk, cut, physics, params, steps, backend, window, threads, t0)
    result.summary["timing"]["compile_helper"] = precompile.log()[helped:]
    return result


def prepare_compile(parallel: bool, new_kernel: bool = False) -> None:
    """In a compile session (:mod:`sph.solver.precompile`, opened by ``sph shocktube``): the time loop to a
    helper process if numba has not cached it; else, for a kernel SymPy has still to print (``new_kernel``),
    a helper started now, to compile its force block later (it readies numba meanwhile). Called before the
    kernels are read (with a hint from the cache folder's file names) and again by :func:`run_shocktube`."""
    if not precompile.enabled():
        return
    prepare_solver(parallel)
    if new_kernel:
        precompile.start()


def scene_criteria(nk, params: dict) -> dict:
    """Criteria 1 and 3 at the scene's own alpha = h/d of each side (the paper's grid stops at alpha = 1.5).

    ``{"left"|"right": {"alpha", "M", "N", "N_u"}}``: M = M(0, alpha), the density a particle of the
    undisturbed lattice gets from Eq. (13) over the exact one (rho_a = (m/d) M(0, alpha)); N = the N(u/d, alpha)
    of largest |N| over u/d in [0, 1/2] (step 1/100), at u/d = N_u. The lattice sums use the untruncated kernel
    (for an infinite one the solver's cut-off loses ``lost_mass_fraction`` more).
    """
    from kernelsym.numeric.criteria import _q_cut
    from kernelsym.numeric.lattice import lattice_sums

    _, _, d_left, d_right = scene.spacings(params)
    u = np.linspace(0.0, 0.5, 51)
    out = {}
    for side, d in (("left", d_left), ("right", d_right)):
        alpha = params["h"] / d
        M, N = lattice_sums(nk, u, [alpha], None, _q_cut(nk))
        worst = int(np.argmax(np.abs(N[:, 0])))
        out[side] = {"alpha": alpha, "M": float(M[0, 0]), "N": float(N[worst, 0]), "N_u": float(u[worst])}
    return out


def _regions(x, rho, sol, t_end, h, window) -> dict:
    """The density L1 split by region of the exact solution (:func:`sph.exact.norms.region_errors`)."""
    from sph.exact.riemann import sample_profile

    exact = sample_profile(sol, x, t_end)["density"]
    return {"density": norms.region_errors(x, rho, exact, sol, t_end, h, window)}


def _evidence(x, rho, v, pressure, m, e, sol, outcome, params, before, scale) -> dict | None:
    """Evidence of (in)stability that does not hang on dt: the gas that should be at rest, and energy.

    At the run's last time (the end time, or the failure step for an unstable run): velocity rms and
    the undisturbed states where the exact gas is at rest (:func:`sph.exact.norms.rest_evidence`), and
    the relative energy change (the ghosts' heat counted). None when a field is no longer finite.
    """
    if not all(np.all(np.isfinite(a)) for a in (x, rho, v, pressure, e)):
        return None
    t = outcome.steps * params["dt"]
    rest = norms.rest_evidence(x, rho, v, pressure, sol, t, params["h"])
    cons = norms.conservation(before, norms.totals(m, v, e), outcome.impulse, outcome.heat, scale)
    return {"time": t, "velocity_rms_at_rest": rest["velocity_rms"], "energy_error": cons["energy"],
            "undisturbed": {s: rest[s] for s in ("left", "right")}, "rest_bounds": rest["bounds"]}


def _run(kernel, nk, cut, physics, params, steps, backend, window, threads, t0) -> ShockTubeResult:
    import numba

    saved = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        parallel = threads > 1
        with waiting(f"compiling the pair loops for {kernel.id} (once; numba caches them on disk)"):
            criteria = scene_criteria(nk, params)  # compiled here while a compile helper works on the solver
            _warm_up(backend, nk, physics, params, parallel)
        compile_s = time.perf_counter() - t0
        p = scene.init_particles(params, cut)
        derivatives = make(backend, nk, physics, p.x.size, parallel)
        real = p.real
        before = norms.totals(p.m[real], p.v[real], p.e[real])
        t1, c1 = time.perf_counter(), time.process_time()
        outcome = integrate(p, derivatives, params["dt"], steps, parallel)
        run_s, cpu_s = time.perf_counter() - t1, time.process_time() - c1
    finally:
        numba.set_num_threads(saved)
    order = np.argsort(p.ids[real], kind="stable")
    x, rho, v, e, m = (a[real][order] for a in (p.x, p.rho, p.v, p.e, p.m))
    pressure = (params["gamma"] - 1.0) * rho * e
    left, right = scene.initial_states(params)
    sol = norms.exact_solution(left, right, params["gamma"])
    t_end = steps * params["dt"]
    ok = outcome.failure is None
    fields = {"density": rho, "pressure": pressure, "velocity": v, "energy": e}
    errors = norms.error_norms(x, fields, sol, t_end, window, volume=m / rho) if ok else \
        {f: dict(norms.EMPTY) for f in norms.FIELDS}
    scale = float(np.sum(p.m[real] * np.where(x < 0, math.sqrt(params["gamma"] * left[2] / left[0]),
                                              math.sqrt(params["gamma"] * right[2] / right[0]))))
    conservation = norms.conservation(before, norms.totals(m, v, e), outcome.impulse, outcome.heat, scale) \
        if ok else {"mass": None, "momentum": None, "energy": None}
    summary = {
        "kernel": kernel.id, "particles": params["particles"], "h": params["h"], "dt": params["dt"],
        "steps": steps, "t_end": t_end,
        "courant": norms.courant(left, right, params["gamma"], params["dt"], params["h"]),
        "status": "ok" if ok else "unstable", "failure": outcome.failure, "errors": errors,
        "shock_position": norms.shock_position(x, pressure, sol) if ok else None,
        "exact": norms.exact_summary(sol, t_end), "conservation": conservation,
        "timing": {"compile_s": compile_s, "run_s": run_s, "pairs": outcome.pairs,
                   "ns_per_pair": run_s * 1e9 / outcome.pairs if outcome.pairs else None, "cpu_s": cpu_s},
        "name": kernel.name, "backend": backend, "boundary": params["boundary"], "placement": params["placement"],
        "cutoff": cut, "lost_mass_fraction": lost_mass(nk, cut), "visc_alpha": physics.alpha,
        "visc_beta": physics.beta, "window": list(window), "threads": threads,
        "regions": _regions(x, rho, sol, t_end, params["h"], window) if ok else None,
        "evidence": _evidence(x, rho, v, pressure, m, e, sol, outcome, params, before, scale),
        "scene_criteria": criteria,
    }
    return ShockTubeResult(summary, sol, x, rho, v, pressure, e)
