"""The Courant scan: the time step of C, unstable runs as results, the edge against single runs, the CLI."""

from __future__ import annotations

import json
import math

import pytest

from sph import stability
from sph.run import run_shocktube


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
