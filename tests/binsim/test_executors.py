"""Windowed submission: results come back as they finish, never more than the window in flight."""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor

from binsim.executors import InlineExecutor, results_in_window


def test_inline_results_are_yielded_before_the_next_call_runs():
    ran = []
    calls = [(k, ran.append, (k,)) for k in range(3)]
    seen = []
    for key, _ in results_in_window(InlineExecutor(), calls, window=1):
        seen.append((key, list(ran)))
    assert seen == [(0, [0]), (1, [0, 1]), (2, [0, 1, 2])]


def test_a_pool_never_runs_more_than_the_window():
    lock, running, peak = threading.Lock(), [0], [0]

    def task(k):
        with lock:
            running[0] += 1
            peak[0] = max(peak[0], running[0])
        threading.Event().wait(0.01)
        with lock:
            running[0] -= 1
        return k * k

    with ThreadPoolExecutor(max_workers=4) as pool:
        out = dict(results_in_window(pool, [(k, task, (k,)) for k in range(12)], window=2))
    assert out == {k: k * k for k in range(12)} and peak[0] <= 2
