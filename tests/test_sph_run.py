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
    assert all(set(v) == {"L1", "L2", "Linf", "L1_volume"} for v in s["errors"].values())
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
    assert all(v == {"L1": 0.0, "L2": 0.0, "Linf": 0.0, "L1_volume": None} for v in zero.values())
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


def test_volume_weighted_L1_is_the_m_over_rho_mean():
    r = run()
    exact = sample_profile(r.solution, r.x, 0.15)["density"]
    inside = (r.x >= -0.4) & (r.x <= 0.4)
    vol = 0.001875 / r.rho[inside]
    by_hand = float(np.sum(vol * np.abs(r.rho[inside] - exact[inside])) / np.sum(vol))
    s = r.to_json()["errors"]["density"]
    assert s["L1_volume"] == pytest.approx(by_hand, rel=1e-13)
    assert s["L1_volume"] != pytest.approx(s["L1"], rel=1e-2)  # measured 1.114e-2 against 9.858e-3


def test_density_L1_by_region_adds_up_and_follows_the_waves():
    r = run()
    s = r.to_json()
    regions = s["regions"]["density"]
    assert list(regions) == ["left_state", "rarefaction", "plateau_contact", "shock", "right_state"]
    assert sum(v["L1"] for v in regions.values()) == pytest.approx(s["errors"]["density"]["L1"], rel=1e-12)
    assert sum(v["count"] for v in regions.values()) == int(np.sum((r.x >= -0.4) & (r.x <= 0.4)))
    sol, h = r.solution, 0.015
    assert regions["rarefaction"]["lo"] == pytest.approx(sol.head_left * 0.15)
    assert regions["rarefaction"]["hi"] == pytest.approx(sol.tail_left * 0.15)
    assert regions["shock"]["lo"] == pytest.approx(sol.shock_speed * 0.15 - 3 * h)
    assert regions["shock"]["hi"] == pytest.approx(sol.shock_speed * 0.15 + 3 * h)


def _exact_M0(w, alpha):
    """M(0, alpha) = (1/alpha) sum_k w(|k|/alpha), in exact fractions (independent of the lattice code)."""
    from fractions import Fraction

    alpha = Fraction(alpha)
    total, k = w(Fraction(0)), 1
    while Fraction(k) / alpha < 2:
        total += 2 * w(Fraction(k) / alpha)
        k += 1
    return total / alpha


def test_scene_criteria_of_quadric_1_are_exact():
    """Quadric 1, w = 3 (2 - q)^2 / 16: M(0, 2) = 33/32 (right, h/d = 2) and M(0, 8) = 513/512 (left, h/d = 8)."""
    from fractions import Fraction

    quadric = lambda q: Fraction(3, 16) * (2 - q) ** 2  # noqa: E731
    assert _exact_M0(quadric, 2) == Fraction(33, 32) and _exact_M0(quadric, 8) == Fraction(513, 512)
    s = run_shocktube("quadric-1", threads=1).to_json()
    sc = s["scene_criteria"]
    assert sc["left"]["alpha"] == pytest.approx(8.0, rel=1e-14)
    assert sc["right"]["alpha"] == pytest.approx(2.0, rel=1e-14)
    assert sc["right"]["M"] == pytest.approx(33 / 32, rel=1e-14)
    assert sc["left"]["M"] == pytest.approx(513 / 512, rel=1e-14)
    # N is worst at u = 0: w'(0+)/alpha = -(3/4)/alpha (criterion 2 fails)
    assert sc["right"]["N"] == pytest.approx(-0.375, rel=1e-13) and sc["right"]["N_u"] == 0.0
    # the undisturbed right state sits high by about M(0, 2) - 1 = 3.1 % (measured 3.3 %)
    right = s["evidence"]["undisturbed"]["right"]
    assert 0.025 < right["density_error"] < 0.04
    b = run().to_json()["scene_criteria"]  # the B-spline is a partition of unity at integer alpha
    assert abs(b["left"]["M"] - 1) < 1e-14 and abs(b["right"]["M"] - 1) < 1e-14


def test_gas_at_rest_separates_quadric_2_from_the_b_spline():
    """Evidence independent of dt: velocity noise where the exact gas is at rest, energy error, undisturbed states.

    Measured at the scene's dt: B-spline rms 8.8e-4, energy -1.8e-6; Quadric 2 rms 0.22, energy +1.3e-2, right -20 %.
    """
    b = run().to_json()["evidence"]
    q2 = run_shocktube("quadric-2", threads=1).to_json()["evidence"]
    assert b["velocity_rms_at_rest"] < 2e-3 and abs(b["energy_error"]) < 1e-5
    assert q2["velocity_rms_at_rest"] > 50 * b["velocity_rms_at_rest"]
    assert abs(q2["energy_error"]) > 1000 * abs(b["energy_error"])
    assert q2["undisturbed"]["right"]["density_error"] < -0.1
    assert abs(b["undisturbed"]["left"]["density_error"]) < 1e-3


def test_liu_placement_b_spline_against_a_hand_built_reference_run():
    """--placement liu: left at -0.6 + i d_L (i = 0..319), right at i d_R (i = 1..80).

    The density L1 of the numba run equals the all-pairs reference backend's (another implementation of the
    same equations) and differs from the cell-centred layout's (measured 9.564e-3 against 9.858e-3).
    """
    from sph.scenes import shocktube as scene

    params = scene.scaled({"placement": "liu"})
    p = scene.init_particles(params, cut=2.0)
    xs = p.x[p.real]
    assert np.allclose(xs[:320], -0.6 + 0.001875 * np.arange(320), rtol=0, atol=1e-15)
    assert np.allclose(xs[320:], 0.0075 * np.arange(1, 81), rtol=0, atol=1e-15)
    fast = run(placement="liu").to_json()["errors"]["density"]["L1"]
    slow = run_shocktube("b-spline", placement="liu", backend="reference").to_json()["errors"]["density"]["L1"]
    assert fast == pytest.approx(slow, rel=1e-10)
    assert fast == pytest.approx(9.564e-3, abs=5e-6)
    assert abs(fast - run().to_json()["errors"]["density"]["L1"]) > 2e-4
