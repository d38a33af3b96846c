"""Error norms and diagnostics of a shock-tube run against the exact Riemann solution.

* Norms over the real particles inside a window (default [-0.4, 0.4], where the paper
  compares its Fig. 7 profiles), of f = density, pressure, velocity, internal energy with
  the exact solution (:mod:`sph.exact.riemann`) sampled at the particle positions at t_end:
  L1 = mean |f - f_exact|, L2 = sqrt(mean (f - f_exact)^2), Linf = max |f - f_exact|.
* The shock position: the rightmost crossing of (p* + p_R)/2 by the particle pressure
  (particles in x order), linearly interpolated; exact: x = s t_end.
* Conservation: relative changes of mass sum m, momentum sum m v and energy
  sum m (v^2/2 + e), the fixed ghosts' absorbed impulse and heat counted in.
* The Courant number c_max dt / h, c_max = max sqrt(gamma p / rho) of the initial states.
"""

from __future__ import annotations

import math

import numpy as np

from sph.exact.riemann import State, sample_profile, solve

WINDOW = (-0.4, 0.4)
FIELDS = ("density", "pressure", "velocity", "energy")


def exact_solution(left: tuple, right: tuple, gamma: float):
    """The exact Riemann solution for (rho, v, p) states ``left`` and ``right``."""
    return solve(State(*left), State(*right), gamma)


def exact_summary(sol, t_end: float) -> dict:
    """The star state and the shock (speed, position at t_end for x0 = 0)."""
    speed = sol.shock_speed
    return {"p_star": sol.p_star, "u_star": sol.u_star, "rho_star_left": sol.rho_star_left,
            "rho_star_right": sol.rho_star_right, "shock_speed": speed,
            "shock_position": None if speed is None else speed * t_end}


def error_norms(x, fields: dict, sol, t_end: float, window=WINDOW) -> dict:
    """{field: {"L1", "L2", "Linf"}} over the particles with window[0] <= x <= window[1]."""
    inside = (x >= window[0]) & (x <= window[1])
    if not np.any(inside):
        return {f: {"L1": None, "L2": None, "Linf": None} for f in FIELDS}
    exact = sample_profile(sol, x[inside], t_end)
    norms = {}
    for f in FIELDS:
        err = np.abs(fields[f][inside] - exact[f])
        norms[f] = {"L1": float(np.mean(err)), "L2": float(np.sqrt(np.mean(err**2))), "Linf": float(np.max(err))}
    return norms


def shock_position(x, p, sol) -> float | None:
    """Rightmost x where the pressure falls through (p* + p_R) / 2, linearly interpolated."""
    level = 0.5 * (sol.p_star + sol.right.p)
    order = np.argsort(x, kind="stable")
    xs, ps = x[order], p[order]
    above = ps >= level
    down = np.nonzero(above[:-1] & ~above[1:])[0]
    if down.size == 0:
        return None
    k = down[-1]
    return float(xs[k] + (level - ps[k]) * (xs[k + 1] - xs[k]) / (ps[k + 1] - ps[k]))


def totals(m, v, e) -> tuple[float, float, float]:
    """Mass sum m, momentum sum m v and energy sum m (v^2/2 + e) of the real particles."""
    return float(np.sum(m)), float(np.sum(m * v)), float(np.sum(m * (0.5 * v**2 + e)))


def conservation(before: tuple, after: tuple, impulse: float, heat: float, momentum_scale: float) -> dict:
    """Relative changes: mass and energy over their initial values, momentum over ``momentum_scale``.

    ``impulse`` and ``heat`` went into the fixed ghosts; the initial momentum is zero, so the
    momentum change is measured against sum m c_0 (total mass times initial sound speeds).
    """
    (m0, p0, e0), (m1, p1, e1) = before, after
    return {"mass": (m1 - m0) / m0, "momentum": (p1 + impulse - p0) / momentum_scale,
            "energy": (e1 + heat - e0) / e0}


def courant(left: tuple, right: tuple, gamma: float, dt: float, h: float) -> float:
    """c_max dt / h with c_max = max over the initial states of sqrt(gamma p / rho)."""
    c_max = max(math.sqrt(gamma * s[2] / s[0]) for s in (left, right))
    return c_max * dt / h
