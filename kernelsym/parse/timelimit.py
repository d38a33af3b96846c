"""A wall-clock limit on a block of SymPy work, enforced with SIGALRM; shared by the parser and the analysis.

SymPy computes eagerly, and some of its calls (assumption queries, ``integrate``, ``limit``,
``solveset``) can run for minutes on short input.  :class:`time_limit` interrupts such a block: a
SIGALRM handler raises a private ``BaseException`` inside it (SymPy's ``except Exception`` clauses
cannot swallow it), repeated every 0.1 s in case one is lost (e.g. in a finaliser), and the context
manager turns its own alarm into :class:`OutOfTime` when the block ends.

The limit is armed only in the main thread of a POSIX process and only when no interval timer is
running.  A nested limit, or somebody else's timer, is therefore never clobbered: the inner block runs
under the outer limit alone, and the outer alarm passes through the inner ``with`` untouched (it is
not an :class:`OutOfTime` until the outer context manager converts it).  Elsewhere the block runs
unlimited.  On exit the timer is stopped and the previous SIGALRM handler restored.
"""

import signal
import threading

__all__ = ["OutOfTime", "time_limit"]

_REPEAT = 0.1  # seconds between alarms after the first, until the block ends


class OutOfTime(BaseException):
    """The block under :class:`time_limit` ran out of time (a BaseException, so ``except Exception`` passes it)."""


class _Alarm(BaseException):
    """Raised by the SIGALRM handler inside the block; ``args[0]`` is the :class:`time_limit` that armed it."""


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
        self.previous = None

    def __enter__(self):
        usable = hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()
        if usable and signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0):
            self.previous = signal.signal(signal.SIGALRM, self._on_alarm)
            self.armed = True
            signal.setitimer(signal.ITIMER_REAL, self.seconds, _REPEAT)
        return self

    def __exit__(self, kind, error, traceback) -> bool:
        if not self.armed:
            return False
        self.armed = False
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, self.previous)
        if isinstance(error, _Alarm) and error.args[0] is self:
            raise OutOfTime(f"over {self.seconds:g} s") from None
        return False

    def _on_alarm(self, signum, frame) -> None:
        # never inside __enter__/__exit__: an alarm there would escape unconverted, or leave the timer running
        if self.armed and (frame is None or frame.f_code not in _OWN_CODE):
            raise _Alarm(self)


_OWN_CODE = (time_limit.__enter__.__code__, time_limit.__exit__.__code__)
