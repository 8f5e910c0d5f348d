"""Executors for maps over scenes: in-process for one worker, a spawn-based process pool, or Dask.

A Dask cluster plugs in through :func:`binsim.cluster.connect` (``scheduler=``); any
``concurrent.futures.Executor`` works.
"""

from __future__ import annotations

from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from multiprocessing import get_context
from typing import Any, Callable, Iterator, Sequence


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
    """An executor for ``workers`` processes, or one on the Dask cluster ``scheduler`` (``local:K`` or an address).

    The caller owns it: ``shutdown()`` also closes a Dask client and its local cluster.
    """
    if scheduler:
        from binsim.cluster import connect

        return connect(scheduler)
    if workers <= 1:
        return InlineExecutor()
    # spawn, not fork: a forked child must not inherit the parent's OpenGL state.
    return ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"))


def executor_slots(executor: Executor, workers: int) -> int:
    """Calls that run at once on ``executor``: a Dask cluster's worker threads, else ``workers``."""
    return getattr(executor, "slots", workers)


def results_in_order(futures: Sequence[Future], *, progress: Callable[[int], Any] | None = None) -> Iterator[Any]:
    """The results of ``futures`` in their order, each as soon as it and those before it are done.

    ``progress`` is called with 1 as each future finishes, in whatever order they finish, so a
    bar moves with the work while the caller consumes (e.g. writes) results in a fixed order.
    The first failed future, in order, raises its exception.
    """
    waiting = set(futures)
    following = 0
    while following < len(futures):
        if waiting:
            finished, waiting = wait(waiting, return_when=FIRST_COMPLETED)
            if progress:
                for _ in finished:
                    progress(1)
        while following < len(futures) and futures[following].done():
            yield futures[following].result()
            following += 1
