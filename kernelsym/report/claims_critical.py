"""The paper's claim that criterion 1 is more critical than the other two (Sect. 5, Conclusion 2), from the data.

The paper argues it from one case: Quadric 2 has the largest l1 (Eq. 11) and the worst shock-tube run,
so the density estimate (criterion 1, Eq. 6) matters most. Here the claim is tested on every paper
kernel that was run: Spearman's rank correlation of l1 and of l2 (Eq. 12) with the density L1 error.
A verdict is given only when the order of the two correlations survives leaving out any one kernel
(jackknife); the note says whether the paper's own argument holds, and what would decide the test.
"""

from __future__ import annotations

import numpy as np

from kernelsym.report.claims_shocktube import density_l1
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
    ordinal,
    rankdata,
    spearman,
)


def _pearson_log(x: list, y: list) -> float | None:
    """Pearson's correlation of log x and log y; None for fewer than three points or a constant side."""
    lx, ly = np.log(x), np.log(y)
    if len(lx) < 3 or np.ptp(lx) == 0 or np.ptp(ly) == 0:
        return None
    return float(np.corrcoef(lx, ly)[0, 1])


def _spearmans(d: Lookup, ids: list, err: list) -> dict:
    return {key: spearman([d.section(k, "criteria")[key] for k in ids], err) for key in ("l1", "l2")}


def _left_out(d: Lookup, ids: list, err: list) -> tuple[list, list]:
    """The kernels whose omission ties or reverses the order of rho(l1) and rho(l2) (jackknife): (ties, reversals)."""
    full = _spearmans(d, ids, err)
    sign = np.sign(full["l1"] - full["l2"])
    ties, flips = [], []
    for i, k in enumerate(ids):
        r = _spearmans(d, ids[:i] + ids[i + 1:], err[:i] + err[i + 1:])
        if None in r.values() or r["l1"] == r["l2"]:
            ties.append(k)
        elif np.sign(r["l1"] - r["l2"]) != sign:
            flips.append(k)
    return ties, flips


def premise(d: Lookup) -> tuple[bool | None, str]:
    """The paper's premise (Sect. 5): Quadric 2 has the largest l1 of the ten kernels. (holds?, sentence)."""
    done = [k for k in PAPER if d.section(k, "criteria")]
    if "quadric-2" not in done or len(done) < 2:
        return None, ""
    l1 = {k: d.section(k, "criteria")["l1"] for k in done}
    top = max(done, key=lambda k: (l1[k], -PAPER.index(k)))
    if top == "quadric-2":
        return True, f"The paper's premise holds here: Quadric 2 has the largest l1 of the {len(done)} kernels. "
    place = 1 + sum(l1[k] > l1["quadric-2"] for k in done)
    return False, (f"The paper's premise, that Quadric 2 has the largest l1, is false here: of the {len(done)} "
                   f"kernels the largest l1 is {d.name(top)}'s ({g3(l1[top])}) and Quadric 2's "
                   f"({g3(l1['quadric-2'])}) is the {ordinal(place)} largest, so Quadric 2's poor run cannot show that "
                   "criterion 1 is the more critical. ")


def _paper_argument(d: Lookup, ids: list, err: list) -> str:
    """The paper's own argument (Sect. 5): Quadric 2 has the largest l1 and the worst run. Does it hold here?"""
    if "quadric-2" not in ids:
        return ""
    crit = {k: d.section(k, "criteria") for k in ids}
    top = max(ids, key=lambda k: crit[k]["l1"])
    worst = ids[int(np.argmax(err))]
    if top == "quadric-2" and worst == "quadric-2":
        return "As the paper argues, Quadric 2 has both the largest l1 of these kernels and the worst run. "
    text = (f"The paper argues from Quadric 2 having the largest l1 and the worst run; here the worst run is "
            f"{d.name(worst)}'s and the largest l1 {d.name(top)}'s")
    if top != "quadric-2":
        text += (f" ({g3(crit[top]['l1'] / crit['quadric-2']['l1'])} times Quadric 2's, with a density L1 of "
                 f"{g3(err[ids.index(top)])} against Quadric 2's {g3(err[ids.index('quadric-2')])})")
    text += ", so l1 alone does not explain the worst run. "
    negative = [k for k in ids if ((d.section(k, "fourier") or {}).get("1") or {}).get("nonnegative") is False]
    if negative:
        ranks = rankdata(err)
        text += ("Observed, not tested: of these kernels, the 1D Fourier transform takes negative values (Dehnen & "
                 "Aly's condition against pairing) for " + ", ".join(
                     f"{d.name(k)} (density error rank {ranks[ids.index(k)]:g} of {len(ids)})" for k in negative)
                 + ". ")
    return text


def _same_order(a: list, b: list) -> bool:
    return rankdata(a).tolist() == rankdata(b).tolist()


def _separable(d: Lookup) -> str:
    """What would decide the claim: shock-tube runs of kernels that l1 and l2 order differently (the paper's ten)."""
    done = [k for k in PAPER if d.section(k, "criteria")]
    if len(done) < 3:
        return ""
    l1 = [d.section(k, "criteria")["l1"] for k in done]
    l2 = [d.section(k, "criteria")["l2"] for k in done]
    differ = [k for k, a, b in zip(done, rankdata(l1), rankdata(l2), strict=True) if a != b]
    text = (f"Deciding it needs runs of kernels that l1 and l2 order differently: over the {len(done)} Table 1 "
            f"kernels the two orders agree (Spearman {spearman(l1, l2):.3f}) but for {d.names(differ)}. ")
    drop = [i for i, k in enumerate(done) if k in differ]
    if differ and all(_same_order(l1[:i] + l1[i + 1:], l2[:i] + l2[i + 1:]) for i in drop):
        return text + ("Leaving out any one of these makes the two orders the same, so no set of runs of the "
                       "paper's kernels can decide this test robustly.")
    return text + "Runs of all ten (--shocktube table1) give this test the most to go on."


@claim("criterion1-critical", "Sect. 5; Conclusion 2", "Criterion 1 is more critical than the other two.",
       "among the paper kernels run in the shock tube, Spearman's rank correlation of l1 and of l2 with the "
       "density L1 error (unstable runs rank worst; ties averaged): reproduced when l1's is the larger and positive, "
       "not reproduced when l2's is larger, in both cases also with any one kernel left out (jackknife); otherwise, "
       "and when the two rankings coincide, not checkable.")
def _critical(d):
    ids = [k for k in PAPER if k in d.runs and d.runs[k]["status"] != "failed" and d.section(k, "criteria")]
    if len(ids) < 3:
        raise Uncheckable(f"needs at least three shock-tube runs of paper kernels with criteria (have {len(ids)})")
    err = [density_l1(d.runs[k]) for k in ids]
    rho = _spearmans(d, ids, err)
    numbers = {"kernels": ids, "density_L1": dict(zip(ids, err, strict=True)), "rho": rho,
               "l1_rank": dict(zip(ids, rankdata([d.section(k, "criteria")["l1"] for k in ids]).tolist(), strict=True)),
               "l2_rank": dict(zip(ids, rankdata([d.section(k, "criteria")["l2"] for k in ids]).tolist(), strict=True)),
               "error_rank": dict(zip(ids, rankdata(err).tolist(), strict=True))}
    if None in rho.values():
        raise Uncheckable("l1, l2 or the errors are all equal over these runs: no rank correlation")
    stable = [i for i, e in enumerate(err) if np.isfinite(e)]  # an unstable run has no error to take the log of
    logs = {key: _pearson_log([d.section(ids[i], "criteria")[key] for i in stable], [err[i] for i in stable])
            for key in ("l1", "l2")}
    worst = ids[int(np.argmax(err))]
    numbers.update({"pearson_log": logs, "worst_density": worst})
    result = (f"over {d.names(ids)}: rho(l1, density L1) = {rho['l1']:.3f}, rho(l2, density L1) = "
              f"{rho['l2']:.3f}")
    if None not in logs.values():
        result += (f" (Pearson of the logarithms over the {len(stable)} stable runs: {logs['l1']:.3f}, "
                   f"{logs['l2']:.3f})")
    holds, stated = premise(d)
    numbers["premise_holds"] = holds
    argument, decide = _paper_argument(d, ids, err), _separable(d)
    if numbers["l1_rank"] == numbers["l2_rank"]:
        return UNCHECKABLE, result, numbers, (
            stated + "The l1 and l2 rankings of these kernels coincide, so the rank test cannot separate criterion 1 "
            "from criterion 3. " + argument + decide).strip()
    ties, flips = _left_out(d, ids, err)
    numbers.update({"jackknife_ties": ties, "jackknife_reversals": flips})
    if rho["l1"] == rho["l2"] or ties or flips:
        fragile = (f"Leaving out {' or '.join(d.name(k) for k in ties + flips)} alone "
                   + ("ties or reverses" if ties and flips else "ties" if ties else "reverses")
                   + " the order of the two correlations: the difference rests on a single kernel. "
                   if (ties or flips) else "The two rank correlations are equal. ")
        return UNCHECKABLE, result, numbers, (stated + fragile + argument + decide).strip()
    verdict = REPRODUCED if rho["l1"] > rho["l2"] and rho["l1"] > 0 else NOT if rho["l2"] > rho["l1"] else PARTLY
    return verdict, result, numbers, (stated + argument).strip()


#: this module's claims in the paper's order
CLAIMS = (_critical,)
