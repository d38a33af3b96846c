"""The ``sph`` command: exit codes, JSON output, the summary, plots, bench data."""

import json

import pytest

from sph import bench
from sph.cli import COMMANDS, main
from sph.cli.shocktube import _csv, paper_table


def test_commands_registered():
    assert list(COMMANDS)[:2] == ["shocktube", "bench"]


def test_default_run_prints_a_summary(capsys):
    assert main(["shocktube", "--steps", "5"]) == 0
    out = capsys.readouterr().out
    assert "B-spline [b-spline]" in out and "status: ok" in out and "density" in out


def test_json_to_stdout_is_the_pinned_dict(capsys):
    assert main(["shocktube", "--steps", "5", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["kernel"] == "b-spline" and data["steps"] == 5 and data["status"] == "ok"
    assert data["failure"] is None and data["errors"]["density"]["L1"] > 0


def test_unstable_run_exits_3_and_still_writes_json(tmp_path, capsys):
    path = tmp_path / "run.json"
    assert main(["shocktube", "--dt", "0.05", "--steps", "20", "--json", str(path)]) == 3
    data = json.loads(path.read_text())
    assert data["status"] == "unstable" and data["failure"]["step"] >= 1
    assert data["errors"]["density"] == {"L1": None, "L2": None, "Linf": None}
    assert "UNSTABLE" in capsys.readouterr().out


@pytest.mark.parametrize("argv", [
    ["--dt", "0"], ["--dt", "-0.1"], ["--particles", "7"], ["--particles", "0"], ["--h", "0"], ["--h", "nan"],
    ["--kernel", "nope"], ["--steps", "0"], ["--boundary", "wall"], ["--backend", "gpu"], ["--particles", "x"],
    ["--expr", "1-q"], ["--kernel", "b-spline", "--expr", "1-q", "--support", "1"], ["--paper"],
    ["--out", "somewhere"], ["--paper", "--kernel", "quartic", "--out", "d"], ["--window", "1", "0"],
])
def test_bad_input_exits_2_with_one_line(argv, capsys):
    assert main(["shocktube", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1


def test_expression_kernel_on_the_command_line(capsys):
    expr = "Piecewise((2/3 - q**2 + q**3/2, q < 1), ((2-q)**3/6, q < 2), (0, True))"
    assert main(["shocktube", "--expr", expr, "--support", "2", "--steps", "5", "--json"]) == 0
    user = json.loads(capsys.readouterr().out)
    assert main(["shocktube", "--steps", "5", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["errors"] == user["errors"]


def test_plot_writes_a_png(tmp_path):
    path = tmp_path / "fig.png"
    assert main(["shocktube", "--steps", "5", "--plot", str(path)]) == 0
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_paper_table_and_csv(capsys):
    assert main(["shocktube", "--steps", "5", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    rows, header = paper_table([s])
    assert header[0] == "kernel" and rows[0][:2] == ["b-spline", "ok"]
    lines = _csv([s]).splitlines()
    assert lines[0].split(",")[2] == "density_L1" and float(lines[1].split(",")[2]) == s["errors"]["density"]["L1"]


def test_bench_data_with_a_small_cap():
    data = bench.measure(max_particles=400, repeats=1, steps=2)
    assert data["speedup_vs_reference"] > 0 and data["paper"]["pairs"] > 0
    (entry,) = data["runs"]
    assert set(entry) >= {"particles", "steps", "run_s", "ns_per_pair", "ns_per_particle_step", "threads"}
    assert entry["particles"] == 400 and entry["steps"] == 2 and entry["threads"] == 1
    assert entry["ns_per_pair"] * entry["pairs"] == pytest.approx(entry["run_s"] * 1e9)
    assert entry["ns_per_particle_step"] == pytest.approx(entry["run_s"] * 1e9 / 800)
    assert data["parallel"]["particles"] == 400 and data["parallel"]["speedup"] > 0


def test_bench_cli_bad_cap(capsys):
    assert main(["bench", "--max-particles", "0"]) == 2
    assert capsys.readouterr().err.startswith("error: ")
