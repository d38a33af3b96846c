"""What a user waits for before the first step: the stages of a shock-tube run from empty or warm caches.

:func:`stages` runs in the current process and times, in this order (wall and CPU seconds each):

* ``imports``: ``sph.run`` and ``kernelsym`` (numba, SymPy, numpy);
* ``codegen``: :func:`kernelsym.numeric.codegen.numeric`: the exact analysis and printing of the kernel's
  module (SymPy; skipped when the codegen cache holds it), its import;
* ``kernel_functions``: numba compiling (or loading) the kernel's ``w`` and ``dw``;
* ``kernel_blocks``: the rendered pair loops (:mod:`sph.solver.loops`): ``density_block``, ``force_block``,
  the only solver code compiled per kernel;
* ``solver``: the kernel-independent time loop with its passes (:func:`sph.solver.integrate.advancer`),
  compiled once for every kernel and cached;
* ``run``: :func:`sph.run.run_shocktube` on the paper scene (what is left to load, and 50 steps).

:func:`measure` runs :func:`stages` in fresh interpreters (``python -c``) with private, empty cache
directories (``KERNELSYM_CACHE`` and ``NUMBA_CACHE_DIR``): ``cold`` (empty caches, the paper's
B-spline), ``new_kernel`` (another kernel once the solver's own code is cached) and ``warm`` (the first
kernel again). Each gets the wall and CPU time of the whole process too (``process_wall_s``,
``process_cpu_s``: interpreter start and exit included). On a busy machine the CPU times are the
figures to read (a single-threaded compile takes its CPU time as wall time on a quiet machine).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time

STAGES = ("imports", "codegen", "kernel_functions", "kernel_blocks", "solver", "run")


def stages(kernel: str = "b-spline") -> dict:
    """Wall and CPU seconds of each of :data:`STAGES` for ``kernel`` (a catalogue id), in this process."""
    out = {}
    clock = [time.perf_counter(), time.process_time()]

    def mark(name):
        wall, cpu = time.perf_counter(), time.process_time()
        out[name] = {"wall_s": wall - clock[0], "cpu_s": cpu - clock[1]}
        clock[:] = [wall, cpu]

    from kernelsym import catalogue
    from kernelsym.numeric.codegen import numeric
    from sph.run import run_shocktube
    from sph.solver import passes
    from sph.solver.integrate import advancer
    from sph.solver.loopgen import loop_module

    mark("imports")
    nk = numeric(catalogue.get(kernel), 1)
    mark("codegen")
    nk.w(0.5), nk.dw(0.5)
    mark("kernel_functions")
    loops = loop_module(nk)
    loops.density_block.compile(passes.DENSITY_BLOCK.signature.args)
    loops.force_block.compile(passes.FORCE_BLOCK.signature.args)
    mark("kernel_blocks")
    advancer(False)
    mark("solver")
    result = run_shocktube(kernel)
    mark("run")
    out["status"] = result.status
    return out


_CODE = "import json, sys; from sph.studies.compile_time import stages; print(json.dumps(stages(sys.argv[1])))"


def _fresh_process(kernel: str, caches: str) -> dict:
    import sph

    here = os.path.dirname(os.path.dirname(os.path.abspath(sph.__file__)))  # this very package, not another copy
    path = os.pathsep.join([here, *filter(None, [os.environ.get("PYTHONPATH")])])
    env = {**os.environ, "KERNELSYM_CACHE": os.path.join(caches, "kernelsym"),
           "NUMBA_CACHE_DIR": os.path.join(caches, "numba"), "PYTHONPATH": path}
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", _CODE, kernel], env=env, capture_output=True, text=True,
                          timeout=900, check=False)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise RuntimeError(f"compile-time probe failed: {done.stderr.strip().splitlines()[-1:]}")
    data = json.loads(done.stdout.strip().splitlines()[-1])
    data["process_wall_s"] = wall
    data["process_cpu_s"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return data


def measure(kernel: str = "b-spline", new_kernel: str = "q-spline") -> dict:
    """The three scenarios of the module docstring, each in a fresh interpreter (private caches)."""
    with tempfile.TemporaryDirectory(prefix="sph-compile-") as caches:
        cold = _fresh_process(kernel, caches)
        new = _fresh_process(new_kernel, caches)
        warm = _fresh_process(kernel, caches)
    return {"kernel": kernel, "new_kernel": new_kernel, "cold": cold, "new_kernel_run": new, "warm": warm,
            "stages": list(STAGES)}
