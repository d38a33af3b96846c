"""Where independent runs execute: in-process, on a process pool, or on a Dask cluster.

:func:`execute` maps a function over tasks and returns the results in task order, calling
``on_result`` as each one finishes (in completion order: progress). A task whose future
fails (a worker died, a task did not pickle) becomes ``on_error(task, exc)``: one bad run
never stops the others.

* ``workers=1``: a plain loop in this process.
* ``workers=K > 1``: a :class:`concurrent.futures.ProcessPoolExecutor` of K ``spawn``ed
  processes (``fork`` after numba has started its threading layer is unsafe); each worker
  loads the compiled kernels from numba's on-disk cache (``cache=True``), so the caller
  warms the cache once, in this process, before the pool starts.
* ``scheduler="host:port"``: a Dask distributed cluster (``dask.distributed`` imported here,
  lazily; it is the optional ``dask`` extra).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence

from kernelsym.errors import KernelError

DASK_MISSING = "install the dask extra: pip install '.[dask]'"


def default_workers() -> int:
    """The number of CPUs (``os.cpu_count()``, at least 1)."""
    return max(1, os.cpu_count() or 1)


def execute(fn: Callable, tasks: Sequence, *, workers: int | None = None, scheduler: str | None = None,
            on_result: Callable | None = None, on_error: Callable | None = None,
            order: Sequence[int] | None = None) -> list:
    """``[fn(t) for t in tasks]``, run in-process, on a process pool or on Dask (see the module doc).

    Parameters
    ----------
    fn : callable
        A module-level (picklable) function of one task.
    workers : int, optional
        Process-pool size (default :func:`default_workers`); 1 runs in this process.
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://host:port``); overrides ``workers``.
    on_result : callable, optional
        Called with each result as it finishes.
    on_error : callable, optional
        ``on_error(task, exc) -> result`` for a task whose execution itself failed (default: re-raise).
    order : sequence of int, optional
        The order in which to submit the tasks (e.g. the most expensive first); results keep task order.
    """
    workers = default_workers() if workers is None else workers
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise KernelError(f"workers must be an integer >= 1, got {workers!r}")
    order = list(range(len(tasks))) if order is None else list(order)
    if sorted(order) != list(range(len(tasks))):
        raise KernelError("order must be a permutation of the task indices")
    if scheduler is not None:
        return _dask(fn, tasks, scheduler, on_result, on_error, order)
    if workers == 1 or len(tasks) <= 1:
        return _serial(fn, tasks, on_result, on_error, order)
    return _processes(fn, tasks, min(workers, len(tasks)), on_result, on_error, order)


def _finish(results, i, get, task, on_result, on_error):
    try:
        results[i] = get()
    except Exception as exc:  # any failure of one task is that task's result
        if on_error is None:
            raise
        results[i] = on_error(task, exc)
    if on_result is not None:
        on_result(results[i])


def _serial(fn, tasks, on_result, on_error, order) -> list:
    results = [None] * len(tasks)
    for i in order:
        _finish(results, i, lambda i=i: fn(tasks[i]), tasks[i], on_result, on_error)
    return results


def _processes(fn, tasks, workers, on_result, on_error, order) -> list:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    results = [None] * len(tasks)
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(fn, tasks[i]): i for i in order}
        for future in as_completed(futures):
            i = futures[future]
            _finish(results, i, future.result, tasks[i], on_result, on_error)
    return results


def _client(address: str):
    """A Client of the scheduler at ``address`` and dask's ``as_completed``."""
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise KernelError(DASK_MISSING) from None
    try:
        return Client(address, timeout="10s"), as_completed
    except (OSError, TimeoutError, ValueError) as exc:
        raise KernelError(f"cannot reach the dask scheduler at {address!r}: {exc}") from None


def _dask(fn, tasks, address, on_result, on_error, order) -> list:
    results = [None] * len(tasks)
    client, as_completed = _client(address)
    with client:
        futures = {}
        for i in order:
            futures[client.submit(fn, tasks[i], pure=False, priority=len(tasks) - len(futures))] = i
        for future in as_completed(list(futures)):
            i = futures[future]
            _finish(results, i, future.result, tasks[i], on_result, on_error)
    return results
