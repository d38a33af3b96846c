"""A second process that compiles solver code into numba's cache while this one compiles the kernel.

numba compiles on one core. Before its first step a shock tube with empty caches compiles two
things that do not depend on each other:

* the time loop (:func:`sph.solver.integrate.advancer`), the same for every kernel (about 2.5 s);
* the kernel's own code (about 1.5 s): ``w`` and ``dw``, the two block functions of
  :mod:`sph.solver.loops`, and the lattice sums of the scene's criteria.

A compile helper is :mod:`sph.solver.compilehelper` in a new process: the same interpreter, environment and numba
cache as this process. It reads jobs on its stdin, one per line, compiles each into numba's on-disk
cache and answers each on its stdout. When this process needs a function a job was sent for, it
waits for the answer (:func:`wait`) and then asks numba for the function as always: numba loads it
from its cache, checked as every cached function is (source stamp, signature, CPU). Nothing else is
shared: no compiled code crosses the pipe, so a helper that fails, is killed, or does not answer
within :data:`TIMEOUT` only costs time (this process then compiles the function itself: the same
code, the same result). A job is only sent for a function that is not yet in numba's cache index
(:func:`cached`).

Jobs (one line each, fields separated by tabs, answered ``done<TAB><job>`` or ``failed<TAB><job>``):

* ``advance 0`` / ``advance 1``: the serial / parallel time loop;
* ``force KERNEL LOOPS``: the force block of a kernel: ``KERNEL`` the path of its generated module
  (:mod:`kernelsym.numeric.codegen`), ``LOOPS`` the path of its rendered pair loops
  (:mod:`sph.solver.loopgen`), both written by this process and verified again by the helper.

Helpers run only inside a :func:`session` (the ``sph shocktube`` command opens one; the library never
starts a process on its own) and end with it: the session closes the helper's stdin and reaps it.
A helper also ends when its parent is gone (it checks every 0.2 s), on Ctrl-C like its parent (the
same process group), and writes nothing but numba's cache. ``SPH_COMPILE_HELPER=0`` turns helpers off.
"""

from __future__ import annotations

import os
import select
import subprocess
import sys
import time
from contextlib import contextmanager

TIMEOUT = 120.0
"""Seconds this process waits for one answer before it compiles the function itself."""

_ENTRY = "import sys; sys.path.insert(0, sys.argv[1]); from sph.solver.compilehelper import main; main()"
"""How the helper starts: ``python -c _ENTRY <the folder holding this sph package>``."""

_session = {"open": False, "helper": None}
_log: list[dict] = []  # every job this process waited for: {"job": kind, "answer": "done" | "failed" | "none"}


def enabled() -> bool:
    """True inside a :func:`session`, unless ``SPH_COMPILE_HELPER=0``."""
    return _session["open"] and os.environ.get("SPH_COMPILE_HELPER", "1") != "0"


@contextmanager
def session():
    """Allow a compile helper inside the block (started on first need); end it on leaving the block."""
    outer = _session["open"]
    _session["open"] = True
    try:
        yield
    finally:
        _session["open"] = outer
        if not outer:
            close()


class Helper:
    """The parent's side of one helper process: the pipe, the jobs sent and the answers read."""

    def __init__(self):
        import sph

        root = os.path.dirname(os.path.dirname(os.path.abspath(sph.__file__)))  # this very package
        # the same cwd and environment (relative cache paths mean the same), this package first on the path
        # (before an unrelated 'sph' folder in the cwd)
        self.process = subprocess.Popen(
            [sys.executable, "-c", _ENTRY, root], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL, text=True, bufsize=1)
        self.sent: set[str] = set()
        self.answers: dict[str, bool] = {}

    def send(self, job: str) -> bool:
        if "\n" in job:
            return False
        try:
            self.process.stdin.write(job + "\n")
            self.process.stdin.flush()
        except (OSError, ValueError):
            return False
        self.sent.add(job)
        return True

    def busy(self) -> bool:
        """True while a job sent has no answer yet."""
        return bool(self.sent - set(self.answers))

    def wait(self, job: str, timeout: float = TIMEOUT) -> bool:
        """Read answers until ``job``'s; True when it was done (False: failed, helper gone, or out of time)."""
        deadline = time.monotonic() + timeout
        out = self.process.stdout
        while job not in self.answers:
            left = deadline - time.monotonic()
            try:
                if left <= 0 or not select.select([out], [], [], left)[0]:
                    return False
                line = out.readline()
            except (OSError, ValueError):  # a pipe select cannot wait on (not POSIX), or closed
                return False
            if not line:  # the helper is gone
                return False
            verdict, _, name = line.rstrip("\n").partition("\t")
            self.answers[name] = verdict == "done"
        return self.answers[job]

    def close(self) -> None:
        """Close the helper's stdin and reap it; a helper still compiling a job nobody waited for (the run
        stopped early) is killed at once (numba replaces a cache file atomically: nothing half written stays)."""
        try:
            self.process.stdin.close()
        except OSError:
            pass
        if self.busy():
            self.process.kill()
        try:
            self.process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        self.process.stdout.close()


def _helper(start: bool) -> Helper | None:
    helper = _session["helper"]
    if helper is None and start and enabled():
        try:
            helper = _session["helper"] = Helper()
        except OSError:
            return None
    return helper


def start() -> None:
    """Start the session's helper now (it imports numba and readies its compiler while this process works)."""
    _helper(True)


def submit(job: str, only_if_idle: bool = False) -> bool:
    """Send ``job`` to the session's helper (started if need be); False when no helper takes it.

    ``only_if_idle``: send it only to a helper with no unanswered job (else this process is faster).
    """
    if not enabled():
        return False
    helper = _helper(True)
    if helper is None or (only_if_idle and helper.busy()):
        return False
    return job in helper.sent or helper.send(job)


def wait(job: str) -> None:
    """Wait for ``job``'s answer if it was sent (nothing to do otherwise); whatever it says, numba
    then loads the function from its cache or compiles it. The answer goes to :func:`log`."""
    helper = _session["helper"]
    if helper is not None and job in helper.sent and not any(e["line"] == job for e in _log):
        done = helper.wait(job)
        answer = "done" if done else ("failed" if job in helper.answers else "none")
        _log.append({"job": job.split("\t")[0], "answer": answer, "line": job})


def log() -> list[dict]:
    """``{"job", "answer"}`` of every job this process waited for, in order ("none": no answer came)."""
    return [{"job": e["job"], "answer": e["answer"]} for e in _log]


def close() -> None:
    """End the session's helper, if one was started."""
    helper, _session["helper"] = _session["helper"], None
    if helper is not None:
        helper.close()


def cached(py_func, args) -> bool:
    """True when numba's cache index for ``py_func`` holds an entry for the argument types ``args``.

    Reads the index through numba's own reader (``FunctionCache``, private API; any failure reads
    as False: a helper then compiles what was perhaps cached, which costs time, never a result).
    """
    try:
        from numba.core.caching import FunctionCache

        index = FunctionCache(py_func)._cache_file._load_index()
        return any(key[0] == args or getattr(key[0], "args", None) == args for key in index)
    except Exception:  # noqa: BLE001 - a private API: treat anything unexpected as "not cached"
        return False


def advance_job(parallel: bool) -> str:
    """The job line of the serial or parallel time loop."""
    return f"advance\t{int(parallel)}"


def force_job(kernel_path, loops_path) -> str:
    """The job line of a kernel's force block (see the module docstring)."""
    return "\t".join(("force", str(kernel_path), str(loops_path)))
