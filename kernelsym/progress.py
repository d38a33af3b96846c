"""Progress of long waits: the library says what it waits for, the CLI decides whether to show it.

Library code calls :func:`say` (``say("compiling the pair loops for b-spline")``) before a stage
that can take seconds; nothing is printed unless a caller has installed a sink with
:func:`reporting` (the CLI installs one that writes to stderr, or none with ``--quiet``). This
keeps side effects at the edges: without a sink :func:`say` does nothing.
"""

from __future__ import annotations

from contextlib import contextmanager

_sink = None


def say(message: str) -> None:
    """Pass ``message`` (one line, no trailing newline) to the installed sink, if any."""
    if _sink is not None:
        _sink(message)


@contextmanager
def reporting(sink):
    """Install ``sink(line)`` (or None: silent) for the duration of the ``with`` block."""
    global _sink
    previous, _sink = _sink, sink
    try:
        yield
    finally:
        _sink = previous


@contextmanager
def waiting(message: str, after: float = 1.0):
    """Say ``message`` if the ``with`` block is still running after ``after`` seconds (a timer thread).

    For stages that are usually instant (a cached compilation) but can take long (a cold one):
    the line appears only when the wait is real.
    """
    if _sink is None:
        yield
        return
    import threading

    timer = threading.Timer(after, _sink, args=(message,))
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()
