"""A wall-clock limit on a block of SymPy work, enforced with SIGALRM; shared by the parser and the analysis.

SymPy computes eagerly, and some of its calls (assumption queries, ``integrate``, ``limit``,
``solveset``) can run for minutes on short input.  :class:`time_limit` interrupts such a block: a
SIGALRM handler raises a private ``BaseException`` inside it (SymPy's ``except Exception`` clauses
cannot swallow it), repeated every 0.1 s in case one is lost (e.g. in a finaliser), and the context
manager turns its own alarm into :class:`OutOfTime` when the block ends.

Limits nest: a limit over the whole analysis holds while the analysis's own per-call limits (5 s
for one integral, then a numeric fallback) come and go inside it. The active limits form a stack
of deadlines and the one interval timer is armed for the nearest; when it fires, the *outermost*
expired limit is the one raised, so an inner ``except OutOfTime`` (a fallback) cannot swallow the
end of an outer budget: the alarm passes through inner blocks unconverted until its own context
manager turns it into :class:`OutOfTime`. Somebody else's interval timer is never clobbered: when
one is running as the first limit is entered, the limits stay unarmed.

Where signals cannot be used (a thread other than the main one, a platform without
``setitimer`` such as Windows) the block runs *without* a limit; this is not silent: a
:class:`TimeLimitWarning` says so once per process, and :func:`enforced` tells the caller.
"""

import signal
import threading
import time
import warnings

__all__ = ["OutOfTime", "TimeLimitWarning", "enforced", "time_limit"]

_REPEAT = 0.1  # seconds between alarms after the first, until the block ends
_stack: list = []  # the armed limits, outermost first
_state = {"previous": None, "warned": False}


class OutOfTime(BaseException):
    """The block under :class:`time_limit` ran out of time (a BaseException, so ``except Exception`` passes it)."""


class TimeLimitWarning(UserWarning):
    """A time limit could not be enforced here (not the main thread, or no SIGALRM on this platform)."""


class _Alarm(BaseException):
    """Raised by the SIGALRM handler inside the block; ``args[0]`` is the :class:`time_limit` that expired."""


def enforced() -> bool:
    """True where :class:`time_limit` can interrupt a block: the main thread of a process with ``setitimer``."""
    return hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()


def _arm() -> None:
    """Arm the interval timer for the nearest deadline on the stack."""
    delay = min(limit.deadline for limit in _stack) - time.monotonic()
    signal.setitimer(signal.ITIMER_REAL, max(delay, 1e-3), _REPEAT)


class time_limit:
    """Interrupt the ``with`` block with :class:`OutOfTime` after ``seconds`` of wall-clock time.

    Parameters
    ----------
    seconds : float
        The budget; the block is interrupted at the first alarm and again every 0.1 s until it ends.
    """

    def __init__(self, seconds: float):
        self.seconds = seconds
        self.armed = False
        self.deadline = 0.0

    def __enter__(self):
        if not enforced():
            if not _state["warned"]:
                _state["warned"] = True
                warnings.warn("time limits on SymPy work are not enforced outside the main thread of a POSIX "
                              "process: a hostile expression may run for a long time here", TimeLimitWarning,
                              stacklevel=2)
            return self
        if not _stack:
            if signal.getitimer(signal.ITIMER_REAL) != (0.0, 0.0):
                return self  # somebody else's timer: leave it alone, run unlimited
            _state["previous"] = signal.signal(signal.SIGALRM, _on_alarm)
        self.deadline = time.monotonic() + self.seconds
        self.armed = True
        _stack.append(self)
        _arm()
        return self

    def __exit__(self, kind, error, traceback) -> bool:
        if not self.armed:
            return False
        self.armed = False
        signal.setitimer(signal.ITIMER_REAL, 0)
        if self in _stack:
            del _stack[_stack.index(self):]  # an inner limit left unexited by an exception goes with it
        if _stack:
            _arm()
        else:
            signal.signal(signal.SIGALRM, _state["previous"])
        if isinstance(error, _Alarm) and error.args[0] is self:
            raise OutOfTime(f"over {self.seconds:g} s") from None
        return False


def _on_alarm(signum, frame) -> None:
    # never inside __enter__/__exit__: an alarm there would escape unconverted, or leave the timer running
    if frame is not None and frame.f_code in _OWN_CODE:
        return
    now = time.monotonic()
    expired = next((limit for limit in _stack if limit.armed and limit.deadline <= now), None)
    if expired is not None:
        raise _Alarm(expired)
    if _stack:
        _arm()  # woken for an inner limit that has already ended: re-arm for the nearest


_OWN_CODE = (time_limit.__enter__.__code__, time_limit.__exit__.__code__, _arm.__code__)
