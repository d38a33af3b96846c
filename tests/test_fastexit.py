"""The fast exit of the command-line entry points (kernelsym.cli.fastexit)."""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SCRIPT = r"""
import atexit, sys, tempfile, threading, time, weakref
from pathlib import Path
from kernelsym.cli.fastexit import exit_now

out = Path(sys.argv[1])
atexit.register(lambda: out.joinpath("atexit").write_text("ran"))
tmp = tempfile.TemporaryDirectory(dir=out)      # cleaned by a weakref.finalize at exit
out.joinpath("tmpdir").write_text(tmp.name)

def late():
    time.sleep(0.2)
    out.joinpath("thread").write_text("joined")

threading.Thread(target=late).start()           # non-daemon: the exit waits for it
from concurrent.futures import ThreadPoolExecutor
pool = ThreadPoolExecutor(2)                     # left running: idle workers stop through threading's exit hook
pool.submit(lambda: out.joinpath("pool").write_text("done"))
sys.stdout.write("x" * 100000)                   # buffered, not flushed by the script
sys.stderr.write("tail without newline")
exit_now(int(sys.argv[2]))
"""


def _run(tmp_path, code, env=None):
    return subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path), str(code)], capture_output=True,
                          text=True, cwd=ROOT, env={**os.environ, **(env or {})}, timeout=60)


def test_exit_now_keeps_what_the_normal_exit_does(tmp_path):
    proc = _run(tmp_path, 3)
    assert proc.returncode == 3
    assert proc.stdout == "x" * 100000
    assert proc.stderr == "tail without newline"
    assert (tmp_path / "atexit").read_text() == "ran"
    assert (tmp_path / "thread").read_text() == "joined"
    assert (tmp_path / "pool").read_text() == "done"
    assert not Path((tmp_path / "tmpdir").read_text()).exists()


def test_exit_now_opt_out_is_a_normal_exit(tmp_path):
    proc = _run(tmp_path, 0, {"KERNELSYM_FULL_EXIT": "1"})
    assert proc.returncode == 0
    assert proc.stdout == "x" * 100000
    assert (tmp_path / "atexit").read_text() == "ran"


def test_module_entry_points_keep_exit_codes_and_output(tmp_path):
    for package in ("kernelsym.cli", "sph.cli"):
        proc = subprocess.run([sys.executable, "-m", package, "--version"], capture_output=True, text=True,
                              cwd=ROOT, timeout=120)
        assert proc.returncode == 0 and "kernelsym" in proc.stdout
    proc = subprocess.run([sys.executable, "-m", "kernelsym.cli", "criteria", "no-such-kernel"],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.startswith("error:") and proc.stderr.count("\n") == 1
    proc = subprocess.run([sys.executable, "-m", "kernelsym.cli", "list"], capture_output=True, text=True,
                          cwd=ROOT, timeout=120)
    full = subprocess.run([sys.executable, "-m", "kernelsym.cli", "list"], capture_output=True, text=True,
                          cwd=ROOT, timeout=120, env={**os.environ, "KERNELSYM_FULL_EXIT": "1"})
    assert proc.returncode == full.returncode == 0
    assert proc.stdout == full.stdout and "b-spline" in proc.stdout
