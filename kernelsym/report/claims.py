"""The paper's claims, each evaluated from the report's data (:mod:`kernelsym.report.data`).

A claim is a function of the data dict: it reads the numbers, decides a verdict -- ``reproduced``,
``partly``, ``not reproduced`` or ``not checkable`` (a kernel or run it needs is missing or failed)
-- and returns ``{id, where, claim, test, result, numbers, verdict, note}``. Only the paper's own
statements (which kernels it names, its Table 1 values, its ranges) are written here; every verdict
and every number in ``result`` comes from the data. Claims concern the paper's ten kernels: user and
extra catalogue kernels appear in the tables but not in these verdicts.
"""

from __future__ import annotations

import numpy as np

from kernelsym.report.data import EXACT, TIE

REPRODUCED, PARTLY, NOT, UNCHECKABLE = "reproduced", "partly", "not reproduced", "not checkable"
VERDICTS = (REPRODUCED, PARTLY, NOT, UNCHECKABLE)
PAPER = ("gaussian", "b-spline", "double-b-spline", "q-spline", "quadric-1", "quadric-2", "thrice", "quartic",
         "cosine", "inverse-x-2")
SHOCK = ("q-spline", "quadric-1", "quadric-2", "quartic")
TABLE1_DWDQ = {"quadric-1": -0.75, "inverse-x-2": -1.38}  # printed to 2 decimals; 0 for the other eight
FAR = 3.0  # "far from exact": density L1 at least FAR times the median of the other runs
AGREE = 0.05  # "agrees well": relative L1 of density and pressure below 5 %
GRID_NOTE = ("The paper gives Figs. 2-6 as plots only (no numbers, no grid step), so the comparison rests on "
             "our grid and definitions (see Conventions).")
_CLAIMS = []


class Uncheckable(Exception):
    """Raised by a claim whose inputs exist but cannot decide it (the message says why)."""


class _Data:
    """Look-ups into the data dict: paper kernels by id, their sections, the shock-tube runs."""

    def __init__(self, data: dict):
        self.data = data
        self.paper = {e["id"]: e for e in data["kernels"] if e["source"] == "paper"}
        runs = (data.get("shocktube") or {}).get("runs", [])
        self.runs = {r["kernel"]: r for r in runs if r["kernel"] in self.paper}

    def name(self, kid: str) -> str:
        e = self.paper.get(kid) or next((e for e in self.data["kernels"] if e["id"] == kid), None)
        return e["name"] if e else kid

    def section(self, kid: str, key: str):
        e = self.paper.get(kid)
        return None if e is None else e.get(key)

    def missing(self, ids, key: str) -> list[str]:
        return [k for k in ids if self.section(k, key) is None]

    def values(self, key: str, ids=PAPER) -> dict:
        return {k: self.paper[k]["criteria"][key] for k in ids}

    def ranks(self, key: str) -> dict:
        """Rank 1 = smallest among the paper's ten (ties: order of Table 1)."""
        v = self.values(key)
        order = sorted(PAPER, key=lambda k: (v[k], PAPER.index(k)))
        return {k: order.index(k) + 1 for k in PAPER}


def rankdata(values) -> np.ndarray:
    """Ranks 1..n of ``values``, ties given the average of their ranks."""
    a = np.asarray(values, dtype=float)
    order = np.argsort(a, kind="stable")
    ranks = np.empty(a.size)
    ranks[order] = np.arange(1, a.size + 1)
    for v in np.unique(a):
        ranks[a == v] = ranks[a == v].mean()
    return ranks


def spearman(x, y) -> float | None:
    """Spearman's rank correlation (Pearson's of the average ranks); None when a side is constant."""
    rx, ry = rankdata(x), rankdata(y)
    if len(rx) < 2 or np.all(rx == rx[0]) or np.all(ry == ry[0]):
        return None
    rx, ry = rx - rx.mean(), ry - ry.mean()
    return float(np.dot(rx, ry) / np.sqrt(np.dot(rx, rx) * np.dot(ry, ry)))


def claim(cid: str, where: str, text: str, test: str):
    """Register a claim: the decorated function returns (verdict, result, numbers, note) from a :class:`_Data`.

    A claim that needs a section (``"criteria"``, ``"analysis"``) of some kernels, or shock-tube runs, names
    them through ``needs``/``runs`` attributes set by :func:`needs`; missing ones make it ``not checkable``.
    """

    def register(fn):
        fn.meta = (cid, where, text, test)
        _CLAIMS.append(fn)
        return fn

    return register


def needs(key: str, ids=PAPER, runs=()):
    """Declare the kernels (and shock-tube runs) a claim reads."""

    def mark(fn):
        fn.needs = (key, tuple(ids), tuple(runs))
        return fn

    return mark


def _claim(cid, where, claim, test, verdict, result, numbers=None, note=""):
    return {"id": cid, "where": where, "claim": claim, "test": test, "result": result,
            "numbers": numbers or {}, "verdict": verdict, "note": note}


def _uncheckable(cid, where, claim, test, missing, what):
    return _claim(cid, where, claim, test, UNCHECKABLE, f"needs {what} of: {', '.join(missing)}",
                  {"missing": missing}, "Run the report with these kernels (the default set has them all).")


def _g(x) -> str:
    return "none" if x is None else f"{x:.3g}"


def _names(d: _Data, ids) -> str:
    return ", ".join(d.name(k) for k in ids) or "none"




def evaluate(data: dict) -> list[dict]:
    """Every registered claim, in the paper's order, evaluated from ``data``."""
    d = _Data(data)
    out = []
    for fn in _CLAIMS:
        cid, where, text, test = fn.meta
        key, ids, runs = getattr(fn, "needs", (None, (), ()))
        missing = (d.missing(ids, key) if key else []) + \
            [f"shock tube {k}" for k in runs if k not in d.runs or d.runs[k]["status"] == "failed"]
        if missing:
            what = f"the {key}" if key else "the shock-tube runs"
            out.append(_uncheckable(cid, where, text, test, [d.name(k) for k in missing], what))
            continue
        try:
            verdict, result, numbers, note = fn(d)
        except Uncheckable as exc:
            verdict, result, numbers, note = UNCHECKABLE, str(exc), {}, ""
        except (KeyError, TypeError, ValueError, ZeroDivisionError) as exc:
            verdict, result, numbers, note = UNCHECKABLE, f"evaluation failed: {exc!r}", {}, ""
        out.append(_claim(cid, where, text, test, verdict, result, numbers, note))
    return out


# -- Sect. 4, Table 1: criterion 2 ----------------------------------------------------------------

@claim("table1-dwdq", "Table 1", "dW/dr(0) is -0.75 for Quadric 1, -1.38 for '1/X, 2' and 0 for the other eight.",
       "dW/dq(0+) exact (analysis), rounded to the paper's two decimals.")
@needs("analysis")
def _table1_dwdq(d):
    values = {k: d.section(k, "analysis")["dwdq_at_0"]["value"] for k in PAPER}
    agree = [k for k in PAPER if round(values[k], 2) == TABLE1_DWDQ.get(k, 0.0)]
    verdict = REPRODUCED if len(agree) == len(PAPER) else PARTLY if 2 * len(agree) >= len(PAPER) else NOT
    off = [f"{d.name(k)} {values[k]:.4g} (paper {TABLE1_DWDQ.get(k, 0.0):g})" for k in PAPER if k not in agree]
    result = f"{len(agree)} of {len(PAPER)} agree to two decimals" + (f"; differ: {'; '.join(off)}" if off else "")
    return verdict, result, {"computed": values, "paper": {k: TABLE1_DWDQ.get(k, 0.0) for k in PAPER}}, ""


@claim("criterion2", "Sect. 4, Table 1", "All kernels but Quadric 1 and '1/X, 2' satisfy criterion 2, Eq. (8).",
       "criterion 2 decided exactly: dW/dq(0+) = 0.")
@needs("analysis")
def _criterion2(d):
    failing = [k for k in PAPER if not d.section(k, "analysis")["criterion2"]]
    expected = [k for k in PAPER if k in TABLE1_DWDQ]
    verdict = REPRODUCED if failing == expected else PARTLY if set(failing) & set(expected) else NOT
    return verdict, f"criterion 2 fails for: {_names(d, failing)}", {"failing": failing, "paper": expected}, ""


# -- Sect. 4, Fig. 6: l1 and l2 -------------------------------------------------------------------

@claim("best-kernels", "Sect. 4, Fig. 6; Conclusion 3",
       "Gaussian and Q-spline best meet criteria 1 and 3 (the smallest l1 and l2).",
       "ranks by l1 and by l2 among the ten (1 = smallest): reproduced when both are the two best by both, partly "
       "when both are in the best three by both or the two best by one.")
@needs("criteria")
def _best(d):
    r1, r2 = d.ranks("l1"), d.ranks("l2")
    pair = ("gaussian", "q-spline")
    top = {n: all(r[k] <= n for k in pair for r in (r1, r2)) for n in (2, 3)}
    one = any(all(r[k] <= 2 for k in pair) for r in (r1, r2))
    verdict = REPRODUCED if top[2] else PARTLY if top[3] or one else NOT
    result = "; ".join(f"{d.name(k)}: l1 rank {r1[k]} ({_g(d.values('l1')[k])}), l2 rank {r2[k]} "
                       f"({_g(d.values('l2')[k])})" for k in pair)
    return verdict, result, {"l1_rank": {k: r1[k] for k in pair}, "l2_rank": {k: r2[k] for k in pair}}, \
        "" if verdict == REPRODUCED else GRID_NOTE


@claim("quadric2-l1", "Sect. 4, Fig. 6", "By l1, Quadric 2 is the least favourite kernel (the largest l1).",
       "the kernel with the largest l1 among the ten; partly when Quadric 2 is among the three largest.")
@needs("criteria")
def _quadric2_l1(d):
    r, v = d.ranks("l1"), d.values("l1")
    worst = max(PAPER, key=lambda k: (v[k], -PAPER.index(k)))
    place = len(PAPER) + 1 - r["quadric-2"]
    verdict = REPRODUCED if worst == "quadric-2" else PARTLY if place <= 3 else NOT
    result = (f"largest l1: {d.name(worst)} ({_g(v[worst])}); Quadric 2 has l1 = {_g(v['quadric-2'])}, the "
              f"{_ordinal(place)} largest")
    larger = sorted((k for k in PAPER if v[k] > v["quadric-2"]), key=lambda k: -v[k])
    passing = [k for k in PAPER if (d.section(k, "analysis") or {}).get("criterion2")]
    among = max(passing, key=lambda k: v[k]) if passing else None
    note = "" if verdict == REPRODUCED else f"Larger l1 here: {_names(d, larger)}" + (
        f"; even among the kernels that pass criterion 2 the largest is {d.name(among)}'s. "
        if among not in (None, "quadric-2") else ". ") + GRID_NOTE
    return verdict, result, {"worst": worst, "quadric-2_place_from_worst": place, "l1": v}, note


@claim("l2-not-good", "Sect. 4, Fig. 6",
       "By l2, Quadric 1 and '1/X, 2' are certainly not good, nor are Double B-spline and Quadric 2.",
       "are these four the four largest l2 of the ten? partly when two or three of them are.")
@needs("criteria")
def _l2_bad(d):
    named = ("quadric-1", "inverse-x-2", "double-b-spline", "quadric-2")
    v = d.values("l2")
    worst4 = sorted(PAPER, key=lambda k: (-v[k], PAPER.index(k)))[:4]
    hits = [k for k in named if k in worst4]
    verdict = REPRODUCED if len(hits) == 4 else PARTLY if len(hits) >= 2 else NOT
    result = f"four largest l2: {', '.join(f'{d.name(k)} ({_g(v[k])})' for k in worst4)}"
    return verdict, result, {"worst4": worst4, "named_in_worst4": hits}, "" if verdict == REPRODUCED else GRID_NOTE


def _ordinal(n: int) -> str:
    return {1: "1st", 2: "2nd", 3: "3rd"}.get(n, f"{n}th")


# -- Sect. 4, Figs. 2-5: where M and N are worst ----------------------------------------------------

def _pairs(d: _Data, which: str, part: str):
    """(kernel, alpha, at-the-part?) for every paper kernel and alpha where |M - 1| (|N|) is not zero."""
    alphas = d.data["grid"]["alpha"]
    out = []
    for k in PAPER:
        col = d.section(k, "criteria")["per_alpha"][which]
        for a, top, sub in zip(alphas, col["max"], col[part], strict=True):
            if top > EXACT:
                out.append((k, a, sub >= top * (1 - TIE)))
    return out


@claim("worst-M-ends", "Sect. 4, Fig. 2", "The worst M is always found at u = 0 or u = d/2.",
       "for each kernel and each alpha of the grid (where M is not exactly 1), is the largest |M - 1| over u/d at "
       "an end? reproduced when always; partly when the worst point of the whole grid is at an end for every "
       "kernel, or for at least half of the (kernel, alpha) pairs.")
@needs("criteria")
def _worst_m(d):
    pairs = _pairs(d, "M", "max_end")
    yes = sum(p[2] for p in pairs)
    ends = d.data["grid"]["u_range"]
    overall = [k for k in PAPER if d.section(k, "criteria")["worst_M"]["u"] in ends]
    exact = sorted({k for k in PAPER} - {p[0] for p in pairs}, key=PAPER.index)
    never = [k for k in PAPER if not any(p[2] for p in pairs if p[0] == k) and k not in exact]
    verdict = REPRODUCED if yes == len(pairs) else \
        PARTLY if len(overall) == len(PAPER) or 2 * yes >= len(pairs) else NOT
    result = (f"at an end for {yes} of {len(pairs)} (kernel, alpha) pairs; the grid's worst M is at an end for "
              f"{len(overall)} of {len(PAPER)} kernels")
    if never:
        result += f"; never at an end: {_names(d, never)}"
    note = "" if verdict == REPRODUCED else \
        "The paper reads this off Fig. 2 (one alpha, not stated); over the whole alpha range it does not always hold."
    return verdict, result, {"pairs": len(pairs), "at_end": yes, "grid_worst_at_end": overall, "never": never}, note


@claim("worst-N-interior", "Sect. 4, Fig. 3", "The worst N lies somewhere between u = 0 and u = d/2.",
       "for each kernel and alpha (where N is not exactly 0), is the largest |N| over u/d strictly inside "
       "(0, 1/2)? reproduced when always; partly when for at least half of the pairs.")
@needs("criteria")
def _worst_n(d):
    pairs = _pairs(d, "N", "max_interior")
    yes = sum(p[2] for p in pairs)
    at_zero = sorted({p[0] for p in pairs if not p[2]}, key=PAPER.index)
    verdict = REPRODUCED if yes == len(pairs) else PARTLY if 2 * yes >= len(pairs) else NOT
    result = f"inside for {yes} of {len(pairs)} (kernel, alpha) pairs; at an end for some alpha: {_names(d, at_zero)}"
    failing2 = {k for k in PAPER if (d.section(k, "analysis") or {}).get("criterion2") is False}
    note = ""
    if at_zero and set(at_zero) <= failing2:
        note = ("Only kernels that fail criterion 2 have their worst N at u = 0, where N(0, alpha) = W'(0+)/alpha; "
                "the paper had set them aside.")
    return verdict, result, {"pairs": len(pairs), "inside": yes, "at_end": at_zero}, note


@claim("N-half", "Sect. 3", "N = 0 at u = d/2 (Eq. 10 always holds there).",
       f"the largest |N(u = d/2, alpha)| over the ten kernels and every alpha; reproduced when at most {EXACT:g}.")
@needs("criteria")
def _n_half(d):
    worst = max(PAPER, key=lambda k: d.section(k, "criteria")["N_half"]["max"])
    value = d.section(worst, "criteria")["N_half"]["max"]
    u = d.section(worst, "criteria")["N_half"]["u"]
    if abs(u - 0.5) > 1e-12:
        raise Uncheckable(f"the grid has no point at u/d = 1/2 (closest {u:g})")
    verdict = REPRODUCED if value <= EXACT else NOT
    return verdict, f"max |N(1/2, alpha)| = {value:.2g} ({d.name(worst)}): zero up to rounding" if value <= EXACT \
        else f"max |N(1/2, alpha)| = {value:.3g} ({d.name(worst)})", {"max": value, "kernel": worst}, ""


@claim("flat-gaussian-qspline", "Sect. 4, Figs. 2-5",
       "M and N of the Gaussian and Q-spline kernels are independent of u/d and of alpha.",
       "max |M - 1| and max |N| over the whole grid: are these two the two flattest of the ten for both? partly "
       "when both are among the three flattest, or the two flattest for one of M, N.")
@needs("criteria")
def _flat(d):
    pair = ("gaussian", "q-spline")
    numbers, places = {}, {}
    for key in ("max_dev_M", "max_abs_N"):
        v = d.values(key)
        order = sorted(PAPER, key=lambda k: (v[k], PAPER.index(k)))
        places[key] = {k: order.index(k) + 1 for k in pair}
        numbers[key] = {k: v[k] for k in PAPER}
    best2 = [all(places[key][k] <= 2 for k in pair) for key in places]
    best3 = all(places[key][k] <= 3 for key in places for k in pair)
    verdict = REPRODUCED if all(best2) else PARTLY if best3 or any(best2) else NOT
    result = "; ".join(f"{d.name(k)}: max |M-1| = {_g(numbers['max_dev_M'][k])}, max |N| = "
                       f"{_g(numbers['max_abs_N'][k])}" for k in pair)
    exact_at_1 = [k for k in PAPER if k not in pair and
                  max(d.section(k, "criteria")["alpha_1"][x] for x in ("max_dev_M", "max_abs_N")) <= EXACT]
    note = ""
    if exact_at_1:
        verb = "meets" if len(exact_at_1) == 1 else "meet"
        note = (f"At alpha = 1 alone, {_names(d, exact_at_1)} {verb} criteria 1 and 3 exactly (M = 1, N = 0 for "
                "every u: a partition of unity), so at that alpha these two are not the only flat kernels.")
    return verdict, result, {**numbers, "places": places, "exact_at_alpha_1": exact_at_1}, note


@claim("alpha-sensitive", "Sect. 4, Figs. 4-5",
       "Quadric 2 and Double B-spline are too sensitive to the smoothing length alpha.",
       "the spread over alpha (max over u/d of max - min over alpha) of M and of N, among the eight kernels that "
       "satisfy criterion 2 (the paper sets the other two aside): are these two the two most sensitive for both? "
       "partly when they are for one, or both are among the three most sensitive for both.")
@needs("criteria")
def _alpha(d):
    eight = [k for k in PAPER if k not in TABLE1_DWDQ]
    pair = ("quadric-2", "double-b-spline")
    places, spreads = {}, {}
    for key in ("M", "N"):
        v = {k: d.section(k, "criteria")["spread"][key] for k in PAPER}
        order = sorted(eight, key=lambda k: (-v[k], PAPER.index(k)))
        places[key] = {k: order.index(k) + 1 for k in pair}
        spreads[key] = v
    top2 = [all(places[key][k] <= 2 for k in pair) for key in places]
    top3 = all(places[key][k] <= 3 for key in places for k in pair)
    verdict = REPRODUCED if all(top2) else PARTLY if any(top2) or top3 else NOT
    result = "; ".join(f"spread of {key}: " + ", ".join(f"{d.name(k)} {_g(spreads[key][k])} "
                                                       f"({_ordinal(places[key][k])})" for k in pair)
                       for key in ("M", "N"))
    return verdict, result, {"spread": spreads, "places": places}, ""


# -- Sect. 4: order of the kernel; Conclusion 3 -----------------------------------------------------

SMOOTH = 99  # the order given to a kernel smooth to every derivative checked (the Gaussian)


@claim("order-trend", "Sect. 4, Fig. 6", "The lower the order of the kernel, the larger l1 and l2.",
       "order = the continuity class C^k of W(|x|) (exact, analysis; the Gaussian is smooth, ranked highest). "
       "Spearman's rank correlation of the order with l1 and with l2 over the ten: reproduced when both are "
       "<= -0.5, partly when both are negative.")
@needs("criteria")
def _order(d):
    if d.missing(PAPER, "analysis"):
        raise Uncheckable(f"needs the analysis of: {_names(d, d.missing(PAPER, 'analysis'))}")
    order = [SMOOTH if d.section(k, "analysis")["continuity_class"] is None
             else d.section(k, "analysis")["continuity_class"] for k in PAPER]
    rho = {key: spearman(order, [d.values(key)[k] for k in PAPER]) for key in ("l1", "l2")}
    if None in rho.values():
        raise Uncheckable("the orders (or l1, l2) are all equal: no rank correlation")
    verdict = REPRODUCED if max(rho.values()) <= -0.5 else PARTLY if max(rho.values()) < 0 else NOT
    result = f"Spearman rho(order, l1) = {rho['l1']:.3f}, rho(order, l2) = {rho['l2']:.3f}"
    return verdict, result, {"order": dict(zip(PAPER, order, strict=True)), "rho": rho}, ""


@claim("quadrics-larger", "Sect. 4, Fig. 6",
       "l1 and l2 of the Quadric kernels are distinctly larger than those of Thrice, Quartic, B-spline and Q-spline.",
       "min over Quadric 1, 2 against max over the other four, for l1 and for l2; partly when only one holds.")
@needs("criteria", ("quadric-1", "quadric-2", "thrice", "quartic", "b-spline", "q-spline"))
def _quadrics(d):
    low, high = ("quadric-1", "quadric-2"), ("thrice", "quartic", "b-spline", "q-spline")
    ratio = {}
    for key in ("l1", "l2"):
        v = {k: d.section(k, "criteria")[key] for k in low + high}
        ratio[key] = min(v[k] for k in low) / max(max(v[k] for k in high), 1e-300)
    holds = [r > 1 for r in ratio.values()]
    verdict = REPRODUCED if all(holds) else PARTLY if any(holds) else NOT
    result = (f"min(Quadric) / max(others) = {ratio['l1']:.3g} for l1, {ratio['l2']:.3g} for l2")
    return verdict, result, {"ratio": ratio}, ""


@claim("least-favourite", "Conclusion 3", "Quadric 1, Quadric 2 and '1/X, 2' are the least favourite kernels.",
       "the three worst of the ten by the mean of their l1 and l2 ranks; partly when two of the three are.")
@needs("criteria")
def _least(d):
    r1, r2 = d.ranks("l1"), d.ranks("l2")
    mean = {k: (r1[k] + r2[k]) / 2 for k in PAPER}
    worst3 = sorted(PAPER, key=lambda k: (-mean[k], PAPER.index(k)))[:3]
    named = ("quadric-1", "quadric-2", "inverse-x-2")
    hits = [k for k in named if k in worst3]
    verdict = REPRODUCED if len(hits) == 3 else PARTLY if len(hits) == 2 else NOT
    result = f"three worst by mean rank: {', '.join(f'{d.name(k)} ({mean[k]:g})' for k in worst3)}"
    return verdict, result, {"mean_rank": mean, "worst3": worst3}, "" if verdict == REPRODUCED else GRID_NOTE


# -- Sect. 5, Fig. 7: the shock tube --------------------------------------------------------------

def _run(d: _Data, kid: str) -> dict:
    if kid not in d.runs or d.runs[kid]["status"] == "failed":
        raise Uncheckable(f"needs a shock-tube run of {d.name(kid)}")
    return d.runs[kid]


def _density_l1(run: dict) -> float:
    return run["errors"]["density"]["L1"] if run["status"] == "ok" else float("inf")


def _failure(run: dict) -> str:
    f = run["failure"] or {}
    return f"unstable at step {f.get('step')} (t = {_g(f.get('time'))}): {f.get('reason')}"


@claim("quadric2-shock", "Sect. 5, Fig. 7", "With Quadric 2 the results are unstable and far from the exact solution.",
       f"the run's status; its density L1 error against the median of the other runs (far: at least {FAR:g} "
       "times). reproduced when unstable; partly when stable but far.")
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
    verdict = PARTLY if ratio >= FAR else NOT
    result = (f"stable to the end; density L1 = {_g(_density_l1(run))}, {ratio:.3g} times the median of the other "
              f"runs ({_g(median)})")
    note = ("Our Quadric 2 run is far from exact but stays stable. The paper does not state its integrator, end "
            "treatment or viscosity parameters (ours are in Conventions), so the cause of its instability cannot be "
            "traced here.")
    return verdict, result, {"status": "ok", "density_L1": _density_l1(run), "median_others": median,
                             "ratio": ratio}, note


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
        raise Uncheckable(f"the runs of {_names(d, bad)} went unstable: no profile to compare")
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
        f"{region}: " + ", ".join(f"{d.name(k)} rho {_g(runs[k]['near_shock'][region]['density'])} p "
                                  f"{_g(runs[k]['near_shock'][region]['pressure'])}" for k in runs)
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
        (", ".join(f"{d.name(k)} {_g(x)}" for k, x in measured.items()) or "no stable run")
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
    result = (f"over {_names(d, ids)}: rho(l1, density L1) = {rho['l1']:.3f}, rho(l2, density L1) = "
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
