"""Exact Riemann solver for the 1D Euler equations of an ideal gas.

Follows E. F. Toro, *Riemann Solvers and Numerical Methods for Fluid
Dynamics*, 3rd ed., Springer (2009), chapter 4. Equation numbers in the
comments refer to that book.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ConvergenceError", "RiemannSolution", "StarState", "State", "VacuumError"]
__all__ += ["pressure_function", "sample", "sample_profile", "solve"]


class VacuumError(ValueError):
    """Initial data that generate vacuum or are non-physical."""


class ConvergenceError(RuntimeError):
    """The Newton-Raphson iteration for p* did not converge."""


@dataclass(frozen=True)
class State:
    """Primitive state: density ``rho``, velocity ``u`` and pressure ``p``."""

    rho: float
    u: float
    p: float


@dataclass(frozen=True)
class RiemannSolution:
    """Star-region values and wave structure of an exact Riemann solution.

    ``wave_left``/``wave_right`` are ``"shock"`` or ``"rarefaction"``. For a
    rarefaction ``head_*``/``tail_*`` are the head and tail speeds; for a
    shock both equal the shock speed.
    """

    p_star: float
    u_star: float
    rho_star_left: float
    rho_star_right: float
    wave_left: str
    wave_right: str
    head_left: float
    tail_left: float
    head_right: float
    tail_right: float
    gamma: float
    left: State
    right: State

    @property
    def shock_speed(self) -> float | None:
        """Speed of the right shock if any, else of the left shock, else None."""
        if self.wave_right == "shock":
            return self.head_right
        if self.wave_left == "shock":
            return self.head_left
        return None


StarState = RiemannSolution  # alias kept for the name used in the design brief


def _sound_speed(s: State, gamma: float) -> float:
    # ideal-gas sound speed a = sqrt(gamma p / rho), Toro Sect. 4.2
    return float(np.sqrt(gamma * s.p / s.rho))


def _check(s: State, side: str) -> None:
    if not s.rho > 0.0:
        raise VacuumError(f"{side} density must be positive, got rho={s.rho}")
    if not s.p > 0.0:
        raise VacuumError(f"{side} pressure must be positive, got p={s.p}")


def pressure_function(p: float, s: State, gamma: float) -> tuple[float, float]:
    """Return Toro's pressure function f_K(p) and its derivative f_K'(p).

    Parameters
    ----------
    p : float
        Trial star pressure (> 0).
    s : State
        Left or right initial state K.
    gamma : float
        Ratio of specific heats.

    Returns
    -------
    f, df : float
        f_K(p) (Toro (4.6)-(4.7)) and df_K/dp (Toro (4.37)).
    """
    a = _sound_speed(s, gamma)
    if p > s.p:  # shock branch of Toro (4.6)-(4.7)
        big_a = 2.0 / ((gamma + 1.0) * s.rho)  # Toro (4.8)
        big_b = (gamma - 1.0) / (gamma + 1.0) * s.p  # Toro (4.8)
        q = np.sqrt(big_a / (p + big_b))
        return (p - s.p) * q, q * (1.0 - 0.5 * (p - s.p) / (big_b + p))
    ratio = p / s.p  # rarefaction branch
    f = 2.0 * a / (gamma - 1.0) * (ratio ** ((gamma - 1.0) / (2.0 * gamma)) - 1.0)
    return f, ratio ** (-(gamma + 1.0) / (2.0 * gamma)) / (s.rho * a)


def _initial_guess(left: State, right: State, gamma: float, tol: float) -> float:
    al, ar = _sound_speed(left, gamma), _sound_speed(right, gamma)
    du = right.u - left.u
    # PVRS guess, Toro (4.47)
    p_pv = 0.5 * (left.p + right.p) - 0.125 * du * (left.rho + right.rho) * (al + ar)
    if p_pv >= min(left.p, right.p):
        return max(p_pv, tol)
    # two-rarefaction guess, Toro (4.46)
    z = (gamma - 1.0) / (2.0 * gamma)
    num = al + ar - 0.5 * (gamma - 1.0) * du
    return (num / (al / left.p**z + ar / right.p**z)) ** (1.0 / z)


def _star_pressure(left, right, gamma, tol, max_iter) -> float:
    # Newton-Raphson on f(p) = f_L + f_R + du = 0, Toro (4.5), Sect. 4.3.2
    p_old = _initial_guess(left, right, gamma, tol)
    for _ in range(max_iter):
        fl, dfl = pressure_function(p_old, left, gamma)
        fr, dfr = pressure_function(p_old, right, gamma)
        p = p_old - (fl + fr + right.u - left.u) / (dfl + dfr)  # Toro (4.43)
        p = p if p > 0.0 else 0.5 * p_old  # keep the iterate positive
        if 2.0 * abs(p - p_old) / (p + p_old) < tol:  # Toro (4.44)
            return p
        p_old = p
    raise ConvergenceError(f"p* did not converge in {max_iter} Newton iterations")


def _wave(s: State, p: float, u: float, gamma: float, sign: int):
    """Star density, wave type, head and tail speeds for one side (sign -1 L, +1 R)."""
    a, g = _sound_speed(s, gamma), gamma
    ratio = p / s.p
    if p > s.p:
        gm = (g - 1.0) / (g + 1.0)
        rho = s.rho * (ratio + gm) / (gm * ratio + 1.0)  # Toro (4.50), (4.57)
        # shock speed, Toro (4.52), (4.59)
        speed = s.u + sign * a * np.sqrt((g + 1.0) / (2 * g) * ratio + (g - 1.0) / (2 * g))
        return rho, "shock", float(speed), float(speed)
    rho = s.rho * ratio ** (1.0 / g)  # Toro (4.53), (4.60)
    a_star = a * ratio ** ((g - 1.0) / (2.0 * g))  # Toro (4.54), (4.61)
    return rho, "rarefaction", s.u + sign * a, u + sign * a_star  # Toro (4.55), (4.62)


def solve(
    left: State,
    right: State,
    gamma: float = 1.4,
    tol: float = 1e-12,
    max_iter: int = 100,
) -> RiemannSolution:
    """Solve the Riemann problem exactly (Toro ch. 4).

    Parameters
    ----------
    left, right : State
        Initial states on either side of the discontinuity.
    gamma : float, optional
        Ratio of specific heats (> 1).
    tol : float, optional
        Relative change of p* at which the Newton iteration stops.
    max_iter : int, optional
        Maximum number of Newton iterations.

    Returns
    -------
    RiemannSolution

    Raises
    ------
    VacuumError
        Non-positive density/pressure, or data that generate vacuum.
    ConvergenceError
        If the Newton iteration does not converge.
    """
    if not gamma > 1.0:
        raise ValueError(f"gamma must be > 1, got {gamma}")
    _check(left, "left")
    _check(right, "right")
    al, ar = _sound_speed(left, gamma), _sound_speed(right, gamma)
    if 2.0 / (gamma - 1.0) * (al + ar) <= right.u - left.u:  # Toro (4.40)
        raise VacuumError("initial data generate vacuum: 2(aL+aR)/(gamma-1) <= uR-uL (Toro (4.40))")
    p = _star_pressure(left, right, gamma, tol, max_iter)
    fl, _ = pressure_function(p, left, gamma)
    fr, _ = pressure_function(p, right, gamma)
    u = 0.5 * (left.u + right.u) + 0.5 * (fr - fl)  # Toro (4.9)
    rl, wl, hl, tl = _wave(left, p, u, gamma, -1)
    rr, wr, hr, tr = _wave(right, p, u, gamma, +1)
    return RiemannSolution(
        float(p), float(u), float(rl), float(rr), wl, wr,
        float(hl), float(tl), float(hr), float(tr), float(gamma), left, right,
    )  # fmt: skip


def _fan(s: State, xi: np.ndarray, gamma: float, sign: int):
    # inside a rarefaction fan, Toro (4.56) (sign -1) and (4.63) (sign +1)
    g, a = gamma, _sound_speed(s, gamma)
    c = 2.0 / (g + 1.0) - sign * (g - 1.0) / ((g + 1.0) * a) * (s.u - xi)
    u = 2.0 / (g + 1.0) * (-sign * a + 0.5 * (g - 1.0) * s.u + xi)
    return s.rho * c ** (2.0 / (g - 1.0)), u, s.p * c ** (2.0 * g / (g - 1.0))


def _side(sol: RiemannSolution, xi: np.ndarray, sign: int):
    s = sol.left if sign < 0 else sol.right
    rho_star = sol.rho_star_left if sign < 0 else sol.rho_star_right
    head, tail = (sol.head_left, sol.tail_left) if sign < 0 else (sol.head_right, sol.tail_right)
    outside = sign * (xi - head) > 0.0  # undisturbed initial state
    star = sign * (xi - tail) <= 0.0  # star region (Toro Sect. 4.5)
    rho = np.where(outside, s.rho, rho_star)
    u = np.where(outside, s.u, sol.u_star)
    p = np.where(outside, s.p, sol.p_star)
    fan = ~outside & ~star
    if np.any(fan):
        rho[fan], u[fan], p[fan] = _fan(s, xi[fan], sol.gamma, sign)
    return rho, u, p


def sample(sol: RiemannSolution, xi) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sample the self-similar solution at ``xi = (x - x0) / t`` (Toro Sect. 4.5).

    Parameters
    ----------
    sol : RiemannSolution
        Output of :func:`solve`.
    xi : array_like
        Similarity coordinates.

    Returns
    -------
    rho, u, p : ndarray
        Density, velocity and pressure, with the shape of ``xi``.
    """
    xi = np.asarray(xi, dtype=float)
    flat = xi.ravel()
    lhs = flat <= sol.u_star  # left of the contact discontinuity
    left, right = _side(sol, flat, -1), _side(sol, flat, +1)
    return tuple(np.where(lhs, lv, rv).reshape(xi.shape) for lv, rv in zip(left, right, strict=True))


def sample_profile(sol: RiemannSolution, x, t: float, x0: float = 0.0) -> dict[str, np.ndarray]:
    """Return density, velocity, pressure and specific internal energy at time ``t``.

    Parameters
    ----------
    sol : RiemannSolution
        Output of :func:`solve`.
    x : array_like
        Positions.
    t : float
        Time (> 0).
    x0 : float, optional
        Position of the initial discontinuity.

    Returns
    -------
    dict
        Keys ``density``, ``velocity``, ``pressure`` and ``energy``, where
        ``energy`` is e = p / ((gamma - 1) rho).
    """
    if not t > 0.0:
        raise ValueError(f"t must be > 0, got {t}")
    rho, u, p = sample(sol, (np.asarray(x, dtype=float) - x0) / t)
    e = p / ((sol.gamma - 1.0) * rho)  # ideal-gas caloric EOS, Toro Sect. 1.2
    return {"density": rho, "velocity": u, "pressure": p, "energy": e}
