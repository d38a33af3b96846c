#!/bin/bash
# Reproduce the box solver vs PySPH comparison of docs/solver-speed.md, one command (PySPH is never a project
# dependency: build it in its own venv as docs/solver-speed.md says):
#   bash docs/pysph-compare.sh [N1=100] [S1=20] [S2=120] [REPEATS=3] [OURS_FACTOR=10]
# Our solver runs OURS_FACTOR times the steps (S1 and S2 times it): it is that much faster per step, and the
# difference of two short runs would drown in the start-up's spread (imports, loading the numba cache).
# KERNELSYM_REPO (default: this checkout) is the tree timed as "ours"; BASELINE_REPO (optional, e.g. an older commit
# unpacked with `git archive <commit> | tar -x -C DIR`) is timed too, in the same alternation. OURS_SKIN (optional)
# sets our neighbour lists' skin, a fraction of c h (0: built at every step, as PySPH searches at every step; by
# default they are built once in this scene, which moves less than the skin allows; unset for an older tree).
# The same 2D scene in both: a periodic N1 x N1 square lattice (d = 1) displaced 0.01 d at random, velocities
# 0.01 at random, m = 1, e = 2.5, gamma = 1.4, M4 cubic spline at h = 1.3 d, summation density, the symmetric
# momentum and energy equations without viscosity, leapfrog with one evaluation per step, fixed dt = 1e-3, serial.
# Ours: sph.solver.box (numba backend, 1 thread) from this checkout. PySPH: 1.0b2 in /tmp/pysph-venv (never a project
# dependency). Each side runs as whole processes of S1 and S2 steps; per particle-step = (run(S2) - run(S1)) /
# ((S2 - S1) N), so compile and set-up cancel. CPU = user + system of the child (RUSAGE_CHILDREN); wall = elapsed.
# The two sides alternate; the load (1-minute average) is printed before each pair of measurements.
set -euo pipefail
N1=${1:-100}; S1=${2:-20}; S2=${3:-120}; REPS=${4:-3}; FACTOR=${5:-10}
REPO=${KERNELSYM_REPO:-$(cd "$(dirname "$0")/.." && pwd)}
PYSPH_PY=${PYSPH_PY:-/tmp/pysph-venv/bin/python}
[ -x "$PYSPH_PY" ] || { echo "error: PySPH's python $PYSPH_PY not found: build the venv as docs/solver-speed.md says" >&2; exit 2; }
DIR=$(mktemp -d /tmp/pysph_bench.XXXXXX)
trap 'rm -rf "$DIR"' EXIT

cat > "$DIR/ours2d.py" <<'PY'
import os
import sys
import numpy as np
from sph.studies.bench import _box_scene, _box_solver
from sph.studies.boxstudy import numeric_kernel
N1, S = int(sys.argv[1]), int(sys.argv[2])
nk = numeric_kernel("b-spline", 2)
params, p = _box_scene(nk, 2, N1 * N1, 1.3)
assert params["particles"] == N1 * N1, params["particles"]
skin = os.environ.get("OURS_SKIN")  # the neighbour lists' skin (fraction of c h); 0: built at every step, as PySPH
solver = _box_solver(nk, params, 1) if skin is None else _box_solver(nk, params, 1, float(skin))
solver.advance(p, 1e-3, S, p.x.copy(), np.zeros((0, len(p.x), 2)))
PY

cat > "$DIR/box2d.py" <<'PY'
import sys
import numpy as np
from pysph.base.utils import get_particle_array
from pysph.base.kernels import CubicSpline
from pysph.base.nnps import DomainManager
from pysph.sph.equation import Group
from pysph.sph.basic_equations import SummationDensity
from pysph.sph.gas_dynamics.basic import IdealGasEOS, Monaghan92Accelerations
from pysph.sph.integrator import LeapFrogIntegrator
from pysph.sph.integrator_step import LeapFrogStep
from pysph.solver.application import Application
from pysph.solver.solver import Solver

N1 = int(sys.argv[1]); STEPS = int(sys.argv[2])

class Box(Application):
    def create_domain(self):
        return DomainManager(xmin=0, xmax=N1, ymin=0, ymax=N1, periodic_in_x=True, periodic_in_y=True)
    def create_particles(self):
        g = np.stack(np.meshgrid(np.arange(N1) + 0.5, np.arange(N1) + 0.5, indexing="ij"), -1).reshape(-1, 2)
        rng = np.random.default_rng(1)
        x = np.mod(g + 0.01 * rng.standard_normal(g.shape), N1)
        n = len(x)
        pa = get_particle_array(name="fluid", x=x[:, 0], y=x[:, 1], m=np.ones(n), h=np.full(n, 1.3), rho=np.ones(n),
                                e=np.full(n, 2.5), u=0.01 * rng.standard_normal(n), v=0.01 * rng.standard_normal(n))
        for name in ("p", "cs", "ae", "au", "av", "aw", "ax", "ay", "az", "arho"):
            pa.add_property(name)
        return [pa]
    def create_equations(self):
        return [Group(equations=[SummationDensity(dest="fluid", sources=["fluid"])]),
                Group(equations=[IdealGasEOS(dest="fluid", sources=None, gamma=1.4)]),
                Group(equations=[Monaghan92Accelerations(dest="fluid", sources=["fluid"], alpha=0.0, beta=0.0)])]
    def create_solver(self):
        integrator = LeapFrogIntegrator(fluid=LeapFrogStep())
        return Solver(kernel=CubicSpline(dim=2), dim=2, integrator=integrator, dt=1e-3, tf=STEPS * 1e-3 - 1e-12,
                      adaptive_timestep=False, pfreq=10**9)

if __name__ == "__main__":
    Box(fname="box2d", output_dir=sys.argv[3]).run(sys.argv[4:])
PY

cat > "$DIR/compare.py" <<'PY'
import os, resource, statistics, subprocess, sys, time
N1, S1, S2, REPS = map(int, sys.argv[1:5]); repo, pysph_py, here, baseline = sys.argv[5:9]
FACTOR = int(sys.argv[9])
ENV = {**os.environ, "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}

def run(cmd, cwd):
    """(CPU s, wall s) of one child process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    env = {**ENV, "PYTHONPATH": cwd} if cwd != here else ENV  # our side: that tree's sph, not the installed one
    subprocess.run(cmd, cwd=cwd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), wall

def per_particle_step(make, cwd, factor=1):
    """us of CPU and of wall time per particle-step from the runs of factor S2 and factor S1 steps."""
    c2, w2 = run(make(factor * S2), cwd)
    c1, w1 = run(make(factor * S1), cwd)
    k = 1e6 / (factor * (S2 - S1) * N1 * N1)
    return (c2 - c1) * k, (w2 - w1) * k

ours = lambda s: [sys.executable, os.path.join(here, "ours2d.py"), str(N1), str(s)]
theirs = lambda s: [pysph_py, os.path.join(here, "box2d.py"), str(N1), str(s), os.path.join(here, "out"),
                    "--disable-output", "-q"]
for tree in filter(None, (repo, baseline)):  # compiles / loads the cached box loops once
    subprocess.run(ours(1), cwd=tree, check=True, env={**ENV, "PYTHONPATH": tree})
print(f"PySPH {subprocess.check_output([pysph_py, '-c', 'import pysph; print(pysph.__version__)'], text=True).strip()}"
      f", N = {N1 * N1}, steps {S2} - {S1} (ours {FACTOR * S2} - {FACTOR * S1}), serial, CPU = user + sys of the process", flush=True)
cpu_ratios, wall_ratios = [], []
for r in range(REPS):
    load = os.getloadavg()[0]
    oc, ow = per_particle_step(ours, repo, FACTOR)
    tc, tw = per_particle_step(theirs, here)
    if baseline:
        bc, bw = per_particle_step(ours, baseline, FACTOR)
        print(f"repeat {r + 1}: baseline {baseline}: CPU {bc:.3f} us/particle-step (ours/baseline {oc / bc:.3f}), "
              f"PySPH/baseline {tc / bc:.2f}; wall {bw:.3f}", flush=True)
    cpu_ratios.append(tc / oc); wall_ratios.append(tw / ow)
    print(f"repeat {r + 1}: load {load:.2f}-{os.getloadavg()[0]:.2f}  CPU us/particle-step: ours {oc:.3f}, "
          f"PySPH {tc:.3f}, ratio {tc / oc:.2f}   wall: ours {ow:.3f}, PySPH {tw:.3f}, ratio {tw / ow:.2f}",
          flush=True)
print(f"median ratio PySPH/ours: CPU {statistics.median(cpu_ratios):.2f} "
      f"(range {min(cpu_ratios):.2f}-{max(cpu_ratios):.2f}), wall {statistics.median(wall_ratios):.2f} "
      f"(range {min(wall_ratios):.2f}-{max(wall_ratios):.2f})")
PY
uptime
python3 "$DIR/compare.py" "$N1" "$S1" "$S2" "$REPS" "$REPO" "$PYSPH_PY" "$DIR" "${BASELINE_REPO:-}" "$FACTOR"
uptime
