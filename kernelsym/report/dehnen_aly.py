"""The report's section "Kernels in two and three dimensions": Dehnen & Aly (2012)'s claims checked (issue 20).

Dehnen & Aly (2012, MNRAS 425, 1068) judge kernels where production codes use them, in 3D and against the
neighbour number. Their claims, each decided here from numbers this report computes (``reproduced``, ``partly``,
``not reproduced``, ``not checkable``, as the seed paper's in :mod:`kernelsym.report.claims`):

(a) Wendland kernels do not pair at any neighbour number; (b) each B-spline pairs beyond a critical neighbour
number; (c) pairing goes with a negative Fourier transform; (d) at low neighbour numbers the quartic spline at
N ~ 60 converges much better than the cubic spline; (e) cost rises sub-linearly with the neighbour number; (f) at
fixed resolution, more neighbours alone do not remove the noise-driven error.

Per kernel (:data:`KERNELS`, M4, M5, M6 and Wendland C2, C4, C6, plus every user kernel of the report: a kernel
given by ``--expr``/``--file`` goes through every test, but, as for the seed paper's claims, never changes a
verdict) one task (:func:`kernel_task`, run in the report's workers) computes

* the 3D Fourier sign (:func:`kernelsym.analysis.fourier.fourier_sign`);
* the zone-wide relation on sc, bcc and fcc over a grid of N, with the first pairing onset bisected
  (:func:`sph.studies.pairingonset.relation_onset`, one zone cache per task, the pattern of
  :func:`kernelsym.report.stability.cached_zone`);
* perturbed-lattice runs (``sph pairing --dim 3``, :func:`sph.studies.pairingonset.run_task`) below and above the
  relation's onset on each lattice, or at high N where it never pairs;
* the cost: the box solver's wall time per step at fixed particle number against N (a measurement: it goes to
  ``timing``, and into the PDF through ``report-timing.tex``, never into ``report.tex``);
* at the ``full`` level also the Gresho-Chan vortex (``sph gresho``) at fixed particle number against N and, at
  N = 60, against the particle number (the convergence order).

Levels (:data:`LEVELS`): ``quick`` (the default report's: the relation for every kernel, simulations for M4 and
the user kernels only, the cost of M4; no Gresho runs, so (d) and (f) are ``not checkable`` there and say which
command decides them) and ``full`` (every kernel simulated on every lattice at :data:`FULL_NEIGHBOURS`, the
relation on a finer and longer grid, the cost of every kernel, the Gresho runs).
"""

from __future__ import annotations

import math
import time
from functools import lru_cache

from kernelsym.report.verdicts import NOT, PARTLY, REPRODUCED, UNCHECKABLE

B_SPLINES = ("b-spline", "m5-quartic-spline", "q-spline")
WENDLAND = ("wendland-c2-3d", "wendland-c4-3d", "wendland-c6-3d")
KERNELS = B_SPLINES + WENDLAND
LATTICES = ("sc", "bcc", "fcc")
LEVELS = ("quick", "full")

#: the relation's grid of N per level (20 to 413, 40 % apart; 20 to 1002, 15 % apart)
RELATION_GRID = {"quick": tuple(round(20.0 * 1.4 ** i, 4) for i in range(10)),
                 "full": tuple(round(20.0 * 1.15 ** i, 4) for i in range(29))}
#: simulated at these multiples of the relation's onset on each lattice (below and above it)
SIM_FACTORS = (0.75, 1.3)
#: simulated here where the relation never pairs on the grid
SIM_NO_ONSET = (150.0, 300.0)
#: the full level also simulates every kernel at these N on every lattice
FULL_NEIGHBOURS = (40.0, 60.0, 90.0, 135.0, 200.0)
T_END, NOISE = 80.0, 1e-3
#: the cost runs: an sc box of COST_CELLS^3 particles (wider than twice the reach at N = 240), COST_STEPS steps
COST_NEIGHBOURS, COST_CELLS, COST_STEPS = (30.0, 60.0, 120.0, 240.0), 10, 20
#: the Gresho-Chan runs of the full level: N at fixed particles; particles at fixed N (the convergence order)
GRESHO_NEIGHBOURS, GRESHO_PARTICLES = (30.0, 60.0, 120.0), 1600
ORDER_NEIGHBOURS, ORDER_PARTICLES = 60.0, (400, 900, 1600, 3600)
#: who is simulated, costed and run through the Gresho vortex at each level (users: every user kernel too)
SIMULATED = {"quick": ("b-spline",), "full": KERNELS}
COSTED = {"quick": ("b-spline",), "full": KERNELS}
ORDERED = ("b-spline", "m5-quartic-spline")

# thresholds of the verdicts (each with its reason in THRESHOLDS)
MUCH = 1.5
ORDER_GAIN = 0.3
SUBLINEAR = 0.9
NO_GAIN = 0.8
THRESHOLDS = {
    "MUCH": "'much better' convergence: the quartic's Gresho L1 at the largest particle number at least 1.5 times "
            "below the cubic's",
    "ORDER_GAIN": "and its convergence order at least 0.3 higher (the orders of a 2D Gresho run are ~0.3-1.2)",
    "SUBLINEAR": "sub-linear cost: the log-log slope of the CPU time per step against N at most 0.9 (a slope "
                 "within 0.1 of 1 is linear within the timing noise of a shared machine)",
    "NO_GAIN": "more neighbours do not remove the error when the Gresho L1 at the largest N is at least 0.8 times "
               "that at the middle N (at most a 20 % gain for doubling N)",
}


def selected(report_kernels) -> tuple[list, list]:
    """The section's kernels: :data:`KERNELS` (whatever the report selected) and every user kernel of the report."""
    from kernelsym import catalogue

    return [catalogue.get(k) for k in KERNELS], [k for k in report_kernels if is_user(k)]


def jobs(kernels, user_kernels, level: str) -> list[tuple]:
    """One :func:`kernel_task` job per kernel: (kernel, level, simulate, cost, gresho)."""
    out = []
    for k in kernels:
        out.append((k, level, k.id in SIMULATED[level], k.id in COSTED[level], level == "full"))
    for k in user_kernels:
        out.append((k, level, True, True, level == "full"))
    return out


# -- one kernel's tests (the report's worker runs them) ------------------------------------------------------

def _fourier(kernel) -> dict:
    from kernelsym.analysis.fourier import fourier_sign

    s = fourier_sign(kernel, 3)
    return {k: s[k] for k in ("nonnegative", "min", "k_min", "k_max")}


def _sim_neighbours(onset, level: str) -> list[float]:
    """The N simulated on one lattice: below and above the relation's onset, or high where it never pairs."""
    if onset is None:
        ns = list(SIM_NO_ONSET)
    else:
        ns = [round(f * onset["neighbours"], 1) for f in SIM_FACTORS]
    if level == "full":
        ns = sorted(set(ns) | set(FULL_NEIGHBOURS))
    return ns


def _cost(kernel) -> list[dict]:
    """The box solver's CPU time per step (sc, COST_CELLS^3 particles, one thread) at each COST_NEIGHBOURS: the
    thread's CPU time of a run of COST_STEPS + 5 steps minus that of a run of 5 (the set-up cancels), over
    COST_STEPS; CPU, not wall time, so that other jobs on the machine do not enter (the wall time is kept)."""
    from kernelsym.numeric.lattices import alpha_for_neighbours
    from sph.studies.boxstudy import numeric_kernel, run_box_pairing

    nk = numeric_kernel(kernel, 3)
    dt = 0.15 / math.sqrt(1.4)  # the pairing scene's step at p = rho = 1, gamma = 1.4
    run_box_pairing(kernel, dim=3, lattice="sc", alpha=alpha_for_neighbours(nk.support, 3, COST_NEIGHBOURS[0]),
                    cells=(COST_CELLS,) * 3, t_end=dt, threads=1)  # compiled before any timing (any support R)

    def timed(alpha, steps):
        t0 = time.thread_time()
        r = run_box_pairing(kernel, dim=3, lattice="sc", alpha=alpha, cells=(COST_CELLS,) * 3, noise=1e-6,
                            t_end=steps * dt * (1 - 1e-9), seed=1, threads=1)
        return time.thread_time() - t0, r

    out = []
    for n in COST_NEIGHBOURS:
        alpha = alpha_for_neighbours(nk.support, 3, n)
        short, _ = timed(alpha, 5)
        long, r = timed(alpha, COST_STEPS + 5)
        out.append({"neighbours": n, "particles": r["particles"], "steps": COST_STEPS,
                    "cpu_s_per_step": max(long - short, 0.0) / COST_STEPS,
                    "wall_s_per_step": r["run_s"] / max(r["steps"], 1)})
    return out


def _gresho(kernel) -> list[dict]:
    from sph.studies.gresho import run_gresho

    runs = [(n, GRESHO_PARTICLES) for n in GRESHO_NEIGHBOURS]
    if kernel.id in ORDERED or is_user(kernel):
        runs += [(ORDER_NEIGHBOURS, p) for p in ORDER_PARTICLES if (ORDER_NEIGHBOURS, p) not in runs]
    out = []
    for n, p in runs:
        r = run_gresho(kernel, particles=p, neighbours=n)
        out.append({"neighbours": n, "particles": r["particles"], "L1_v": r["L1_v"], "status": r["status"],
                    "steps": r["steps"]})
    return out


def is_user(kernel) -> bool:
    from kernelsym.report.data import source_of

    return source_of(kernel) == "user"


def _try(errors: list, what: str, fn, *args):
    try:
        return fn(*args)
    except Exception as exc:  # one test's failure is that kernel's result, recorded
        from sph.studies.pairingonset import one_line

        errors.append({"test": what, "message": one_line(exc)})
        return None


#: the on-disk cache of the section's deterministic results (``$KERNELSYM_CACHE/report-dehnen-aly``); set
#: ``KERNELSYM_DA_CACHE=0`` to compute everything afresh
CACHE_ENV, CACHE_FORMAT = "KERNELSYM_DA_CACHE", "kernelsym-dehnen-aly/1"
_SOURCES = ("kernelsym.report.dehnen_aly", "sph.studies.pairingonset", "sph.studies.boxstudy", "sph.solver.box",
            "sph.solver.boxloops", "sph.solver.boxgen", "sph.solver.truncation", "sph.scenes.boxpairing",
            "sph.scenes.boxlattice", "kernelsym.numeric.dispersion", "kernelsym.numeric.lattices",
            "kernelsym.analysis.fourier", "sph.studies.gresho", "sph.scenes.gresho", "kernelsym.numeric.codegen")


@lru_cache(maxsize=1)
def _source_digest() -> str:
    """A digest of the code the cached results depend on (these modules' source, numpy's and numba's versions),
    read once per process (a file edited while a report runs does not split its tasks between two keys)."""
    import hashlib
    import importlib
    from pathlib import Path

    import numba
    import numpy

    digest = hashlib.sha256(f"{numpy.__version__} {numba.__version__}".encode())
    for name in _SOURCES:
        digest.update(Path(importlib.import_module(name).__file__).read_bytes())
    return digest.hexdigest()


def cache_key(job: tuple) -> str:
    """Everything one kernel's deterministic results depend on: the code, the kernel's exact data, the level and
    the section's settings (the cost, a measurement, is never cached)."""
    import sympy as sp

    kernel, level, simulate, _, gresho = job
    settings = [RELATION_GRID[level], LATTICES, SIM_FACTORS, SIM_NO_ONSET, FULL_NEIGHBOURS, T_END, NOISE,
                GRESHO_NEIGHBOURS, GRESHO_PARTICLES, ORDER_NEIGHBOURS, ORDER_PARTICLES, ORDERED]
    return "\n".join([CACHE_FORMAT, _source_digest(), kernel.id, kernel.name, sp.srepr(kernel.w),
                      sp.srepr(kernel.support), level, str(bool(simulate)), str(bool(gresho)), repr(settings)])


def _cache_path(key: str):
    import hashlib

    from kernelsym.numeric.generated import cache_dir

    return cache_dir() / "report-dehnen-aly" / f"{hashlib.sha256(key.encode()).hexdigest()[:24]}.json"


def cached(job: tuple) -> dict | None:
    """The entry stored for ``job``, when caching is on and the stored key equals this job's (else None)."""
    import json
    import os

    if os.environ.get(CACHE_ENV, "1") == "0":
        return None
    key = cache_key(job)
    try:
        stored = json.loads(_cache_path(key).read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    if not isinstance(stored, dict) or stored.get("key") != key or not isinstance(stored.get("entry"), dict):
        return None  # another job's file (a hash collision) or a damaged one: compute afresh
    return stored["entry"]


def store(job: tuple, entry: dict) -> None:
    """Keep ``entry`` (complete: no test failed) for the next report; a cache that cannot be written is skipped."""
    import os

    from kernelsym.outfiles import dumps, write_atomic

    if os.environ.get(CACHE_ENV, "1") == "0" or entry["errors"]:
        return
    key = cache_key(job)
    try:
        path = _cache_path(key)
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(path, dumps({"key": key, "entry": entry}))
    except Exception:  # noqa: BLE001 - a cache is an optimisation: a read-only or full disk costs time, not results
        pass


def kernel_task(job: tuple) -> tuple:
    """One kernel's tests (picklable, module level): ``(entry, cost rows, seconds)``; the entry is deterministic
    (it goes to report.json and report.tex; read from the cache of :func:`cached` when the same code computed it
    for the same kernel and settings), the cost rows are a measurement (they go to ``timing``, never cached)."""
    kernel, level, simulate, cost, gresho = job
    t0 = time.perf_counter()
    entry = cached(job)
    if entry is None:
        entry = _compute(job)
        store(job, entry)
    errors = entry["errors"]
    unusable = any(e["test"].startswith("every test") for e in errors)
    costs = _try(errors, "cost", _cost, kernel) if cost and not unusable else None
    return entry, costs, time.perf_counter() - t0


def _compute(job: tuple) -> dict:
    """One kernel's deterministic tests: the Fourier sign, the relation, the simulations, the Gresho runs."""
    from sph.studies.pairingonset import relation_onset, run_task, simulated_onset

    kernel, level, simulate, cost, gresho = job
    errors: list = []
    from sph.studies.pairingonset import _numeric

    if _try(errors, "every test (the kernel in 3D)", _numeric, kernel) is None:  # one line, not one per test
        return {"id": kernel.id, "name": kernel.name, "source": "user" if is_user(kernel) else "catalogue",
                "fourier3": None, "relation": {}, "runs": [], "simulation": {}, "gresho": None, "errors": errors}
    entry = {"id": kernel.id, "name": kernel.name, "source": "user" if is_user(kernel) else "catalogue",
             "fourier3": _try(errors, "fourier", _fourier, kernel), "relation": {}, "runs": [], "simulation": {}}
    cache: dict = {}
    for lat in LATTICES:
        rel = _try(errors, f"relation {lat}", relation_onset, kernel, lat, RELATION_GRID[level], 1e-3, cache)
        entry["relation"][lat] = None if rel is None else {
            k: rel[k] for k in ("neighbours", "pairs", "unstable", "pairs_ranges", "unstable_ranges", "onset",
                                "undefined")}
        if not simulate or rel is None:
            continue
        rows = []
        for n in _sim_neighbours(rel["onset"], level):
            task = {"kernel": kernel, "lattice": lat, "neighbours": n, "t_end": T_END, "noise": NOISE, "seed": 1,
                    "particles": 512, "backend": "numba"}
            row = _try(errors, f"simulation {lat} N = {n:g}", run_task, task)
            if row is not None:
                rows.append({k: row[k] for k in ("lattice", "neighbours", "alpha", "particles", "clumped",
                                                 "clumped_at", "min_separation_over_nearest", "fastest_branch",
                                                 "pairs_predicted", "steps")})
        entry["runs"] += rows
        entry["simulation"][lat] = simulated_onset([{**r, "error": None} for r in rows])
    entry["gresho"] = _try(errors, "gresho", _gresho, kernel) if gresho else None
    entry["errors"] = errors
    return entry


def section(kernels, user_kernels, level: str, results=None) -> tuple[dict, dict]:
    """The section's data ``{"level", "kernels": [entry...], "claims": [...]}`` (claims added by :func:`claims`
    later, when the report's other data is there) and the cost rows by kernel id (for ``timing``).
    ``results``: the :func:`kernel_task` outcomes computed elsewhere (the workers), one per job, in order."""
    js = jobs(kernels, user_kernels, level)
    entries, costs, seconds = [], {}, {}
    for job, res in zip(js, results if results is not None else [None] * len(js), strict=True):
        if res is None:
            res = kernel_task(job)
        if isinstance(res, Exception):
            from kernelsym.report import _message

            res = ({"id": job[0].id, "name": job[0].name, "source": "user" if is_user(job[0]) else "catalogue",
                    "fourier3": None, "relation": {}, "runs": [], "simulation": {}, "gresho": None,
                    "errors": [{"test": "all", "message": _message(res)}]}, None, 0.0)
        entry, cost, dt = res
        entries.append(entry)
        seconds[entry["id"]] = dt
        if cost:
            costs[entry["id"]] = cost
    data = {"level": level, "reference": CITATION, "lattices": list(LATTICES),
            "relation_grid": list(RELATION_GRID[level]), "t_end": T_END, "noise": NOISE,
            "cost_setup": {"lattice": "sc", "particles": COST_CELLS ** 3, "steps": COST_STEPS,
                           "neighbours": list(COST_NEIGHBOURS)},
            "gresho_setup": {"neighbours": list(GRESHO_NEIGHBOURS), "particles": GRESHO_PARTICLES,
                             "order_neighbours": ORDER_NEIGHBOURS, "order_particles": list(ORDER_PARTICLES)}
            if level == "full" else None,
            "kernels": entries}
    return data, {"cost": costs, "seconds": seconds}


CITATION = ("W. Dehnen and H. Aly, Improving convergence in smoothed particle hydrodynamics simulations without "
            "pairing instability, Mon. Not. R. Astron. Soc. 425 (2012) 1068-1082")


# -- the claims ------------------------------------------------------------------------------------------------

def _claim(cid, claim, verdict, result, numbers=None, runs=(), tables=()):
    return {"id": cid, "claim": claim, "verdict": verdict,
            "evidence": {"result": result, "numbers": numbers or {}, "runs": list(runs), "tables": list(tables)}}


def _by_id(da: dict) -> dict:
    return {e["id"]: e for e in da["kernels"] if e["source"] != "user"}


def _pairs_anywhere(e: dict):
    """(pairs somewhere on the grid of some lattice?, the lattices with their ranges); None when not computed."""
    rel = [(lat, r) for lat, r in (e.get("relation") or {}).items() if r is not None]
    if len(rel) < len(LATTICES):
        return None, {}
    return any(r["pairs_ranges"] for _, r in rel), {lat: r["pairs_ranges"] for lat, r in rel if r["pairs_ranges"]}


def _fmt(n) -> str:
    return "none" if n is None else f"{n:.1f}"


def claim_a(da: dict) -> dict:
    text = "Wendland kernels do not pair at any neighbour number (3D)"
    ks = _by_id(da)
    have = [k for k in WENDLAND if k in ks and _pairs_anywhere(ks[k])[0] is not None]
    grid = da["relation_grid"]
    if not have:
        return _claim("da-wendland-no-pairing", text, UNCHECKABLE, "needs the relation of the Wendland kernels",
                      tables=["tab:da-onsets"])
    pairing = {k: _pairs_anywhere(ks[k])[1] for k in have if _pairs_anywhere(ks[k])[0]}
    runs = [(k, r) for k in have for r in ks[k]["runs"]]
    clumped = [(k, r) for k, r in runs if r["clumped"]]
    names = ", ".join(ks[k]["name"] for k in have)
    rel = (f"the zone-wide relation finds no pairing (longitudinal branch >= 0 everywhere) for {names} on sc, bcc "
           f"and fcc at any of the {len(grid)} neighbour numbers N = {grid[0]:g}-{grid[-1]:.0f}")
    if pairing:
        rel = "the relation pairs for " + "; ".join(f"{ks[k]['name']} ({', '.join(pairing[k])})" for k in pairing)
    if runs:
        sim = (f"; of {len(runs)} perturbed-lattice runs (N up to {max(r['neighbours'] for _, r in runs):g}) "
               f"{len(clumped)} clumped" + (": " + ", ".join(f"{ks[k]['name']} {r['lattice']} N = "
                                                            f"{r['neighbours']:g}" for k, r in clumped)
                                            if clumped else ""))
    else:
        sim = "; not simulated at this level (kernelsym report --full runs them)"
    if pairing:
        verdict = NOT if len(pairing) == len(have) else PARTLY
    elif clumped:
        verdict = PARTLY
    else:
        verdict = REPRODUCED if len(have) == len(WENDLAND) else PARTLY
    return _claim("da-wendland-no-pairing", text, verdict, rel + sim,
                  {"kernels": have, "grid": [grid[0], grid[-1]], "runs": len(runs), "clumped": len(clumped)},
                  [f"{k} {r['lattice']} N={r['neighbours']:g}" for k, r in runs],
                  ["tab:da-onsets", "tab:da-ranges", "tab:da-runs"])


def claim_b(da: dict) -> dict:
    text = "each B-spline pairs beyond a critical neighbour number (3D)"
    ks = _by_id(da)
    have = [k for k in B_SPLINES if k in ks and len([r for r in ks[k]["relation"].values() if r]) == len(LATTICES)]
    if not have:
        return _claim("da-bspline-critical-n", text, UNCHECKABLE, "needs the relation of the B-splines",
                      tables=["tab:da-onsets"])
    parts, numbers, ok, consistent, runs = [], {}, [], True, []
    for k in have:
        e = ks[k]
        onsets = {lat: e["relation"][lat]["onset"] for lat in LATTICES}
        numbers[k] = {"relation": {lat: None if o is None else o["neighbours"] for lat, o in onsets.items()}}
        found = all(o is not None and not o["below_grid"] for o in onsets.values())
        ok.append(found)
        cell = ", ".join(f"{lat} {_fmt(None if o is None else o['neighbours'])}" for lat, o in onsets.items())
        sim = e.get("simulation") or {}
        if sim:
            numbers[k]["simulation"] = {lat: s for lat, s in sim.items()}
            bits = []
            for lat, s in sim.items():
                o = onsets[lat]
                mine = [r for r in e["runs"] if r["lattice"] == lat]
                above = [r for r in mine if o and r["neighbours"] > o["neighbours"]]
                early = [r for r in mine if r["clumped"] and (o is None or r["neighbours"] < o["neighbours"])]
                confirmed = any(r["clumped"] for r in above)
                consistent &= confirmed
                runs += [f"{k} {lat} N={r['neighbours']:g}" for r in mine]
                bit = f"{lat} " + ("clumps from " + f"{s['onset']:g}" + (f", not at {s['below']:g}" if
                                                                          s["below"] is not None else "")
                                   if s["onset"] is not None else f"no clumping up to {s['largest']:g}")
                if not confirmed:
                    bit += " (no run above the critical N clumped by the end time)"
                if early:
                    bit += (" (clumped below the critical N at " + ", ".join(f"{r['neighbours']:g}" for r in early)
                            + ", where the lattice only shears: a shear grown non-linear)")
                bits.append(bit)
            parts.append(f"{e['name']}: relation {cell}; simulation {'; '.join(bits)}")
        else:
            parts.append(f"{e['name']}: relation {cell}; not simulated at this level")
    if all(ok) and consistent and len(have) == len(B_SPLINES):
        verdict = REPRODUCED
    elif any(ok):
        verdict = PARTLY
    else:
        verdict = NOT
    return _claim("da-bspline-critical-n", text, verdict,
                  "critical N (zone-wide pairing onset, bisected to 1e-3 in alpha) per lattice. " + ". ".join(parts),
                  numbers, runs, ["tab:da-onsets", "tab:da-ranges", "tab:da-runs"])


def claim_c(da: dict, report_entries: list[dict]) -> dict:
    """Over the section's kernels (their scans) and the report's other kernels with a 3D zone table."""
    text = "pairing goes with a negative Fourier transform (3D)"
    rows = []
    for e in da["kernels"]:
        if e["source"] == "user":
            continue
        pairs, _ = _pairs_anywhere(e)
        f = e.get("fourier3")
        if pairs is not None and f is not None:
            rows.append((e["id"], e["name"], not f["nonnegative"], pairs, "scan"))
    done = {r[0] for r in rows}
    for e in report_entries:
        z = e.get("stability_zone") or {}
        f = ((e.get("fourier") or {}).get("3") or {}).get("nonnegative")
        if e["id"] in done or e["source"] == "user" or not z.get("pairs_sc") or f is None:
            continue
        pairs = any(p["pairs"] for p in z["pairs_sc"]) or any(c.get("pairs") for c in z["lattices"].values())
        rows.append((e["id"], e["name"], not f, pairs, "report"))
    if not rows:
        return _claim("da-fourier-sign", text, UNCHECKABLE, "needs the Fourier signs and relations",
                      tables=["tab:da-onsets"])
    fails = [r for r in rows if r[2] != r[3]]
    da_fails = [r for r in fails if r[4] == "scan"]
    verdict = REPRODUCED if not fails else PARTLY if len(fails) * 2 <= len(rows) else NOT
    desc = (f"pairs somewhere exactly when the 3D transform is somewhere negative for {len(rows) - len(fails)} of "
            f"{len(rows)} kernels ({sum(r[4] == 'scan' for r in rows)} scanned here over N on sc, bcc, fcc"
            + (f", {sum(r[4] == 'report' for r in rows)} from the stability section's sc/bcc/fcc tables)"
               if any(r[4] == "report" for r in rows) else ")"))
    if fails:
        desc += "; it fails for " + ", ".join(
            f"{name} ({'negative transform, no pairing' if neg else 'non-negative transform, pairs'})"
            for _, name, neg, _, _ in fails)
        if not da_fails:
            desc += "; it holds for every B-spline and Wendland kernel"
    return _claim("da-fourier-sign", text, verdict, desc,
                  {"kernels": len(rows), "fails": [r[0] for r in fails]}, [r[0] for r in rows],
                  ["tab:da-onsets", "tab:stability-zone"])


def _order(rows: list[dict]):
    import numpy as np

    pts = [(r["particles"], r["L1_v"]) for r in rows if r["neighbours"] == ORDER_NEIGHBOURS and r.get("L1_v")]
    if len({p for p, _ in pts}) < 2:
        return None, None
    x = np.log([p ** -0.5 for p, _ in pts])
    y = np.log([v for _, v in pts])
    best = max(pts)
    return float(np.polyfit(x, y, 1)[0]), best


def claim_d(da: dict) -> dict:
    text = "at low neighbour numbers the quartic spline at N ~ 60 converges much better than the cubic spline"
    ks = _by_id(da)
    if not all(ks.get(k, {}).get("gresho") for k in ORDERED):
        return _claim("da-quartic-converges", text, UNCHECKABLE,
                      "needs the Gresho-Chan runs at N = 60 and 400-3600 particles of kernelsym report --full "
                      "(sph study gresho b-spline m5-quartic-spline --neighbours 60 --particles 400,900,1600,3600)",
                      tables=["tab:da-gresho"])
    (p4, b4), (p5, b5) = (_order(ks[k]["gresho"]) for k in ORDERED)
    if p4 is None or p5 is None:
        return _claim("da-quartic-converges", text, UNCHECKABLE, "a Gresho run failed", tables=["tab:da-gresho"])
    ratio = b4[1] / b5[1]
    gain = p5 - p4
    hits = (ratio >= MUCH) + (gain >= ORDER_GAIN)
    verdict = REPRODUCED if hits == 2 else PARTLY if hits == 1 else NOT
    return _claim("da-quartic-converges", text, verdict,
                  f"Gresho-Chan at N = {ORDER_NEIGHBOURS:g}: L1(v_phi) at {b4[0]} particles M4 {b4[1]:.3g}, M5 "
                  f"{b5[1]:.3g} (ratio {ratio:.2f}); order p of L1 ~ d^p over {ORDER_PARTICLES[0]}-"
                  f"{ORDER_PARTICLES[-1]} particles M4 {p4:.2f}, M5 {p5:.2f}",
                  {"ratio": ratio, "order": {"b-spline": p4, "m5-quartic-spline": p5}},
                  [f"gresho {k} N=60 P={p}" for k in ORDERED for p in ORDER_PARTICLES], ["tab:da-gresho"])


def slope(rows: list[dict], key: str = "cpu_s_per_step") -> float | None:
    """The least-squares slope of log(CPU time per step) against log N."""
    import numpy as np

    pts = [(r["neighbours"], r[key]) for r in rows or () if r.get(key)]
    if len(pts) < 2:
        return None
    return float(np.polyfit(np.log([n for n, _ in pts]), np.log([t for _, t in pts]), 1)[0])


def claim_e(da: dict, costs: dict) -> dict:
    """Decided from the cost rows (a measurement): its verdict and numbers vary run to run, so report.tex shows
    them through report-timing.tex (:func:`timing_macros`)."""
    text = "computational cost rises sub-linearly with the neighbour number"
    ks = _by_id(da)
    slopes = {k: slope(costs.get(k)) for k in ks if costs.get(k)}
    slopes = {k: s for k, s in slopes.items() if s is not None}
    if not slopes:
        return _claim("da-cost-sublinear", text, UNCHECKABLE, "needs the cost runs", tables=["tab:da-cost"])
    below = [k for k, s in slopes.items() if s <= SUBLINEAR]
    linear = [k for k, s in slopes.items() if s >= 1.0]
    verdict = REPRODUCED if len(below) == len(slopes) else NOT if len(linear) == len(slopes) else PARTLY
    setup = f"{COST_CELLS ** 3} particles, sc, N = {COST_NEIGHBOURS[0]:g}-{COST_NEIGHBOURS[-1]:g}"
    return _claim("da-cost-sublinear", text, verdict,
                  f"CPU time per step of the box solver ({setup}, one thread): log-log slope " +
                  ", ".join(f"{ks[k]['name']} {s:.2f}" for k, s in slopes.items()) + " (measured in this run)",
                  {"slope": slopes}, [f"cost {k}" for k in slopes], ["tab:da-cost"])


def claim_f(da: dict) -> dict:
    text = "at fixed resolution, more neighbours alone do not remove the noise-driven error"
    ks = _by_id(da)
    have = {k: [r for r in ks[k]["gresho"] if r["particles"] == GRESHO_PARTICLES and r.get("L1_v")]
            for k in KERNELS if k in ks and ks[k].get("gresho")}
    have = {k: sorted(v, key=lambda r: r["neighbours"]) for k, v in have.items() if len(v) >= 3}
    if not have:
        return _claim("da-more-neighbours", text, UNCHECKABLE,
                      f"needs the Gresho-Chan runs at {GRESHO_PARTICLES} particles and N = "
                      f"{', '.join(f'{n:g}' for n in GRESHO_NEIGHBOURS)} of kernelsym report --full (sph study "
                      "gresho --neighbours 30,60,120)", tables=["tab:da-gresho"])
    gains = {k: v[-1]["L1_v"] / v[-2]["L1_v"] for k, v in have.items()}
    first = have[next(iter(have))]
    held = [k for k, g in gains.items() if g >= NO_GAIN]
    verdict = REPRODUCED if len(held) == len(have) else PARTLY if held else NOT
    return _claim("da-more-neighbours", text, verdict,
                  f"Gresho-Chan L1(v_phi) at {GRESHO_PARTICLES} particles, N = {first[-2]['neighbours']:g} -> "
                  f"{first[-1]['neighbours']:g}: ratio " +
                  ", ".join(f"{ks[k]['name']} {g:.2f}" for k, g in gains.items()),
                  {"ratio": gains}, [f"gresho {k} P={GRESHO_PARTICLES}" for k in have], ["tab:da-gresho"])


def claims(da: dict, report_entries: list[dict], costs: dict) -> list[dict]:
    """Claims (a)-(f) in order: ``[{id, claim, verdict, evidence: {result, numbers, runs, tables}}]``."""
    return [claim_a(da), claim_b(da), claim_c(da, report_entries), claim_d(da), claim_e(da, costs), claim_f(da)]


# -- LaTeX ------------------------------------------------------------------------------------------------------

COST_CLAIM = "da-cost-sublinear"


def _ranges(ranges) -> str:
    if not ranges:
        return "none"
    return ", ".join(f"{a:.0f}" if a == b else f"{a:.0f}--{b:.0f}" for a, b in ranges)


def _onset_cell(rel: dict | None) -> str:
    from kernelsym.report.latex import num

    if rel is None:
        return "--"
    o = rel["onset"]
    if o is None:
        return r"\textcolor{ok}{never}"
    head = r"$\le$ " if o["below_grid"] else ""
    return rf"{head}${num(o['neighbours'], 3)}$ ($\alpha = {o['alpha']:.3f}$)"


def _sim_cell(e: dict, lat: str) -> str:
    s = (e.get("simulation") or {}).get(lat)
    if not s or not s["runs"]:
        return "--"
    if s["onset"] is None:
        return rf"none to ${s['largest']:g}$" + (" (clumped at " + ", ".join(f"${n:g}$" for n in s["clumped"]) + ")"
                                                 if s["clumped"] else "")
    return rf"from ${s['onset']:g}$" + (rf", not ${s['below']:g}$" if s["below"] is not None else "")


def timing_macros(timing: dict) -> list[str]:
    """Lines of report-timing.tex for the section: the cost claim's verdict, colour and result, and each cost
    (ms per step) as ``\\ksdacost{<kernel id>}{<N>}`` (measured: never in report.tex)."""
    from kernelsym.report.latex import VERDICT_COLOUR, escape, prose

    t = timing.get("dehnen_aly") or {}
    c = t.get("cost_claim")
    lines = []
    if c:
        lines += [rf"\renewcommand{{\ksdacostverdict}}{{{c['verdict']}}}",
                  rf"\renewcommand{{\ksdacostcolour}}{{{VERDICT_COLOUR[c['verdict']]}}}",
                  rf"\renewcommand{{\ksdacostresult}}{{{prose(c['evidence']['result'])}}}"]
    for kid, rows in sorted((t.get("cost") or {}).items()):
        for r in rows:
            lines.append(rf"\expandafter\def\csname ksdacost@{escape(kid)}@{r['neighbours']:g}\endcsname"
                         rf"{{{1e3 * r['cpu_s_per_step']:.2f}}}")
        s = slope(rows)
        if s is not None:
            lines.append(rf"\expandafter\def\csname ksdacost@{escape(kid)}@slope\endcsname{{{s:.2f}}}")
    return lines


def latex(data: dict) -> str:
    """The section (its heading included), or "" when the report has no such section."""
    from kernelsym.report.latex import VERDICT_COLOUR, escape, num, prose

    da = data.get("dehnen_aly")
    if not da:
        return ""
    ks = da["kernels"]
    grid = da["relation_grid"]
    lattices = da["lattices"]
    full = da["level"] == "full"
    out = [r"\ksbarrier", r"\section{Kernels in two and three dimensions}\label{sec:dehnen-aly}", "",
           r"Dehnen \& Aly~\cite{dehnen2012} judge kernels in 3D and against the neighbour number, where production "
           r"codes use them. Their claims are checked here as the seed paper's are (Section~\ref{sec:claims}): "
           r"each is decided from numbers this report computes, with the runs that decided it, for the kernels "
           r"they name (M4, M5, M6 = the paper's Q-spline; Wendland C2, C4, C6)"
           + (r" and every user kernel, which goes through every test but, as in Section~\ref{sec:claims}, never "
              r"changes a verdict" if any(e["source"] == "user" for e in ks) else "") + ". "
           + (r"This is the \texttt{--full} level of \texttt{kernelsym report}: every kernel is simulated on every "
              r"lattice, and the Gresho-Chan runs decide claims (d) and (f)." if full else
              r"This is the \texttt{--quick} level (the default): the relation for every kernel, the simulations "
              r"and the cost for M4 (and user kernels) only, no Gresho-Chan runs; \texttt{kernelsym report --full} "
              r"runs the paper-scale studies (\texttt{docs/dehnen-aly.md} says how long each level takes)."), "",
           r"\textbf{Conventions.} Dehnen \& Aly write a kernel over its compact support radius $H$ and count "
           r"$N_H = \frac{4\pi}{3} H^3 n$ neighbours ($n$ the number density); their $h$ is a resolution scale "
           r"derived from the kernel's second moment, not its support. Here $h$ scales $q = r/h$ and the support is "
           r"$R h$, so $H = R h$; on a lattice of spacing $d = n^{-1/3}$ (one particle per volume $d^3$), "
           r"$h = \alpha d$ and $N = \frac{4\pi}{3}(R\alpha)^3 = N_H$: the same $N$ is the same neighbour count on the "
           r"simple (sc), body-centred (bcc) and face-centred cubic (fcc) lattice. A lattice \emph{pairs} where the "
           r"zone-wide relation of the solver's scheme (Section~\ref{sec:stability}) has its longitudinal branch "
           r"negative somewhere in the first Brillouin zone; its onset is the first $N$ of the grid $N = "
           rf"{grid[0]:g}, \ldots, {grid[-1]:.0f}$ ({len(grid)} values) that pairs, bisected to $10^{{-3}}$ in "
           r"$\alpha$. A perturbed-lattice run (\texttt{sph pairing --dim 3}: the periodic box of at least 512 "
           rf"particles, wider than twice the reach, random displacements of ${num(da['noise'], 2)}\,d$, fixed $h$, "
           rf"no viscosity, to $t = {da['t_end']:g}\,d\sqrt{{\rho/p}}$) \emph{{clumps}} when two particles come "
           r"closer than half the lattice's nearest-neighbour distance. Runs near the onset clump late or not "
           r"at all (the growth rate tends to 0 there), and a lattice that only shears also disorders and may clump.",
           ""]
    # the claims
    have = {"tab:da-onsets", "tab:da-cost", "tab:da-ranges"}
    if any((e.get("stability_zone") or {}).get("lattices") for e in data["kernels"]):
        have.add("tab:stability-zone")
    if any(e["runs"] for e in ks):
        have.add("tab:da-runs")
    if any(e.get("gresho") for e in ks):
        have.add("tab:da-gresho")
    words = {"tab": "Table", "fig": "Figure", "sec": "Section"}
    letters = "abcdef"
    missing = {"da-quartic-converges": "the Gresho-Chan runs of the --full level (not run at this level)",
               "da-more-neighbours": "the Gresho-Chan runs of the --full level (not run at this level)"}
    for i, c in enumerate(da["claims"]):
        tables = ", ".join(rf"{words[x.split(':')[0]]}~\ref{{{x}}}" for x in c["evidence"]["tables"] if x in have)
        if c["id"] == COST_CLAIM:  # measured: its verdict and numbers come from report-timing.tex
            out.append(rf"\claim{{{letters[i]}}}{{{prose(c['claim'])}}}{{\ksdacostcolour}}{{\ksdacostverdict}}"
                       rf"{{Dehnen \& Aly 2012}}{{{escape(c['id'])}}}")
            out.append(r"\claimpart{Result}{\ksdacostresult.}")
        else:
            out.append(rf"\claim{{{letters[i]}}}{{{prose(c['claim'])}}}{{{VERDICT_COLOUR[c['verdict']]}}}"
                       rf"{{{c['verdict']}}}{{Dehnen \& Aly 2012}}{{{escape(c['id'])}}}")
            out.append(rf"\claimpart{{Result}}{{{prose(c['evidence']['result'])}.}}")
        out.append(rf"\claimpart{{Decided by}}{{{tables or prose(missing.get(c['id'], 'no table'))}.}}")
    out.append("")
    # the onsets table
    rows = []
    for e in ks:
        f = e.get("fourier3")
        fcell = "--" if f is None else (r"\textcolor{ok}{yes}" if f["nonnegative"] else
                                        rf"\textcolor{{bad}}{{no}} (${num(f['min'], 2)}$)")
        name = escape(e["name"]) + (" (U)" if e["source"] == "user" else "")
        rows.append(" & ".join([name, fcell] + [_onset_cell(e["relation"].get(lat)) for lat in lattices]
                               + [_sim_cell(e, lat) for lat in lattices]) + r" \\")
    out += [r"\begin{table}[htbp]", r"\centering",
            r"\caption{Pairing against the neighbour number $N$ in 3D: the sign of the 3D Fourier transform (its "
            r"minimum over $\hat W_3(0)$ where negative); the zone-wide relation's first pairing onset on each "
            r"lattice (never: the longitudinal branch is non-negative at every $N$ of the grid, "
            rf"${grid[0]:g}$--${grid[-1]:.0f}$); the simulated onset, the smallest simulated $N$ from which every run "
            r"clumps, with the largest below it that did not (-- not simulated at this level). U: a user "
            r"kernel.}\label{tab:da-onsets}",
            r"\fit{\begin{tabular}{@{}l l " + "l " * (2 * len(lattices)) + "@{}}", r"\toprule",
            rf" & & \multicolumn{{{len(lattices)}}}{{c}}{{relation: pairs from $N$}} & "
            rf"\multicolumn{{{len(lattices)}}}{{c}}{{simulation: clumps}} \\",
            r"Kernel & $\hat W_3 \ge 0$ & " + " & ".join(list(lattices) * 2) + r" \\", r"\midrule", *rows,
            r"\bottomrule", r"\end{tabular}}", r"\end{table}", ""]
    body = []
    for e in ks:
        for lat in lattices:
            r = e["relation"].get(lat)
            if r is not None:
                body.append(" & ".join([escape(e["name"]), lat, _ranges(r["pairs_ranges"]),
                                        _ranges(r["unstable_ranges"])]) + r" \\")
    if body:
        out += [r"{\small\begin{longtable}{@{}l l L{5.2cm} L{5.2cm}@{}}",
                r"\caption{Where on the grid of $N$ each lattice pairs (the longitudinal branch negative) and where it "
                r"is unstable at all (pairs or shears): the runs of grid values, first to last. A kernel may pair in "
                r"islands.}\label{tab:da-ranges} \\",
                r"\toprule", r"Kernel & lattice & pairs at $N$ & unstable at $N$ \\", r"\midrule", r"\endfirsthead",
                r"\toprule", r"Kernel & lattice & pairs at $N$ & unstable at $N$ \\", r"\midrule", r"\endhead",
                r"\bottomrule", r"\endlastfoot", *body, r"\end{longtable}}", ""]
    runs = [(e, r) for e in ks for r in e["runs"]]
    if runs:
        body = []
        for e, r in runs:
            at = "--" if r["clumped_at"] is None else f"${r['clumped_at']:.1f}$"
            body.append(" & ".join([escape(e["name"]), r["lattice"], f"${r['neighbours']:g}$", f"${r['alpha']:.3f}$",
                                    str(r["particles"]), r"\textcolor{bad}{yes}" if r["clumped"] else
                                    r"\textcolor{ok}{no}", at, f"${num(r['min_separation_over_nearest'], 3)}$",
                                    r"\textcolor{bad}{yes}" if r["pairs_predicted"] else "no",
                                    escape(r["fastest_branch"] or "none")]) + r" \\")
        out += [r"\begin{longtable}{@{}l l r r r l r r l l@{}}",
                r"\caption{The perturbed-lattice runs (\texttt{sph pairing --dim 3}, seed 1): $N$, $\alpha$, the "
                r"box's particles, whether and when it clumped, the smallest separation over the nearest-neighbour "
                r"distance, whether the relation makes a longitudinal box mode grow (the box pairs; no: at most it "
                r"shears), and the branch of the box mode it makes grow fastest (none: every box mode is "
                r"stable).}\label{tab:da-runs} \\",
                r"\toprule", r"Kernel & lattice & $N$ & $\alpha$ & particles & clumped & at $t$ & "
                r"$\min\Delta x/\Delta x_0$ & box pairs & fastest \\", r"\midrule", r"\endfirsthead",
                r"\toprule", r"Kernel & lattice & $N$ & $\alpha$ & particles & clumped & at $t$ & "
                r"$\min\Delta x/\Delta x_0$ & box pairs & fastest \\", r"\midrule", r"\endhead",
                r"\bottomrule", r"\endlastfoot", *body, r"\end{longtable}", ""]
    costed = [e for e in ks if e["id"] in (COSTED[da["level"]]) or e["source"] == "user"]
    cs = da["cost_setup"]
    body = [" & ".join([escape(e["name"])] + [rf"\ksdacost{{{escape(e['id'])}}}{{{n:g}}}" for n in cs["neighbours"]]
                       + [rf"\ksdacost{{{escape(e['id'])}}}{{slope}}"]) + r" \\" for e in costed]
    out += [r"\begin{table}[htbp]", r"\centering",
            rf"\caption{{Cost: the box solver's CPU time per step (ms, one thread, compilation and set-up excluded) "
            rf"on an sc "
            rf"box of {cs['particles']} particles ({cs['steps']} steps) against $N$, and the slope of its logarithm "
            r"against $\log N$; measured by this run (load average \ksload), so these numbers and claim (e) come from "
            r"\texttt{report-timing.tex}, not from \texttt{report.tex}.}\label{tab:da-cost}",
            r"\begin{tabular}{@{}l " + "r " * (len(cs["neighbours"]) + 1) + "@{}}", r"\toprule",
            "Kernel & " + " & ".join(f"$N = {n:g}$" for n in cs["neighbours"]) + r" & slope \\", r"\midrule",
            *body, r"\bottomrule", r"\end{tabular}", r"\end{table}", ""]
    gres = [(e, r) for e in ks for r in (e.get("gresho") or [])]
    if gres:
        body = [" & ".join([escape(e["name"]), f"${r['neighbours']:g}$", str(r["particles"]),
                            f"${num(r['L1_v'], 3)}$" if r["L1_v"] is not None else escape(r["status"])]) + r" \\"
                for e, r in gres]
        out += [r"\begin{longtable}{@{}l r r r@{}}",
                r"\caption{The Gresho-Chan vortex (\texttt{sph gresho}: 2D, lattice start, fixed $h$, no viscosity, "
                r"$t = 1$): $L_1(v_\phi)$ against the neighbour number and the particle number.}\label{tab:da-gresho} "
                r"\\", r"\toprule", r"Kernel & $N$ & particles & $L_1(v_\phi)$ \\", r"\midrule", r"\endfirsthead",
                r"\toprule", r"Kernel & $N$ & particles & $L_1(v_\phi)$ \\", r"\midrule", r"\endhead",
                r"\bottomrule", r"\endlastfoot", *body, r"\end{longtable}", ""]
    return "\n".join(out) + "\n"
