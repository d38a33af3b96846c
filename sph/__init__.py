"""sph: a 1D SPH shock-tube solver fed by kernelsym kernels.

Library entry: :func:`sph.run.run_shocktube`. Pipeline: scene (:mod:`sph.scenes.shocktube`) ->
per-kernel pair loops (:mod:`sph.solver.loops`, rendered by :mod:`sph.solver.loopgen`) or the numpy
reference (:mod:`sph.solver.reference`) -> leapfrog (:mod:`sph.solver.integrate`) -> norms against the
exact Riemann solution (:mod:`sph.exact.norms`, :mod:`sph.exact.riemann`).
"""

import os

# numba's OpenMP threads spin while they wait by default; on a machine shared with other
# processes the spinning threads starve the working one (a 50-step run at N = 400 measured
# 5 s with 2 threads instead of 10 ms). Sleeping waiters cost microseconds per parallel region.
# Set before numba starts its thread pool; a value the user chose is kept.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
