"""Design against dynamics: a family optimised for simulation objectives (Gresho-Chan L1, glass E0), noisy and
expensive, beside the lattice's l1 and l2 (docs/design.md, "Design against dynamics").

The family, its exact equations, bounds and sampled inequalities are those of :mod:`kernelsym.design.run`;
what differs is the search, because one evaluation is a simulation (a second or more) and its value is noisy
(it depends on the particles' start):

* **Common random numbers.** Every candidate runs from the same starts: the seeds ``1 .. seeds`` (the
  objective is their mean), so two candidates differ by their kernels only and the search sees a deterministic
  function. The noise is measured separately: at the optimum and at every compared kernel the objective is
  evaluated at ``spread_seeds`` seeds, and ``objective_spread`` is the standard deviation over them.
* **Global stage:** a scan of the box (a regular grid for one parameter, an unscrambled Sobol sequence beyond;
  points that fail the sampled inequalities or give no kernel are dropped before any simulation), plus the
  catalogue kernels the family contains (:func:`members`), evaluated as one batch in parallel.
* **Local stage:** ``scipy.optimize.minimize(method="Nelder-Mead")`` with the bounds, in the unit box, from the
  best scan points a tenth of the box apart (up to :data:`STARTS`). Nelder-Mead compares values only (no
  gradient from finite differences of a noisy function, which SLSQP, the lattice design's local method, would
  take) and needs one or two evaluations per step. The starts run in lockstep threads: their pending
  evaluations form one batch, run in parallel on the objective's executor (a process pool or Dask).
* The optimum is the best point evaluated, so it is never worse (at the search's seeds) than any family member
  the run evaluated, the catalogue members included. A budget of evaluations (``budget``) and of time
  (``seconds``) stops the search between batches; progress lines say where it is.

The designed kernel is then written exactly (12 digits, normalised exactly) and evaluated again at those
written values (the family path: the same kernel as the file's, tested against the ordinary path to 1e-10),
with the compared kernels through the solver's ordinary path (their own generated code, normalised exactly in
D), at the same settings and seeds: that is the ``objective`` and ``compare`` reported.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field

import numpy as np

from kernelsym.errors import KernelError
from kernelsym.progress import say

__all__ = ["Settings", "members", "noisy_search"]

STARTS = 3
APART = 0.1
XATOL = 1e-3
"""A local search has converged when its simplex spans less than this fraction of the bounds (whatever the spread
of its values: with common random numbers they differ by the kernels only)."""
AGREE = 0.02
"""Local searches whose best point (converged, or when the budget stopped them) lies within this fraction of
the bounds of the optimum agree."""
DEFAULT_BUDGET = 40
SIM_SECONDS = 6 * 3600.0
"""The hard wall-clock limit of a simulation design (``--time-limit``; ``--time`` is the search's soft one)."""
MAX_BUDGET = 100_000


@dataclass(frozen=True)
class Settings:
    """How a simulation design runs (the CLI's flags)."""

    dim: int | None = None
    neighbours: float | None = None
    particles: int | None = None
    t_end: float | None = None
    seeds: int = 1
    spread_seeds: int = 3
    budget: int = DEFAULT_BUDGET
    seconds: float | None = None
    workers: int = 1
    scheduler: str | None = None
    compare: tuple[str, ...] = ()

    def check(self) -> None:
        def count(name, lo, hi):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or not lo <= v <= hi:
                raise KernelError(f"--{name.replace('_', '-')} must be an integer from {lo} to {hi}, got {v!r}")

        count("seeds", 1, 100)
        count("spread_seeds", 1, 100)
        count("budget", 1, MAX_BUDGET)
        count("workers", 1, 4096)
        if self.spread_seeds < self.seeds:
            raise KernelError(f"--spread-seeds ({self.spread_seeds}) must be at least --seeds ({self.seeds}): the "
                              "spread is measured over the search's seeds and more")
        if self.seconds is not None and not (math.isfinite(self.seconds) and self.seconds > 0):
            raise KernelError(f"--time must be a positive number of seconds, got {self.seconds!r}")


@dataclass
class Evaluated:
    """Every candidate evaluated: its point, its objective (inf: infeasible or unstable) and its parts."""

    points: list = field(default_factory=list)
    values: list = field(default_factory=list)
    parts: list = field(default_factory=list)
    simulations: int = 0
    sim_seconds: float = 0.0
    unstable: int = 0

    def best(self):
        i = int(np.argmin(self.values))
        return self.points[i], self.values[i], self.parts[i]


class _Stop(Exception):
    """The budget or the time ran out (raised inside a local search's objective, ends that search)."""


class _Batcher:
    """Lockstep evaluation for the local searches' threads: each thread's request waits until every live
    thread has one pending; the batch then runs at once (in parallel) on the main thread."""

    def __init__(self, run_batch, threads: int):
        self.run_batch = run_batch
        self.cond = threading.Condition()
        self.pending, self.results = {}, {}
        self.active = threads
        self.stopped = False

    def request(self, key, x):
        with self.cond:
            if self.stopped:
                raise _Stop
            self.pending[key] = x
            self.cond.notify_all()
            while key not in self.results:
                if self.stopped:
                    raise _Stop
                self.cond.wait()
            return self.results.pop(key)

    def leave(self):
        with self.cond:
            self.active -= 1
            self.cond.notify_all()

    def serve(self):
        try:
            while True:
                with self.cond:
                    while self.active and len(self.pending) < self.active:
                        self.cond.wait()
                    if not self.active:
                        return
                    batch, self.pending = self.pending, {}
                values = self.run_batch(list(batch.values()))
                with self.cond:
                    self.results.update(zip(batch, values, strict=True))
                    self.cond.notify_all()
        finally:
            with self.cond:
                self.stopped = True
                self.cond.notify_all()


def _scan(lo, hi, n: int, feasible) -> tuple[list, str]:
    """n feasible scan points spread over the box: a regular grid (one parameter) or a Sobol sequence,
    infeasible points dropped (8 n tried)."""
    d = lo.size
    if d == 1:
        unit = np.linspace(0.0, 1.0, 8 * n - 7)[:, None]
        shape = "a regular grid"
    else:
        from scipy.stats import qmc

        unit = qmc.Sobol(d, scramble=False).random(1 << max(3, math.ceil(math.log2(8 * n))))
        shape = "an unscrambled Sobol sequence"
    ok = [lo + u * (hi - lo) for u in unit if feasible(lo + u * (hi - lo))]
    if not ok:
        raise KernelError("infeasible: no point of the scan satisfies the sampled constraints and gives a kernel")
    if d == 1:
        picks = sorted(set(np.linspace(0, len(ok) - 1, min(n, len(ok))).round().astype(int)))
        return [ok[i] for i in picks], f"{shape} of {len(picks)} feasible points"
    return ok[:n], f"{shape}: its first {min(n, len(ok))} feasible points"


def _starts(points, values, lo, hi) -> list:
    width = np.where(hi > lo, hi - lo, 1.0)
    chosen = []
    for i in np.argsort(values, kind="stable"):
        if not math.isfinite(values[i]):
            break
        u = (points[i] - lo) / width
        if any(np.max(np.abs(u - (c - lo) / width)) <= APART for c in chosen):
            continue
        chosen.append(points[i])
        if len(chosen) == STARTS:
            break
    return chosen


def noisy_search(lo, hi, feasible, evaluate, budget: int, seconds: float | None, extra=(), names=()) -> dict:
    """Minimise ``evaluate(list of x) -> list of (value, parts)`` (a batch, run in parallel) over the box.

    ``feasible(x)`` is cheap (sampled constraints, degeneracy); ``extra`` are points evaluated with the scan
    (the family's catalogue members). Returns the best point, its value, the history and how the search went.
    """
    started = time.perf_counter()
    deadline = None if seconds is None else started + seconds
    done = Evaluated()
    seen = {}
    lock = threading.Lock()

    def left() -> int:
        return budget - len(done.points)

    def run_batch(xs):
        fresh = []
        for x in xs:
            key = tuple(np.round(x, 15))
            if key not in seen and key not in {tuple(np.round(f, 15)) for f in fresh}:
                fresh.append(np.asarray(x, dtype=float))
        fresh = fresh[:max(left(), 0)]
        if fresh:
            results = evaluate(fresh)
            with lock:
                for x, (value, parts) in zip(fresh, results, strict=True):
                    seen[tuple(np.round(x, 15))] = value
                    done.points.append(x)
                    done.values.append(value)
                    done.parts.append(parts)
            _progress(done, names, budget, started)
        return [seen.get(tuple(np.round(x, 15)), math.inf) for x in xs]

    n_scan = max(2, min(budget - len(extra), budget // 2 + 1)) if lo.size else 0
    scan, described = _scan(lo, hi, n_scan, feasible)
    extra = [np.asarray(x, dtype=float) for x in extra if feasible(np.asarray(x, dtype=float))]
    first = run_batch([*extra, *scan])
    starts = _starts(np.array([*extra, *scan]), np.array(first), lo, hi)
    width = np.where(hi > lo, hi - lo, 1.0)
    step = 1.0 / max(len(scan) ** (1.0 / lo.size) - 1.0, 1.0)
    results = [None] * len(starts)
    batcher = _Batcher(run_batch, len(starts))

    def local(k, x0):
        from scipy.optimize import minimize

        u0 = (x0 - lo) / width

        best = [x0, seen.get(tuple(np.round(x0, 15)), math.inf)]  # this start's best so far (a stopped search)

        def f(u):
            x = lo + np.clip(u, 0.0, 1.0) * width
            if not feasible(x):
                return math.inf
            key = tuple(np.round(x, 15))
            if key in seen:
                value = seen[key]
            elif left() <= 0 or (deadline is not None and time.perf_counter() > deadline):
                raise _Stop
            else:
                value = batcher.request(k, x)
            if value < best[1]:
                best[:] = [x, value]
            return value

        simplex = [u0] + [np.clip(u0 + step * np.where(u0[i] + step <= 1.0, 1.0, -1.0) * np.eye(lo.size)[i], 0, 1)
                          for i in range(lo.size)]
        try:
            res = minimize(f, u0, method="Nelder-Mead", bounds=[(0.0, 1.0)] * lo.size,
                           options={"initial_simplex": np.array(simplex), "xatol": XATOL, "fatol": math.inf,
                                    "maxfev": 10 * budget})
            results[k] = (lo + np.clip(res.x, 0, 1) * width, float(res.fun), "converged" if res.success else
                          res.message)
        except _Stop:
            results[k] = (best[0], best[1], "stopped by the budget or the time")
        finally:
            batcher.leave()

    if starts and left() > 0 and (deadline is None or time.perf_counter() < deadline):
        threads = [threading.Thread(target=local, args=(k, x0), daemon=True) for k, x0 in enumerate(starts)]
        for t in threads:
            t.start()
        batcher.serve()
        for t in threads:
            t.join()
    else:
        results = [(x0, math.inf, "not started: the budget or the time was spent by the scan") for x0 in starts]
    xb, fb, parts = done.best()
    agreed = sum(1 for x, _, _ in results if np.max(np.abs((x - xb) / width)) <= AGREE)
    return {"x": xb, "value": fb, "parts": parts, "done": done, "scan": described, "scan_points": len(scan),
            "members_evaluated": len(extra), "starts": len(starts), "agreed": agreed,
            "local": [r[2] for r in results], "wall_s": time.perf_counter() - started}


def _progress(done: Evaluated, names, budget, started) -> None:
    x, value, _ = done.best()
    at = ", ".join(f"{n} = {v:.6g}" for n, v in zip(names, x, strict=True))
    say(f"design: {len(done.points)} of at most {budget} evaluations, best objective {value:.6g}"
        + (f" at {at}" if at else "") + f" ({time.perf_counter() - started:.0f} s)")


def members(code, lo, hi, names) -> dict:
    """{catalogue id: parameter values} of the catalogue kernels the family contains within the bounds (the same
    kernel after normalisation: max |w/I - W| < 1e-9 max W on 400 points, fitted by least squares from the
    best of a scan)."""
    from scipy.optimize import least_squares

    from kernelsym import catalogue
    from kernelsym.numeric.codegen import numeric

    support = code.support
    qs = np.linspace(0.0, support, 401)[:-1]
    unit = np.linspace(0.0, 1.0, 33)
    if lo.size <= 2:
        grid = np.stack(np.meshgrid(*[unit] * lo.size, indexing="ij"), -1).reshape(-1, lo.size)
    else:
        from scipy.stats import qmc

        grid = qmc.Sobol(lo.size, scramble=False).random(1024)
    found = {}
    for kid in catalogue.ids():
        kernel = catalogue.get(kid)
        try:
            if float(kernel.support) != support:
                continue
            target = numeric(kernel, 1).w_array(qs)
        except (KernelError, TypeError, ValueError):
            continue

        def residual(x, target=target):
            with np.errstate(all="ignore"):
                r = code.w_array(qs, x) / code.integral(x) - target
            return np.where(np.isfinite(r), r, 1e3)

        scale = float(np.max(np.abs(target)))
        starts = lo + grid * (hi - lo)
        best = min(starts, key=lambda x: float(np.sum(residual(x) ** 2)))
        fit = least_squares(residual, best, bounds=(lo, hi), xtol=1e-15, ftol=1e-15, gtol=1e-15)
        if np.max(np.abs(residual(fit.x))) < 1e-9 * scale:
            tol = max(float(np.max(np.abs(residual(fit.x)))), 1e-12 * scale)
            found[kid] = _snapped(fit.x, lambda x, r=residual, t=tol: np.max(np.abs(r(x))) <= t)
    return found


def _snapped(x, fits) -> list[float]:
    """The fitted values rounded to the fewest decimals (0 to 12) that still fit (a = 1, not 0.9999999999)."""
    for digits in range(13):
        y = np.round(x, digits)
        if fits(y):
            return [float(v) for v in y]
    return [float(v) for v in x]
