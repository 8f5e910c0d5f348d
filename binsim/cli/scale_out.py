"""``--workers`` / ``--scheduler``: where the scene tasks of ``generate``, ``eval`` and ``stress`` run."""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import Executor
from contextlib import contextmanager
from typing import Iterator


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--workers K`` (local processes) and ``--scheduler ADDRESS|local:K`` (Dask), one or the other."""
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=1, help="local worker processes (default 1: this process)")
    where.add_argument(
        "--scheduler", default=None, metavar="ADDRESS|local:K",
        help="run the tasks on a Dask cluster: a scheduler's address (tcp://HOST:8786), or local:K for a "
             "local cluster of K processes; data and run folders must be on storage all workers see",
    )


def check_arguments(args: argparse.Namespace) -> None:
    """Refuse a ``--workers`` count beyond this machine, or a malformed ``--scheduler`` (without
    connecting), before any work."""
    from binsim.scaleout.scheduler_address import check_process_count, local_workers, tcp_host_port

    check_process_count(args.workers, "--workers")
    if args.scheduler is not None and local_workers(args.scheduler) is None:
        tcp_host_port(args.scheduler)


@contextmanager
def opened_executor(args: argparse.Namespace) -> Iterator[Executor]:
    """The executor the options ask for, shut down (pending tasks cancelled) on leaving.

    On Dask, prints the dashboard's address to stderr when the scheduler serves one.
    """
    from binsim.scaleout.executors import make_executor

    check_arguments(args)
    executor = make_executor(args.workers, args.scheduler)
    try:
        dashboard = getattr(executor, "dashboard", None)
        if dashboard:
            print(f"dask dashboard: {dashboard}", file=sys.stderr)
        yield executor
    finally:
        executor.shutdown(cancel_futures=True)
