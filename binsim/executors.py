"""Executors for maps over scenes: in-process for one worker, a spawn-based process pool otherwise.

A Dask cluster plugs in through ``distributed.Client(address).get_executor()``; any
``concurrent.futures.Executor`` works.
"""

from __future__ import annotations

from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from multiprocessing import get_context
from typing import Any, Callable, Iterable, Iterator

from binsim.worker_watchdog import exit_with_parent


class InlineExecutor(Executor):
    """Runs each submitted call immediately in the calling process (one worker, no pickling)."""

    def submit(self, fn, /, *args, **kwargs) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as err:  # handed to the caller through the future, as executors do
            future.set_exception(err)
        return future


def make_executor(workers: int, scheduler: str | None = None) -> Executor:
    """An executor for ``workers`` processes, or a Dask client's executor for ``scheduler``."""
    if scheduler:
        try:
            from distributed import Client
        except ImportError as err:
            raise ImportError(
                f"--scheduler {scheduler} needs Dask: pip install 'distributed' ({err})"
            ) from None
        return Client(scheduler).get_executor()
    if workers <= 1:
        return InlineExecutor()
    # spawn, not fork: a forked child must not inherit the parent's OpenGL state.
    return ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"), initializer=exit_with_parent)


def results_in_window(
    pool: Executor, calls: Iterable[tuple[Any, Callable, tuple]], *, window: int
) -> Iterator[tuple[Any, Any]]:
    """Submit ``(key, fn, args)`` calls keeping at most ``window`` in flight; yield ``(key, result)``
    as each finishes (completion order), so the caller can record every result at once.

    With :class:`InlineExecutor` and ``window=1`` each call runs, and is yielded, before the next
    is submitted: a kill loses only the call in flight.
    """
    pending: dict[Future, Any] = {}
    for key, fn, args in calls:
        pending[pool.submit(fn, *args)] = key
        yield from _collect(pending, keep=window - 1)
    yield from _collect(pending, keep=0)


def _collect(pending: dict[Future, Any], *, keep: int) -> Iterator[tuple[Any, Any]]:
    """Wait until at most ``keep`` futures of ``pending`` are left, yielding the finished ones."""
    while len(pending) > keep:
        finished, _ = wait(pending, return_when=FIRST_COMPLETED)
        for future in finished:
            yield pending.pop(future), future.result()
