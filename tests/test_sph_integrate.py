"""The per-step stability checks of sph.solver.integrate: made-up arrays; the ghost-crossing check in a run."""

import math

import numpy as np
import pytest

from sph.run import run_shocktube
from sph.solver.integrate import REASONS, check_parallel, check_serial, crossed


def _state(n=12):
    x = np.linspace(-1.0, 1.0, n)
    return x, np.zeros(n), np.full(n, 2.5), np.ones(n)


@pytest.mark.parametrize("check", [check_serial, check_parallel])
@pytest.mark.parametrize(("field", "value", "reason"), [
    ("x", math.nan, "non-finite position"), ("v", math.inf, "non-finite velocity"),
    ("e", -math.inf, "non-finite energy"), ("rho", math.nan, "non-finite density"),
    ("rho", 0.0, "density <= 0"), ("rho", -1e-300, "density <= 0"), ("e", 0.0, "energy <= 0"),
    ("e", -2.0, "energy <= 0"),
])
def test_each_defect_is_reported_with_its_particle(check, field, value, reason):
    x, v, e, rho = _state()
    arrays = {"x": x, "v": v, "e": e, "rho": rho}
    assert check(x, v, e, rho, 2, 10) == (-1, 0)
    arrays[field][7] = value
    index, code = check(x, v, e, rho, 2, 10)
    assert (index, REASONS[code]) == (7, reason)


@pytest.mark.parametrize("check", [check_serial, check_parallel])
def test_the_first_failing_real_particle_is_reported_and_ghosts_are_not_checked(check):
    x, v, e, rho = _state()
    e[1] = e[11] = math.nan  # ghosts (outside [2, 10)) are never checked
    assert check(x, v, e, rho, 2, 10) == (-1, 0)
    rho[8], v[4] = -1.0, math.nan
    assert check(x, v, e, rho, 2, 10) == (4, 2)


def test_crossing_the_boundary_ghosts():
    x = np.linspace(-1.0, 1.0, 12)  # ghosts [0, 2) and [10, 12)
    assert crossed(x, 2, 10) == (-1, 0)
    left = x.copy()
    left[2] = left[1]  # reaching the innermost ghost counts
    assert crossed(left, 2, 10) == (2, 7) and REASONS[7] == "a particle crossed the boundary ghosts"
    right = x.copy()
    right[9] = right[10] + 1e-9
    assert crossed(right, 2, 10) == (9, 7)
    assert crossed(left, 0, 12) == (-1, 0)  # --boundary none: no ghosts, no check


def test_quadric_2_pushes_an_end_particle_through_the_ghosts_one_step_after_the_paper_end():
    """Measured: the paper scene to t = 0.15 is stable; at step 51 particle 1 has passed the left ghosts."""
    s = run_shocktube("quadric-2", steps=60).to_json()
    assert s["status"] == "unstable"
    f = s["failure"]
    assert f["reason"] == "a particle crossed the boundary ghosts" and (f["particle"] < 5 or f["particle"] >= 395)
    assert 50 < f["step"] <= 60 and f["time"] == pytest.approx(0.003 * f["step"])
    assert run_shocktube("quadric-2").status == "ok"
    assert run_shocktube("quadric-2", steps=60, boundary="none").status == "ok"  # free ends: nothing to cross
