"""The compile helper process that :mod:`sph.solver.precompile` starts (:func:`main`).

It readies numba (imports, the CPU target: numba's first compile), then reads jobs on stdin, one per
line, fields separated by tabs, compiles each into numba's on-disk cache and answers
``done<TAB><job>`` or ``failed<TAB><job>`` on stdout (the job lines are those of
:func:`sph.solver.precompile.advance_job` and :func:`sph.solver.precompile.force_job`). It ends when
stdin closes or its parent is gone, quietly on Ctrl-C, and writes nothing but numba's cache.
"""

from __future__ import annotations

import os
import sys
import time


def _compile(job: list[str]) -> None:
    if job[0] == "advance" and len(job) == 2:
        from sph.solver.integrate import advancer

        advancer(job[1] == "1")
    elif job[0] == "force" and len(job) == 3:
        from kernelsym.numeric.generated import load_verified
        from sph.solver import passes
        from sph.solver.loopgen import load_loops

        load_verified(job[1])
        load_loops(job[2]).force_block.compile(passes.FORCE_BLOCK.signature.args)
    else:
        raise ValueError(f"unknown job {job!r}")


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(0.2)
    os._exit(0)


def main() -> None:
    """The helper: ready numba, then compile the jobs read on stdin until it closes."""
    import signal
    import threading

    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:  # not when started with SIGINT ignored
        signal.signal(signal.SIGINT, signal.SIG_DFL)  # Ctrl-C ends it quietly, like its parent
    threading.Thread(target=_watch_parent, args=(os.getppid(),), daemon=True).start()
    from kernelsym.cli import leanimports

    leanimports.install()
    from numba import njit

    import sph.solver.integrate  # noqa: F401 - what the jobs need, imported while the parent works

    njit(lambda x: x + 1.0)(1.0)  # numba's first compile readies its target (about 0.2 s)
    for line in sys.stdin:
        job = line.rstrip("\n").split("\t")
        if not job[0]:
            continue
        try:
            _compile(job)
            verdict = "done"
        except Exception:  # noqa: BLE001 - the parent compiles the function itself
            verdict = "failed"
        sys.stdout.write(verdict + "\t" + "\t".join(job) + "\n")
        sys.stdout.flush()
    sys.stdout.flush()
    os._exit(0)  # no teardown: nothing to save


if __name__ == "__main__":
    main()
