"""A periodic 1D lattice at rest (shared by the wave and pairing scenes).

N particles of mass m = rho L / N on a box [0, L), at x_i = (i + 1/2) d, d = L / N, in a uniform
ideal gas (p = (gamma - 1) rho e); beyond each end ``ceil(c h / d) + 1`` periodic images
(:mod:`sph.solver.periodic` keeps them up to date). h = alpha d.
"""

from __future__ import annotations

import math

import numpy as np

from kernelsym.errors import KernelError
from sph.solver.particles import Particles


def check(params: dict) -> dict:
    """The parameters common to the periodic scenes, validated (a KernelError names the bad one)."""
    n = params["particles"]
    if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < 8:
        raise KernelError(f"particles must be an integer >= 8, got {n!r}")
    for key in ("alpha", "length", "gamma", "pressure", "density"):
        value = params[key]
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise KernelError(f"{key} must be a positive number, got {value!r}")
    if params["gamma"] <= 1:
        raise KernelError(f"gamma must be > 1, got {params['gamma']!r}")
    return params


def spacing(params: dict) -> tuple[float, float]:
    """(d, h) of the scene."""
    d = params["length"] / params["particles"]
    return d, params["alpha"] * d


def periodic_lattice(params: dict, cut: float, displacement: np.ndarray, e: float) -> Particles:
    """The lattice displaced by ``displacement`` (length N, absolute), at rest, energy ``e`` everywhere.

    The images start as copies of the displaced real particles; their density is set on the first
    force evaluation.
    """
    n, length = params["particles"], params["length"]
    d, h = spacing(params)
    images = math.ceil(cut * h / d) + 1
    if images > n:
        raise KernelError(f"the kernel reaches {cut * h / d:g} particle spacings, more than the {n} particles "
                          "of the box: use more particles or a smaller alpha")
    x_real = (np.arange(n) + 0.5) * d + displacement
    x = np.concatenate([x_real[n - images:] - length, x_real, x_real[:images] + length])
    size = x.size
    ids = np.full(size, -1, dtype=np.int64)
    ids[images:images + n] = np.arange(n)
    m = params["density"] * length / n
    return Particles(x=x, v=np.zeros(size), e=np.full(size, float(e)), m=np.full(size, m),
                     rho_fixed=np.full(size, params["density"]), ids=ids, lo=images, hi=images + n)
