"""The ``sph`` command: exit codes, JSON output, the summary, plots, bench data."""

import json

import numpy as np
import pytest

from sph.cli import COMMANDS, main
from sph.cli.shocktube import _csv, paper_table
from sph.exact.riemann import sample_profile
from sph.studies import bench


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
    assert data["errors"]["density"] == {"L1": None, "L2": None, "Linf": None, "L1_volume": None}
    assert "UNSTABLE" in capsys.readouterr().out


def test_shocktube_json_has_placement_regions_evidence_and_scene_criteria(tmp_path):
    path = tmp_path / "run.json"
    assert main(["shocktube", "--kernel", "quadric-1", "--placement", "liu", "--json", str(path)]) == 0
    data = json.loads(path.read_text())
    assert data["placement"] == "liu" and data["errors"]["density"]["L1_volume"] > 0
    assert set(data["regions"]["density"]) == {"left_state", "rarefaction", "plateau_contact", "shock", "right_state"}
    assert set(data["scene_criteria"]) == {"left", "right"}
    right = data["scene_criteria"]["right"]
    assert set(right) >= {"alpha", "M", "N"} and right["M"] == 1.03125
    assert set(data["evidence"]) >= {"velocity_rms_at_rest", "energy_error", "undisturbed"}


@pytest.mark.parametrize("argv", [
    ["--dt", "0"], ["--dt", "-0.1"], ["--particles", "7"], ["--particles", "0"], ["--h", "0"], ["--h", "nan"],
    ["--kernel", "nope"], ["--steps", "0"], ["--boundary", "wall"], ["--backend", "gpu"], ["--particles", "x"],
    ["--expr", "1-q"], ["--kernel", "b-spline", "--expr", "1-q", "--support", "1"], ["--paper"],
    ["--out", "somewhere"], ["--paper", "--kernel", "quartic", "--out", "d"], ["--window", "1", "0"],
    ["--paper", "--out", "d", "--plot", "f.png"],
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
    data = bench.measure(max_particles=400, repeats=1, steps=2, compile_stages=False)
    assert data["speedup_vs_reference"] > 0 and data["paper"]["pairs"] > 0
    (entry,) = data["runs"]
    assert set(entry) >= {"particles", "steps", "run_s", "ns_per_pair", "ns_per_particle_step", "threads",
                          "us_per_particle_step", "cpu_s", "cpu_over_run"}
    assert entry["particles"] == 400 and entry["steps"] == 2 and entry["threads"] == 1
    assert entry["ns_per_pair"] * entry["pairs"] == pytest.approx(entry["run_s"] * 1e9)
    assert entry["ns_per_particle_step"] == pytest.approx(entry["run_s"] * 1e9 / 800)
    assert entry["us_per_particle_step"] == pytest.approx(entry["ns_per_particle_step"] / 1000)
    assert data["parallel"]["particles"] == 400 and data["parallel"]["speedup"] > 0
    assert sorted(data["threads"]) == ["1", "2"] and data["threads"]["2"]["threads"] == 2
    yard = data["yardstick"]
    assert yard["particles"] == 400 and sorted(k for k in yard if k.endswith(("thread", "threads"))) == [
        "1_thread", "2_threads"]
    for key in ("1_thread", "2_threads"):
        y = yard[key]
        assert y["ratio"] == pytest.approx(y["solver_ns_per_pair"] / y["yardstick_ns_per_pair"])
        assert max(y["max_relative_difference"].values()) <= 1e-13 and y["pairs"] > 0
    assert len(data["load"]["before"]) == 3 and len(data["load"]["after"]) == 3 and "compile" not in data


def test_compile_stages_in_this_process():
    """The stage timer (run by ``sph bench`` in fresh processes with empty caches); here warm."""
    from sph.studies import compile_time

    out = compile_time.stages("b-spline")
    assert out["status"] == "ok"
    for name in compile_time.STAGES:
        assert out[name]["wall_s"] >= 0.0 and out[name]["cpu_s"] >= 0.0, name


def test_bench_cli_bad_cap(capsys):
    assert main(["bench", "--max-particles", "0"]) == 2
    assert capsys.readouterr().err.startswith("error: ")


def test_paper_reproduces_fig7_end_to_end(tmp_path, capsys):
    """``--paper --out DIR``: the four kernels, Fig. 7 (four panels, exact solution drawn) and the error table."""
    from sph.cli.shocktube import PAPER_KERNELS
    from sph.plotting import figure7
    from sph.run import run_shocktube

    out = tmp_path / "fig7"
    assert main(["shocktube", "--paper", "--out", str(out), "--json", "-"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [s["kernel"] for s in data["kernels"]] == list(PAPER_KERNELS) == ["q-spline", "quadric-1", "quadric-2",
                                                                             "quartic"]
    assert all(s["status"] == "ok" and (s["particles"], s["steps"], s["dt"]) == (400, 50, 0.003)
               for s in data["kernels"])
    assert sorted(p.name for p in out.iterdir()) == ["errors.csv", "errors.json", "fig7.pdf", "fig7.png"]
    assert json.loads((out / "errors.json").read_text()) == data
    assert (out / "fig7.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "fig7.pdf").read_bytes()[:5] == b"%PDF-"
    rows = (out / "errors.csv").read_text().splitlines()
    assert rows[0].startswith("kernel,status,density_L1,") and len(rows) == 5
    for row, s in zip(rows[1:], data["kernels"], strict=True):
        cells = row.split(",")
        assert cells[:2] == [s["kernel"], "ok"] and float(cells[2]) == s["errors"]["density"]["L1"]
    # quadric-2 is far from the exact solution (Fig. 7), the others close to it
    l1 = {s["kernel"]: s["errors"]["density"]["L1"] for s in data["kernels"]}
    assert l1["quadric-2"] > 5 * max(v for k, v in l1.items() if k != "quadric-2")
    # the figure: density, pressure, velocity, energy panels, each with the exact solution and one series per kernel
    results = [run_shocktube(k, steps=5) for k in PAPER_KERNELS]
    fig = figure7(results, results[0].solution, results[0].summary["t_end"])
    profiles, residuals = fig.axes[0::2], fig.axes[1::2]
    assert [ax.get_ylabel() for ax in profiles] == ["density", "pressure", "velocity", "internal energy"]
    order = sorted(results, key=lambda r: -r.summary["errors"]["density"]["L1"])  # the worst drawn first, beneath
    names = [r.summary["name"] for r in order]
    for ax, res, attr in zip(profiles, residuals, ("rho", "p", "v", "e"), strict=True):
        assert [line.get_label() for line in ax.get_lines()] == ["exact", *names]
        assert [line.get_label() for line in res.get_lines()] == ["zero", *(f"{n} - exact" for n in names)]
        for line, r in zip(res.get_lines()[1:], order, strict=True):  # the residual panel is SPH - exact
            x, y = line.get_data()
            key = {"rho": "density", "p": "pressure", "v": "velocity", "e": "energy"}[attr]
            assert np.allclose(y, getattr(r, attr)[np.isin(r.x, x)] - sample_profile(r.solution, x, 0.015)[key],
                               rtol=0, atol=1e-12)
    # the readable form prints the error table
    assert main(["shocktube", "--paper", "--out", str(out), "--steps", "5"]) == 0
    text = capsys.readouterr().out
    assert text.splitlines()[0].split()[:3] == ["kernel", "status", "density"] and "wrote " in text


def test_fig7_leaves_out_runs_that_did_not_reach_t_end_and_names_them():
    from sph.plotting import figure7
    from sph.run import run_shocktube

    results = [run_shocktube("b-spline"), run_shocktube("double-b-spline")]
    assert [r.status for r in results] == ["ok", "unstable"]
    fig = figure7(results, results[0].solution, 0.15)
    for ax in fig.axes[0::2]:
        assert [line.get_label() for line in ax.get_lines()] == ["exact", "B-spline"]
    assert any("Double B-spline (unstable at step 3" in t.get_text() for t in fig.texts)
