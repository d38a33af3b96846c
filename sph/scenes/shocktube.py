"""The shock-tube problem as data plus one init function (pyro2 style).

The paper's scene (Sect. 5, after Hernquist & Katz; the same set-up as the shock tube of
Liu & Liu's SPH book, 2003): an ideal gas, p = (gamma - 1) rho e with gamma = 1.4,

====================  =======  =====  =====  ======  ==========  =========
region                 N        rho    v      e       p           d
====================  =======  =====  =====  ======  ==========  =========
x <= 0, [-0.6, 0]      320      1      0      2.5     1           0.001875
x > 0,  [0, 0.6]       80       0.25   0      1.795   0.1795      0.0075
====================  =======  =====  =====  ======  ==========  =========

every mass 0.001875, h = 0.015 fixed, dt = 0.003, 50 steps (t = 0.15).

The paper does not say where the particles sit next to x = 0 nor how the ends are
treated. Choices (``placement`` and ``boundary`` parameters):

* ``placement="cell"`` (default): every particle sits at the centre of its own cell,
  x = -0.6 + (i + 1/2) d_L on the left and x = (i + 1/2) d_R on the right, so that the
  cells m/rho tile [-0.6, 0.6] exactly and the interface is at x = 0 on the nose.
  ``placement="edge"``: x = -0.6 + (i + 1) d_L (the left column ends at x = 0, which
  belongs to the left state as the paper's x <= 0 says) and x = (i + 1) d_R.
  ``placement="liu"``: the layout of Liu & Liu's shock-tube code (the book the paper's
  set-up follows): x = -0.6 + i d_L, i = 0..319 on the left (the column starts at -0.6 and
  ends at -d_L) and x = i d_R, i = 1..80 on the right (it starts at d_R and ends at 0.6),
  so the gap at the interface is d_R rather than (d_L + d_R)/2.
* ``boundary="ghost"`` (default): beyond each end, ceil(c h / d) + 1 layers of fixed
  ghost particles (c the kernel's cut radius) continue the lattice with the initial
  state; they are never moved nor updated, and enter the density and forces of the real
  particles. ``boundary="none"``: no ghosts (the ends then see a density deficit).

``particles=N`` (a positive multiple of 5) scales the scene: 4N/5 particles on the left,
N/5 on the right, spacings, mass, h and dt multiplied by 400/N.
"""

from __future__ import annotations

import math

import numpy as np

from kernelsym.errors import KernelError
from sph.solver.particles import Particles

PARAMS = {
    "particles": 400, "x_min": -0.6, "x_max": 0.6, "gamma": 1.4,
    "rho_left": 1.0, "e_left": 2.5, "rho_right": 0.25, "e_right": 1.795,
    "mass": 0.001875, "h": 0.015, "dt": 0.003, "t_end": 0.15,
    "placement": "cell", "boundary": "ghost",
}  # fmt: skip
"""The paper's scene; ``mass``, ``h`` and ``dt`` are the values at 400 particles."""

PLACEMENTS = ("cell", "edge", "liu")
#: (left, right) offsets of the first particle from each column's start, in spacings
OFFSETS = {"cell": (0.5, 0.5), "edge": (1.0, 1.0), "liu": (0.0, 1.0)}
BOUNDARIES = ("ghost", "none")


def scaled(params: dict) -> dict:
    """The parameters with ``mass``, ``h`` and ``dt`` scaled by 400 / particles.

    Explicit ``h`` or ``dt`` (not None) are kept as given; values are validated.
    """
    full = {**PARAMS, **{k: v for k, v in params.items() if v is not None}}
    n = full["particles"]
    if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < 5 or n % 5:
        raise KernelError(f"particles must be a positive multiple of 5 (4/5 go left), got {n!r}")
    s = PARAMS["particles"] / n
    full["mass"] = PARAMS["mass"] * s
    for key in ("h", "dt"):
        full[key] = params[key] if params.get(key) is not None else PARAMS[key] * s
        if not (isinstance(full[key], (int, float)) and math.isfinite(full[key]) and full[key] > 0):
            raise KernelError(f"{key} must be a positive number, got {full[key]!r}")
    if full["placement"] not in PLACEMENTS:
        raise KernelError(f"placement must be one of {', '.join(PLACEMENTS)}, got {full['placement']!r}")
    if full["boundary"] not in BOUNDARIES:
        raise KernelError(f"boundary must be one of {', '.join(BOUNDARIES)}, got {full['boundary']!r}")
    return full


def spacings(params: dict) -> tuple[int, int, float, float]:
    """(N_left, N_right, d_left, d_right) of a scaled parameter set."""
    n_left, n_right = 4 * params["particles"] // 5, params["particles"] // 5
    return n_left, n_right, -params["x_min"] / n_left, params["x_max"] / n_right


def init_particles(params: dict, cut: float) -> Particles:
    """Particles of the scaled scene ``params`` (see :func:`scaled`) for a kernel cut at ``cut`` h.

    The ideal-gas state of each side is rho, v = 0 and e; p = (gamma - 1) rho e.
    """
    n_left, n_right, d_left, d_right = spacings(params)
    off_left, off_right = OFFSETS[params["placement"]]
    x_left = params["x_min"] + (np.arange(n_left) + off_left) * d_left
    x_right = (np.arange(n_right) + off_right) * d_right
    if params["boundary"] == "ghost":
        reach = cut * params["h"]
        g_left, g_right = (math.ceil(reach / d) + 1 for d in (d_left, d_right))
        ghosts_left = x_left[0] - d_left * np.arange(g_left, 0, -1)
        ghosts_right = x_right[-1] + d_right * np.arange(1, g_right + 1)
    else:
        ghosts_left = ghosts_right = np.empty(0)
    x_l, x_r = np.concatenate([ghosts_left, x_left]), np.concatenate([x_right, ghosts_right])
    x = np.concatenate([x_l, x_r])
    left = np.arange(x.size) < x_l.size
    rho = np.where(left, params["rho_left"], params["rho_right"])
    e = np.where(left, params["e_left"], params["e_right"])
    lo, hi = ghosts_left.size, x.size - ghosts_right.size
    ids = np.full(x.size, -1, dtype=np.int64)
    ids[lo:hi] = np.arange(hi - lo)
    return Particles(x=x, v=np.zeros_like(x), e=e, m=np.full(x.size, params["mass"]), rho_fixed=rho,
                     ids=ids, lo=lo, hi=hi)


def initial_states(params: dict) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """(rho, v, p) of the left and right states, p = (gamma - 1) rho e."""
    g = params["gamma"]
    return tuple((params[f"rho_{s}"], 0.0, (g - 1.0) * params[f"rho_{s}"] * params[f"e_{s}"])
                 for s in ("left", "right"))
