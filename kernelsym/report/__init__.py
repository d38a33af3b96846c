"""``kernelsym report``: the paper reproduced and its claims checked, as data, LaTeX and PDF.

The top of the pipeline. :func:`make_report` runs the stages, each timed:

1. ``analysis``: exact analysis and Fourier sign of every kernel (:func:`data.analysis_section`);
2. ``criteria``: M, N, l1, l2 on the paper's grid (:func:`data.criteria_section`);
3. ``shocktube``: the 400-particle shock tube of Sect. 5 (``sph``, imported here lazily);
4. ``figures``: Figs. 2-6 (:mod:`kernelsym.figures`), drawn while the shock tubes still run, and Fig. 7
   (``sph.plotting``, the runs that reached the end time) written to ``figures/``;
5. ``render``: the data through the LaTeX template (:mod:`kernelsym.report.render`) to ``report.tex``,
   once the paper's claims are decided from it (:mod:`kernelsym.report.claims`);
6. ``pdf``: latexmk or pdflatex where installed (:mod:`kernelsym.report.pdf`).

Where there are two or more CPUs, spawned workers (:func:`_start_shocktubes`) run from the start what needs
only the kernels: Figs. 2-6, the shock tubes and the 3D zones of the stability section and of the summary table
(one zone cache per kernel); this process does the rest and collects. Where a task runs changes no number.

A failure in one kernel's stage is recorded in the data (``failures``) and reported through ``warn``;
the rest of the report is still produced. Every output file is written atomically (temporary name,
then ``os.replace``), so an interrupt never leaves a half-written report.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from kernelsym.report import claims as C
from kernelsym.report import companions as CO
from kernelsym.report import data as D
from kernelsym.report import dehnen_aly as DA
from kernelsym.report import stability as S
from kernelsym.report.designed import data as designed_data

__all__ = ["ReportFiles", "make_report"]


@dataclass
class ReportFiles:
    """What :func:`make_report` wrote: the directory, ``report.tex``, ``report.json`` and the PDF (or None)."""

    out_dir: Path
    tex: Path
    json: Path
    pdf: Path | None
    pdf_message: str | None
    data: dict


def _message(exc: BaseException) -> str:
    from kernelsym.errors import KernelError

    text = str(exc) if isinstance(exc, KernelError) else f"{type(exc).__name__}: {exc}"
    return " ".join(text.split()) or type(exc).__name__


class _Stages:
    """Timing, progress and failure bookkeeping for :func:`make_report`."""

    def __init__(self, progress, warn):
        self.progress, self.warn = progress, warn
        self.timing: dict = {"per_kernel": {}}
        self.failures: list[dict] = []

    def say(self, text: str) -> None:
        if self.progress is not None:
            self.progress(text)

    def each(self, stage: str, entries: list[dict], kernels, fn) -> None:
        """Run ``fn(kernel) -> dict`` for every kernel, merge the result into its entry, time it."""
        start = time.perf_counter()
        for i, (entry, kernel) in enumerate(zip(entries, kernels, strict=True), start=1):
            t0 = time.perf_counter()
            try:
                entry.update(fn(kernel))
            except Exception as exc:  # one kernel's failure is a result of the report, not its end
                self.fail(entry, stage, exc)
            dt = time.perf_counter() - t0
            self.timing["per_kernel"].setdefault(kernel.id, {})[stage] = dt
            self.say(f"{stage} {i}/{len(kernels)}: {kernel.id} ({dt:.1f} s)")
        self.timing[stage] = time.perf_counter() - start

    def merge(self, stage: str, entries: list[dict], kernels, results, futures=None) -> None:
        """Merge ``results`` (one zero-argument call per kernel giving ``(dict or exception, seconds)``) into the
        entries, like :meth:`each`; ``futures`` set: they ran in the worker, ``timing[stage]`` is then the sum of
        their own times and ``timing[stage + '_wait']`` the time this process waited for them."""
        start = time.perf_counter()
        total = 0.0
        for i, (entry, kernel, get) in enumerate(zip(entries, kernels, results, strict=True), start=1):
            out, dt = get()
            if isinstance(out, Exception):
                self.fail(entry, stage, out)
            else:
                entry.update(out)
            total += dt
            self.timing["per_kernel"].setdefault(kernel.id, {})[stage] = dt
            self.say(f"{stage} {i}/{len(kernels)}: {kernel.id} ({dt:.1f} s)")
        if futures is None:
            self.timing[stage] = time.perf_counter() - start
        else:
            self.timing[stage], self.timing[f"{stage}_wait"] = total, time.perf_counter() - start

    def fail(self, entry: dict | None, stage: str, exc: BaseException, kernel_id: str | None = None) -> None:
        kid = entry["id"] if entry is not None else kernel_id
        message = _message(exc)
        if entry is not None:
            entry["status"] = "failed"
            entry["failures"].append({"stage": stage, "message": message})
        self.failures.append({"kernel": kid, "stage": stage, "message": message})
        self.warn(f"warning: {stage} of {kid} failed: {message}")


#: the report's worker processes (at most; never more than the CPUs)
WORKERS = 2


def _start_shocktubes(kernels, particles: int, placement: str = "cell", extra=(), stability=(), figures=None,
                      first=None):
    """Start the report's workers and submit their tasks, so they overlap the analysis; None to run them here.

    Returns ``(pool, shock-tube futures, zone futures, figures future or None)``. ``kernels`` run through the shock tube at the
    scene's time step and at dt/2 and 2 dt (:func:`data.shock_task`); ``extra`` (the other selected kernels, for
    the main conclusion: every kernel through the shock tube) at the scene's time step only; ``stability`` (every
    kernel) through the 3D zones of the stability section and of the summary table (:func:`stability.zone_task`;
    the 1D relation stays here, where its compiled code is the criteria's and the measured points'); ``figures``
    (kernels, folder): Figs. 2-6 (:func:`figures_task`), submitted first. Only with two or more CPUs and enough work
    (two shock-tube runs or three kernels: a worker costs its start-up, ~2 s); :data:`WORKERS` processes take
    the tasks in turn on a cold run, one on a warm run (:func:`_cold`). The runs stay single-threaded, so the numbers do not depend on where they ran.
    """
    runs = len(kernels) + len(extra)
    if (runs < 2 and len(stability) < 3) or (os.cpu_count() or 1) < 2:
        return None
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from sph.studies.pool import submit_all, worker_init  # Ctrl-C is the parent's: it stops the worker

    many = _cold(stability) or (first is not None and len(first[1]) > 1)  # several simulating tasks: minutes each
    pool = ProcessPoolExecutor(min(WORKERS if many else 1, os.cpu_count() or 1),
                               mp_context=multiprocessing.get_context("spawn"), initializer=worker_init)
    early = submit_all(pool, figures_task, [figures])[0] if figures is not None else None
    if first is not None:  # (fn, items, futures list to fill): the longest tasks, started before the shock tubes
        first[2].extend(submit_all(pool, first[0], first[1]))
    shock = submit_all(pool, D.shock_task, _tasks(kernels, extra, particles, placement))
    return pool, shock, submit_all(pool, S.zone_task, stability), early


def _cold(kernels) -> bool:
    """True when the code cache lacks a kernel's 3D module: a cold run, dominated by compiling (numba), where a
    second worker pays; warm, its start-up (~3 s of CPU: imports) costs more than it saves."""
    from kernelsym.numeric.codegen import generated

    try:
        return not all(generated(k, 3) for k in kernels)
    except Exception:  # a kernel the cache cannot even name: treat the run as cold
        return True


def _tasks(kernels, extra, particles: int, placement: str) -> list[tuple]:
    return [(k, particles, placement, True) for k in kernels] + [(k, particles, placement, False) for k in extra]


def _shocktubes(st: _Stages, kernels, particles: int, started, placement: str = "cell",
                extra=()) -> tuple[list[dict], list]:
    """Every shock-tube run (single-threaded, deterministic); an exception becomes a ``failed`` run.

    The runs of ``extra`` (scene time step only) follow those of ``kernels``; each entry's ``full`` says which.
    The solver's own time per step (``run_s / steps``, compile excluded) goes to ``timing.per_kernel[id].step_s``.
    """
    runs, results = [], []
    start = time.perf_counter()
    tasks = _tasks(kernels, extra, particles, placement)
    for i, task in enumerate(tasks, start=1):
        kernel = task[0]
        t0 = time.perf_counter()
        try:
            result = started[1][i - 1].result() if started else D.shock_task(task)
        except Exception as exc:  # the worker died or the task did not pickle
            result = exc
        if isinstance(result, Exception):
            st.fail(None, "shocktube", result, kernel.id)
            runs.append(D.failed_run(kernel, _message(result)))
            results.append(None)
        else:
            result, probes = result
            runs.append(D.run_entry(kernel, result, probes))
            results.append(result)
        runs[-1]["full"] = task[3]
        timing = {} if results[-1] is None else results[-1].summary.get("timing") or {}
        dt = (timing.get("compile_s", 0.0) + timing.get("run_s", 0.0)) if started else time.perf_counter() - t0
        per = st.timing["per_kernel"].setdefault(kernel.id, {})
        per["shocktube"] = dt
        steps = (results[-1].summary.get("steps") if results[-1] is not None else None) or 0
        if timing.get("run_s") is not None and steps > 0 and runs[-1]["status"] == "ok":  # a stopped run: no cost
            per["step_s"] = timing["run_s"] / steps
        status = runs[-1]["status"]
        if status == "unstable":
            f = runs[-1]["failure"]
            status = f"unstable at step {f['step']}: {f['reason']}"
        st.say(f"shocktube {i}/{len(tasks)}: {kernel.id} {status} ({dt:.1f} s)")
    st.timing["shocktube"] = time.perf_counter() - start
    if started:
        st.timing["shocktube_worker"] = "the runs overlapped analysis, criteria and Figs. 2-6 in a worker process; " \
            "'shocktube' is the wait after them, per_kernel the runs' own compile + run times"
    return runs, results


def _dehnen_aly(st: _Stages, jobs: list, level: str, futures=None):
    """The section "Kernels in two and three dimensions" (:mod:`kernelsym.report.dehnen_aly`): its tasks ran in the
    workers when ``futures`` is given, else here. Returns ``(section data, measured)``; a task that failed is a
    kernel entry with its error, never the report's end."""
    t0 = time.perf_counter()
    results = []
    for i, (job, future) in enumerate(zip(jobs, futures or [None] * len(jobs), strict=True), start=1):
        t1 = time.perf_counter()
        try:
            res = future.result() if future is not None else DA.kernel_task(job)
        except Exception as exc:  # the worker died or the task did not pickle
            res = exc
        results.append(res)
        for err in [] if isinstance(res, Exception) else res[0]["errors"]:
            st.fail(None, "dehnen_aly", RuntimeError(f"{err['test']}: {err['message']}"), job[0].id)
        if isinstance(res, Exception):
            st.fail(None, "dehnen_aly", res, job[0].id)
        st.say(f"dehnen_aly {i}/{len(jobs)}: {job[0].id} ({time.perf_counter() - t1:.1f} s)")
    da, measured = DA.section([j[0] for j in jobs if not DA.is_user(j[0])], [j[0] for j in jobs if DA.is_user(j[0])],
                              level, results)
    st.timing["dehnen_aly_wait" if futures else "dehnen_aly_section"] = time.perf_counter() - t0
    return da, {"level": level, **measured}


#: the coarser grids every criteria claim is decided on again (its robustness to the grid step)
CHECK_STEPS = (0.05, 0.1)


def _grid_checks(st: _Stages, kernels, entries) -> list[dict]:
    """The criteria of the paper's kernels on the grids of :data:`CHECK_STEPS` (a few ms each): the data on which
    :func:`kernelsym.report.claims.evaluate` decides each claim again, to show how robust it is to the grid."""
    from kernelsym.numeric.criteria import grid

    t0 = time.perf_counter()
    out = []
    for step in CHECK_STEPS:
        g = grid(step)
        crit = {}
        for k, e in zip(kernels, entries, strict=True):
            if e["source"] == "paper" and e["criteria"] is not None:
                try:
                    crit[k.id] = D.criteria_section(k, g)
                except Exception as exc:  # a check that fails leaves that kernel out of the check, reported
                    st.fail(e, "criteria", exc)
        out.append({"step": step, "grid": D.grid_section(g), "criteria": crit})
    st.timing["grid_checks"] = time.perf_counter() - t0
    return out


def _move_figures(produced: dict, fig_dir: Path, written: list | None = None) -> dict:
    """Move the files a figure function wrote (name -> path or [paths]) into ``fig_dir`` with ``os.replace``.

    Returns name -> path relative to the report directory, the PDF where there is one (vector, for LaTeX);
    every moved file is appended to ``written`` (the manifest's list).
    """
    fig_dir.mkdir(parents=True, exist_ok=True)
    out = {}
    for name, paths in produced.items():
        paths = [Path(p) for p in (paths if isinstance(paths, (list, tuple)) else [paths])]
        for p in paths:
            os.replace(p, fig_dir / p.name)
            if written is not None:
                written.append(fig_dir / p.name)
        best = next((p for p in paths if p.suffix == ".pdf"), paths[0] if paths else None)
        if best is not None:
            out[name] = f"{fig_dir.name}/{best.name}"
    return out


def figures_task(job: tuple):
    """Figs. 2-6 and the M/N maps of the kernels not in the paper (kernelsym.figures), drawn into the folder
    ``job[1]``: name -> paths, or the exception raised (picklable, module level: the report's worker runs it
    while this process does the analysis; the figures need only the kernels)."""
    kernels, folder = job
    try:
        # M/N maps only for the kernels not in the paper (drawing all ten maps costs more than the rest of the
        # report: 'kernelsym figures' draws them)
        from kernelsym import figures as paper_figures

        drawn = paper_figures.paper_figures(kernels, folder, maps=False, worst_u=True)
        for k in kernels:
            if D.source_of(k) != "paper":
                drawn[f"map-{k.id}"] = paper_figures.map_figure(k, folder)
        return drawn
    except Exception as exc:  # a figure that fails is a recorded failure, not the report's end
        return exc


def _criteria_figures(st: _Stages, kernels, out_dir: Path, written: list, early=None) -> tuple[dict, dict]:
    """Figs. 2-6 and the M/N maps of the kernels not in the paper (:func:`figures_task`); name -> path, notes.

    ``early`` = (kernels, folder, future): the same drawn in the worker from the start; used when ``kernels``
    (those whose criteria were computed) are the kernels it drew, else drawn here.
    """
    start = time.perf_counter()
    figures, notes = {}, {}
    if early is not None and list(early[0]) == list(kernels):
        tmp = early[1]
        try:
            drawn = early[2].result()
        except Exception as exc:  # the worker died
            drawn = exc
    else:
        tmp = Path(tempfile.mkdtemp(prefix=".figures-", dir=out_dir))
        drawn = figures_task((kernels, tmp))
    try:
        if isinstance(drawn, Exception):
            st.fail(None, "figures", drawn, "Figs. 2-6")
        else:
            from kernelsym import figures as paper_figures

            figures.update(_move_figures(drawn, out_dir / "figures", written))
            notes.update(getattr(paper_figures, "CONVENTIONS", {}))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        if early is not None:
            shutil.rmtree(early[1], ignore_errors=True)
    st.timing["figures_criteria"] = time.perf_counter() - start
    st.say(f"figures: Figs. 2-6, {len(figures)} written ({st.timing['figures_criteria']:.1f} s)")
    return figures, notes


def _shocktube_figure(st: _Stages, results, particles: int, out_dir: Path, written: list) -> tuple[dict, list]:
    """Fig. 7 (sph.plotting) of the runs that reached the end time; name -> path, and the kernels drawn.

    An unstable run stops at its failure step, so its particles are not a profile at the end time: it
    is left out of the figure (its caption names it) and shown in the status table instead.
    """
    start = time.perf_counter()
    figures, drawn = {}, []
    done = [r for r in results if r is not None and r.status == "ok"]
    if done:
        tmp = Path(tempfile.mkdtemp(prefix=".figures-", dir=out_dir))
        try:
            from sph import plotting  # the report is the only kernelsym module that uses sph

            _, sol, t_end = D.exact_solution(particles)
            for suffix in (".pdf", ".png"):
                plotting.save(plotting.figure7(done, sol, t_end), tmp / f"fig7{suffix}")
            figures.update(_move_figures({"fig7": [tmp / "fig7.pdf", tmp / "fig7.png"]}, out_dir / "figures", written))
            drawn = [r.summary["kernel"] for r in done]
        except Exception as exc:
            st.fail(None, "figures", exc, "Fig. 7")
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    st.timing["figures_shocktube"] = time.perf_counter() - start
    st.say(f"figures: Fig. 7, {len(drawn)} runs drawn ({st.timing['figures_shocktube']:.1f} s)")
    return figures, drawn


def _scatter_figure(st: _Stages, entries: list[dict], runs: list[dict], out_dir: Path, written: list) -> dict:
    """The main conclusion's figure: every run's density L1 against its kernel's l1 and l2 (kernelsym.figures)."""
    by_id = {e["id"]: e for e in entries}
    points = []
    for r in runs:
        e = by_id.get(r["kernel"])
        if e is None or not e.get("criteria") or r["status"] == "failed":
            continue
        points.append({"label": (f"{e['number']} " if e["source"] == "paper" else "") + e["name"]
                       + ("" if r["status"] == "ok" else " (unstable)"), "number": e["number"]
                       if e["source"] == "paper" else None, "l1": e["criteria"]["l1"], "l2": e["criteria"]["l2"],
                       "L1": r["errors"]["density"]["L1"] if r["status"] == "ok" else None})
    points.sort(key=lambda p: (p["number"] is None, p["number"] or 0))
    if len(points) < 3:  # a rank correlation needs at least three points to show anything
        return {}
    tmp = Path(tempfile.mkdtemp(prefix=".figures-", dir=out_dir))
    try:
        from kernelsym import figures as paper_figures

        return _move_figures({"scatter": paper_figures.scatter_figure(points, tmp)}, out_dir / "figures", written)
    except Exception as exc:
        st.fail(None, "figures", exc, "scatter")
        return {}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


#: the measured costs for the PDF, beside report.tex (timings are not deterministic; report.tex is)
TIMING_TEX = "report-timing.tex"


def _timing_tex(timing: dict) -> str:
    """``\\kscost@<id>`` macros: the solver's wall time per shock-tube step (microseconds, compile excluded)."""
    lines = ["% measured by this run (kernelsym report): wall time per shock-tube step, compile excluded"]
    if timing.get("load") is not None:
        lines.append(rf"\renewcommand{{\ksload}}{{{timing['load']:.1f}}}")
    for kid, t in sorted(timing.get("per_kernel", {}).items()):
        if t.get("step_s") is not None:
            lines.append(rf"\expandafter\def\csname kscost@{kid}\endcsname{{{1e6 * t['step_s']:.0f}}}")
    lines += DA.timing_macros(timing)
    return "\n".join(lines) + "\n"


def make_report(kernels, shock_kernels, out_dir, *, pdf: bool = True, figures: bool = True, particles: int = 400,
                placement: str = "cell", command: str | None = None, progress=None, warn=None,
                export_dir=None, dehnen_aly: str | None = None) -> ReportFiles:
    """Build, render and (where LaTeX is installed) compile the report into ``out_dir``.

    Parameters
    ----------
    kernels : sequence of Kernel
        The kernels of the tables and figures (Table 1's ten reproduce the paper).
    shock_kernels : sequence of Kernel
        The kernels run through the shock tube in full (the paper's: Q-spline, Quadric 1, Quadric 2, Quartic), at
        the scene's time step, half and twice it; when there are any, every other kernel of ``kernels`` runs too,
        at the scene's time step only (the main conclusion: all kernels through the shock tube).
    out_dir : path
        Where ``report.tex``, ``report.json``, ``report.pdf`` and ``figures/`` go.
    pdf, figures : bool
        Compile the PDF; draw the figures.
    particles : int
        Shock-tube particle count (the paper's 400).
    placement : {"cell", "edge", "liu"}
        The shock tube's particle layout (:mod:`sph.scenes.shocktube`); the B-spline is also run in the
        cell-centred and the paper's layout, side by side.
    command : str, optional
        The command line that made the report, for its provenance (default ``kernelsym report``).
    progress, warn : callable, optional
        ``progress(line)`` for stage-by-stage progress (None: silent); ``warn(line)`` for failures
        (default: stderr).
    export_dir : path, optional
        Where to write each kernel's Phantom module, C header and Python module
        (:func:`kernelsym.report.companions.write_exports`; listed in the data under ``exports``).
    dehnen_aly : {"quick", "full"}, optional
        The section "Kernels in two and three dimensions" (:mod:`kernelsym.report.dehnen_aly`) at that level;
        None (the library's default) leaves it out. ``kernelsym report`` gives "quick" unless told otherwise.
    """
    from kernelsym.numeric.criteria import grid
    from kernelsym.outfiles import dumps, write_atomic
    from kernelsym.report import pdf as P
    from kernelsym.report import render as R

    warn = warn or (lambda line: print(line, file=sys.stderr))
    st, t_all = _Stages(progress, warn), time.perf_counter()
    from kernelsym.report import manifest

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    previous, written = manifest.read(out_dir), []
    kernels = list(kernels) + [k for k in shock_kernels if k not in kernels]
    entries = [D.kernel_entry(k) for k in kernels]
    extra = [k for k in kernels if k not in shock_kernels] if shock_kernels else []  # every kernel through the tube
    if dehnen_aly is not None and dehnen_aly not in DA.LEVELS:
        from kernelsym.errors import KernelError

        raise KernelError(f"dehnen_aly must be one of {', '.join(DA.LEVELS)} or None, got {dehnen_aly!r}")
    da_jobs = DA.jobs(*DA.selected(kernels), dehnen_aly) if dehnen_aly else []
    early = (kernels, Path(tempfile.mkdtemp(prefix=".figures-", dir=out_dir))) if figures else None
    # the section's simulating tasks (minutes on a loaded machine) start right after Figs. 2-6, its relation-only
    # ones queue behind the zones; all are collected last
    heavy = [j for j in da_jobs if j[2]]
    first = (DA.kernel_task, heavy, []) if heavy else None
    started = _start_shocktubes(shock_kernels, particles, placement, extra, kernels, early, first)
    da_futures = None
    if started and da_jobs:
        from sph.studies.pool import submit_all

        rest = iter(submit_all(started[0], DA.kernel_task, [j for j in da_jobs if not j[2]]))
        done = iter(first[2] if first else [])
        da_futures = [next(done) if j[2] else next(rest) for j in da_jobs]
    if early is not None:
        early = (*early, started[3]) if started else shutil.rmtree(early[1], ignore_errors=True)
    fig_paths, notes, fig7_runs = {}, {}, []
    try:
        st.each("analysis", entries, kernels, D.analysis_section)
        g = grid()
        st.each("criteria", entries, kernels, lambda k: {"criteria": D.criteria_section(k, g)})
        if figures:
            fig_paths, notes = _criteria_figures(
                st, [k for k, e in zip(kernels, entries, strict=True) if e["criteria"]], out_dir, written, early)
            early = None
        # the 3D zones (the section's and the summary table's fcc scan, one zone cache) ran in the workers when
        # there are any; the 1D relation and the measured points run here
        stability_figure = S.stage(st, entries, kernels, shock_kernels, out_dir, figures,
                                   started[2] if started else None, {})
        if stability_figure:  # the chart and its PNG twin belong to this run's manifest
            written += sorted((out_dir / "figures").glob(Path(stability_figure).stem + ".*"))
        runs, results = _shocktubes(st, shock_kernels, particles, started, placement, extra) \
            if shock_kernels else ([], [])
        da_section = _dehnen_aly(st, da_jobs, dehnen_aly, da_futures) if da_jobs else None
    except BaseException:  # Ctrl-C, SIGTERM: stop the worker now instead of waiting for its runs
        if started:
            from sph.studies.pool import stop

            stop(started[0])
            started = None
        raise
    finally:
        if started:
            started[0].shutdown(wait=True, cancel_futures=True)
        if early is not None:  # not used (an interrupt before the figures): its folder goes
            shutil.rmtree(early[1], ignore_errors=True)
    placements = None
    if shock_kernels:
        try:
            placements = D.placement_section(particles)
        except Exception as exc:  # the comparison is a side table: its failure is reported, not fatal
            st.fail(None, "shocktube", exc, "placements")
    shocktube = D.shocktube_section(runs, particles, placement, placements) if shock_kernels else None
    if figures and shock_kernels:
        fig7, fig7_runs = _shocktube_figure(st, [r for r, e in zip(results, runs, strict=True) if e["full"]],
                                            particles, out_dir, written)
        fig_paths.update(fig7)
        fig_paths.update(_scatter_figure(st, entries, runs, out_dir, written))
    st.timing["figures"] = st.timing.get("figures_criteria", 0.0) + st.timing.get("figures_shocktube", 0.0)
    grid_data = D.grid_section(g)
    data = D.assemble(entries, grid_data, shocktube,
                      {"requested": figures, "files": fig_paths, "fig7_runs": fig7_runs}, st.failures,
                      D.conventions(entries, grid_data, shocktube, notes), D.provenance(command),
                      D.identities_section(kernels))
    data["stability_figure"] = stability_figure
    data["grid_checks"] = _grid_checks(st, kernels, entries)
    data["designed"] = designed_data(kernels)  # how each kernel made by kernelsym design was made
    if export_dir is not None:
        t0 = time.perf_counter()
        data["exports"] = {"dir": str(export_dir), "files": CO.write_exports(kernels, export_dir)}
        exported = [Path(export_dir) / f["file"] for f in data["exports"]["files"] if f["file"]]
        root = out_dir.resolve()
        written += [f for f in exported if root in f.resolve().parents]  # in the manifest when inside --out
        st.timing["export"] = time.perf_counter() - t0
        st.say(f"export: {len([f for f in data['exports']['files'] if f['file']])} files in {export_dir} "
               f"({st.timing['export']:.1f} s)")
    data["claims"] = C.evaluate(data)
    if da_section is not None:
        da, measured = da_section
        da["claims"] = DA.claims(da, entries, measured["cost"])
        data["dehnen_aly"] = da
        # the cost claim is a measurement: report.tex shows it through report-timing.tex (its macros)
        st.timing["dehnen_aly"] = {**measured, "cost_claim": next(c for c in da["claims"]
                                                                 if c["id"] == "da-cost-sublinear")}
    t0 = time.perf_counter()
    tex_path = out_dir / "report.tex"
    write_atomic(tex_path, R.render(data))
    if hasattr(os, "getloadavg"):
        st.timing["load"] = os.getloadavg()[0]  # the 1-minute load average, beside the measured costs
    write_atomic(out_dir / TIMING_TEX, _timing_tex(st.timing))
    written += [tex_path, out_dir / TIMING_TEX]
    st.timing["render"] = time.perf_counter() - t0
    st.say(f"render: {tex_path} ({st.timing['render']:.1f} s)")
    pdf_path, pdf_message = None, None
    if pdf:
        t0 = time.perf_counter()
        outcome = P.compile_pdf(tex_path, out_dir)
        st.timing["pdf"] = time.perf_counter() - t0
        pdf_path, pdf_message = outcome.pdf, outcome.message
        written += [p for p in (outcome.pdf, out_dir / "report.log") if p is not None and p.exists()]
        data["output"] = {"pdf": None if outcome.pdf is None else outcome.pdf.name, "pages": outcome.pages,
                          "engine": outcome.engine, "errors": outcome.errors}
        if outcome.pdf is not None:
            st.say(f"pdf: {outcome.pdf} ({outcome.pages} pages, {st.timing['pdf']:.1f} s)")
        else:
            warn(outcome.message)
    st.timing["total"] = time.perf_counter() - t_all
    data["timing"] = st.timing
    json_path = out_dir / "report.json"
    written.append(json_path)
    files = manifest.relative(out_dir, written)
    removed = manifest.stale(out_dir, previous, files)
    data["manifest"] = {"file": manifest.NAME, "files": files,
                        "removed": [p.relative_to(out_dir.resolve()).as_posix() for p in removed]}
    write_atomic(json_path, dumps(data))
    for path in removed:
        path.unlink()
    for folder in sorted({p.parent for p in removed} - {out_dir.resolve()}, reverse=True):
        if not any(folder.iterdir()):  # a figures/ folder the report emptied goes too
            folder.rmdir()
    write_atomic(out_dir / manifest.NAME, manifest.text(files))
    return ReportFiles(out_dir, tex_path, json_path, pdf_path, pdf_message, data)
