"""Spearman's rho on exact data (ties, infinities), the ranking of unstable kernels, the CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from kernelsym.errors import KernelError
from sph.studies.predict import correlate, predict, ranks, spearman


def test_ranks_average_ties():
    assert ranks([3, 1, 4, 1, 5]).tolist() == [3.0, 1.5, 4.0, 1.5, 5.0]
    assert ranks([2, 2, 2]).tolist() == [2.0, 2.0, 2.0]
    assert ranks([1.0, math.inf, math.inf, 0.0]).tolist() == [2.0, 3.5, 3.5, 1.0]
    with pytest.raises(KernelError):
        ranks([1.0, math.nan])


def test_spearman_with_ties_is_exact():
    # ranks of b: 1, 2, 3.5, 5, 3.5; sum da db = 8, sum da^2 = 10, sum db^2 = 9.5
    assert spearman([1, 2, 3, 4, 5], [5, 6, 7, 8, 7]) == pytest.approx(8 / math.sqrt(95), abs=1e-15)
    assert spearman([1, 2, 3], [10, 20, 30]) == pytest.approx(1.0, abs=1e-15)
    assert spearman([1, 2, 3], [3, 2, 1]) == pytest.approx(-1.0, abs=1e-15)
    assert spearman([1, 2, 3], [7, 7, 7]) is None


def test_spearman_matches_pearson_of_ranks_on_random_data():
    rng = np.random.default_rng(1)
    a, b = rng.integers(0, 5, 40), rng.integers(0, 5, 40)  # many ties
    assert spearman(a, b) == pytest.approx(np.corrcoef(ranks(a), ranks(b))[0, 1], abs=1e-14)


def test_unstable_runs_rank_worst_and_tie():
    rows = [{"kernel": k, "l1": l1, "l2": l2, "status": s, "L1_density": e, "failure": None}
            for k, l1, l2, s, e in [("a", 0.1, 0.4, "ok", 0.01), ("b", 0.2, 0.3, "ok", 0.02),
                                    ("c", 0.3, 0.2, "unstable", None), ("d", 0.4, 0.1, "unstable", None)]]
    data = correlate(rows)
    assert [r["rank_L1_density"] for r in data["kernels"]] == [1.0, 2.0, 3.5, 3.5]
    # ranks l1 1..4 vs 1, 2, 3.5, 3.5: 4.5 / sqrt(5 * 4.5)
    assert data["spearman"]["l1"] == pytest.approx(4.5 / math.sqrt(22.5), abs=1e-15)
    assert data["spearman"]["l2"] == pytest.approx(-4.5 / math.sqrt(22.5), abs=1e-15)
    assert data["criterion1_more_predictive"] is False  # equal magnitudes: not more
    assert data["unstable"] == ["c", "d"]


def test_predict_on_real_kernels_ranks_the_unstable_double_b_spline_worst():
    data = predict(["q-spline", "quadric-2", "double-b-spline"])
    by = {r["kernel"]: r for r in data["kernels"]}
    assert by["double-b-spline"]["status"] == "unstable" and by["double-b-spline"]["L1_density"] is None
    assert by["double-b-spline"]["failure"]["reason"] and by["double-b-spline"]["rank_L1_density"] == 3.0
    assert by["quadric-2"]["status"] == "ok" and by["quadric-2"]["L1_density"] > 5 * by["q-spline"]["L1_density"]
    # l1: q-spline 8.5e-5 < quadric-2 0.016 < double-b-spline 0.030, the same order as the dynamics
    assert [by[k]["rank_l1"] for k in ("q-spline", "quadric-2", "double-b-spline")] == [1.0, 2.0, 3.0]
    assert data["spearman"]["l1"] == pytest.approx(1.0, abs=1e-15)
    with pytest.raises(KernelError):
        predict(["b-spline"])


def test_cli_predict_json_keys(capsys):
    from sph.cli import main

    assert main(["predict", "--kernels", "q-spline,quadric-1", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert list(data)[:3] == ["kernels", "spearman", "criterion1_more_predictive"]
    assert set(data["spearman"]) == {"l1", "l2"}
    assert {"kernel", "l1", "l2", "status", "L1_density", "rank_l1", "rank_l2", "rank_L1_density"} <= \
        set(data["kernels"][0])
