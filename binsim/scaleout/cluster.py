"""Dask distributed as the scale-out engine: connect to a scheduler (or start a local cluster) and
check that the workers share the client's storage.

``--scheduler ADDRESS`` connects to a running scheduler (``dask scheduler`` / ``dask worker
ADDRESS``); ``--scheduler local:K`` starts a ``distributed.LocalCluster`` of K one-thread worker
processes on this machine. Tasks are the same module-level functions the local process pool runs
(one scene per generation task, one (scene, method) per evaluation task); the client keeps the
manifest and the records, so results do not depend on which worker ran what, or when.

Datasets and run folders are passed to workers as absolute paths: they must be on storage every
worker mounts at the same path (a shared filesystem). :func:`check_workers_see` proves it with a
probe file before any work.
"""

from __future__ import annotations

import hashlib
import importlib.util
import logging
import os
import tempfile
import uuid
from concurrent.futures import Executor, Future
from pathlib import Path

from binsim.scaleout.scheduler_address import ClusterError, check_scheduler_answers, local_workers

#: How long the client waits for the scheduler's answer, and then for its first worker, seconds.
CONNECT_TIMEOUT_S = 30


class DaskExecutor(Executor):
    """A ``concurrent.futures`` executor on a Dask cluster; owns its client (and local cluster).

    Tasks are submitted impure (each call runs, even with equal arguments). A worker lost
    mid-task is replaced by the scheduler, which reruns its tasks elsewhere (up to Dask's
    ``distributed.scheduler.allowed-failures``, default 3, per task).
    """

    def __init__(self, client, cluster=None):
        self.client = client
        self._cluster = cluster
        self._executor = client.get_executor(pure=False)

    def submit(self, fn, /, *args, **kwargs) -> Future:
        return self._executor.submit(fn, *args, **kwargs)

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        """Cancel (``cancel_futures``) or wait for the submitted tasks, then close client and cluster."""
        try:
            self._executor.shutdown(wait=wait and not cancel_futures)
        finally:
            self.client.close()
            if self._cluster is not None:
                self._cluster.close()

    @property
    def slots(self) -> int:
        """Worker threads of the cluster now (what runs at once)."""
        return max(1, sum(w["nthreads"] for w in self.client.scheduler_info(n_workers=-1)["workers"].values()))

    @property
    def dashboard(self) -> str | None:
        """The dashboard's address when the scheduler serves one (it needs ``bokeh`` there)."""
        if "dashboard" not in self.client.scheduler_info(n_workers=0).get("services", {}):
            return None
        return self.client.dashboard_link if self.client.run_on_scheduler(_has_bokeh) else None


def _has_bokeh() -> bool:
    return importlib.util.find_spec("bokeh") is not None


def connect(scheduler: str) -> DaskExecutor:
    """An executor on the scheduler at ``scheduler``, or on a new local cluster for ``local:K``.

    Every step is bounded by :data:`CONNECT_TIMEOUT_S`: the scheduler's handshake
    (:func:`binsim.scaleout.scheduler_address.check_scheduler_answers`), the client's connection,
    the first worker.

    Raises
    ------
    ClusterError
        A malformed address, a ``local:K`` beyond this machine, or a step that fails or times out.
    """
    try:
        import dask
        from distributed import Client, LocalCluster
    except ImportError as err:
        raise ClusterError(
            f"--scheduler {scheduler} needs Dask: pip install 'binsim-prose[dask]' ({err})"
        ) from None
    count = local_workers(scheduler)
    if count is not None:
        cluster = LocalCluster(n_workers=count, threads_per_worker=1, processes=True, dashboard_address=":0",
                               silence_logs=logging.ERROR)
        return DaskExecutor(Client(cluster, timeout=CONNECT_TIMEOUT_S), cluster)
    check_scheduler_answers(scheduler, timeout_s=CONNECT_TIMEOUT_S)
    try:
        with dask.config.set({"distributed.comm.timeouts.connect": f"{CONNECT_TIMEOUT_S}s"}):
            client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as err:
        raise ClusterError(
            f"--scheduler {scheduler}: no Dask scheduler reachable there within {CONNECT_TIMEOUT_S} s ({err}); "
            "start one with `dask scheduler` and workers with `dask worker ADDRESS`"
        ) from None
    try:
        client.wait_for_workers(1, timeout=CONNECT_TIMEOUT_S)
    except TimeoutError:
        client.close()
        raise ClusterError(
            f"--scheduler {scheduler}: no worker joined within {CONNECT_TIMEOUT_S} s; "
            f"start workers with `dask worker {scheduler}`"
        ) from None
    return DaskExecutor(client)


def _worker_probe(folder: str, probe: str, digest: str, write: bool) -> str | None:
    """Run on each worker: None when it sees ``folder/probe`` with ``digest`` (and can write ``folder``)."""
    path = Path(folder) / probe
    try:
        content = path.read_bytes()
    except OSError as err:
        return f"cannot read {path}: {err.strerror or err}"
    if hashlib.sha256(content).hexdigest() != digest:
        return f"sees another {path} (not the client's storage)"
    if write:
        try:
            tempfile.NamedTemporaryFile(dir=folder, prefix=".worker-probe-", delete=True).close()
        except OSError as err:
            return f"cannot write {folder}: {err.strerror or err}"
    return None


def check_workers_see(executor: Executor, folder: Path, *, write: bool, probe: str | None = None) -> None:
    """Refuse a folder some Dask worker cannot see (or write, with ``write``); no-op off Dask.

    Parameters
    ----------
    folder : Path
        Absolute path of an existing folder (as the workers will be given it).
    write : bool
        The workers write there (generation); otherwise they only read (evaluation).
    probe : str, optional
        Name of an existing file in ``folder`` the workers must see with the client's content;
        default a new probe file written (and removed) by the client.

    Raises
    ------
    ClusterError
        Naming the worker, the path and what failed.
    """
    if not isinstance(executor, DaskExecutor):
        return
    folder = Path(folder)
    own = probe is None
    name = f".binsim-probe-{uuid.uuid4().hex}" if own else probe
    if own:
        (folder / name).write_bytes(os.urandom(16))
    try:
        digest = hashlib.sha256((folder / name).read_bytes()).hexdigest()
        answers = executor.client.run(_worker_probe, str(folder), name, digest, write,
                                      callback_timeout=CONNECT_TIMEOUT_S)
    except TimeoutError:
        raise ClusterError(f"{folder}: the Dask workers did not answer the storage probe within "
                           f"{CONNECT_TIMEOUT_S} s (a worker stuck or unreachable)") from None
    finally:
        if own:
            (folder / name).unlink()
    problems = [f"worker {worker} {answer}" for worker, answer in sorted(answers.items()) if answer]
    if problems:
        raise ClusterError(
            f"{folder} must be on storage every Dask worker mounts at the same path: {problems[0]}"
            + (f" (and {len(problems) - 1} more)" if len(problems) > 1 else "")
        )
