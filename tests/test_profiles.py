"""`sph shocktube --profiles FILE.csv|.npz`: x, rho, v, p, e per particle and the exact solution at t_end."""

from __future__ import annotations

import numpy as np

from sph.cli import main
from sph.exact.profiles import COLUMNS
from sph.exact.riemann import sample_profile
from sph.run import run_shocktube


def test_csv_and_npz_hold_the_particles_and_the_exact_solution(tmp_path, capsys):
    csv, npz = tmp_path / "p.csv", tmp_path / "p.npz"
    assert main(["shocktube", "--steps", "10", "--profiles", str(csv), "--quiet"]) == 0
    assert main(["shocktube", "--steps", "10", "--profiles", str(npz), "--quiet"]) == 0
    capsys.readouterr()
    lines = csv.read_text().splitlines()
    assert lines[0].startswith("# sph shocktube profiles: kernel b-spline, t = 0.03") and lines[1] == ",".join(COLUMNS)
    table = np.loadtxt(csv, delimiter=",", skiprows=2)
    assert table.shape == (400, len(COLUMNS))
    data = np.load(npz)
    result = run_shocktube("b-spline", steps=10)
    for i, name in enumerate(COLUMNS[:5]):
        expected = getattr(result, {"x": "x", "rho": "rho", "v": "v", "p": "p", "e": "e"}[name])
        assert np.array_equal(data[name], expected) and np.array_equal(table[:, i], expected)  # repr round-trips
    exact = sample_profile(result.solution, result.x, 0.03)
    pairs = (("rho_exact", "density"), ("v_exact", "velocity"), ("p_exact", "pressure"), ("e_exact", "energy"))
    for name, key in pairs:
        assert np.array_equal(data[name], exact[key])
    assert data["t"].shape == () and float(data["t"]) == result.summary["t_end"] and str(data["kernel"]) == "b-spline"


def test_npz_is_byte_identical_from_run_to_run(tmp_path, capsys):
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    for path in (a, b):
        assert main(["shocktube", "--steps", "3", "--profiles", str(path), "--quiet"]) == 0
    assert a.read_bytes() == b.read_bytes()
