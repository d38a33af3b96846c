"""Charts of the sweep, the stability scan and the criteria-vs-dynamics ranking (PNG files).

The only module of :mod:`sph.studies.sweep`, :mod:`sph.studies.stability` and :mod:`sph.studies.predict` that touches
matplotlib or files: each function draws one chart from the plain data those modules return
and writes it to ``path``. The object API (``matplotlib.figure.Figure``, Agg canvas) is used,
never pyplot, so no global state and no display are involved.
"""

from __future__ import annotations

import math
from pathlib import Path

DPI = 110
_METADATA = {"Software": None}  # no version string: the same data gives the same file


def _figure(width=6.4, height=4.4, cols=1, ratios=None):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    axes = fig.subplots(1, cols, squeeze=False, width_ratios=ratios)[0]
    return fig, axes


def _save(fig, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png", metadata=_METADATA)
    return path


def _label(kernel, dt) -> str:
    return kernel if dt is None else f"{kernel}, dt={dt:g}"


def accuracy_cost(data: dict, path) -> Path:
    """Density L1 against wall time (log-log), one line per kernel series, the Pareto front marked."""
    fig, (ax,) = _figure()
    for s in data["convergence"]:
        walls = s["wall_s"]
        (line,) = ax.plot(walls, s["L1_density"], "o-", ms=4, label=_label(s["kernel"], s["dt"]))
        for w, e, n in zip(walls, s["L1_density"], s["particles"], strict=True):
            ax.annotate(str(n), (w, e), textcoords="offset points", xytext=(3, 3), fontsize=6, color=line.get_color())
    front = data["pareto"]
    if front:
        ax.step([p["wall_s"] for p in front], [p["L1_density"] for p in front], where="post", color="k", lw=0.8,
                ls="--", zorder=0)
        ax.plot([p["wall_s"] for p in front], [p["L1_density"] for p in front], "s", mfc="none", mec="k", ms=9,
                label="Pareto front")
    ax.set(xscale="log", yscale="log", xlabel="wall time of the run, s (time steps only, compile excluded)",
           ylabel="density L1 error", title="Accuracy against cost (labels: N)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def convergence(data: dict, path) -> Path:
    """Density L1 against N (log-log) with the least-squares line; the order p = -slope in the legend."""
    import numpy as np

    fig, (ax,) = _figure()
    for s in data["convergence"]:
        p = "n/a" if s["order"] is None else f"{s['order']:.2f}"
        (line,) = ax.plot(s["particles"], s["L1_density"], "o", label=f"{_label(s['kernel'], s['dt'])}: p = {p}")
        if s["order"] is not None:
            n = np.array([min(s["particles"]), max(s["particles"])], dtype=float)
            ax.plot(n, np.exp(s["intercept"]) * n ** -s["order"], "-", lw=1, color=line.get_color())
    ax.set(xscale="log", yscale="log", xlabel="particles N", ylabel="density L1 error",
           title="Convergence: L1 ~ N^-p (least squares in log-log)")
    ns = sorted({n for s in data["convergence"] for n in s["particles"]})
    if ns:
        ax.set_xticks(ns, [str(n) for n in ns])
        ax.minorticks_off()
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def stability(data: dict, path) -> Path:
    """The stable Courant range of each kernel (bar to max_stable), grid and scene-dt runs marked, kernel facts."""
    rows = data["kernels"]
    fig, (ax,) = _figure(height=0.45 * len(rows) + 1.4)
    top = max(data["grid"])
    for y, r in enumerate(rows):
        if r["max_stable_courant"] is not None:
            ax.barh(y, r["max_stable_courant"], color="tab:green", alpha=0.6, height=0.6)
        edge = "none stable on the grid" if r["max_stable_courant"] is None else f"{r['max_stable_courant']:.3g}"
        if r.get("stable_above_edge"):  # the stable set is not one interval
            edge += "; yet stable above the edge at " + ", ".join(f"{c:.3g}" for c in r["stable_above_edge"])
        ax.annotate(edge, (r["max_stable_courant"] or 0.0, y), textcoords="offset points", xytext=(4, 5),
                    fontsize=7, fontweight="bold")
        start = r["first_unstable_courant"]
        if start is not None:
            ax.barh(y, top - start, left=start, color="tab:red", alpha=0.25, height=0.6)
        for run in r["scan"]:
            ok = run["status"] == "ok"
            ax.plot(run["courant"], y, "o" if ok else "x", color="k" if ok else "tab:red", ms=3)
        if r.get("scene_run"):  # the scene's own dt: a diamond, filled when stable
            ok = r["scene_run"]["status"] == "ok"
            ax.plot(r["scene_run"]["courant"], y, "D", ms=5, mec="k" if ok else "tab:red", mfc="k" if ok else "none")
    labels = []
    for r in rows:
        notes = [] if r["fourier"]["nonnegative"] else ["FT<0"]
        notes += [] if r["criterion2"]["satisfied"] else ["w'(0)!=0"]
        labels.append(r["kernel"] + (f" [{', '.join(notes)}]" if notes else ""))
    ax.set_yticks(range(len(rows)), labels, fontsize=8)
    ax.invert_yaxis()
    ax.set(xlim=(0, top * 1.02), xlabel="Courant number C = c_max dt / h",
           title=f"Largest stable Courant number, shock tube to t = {data['t_end']:g}")
    paper = data.get("scene_courant", 0.003 * data["c_max"] / 0.015)  # the paper's dt = 0.003, h = 0.015
    ax.axvline(paper, color="k", lw=0.6, ls=":")
    ax.annotate("paper's dt (diamond: its run)", (paper, len(rows) - 0.5), fontsize=7, xytext=(2, 0),
                textcoords="offset points")
    ax.grid(True, axis="x", alpha=0.3)
    return _save(fig, path)


def _tags(rows) -> dict:
    """Short point labels: the paper's number for Table 1 kernels, letters a, b, ... for the others."""
    letters = iter("abcdefghijklmnopqrstuvwxyz")
    return {r["kernel"]: str(r["number"]) if r.get("number") else next(letters, "?") for r in rows}


def _labelled_points(rows, key, ceiling, tags):
    """(x, y, label, unstable) per distinct point; kernels at the same point share one label."""
    points: dict[tuple, list] = {}
    for r in rows:
        bad = r["status"] != "ok" or not r["L1_density"]
        y = ceiling if bad else r["L1_density"]
        points.setdefault((round(r[key], 12), round(y, 12), bad), []).append(tags[r["kernel"]])
    return [(x, y, "=".join(ids), bad) for (x, y, bad), ids in sorted(points.items())]


def predict(data: dict, path) -> Path:
    """Two panels: l1 and l2 against the density L1 (log axes), unstable kernels drawn on the top line."""
    rows = data["kernels"]
    finite = [r["L1_density"] for r in rows if r["status"] == "ok" and r["L1_density"]]
    ceiling = 1.4 * max(finite) if finite else 1.0
    tags = _tags(rows)
    fig, axes = _figure(width=11, height=5.0, cols=3, ratios=(1, 1, 0.32))
    for ax, key in zip(axes[:2], ("l1", "l2"), strict=True):
        for x, y, label, bad in _labelled_points(rows, key, ceiling, tags):
            ax.plot(x, y, "^" if bad else "o", color="tab:red" if bad else "tab:blue", ms=5)
            ax.annotate(label, (x, y), textcoords="offset points", xytext=(3, 3), fontsize=7)
        ax.axhline(ceiling, color="tab:red", lw=0.6, ls=":")
        rho = data["spearman"][key]
        rho_text = "n/a" if rho is None or not math.isfinite(rho) else f"{rho:+.2f}"
        ax.set(xscale="log", yscale="log", xlabel=f"{key} (Eq. {11 if key == 'l1' else 12})",
               title=f"{key}: Spearman rho = {rho_text}")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("density L1 error, paper scene (red, top line: unstable)")
    key_ax = axes[2]
    key_ax.axis("off")
    key_ax.text(0.0, 1.0, "\n".join(f"{tags[r['kernel']]:>2}  {r['kernel']}" for r in rows), va="top",
                family="monospace", fontsize=8, transform=key_ax.transAxes)
    return _save(fig, path)
