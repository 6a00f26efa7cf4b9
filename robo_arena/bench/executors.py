"""Executors for grids and population evaluation, behind one ``concurrent.futures`` interface.

:func:`make_executor` returns a :class:`concurrent.futures.Executor` (``submit``, ``map``,
``shutdown``, usable as a context manager):

* ``"serial"`` (default): :class:`SerialExecutor`, runs each call in this process, at once;
* ``"process"``: a :class:`concurrent.futures.ProcessPoolExecutor` of ``n_workers`` processes;
* ``"dask"``: :class:`DaskExecutor`, a ``distributed.Client`` wrapped. With ``scheduler`` (an
  address such as ``tls://host:8786``) it connects to that cluster, with the TLS settings of
  Dask's configuration (``distributed.comm.tls.*``, see ``docs/distributed.md``); with
  ``client`` it uses that client; otherwise it starts :func:`local_cluster`, closed again on
  ``shutdown``.

Every worker of the pool and of the local cluster runs one thread of numeric work: the
thread-count variables of OpenMP, MKL, OpenBLAS and numba (:data:`THREAD_LIMITS`) are 1 in its
environment and torch, where a worker has imported it, gets ``torch.set_num_threads(1)``, so
that n workers on n cores do not each start a pool of n threads. The local cluster's workers
get the variables before they start (Dask's ``distributed.nanny.pre-spawn-environ``); the
pool's workers set them in their initializer (:func:`limit_worker_threads`), which is in time
for what a task imports later (torch, numba's threads) but not for the BLAS that numpy has
already loaded in a forked worker (its calls here are too small to be threaded).

The local cluster listens on 127.0.0.1 only and serves no HTTP: the scheduler's and workers'
HTTP routes are emptied and their HTTP listeners closed once the cluster is up (Dask always
opens one, whatever ``dashboard_address`` says). Its scheduler port itself is plain TCP on
loopback, which every user of the host can reach; on a shared host use a cluster of your own
with TLS (``docs/distributed.md``).

Any other ``concurrent.futures.Executor`` (a Ray or MPI pool) can be passed to the grid or to
:func:`~baselines.evaluation.runner.run_evolution` directly. :func:`n_workers_of` says how many
tasks an executor runs at once; results never depend on the executor or the chunking.
"""

from __future__ import annotations

import concurrent.futures
import inspect
import logging
import os
import sys
from collections.abc import Callable, Iterable, Iterator
from typing import Any

KINDS = ("serial", "process", "dask")
DASK_INSTALL = 'pip install "robo-arena[distributed]"'
NO_HTTP = {"distributed.scheduler.http.routes": [], "distributed.worker.http.routes": []}

THREAD_LIMITS = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                 "NUMBA_NUM_THREADS": "1"}

log = logging.getLogger(__name__)


def limit_worker_threads() -> None:
    """Initializer of pool workers: one thread of numeric work (see the module docstring)."""
    os.environ.update(THREAD_LIMITS)
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)


class SerialExecutor(concurrent.futures.Executor):
    """A tiny in-process executor: ``submit`` runs the call at once and returns a done Future."""

    n_workers = 1

    def submit(self, fn: Callable, /, *args, **kwargs) -> concurrent.futures.Future:
        future: concurrent.futures.Future = concurrent.futures.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as error:  # noqa: BLE001 - delivered through the Future, as a pool does
            future.set_exception(error)
        return future

    def map(self, fn: Callable, *iterables, timeout=None, chunksize=1) -> Iterator:
        return map(fn, *iterables)  # lazy and in order, errors raised where they happen


def _import_distributed():
    try:
        import distributed
    except ImportError as error:
        raise ImportError(f"the 'dask' executor needs dask.distributed: {DASK_INSTALL}") from error
    return distributed


def _close_http(dask_scheduler=None, dask_worker=None) -> None:
    server = getattr(dask_scheduler or dask_worker, "http_server", None)
    if server is not None:
        server.stop()  # closes the listening sockets; idempotent


def local_cluster(n_workers: int | None = None):
    """A ``LocalCluster`` of ``n_workers`` (default 2) single-threaded worker processes on
    127.0.0.1 with no HTTP server, and a client of it: ``(cluster, client)``."""
    import dask

    distributed = _import_distributed()
    environ = {**dask.config.get("distributed.nanny.pre-spawn-environ", {}), **THREAD_LIMITS}
    with dask.config.set({**NO_HTTP, "distributed.nanny.pre-spawn-environ": environ}):
        cluster = distributed.LocalCluster(
            host="127.0.0.1", n_workers=n_workers or 2, threads_per_worker=1, processes=True,
            dashboard_address="127.0.0.1:0",
        )
        client = distributed.Client(cluster)
    client.run_on_scheduler(_close_http)
    client.run(_close_http)
    log.info("dask: local cluster with %d workers, scheduler %s (loopback, no HTTP)",
             n_workers or 2, cluster.scheduler_address)
    return cluster, client


class DaskExecutor(concurrent.futures.Executor):
    """A ``distributed.Client`` as a ``concurrent.futures.Executor``.

    ``submit`` returns the Dask future (it has ``result()``, as concurrent futures do);
    ``map`` gathers the results in order. Tasks are submitted with ``pure=False``.
    """

    def __init__(self, client=None, n_workers: int | None = None, scheduler: str | None = None):
        distributed = _import_distributed()
        self._own = client is None
        self._cluster = None
        if client is None and scheduler is not None:
            client = distributed.Client(scheduler)  # security from Dask's configuration
        elif client is None:
            self._cluster, client = local_cluster(n_workers)
        self.client = client

    @property
    def n_workers(self) -> int:
        info = self.client.scheduler_info(n_workers=-1) if _accepts_n_workers(self.client) else self.client.scheduler_info()
        return max(1, sum(w.get("nthreads", 1) for w in info.get("workers", {}).values()))

    def submit(self, fn: Callable, /, *args, **kwargs):
        return self.client.submit(fn, *args, pure=False, **kwargs)

    def map(self, fn: Callable, *iterables, timeout=None, chunksize=1) -> Iterator:
        futures = self.client.map(fn, *[list(it) for it in iterables], pure=False)
        return iter(self.client.gather(futures))

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        if self._own:
            self.client.close()
            if self._cluster is not None:
                self._cluster.close()


def _accepts_n_workers(client) -> bool:
    try:
        return "n_workers" in inspect.signature(client.scheduler_info).parameters
    except (TypeError, ValueError):
        return False


def make_executor(kind: str = "serial", n_workers: int | None = None, client: Any = None,
                  scheduler: str | None = None) -> concurrent.futures.Executor:
    """An executor of ``kind`` ("serial", "process", "dask"); see the module docstring.

    ``n_workers``: processes of the pool or of the local Dask cluster (default: the CPU
    count for "process", 2 for "dask"). ``client``: an existing ``distributed.Client``;
    ``scheduler``: the address of an existing Dask scheduler.
    """
    if kind not in KINDS:
        raise ValueError(f"make_executor: kind={kind!r} is not allowed; choose one of {KINDS}")
    if n_workers is not None and (isinstance(n_workers, bool) or not isinstance(n_workers, int) or n_workers < 1):
        raise ValueError(f"make_executor: n_workers must be an int >= 1 or None, got {n_workers!r}")
    if client is not None and kind != "dask":
        raise ValueError(f"make_executor: client is only used with kind='dask', got kind={kind!r}")
    if scheduler is not None and kind != "dask":
        raise ValueError(f"make_executor: scheduler is only used with kind='dask', got kind={kind!r}")
    if client is not None and scheduler is not None:
        raise ValueError("make_executor: give client or scheduler, not both")
    if kind == "serial":
        return SerialExecutor()
    if kind == "process":
        workers = n_workers or os.cpu_count() or 1
        pool = concurrent.futures.ProcessPoolExecutor(max_workers=workers, initializer=limit_worker_threads)
        pool.n_workers = workers  # type: ignore[attr-defined]
        return pool
    return DaskExecutor(client, n_workers, scheduler)


def n_workers_of(executor: Any) -> int:
    """How many tasks ``executor`` runs at once (our executors, pools; else the CPU count)."""
    for name in ("n_workers", "_max_workers"):
        value = getattr(executor, name, None)
        if isinstance(value, int) and value >= 1:
            return value
    return os.cpu_count() or 1


def peak_rss_mb() -> float | None:
    """This process's peak resident set size in MB (None where the platform does not say)."""
    try:
        import resource
    except ImportError:  # Windows
        return None
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 1e6 if sys.platform == "darwin" else peak / 1e3  # bytes on macOS, kB elsewhere


def _proc_peak_rss_mb(pid: int) -> float | None:
    try:
        with open(f"/proc/{pid}/status") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1e3
    except OSError:
        pass
    return None


def worker_peak_rss(executor: Any) -> list[float]:
    """Peak resident set size (MB) of each worker of ``executor``: this process for the serial
    executor, each process of a process pool (Linux: ``/proc``), each worker of a Dask client;
    empty where it cannot be told."""
    if isinstance(executor, SerialExecutor):
        peaks = [peak_rss_mb()]
    elif isinstance(executor, concurrent.futures.ProcessPoolExecutor):
        peaks = [_proc_peak_rss_mb(pid) for pid in list(getattr(executor, "_processes", None) or {})]
    elif isinstance(executor, DaskExecutor):
        peaks = list(executor.client.run(peak_rss_mb).values())
    else:
        peaks = []
    return [peak for peak in peaks if peak is not None]


def map_in_order(executor: Any, fn: Callable, items: Iterable) -> list:
    """``executor.map(fn, items)`` as a list (results in the order of ``items``)."""
    return list(executor.map(fn, items))
