"""Independent tasks shared by a few threads, results in input order."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import Callable, Sequence, TypeVar

Item = TypeVar("Item")
Result = TypeVar("Result")


def map_on_threads(task: Callable[[Item], Result], items: Sequence[Item], threads: int) -> list[Result]:
    """``[task(x) for x in items]``, the items shared by ``threads`` threads.

    For tasks that depend on their own item alone (their random streams seeded per item) and
    spend their time in code that releases the GIL (numba's ``nogil`` kernels, numpy's loops):
    they then run side by side with the same results, in the same order, at any thread count.
    """
    if threads == 1 or len(items) < 2:
        return [task(x) for x in items]
    with ThreadPoolExecutor(max_workers=min(threads, len(items))) as pool:
        return list(pool.map(task, items))
