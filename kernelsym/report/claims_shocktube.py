"""The paper's claims on the shock tube of Sect. 5 (Fig. 7, Conclusion 2), decided from the runs' data.

Each reads the shock-tube section (the exact Riemann waves, the runs' status, error norms and signed
errors near the shock) through a :class:`~kernelsym.report.verdicts.Lookup`. ``criterion1-critical``,
which sets the runs against l1 and l2, lives in :mod:`~kernelsym.report.claims_critical`.
"""

from __future__ import annotations

import numpy as np

from kernelsym.report.verdicts import (
    NOT,
    PARTLY,
    REPRODUCED,
    Lookup,
    Uncheckable,
    claim,
    g3,
    needs,
)

SHOCK = ("q-spline", "quadric-1", "quadric-2", "quartic")  # the kernels the paper runs
FAR = 3.0  # "far from exact": density L1 at least FAR times the median of the other runs
AGREE = 0.05  # "agrees well": relative L1 of density and pressure below 5 %


def _run(d: Lookup, kid: str) -> dict:
    if kid not in d.runs or d.runs[kid]["status"] == "failed":
        raise Uncheckable(f"needs a shock-tube run of {d.name(kid)}")
    return d.runs[kid]


def density_l1(run: dict) -> float:
    """The run's density L1 error; infinity for an unstable run (it ranks worst)."""
    return run["errors"]["density"]["L1"] if run["status"] == "ok" else float("inf")


def _failure(run: dict) -> str:
    f = run["failure"] or {}
    return f"unstable at step {f.get('step')} (t = {g3(f.get('time'))}): {f.get('reason')}"


def _probe_status(run: dict, factor: float) -> str | None:
    """The status of ``run`` repeated at ``factor`` times the time step (None when not tried)."""
    return next((p["status"] for p in run.get("probes") or [] if p["dt_factor"] == factor), None)


@claim("quadric2-shock", "Sect. 5, Fig. 7", "With Quadric 2 the results are unstable and far from the exact solution.",
       f"the run's status, and the same run at half and twice the time step; its density L1 error against the "
       f"median of the other runs (far: at least {FAR:g} times). reproduced when it is far and the run goes unstable, "
       "or the same run goes unstable at another time step at which most other runs stay stable (an instability "
       "of Quadric 2, not of that time step); partly when it is far but no such instability is found.")
@needs(None, (), runs=("quadric-2",))
def _q2_shock(d):
    run = _run(d, "quadric-2")
    others = {k: r for k, r in d.runs.items() if k != "quadric-2" and r["status"] != "failed"}
    median = float(np.median([density_l1(r) for r in others.values()])) if others else None
    if run["status"] != "ok":
        return REPRODUCED, _failure(run), {"status": run["status"], "failure": run["failure"]}, ""
    if median is None:
        raise Uncheckable("needs at least one other shock-tube run to compare with")
    ratio = density_l1(run) / median
    far = ratio >= FAR
    result = (f"stable to the end at the scene's time step; density L1 = {g3(density_l1(run))}, {ratio:.3g} times "
              f"the median of the other runs ({g3(median)})")
    own, shared = [], []
    for p in run.get("probes") or []:
        if p["status"] != "unstable":
            continue
        tried = [_probe_status(r, p["dt_factor"]) for r in others.values()]
        stable = sum(t == "ok" for t in tried)
        compared = sum(t is not None for t in tried)
        (own if 2 * stable > compared or not compared else shared).append(p["dt_factor"])
        f = p["failure"]
        result += (f"; at {g3(p['dt_factor'])} times the time step (Courant {g3(p['courant'])}) it goes unstable at "
                   f"step {f['step']} of {p['steps']} (t = {g3(f['time'])}: {f['reason']}), "
                   + (f"where {stable} of {compared} other runs stay stable" if compared else
                      "no other run tried at that time step"))
    verdict = (REPRODUCED if own else PARTLY) if far else NOT
    stable_at = ["the scene's"] + [f"{g3(p['dt_factor'])} times the" for p in run.get("probes") or []
                                   if p["status"] == "ok"]
    if own:
        note = (f"Stable only at {' and '.join(stable_at)} time step of those tried; at {g3(own[0])} times it goes "
                "unstable while most other runs do not, which we read as the paper's 'unstable'. `sph stability` "
                "scans the whole Courant range.")
    elif shared:
        note = ("It goes unstable only at a time step where most other runs do too (the time step's limit, not "
                "Quadric 2's). ")
    else:
        note = "Our Quadric 2 run is far from exact but stays stable at every time step tried. "
    if not own and far:
        note += ("The paper does not state its integrator, end treatment or viscosity parameters (ours are in "
                 "Conventions).")
    return verdict, result, {"status": "ok", "density_L1": density_l1(run), "median_others": median,
                             "ratio": ratio, "unstable_probes": own + shared, "own_instability": own}, note.strip()


@claim("quadric1-front", "Sect. 5, Fig. 7",
       "Quadric 1 gives a slightly larger density and pressure than the exact solution in front of the shock.",
       "mean signed error (SPH - exact) of density and pressure just ahead of the exact shock (x_s < x <= x_s + 3h), "
       "Quadric 1 against Q-spline and Quartic: reproduced when positive for both fields and larger than both "
       "others'; partly when positive but not larger, or when this holds on the plateau behind the shock instead.")
@needs(None, (), runs=("quadric-1", "q-spline", "quartic"))
def _q1_front(d):
    runs = {k: _run(d, k) for k in ("quadric-1", "q-spline", "quartic")}
    bad = [k for k, r in runs.items() if r["status"] != "ok"]
    if bad:
        raise Uncheckable(f"the runs of {d.names(bad)} went unstable: no profile to compare")
    fields = ("density", "pressure")

    def over(region):
        ours = runs["quadric-1"]["near_shock"][region]
        if ours["count"] == 0:
            return False, False, ours
        pos = all(ours[f] > 0 for f in fields)
        larger = pos and all(ours[f] > runs[k]["near_shock"][region][f] for k in ("q-spline", "quartic")
                             for f in fields)
        return pos, larger, ours

    pos, larger, ahead = over("ahead")
    _, larger_plateau, plateau = over("plateau")
    verdict = REPRODUCED if larger else PARTLY if pos or larger_plateau else NOT
    result = "; ".join(
        f"{region}: " + ", ".join(f"{d.name(k)} rho {g3(runs[k]['near_shock'][region]['density'])} p "
                                  f"{g3(runs[k]['near_shock'][region]['pressure'])}" for k in runs)
        for region in ("ahead", "plateau"))
    numbers = {k: r["near_shock"] for k, r in runs.items()}
    return verdict, "mean signed errors " + result, numbers, \
        "" if verdict == REPRODUCED else "'In front of the shock' is read as the undisturbed gas just ahead of it."


@claim("agree-well", "Sect. 5, Fig. 7", "Q-spline and Quartic agree well with the exact solution in [-0.4, 0.4].",
       f"stable runs whose relative L1 error (L1 / mean |exact|) of density and pressure over [-0.4, 0.4] is below "
       f"{AGREE:.0%}; partly when one of the two kernels passes.")
@needs(None, (), runs=("q-spline", "quartic"))
def _agree(d):
    runs = {k: _run(d, k) for k in ("q-spline", "quartic")}
    rel = {k: r["relative_L1"] if r["status"] == "ok" else None for k, r in runs.items()}
    good = [k for k in runs if rel[k] is not None and all(rel[k][f] < AGREE for f in ("density", "pressure"))]
    if list(runs["q-spline"]["summary"]["window"]) != [-0.4, 0.4]:
        raise Uncheckable("the error window is not [-0.4, 0.4]")
    verdict = REPRODUCED if len(good) == 2 else PARTLY if good else NOT
    result = "; ".join(f"{d.name(k)}: " + (_failure(runs[k]) if rel[k] is None else
                                          f"density {rel[k]['density']:.2%}, pressure {rel[k]['pressure']:.2%}")
                       for k in runs)
    return verdict, "relative L1 " + result, {"relative_L1": rel}, ""


@claim("shock-position", "Sect. 5, Fig. 7", "The shock is at x = 0.2-0.25 (t = 0.15).",
       "the exact shock position, and the measured one of every stable run (where the pressure crosses "
       "(p* + p_R)/2); partly when only the exact one is in range.")
def _shock(d):
    st = d.data.get("shocktube")
    if not st:
        raise Uncheckable("needs the shock tube")
    exact = st["exact"]["shock"]
    measured = {r["kernel"]: r["shock_position"] for r in st["runs"] if r["status"] == "ok"}
    inside = [k for k, x in measured.items() if x is not None and 0.2 <= x <= 0.25]
    ok = 0.2 <= exact <= 0.25
    verdict = REPRODUCED if ok and measured and len(inside) == len(measured) else PARTLY if ok else NOT
    result = f"exact {exact:.4f} at t = {st['exact']['t_end']:g}; measured: " + \
        (", ".join(f"{d.name(k)} {g3(x)}" for k, x in measured.items()) or "no stable run")
    return verdict, result, {"exact": exact, "measured": measured}, ""


@claim("rarefaction", "Sect. 5, Fig. 7", "The rarefaction wave lies between x = -0.2 and 0.",
       "head and tail of the exact rarefaction at t_end.")
def _rarefaction(d):
    st = d.data.get("shocktube")
    if not st:
        raise Uncheckable("needs the shock tube")
    head, tail = st["exact"]["rarefaction_head"], st["exact"]["rarefaction_tail"]
    verdict = REPRODUCED if -0.2 <= head <= tail <= 0 else NOT
    return verdict, f"head at x = {head:.4f}, tail at x = {tail:.4f}", {"head": head, "tail": tail}, ""


#: this module's claims in the paper's order
CLAIMS = (_q2_shock, _q1_front, _agree, _shock, _rarefaction)
