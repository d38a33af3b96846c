"""``kernelsym list`` and ``kernelsym analyse``: tables, pinned JSON keys, one-line errors with exit code 2."""

import json

import pytest
import sympy as sp

from kernelsym.cli import COMMANDS
from kernelsym.cli.common import dispatch

PINNED = {"kernel", "dim", "support", "normalisation", "sigma", "moments", "error_order", "dwdq_at_0", "criterion2",
          "continuity"}


def run(argv, capsys):
    """The registered list/analyse commands through the same dispatch as ``kernelsym.cli.main``."""
    commands = {name: COMMANDS[name] for name in ("list", "analyse")}
    code = dispatch("kernelsym", commands, argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_list_table_and_json(capsys):
    code, out, err = run(["list"], capsys)
    assert code == 0 and err == ""
    assert out.splitlines()[0].split()[:3] == ["id", "no.", "name"]
    assert "1/X, 2" in out and "inverse-x-2" in out
    code, out, _ = run(["list", "--json"], capsys)
    data = json.loads(out)
    assert [row["number"] for row in data[:10]] == list(range(1, 11))
    assert data[0] == {**data[0], "id": "gaussian", "support": None, "name": "Gaussian"}
    assert data[1]["support"] == 2.0 and all(row["reference"] for row in data)


def test_analyse_one_kernel_json_has_the_pinned_keys(capsys):
    code, out, err = run(["analyse", "b-spline", "--json", "-"], capsys)
    assert code == 0 and err == ""
    data = json.loads(out)
    assert PINNED <= set(data)
    assert data["kernel"] == "b-spline" and data["dim"] == 1 and data["support"] == 2.0
    assert data["normalisation"] == {"exact": "1", "value": 1.0, "numeric": False, "normalisable": True}
    assert [data["sigma"][d]["exact"] for d in "123"] == ["1", "15/(7*pi)", "3/(2*pi)"]
    assert [data["moments"][str(k)]["exact"] for k in range(5)] == ["1", "0", "1/3", "0", "3/10"]
    assert data["error_order"] == 2 and data["criterion2"] is True and data["dwdq_at_0"]["value"] == 0.0
    assert [(c["q"], c["kind"], c["jump_order"]) for c in data["continuity"]] == [
        ("0", "origin", 3), ("1", "interior", 3), ("2", "edge", 3)]
    assert data["continuity_class"] == 2 and data["positive"]["holds"] and data["monotone"]["holds"]
    assert set(data["fourier"]) == {"1", "2", "3"} and data["fourier"]["1"]["nonnegative"] is True


def test_dim_selects_the_normalisation(capsys):
    _, out, _ = run(["analyse", "b-spline", "--dim", "3", "--json"], capsys)
    data = json.loads(out)
    assert data["dim"] == 3 and sp.sympify(data["normalisation"]["exact"]) == 2 * sp.pi / 3


def test_several_kernels_give_a_list_and_the_table_by_default(capsys, tmp_path):
    path = tmp_path / "out.json"
    code, out, _ = run(["analyse", "quadric-1", "inverse-x-2", "super-gaussian", "--dim", "3", "--json", str(path)],
                       capsys)
    assert code == 0
    assert out.splitlines()[0].split()[:2] == ["kernel", "sigma_3"] and "not normalisable" in out
    data = json.loads(path.read_text())
    assert [d["kernel"] for d in data] == ["quadric-1", "inverse-x-2", "super-gaussian"]
    assert [d["criterion2"] for d in data] == [False, False, True]
    assert round(data[1]["dwdq_at_0"]["value"], 2) == -1.38
    assert data[2]["error_order"] == 4
    assert data[2]["sigma"]["3"] == {**data[2]["sigma"]["3"], "exact": None, "value": None, "normalisable": False}
    assert data[2]["normalisation"]["normalisable"] is False and data[2]["normalisation"]["exact"] == "0"
    assert "error" in data[2]["fourier"]["3"]


def test_user_kernel_from_an_expression_normalised(capsys):
    code, out, _ = run(["analyse", "--expr", "(1-q/2)**3*(3*q/2+1)", "--support", "2", "--name", "wc2",
                        "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    assert data["kernel"] == "wc2" and data["sigma"]["1"]["exact"] == "5/8"
    _, out, _ = run(["analyse", "--expr", "(1-q/2)**3*(3*q/2+1)", "--support", "2", "--normalise", "--json"], capsys)
    data = json.loads(out)
    assert data["normalisation"]["exact"] == "1" and data["sigma"]["1"]["exact"] == "1"


def test_user_kernel_from_a_file(capsys, tmp_path):
    path = tmp_path / "k.toml"
    path.write_text('name = "Tent"\nsupport = 1\nw = "1 - q"\n', encoding="utf-8")
    code, out, _ = run(["analyse", "--file", str(path), "--json"], capsys)
    data = json.loads(out)
    assert code == 0 and data["kernel"] == "tent" and data["sigma"]["1"]["exact"] == "1"
    assert data["dwdq_at_0"]["exact"] == "-1" and data["continuity_class"] == 0


@pytest.mark.parametrize("argv, fragment", [
    (["analyse", "--expr", "q**", "--support", "2"], "parse"),
    (["analyse", "--expr", "foo(q)", "--support", "2"], "foo"),
    (["analyse", "--expr", "x*q", "--support", "2"], "x"),
    (["analyse", "no-such-kernel"], "no-such-kernel"),
    (["analyse", "--expr", "1 - q/2", "--support", "0"], "support"),
    (["analyse", "--expr", "1 - q/2", "--support", "-1"], "support"),
    (["analyse", "--expr", "1/q", "--support", "2"], "q = 0"),
    (["analyse", "--expr", "1/(q+1)", "--support", "inf"], "diverges"),
    (["analyse", "--expr", "1 - q"], "--support"),
    (["analyse", "b-spline", "--dim", "4"], "dim"),
    (["analyse"], "kernel"),
    (["analyse", "--expr", "-q", "--support", "2"], "needs '='"),
    (["analyse", "--expr", "sqrt(q - 1)", "--support", "2"], "finite and real"),
    (["analyse", "--expr", "q.__class__", "--support", "2"], "attribute"),
    (["analyse", "--expr", "acos(q)", "--support", "2"], "not real or not continuous for q in (1, 2)"),
    (["analyse", "--expr", "sqrt(1 - q)", "--support", "2"], "not real"),
    (["analyse", "--expr", "1/(1 - q)", "--support", "2"], "pole at q = 1 inside the support"),
    (["analyse", "--expr", "1j*q", "--support", "2"], "complex"),
    (["analyse", "--expr", "1 - q", "--support", "1e300"], "out of range"),
    (["analyse", "--expr", "1 - q", "--support", "1e-300"], "out of range"),
    (["analyse", "--expr", "1 - q", "--support", "sqrt(-1)"], "support"),
])
def test_bad_input_is_one_line_and_exit_2(argv, fragment, capsys):
    code, out, err = run(argv, capsys)
    assert code == 2 and out == ""
    assert err.startswith("error: ") and err.count("\n") == 1
    assert fragment in err
