"""The report's "stability of the lattice" section: data, a chart and a LaTeX fragment (docs/stability.md).

Data, per kernel (merged into its entry by :func:`kernelsym.report.make_report`):

* ``stability``: the 1D dispersion relation of the solver's scheme (:mod:`kernelsym.numeric.dispersion`)
  over alpha = 0.8, 0.85, ..., 3 (min ratio, where, the unstable ranges) and the whole curve
  omega^2/(c^2 k^2) against k d at alpha = 1.3;
* ``stability_measured``, when the report runs shock tubes (its dynamic part), for the shock-tube kernels
  and for every kernel the relation calls unstable at alpha = 1.3 (their pairing is the point): ``sph wave``
  and ``sph pairing`` at alpha = 1.3 with the solver's reference backend (no compilation; it agrees with
  the numba loops to round-off), as points ratio = (omega/(c k))^2 resp. -(sigma/(c k))^2 on that curve.

Rendering: :func:`figure` draws min ratio against alpha and the curves at alpha = 1.3 with the measured
points; :func:`latex` the section's text, the table of unstable ranges beside the Fourier sign and the
paper's criteria, and the table of measured points.
"""

from __future__ import annotations

import math
from pathlib import Path

ALPHAS = tuple(round(0.8 + 0.05 * i, 12) for i in range(45))
ALPHA_MEASURED = 1.3
WAVE_PERIODS = 2


def dispersion_entry(kernel) -> dict:
    """``{"stability": ...}``: min ratio over ALPHAS and the curve at ALPHA_MEASURED (1D, gamma = 1.4)."""
    from kernelsym.numeric.codegen import numeric
    from kernelsym.numeric.dispersion import dispersion, unstable_intervals

    nk = numeric(kernel, 1)
    scan = [dispersion(nk, a) for a in ALPHAS]
    at = dispersion(nk, ALPHA_MEASURED)
    return {"stability": {
        "dim": 1, "gamma": at.gamma, "alphas": list(ALPHAS),
        "min_ratio": [r.min_ratio for r in scan], "k_d_at_min": [r.k_d_at_min for r in scan],
        "unstable_alpha": unstable_intervals(ALPHAS, [1.0 if r.stable else -1.0 for r in scan]),
        "at": {"alpha": ALPHA_MEASURED, "k_d": [float(x) for x in at.k_d], "ratio": [float(x) for x in at.ratio],
               "min_ratio": at.min_ratio, "k_d_at_min": at.k_d_at_min, "long_wave": at.long_wave,
               "stable": at.stable},
    }}


def measured_entry(kernel) -> dict:
    """``{"stability_measured": ...}``: ``sph wave`` and ``sph pairing`` at ALPHA_MEASURED (reference backend)."""
    from sph.studies.pairing import run_pairing  # kernelsym.report is the only kernelsym module that uses sph
    from sph.studies.wave import run_wave

    w = run_wave(kernel, alpha=ALPHA_MEASURED, periods=WAVE_PERIODS, backend="reference")
    p = run_pairing(kernel, alpha=ALPHA_MEASURED, backend="reference")
    g = p["growth_rate"]
    wave_ratio = None if w["omega_over_ck"]["measured"] is None else w["omega_over_ck"]["measured"] ** 2
    k = None if g["mode"] is None else 2 * math.pi * g["mode"] / 1.0
    pair_ratio = None if g["measured"] is None else -(g["measured"] / (p["c"] * k)) ** 2
    return {"stability_measured": {
        "alpha": ALPHA_MEASURED,
        "wave": {"k_d": w["k_d"], "status": w["status"], "omega_over_ck": w["omega_over_ck"],
                 "ratio_measured": wave_ratio, "ratio_predicted": w["ratio_predicted"]},
        "pairing": {"paired": p["paired"], "min_separation_over_d": p["min_separation_over_d"],
                    "growth_rate": {"measured": g["measured"], "predicted": g["predicted"]}, "mode": g["mode"],
                    "k_d": g["k_d"], "ratio_measured": pair_ratio},
    }}


def stage(st, entries: list[dict], kernels, shock_kernels, out_dir, figures: bool) -> str | None:
    """The report's stability stage: the relation for every kernel, the measured points for the shock-tube
    kernels, the chart into ``out_dir/figures``; returns the chart's path relative to ``out_dir`` (or None).

    ``st`` is the report's stage bookkeeping (timing, progress, a kernel's failure recorded, not raised).
    """
    import shutil
    import tempfile

    st.each("stability", entries, kernels, dispersion_entry)
    shock = list(shock_kernels)
    chosen = [(e, k) for e, k in zip(entries, kernels, strict=True)
              if shock and e.get("stability") and (k in shock or not e["stability"]["at"]["stable"])]
    if chosen:
        st.each("stability_measured", [e for e, _ in chosen], [k for _, k in chosen], measured_entry)
    if not figures or not any(e.get("stability") for e in entries):
        return None
    out_dir = Path(out_dir)
    tmp = Path(tempfile.mkdtemp(prefix=".figures-", dir=out_dir))
    try:
        paths = figure(entries, tmp)
        (out_dir / "figures").mkdir(parents=True, exist_ok=True)
        for path in paths:
            path.replace(out_dir / "figures" / path.name)
    except Exception as exc:  # a figure that fails is a recorded failure, not the report's end
        st.fail(None, "figures", exc, "stability chart")
        return None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return "figures/stability.pdf"


# -- the chart ----------------------------------------------------------------------------------------------

def figure(entries: list[dict], out_dir) -> list[Path]:
    """``stability.pdf``/``.png``: (a) min ratio against alpha, (b) ratio against k d at alpha = 1.3 with the
    measured points, in the document's font. Returns the paths (written atomically, no timestamps)."""
    from kernelsym.plotstyle import style

    with style():  # around drawing and saving: matplotlib resolves fonts when it draws
        return _draw(entries, out_dir)


def _draw(entries: list[dict], out_dir) -> list[Path]:
    import io

    from matplotlib.figure import Figure

    from kernelsym.outfiles import write_atomic

    done = [e for e in entries if e.get("stability")]
    fig = Figure(figsize=(10, 5.0), layout="constrained")
    left, right = fig.subplots(1, 2)
    colours = _colours(len(done))
    for e, colour in zip(done, colours, strict=True):
        s = e["stability"]
        label = f"{e['number']}: {e['name']}" if e["source"] == "paper" else e["name"]
        left.plot(s["alphas"], s["min_ratio"], color=colour, lw=1.4, label=label)
        right.plot([x / math.pi for x in s["at"]["k_d"]], s["at"]["ratio"], color=colour, lw=1.4)
        meas = e.get("stability_measured")
        if meas:
            left.axvline(meas["alpha"], color="0.8", lw=0.6, zorder=0)
            for point, marker in ((meas["wave"], "o"), (meas["pairing"], "x")):
                if point["ratio_measured"] is not None:
                    right.plot([point["k_d"] / math.pi], [point["ratio_measured"]], marker, color=colour, ms=7,
                               mfc="none" if marker == "o" else colour, mew=1.6)
    for ax in (left, right):
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_yscale("symlog", linthresh=1e-2)
        ax.grid(True, lw=0.3)
    left.set_xlabel(r"$\alpha = h/d$")
    left.set_ylabel(r"$\min_k\ \omega^2/(c^2k^2)$")
    left.set_title("(a)", fontsize=10, loc="left")
    right.set_xlabel(r"$k d/\pi$")
    right.set_ylabel(r"$\omega^2/(c^2k^2)$")
    right.set_title("(b)", fontsize=10, loc="left")
    fig.legend(*left.get_legend_handles_labels(), fontsize=8, ncol=5, loc="outside lower center")
    paths = []
    for fmt, meta in (("pdf", {"CreationDate": None}), ("png", {"Software": None})):
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, dpi=150, metadata=meta)
        path = Path(out_dir) / f"stability.{fmt}"
        write_atomic(path, buf.getvalue())
        paths.append(path)
    return paths


def _colours(n: int) -> list:
    import matplotlib

    tab = list(matplotlib.colormaps["tab10"].colors) + list(matplotlib.colormaps["Dark2"].colors)
    return [tab[i % len(tab)] for i in range(n)]


# -- LaTeX --------------------------------------------------------------------------------------------------

def _ranges(runs: list) -> str:
    if not runs:
        return "none"
    return ", ".join(f"${a:g}$" if a == b else f"${a:g}$--${b:g}$" for a, b in runs)


def _yes(flag) -> str:
    if flag is None:
        return "--"
    return r"\textcolor{ok}{yes}" if flag else r"\textcolor{bad}{no}"


def latex(data: dict) -> str:
    """The section's body: text, the chart, the table of unstable ranges and the measured points."""
    from kernelsym.report.latex import escape, num

    entries = data["kernels"]
    ranks = {r["kernel"]: r["rank"] for r in (data.get("rankings") or {}).get("l1", [])}
    out = [r"Linearising the solver's own scheme (fixed $h$, summation density with the self term, Eq.~13; the "
           r"symmetric momentum equation, Eq.~14; no viscosity; adiabatic perturbations, $c^2 = \gamma p/\rho$ with "
           r"$\rho$ the lattice density) on a 1D lattice of spacing $d$, $h = \alpha d$, gives "
           r"$\omega^2(k)$; where $\omega^2 < 0$ the particles pair (Morris 1996; Dehnen \& Aly 2012). The ratio "
           r"$\omega^2/(c^2k^2)$ is 1 for sound in the continuum. Computed by \texttt{kernelsym dispersion}; "
           r"the derivation is in \texttt{docs/stability.md}. This is the stability of the particle arrangement, "
           r"not a time-step limit.", ""]
    path = data.get("stability_figure")
    if path:
        out += [r"\begin{figure}[htbp]", r"\centering",
                rf"\includegraphics[width=\linewidth,height=0.34\textheight,keepaspectratio]{{{path}}}",
                r"\caption{The dispersion relation of the scheme on the 1D lattice ($\gamma = 1.4$): (a) its lowest "
                r"value over $k d \in (0, \pi]$ against $\alpha$; (b) the whole relation at $\alpha = 1.3$ with "
                r"the points measured by \texttt{sph wave} (circles: $k d = \pi/4$, $(\omega/ck)^2$) and "
                r"\texttt{sph pairing} (crosses: $-(\sigma/ck)^2$ of the fastest growing mode of a 64-particle "
                r"periodic box). Below zero the lattice pairs; the vertical axis is linear in $[-10^{-2}, 10^{-2}]$ "
                r"and logarithmic outside.}"
                r"\label{fig:stability}", r"\end{figure}", ""]
    rows = []
    for e in entries:
        s = e.get("stability")
        fourier = (e.get("fourier") or {}).get("1") or {}
        a = e.get("analysis") or {}
        if not s:
            msg = "; ".join(f["message"] for f in e["failures"] if f["stage"] == "stability") or "not computed"
            rows.append([escape(e["name"]), rf"\multicolumn{{5}}{{l}}{{\textcolor{{bad}}{{failed:}} {escape(msg)}}}"])
            continue
        at = s["at"]
        rows.append([escape(e["name"]), _ranges(s["unstable_alpha"]),
                     f"${num(at['min_ratio'], 3)}$ at ${at['k_d_at_min'] / math.pi:.3f}\\pi$",
                     _yes(fourier.get("nonnegative")), _yes(a.get("criterion2")),
                     str(ranks.get(e["id"], "--"))])
    out += [r"\begin{table}[htbp]", r"\centering",
            r"\caption{Where the lattice pairs, beside the Fourier sign and the paper's criteria: the grid values "
            r"of $\alpha \in [0.8, 3]$ (step 0.05) with $\min_k \omega^2 < 0$; the lowest ratio at $\alpha = 1.3$; "
            r"$\hat W_1 \ge 0$; criterion~2; the rank by $l_1$ (criteria 1 and 3).}\label{tab:stability}",
            r"\begin{tabular}{@{}l L{4.6cm} l c c c@{}}",
            r"\toprule", r"Kernel & unstable $\alpha$ & min ratio at $\alpha = 1.3$ & $\hat W_1 \ge 0$ & "
            r"Crit.~2 & $l_1$ rank \\", r"\midrule"]
    out += [" & ".join(r) + r" \\" for r in rows]
    out += [r"\bottomrule", r"\end{tabular}", r"\end{table}", ""]
    measured = [e for e in entries if e.get("stability_measured")]
    if measured:
        out += [r"\begin{table}[htbp]", r"\centering",
                r"\caption{\texttt{sph wave} (mode $k d = \pi/4$) and \texttt{sph pairing} (random displacements "
                r"of $10^{-3} d$, to $t = 0.5$) at $\alpha = 1.3$, 64 particles, against the relation.}"
                r"\label{tab:stability-measured}",
                r"\begin{tabular}{@{}l r r c r r r@{}}",
                r"\toprule", r"Kernel & $\omega/ck$ predicted & measured & pairs & $\min \Delta x/d$ & "
                r"growth predicted & measured \\", r"\midrule"]
        for e in measured:
            w, p = e["stability_measured"]["wave"], e["stability_measured"]["pairing"]
            wave = w["omega_over_ck"]
            pred = f"${num(wave['predicted'], 5)}$" if wave["predicted"] is not None else \
                f"(ratio ${num(w['ratio_predicted'], 3)}$)"
            meas = f"${num(wave['measured'], 5)}$" if wave["measured"] is not None else escape(w["status"])
            g = p["growth_rate"]
            paired = r"\textcolor{bad}{yes}" if p["paired"] else r"\textcolor{ok}{no}"
            out.append(" & ".join([escape(e["name"]), pred, meas, paired,
                                   f"${num(p['min_separation_over_d'], 3)}$", f"${num(g['predicted'], 5)}$",
                                   f"${num(g['measured'], 5)}$"]) + r" \\")
        out += [r"\bottomrule", r"\end{tabular}", r"\end{table}", ""]
    return "\n".join(out) + "\n"
