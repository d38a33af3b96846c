"""Tests for the exact Riemann solver in :mod:`sph.exact.riemann` (Toro ch. 4)."""

import numpy as np
import pytest

from sph.exact.riemann import (
    ConvergenceError,
    State,
    VacuumError,
    pressure_function,
    sample,
    sample_profile,
    solve,
)

GAMMA = 1.4
SOD = (State(1.0, 0.0, 1.0), State(0.125, 0.0, 0.1))
PAPER = (State(1.0, 0.0, 1.0), State(0.25, 0.0, 0.1795))

# Toro Table 4.2 (initial data) and Table 4.3 (exact p*, u*, rho*L, rho*R).
# Tolerances are relative, matched to the digits Toro prints.
TORO = {
    "test1": ((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), (0.30313, 0.92745, 0.42632, 0.26557)),
    "test2": ((1.0, -2.0, 0.4), (1.0, 2.0, 0.4), (0.00189, 0.0, 0.02185, 0.02185)),
    "test3": ((1.0, 0.0, 1000.0), (1.0, 0.0, 0.01), (460.894, 19.5975, 0.57506, 5.99924)),
    "test4": ((1.0, 0.0, 0.01), (1.0, 0.0, 100.0), (46.0950, -6.19633, 5.99242, 0.57511)),
    "test5": (
        (5.99924, 19.5975, 460.894),
        (5.99242, -6.19633, 46.0950),
        (1691.64, 8.68975, 14.2823, 31.0426),
    ),
}
TORO_WAVES = {
    "test1": ("rarefaction", "shock"),
    "test2": ("rarefaction", "rarefaction"),
    "test3": ("rarefaction", "shock"),
    "test4": ("shock", "rarefaction"),
    "test5": ("shock", "shock"),
}
CASES = [(State(*lft), State(*rgt)) for lft, rgt, _ in TORO.values()] + [PAPER]


@pytest.mark.parametrize("name", sorted(TORO))
def test_toro_star_states(name):
    lft, rgt, (p, u, rl, rr) = TORO[name]
    sol = solve(State(*lft), State(*rgt), GAMMA)
    rel = 3e-3 if name == "test2" else 2e-5  # test 2: p* printed to 3 digits
    assert sol.p_star == pytest.approx(p, rel=rel)
    assert sol.u_star == pytest.approx(u, rel=2e-5, abs=1e-12)
    assert sol.rho_star_left == pytest.approx(rl, rel=rel)
    assert sol.rho_star_right == pytest.approx(rr, rel=rel)
    assert (sol.wave_left, sol.wave_right) == TORO_WAVES[name]


def test_sod_absolute_values_and_shock_speed():
    sol = solve(*SOD)
    assert abs(sol.p_star - 0.30313) < 1e-5
    assert abs(sol.u_star - 0.92745) < 1e-5
    assert abs(sol.rho_star_left - 0.42632) < 1e-5
    assert abs(sol.rho_star_right - 0.26557) < 1e-5
    assert abs(sol.shock_speed - 1.75216) < 1e-4
    assert sol.head_right == sol.tail_right == sol.shock_speed
    assert sol.head_left == pytest.approx(-np.sqrt(1.4))  # uL - aL


def test_shock_speed_convenience():
    assert solve(*[State(*s) for s in TORO["test2"][:2]]).shock_speed is None
    t4 = solve(*[State(*s) for s in TORO["test4"][:2]])
    assert t4.shock_speed == t4.head_left < 0.0
    t5 = solve(*[State(*s) for s in TORO["test5"][:2]])
    assert t5.shock_speed == t5.head_right > t5.head_left


@pytest.mark.parametrize("left,right", CASES)
def test_star_pressure_solves_pressure_equation(left, right):
    sol = solve(left, right)
    fl, _ = pressure_function(sol.p_star, left, GAMMA)
    fr, _ = pressure_function(sol.p_star, right, GAMMA)
    scale = max(abs(fl), abs(fr), abs(right.u - left.u), 1.0)
    assert abs(fl + fr + right.u - left.u) <= 1e-12 * scale  # Toro (4.5)
    # u* = uL - fL(p*) = uR + fR(p*), Toro (4.9)
    assert sol.u_star == pytest.approx(left.u - fl, rel=1e-12, abs=1e-12)
    assert sol.u_star == pytest.approx(right.u + fr, rel=1e-12, abs=1e-12)


def test_pressure_function_derivative_matches_finite_difference():
    s = State(0.8, 0.3, 0.5)
    for p in (0.05, 0.3, 0.9, 4.0):
        h = 1e-6 * p
        fd = (pressure_function(p + h, s, GAMMA)[0] - pressure_function(p - h, s, GAMMA)[0]) / (2 * h)
        assert pressure_function(p, s, GAMMA)[1] == pytest.approx(fd, rel=1e-7)


def _shock_sides(sol):
    lft, rgt = sol.left, sol.right
    if sol.wave_left == "shock":
        yield sol.head_left, lft, State(sol.rho_star_left, sol.u_star, sol.p_star)
    if sol.wave_right == "shock":
        yield sol.head_right, State(sol.rho_star_right, sol.u_star, sol.p_star), rgt


@pytest.mark.parametrize("left,right", CASES)
def test_rankine_hugoniot_across_shocks(left, right):
    sol = solve(left, right)
    g = sol.gamma
    for speed, a, b in _shock_sides(sol):
        va, vb = a.u - speed, b.u - speed  # velocities in the shock frame
        mass = (a.rho * va, b.rho * vb)
        mom = (a.rho * va**2 + a.p, b.rho * vb**2 + b.p)
        ha = g / (g - 1) * a.p / a.rho + 0.5 * va**2  # total enthalpy
        hb = g / (g - 1) * b.p / b.rho + 0.5 * vb**2
        assert mass[0] == pytest.approx(mass[1], rel=1e-10)
        assert mom[0] == pytest.approx(mom[1], rel=1e-10)
        assert ha == pytest.approx(hb, rel=1e-10)


@pytest.mark.parametrize("left,right", CASES)
def test_mirror_symmetry(left, right):
    sol = solve(left, right)
    mir = solve(State(right.rho, -right.u, right.p), State(left.rho, -left.u, left.p))
    assert mir.p_star == pytest.approx(sol.p_star, rel=1e-12)
    assert mir.u_star == pytest.approx(-sol.u_star, rel=1e-12, abs=1e-12)
    assert mir.rho_star_left == pytest.approx(sol.rho_star_right, rel=1e-12)
    assert (mir.wave_left, mir.wave_right) == (sol.wave_right, sol.wave_left)
    assert mir.head_left == pytest.approx(-sol.head_right, rel=1e-12)
    xi = np.linspace(-3.0, 3.0, 401) * max(abs(sol.head_left), abs(sol.head_right))
    rho, u, p = sample(sol, xi)
    rho_m, u_m, p_m = sample(mir, -xi)
    inside = np.abs(xi - sol.u_star) > 1e-9  # the contact itself is one-sided
    np.testing.assert_allclose(rho_m[inside], rho[inside], rtol=1e-10)
    np.testing.assert_allclose(u_m, -u, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(p_m, p, rtol=1e-10)


def test_paper_scene():
    sol = solve(*PAPER)
    assert (sol.wave_left, sol.wave_right) == ("rarefaction", "shock")
    assert 0.1795 < sol.p_star < 1.0 and sol.u_star > 0.0
    t = 0.15
    assert 0.2 <= sol.shock_speed * t <= 0.3
    assert -0.2 <= sol.head_left * t < sol.tail_left * t <= 0.0
    assert sol.head_left * t == pytest.approx(-0.2, abs=0.03)
    x_c = sol.u_star * t
    x = np.array([x_c - 1e-9, x_c + 1e-9])
    prof = sample_profile(sol, x, t)
    assert prof["pressure"][0] == pytest.approx(prof["pressure"][1], rel=1e-12)
    assert prof["velocity"][0] == pytest.approx(prof["velocity"][1], rel=1e-12)
    assert prof["density"][0] == pytest.approx(sol.rho_star_left)
    assert prof["density"][1] == pytest.approx(sol.rho_star_right)
    x_s = sol.shock_speed * t
    prof = sample_profile(sol, np.array([x_s - 1e-9, x_s + 1e-9]), t)
    assert prof["pressure"][0] == sol.p_star and prof["pressure"][1] == 0.1795


@pytest.mark.parametrize("left,right", CASES)
def test_far_field_returns_initial_states_exactly(left, right):
    sol = solve(left, right)
    rho, u, p = sample(sol, np.array([-1e6, 1e6]))
    assert (rho[0], u[0], p[0]) == (left.rho, left.u, left.p)
    assert (rho[1], u[1], p[1]) == (right.rho, right.u, right.p)


@pytest.mark.parametrize("left,right", CASES)
def test_fans_are_monotone_and_continuous(left, right):
    sol = solve(left, right)
    fans = []
    if sol.wave_left == "rarefaction":
        fans.append((sol.head_left, sol.tail_left, sol.left, -1))
    if sol.wave_right == "rarefaction":
        fans.append((sol.tail_right, sol.head_right, sol.right, +1))
    for lo, hi, outer, sign in fans:
        rho, u, p = sample(sol, np.linspace(lo, hi, 201))
        # density and pressure fall towards the centre; velocity increases
        for q in (rho, p):
            assert np.all(sign * np.diff(q) >= 0.0)
        assert np.all(np.diff(u) >= 0.0)
        star = (sol.rho_star_left if sign < 0 else sol.rho_star_right, sol.u_star, sol.p_star)
        ends = [(outer.rho, outer.u, outer.p), star][::-sign]
        for k, q in enumerate((rho, u, p)):  # fan joins its neighbours continuously
            assert q[0] == pytest.approx(ends[0][k], rel=1e-10, abs=1e-12)
            assert q[-1] == pytest.approx(ends[1][k], rel=1e-10, abs=1e-12)


def test_sample_keeps_shape_and_profile_energy():
    sol = solve(*SOD)
    rho, u, p = sample(sol, 0.5)
    assert rho.shape == () and u.shape == () and p.shape == ()
    x = np.linspace(-0.5, 0.5, 12).reshape(3, 4)
    prof = sample_profile(sol, x, 0.2, x0=0.0)
    assert set(prof) == {"density", "velocity", "pressure", "energy"}
    assert prof["energy"].shape == (3, 4)
    np.testing.assert_allclose(prof["energy"], prof["pressure"] / (0.4 * prof["density"]))
    shifted = sample_profile(sol, x + 0.5, 0.2, x0=0.5)
    np.testing.assert_array_equal(shifted["density"], prof["density"])


@pytest.mark.parametrize("t", [0.0, -1.0])
def test_profile_rejects_non_positive_time(t):
    with pytest.raises(ValueError, match="t must be > 0"):
        sample_profile(solve(*SOD), np.zeros(3), t)


def test_vacuum_generation_raises():
    with pytest.raises(VacuumError, match="vacuum"):
        solve(State(1.0, -5.0, 0.4), State(1.0, 5.0, 0.4))


@pytest.mark.parametrize(
    "left,right,match",
    [
        (State(0.0, 0.0, 1.0), State(1.0, 0.0, 1.0), "left density"),
        (State(1.0, 0.0, 1.0), State(-1.0, 0.0, 1.0), "right density"),
        (State(1.0, 0.0, 0.0), State(1.0, 0.0, 1.0), "left pressure"),
        (State(1.0, 0.0, 1.0), State(1.0, 0.0, -0.1), "right pressure"),
    ],
)
def test_non_physical_states_raise(left, right, match):
    with pytest.raises(VacuumError, match=match):
        solve(left, right)


def test_bad_gamma_and_non_convergence():
    with pytest.raises(ValueError, match="gamma"):
        solve(*SOD, gamma=1.0)
    with pytest.raises(ConvergenceError, match="did not converge"):
        solve(*SOD, max_iter=1)


def test_state_is_frozen():
    sol = solve(*SOD)
    with pytest.raises(AttributeError):
        sol.p_star = 1.0  # type: ignore[misc]
    with pytest.raises(AttributeError):
        SOD[0].rho = 2.0  # type: ignore[misc]
