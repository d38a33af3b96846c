"""Error norms and diagnostics of a shock-tube run against the exact Riemann solution.

* Norms over the real particles inside a window (default [-0.4, 0.4], where the paper
  compares its Fig. 7 profiles), of f = density, pressure, velocity, internal energy with
  the exact solution (:mod:`sph.exact.riemann`) sampled at the particle positions at t_end:
  L1 = mean |f - f_exact| (the particle mean), L2 = sqrt(mean (f - f_exact)^2), Linf = max |f - f_exact|,
  and L1_volume = sum V_a |f_a - f_exact(x_a)| / sum V_a with the particle volumes V_a = m_a / rho_a
  (a quadrature of (1/|window|) int |f - f_exact| dx; the particle mean weights the dense left state
  four times as much per unit length as the right state at the start).
* The density L1 by region (:func:`region_errors`): the window split at the exact waves into the
  undisturbed left state, the rarefaction fan (head to tail), the plateau and contact between the
  fan and the shock, the shock (|x - x_s| <= 3h) and the undisturbed right state. Each region's
  ``L1`` is its share of the window's particle-mean L1 (sum over its particles / all particles in
  the window), so the shares add up to the total; ``mean`` is the mean over its own particles.
* Evidence of instability that does not hang on the time step (:func:`rest_evidence`): where the
  exact gas is still at rest (x < x_head - 3h and x > x_s + 3h, over the whole tube) the rms
  velocity and the relative error of the mean density and pressure of each undisturbed state.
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


EMPTY = {"L1": None, "L2": None, "Linf": None, "L1_volume": None}
SHOCK_HALF_WIDTH = 3.0  # the shock region is |x - x_s| <= 3h
REST_MARGIN = 3.0  # the gas counted as at rest is 3h beyond the first wave on each side


def error_norms(x, fields: dict, sol, t_end: float, window=WINDOW, volume=None) -> dict:
    """{field: {"L1", "L2", "Linf", "L1_volume"}} over the particles with window[0] <= x <= window[1].

    ``volume``: the particle volumes m/rho (None: L1_volume is None).
    """
    inside = (x >= window[0]) & (x <= window[1])
    if not np.any(inside):
        return {f: dict(EMPTY) for f in FIELDS}
    exact = sample_profile(sol, x[inside], t_end)
    weights = None if volume is None else volume[inside]
    norms = {}
    for f in FIELDS:
        err = np.abs(fields[f][inside] - exact[f])
        norms[f] = {"L1": float(np.mean(err)), "L2": float(np.sqrt(np.mean(err**2))), "Linf": float(np.max(err)),
                    "L1_volume": None if weights is None else float(np.sum(weights * err) / np.sum(weights))}
    return norms


def waves(sol, t: float) -> dict:
    """Positions at time ``t`` (x0 = 0) of the waves: left wave from ``left_head`` to ``left_tail``, the contact,
    right wave from ``right_tail`` to ``right_head`` (a shock has head = tail), with their kinds."""
    return {"left": sol.wave_left, "right": sol.wave_right, "left_head": sol.head_left * t,
            "left_tail": sol.tail_left * t, "contact": sol.u_star * t, "right_tail": sol.tail_right * t,
            "right_head": sol.head_right * t}


def region_names(sol) -> tuple[str, ...]:
    """The five regions from left to right, e.g. (left_state, rarefaction, plateau_contact, shock, right_state)."""
    left, right = sol.wave_left, sol.wave_right
    if left == right:
        left, right = f"left_{left}", f"right_{right}"
    return ("left_state", left, "plateau_contact", right, "right_state")


def region_bounds(sol, t: float, h: float) -> list[float]:
    """The four inner edges of the regions: a rarefaction spans head to tail, a shock |x - x_s| <= 3h."""
    w = waves(sol, t)

    def span(side):
        a, b = (w["left_head"], w["left_tail"]) if side == "left" else (w["right_tail"], w["right_head"])
        if w[side] == "shock":
            return a - SHOCK_HALF_WIDTH * h, a + SHOCK_HALF_WIDTH * h
        return a, b

    (a, b), (c, d) = span("left"), span("right")
    return [a, b, max(b, c), max(b, d)]


def region_errors(x, values, exact, sol, t: float, h: float, window=WINDOW) -> dict:
    """The window's L1 of one field split into the regions of :func:`region_names`.

    ``{name: {"lo", "hi", "count", "L1", "mean"}}``: ``L1`` = sum over the region's particles of |f - f_exact|
    divided by the number of particles in the whole window (the shares add up to the window's L1); ``mean`` =
    mean over the region's own particles (None when it has none).
    """
    inside = (x >= window[0]) & (x <= window[1])
    total = int(np.sum(inside))
    edges = [window[0], *[min(max(b, window[0]), window[1]) for b in region_bounds(sol, t, h)], window[1]]
    err = np.abs(values - exact)
    out = {}
    for k, name in enumerate(region_names(sol)):
        lo, hi = edges[k], edges[k + 1]
        sel = inside & (x >= lo) & ((x < hi) if k < 4 else (x <= hi))
        n = int(np.sum(sel))
        out[name] = {"lo": lo, "hi": hi, "count": n, "L1": float(np.sum(err[sel]) / total) if total else None,
                     "mean": float(np.mean(err[sel])) if n else None}
    return out


def rest_evidence(x, rho, v, p, sol, t: float, h: float) -> dict:
    """Where the exact gas is still at rest: velocity rms and each undisturbed state's mean density and pressure.

    Left: x < x_head - 3h (x_head the first wave's leading edge); right: x > x_s + 3h; over the whole tube.
    ``velocity_rms`` is over both sides together; per side ``density``, ``pressure`` (means),
    ``density_error`` and ``pressure_error`` (relative to the exact state), ``velocity_rms``, ``count``.
    """
    w = waves(sol, t)
    lo = w["left_head"] - REST_MARGIN * h
    hi = w["right_head"] + REST_MARGIN * h
    sides = {"left": (x < lo, sol.left), "right": (x > hi, sol.right)}
    out = {}
    for side, (sel, state) in sides.items():
        n = int(np.sum(sel))
        if n == 0:
            out[side] = {"count": 0, "density": None, "pressure": None, "density_error": None,
                         "pressure_error": None, "velocity_rms": None}
            continue
        mean_rho, mean_p = float(np.mean(rho[sel])), float(np.mean(p[sel]))
        out[side] = {"count": n, "density": mean_rho, "pressure": mean_p,
                     "density_error": mean_rho / state.rho - 1.0, "pressure_error": mean_p / state.p - 1.0,
                     "velocity_rms": float(np.sqrt(np.mean(v[sel] ** 2)))}
    rest = sides["left"][0] | sides["right"][0]
    out["velocity_rms"] = float(np.sqrt(np.mean(v[rest] ** 2))) if np.any(rest) else None
    out["bounds"] = [lo, hi]
    return out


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
