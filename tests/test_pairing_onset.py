"""sph study pairing-onset: the 3D pairing onset by simulation (perturbed sc/bcc/fcc lattices) and by relation."""

import json

import pytest

from sph.cli import main
from sph.studies.pairingonset import box_cells, relation_onset, simulated_onset


def _row(n, clumped, error=None):
    return {"neighbours": n, "clumped": clumped, "error": error}


def test_simulated_onset_is_the_smallest_n_from_which_every_run_clumps():
    s = simulated_onset([_row(80, True), _row(30, False), _row(50, False), _row(60, True)])
    assert s == {"onset": 60, "below": 50, "clumped": [60, 80], "runs": 4, "largest": 80}
    # a clump below a run that did not clump is no onset: the last N decides, the clumps are listed
    s = simulated_onset([_row(30, True), _row(50, False), _row(80, True)])
    assert s["onset"] == 80 and s["below"] == 50 and s["clumped"] == [30, 80]
    s = simulated_onset([_row(30, False), _row(50, True), _row(80, False)])
    assert s["onset"] is None and s["clumped"] == [50] and s["largest"] == 80
    assert simulated_onset([_row(30, True), _row(50, True)])["below"] is None  # clumped from the first N
    assert simulated_onset([_row(30, None, "refused")])["runs"] == 0  # a failed run decides nothing


@pytest.mark.parametrize("lattice, edge", [("sc", 1.0), ("bcc", 2 ** (1 / 3)), ("fcc", 4 ** (1 / 3))])
def test_box_is_wider_than_twice_the_reach(lattice, edge):
    for alpha in (1.0, 1.6, 2.2):
        n = box_cells(2.0, alpha, lattice)[0]
        assert n * edge > 2 * 2.0 * alpha and len(set(box_cells(2.0, alpha, lattice))) == 1
    assert box_cells(2.0, 1.0, "sc")[0] == 8  # the pairing scene's 512-particle default where it fits


def test_relation_onset_of_m4_on_sc_is_the_zone_wide_one_and_wendland_never_pairs():
    """docs/stability.md: M4 pairs on sc from alpha = 1.0691 (N = 41.0); Wendland C2 pairs nowhere."""
    r = relation_onset("b-spline", "sc", neighbours=(30.0, 35.0, 46.0, 60.0))
    assert r["pairs"] == [False, False, True, True]
    assert r["onset"]["alpha"] == pytest.approx(1.0691, abs=1.5e-3) and not r["onset"]["below_grid"]
    assert r["onset"]["neighbours"] == pytest.approx(41.0, abs=0.2)
    assert r["pairs_ranges"] == [[46.0, 60.0]]
    w = relation_onset("wendland-c2-3d", "fcc", neighbours=(40.0, 120.0, 300.0))
    assert w["onset"] is None and w["pairs"] == [False, False, False] and w["pairs_ranges"] == []


def test_cli_m4_on_sc_clumps_above_the_onset_and_not_below(tmp_path, capsys):
    path = tmp_path / "onset.json"
    assert main(["study", "pairing-onset", "b-spline", "--lattices", "sc", "--neighbours", "30,60",
                 "--relation-neighbours", "30,46,60", "--t-end", "40", "--json", str(path), "--quiet"]) == 0
    r = json.loads(path.read_text())
    assert [row["clumped"] for row in r["rows"]] == [False, True]
    assert r["rows"][1]["min_separation_over_nearest"] < 0.5 <= r["rows"][0]["min_separation_over_nearest"]
    [o] = r["onsets"]
    assert o["simulation"]["onset"] == 60 and o["simulation"]["below"] == 30
    assert o["relation"]["neighbours"] == pytest.approx(41.0, abs=0.2)
    assert r["status"] == "ok" and r["dim"] == 3 and r["lattices"] == ["sc"]
    out = capsys.readouterr().out
    assert "60 (not at 30)" in out and "41.0 (alpha 1.069)" in out


@pytest.mark.parametrize("argv, message", [(["--lattices", "hex"], "lattice"), (["gaussian"], "finite support"),
                                           (["--neighbours", "0,40"], "positive"), (["--t-end", "-1"], "t_end")])
def test_cli_refuses_bad_input_with_exit_2(argv, message, capsys):
    assert main(["study", "pairing-onset", *argv, "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and message in err and "Traceback" not in err
