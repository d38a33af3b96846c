"""The sweep on a Dask distributed cluster (local, loopback TCP) and the missing-extra error."""

from __future__ import annotations

import sys

import pytest

from kernelsym.errors import KernelError
from sph.studies import pool, sweep


def test_sweep_on_a_local_dask_cluster_matches_in_process():
    from distributed import LocalCluster

    tasks = sweep.plan(["b-spline", "q-spline"], (400, 800))
    seen = []
    with LocalCluster(n_workers=1, threads_per_worker=1, host="127.0.0.1", processes=False, protocol="tcp",
                      dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        data = sweep.sweep(tasks, scheduler=cluster.scheduler_address, on_result=seen.append)
    serial = sweep.sweep(tasks, workers=1)
    assert [(r["kernel"], r["particles"], r["status"]) for r in data["runs"]] == \
        [("b-spline", 400, "ok"), ("b-spline", 800, "ok"), ("q-spline", 400, "ok"), ("q-spline", 800, "ok")]
    assert [r["L1_density"] for r in data["runs"]] == [r["L1_density"] for r in serial["runs"]]
    assert len(seen) == 4 and set(data["convergence_order"]) == {"b-spline", "q-spline"}


def test_missing_dask_is_a_clear_error(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import fails as if not installed
    with pytest.raises(KernelError, match=r"pip install '\.\[dask\]'"):
        pool.execute(abs, [1], scheduler="tcp://127.0.0.1:8786")
    from sph.cli import main

    assert main(["sweep", "--kernels", "b-spline", "--particles", "400", "--scheduler", "tcp://127.0.0.1:8786",
                 "--quiet"]) == 2
    assert capsys.readouterr().err == f"error: {pool.DASK_MISSING}\n"
