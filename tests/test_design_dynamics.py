"""``kernelsym design --objective gresho|glass``: the family's compiled-once kernel in the box solver against the
ordinary kernel path, the worked example of docs/design.md at a small size (Gresho, N = 32, 48, 64, a family
holding Wendland C2 and C4), the pinned keys, the export of the designed kernel, bad input.

Exact answers: a family member run through the family path (parameters in the carrier, sigma by quadrature)
gives the same simulation as the catalogue kernel's own generated code (the same arithmetic up to the
printing of the pieces and sigma: 1e-10 relative after the steps); the family's members are found at their
exact parameter values (a = 0: Wendland C2, a = 1: Wendland C4).
"""

import json
import math
from collections import Counter
from contextlib import nullcontext

import numpy as np
import pytest

from kernelsym.cli import main
from kernelsym.design.family import family
from kernelsym.design.familykernel import family_kernel, spec_from
from kernelsym.errors import KernelError

FAMILY = "(1-q/2)**4*(1+2*q)*(1-a) + a*(1-q/2)**6*(1+3*q+35*q**2/12)"  # a = 0: Wendland C2, a = 1: C4 (2D/3D)
SMALL = {"particles": 256, "t_end": 0.05}
GRESHO_RUN = {"objective": "gresho", "dim": 2, "neighbours": 32.0, "particles": 256, "t_end": 0.05,
          "glass_kernel": "wendland-c4-2d"}
GLASS_RUN = {"objective": "glass", "dim": 2, "neighbours": 32.0, "particles": 256}


@pytest.fixture(scope="module")
def spec():
    fam = family(FAMILY, "2", "a")
    return spec_from("test-c2c4", fam.pieces, fam.params, fam.support, 2, 2)


def test_family_sigma_is_the_exact_2d_normalisation(spec):
    fk = family_kernel(spec)
    assert fk.sigma([0.0]) == pytest.approx(7 / (4 * math.pi), rel=1e-14)  # Wendland C2 in 2D, support 2
    assert fk.sigma([1.0]) == pytest.approx(9 / (4 * math.pi), rel=1e-14)  # Wendland C4


def test_family_path_is_the_kernel_path(spec):
    """One compile of the family's box loops serves every member: at a = 0 and 1 the simulations are those of
    Wendland C2 and C4 through their own generated code; another a gives another value."""
    from sph.studies.objectives import run_task

    c2 = run_task(("gresho", spec, np.array([0.0]), 1, GRESHO_RUN))
    assert c2["status"] == "ok"
    assert c2["value"] == pytest.approx(run_task(("gresho", "wendland-c2-2d", None, 1, GRESHO_RUN))["value"], rel=1e-10)
    c4 = run_task(("glass", spec, np.array([1.0]), 1, GLASS_RUN))
    assert c4["value"] == pytest.approx(run_task(("glass", "wendland-c4-2d", None, 1, GLASS_RUN))["value"], rel=1e-10)
    other = run_task(("gresho", spec, np.array([0.5]), 1, GRESHO_RUN))
    assert abs(other["value"] - c2["value"]) > 1e-6 * c2["value"]
    assert run_task(("gresho", spec, np.array([0.0]), 2, GRESHO_RUN))["value"] != c2["value"]  # the seed matters


@pytest.fixture(scope="module")
def worked(tmp_path_factory):
    """The worked example at a small size: one design per neighbour number (JSON and kernel file)."""
    out = {}
    folder = tmp_path_factory.mktemp("dyn")
    for n in (32, 48, 64):
        path, kernel = folder / f"d{n}.json", folder / f"d{n}.toml"
        code = main(["design", "--family", FAMILY, "--support", "2", "--params", "a", "--bounds", "a=-0.5:1",
                     "--require", "positive,fourier-nonnegative=2", "--objective", "gresho", "--dim", "2",
                     "--neighbours", str(n), "--particles", str(SMALL["particles"]), "--t-end", str(SMALL["t_end"]),
                     "--budget", "6", "--spread-seeds", "2", "--compare", "m4",
                     "--name", f"C2-C4 Gresho {n}", "--out", str(kernel), "--json", str(path), "--quiet"])
        assert code == 0
        out[n] = (json.loads(path.read_text()), kernel)
    return out


def test_worked_example_pinned_keys_and_members(worked):
    for n, (data, _) in worked.items():
        for key in ("objective", "objective_spread", "evaluations", "compare"):
            assert key in data, key
        assert 1 <= data["evaluations"] <= 6
        assert data["dynamics"]["members"] == {"wendland-c2-3d": [0.0], "wendland-c4-3d": [1.0]}
        assert set(data["compare"]) == {"wendland-c2-3d", "wendland-c4-3d", "b-spline"}
        assert data["dynamics"]["settings"]["gresho"]["neighbours"] == n
        assert data["objective_spread"] > 0  # two seeds, two glasses: the noise is measured, not assumed away
        assert all(math.isfinite(v) for v in data["compare"].values())


def test_optimum_never_worse_than_the_family_members_evaluated(worked):
    for data, _ in worked.values():
        best_member = min(data["compare"][k] for k in data["dynamics"]["members"])
        assert data["objective"] <= best_member * (1 + 1e-9)
        evaluated = [h["objective"] for h in data["dynamics"]["history"]]
        assert data["objective"] == pytest.approx(min(evaluated), rel=1e-9)  # the written kernel, recomputed


def test_designed_kernel_exports(worked, tmp_path, capsys):
    _, kernel = worked[32]
    assert "[design]" in kernel.read_text() and "gresho" in kernel.read_text()
    for fmt, suffix in (("phantom", ".f90"), ("c", ".h"), ("swift", ".h"), ("pysph", ".py")):
        out = tmp_path / f"k_{fmt}{suffix}"
        assert main(["export", "--file", str(kernel), "--format", fmt, "--out", str(out), "--quiet"]) == 0, fmt
        assert out.stat().st_size > 100


@pytest.mark.parametrize("argv, message", [
    (["--objective", "gresho", "--dim", "2"], "needs --neighbours"),
    (["--objective", "gresho", "--dim", "3", "--neighbours", "32"], "runs in 2D"),
    (["--objective", "l1", "--neighbours", "32"], "--neighbours is for a simulation objective"),
    (["--objective", "gresho", "--neighbours", "32", "--particles", "250"], "square"),
    (["--objective", "gresho", "--neighbours", "32", "--spread-seeds", "0"], "--spread-seeds"),
])
def test_bad_input_is_one_error_line(argv, message, capsys):
    code = main(["design", "--family", FAMILY, "--support", "2", "--params", "a", "--bounds", "a=0:1", *argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert err[-1].startswith("error:") and message in err[-1]


def test_missing_plugin_says_what_to_install(monkeypatch):
    from kernelsym.design import objectives

    monkeypatch.setattr(objectives, "available", lambda: {})
    with pytest.raises(KernelError, match="the sph package provides it: it is not installed"):
        objectives.load("gresho")


def test_report_section_runs_the_designed_kernel_again(worked):
    """The designed-kernel section of the report: Gresho L1 and glass E0 of the kernel at the settings it was
    designed at (its kernel file's ``simulations`` line), Wendland C2 beside it; Gresho equals the design's own
    objective (the same simulation)."""
    from kernelsym.kernelfile import read
    from kernelsym.report.designed import data, latex, settings

    design_json, path = worked[32]
    kernel = read(path)
    recorded = settings(dict(kernel.provenance)["simulations"])
    assert recorded["gresho"] == {"dim": 2.0, "neighbours": 32.0, "particles": 256.0, "t_end": 0.05}
    (entry,) = data([kernel])
    gresho, glass = entry["dynamics"]["gresho"], entry["dynamics"]["glass"]
    assert gresho["kernel"]["values"][0] == pytest.approx(design_json["objective"], rel=1e-9)  # its own code
    assert glass["settings"]["neighbours"] == 32.0 and glass["kernel"]["mean"] > 0
    assert gresho["reference"]["values"][0] == pytest.approx(design_json["compare"]["wendland-c2-3d"], rel=1e-12)
    text = latex({"designed": [entry]})
    assert "Gresho" in text and "glass $E_0$" in text


def test_executor_on_a_local_dask_cluster_matches_in_process(spec):
    """--scheduler: the same tasks on a Dask cluster give the same values, in task order."""
    from distributed import LocalCluster

    from sph.studies.objectives import GRESHO

    tasks = [("gresho", spec, np.array([a]), 1, GRESHO_RUN) for a in (0.0, 0.25)]
    with GRESHO.executor(1) as run:
        here = [r["value"] for r in run(tasks)]
    with LocalCluster(n_workers=1, threads_per_worker=1, host="127.0.0.1", processes=False, protocol="tcp",
                      dashboard_address=None) as cluster, GRESHO.executor(1, cluster.scheduler_address) as run:
        there = [r["value"] for r in run(tasks)]
    assert there == here and here[0] != here[1]


def test_dispersion_stable_in_2d_is_the_zone_wide_pairing_guard(spec):
    """With a simulation objective in D, dispersion-stable=A:B is the zone-wide relation on the lattices of D:
    the family's candidate (1D-normalised code) gives the relation of the catalogue kernel's own 2D code (the
    ratio does not depend on sigma), Wendland C2/C4 pair nowhere in [1, 1.5], the M4 spline pairs on square and
    hex from alpha = 1.2429 and 1.3161 (docs/stability.md), and a design with the requirement checks it."""
    from kernelsym import catalogue
    from kernelsym.design import run
    from kernelsym.design.constraints import parse_requirements
    from kernelsym.design.solve import solve_equations
    from kernelsym.design.stability import _Shape, check_pairing, pairing_guard
    from kernelsym.numeric.codegen import numeric
    from kernelsym.numeric.criteria import grid
    from kernelsym.numeric.dispersion import zones

    fam = family(FAMILY, "2", "a")
    box = run.parse_bounds("a=0:1", fam)

    [br] = solve_equations({}, fam.params, set(box))
    problem, code, _, _ = run._problem(fam, br, box, (), lambda l1, l2: l1, grid(0.05), 0.0,
                                       {"n": 0, "seconds": 0.0, "degenerate": Counter()}, lambda text: nullcontext())
    pieces, _ = run._reduced(fam, br)
    shape = _Shape(code, np.array([0.0]), 2.0, tuple(float(p.lo) for p in pieces[1:]), 2)
    alphas = [1.0, 1.2, 1.4]
    for lattice in ("square", "hex"):
        mine = zones(shape, alphas, 2, lattice)
        theirs = zones(numeric(catalogue.get("wendland-c2-3d"), 2), alphas, 2, lattice)
        for a, b in zip(mine, theirs, strict=True):
            assert a.min_ratio == pytest.approx(b.min_ratio, rel=1e-9, abs=1e-12)
    guard = pairing_guard(code, pieces, fam.support, (1.0, 1.5), 2)
    assert guard(np.array([0.0])) and guard(np.array([1.0]))
    assert check_pairing(catalogue.get("wendland-c4-3d"), (1.0, 1.5), 2)["holds"]
    spline = check_pairing(catalogue.get("b-spline"), (1.2, 1.35), 2)
    assert not spline["holds"]
    assert spline["lattices"]["square"]["pairs"][0] == 1.25 and spline["lattices"]["hex"]["pairs"][0] == 1.32
    [req] = [r for r in parse_requirements(["dispersion-stable=1:1.2"]) if r.key == "dispersion-stable"]
    assert req.dim is None  # 1D unless a simulation objective sets D


def test_design_against_gresho_with_the_2d_dispersion_guard(tmp_path):
    path = tmp_path / "d.json"
    code = main(["design", "--family", FAMILY, "--support", "2", "--params", "a", "--bounds", "a=0:1",
                 "--require", "dispersion-stable=1:1.2", "--objective", "gresho", "--dim", "2", "--neighbours", "32",
                 "--particles", "256", "--t-end", "0.02", "--budget", "3", "--spread-seeds", "2",
                 "--json", str(path), "--quiet"])
    assert code == 0
    data = json.loads(path.read_text())
    [check] = [c for c in data["constraints"] if c["name"].startswith("dispersion-stable")]
    assert check["name"] == "dispersion-stable=1:1.2 (2D)" and check["holds"]
    assert set(check["lattices"]) == {"square", "hex"} and "whole zone" in check["check"]


def test_glass_objective_in_3d_with_a_time_limit_and_progress(tmp_path, capsys):
    """--objective glass --dim 3 end to end, stopped by --time between batches: the run still ends with a designed
    kernel, its E0 (finite, below the random start's ~1), the evaluations it made, and progress lines on stderr."""
    path = tmp_path / "g.json"
    code = main(["design", "--family", FAMILY, "--support", "2", "--params", "a", "--bounds", "a=0:1",
                 "--require", "positive", "--objective", "glass", "--dim", "3", "--neighbours", "40",
                 "--particles", "125", "--budget", "8", "--time", "1e-3", "--spread-seeds", "2",
                 "--json", str(path)])
    assert code == 0
    data = json.loads(path.read_text())
    assert data["dynamics"]["settings"]["glass"]["dim"] == 3
    assert 1 <= data["evaluations"] < 8  # the time limit, not the budget, stopped the search
    assert 0 < data["objective"] < 0.5 and math.isfinite(data["objective_spread"])
    err = capsys.readouterr().err
    assert "design: " in err  # the stages are named while they run
