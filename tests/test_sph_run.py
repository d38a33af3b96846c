"""run_shocktube on the paper scene: accuracy, conservation, stability detection, the API."""

import math
import pickle
from concurrent.futures import ProcessPoolExecutor
from functools import cache
from multiprocessing import get_context

import numpy as np
import pytest

from kernelsym import catalogue
from kernelsym.cli.common import dumps
from kernelsym.errors import KernelError
from kernelsym.kernel import Kernel
from kernelsym.numeric.codegen import numeric
from sph.exact import norms
from sph.exact.riemann import sample_profile
from sph.run import run_shocktube
from sph.solver.truncation import cut_radius, lost_mass

PINNED = ["kernel", "particles", "h", "dt", "steps", "t_end", "courant", "status", "failure", "errors",
          "shock_position", "exact", "conservation", "timing"]


@cache
def run(**options):
    return run_shocktube("b-spline", **options)


def test_paper_scene_accuracy_b_spline():
    s = run().to_json()
    assert s["status"] == "ok" and s["failure"] is None
    assert (s["particles"], s["steps"], s["h"], s["dt"]) == (400, 50, 0.015, 0.003)
    assert s["t_end"] == pytest.approx(0.15)
    assert s["errors"]["density"]["L1"] <= 1.0e-2  # target; measured 9.86e-3
    assert s["errors"]["density"]["L2"] >= s["errors"]["density"]["L1"]
    assert s["errors"]["density"]["Linf"] >= s["errors"]["density"]["L2"]
    # the shock sits within one right-side particle spacing of the exact x = s t
    assert abs(s["shock_position"] - s["exact"]["shock_position"]) < 0.0075
    assert s["courant"] == pytest.approx(math.sqrt(1.4) * 0.003 / 0.015)


def test_json_layout_is_pinned_and_finite():
    s = run().to_json()
    assert list(s)[: len(PINNED)] == PINNED
    assert set(s["errors"]) == {"density", "pressure", "velocity", "energy"}
    assert all(set(v) == {"L1", "L2", "Linf"} for v in s["errors"].values())
    assert set(s["exact"]) == {"p_star", "u_star", "rho_star_left", "rho_star_right", "shock_speed",
                               "shock_position"}
    assert set(s["conservation"]) == {"mass", "momentum", "energy"}
    assert {"compile_s", "run_s", "pairs", "ns_per_pair"} <= set(s["timing"])
    dumps(s)  # raises on NaN or infinity


def test_norms_use_the_exact_riemann_solution():
    r = run()
    sol = r.solution
    assert r.to_json()["exact"]["p_star"] == pytest.approx(sol.p_star, rel=1e-15)
    exact = sample_profile(sol, r.x, 0.15)
    zero = norms.error_norms(r.x, exact, sol, 0.15)
    assert all(v == {"L1": 0.0, "L2": 0.0, "Linf": 0.0} for v in zero.values())
    inside = (r.x >= -0.4) & (r.x <= 0.4)
    assert r.to_json()["errors"]["density"]["L1"] == pytest.approx(np.mean(np.abs(r.rho - exact["density"])[inside]))
    # on the exact profile, the shock is found within the sampling spacing
    xs = np.linspace(-0.6, 0.6, 12001)
    found = norms.shock_position(xs, sample_profile(sol, xs, 0.15)["pressure"], sol)
    assert abs(found - sol.shock_speed * 0.15) <= 1e-4


def test_mass_and_momentum_are_conserved():
    for boundary in ("ghost", "none"):
        c = run(boundary=boundary).to_json()["conservation"]
        assert c["mass"] == 0.0
        # pairwise antisymmetric forces; with ghosts, counting the impulse the fixed ghosts absorb
        assert abs(c["momentum"]) < 1e-14, boundary
    # the ghosts do push: the impulse of the end walls is (p_L - p_R) t, as in the exact solution
    r = run()
    total = float(np.sum(0.001875 * r.v))
    assert total == pytest.approx((1.0 - 0.1795) * 0.15, rel=1e-2)


def test_energy_error_is_second_order():
    """Free ends (no ghosts): relative energy change at dt and dt/2, t = 0.15.

    Measured: 4.2e-5 (dt = 0.003), 1.6e-5, 4.9e-6, 1.3e-6 (dt = 0.000375): ratio -> 4.
    """
    coarse = run(boundary="none", dt=0.00075).to_json()["conservation"]["energy"]
    fine = run(boundary="none", dt=0.000375).to_json()["conservation"]["energy"]
    assert abs(run(boundary="none").to_json()["conservation"]["energy"]) < 1e-4
    assert 3.3 < coarse / fine < 4.7


def test_expression_kernel_runs_exactly_like_the_catalogue_b_spline():
    user = Kernel.from_expression("Piecewise((2/3 - q**2 + q**3/2, q < 1), ((2-q)**3/6, q < 2), (0, True))", 2)
    a, b = run_shocktube(user, steps=10), run_shocktube("b-spline", steps=10)
    for name in ("x", "rho", "v", "p", "e"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.to_json()["errors"] == b.to_json()["errors"]


def test_a_too_large_time_step_is_reported_unstable():
    s = run(dt=0.05, steps=20).to_json()
    assert s["status"] == "unstable"
    f = s["failure"]
    assert set(f) == {"step", "time", "particle", "reason"}
    assert 1 <= f["step"] <= 20 and f["time"] == pytest.approx(f["step"] * 0.05)
    assert 0 <= f["particle"] < 400 and f["reason"]
    assert s["errors"]["density"]["L1"] is None and s["shock_position"] is None
    assert s["conservation"]["energy"] is None
    dumps(s)


@pytest.mark.parametrize("bad", [{"steps": 0}, {"dt": 0.0}, {"particles": 12}, {"visc_alpha": -1.0},
                                 {"backend": "gpu"}, {"cutoff": 0.0}, {"threads": 0},
                                 {"window": (0.4, -0.4)}, {"window": (0.0,)}])
def test_bad_parameters_raise_kernel_errors(bad):
    with pytest.raises(KernelError):
        run_shocktube("b-spline", **bad)


def test_unknown_kernel_id():
    with pytest.raises(KernelError, match="unknown kernel"):
        run_shocktube("no-such-kernel")


def test_gaussian_truncation():
    nk = numeric(catalogue.get("gaussian"), 1)
    assert cut_radius(nk) == 3.0 and cut_radius(nk, 4.0) == 4.0
    assert lost_mass(nk, 3.0) == pytest.approx(math.erfc(3.0), rel=1e-10)
    assert lost_mass(nk, 2.0) == pytest.approx(math.erfc(2.0), rel=1e-10)
    spline = numeric(catalogue.get("b-spline"), 1)
    assert cut_radius(spline) == 2.0 and cut_radius(spline, 5.0) == 2.0 and lost_mass(spline, 2.0) == 0.0
    # b-spline: 1 - 2 int_0^1 w = 1 - 2 (2/3 - 1/3 + 1/8) = 1/12
    assert lost_mass(spline, 1.0) == pytest.approx(1 / 12, rel=1e-13)


def _worker(kernel):
    r = run_shocktube(kernel, steps=3)
    return r.to_json()["errors"], r.rho


def test_run_is_usable_from_a_worker_process():
    kernel = catalogue.get("b-spline")
    assert pickle.loads(pickle.dumps(kernel)) == kernel
    with ProcessPoolExecutor(max_workers=1, mp_context=get_context("spawn")) as pool:
        errors, rho = pool.submit(_worker, kernel).result(timeout=300)
    here = run_shocktube(kernel, steps=3)
    assert errors == here.to_json()["errors"] and np.array_equal(rho, here.rho)
    assert pickle.loads(pickle.dumps(here)).to_json() == here.to_json()
