"""The reference backend: plain numpy over all N x N pairs, written to be obviously correct.

Slow (O(N^2) memory and time) and meant for tests on small scenes: it must agree with
the numba pair loops (:mod:`sph.solver.loops`) to round-off. It uses the same generated kernel
(``nk.w_array``, ``nk.dw_array``); nothing here is sorted or blocked.
"""

from __future__ import annotations

import numpy as np

from sph.solver.particles import Particles


def derivatives(p: Particles, nk, h: float, reach: float, gamma: float, alpha: float, beta: float) -> int:
    """Fill ``p.rho``, ``p.a``, ``p.de`` (Eqs. 13-15) from all pairs; return the number of pairs.

    rho_i = sum_j m_j W_ij (self term included), dv_i/dt = -sum_j m_j A_ij dW_ij/dx_i,
    de_i/dt = 1/2 sum_j m_j A_ij v_ij dW_ij/dx_i with A_ij = p_i/rho_i^2 + p_j/rho_j^2 + Pi_ij.
    Pairs of two ghosts are left out; ghosts keep their fixed density.
    """
    x, v, e, m = p.x, p.v, p.e, p.m
    real = np.zeros(x.size, dtype=bool)
    real[p.real] = True
    x_ij = x[:, None] - x[None, :]
    r = np.abs(x_ij)
    near = (r < reach) & (real[:, None] | real[None, :])
    q = (r / h).ravel()
    w = np.where(near, nk.w_array(q).reshape(r.shape) / h, 0.0)
    dw = np.where(near, nk.dw_array(q).reshape(r.shape) / h**2 * np.sign(x_ij), 0.0)

    rho = (m[None, :] * w).sum(axis=1)
    rho = np.where(real, rho, p.rho_fixed)
    pressure = (gamma - 1.0) * rho * e
    c = np.sqrt(gamma * pressure / rho)

    v_ij = v[:, None] - v[None, :]
    approaching = v_ij * x_ij < 0.0
    mu = np.where(approaching, h * v_ij * x_ij / (r**2 + (0.1 * h) ** 2), 0.0)
    c_ij = 0.5 * (c[:, None] + c[None, :])
    rho_ij = 0.5 * (rho[:, None] + rho[None, :])
    viscosity = (-alpha * c_ij * mu + beta * mu**2) / rho_ij
    a_ij = (pressure / rho**2)[:, None] + (pressure / rho**2)[None, :] + viscosity

    p.rho[:] = rho
    p.a[:] = -(m[None, :] * a_ij * dw).sum(axis=1)
    p.de[:] = 0.5 * (m[None, :] * a_ij * v_ij * dw).sum(axis=1)
    return int(np.count_nonzero(np.triu(near, k=1)))
