"""The largest stable Courant number of each kernel on the paper's scene.

With c_max = max sqrt(gamma p / rho) over the initial states (the left state's,
sqrt(1.4) ~ 1.183), a Courant number C sets the time step and the step count

.. math::

    \\Delta t = C h / c_{max}, \\qquad n = \\operatorname{round}(t_{end} / \\Delta t), \\quad t_{end} = 0.15,

(the paper's dt = 0.003 at h = 0.015 is C ~ 0.237). "Unstable" is the solver's own
detection (:mod:`sph.solver.integrate`): a non-finite value, rho <= 0, e <= 0 or a particle past
the boundary ghosts; its failure record (step, time, particle, reason) is kept.

The scan runs the whole coarse grid :data:`GRID`; the stability edge is taken at the first
unstable grid value C_u after stable ones, and bisected between the grid value below it
(stable) and C_u down to :data:`TOL`: ``max_stable_courant`` is the last stable value,
``first_unstable_courant`` the first unstable one. A kernel unstable already at the first
grid value has no stable Courant number (None); one stable on the whole grid has no
first unstable value (None).

The bisection assumes that the stable Courant numbers form one interval [0, C_edge]. That
is checked, not assumed: the scene's own time step (the paper's dt = 0.003, C = 0.2366) is
run as well (``scene_run``), and every stable run above ``first_unstable_courant`` (grid or
scene) is listed in ``stable_above_edge``, an unstable scene run below ``max_stable_courant``
in ``unstable_below_edge``; ``one_stable_interval`` is False when either is not empty. Then
``max_stable_courant`` is only the top of the lowest stable interval (None when the first
grid value fails). Quadric 2 is the case in point: stable at the paper's dt, yet unstable at
every grid value from 0.05 to 1.5.
"""

from __future__ import annotations

import math

from sph.scenes import shocktube as scene

GRID = (0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5)
TOL = 0.01
T_END = 0.15


def c_max(particles: int = 400) -> float:
    """The largest initial sound speed sqrt(gamma p / rho) of the scene."""
    params = scene.scaled({"particles": particles})
    return max(math.sqrt(params["gamma"] * p / rho) for rho, _, p in scene.initial_states(params))


def time_step(courant: float, particles: int = 400, t_end: float = T_END) -> tuple[float, int]:
    """(dt, steps) of Courant number ``courant``: dt = C h / c_max, steps = round(t_end / dt)."""
    h = scene.scaled({"particles": particles})["h"]
    dt = courant * h / c_max(particles)
    return dt, max(1, round(t_end / dt))


def _run(kernel, courant: float, dt: float, steps: int, particles: int, placement: str = "cell") -> dict:
    from sph.run import run_shocktube

    s = run_shocktube(kernel, particles=particles, dt=dt, steps=steps, placement=placement).to_json()
    return {"courant": courant, "dt": dt, "steps": steps, "status": s["status"], "failure": s["failure"],
            "L1_density": s["errors"]["density"]["L1"]}


def courant_run(kernel, courant: float, particles: int = 400, t_end: float = T_END, placement: str = "cell") -> dict:
    """One run at Courant number ``courant``: {"courant", "dt", "steps", "status", "failure", "L1_density"}."""
    dt, steps = time_step(courant, particles, t_end)
    return _run(kernel, courant, dt, steps, particles, placement)


def scene_courant(particles: int = 400) -> float:
    """C = c_max dt / h of the scene's own time step (0.003 at h = 0.015, N = 400: C = 0.2366)."""
    params = scene.scaled({"particles": particles})
    return c_max(particles) * params["dt"] / params["h"]


def scene_run(kernel, particles: int = 400, t_end: float = T_END, placement: str = "cell") -> dict:
    """:func:`courant_run` at the scene's own dt (exactly the run of ``sph shocktube``), not dt(C)."""
    dt = scene.scaled({"particles": particles})["dt"]
    return _run(kernel, scene_courant(particles), dt, max(1, round(t_end / dt)), particles, placement)


def _stable(run: dict) -> bool:
    return run["status"] == "ok"


def scan(kernel, grid=GRID, tol: float = TOL, particles: int = 400, t_end: float = T_END,
         placement: str = "cell") -> dict:
    """The grid scan, the bisection of the stability edge and the scene-dt check of one kernel (module doc)."""
    from sph.studies.sweep import kernel_id

    runs = [courant_run(kernel, c, particles, t_end, placement) for c in grid]
    first = next((i for i, r in enumerate(runs) if not _stable(r)), None)
    bisection = []
    if first is None:
        lo, hi, failure = runs[-1]["courant"], None, None
    elif first == 0:
        lo, hi, failure = None, runs[0]["courant"], runs[0]["failure"]
    else:
        lo, hi, failure = runs[first - 1]["courant"], runs[first]["courant"], runs[first]["failure"]
        while hi - lo > tol:
            mid = round(0.5 * (lo + hi), 6)
            run = courant_run(kernel, mid, particles, t_end, placement)
            bisection.append(run)
            if _stable(run):
                lo = mid
            else:
                hi, failure = mid, run["failure"]
    at_scene = scene_run(kernel, particles, t_end, placement)
    stable_above = sorted(r["courant"] for r in (*runs, at_scene) if hi is not None and _stable(r)
                          and r["courant"] > hi)
    # grid and bisection runs below lo are stable by construction: only the scene run can fail there
    unstable_below = [at_scene["courant"]] if lo is not None and not _stable(at_scene) and \
        at_scene["courant"] < lo else []
    return {"kernel": kernel_id(kernel), "max_stable_courant": lo, "first_unstable_courant": hi,
            "failure": failure, "stable_above_edge": stable_above, "unstable_below_edge": unstable_below,
            "one_stable_interval": not (stable_above or unstable_below), "scene_run": at_scene, "scan": runs,
            "bisection": bisection}


def kernel_facts(kernel) -> dict:
    """Beside the dynamics: the 1D Fourier sign (Dehnen & Aly 2012) and criterion 2, w_1'(0+) = 0 (Eq. 8)."""
    from kernelsym import catalogue
    from kernelsym.analysis import analyse
    from kernelsym.analysis.fourier import fourier_sign

    kernel = catalogue.get(kernel) if isinstance(kernel, str) else kernel
    sign = fourier_sign(kernel, 1)
    exact = analyse(kernel)  # criterion 2 decided exactly, not from floats
    dw0 = float(exact.dwdq_at_0) + 0.0  # + 0.0: no -0.0 in the output
    return {"name": kernel.name, "fourier": {"nonnegative": bool(sign["nonnegative"]), "min": float(sign["min"])},
            "criterion2": {"dw0": dw0, "satisfied": bool(exact.criterion2)}}


def stability(kernels, grid=GRID, tol: float = TOL, particles: int = 400, placement: str = "cell") -> dict:
    """{"kernels": [scan and kernel_facts of each kernel], "grid", "tol", "t_end", "particles", "placement",
    "c_max", "scene_courant"}."""
    from kernelsym.progress import say

    rows = []
    for i, k in enumerate(kernels, start=1):
        say(f"stability {i}/{len(kernels)}: {getattr(k, 'id', k)} "
            f"(Courant scan {grid[0]:g}-{grid[-1]:g}, then bisection)")
        s, facts = scan(k, grid, tol, particles, placement=placement), kernel_facts(k)
        head = {key: s.pop(key) for key in ("kernel", "max_stable_courant", "first_unstable_courant", "failure")}
        rows.append({**head, **facts, **s})
    return {"kernels": rows, "grid": list(grid), "tol": tol, "t_end": T_END, "particles": particles,
            "placement": placement, "c_max": c_max(particles), "scene_courant": scene_courant(particles)}
