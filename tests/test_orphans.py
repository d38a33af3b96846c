"""After ``kill -9`` of a command: its workers and multiprocessing's resource tracker end, and the next run
reclaims the temporary folders and files it left (kernelsym.orphans).

The subprocess tests poll for the state they need (workers started, processes gone) under a generous
timeout; none asserts a time.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from kernelsym import orphans
from kernelsym.cli import main as ks
from kernelsym.errors import KernelError
from tests.test_interrupt import CLI, ROOT, _session, _start, poll

POSIX = pytest.mark.skipif(not Path("/proc/self/stat").exists() or os.name != "posix",
                           reason="needs POSIX signals and /proc to find left-over processes")


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def _kill_and_wait(proc, children: int) -> None:
    """Wait until ``children`` processes besides ``proc`` run in its session, kill -9 ``proc``, and wait for the
    session to empty."""
    assert poll(lambda: len(_session(proc.pid)) > children), _session(proc.pid)
    proc.kill()
    proc.wait()
    if not poll(lambda: _session(proc.pid) == []):
        for pid in _session(proc.pid):
            os.kill(pid, signal.SIGKILL)
        raise AssertionError("processes outlived their parent (killed now)")


@POSIX
def test_sweep_workers_and_resource_tracker_end_after_kill_9(tmp_path):
    proc, _ = _start([CLI["sph"], "sweep", "b-spline", "quartic", "--particles", "12800", "--workers", "2",
                      "--out", str(tmp_path / "sw")], tmp_path, "worker processes")
    _kill_and_wait(proc, 3)  # two workers and the resource tracker


@POSIX
def test_report_worker_ends_after_kill_9(tmp_path):
    proc, _ = _start([CLI["kernelsym"], "report", "b-spline", "quartic", "--shocktube", "b-spline,quartic",
                      "--particles", "12800", "--no-pdf", "--out", str(tmp_path / "rep")], tmp_path,
                     "report: analysis")
    _kill_and_wait(proc, 2)  # the shock-tube worker and the resource tracker


def test_stale_names_are_judged_by_their_owner(tmp_path):
    dead, me = _dead_pid(), os.getpid()
    (tmp_path / f".partial-{dead}-x.json.abc.tmp").write_text("half")
    (tmp_path / f".partial-{me}-y.json.abc.tmp").write_text("being written")
    (tmp_path / f".partial-{os.getppid()}-z.tmp").write_text("a live owner")
    (tmp_path / ".partial-nopid.tmp").write_text("no pid: never judged")
    (tmp_path / ".figures-abc").mkdir()
    removed = orphans.reclaim(tmp_path)
    assert [p.name for p in removed] == [f".partial-{dead}-x.json.abc.tmp"]
    assert (tmp_path / ".figures-abc").exists()  # unstamped: only removed by a command holding the folder
    assert [p.name for p in orphans.reclaim(tmp_path, also=(".figures-",))] == [".figures-abc"]


def test_a_command_reclaims_what_a_killed_one_left_in_its_output_folder(tmp_path, capsys):
    dead = _dead_pid()
    stale = tmp_path / f".partial-{dead}-out.json.k2j3.tmp"
    stale.write_text("{")
    assert ks(["analyse", "quartic", "--json", str(tmp_path / "out.json")]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]


def test_the_report_reclaims_its_staging_folders_and_refuses_a_busy_folder(tmp_path, capsys):
    out = tmp_path / "rc"
    (out / ".figures-left").mkdir(parents=True)
    (out / ".figures-left" / "fig2.pdf").write_text("x")
    (out / ".latex-left").mkdir()
    with orphans.hold(out, "kernelsym report") as held:  # a live report writing into rc
        assert held
        assert ks(["report", "b-spline", "--shocktube", "none", "--no-pdf", "--no-figures", "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: another kernelsym report is writing into") and err.count("\n") == 1
        assert (out / ".figures-left").exists()  # not touched while its owner may be alive
    code = ks(["report", "b-spline", "--shocktube", "none", "--no-pdf", "--no-figures", "--out", str(out),
               "--quiet"])
    capsys.readouterr()
    assert code in (0, 4)  # 4: a section failed, which is not what this test is about
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")]


def test_hold_is_exclusive(tmp_path):
    with orphans.hold(tmp_path, "run") as held:
        assert held
        with pytest.raises(KernelError, match="another run is writing into"):
            with orphans.hold(tmp_path, "run"):
                pass
    with orphans.hold(tmp_path, "run") as held:  # released on leaving the block
        assert held


@POSIX
def test_watch_parent_ends_an_orphan(tmp_path):
    child = ("import os, subprocess, sys, time; "
             "p = subprocess.Popen([sys.executable, '-c', 'from kernelsym.orphans import watch_parent; import time; "
             "watch_parent(); print(1, flush=True); time.sleep(600)'], stdout=sys.stdout); time.sleep(600)")
    proc = subprocess.Popen([sys.executable, "-c", child], stdout=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": str(ROOT)}, start_new_session=True)
    assert proc.stdout.readline().strip() == "1"  # the grandchild watches its parent now
    _kill_and_wait(proc, 1)


@POSIX
def test_a_killed_reports_staging_folder_is_reclaimed_by_the_next_report(tmp_path, capsys):
    out = tmp_path / "rc"
    proc, _ = _start([CLI["kernelsym"], "report", "b-spline", "--shocktube", "none", "--no-pdf", "--out", str(out)],
                     tmp_path, "report: analysis")

    def staging():
        return [p.name for p in out.iterdir() if p.name.startswith(".figures-")] if out.exists() else []

    if not poll(lambda: staging() or proc.poll() is not None):
        proc.kill()
        raise AssertionError("the report never drew its figures")
    proc.kill()  # kill -9 while Figs. 2-6 are drawn into the staging folder
    proc.wait()
    left = staging()
    assert left, "the report ended before it could be killed while drawing"
    code = ks(["report", "b-spline", "--shocktube", "none", "--no-pdf", "--no-figures", "--quiet", "--out", str(out)])
    capsys.readouterr()
    assert code in (0, 4) and staging() == []


def test_code_cache_reclaims_a_dead_writers_partial_files(tmp_path, monkeypatch):
    """A ``.partial-<pid>-`` file of a dead process in the code cache goes on the first use of the folder."""
    from kernelsym.numeric import generated

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True, check=True).stdout.strip()
    stale = tmp_path / f".partial-{dead}-k_b_spline.py"
    stale.write_text("half")
    mine = tmp_path / f".partial-{os.getpid()}-k_live.py"
    mine.write_text("in progress")
    monkeypatch.setenv("KERNELSYM_CACHE", str(tmp_path))
    monkeypatch.setattr(generated, "_RECLAIMED", set())
    assert generated.cache_dir() == tmp_path
    assert not stale.exists() and mine.exists()


def test_a_new_output_folder_appears_whole_or_not_at_all(tmp_path):
    """kernelsym.outfiles.whole_folder: a new folder is staged and renamed at the end; an exception (a Ctrl-C)
    inside the block removes the stage and leaves no folder; an existing folder is written in place; a stage a
    killed process left (a dead pid) is removed by the next call."""
    from kernelsym.outfiles import whole_folder

    target = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        with whole_folder(target) as folder:
            (folder / "a.json").write_text("{}")
            raise KeyboardInterrupt
    assert not target.exists() and list(tmp_path.iterdir()) == []
    dead = tmp_path / ".partial-999999999-out"
    dead.mkdir()
    with whole_folder(target) as folder:
        assert folder != target and folder.name.startswith(".partial-")
        (folder / "a.json").write_text("{}")
        assert not target.exists()
    assert (target / "a.json").read_text() == "{}" and not dead.exists()
    with whole_folder(target) as folder:
        assert folder == target
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
