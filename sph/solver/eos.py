"""The ideal-gas equation of state used with Eqs. (14)-(15): p = (gamma - 1) rho e.

Per particle the force loops need P = p / rho^2 and the sound speed c = sqrt(gamma p / rho)
(a NaN where p < 0, which the stability check then reports). The loop is written out in
both drivers: a numba call with array arguments per particle would cost reference counting.
"""

from __future__ import annotations

import math

from numba import njit, prange


@njit(cache=True, error_model="numpy", inline="always")
def ideal_gas_serial(rho, e, P, c, gamma):
    """Fill P = p / rho^2 and c = sqrt(gamma p / rho), p = (gamma - 1) rho e."""
    for i in range(rho.size):
        p = (gamma - 1.0) * rho[i] * e[i]
        P[i] = p / (rho[i] * rho[i])
        c[i] = math.sqrt(gamma * p / rho[i]) if p >= 0.0 else math.nan


@njit(cache=True, parallel=True, error_model="numpy")
def ideal_gas_parallel(rho, e, P, c, gamma):
    """:func:`ideal_gas_serial` over the threads."""
    for i in prange(rho.size):
        p = (gamma - 1.0) * rho[i] * e[i]
        P[i] = p / (rho[i] * rho[i])
        c[i] = math.sqrt(gamma * p / rho[i]) if p >= 0.0 else math.nan
