"""One executor abstraction for every parallel job: local processes, in-process, or Dask.

``validate``, ``map`` and ``campaign`` submit work to a :class:`concurrent.futures.Executor`
and never care where it runs::

    with open_executor(scheduler=None, workers=2) as ex:     # local processes (default)
        futures = [ex.submit(f, x) for x in xs]

``scheduler`` selects the backend:

* ``None`` or ``"processes"`` -- a local :class:`~concurrent.futures.ProcessPoolExecutor`
  (spawn context: the parent may hold BLAS threads or an Exudyn module, neither survives a
  fork cleanly), ``workers`` processes; ``workers=1`` runs every task in this process.
* ``"local"`` -- a :class:`distributed.LocalCluster` of ``workers`` single-threaded worker
  processes started for the run (no dashboard), through ``Client.get_executor()``.
* ``"tcp://HOST:PORT"`` (or ``tls://``, ``ws://``, ...) -- an existing Dask cluster
  (``dask scheduler`` + ``dask worker``, dask-jobqueue, Kubernetes), through
  ``Client(address).get_executor()``; ``workers`` is ignored there.

BLAS is pinned to one thread per worker process everywhere: the matrices are small and a
2-core machine oversubscribed by BLAS threads was measured up to 100x slower. Local
processes set the variables before numpy is imported (spawn initializer + inherited
environment). Dask's nanny sets ``distributed.nanny.pre-spawn-environ`` (one BLAS thread by
default) in the environment of every worker process it spawns, its documented mechanism;
a variable already in the nanny's own environment overrides that config, so for a
``LocalCluster`` the variables are set in this process while its nannies are created.
Workers of an existing cluster were spawned by their own nanny; they are checked on
connection and a :class:`RuntimeWarning` names any that run with more BLAS threads.

A Dask worker that dies mid-task makes the scheduler rerun the task elsewhere (up to
``distributed.scheduler.allowed-failures`` times); the client's future completes once.
"""

from __future__ import annotations

import contextlib
import importlib
import multiprocessing as mp
import os
import re
import socket
import warnings
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from typing import Any, Callable, Iterator

__all__ = ["ExecutorError", "BLAS_THREAD_VARIABLES", "InlineExecutor", "open_executor", "pin_blas_threads",
           "warm_up", "worker_label", "CONNECT_TIMEOUT_S"]

#: Environment variables that fix the BLAS/OpenMP thread count of a worker process.
BLAS_THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
#: How long to wait for an existing Dask scheduler before giving up (s). A reachable
#: scheduler answers in milliseconds; a wrong address should fail fast with a clear message.
CONNECT_TIMEOUT_S = 10.0
#: Address schemes Dask's comm layer understands for a remote scheduler.
_ADDRESS = re.compile(r"^(tcp|tls|ws|wss|inproc|ucx)://[^\s/]+$")


class ExecutorError(ValueError):
    """Bad ``--scheduler`` / ``--workers`` value or an unreachable scheduler (names option and value)."""


def pin_blas_threads() -> None:
    """Set one BLAS/OpenMP thread in this process's environment (worker initializer)."""
    for v in BLAS_THREAD_VARIABLES:
        os.environ[v] = "1"


def worker_label() -> str:
    """``host:pid`` of the process running a task (recorded with every result)."""
    return f"{socket.gethostname()}:{os.getpid()}"


def _import_modules(names: tuple[str, ...]) -> None:
    for name in names:
        importlib.import_module(name)


def warm_up(executor: Executor, modules: tuple[str, ...], workers: int) -> None:
    """Start a local process pool's ``workers`` processes now, with ``modules`` imported.

    A :class:`~concurrent.futures.ProcessPoolExecutor` spawns a worker per submit while none
    is idle, so one import task per worker starts them all; a command that warms the pool
    up before its own imports and checks overlaps the workers' start-up (spawn + imports,
    ~0.3 s each, measured) with its own (~0.45 s) instead of following it. Other executors
    are left alone (in-process: nothing to start; Dask workers are already running). A
    module that fails to import fails the real tasks too.
    """
    if isinstance(executor, ProcessPoolExecutor):
        for _ in range(workers):
            executor.submit(_import_modules, tuple(modules))


class InlineExecutor(Executor):
    """Runs each task at ``submit`` in the calling process (``workers=1``: no pool, no pickling).

    An exception raised by the task is stored in its future, as a pool would do.
    """

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        fut: Future = Future()
        fut.set_running_or_notify_cancel()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - delivered through the future, like a pool
            if isinstance(exc, (KeyboardInterrupt, SystemExit)):
                raise
            fut.set_exception(exc)
        return fut


def _check_workers(workers: Any) -> int:
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ExecutorError(f"--workers = {workers!r}: must be a whole number >= 1")
    return workers


def _blas_env() -> dict[str, str]:
    return {v: "1" for v in BLAS_THREAD_VARIABLES}


@contextlib.contextmanager
def _inherited_blas_env() -> Iterator[None]:
    """One BLAS thread in the environment spawned children inherit (they may import numpy
    while re-importing the main module, before any initializer runs); restored on exit."""
    saved = {v: os.environ.get(v) for v in BLAS_THREAD_VARIABLES}
    os.environ.update(_blas_env())
    try:
        yield
    finally:
        for v, old in saved.items():
            if old is None:
                os.environ.pop(v, None)
            else:
                os.environ[v] = old


def _distributed(scheduler: str):
    """The ``distributed`` package, or an :class:`ExecutorError` saying how to install it."""
    try:
        import distributed
    except ImportError as exc:
        raise ExecutorError(f"--scheduler = {scheduler!r} needs Dask distributed, which is not installed "
                            "(pip install \"rotorstab[dask]\")") from exc
    return distributed


@contextlib.contextmanager
def _local_cluster(workers: int) -> Iterator[Executor]:
    dd = _distributed("local")
    Client, LocalCluster = dd.Client, dd.LocalCluster

    # Each nanny computes its pre-spawn environment once, when it is created, from
    # ``distributed.nanny.pre-spawn-environ`` -- but a variable already in this process's
    # environment wins over the config. So the variables are set here while the nannies
    # are created (restarted workers reuse what their nanny computed).
    with _inherited_blas_env():
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
    try:
        with Client(cluster) as client:
            yield client.get_executor()
    finally:
        cluster.close()


def _unpinned_workers(client: Any) -> dict[str, dict]:
    def env() -> dict:
        return {v: os.environ.get(v) for v in BLAS_THREAD_VARIABLES}

    return {w: e for w, e in client.run(env).items() if any(x != "1" for x in e.values())}


@contextlib.contextmanager
def _remote_cluster(address: str) -> Iterator[Executor]:
    Client = _distributed(address).Client

    try:
        client = Client(address, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError) as exc:
        raise ExecutorError(f"--scheduler = {address!r}: cannot reach a Dask scheduler there within "
                            f"{CONNECT_TIMEOUT_S:g} s ({type(exc).__name__}: {exc})") from exc
    try:
        bad = _unpinned_workers(client)
        if bad:
            warnings.warn(f"{len(bad)} Dask worker(s) run with more than one BLAS thread ({next(iter(bad))}: "
                          f"{next(iter(bad.values()))}); start them with OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 "
                          "MKL_NUM_THREADS=1 or under a nanny (distributed.nanny.pre-spawn-environ)",
                          RuntimeWarning, stacklevel=3)
        yield client.get_executor()
    finally:
        client.close()


@contextlib.contextmanager
def open_executor(scheduler: str | None = None, workers: int = 2) -> Iterator[Executor]:
    """Open the executor named by ``scheduler`` (see the module docstring); close it on exit.

    Parameters
    ----------
    scheduler : None, ``"processes"``, ``"local"`` or a Dask scheduler address ``"tcp://HOST:PORT"``.
    workers : processes for the local backends (``1`` with local processes: run in this process).

    Raises
    ------
    ExecutorError
        For an unknown scheduler string, ``workers < 1`` or an unreachable scheduler address.
    """
    if scheduler is None or scheduler == "processes":
        n = _check_workers(workers)
        if n == 1:
            yield InlineExecutor()
            return
        with _inherited_blas_env():
            pool = ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("spawn"),
                                       initializer=pin_blas_threads)
            try:
                yield pool
            except BaseException:
                pool.shutdown(wait=False, cancel_futures=True)  # Ctrl-C: drop what is queued at once
                raise
            pool.shutdown(wait=True)
    elif scheduler == "local":
        with _local_cluster(_check_workers(workers)) as ex:
            yield ex
    elif isinstance(scheduler, str) and _ADDRESS.match(scheduler):
        with _remote_cluster(scheduler) as ex:
            yield ex
    else:
        raise ExecutorError(f"--scheduler = {scheduler!r}: expected 'processes' (default), 'local' (a Dask "
                            "LocalCluster for this run) or a Dask scheduler address such as tcp://HOST:8786")
