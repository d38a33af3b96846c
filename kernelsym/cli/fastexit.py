"""Leave a command-line process without the interpreter's teardown.

Once a command has returned, CPython's normal exit frees every module and object one by one; after
SymPy and numba/LLVM are loaded that takes about half a second on this project's commands
(measured: ``kernelsym criteria --all`` spent 0.5-0.6 s between the end of ``main`` and the end of the
process; atexit handlers took 1 ms of it). Nothing in that teardown is a side effect the commands
rely on: their files are written and closed (atomically) before ``main`` returns. :func:`exit_now`
does what the interpreter's exit does that matters and then ends the process at once:

1. runs ``threading``'s exit hooks (which stop idle thread pools) and waits for the non-daemon
   threads, as the interpreter does first at exit (``threading._shutdown``);
2. runs the ``atexit`` handlers (which include ``weakref.finalize`` objects such as temporary folders);
3. flushes stdout and stderr (a closed pipe changes a 0 exit code into 141, as ``dispatch`` does);
4. ``os._exit(code)``.

It is used only by the ``python -m kernelsym.cli`` / ``python -m sph.cli`` entry points and the
installed ``kernelsym`` / ``sph`` scripts (:func:`run`), never inside the library or by ``main``
(tests call ``main`` in-process). Under a profiler or a tracer (cProfile, coverage, a debugger), or
with ``KERNELSYM_FULL_EXIT=1``, it falls back to the normal ``SystemExit`` so that their reports
are written.
"""

from __future__ import annotations

import atexit
import os
import sys
import threading

EXIT_PIPE = 141


def _normal_exit_wanted() -> bool:
    return (os.environ.get("KERNELSYM_FULL_EXIT") == "1" or sys.getprofile() is not None
            or sys.gettrace() is not None)


def exit_now(code: int | None) -> None:
    """End the process with ``code`` (None -> 0) after threads, atexit handlers and the std streams."""
    code = 0 if code is None else int(code)
    if _normal_exit_wanted():
        raise SystemExit(code)
    shutdown = getattr(threading, "_shutdown", None)
    if shutdown is not None and threading.current_thread() is threading.main_thread():
        shutdown()  # what the interpreter calls first: threading's exit hooks (thread pools), then the joins
    else:
        current = threading.current_thread()
        for thread in threading.enumerate():
            if thread is not current and not thread.daemon and thread.is_alive():
                thread.join()
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None:
                stream.flush()
        except (OSError, ValueError):
            if stream is sys.stdout and code == 0:
                code = EXIT_PIPE
    os._exit(code)


def run(main) -> None:
    """``exit_now(main())``: the body of a ``__main__`` module or an installed script."""
    exit_now(main())
