"""Model no more than the scene needs: the cheapest swept set-up that meets a target error.

Given sweep rows (:mod:`sph.studies.sweep`, measured now or loaded from a saved sweep JSON) and a
target E, the choice is the usable run (status ok, finite L1) with density L1 <= E and the
smallest ``wall_s`` (ties: smaller L1, then kernel id, then N). Its kernel, N and dt are
what ``sph shocktube --target-error E`` then runs. When no run meets E the error names the
best error the sweep reached, so the user knows what is attainable.
"""

from __future__ import annotations

import json
import math

from kernelsym.errors import KernelError
from sph.studies.sweep import usable

REQUIRED = ("kernel", "particles", "dt", "L1_density", "wall_s", "status")


def check_target(target) -> float:
    """``target`` as a positive finite float, or a KernelError."""
    if isinstance(target, bool) or not isinstance(target, (int, float)) or not math.isfinite(target) or target <= 0:
        raise KernelError(f"--target-error must be a positive number (a density L1 error), got {target!r}")
    return float(target)


def loads(text: str, source: str = "<sweep>") -> list[dict]:
    """The runs of a saved sweep JSON (``sph sweep --json FILE``), validated."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise KernelError(f"{source} is not JSON: {exc.msg} at line {exc.lineno}") from None
    runs = data.get("runs") if isinstance(data, dict) else None
    if not isinstance(runs, list) or not all(isinstance(r, dict) for r in runs):
        raise KernelError(f"{source} is not a sweep: it needs a 'runs' list (write one with 'sph sweep --json FILE')")
    for r in runs:
        missing = [k for k in REQUIRED if k not in r]
        if missing:
            raise KernelError(f"{source}: a run lacks {', '.join(missing)} (write it with 'sph sweep --json FILE')")
        r.setdefault("dt_fixed", False)
    return runs


def choose(runs: list[dict], target) -> dict:
    """{"kernel", "particles", "dt", "reason", "candidates", ...}: the cheapest run with L1 <= target."""
    target = check_target(target)
    ok = [r for r in runs if usable(r)]
    meeting = [r for r in ok if r["L1_density"] <= target]
    if not meeting:
        if not ok:
            raise KernelError("the sweep has no stable run to choose from: run 'sph sweep' with other kernels")
        best = min(ok, key=lambda r: r["L1_density"])
        raise KernelError(f"no swept set-up reaches density L1 <= {target:g}; the best reachable is "
                          f"{best['L1_density']:.4g} ({best['kernel']}, N = {best['particles']}): "
                          "raise --target-error or sweep more particles")
    pick = min(meeting, key=lambda r: (r["wall_s"], r["L1_density"], r["kernel"], r["particles"]))
    reason = (f"cheapest of {len(meeting)} swept set-ups (of {len(ok)} stable) with density L1 <= {target:g}: "
              f"{pick['kernel']} with N = {pick['particles']} ran in {pick['wall_s']:.3g} s "
              f"for L1 = {pick['L1_density']:.4g}")
    return {"kernel": pick["kernel"], "particles": pick["particles"], "reason": reason, "candidates": len(meeting),
            "dt": pick["dt"] if pick.get("dt_fixed") else None, "target_error": target,
            "swept_L1_density": pick["L1_density"], "swept_wall_s": pick["wall_s"]}


def measure(workers: int | None = None, on_result=None) -> list[dict]:
    """The runs of the default sweep (:data:`sph.studies.sweep.KERNELS` x :data:`sph.studies.sweep.PARTICLES`)."""
    from sph.studies.sweep import KERNELS, PARTICLES, plan, sweep

    return sweep(plan(KERNELS, PARTICLES), workers=workers, on_result=on_result)["runs"]
