"""The report's section "Kernels in two and three dimensions": Dehnen & Aly (2012)'s claims (issue 20, item 4)."""

import copy
import json

import pytest

from kernelsym import catalogue
from kernelsym.cli import main
from kernelsym.report import dehnen_aly as DA
from kernelsym.report import make_report, render

USER = "Piecewise(((1-q/2)**3*(3*q/2+1), q < 2), (0, True))"


@pytest.fixture(scope="module")
def section(tmp_path_factory):
    """A small report with the section at its quick level: M4, Wendland C2 and a user kernel, on sc only, short
    runs (the section's constants shrunk for the test; every code path of the default is taken)."""
    mp = pytest.MonkeyPatch()
    mp.setattr(DA, "KERNELS", ("b-spline", "wendland-c2-3d"))
    mp.setattr(DA, "LATTICES", ("sc",))
    mp.setattr(DA, "RELATION_GRID", {"quick": (30.0, 46.0, 60.0), "full": (30.0, 46.0, 60.0)})
    mp.setattr(DA, "SIM_NO_ONSET", (60.0,))
    mp.setattr(DA, "T_END", 40.0)
    mp.setattr(DA, "COST_NEIGHBOURS", (30.0, 60.0))
    mp.setattr(DA, "COST_CELLS", 8)
    from kernelsym.analysis.normalise import normalised
    from kernelsym.kernel import Kernel

    user = normalised(Kernel.from_expression(USER, 2, name="My Wendland"), 1)
    out = tmp_path_factory.mktemp("dehnen_aly")
    try:
        files = make_report([catalogue.get("b-spline"), user], [], out, pdf=False, figures=False,
                            warn=lambda line: None, dehnen_aly="quick")
        data = files.data
        without = copy.deepcopy(data["dehnen_aly"])  # the claims again without the user kernel
        without["kernels"] = [e for e in without["kernels"] if e["source"] != "user"]
        files.without_user = DA.claims(without, [e for e in data["kernels"] if e["source"] != "user"],
                                       data["timing"]["dehnen_aly"]["cost"])
    finally:
        mp.undo()
    return files


def test_report_json_has_the_pinned_claims(section):
    data = json.loads(section.json.read_text())
    claims = data["dehnen_aly"]["claims"]
    assert [c["id"] for c in claims] == ["da-wendland-no-pairing", "da-bspline-critical-n", "da-fourier-sign",
                                         "da-quartic-converges", "da-cost-sublinear", "da-more-neighbours"]
    for c in claims:
        assert {"id", "claim", "verdict", "evidence"} <= set(c) and c["verdict"] in DA.LEVELS + (
            "reproduced", "partly", "not reproduced", "not checkable")
        assert c["evidence"]["result"]
    by = {c["id"]: c for c in claims}
    # M4 pairs on sc from N = 41.0 (docs/stability.md), its run clumps above and not below; Wendland C2 never
    assert by["da-bspline-critical-n"]["evidence"]["numbers"]["b-spline"]["relation"]["sc"] == pytest.approx(41.0,
                                                                                                             abs=0.2)
    assert "sc clumps from 53.3, not at 30.7" in by["da-bspline-critical-n"]["evidence"]["result"]
    assert by["da-fourier-sign"]["verdict"] == "reproduced"  # M4 negative and pairs, C2 non-negative and does not
    # no Gresho runs at the quick level: (d) and (f) say which command decides them
    for cid in ("da-quartic-converges", "da-more-neighbours"):
        assert by[cid]["verdict"] == "not checkable" and "--full" in by[cid]["evidence"]["result"]
    assert by["da-cost-sublinear"]["verdict"] != "not checkable"


def test_a_user_kernel_goes_through_every_test_and_changes_no_verdict(section):
    data = section.data
    user = next(e for e in data["dehnen_aly"]["kernels"] if e["source"] == "user")
    assert user["fourier3"] is not None and user["relation"]["sc"]["pairs"] is not None
    assert user["runs"] and user["simulation"]["sc"]["runs"] == len(user["runs"]) and not user["errors"]
    assert len(data["timing"]["dehnen_aly"]["cost"][user["id"]]) == 2  # its cost, measured
    assert [c["verdict"] for c in section.without_user] == [c["verdict"] for c in data["dehnen_aly"]["claims"]]


def test_section_is_in_the_tex_and_the_measured_claim_only_in_report_timing(section):
    tex = section.tex.read_text()
    assert r"\section{Kernels in two and three dimensions}" in tex and r"\cite{dehnen2012}" in tex
    assert tex.index("Conventions.") < tex.index("Wendland kernels do not pair")  # conventions before the claims
    assert r"\ksdacostverdict" in tex and "log-log slope" not in tex  # the measurement stays out of report.tex
    timing = (section.out_dir / "report-timing.tex").read_text()
    assert r"\renewcommand{\ksdacostverdict}" in timing and "ksdacost@b-spline@30" in timing
    assert render.render(section.data) == tex  # deterministic: the same data give the same bytes


def _entry(kid, pairs_ranges, onset=None, negative=True, runs=(), source="catalogue", gresho=None):
    rel = {"pairs_ranges": pairs_ranges, "unstable_ranges": pairs_ranges,
           "onset": None if onset is None else {"neighbours": onset, "alpha": 1.0, "below_grid": False}}
    sim = {}
    for lat in DA.LATTICES:
        rows = [r for r in runs if r["lattice"] == lat]
        if rows:
            from sph.studies.pairingonset import simulated_onset

            sim[lat] = simulated_onset([{**r, "error": None} for r in rows])
    return {"id": kid, "name": kid, "source": source, "fourier3": {"nonnegative": not negative, "min": -0.1},
            "relation": {lat: dict(rel) for lat in DA.LATTICES}, "runs": list(runs), "simulation": sim,
            "gresho": gresho, "errors": []}


def _run(lat, n, clumped):
    return {"lattice": lat, "neighbours": n, "clumped": clumped}


def _da(entries):
    return {"level": "full", "relation_grid": [20.0, 400.0], "kernels": entries}


def test_claims_follow_the_data():
    good = [_entry(k, [[60, 400]], 50.0, runs=[_run("sc", 40, False), _run("sc", 70, True)]) for k in DA.B_SPLINES]
    good += [_entry(k, [], negative=False, runs=[_run("sc", 300, False)]) for k in DA.WENDLAND]
    da = _da(good)
    verdicts = [c["verdict"] for c in DA.claims(da, [], {})]
    assert verdicts[:3] == ["reproduced"] * 3 and verdicts[3:] == ["not checkable"] * 3
    # a Wendland kernel that pairs on the relation: (a) partly (one of three), its sign rule fails: (c) partly
    bad = copy.deepcopy(da)
    bad["kernels"][3] = _entry("wendland-c2-3d", [[100, 400]], 90.0, negative=False)
    assert [c["verdict"] for c in DA.claims(bad, [], {})][:3] == ["partly", "reproduced", "partly"]
    # a Wendland run that clumps (a shear that went non-linear) makes (a) partly; a B-spline clump below its onset
    # is a shear (the relation's longitudinal branch is stable there): named, and (b) stands
    bad = copy.deepcopy(da)
    bad["kernels"][4]["runs"][0]["clumped"] = True
    bad["kernels"][0]["runs"][0]["clumped"] = True
    a, b = DA.claims(bad, [], {})[:2]
    assert (a["verdict"], b["verdict"]) == ("partly", "reproduced") and "clumped below the critical N at 40" in \
        b["evidence"]["result"]
    # a B-spline whose runs above its onset never clump: (b) partly
    bad["kernels"][1]["runs"][1]["clumped"] = False
    assert DA.claims(bad, [], {})[1]["verdict"] == "partly"


def test_gresho_and_cost_claims_against_their_thresholds():
    def rows(l1_by_n, order_l1):
        out = [{"neighbours": n, "particles": DA.GRESHO_PARTICLES, "L1_v": v} for n, v in l1_by_n.items()
               if n != DA.ORDER_NEIGHBOURS]  # N = 60 at 1600 particles is the convergence run's
        return out + [{"neighbours": DA.ORDER_NEIGHBOURS, "particles": p, "L1_v": v} for p, v in order_l1.items()]
    # M4: L1 ~ d^0.3; M5: L1 ~ d^1.2 (d = P^-1/2), 2.5x lower at 3600 particles
    m4 = rows({30: 0.1, 60: 0.12, 120: 0.15}, {p: 0.3 * p ** -0.15 for p in DA.ORDER_PARTICLES})
    m5 = rows({30: 0.09, 60: 0.06, 120: 0.058}, {p: 0.3 * (3600 ** -0.15) / 2.5 * (p / 3600) ** -0.6
                                                  for p in DA.ORDER_PARTICLES})
    entries = [_entry("b-spline", [[60, 400]], 50.0, gresho=m4), _entry("m5-quartic-spline", [[80, 400]], 70.0,
                                                                        gresho=m5)]
    by = {c["id"]: c for c in DA.claims(_da(entries), [], {})}
    d = by["da-quartic-converges"]
    assert d["verdict"] == "reproduced"
    assert d["evidence"]["numbers"]["ratio"] == pytest.approx(2.5, rel=1e-9)
    assert d["evidence"]["numbers"]["order"]["m5-quartic-spline"] == pytest.approx(1.2, abs=1e-9)
    assert by["da-more-neighbours"]["verdict"] == "reproduced"  # 0.15/0.099 and 0.058/0.057: no gain from 60 to 120
    # cost: t ~ N^0.5 is sub-linear, t ~ N is not
    cost = {"b-spline": [{"neighbours": n, "cpu_s_per_step": 1e-3 * n ** 0.5} for n in (30, 60, 120, 240)],
            "m5-quartic-spline": [{"neighbours": n, "cpu_s_per_step": 1e-4 * n} for n in (30, 60, 120, 240)]}
    e = DA.claim_e(_da(entries), cost)
    assert e["verdict"] == "partly" and e["evidence"]["numbers"]["slope"]["b-spline"] == pytest.approx(0.5)
    assert DA.claim_e(_da(entries), {"b-spline": cost["b-spline"]})["verdict"] == "reproduced"


def test_levels_are_exclusive_and_checked(tmp_path, capsys):
    assert main(["report", "b-spline", "--quick", "--full", "--out", str(tmp_path / "r")]) == 2
    assert "error:" in capsys.readouterr().err
    with pytest.raises(Exception, match="dehnen_aly must be one of quick, full"):
        make_report([catalogue.get("b-spline")], [], tmp_path / "s", pdf=False, figures=False, dehnen_aly="fast")


def test_results_are_cached_by_their_key_and_verified(tmp_path, monkeypatch):
    """A job's deterministic entry is read back only under its own key; the cost is never cached."""
    monkeypatch.setattr(DA, "_cache_path", lambda key: tmp_path / f"{abs(hash(key)) % 97}.json")
    monkeypatch.setattr(DA, "RELATION_GRID", {"quick": (30.0, 60.0), "full": (30.0, 60.0)})
    monkeypatch.setattr(DA, "LATTICES", ("sc",))
    job = (catalogue.get("wendland-c2-3d"), "quick", False, False, False)
    first, cost, _ = DA.kernel_task(job)
    assert cost is None and first["relation"]["sc"]["pairs"] == [False, False] and not first["errors"]

    def boom(job):
        raise AssertionError("computed again")

    monkeypatch.setattr(DA, "_compute", boom)
    assert DA.kernel_task(job)[0] == first  # read back
    path = DA._cache_path(DA.cache_key(job))
    stored = json.loads(path.read_text())
    path.write_text(json.dumps({**stored, "key": stored["key"] + "x"}))  # another job's file
    with pytest.raises(AssertionError, match="computed again"):
        DA.kernel_task(job)
    monkeypatch.setenv(DA.CACHE_ENV, "0")
    path.write_text(json.dumps(stored))
    with pytest.raises(AssertionError, match="computed again"):  # the opt-out
        DA.kernel_task(job)
