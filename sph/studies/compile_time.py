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
These stages run one after the other in one process, without the compile helper.

:func:`commands` times what a user waits for: the whole ``sph shocktube`` command in the same three
scenarios, with the compile helper of :mod:`sph.solver.precompile` (which compiles the time loop, or a
new kernel's force block, in a second process) and, as the baseline measured in the same run,
without it (``SPH_COMPILE_HELPER=0``), in turn.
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


def _timed(args: list[str], caches: str, what: str, **env) -> tuple[str, float, float]:
    """Run ``python ARGS`` with private caches under ``caches`` (and ``env``): (stdout, wall s, CPU s).

    The CPU time is that of the process and of every child it waited for (a compile helper included)."""
    import resource

    import sph

    here = os.path.dirname(os.path.dirname(os.path.abspath(sph.__file__)))  # this very package, not another copy
    env = {**os.environ, "KERNELSYM_CACHE": os.path.join(caches, "kernelsym"),
           "NUMBA_CACHE_DIR": os.path.join(caches, "numba"),
           "PYTHONPATH": os.pathsep.join([here, *filter(None, [os.environ.get("PYTHONPATH")])]), **env}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run([sys.executable, *args], env=env, capture_output=True, text=True, timeout=900, check=False)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise RuntimeError(f"{what} failed: {done.stderr.strip().splitlines()[-1:]}")
    return done.stdout, wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _fresh_process(kernel: str, caches: str) -> dict:
    stdout, wall, cpu = _timed(["-c", _CODE, kernel], caches, "compile-time probe")
    data = json.loads(stdout.strip().splitlines()[-1])
    data["process_wall_s"] = wall
    data["process_cpu_s"] = cpu
    return data


def _command(kernel: str, caches: str, helper: bool) -> dict:
    """Wall and CPU seconds of the whole ``python -m sph.cli shocktube KERNEL`` process (its helper included)."""
    os.makedirs(caches, exist_ok=True)
    out = os.path.join(caches, "run.json")
    _, wall, cpu = _timed(["-m", "sph.cli", "shocktube", kernel, "--json", out], caches, f"sph shocktube {kernel}",
                          SPH_COMPILE_HELPER="1" if helper else "0")
    with open(out, encoding="utf-8") as f:
        result = json.load(f)
    timing = result.pop("timing")
    return {"wall_s": wall, "cpu_s": cpu, "compile_s": timing["compile_s"],
            "compile_helper": timing["compile_helper"], "result": result}


def _summary(runs: list[dict]) -> dict:
    import statistics

    return {"runs": [{k: v for k, v in r.items() if k != "result"} for r in runs],
            "median_wall_s": statistics.median(r["wall_s"] for r in runs),
            "median_cpu_s": statistics.median(r["cpu_s"] for r in runs),
            "median_compile_s": statistics.median(r["compile_s"] for r in runs)}


def commands(kernel: str = "b-spline", new_kernel: str = "q-spline", repeats: int = 3) -> dict:
    """The whole ``sph shocktube`` command as a user runs it, in the three scenarios, with the compile helper
    (:mod:`sph.solver.precompile`) and without it (``SPH_COMPILE_HELPER=0``, the baseline), in turn.

    ``cold``: empty caches, ``kernel``; ``new_kernel``: ``new_kernel`` with the solver's (and ``kernel``'s)
    numba cache filled and an empty kernelsym cache; ``warm``: ``kernel`` with everything cached.
    Each scenario gets ``repeats`` pairs (helper, no helper); ``ratio`` is the median of the pairs' wall ratios,
    ``results_equal`` whether every pair wrote the same JSON, timing aside (the helper changes nothing else).
    """
    import shutil
    import statistics

    out = {}
    with tempfile.TemporaryDirectory(prefix="sph-commands-") as root:
        template = os.path.join(root, "template")
        _command(kernel, template, True)  # fills the solver's and the kernel's caches
        runs = {name: {True: [], False: []} for name in ("cold", "new_kernel", "warm")}
        for _ in range(repeats):
            for helper in (True, False):
                fresh = tempfile.mkdtemp(dir=root)
                runs["cold"][helper].append(_command(kernel, fresh, helper))
                fresh = tempfile.mkdtemp(dir=root)
                shutil.copytree(os.path.join(template, "numba"), os.path.join(fresh, "numba"))
                runs["new_kernel"][helper].append(_command(new_kernel, fresh, helper))
                runs["warm"][helper].append(_command(kernel, template, helper))
        for name, pair in runs.items():
            ratios = [a["wall_s"] / b["wall_s"] for a, b in zip(pair[True], pair[False], strict=True)]
            same = all(a["result"] == b["result"] for a, b in zip(pair[True], pair[False], strict=True))
            out[name] = {"helper": _summary(pair[True]), "no_helper": _summary(pair[False]),
                         "ratio": statistics.median(ratios), "results_equal": same}
    return {"kernel": kernel, "new_kernel": new_kernel, "repeats": repeats, **out}


def measure(kernel: str = "b-spline", new_kernel: str = "q-spline", repeats: int = 3) -> dict:
    """The three scenarios of the module docstring, each in a fresh interpreter (private caches): the
    stages (``cold``, ``new_kernel_run``, ``warm``: serial, no helper) and the whole commands
    (``commands``, :func:`commands`)."""
    with tempfile.TemporaryDirectory(prefix="sph-compile-") as caches:
        cold = _fresh_process(kernel, caches)
        new = _fresh_process(new_kernel, caches)
        warm = _fresh_process(kernel, caches)
    return {"kernel": kernel, "new_kernel": new_kernel, "cold": cold, "new_kernel_run": new, "warm": warm,
            "stages": list(STAGES), "commands": commands(kernel, new_kernel, repeats)}
