"""The paper's claims on the shock tube of Sect. 5 (Fig. 7, Conclusion 2), decided from the runs' data.

Each reads the shock-tube section (the exact Riemann waves, the runs' status, error norms and signed
errors near the shock) through a :class:`~kernelsym.report.verdicts.Lookup`; ``criterion1-critical``
also reads l1 and l2 (Eqs. 11-12) of the kernels that were run.
"""

from __future__ import annotations

import numpy as np

from kernelsym.report.verdicts import (
    NOT,
    PAPER,
    PARTLY,
    REPRODUCED,
    UNCHECKABLE,
    Lookup,
    Uncheckable,
    claim,
    g3,
    needs,
    rankdata,
    spearman,
)

SHOCK = ("q-spline", "quadric-1", "quadric-2", "quartic")  # the kernels the paper runs
FAR = 3.0  # "far from exact": density L1 at least FAR times the median of the other runs
AGREE = 0.05  # "agrees well": relative L1 of density and pressure below 5 %


def _run(d: Lookup, kid: str) -> dict:
    if kid not in d.runs or d.runs[kid]["status"] == "failed":
        raise Uncheckable(f"needs a shock-tube run of {d.name(kid)}")
    return d.runs[kid]


def _density_l1(run: dict) -> float:
    return run["errors"]["density"]["L1"] if run["status"] == "ok" else float("inf")


def _failure(run: dict) -> str:
    f = run["failure"] or {}
    return f"unstable at step {f.get('step')} (t = {g3(f.get('time'))}): {f.get('reason')}"


@claim("quadric2-shock", "Sect. 5, Fig. 7", "With Quadric 2 the results are unstable and far from the exact solution.",
       f"the run's status, and the same run at half and twice the time step; its density L1 error against the "
       f"median of the other runs (far: at least {FAR:g} times). reproduced when the run, or the same run at another "
       "time step, goes unstable and it is far; partly when it is far but stable at every time step tried.")
@needs(None, (), runs=("quadric-2",))
def _q2_shock(d):
    run = _run(d, "quadric-2")
    others = [_density_l1(r) for k, r in d.runs.items() if k != "quadric-2" and r["status"] != "failed"]
    median = float(np.median(others)) if others else None
    if run["status"] != "ok":
        return REPRODUCED, _failure(run), {"status": run["status"], "failure": run["failure"]}, ""
    if median is None:
        raise Uncheckable("needs at least one other shock-tube run to compare with")
    ratio = _density_l1(run) / median
    unstable = [p for p in run.get("probes", []) if p["status"] == "unstable"]
    far = ratio >= FAR
    verdict = (REPRODUCED if unstable else PARTLY) if far else NOT
    result = (f"stable to the end at the scene's time step; density L1 = {g3(_density_l1(run))}, {ratio:.3g} times "
              f"the median of the other runs ({g3(median)})")
    for p in unstable:
        f = p["failure"]
        result += (f"; at {g3(p['dt_factor'])} times the time step (Courant {g3(p['courant'])}) it goes unstable at "
                   f"step {f['step']} of {p['steps']} (t = {g3(f['time'])}): {f['reason']}")
    note = ("" if unstable else
            "Our Quadric 2 run is far from exact but stays stable at every time step tried. The paper does not state "
            "its integrator, end treatment or viscosity parameters (ours are in Conventions).")
    if unstable:
        note = ("The run survives to the end only at the scene's own time step, so we read the paper's 'unstable' as "
                "reproduced; `sph stability` scans the whole Courant range.")
    return verdict, result, {"status": "ok", "density_L1": _density_l1(run), "median_others": median,
                             "ratio": ratio, "unstable_probes": [p["dt_factor"] for p in unstable]}, note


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
    verdict = REPRODUCED if ok and len(inside) == len(measured) else PARTLY if ok else NOT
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


@claim("criterion1-critical", "Sect. 5; Conclusion 2", "Criterion 1 is more critical than the other two.",
       "among the paper kernels run in the shock tube, Spearman's rank correlation of l1 and of l2 with the "
       "density L1 error (unstable runs rank worst; ties averaged): reproduced when l1's is the larger and positive, "
       "not reproduced when l2's is larger; not checkable when the two rankings coincide.")
def _critical(d):
    ids = [k for k in PAPER if k in d.runs and d.runs[k]["status"] != "failed" and d.section(k, "criteria")]
    if len(ids) < 3:
        raise Uncheckable(f"needs at least three shock-tube runs of paper kernels with criteria (have {len(ids)})")
    err = [_density_l1(d.runs[k]) for k in ids]
    rho = {key: spearman([d.section(k, "criteria")[key] for k in ids], err) for key in ("l1", "l2")}
    numbers = {"kernels": ids, "density_L1": dict(zip(ids, err, strict=True)), "rho": rho,
               "l1_rank": dict(zip(ids, rankdata([d.section(k, "criteria")["l1"] for k in ids]).tolist(), strict=True)),
               "l2_rank": dict(zip(ids, rankdata([d.section(k, "criteria")["l2"] for k in ids]).tolist(), strict=True)),
               "error_rank": dict(zip(ids, rankdata(err).tolist(), strict=True))}
    if None in rho.values():
        raise Uncheckable("l1, l2 or the errors are all equal over these runs: no rank correlation")
    logs = {key: float(np.corrcoef(np.log([d.section(k, "criteria")[key] for k in ids]),
                                   np.log(np.minimum(err, 1e300)))[0, 1]) for key in ("l1", "l2")}
    top = {key: max(ids, key=lambda k, key_=key: d.section(k, "criteria")[key_]) for key in ("l1", "l2")}
    worst = ids[int(np.argmax(err))]
    numbers.update({"pearson_log": logs, "largest": top, "worst_density": worst})
    result = (f"over {d.names(ids)}: rho(l1, density L1) = {rho['l1']:.3f}, rho(l2, density L1) = "
              f"{rho['l2']:.3f} (Pearson of the logarithms: {logs['l1']:.3f}, {logs['l2']:.3f})")
    context = (f"The worst density error is {d.name(worst)}'s; the largest l1 of these kernels is "
               f"{d.name(top['l1'])}'s, the largest l2 {d.name(top['l2'])}'s.")
    if rho["l1"] == rho["l2"]:
        same = numbers["l1_rank"] == numbers["l2_rank"]
        return UNCHECKABLE, result, numbers, (
            "The l1 and l2 rankings of these kernels coincide, so the rank test cannot separate criterion 1 from "
            "criterion 3 (add kernels with --shocktube). " if same else "The two rank correlations are equal. ") \
            + context
    verdict = REPRODUCED if rho["l1"] > rho["l2"] and rho["l1"] > 0 else NOT if rho["l2"] > rho["l1"] else PARTLY
    return verdict, result, numbers, context


#: this module's claims in the paper's order
CLAIMS = (_q2_shock, _q1_front, _agree, _shock, _rarefaction, _critical)
