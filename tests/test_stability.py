"""The Courant scan: the time step of C, unstable runs as results, the edge against single runs, the CLI."""

from __future__ import annotations

import json
import math

import pytest

from sph.run import run_shocktube
from sph.studies import stability


def test_time_step_of_a_courant_number():
    assert stability.c_max() == pytest.approx(math.sqrt(1.4), abs=1e-15)  # the left state: gamma p / rho = 1.4
    dt, steps = stability.time_step(0.5)
    assert dt == pytest.approx(0.5 * 0.015 / math.sqrt(1.4), rel=1e-15)
    assert steps == round(0.15 / dt) == 24
    dt, _ = stability.time_step(0.5, particles=800)
    assert dt == pytest.approx(0.5 * 0.0075 / math.sqrt(1.4), rel=1e-15)


def test_a_courant_number_well_above_the_edge_is_detected_unstable():
    run = stability.courant_run("b-spline", 1.2)
    assert run["status"] == "unstable"
    assert run["L1_density"] is None
    f = run["failure"]
    assert set(f) == {"step", "time", "particle", "reason"}
    assert 1 <= f["step"] <= run["steps"] and 0 <= f["particle"] < 400 and f["reason"]


def test_the_bisected_edge_agrees_with_single_runs_on_both_sides():
    # measured on the full grid, tol 0.01: b-spline max stable C = 0.44375, first unstable 0.45
    s = stability.scan("b-spline", grid=(0.2, 0.6), tol=0.05)
    lo, hi = s["max_stable_courant"], s["first_unstable_courant"]
    assert 0.2 <= lo < hi <= 0.6 and hi - lo <= 0.05
    assert s["bisection"][0]["courant"] == 0.4  # the midpoint of the grid bracket [0.2, 0.6]
    for courant, status in ((lo, "ok"), (hi, "unstable")):
        dt, steps = stability.time_step(courant)
        assert run_shocktube("b-spline", dt=dt, steps=steps).status == status
    assert s["failure"] is not None


def test_no_stable_value_and_no_unstable_value_are_reported_as_none():
    never = stability.scan("double-b-spline", grid=(0.05, 0.1))
    assert never["max_stable_courant"] is None and never["first_unstable_courant"] == 0.05
    assert never["failure"]["reason"] and never["bisection"] == []
    always = stability.scan("b-spline", grid=(0.05, 0.1))
    assert always["max_stable_courant"] == 0.1 and always["first_unstable_courant"] is None
    assert always["failure"] is None


def test_kernel_facts_fourier_sign_and_criterion_2():
    q1 = stability.kernel_facts("quadric-1")
    assert q1["criterion2"] == {"dw0": pytest.approx(-0.75, abs=1e-14), "satisfied": False}  # Table 1: -0.75
    assert stability.kernel_facts("b-spline")["criterion2"] == {"dw0": 0.0, "satisfied": True}
    assert stability.kernel_facts("double-b-spline")["fourier"]["nonnegative"] is False
    assert stability.kernel_facts("b-spline")["fourier"]["nonnegative"] is True


def test_cli_stability_json_keys(tmp_path, capsys):
    from sph.cli import main

    code = main(["stability", "--kernels", "double-b-spline", "--json", "-", "--out", str(tmp_path)])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    (row,) = data["kernels"]
    assert list(row)[:4] == ["kernel", "max_stable_courant", "first_unstable_courant", "failure"]
    assert row["kernel"] == "double-b-spline" and row["max_stable_courant"] is None
    assert row["first_unstable_courant"] == 0.05 and row["failure"]["step"] >= 1
    assert {"fourier", "criterion2"} <= set(row)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["stability.json", "stability.png"]


def _fake_runs(monkeypatch, stable):
    """Replace the solver by ``stable(C)``: the scan's logic on exact, made-up stability sets."""
    def fake(kernel, courant, dt, steps, particles, placement="cell"):
        ok = stable(courant)
        failure = None if ok else {"step": 1, "time": dt, "particle": 0, "reason": "energy <= 0"}
        return {"courant": courant, "dt": dt, "steps": steps, "status": "ok" if ok else "unstable",
                "failure": failure, "L1_density": 0.01 if ok else None}

    monkeypatch.setattr(stability, "_run", fake)


def test_a_stable_set_of_two_intervals_is_flagged(monkeypatch):
    _fake_runs(monkeypatch, lambda c: c <= 0.25 or 0.35 <= c <= 0.45)
    s = stability.scan("b-spline", grid=(0.1, 0.2, 0.3, 0.4, 0.5), tol=0.01)
    # bisection of [0.2, 0.3]: 0.25 stable, 0.275, 0.2625, 0.25625 unstable
    assert [r["courant"] for r in s["bisection"]] == [0.25, 0.275, 0.2625, 0.25625]
    assert (s["max_stable_courant"], s["first_unstable_courant"]) == (0.25, 0.25625)
    assert s["stable_above_edge"] == [0.4] and s["one_stable_interval"] is False
    assert s["scene_run"]["courant"] == pytest.approx(math.sqrt(1.4) * 0.003 / 0.015, rel=1e-15)
    # one interval: nothing flagged
    _fake_runs(monkeypatch, lambda c: c <= 0.25)
    s = stability.scan("b-spline", grid=(0.1, 0.2, 0.3, 0.4, 0.5), tol=0.01)
    assert s["stable_above_edge"] == s["unstable_below_edge"] == [] and s["one_stable_interval"] is True
    # a hole at the scene's dt below the edge
    _fake_runs(monkeypatch, lambda c: not 0.23 < c < 0.24)
    s = stability.scan("b-spline", grid=(0.1, 0.2, 0.3))
    assert s["max_stable_courant"] == 0.3 and s["first_unstable_courant"] is None
    assert s["unstable_below_edge"] == [s["scene_run"]["courant"]] and s["one_stable_interval"] is False


def test_the_scene_dt_is_checked_and_flags_an_island(monkeypatch):
    # unstable at every grid value, stable at the scene's own dt only (0.2366 > the edge 0.05)
    _fake_runs(monkeypatch, lambda c: 0.23 < c < 0.24)
    s = stability.scan("b-spline", grid=(0.05, 0.5))
    assert s["max_stable_courant"] is None and s["first_unstable_courant"] == 0.05
    assert s["stable_above_edge"] == [s["scene_run"]["courant"]] and s["one_stable_interval"] is False
    assert (s["scene_run"]["dt"], s["scene_run"]["steps"]) == (0.003, 50)


def test_quadric_2_is_stable_at_the_paper_dt_only_and_the_table_says_so(capsys):
    """Quadric 2: unstable at C = 0.1 and 0.3 (and every grid value), stable at the paper's C = 0.2366."""
    from sph.cli import main

    s = stability.scan("quadric-2", grid=(0.1, 0.3))
    assert [r["status"] for r in s["scan"]] == ["unstable", "unstable"]
    assert s["scene_run"]["status"] == "ok" and s["one_stable_interval"] is False
    assert s["stable_above_edge"] == [pytest.approx(0.23664319132398465, rel=1e-15)]
    # the scene run is exactly the run of 'sph shocktube --kernel quadric-2'
    assert s["scene_run"]["L1_density"] == run_shocktube("quadric-2").to_json()["errors"]["density"]["L1"]
    assert main(["stability", "--kernels", "quadric-2,b-spline"]) == 0
    lines = capsys.readouterr().out.splitlines()
    q2 = next(line for line in lines if line.startswith("quadric-2"))
    b = next(line for line in lines if line.startswith("b-spline"))
    assert " - *" in q2 and "0.2366" in q2 and "*" not in b
    assert any(line.startswith("* stable above its first unstable C") for line in lines)


def test_the_placement_reaches_every_run(monkeypatch):
    seen = []

    def fake(kernel, courant, dt, steps, particles, placement="cell"):
        seen.append(placement)
        return {"courant": courant, "dt": dt, "steps": steps, "status": "ok", "failure": None, "L1_density": 0.01}

    monkeypatch.setattr(stability, "_run", fake)
    data = stability.stability(["b-spline"], grid=(0.1, 0.2), placement="liu")
    assert data["placement"] == "liu" and seen and set(seen) == {"liu"}
