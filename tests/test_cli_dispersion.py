"""``kernelsym dispersion``: pinned JSON keys, unstable alpha ranges, one-line errors with exit code 2."""

import json
import math

import pytest

from kernelsym.cli.common import dispatch


def run(argv, capsys):
    code = dispatch("kernelsym", {"dispersion": "kernelsym.cli.dispersion"}, ["dispersion", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_json_pinned_keys_one_alpha(capsys):
    code, out, err = run(["b-spline", "quadric-2", "--alpha", "1.3", "--json", "-"], capsys)
    assert code == 0 and err == ""
    data = json.loads(out)
    assert data["dim"] == 1 and data["gamma"] == 1.4 and data["alphas"] == [1.3]
    spline, quadric = data["results"]
    assert {"kernel", "dim", "alpha", "gamma", "k_d", "ratio", "min_ratio", "k_d_at_min", "stable"} <= set(spline)
    assert spline["kernel"] == "b-spline" and spline["stable"] is True and quadric["stable"] is False
    assert spline["k_d"][0] == math.pi / 256 and spline["k_d"][-1] == math.pi and len(spline["ratio"]) == 256
    assert "transverse" not in spline and "unstable_alpha" not in data


def test_alpha_range_gives_unstable_intervals_3d(capsys):
    code, out, _ = run(["b-spline", "wendland-c2-3d", "--dim", "3", "--alpha-range", "1.6:2.0:0.1", "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    assert data["alphas"] == [1.6, 1.7, 1.8, 1.9, 2.0]
    assert data["unstable_alpha"] == {"b-spline": [[1.8, 2.0]], "wendland-c2-3d": []}
    [[start, end]] = data["unstable_alpha_refined"]["b-spline"]
    assert 1.7 < start < 1.8 and end == 2.0 and data["unstable_alpha_refined"]["wendland-c2-3d"] == []
    assert all("transverse" in r and len(r["transverse"]) == 256 for r in data["results"])


def test_table_and_json_file(capsys, tmp_path):
    path = tmp_path / "d.json"
    code, out, _ = run(["thrice", "--json", str(path)], capsys)
    assert code == 0 and "thrice" in out and "NO" in out
    assert json.loads(path.read_text())["results"][0]["alpha"] == 1.3


def test_w_second_derivative_singular_only_where_a_point_sits(capsys):
    """(2 - q)^(3/2): w'' diverges at the edge; at alpha = 1.3 no lattice point is there (q = 1/1.3, 2/1.3)."""
    code, out, _ = run(["--expr", "Piecewise(((2-q)**(3/2), q<2), (0, True))", "--support", "2", "--json"], capsys)
    assert code == 0 and json.loads(out)["results"][0]["stable"] is True


def test_deterministic_json(capsys):
    first = run(["cosine", "--dim", "2", "--direction", "1,1", "--json"], capsys)[1]
    assert first == run(["cosine", "--dim", "2", "--direction", "1,1", "--json"], capsys)[1]


@pytest.mark.parametrize("argv,needle", [
    (["b-spline", "--alpha", "0"], "alpha = h/d must be positive"),
    (["b-spline", "--alpha", "-1"], "alpha"),
    (["b-spline", "--alpha", "x"], "--alpha"),
    (["b-spline", "--alpha-range", "1:0:0.1"], "A <= B"),
    (["b-spline", "--alpha-range", "1:2"], "A:B:STEP"),
    (["b-spline", "--gamma", "1"], "> 1"),
    (["b-spline", "--direction", "1,0"], "--dim 2 or 3"),
    (["b-spline", "--dim", "2", "--direction", "1"], "2 numbers"),
    (["gaussian", "--dim", "3", "--alpha", "5"], "too far"),
    (["--expr", "1/(1+q**2)**2", "--support", "inf", "--dim", "3"], "decays too slowly"),
    (["b-spline", "--json", "/nonexistent-folder/x.json"], "does not exist"),
    (["--expr", "Piecewise(((2-q)**(3/2), q<2), (0, True))", "--support", "2", "--alpha", "1"], "no left limit"),
    ([], "name a kernel"),
])
def test_bad_input_is_one_error_line(argv, needle, capsys):
    code, out, err = run(argv, capsys)
    assert code == 2 and out == ""
    assert err.startswith("error: ") and err.count("\n") == 1 and needle in err, err
