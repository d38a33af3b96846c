"""``kernelsym criteria``: the table, the pinned JSON keys, and one-line errors with exit code 2."""

import json

import pytest

from kernelsym.cli.common import dispatch

TABLE1_IDS = ["gaussian", "b-spline", "double-b-spline", "q-spline", "quadric-1", "quadric-2", "thrice",
              "quartic", "cosine", "inverse-x-2"]


def run(argv, capsys):
    code = dispatch("kernelsym", {"criteria": "kernelsym.cli.criteria"}, ["criteria", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_default_is_the_ten_table_1_kernels_ranked_by_l1(capsys):
    code, out, err = run(["--step", "0.05"], capsys)
    assert code == 0 and err == ""
    rows = [line.split() for line in out.splitlines() if line[:1].isdigit()]
    assert sorted(r[2] for r in rows) == sorted(TABLE1_IDS)
    assert [r[0] for r in rows] == [str(i) for i in range(1, 11)]
    l1 = [float(r[3]) for r in rows]
    assert l1 == sorted(l1)
    assert {rows[0][2], rows[1][2]} == {"gaussian", "q-spline"}  # the paper's best two


def test_json_pinned_keys_and_at_points(capsys):
    code, out, _ = run(["b-spline", "gaussian", "--at", "0.25,1", "--at", "0,0.8", "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    assert data["grid"] == {"step": 0.01, "m": 51, "n": 71, "dim": 1, "u_range": [0.0, 0.5],
                            "alpha_range": [0.8, 1.5], "uniform": True}
    assert [k["kernel"] for k in data["kernels"]] == ["b-spline", "gaussian"]
    spline = data["kernels"][0]
    assert {"kernel", "name", "number", "sigma_1", "normalised_for_criteria", "l1", "l2", "points", "worst_M",
            "worst_N"} <= set(spline)
    assert set(spline["worst_M"]) == {"u", "alpha", "M", "deviation"} and set(spline["worst_N"]) == {"u", "alpha", "N"}
    assert spline["number"] == 2 and spline["sigma_1"] == 1.0 and spline["normalised_for_criteria"] is False
    first = spline["points"][0]
    assert (first["u"], first["alpha"]) == (0.25, 1.0)
    assert first["M"] == pytest.approx(1.0, abs=1e-14) and first["N"] == pytest.approx(0.0, abs=1e-14)
    assert data["kernels"][1]["rank"] == 1  # the Gaussian beats the B-spline


def test_points_empty_without_at_and_json_file_with_table(capsys, tmp_path):
    path = tmp_path / "out.json"
    code, out, _ = run(["quartic", "--step", "0.1", "--json", str(path)], capsys)
    assert code == 0 and "quartic" in out and "l1" in out
    data = json.loads(path.read_text())
    assert data["kernels"][0]["points"] == [] and data["grid"]["m"] == 6 and data["grid"]["n"] == 8


def test_user_kernel_is_normalised_for_the_criteria(capsys):
    code, out, _ = run(["--expr", "Piecewise(((1-q/2)**3*(3*q/2+1), q < 2), (0, True))", "--support", "2",
                        "--name", "bare quartic", "--step", "0.1", "--json"], capsys)
    assert code == 0
    [kernel] = json.loads(out)["kernels"]
    assert kernel["normalised_for_criteria"] is True and kernel["sigma_1"] == 0.625


def test_uneven_step_says_so(capsys):
    code, out, _ = run(["thrice", "--step", "0.03"], capsys)
    assert code == 0 and "does not divide the ranges evenly" in out and "(18 x 25 points)" in out


def test_two_and_three_dimensions(capsys):
    code, out, _ = run(["gaussian", "--dim", "2", "--direction", "1,1", "--step", "0.1", "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    assert data["grid"]["dim"] == 2 and data["grid"]["direction"] == pytest.approx([2**-0.5, 2**-0.5])
    assert data["kernels"][0]["normalised_for_criteria"] is True  # sigma_2 = 1/pi


@pytest.mark.parametrize("argv", [
    ["--at", "0.1"], ["--at", "a,b"], ["--at", "0.1,0"], ["--at", "0.1,-1"], ["--at", "0.1,1,2"],
    ["--at", "nan,1"], ["--step", "0"], ["--step", "-0.01"], ["--step", "0.6"], ["--step", "x"],
    ["--step", "nan"], ["--dim", "4"], ["--direction", "1,0"], ["--dim", "2", "--direction", "0,0"],
    ["--dim", "3", "--direction", "1,0"], ["no-such-kernel"], ["--expr", "q"]])
def test_bad_input_is_one_line_error_exit_2(argv, capsys):
    code, out, err = run(argv, capsys)
    assert code == 2 and out == ""
    assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err


def test_all_in_3d_skips_the_kernel_not_normalisable_there_and_says_so(capsys):
    code, out, _ = run(["--all", "--dim", "3", "--step", "0.25", "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    assert [s["kernel"] for s in data["skipped"]] == ["super-gaussian"] and "3D is 0" in data["skipped"][0]["reason"]
    assert len(data["kernels"]) == 20 and "super-gaussian" not in {k["kernel"] for k in data["kernels"]}
    code, out, err = run(["super-gaussian", "--dim", "3"], capsys)  # named on its own: still an error
    assert code == 2 and err.startswith("error: ") and "3D is 0" in err
