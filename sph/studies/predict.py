"""Do the criteria predict the dynamics? Rank correlation of l1, l2 with the shock-tube error.

For each kernel: the paper's deviations l1 and l2 (Eqs. 11-12, :func:`kernelsym.numeric.criteria.criteria`
on its default grid, step 0.01) and the density L1 error of the paper's scene (400 particles,
t = 0.15, :func:`sph.run.run_shocktube`). Spearman's rank correlation

.. math::

    \\rho(a, b) = \\frac{\\sum_i (r_i - \\bar r)(s_i - \\bar s)}
                      {\\sqrt{\\sum_i (r_i - \\bar r)^2 \\sum_i (s_i - \\bar s)^2}},

the Pearson correlation of the ranks r = rank(a), s = rank(b), ties given the average of the
ranks they span (Spearman 1904; e.g. Press et al., Numerical Recipes, Sect. 14.6). A run that
went unstable has no error: it is ranked as the worst (L1 = +inf; such kernels tie). The paper
(Sect. 5) calls criterion 1 the more critical: that is the claim |rho(l1, L1)| > |rho(l2, L1)|,
reported as a result.
"""

from __future__ import annotations

import math

import numpy as np

from kernelsym.errors import KernelError


def ranks(values) -> np.ndarray:
    """Ranks 1..n of ``values``, ties given the mean of the ranks they span (inf allowed, NaN not)."""
    v = np.asarray(values, dtype=float)
    if np.isnan(v).any():
        raise KernelError("cannot rank NaN values")
    order = np.argsort(v, kind="stable")
    sv = v[order]
    starts = np.concatenate([[0], np.flatnonzero(sv[1:] != sv[:-1]) + 1])
    ends = np.concatenate([starts[1:], [v.size]])
    r = np.empty(v.size)
    for s, e in zip(starts, ends, strict=True):
        r[order[s:e]] = 0.5 * (s + 1 + e)  # mean of the ranks s+1 .. e
    return r


def spearman(a, b) -> float | None:
    """Spearman's rho of two equal-length sequences; None when a ranking is constant (undefined)."""
    ra, rb = ranks(a), ranks(b)
    if ra.size != rb.size or ra.size < 2:
        raise KernelError(f"spearman needs two sequences of equal length >= 2, got {ra.size} and {rb.size}")
    da, db = ra - ra.mean(), rb - rb.mean()
    denom = math.sqrt(float(np.sum(da**2) * np.sum(db**2)))
    return None if denom == 0 else float(np.sum(da * db) / denom)


def kernel_row(kernel) -> dict:
    """l1, l2 and the paper-scene density L1 (None when unstable) of one kernel."""
    from kernelsym import catalogue
    from kernelsym.numeric.criteria import criteria
    from sph.run import run_shocktube

    kernel = catalogue.get(kernel) if isinstance(kernel, str) else kernel
    c = criteria(kernel)
    s = run_shocktube(kernel).to_json()
    return {"kernel": kernel.id, "name": kernel.name, "number": kernel.number, "l1": c.l1, "l2": c.l2,
            "status": s["status"], "L1_density": s["errors"]["density"]["L1"], "failure": s["failure"]}


def correlate(rows: list[dict]) -> dict:
    """Ranks and Spearman's rho of l1 and l2 against the density L1 (unstable = worst)."""
    errors = [math.inf if r["status"] != "ok" or r["L1_density"] is None else r["L1_density"] for r in rows]
    r_err, r_l1, r_l2 = ranks(errors), ranks([r["l1"] for r in rows]), ranks([r["l2"] for r in rows])
    ranked = [{**r, "rank_l1": float(a), "rank_l2": float(b), "rank_L1_density": float(e)}
              for r, a, b, e in zip(rows, r_l1, r_l2, r_err, strict=True)]
    rho1, rho2 = spearman(r_l1, r_err), spearman(r_l2, r_err)
    verdict = None if rho1 is None or rho2 is None else abs(rho1) > abs(rho2)
    return {"kernels": ranked, "spearman": {"l1": rho1, "l2": rho2}, "criterion1_more_predictive": verdict,
            "unstable": [r["kernel"] for r, e in zip(rows, errors, strict=True) if math.isinf(e)],
            "note": "unstable runs are ranked as the worst density error (tied among themselves)"}


def predict(kernels) -> dict:
    """:func:`correlate` over ``kernels`` (ids or Kernels); at least two are needed."""
    if len(kernels) < 2:
        raise KernelError("predict needs at least two kernels to rank")
    from kernelsym.progress import say

    rows = []
    for i, k in enumerate(kernels, start=1):
        say(f"predict {i}/{len(kernels)}: {getattr(k, 'id', k)} (criteria and the paper's shock tube)")
        rows.append(kernel_row(k))
    return correlate(rows)
