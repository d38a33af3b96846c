"""Fig. 7 of the paper: density, pressure, velocity and internal energy at t = 0.15.

Each kernel's particles are drawn over the exact Riemann solution (:mod:`sph.exact.riemann`).
Only this module (and the CLI) touches matplotlib; figures are saved without timestamps so
the same run gives the same file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sph.exact.riemann import sample_profile

PANELS = (("density", "rho", "density"), ("pressure", "p", "pressure"), ("velocity", "v", "velocity"),
          ("energy", "e", "internal energy"))
MARKERS = ("o", "s", "^", "D", "v", "x", "+", "*")


def figure7(results, sol, t_end: float, window=(-0.4, 0.4)):
    """A 2 x 2 figure of the four profiles of ``results`` (ShockTubeResult) with the exact solution.

    Only runs that reached ``t_end`` are drawn (an unstable run stopped earlier, so its state belongs to
    another time); the others are named under the figure with the step and time they failed. The x range
    is ``window``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5), sharex=True)
    lo, hi = window
    xs = np.linspace(lo, hi, 2001)
    exact = sample_profile(sol, xs, t_end)
    for ax, (key, attr, label) in zip(axes.flat, PANELS, strict=True):
        ax.plot(xs, exact[key], color="black", lw=1.2, label="exact", zorder=3)
        for k, result in enumerate(results):
            if result.status != "ok":
                continue
            x, y = result.x, getattr(result, attr)
            keep = np.isfinite(x) & np.isfinite(y) & (x >= lo) & (x <= hi)
            ax.plot(x[keep], y[keep], MARKERS[k % len(MARKERS)], ms=3, mfc="none", lw=0,
                    label=result.summary["name"])
        ax.set_ylabel(label)
        ax.set_xlim(lo, hi)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("x")
    axes[0, 0].legend(fontsize=8, loc="lower left")
    fig.suptitle(f"Shock tube at t = {t_end:g} (cf. Fig. 7 of the paper)")
    missing = [f"{r.summary['name']} (unstable at step {r.summary['failure']['step']}, "
               f"t = {r.summary['failure']['time']:.3g})" for r in results if r.status != "ok"]
    fig.tight_layout(rect=(0, 0.03 if missing else 0, 1, 1))
    if missing:
        fig.text(0.01, 0.005, "not drawn (did not reach t_end): " + "; ".join(missing), fontsize=8)
    return fig


def save(fig, path) -> None:
    """Save ``fig`` (format from the suffix) without creation dates, then close it."""
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    suffix = path.suffix.lower()
    metadata = {"CreationDate": None} if suffix == ".pdf" else {"Software": None} if suffix == ".png" else None
    fig.savefig(path, dpi=150, metadata=metadata)
    plt.close(fig)
