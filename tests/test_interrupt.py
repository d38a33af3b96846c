"""Interrupting `kernelsym report` and `sph sweep` (a real subprocess and a real signal).

Ctrl-C in a terminal sends SIGINT to the whole process group; `kill PID` sends SIGTERM to the
parent alone. Either way the command stops within seconds, prints one line, leaves no worker
process (the session is scanned through /proc) and no staging folder or temporary file.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists() or os.name != "posix",
                                reason="needs POSIX signals and /proc to find left-over processes")


def _session(sid: int) -> list[int]:
    """Live processes of session ``sid`` (zombies excluded)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[3]) == sid and fields[0] != "Z":  # fields: state ppid pgrp session ...
            found.append(int(entry.name))
    return found


def _start(argv: list[str], cwd: Path, ready: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-c", argv[0], *argv[1:]], cwd=cwd, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    lines, deadline = [], time.monotonic() + 120
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line:
            break
        lines.append(line)
        if ready in line:
            return proc, lines
    proc.kill()
    raise AssertionError(f"never saw {ready!r}: {''.join(lines)}")


def _interrupt(proc, lines, how: str) -> tuple[int, list[str], float]:
    time.sleep(1.5)  # the workers are busy by now, with runs that take ~10 s: stopping must not wait for them
    t0 = time.monotonic()
    if how == "SIGINT":
        os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C does: the whole foreground group
    else:
        os.kill(proc.pid, signal.SIGTERM)
    try:
        _, err = proc.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        raise AssertionError("did not stop within 20 s") from None
    return proc.returncode, lines + err.splitlines(keepends=True), time.monotonic() - t0


CLI = {"kernelsym": "import sys; from kernelsym.cli import main; sys.exit(main())",
       "sph": "import sys; from sph.cli import main; sys.exit(main())"}


@pytest.mark.parametrize("how", ["SIGINT", "SIGTERM"])
def test_report_stops_cleanly(tmp_path, how):
    out = tmp_path / "rep"
    proc, lines = _start([CLI["kernelsym"], "report", "b-spline", "quartic", "--shocktube", "b-spline,quartic",
                          "--particles", "12800", "--no-pdf", "--out", str(out)], tmp_path, "report: analysis")
    code, err, took = _interrupt(proc, lines, how)
    assert code == (130 if how == "SIGINT" else 143), err
    assert took < 5, f"took {took:.1f} s to stop"
    assert "Traceback" not in "".join(err), "".join(err)
    assert err[-1].strip() == ("error: interrupted" if how == "SIGINT" else "error: terminated")
    assert [line for line in err if line.startswith("error:")] == [err[-1]]
    time.sleep(0.5)
    assert _session(proc.pid) == [], "a worker process was left running"
    assert sorted(p.name for p in out.iterdir() if p.name.startswith(".")) == []  # no staging folder or temp file


@pytest.mark.parametrize("how", ["SIGINT", "SIGTERM"])
def test_sweep_stops_cleanly(tmp_path, how):
    proc, lines = _start([CLI["sph"], "sweep", "b-spline", "quartic", "--particles", "12800",
                          "--workers", "2", "--out", str(tmp_path / "sw")], tmp_path, "worker processes")
    code, err, took = _interrupt(proc, lines, how)
    assert code == (130 if how == "SIGINT" else 143), err
    assert took < 5, f"took {took:.1f} s to stop"
    assert "Traceback" not in "".join(err), "".join(err)
    assert [line for line in err if line.startswith("error:")] == [err[-1]]
    time.sleep(0.5)
    assert _session(proc.pid) == [], "a worker process was left running"
    assert not (tmp_path / "sw").exists()  # nothing written: the sweep did not finish
