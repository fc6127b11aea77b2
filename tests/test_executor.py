"""The executor abstraction: in-process, local processes, a Dask LocalCluster, an existing scheduler."""

from __future__ import annotations

import os
import re

import pytest

from comparisons.harness import executor as ex_mod
from comparisons.harness.executor import BLAS_THREAD_VARIABLES, ExecutorError, InlineExecutor, open_executor

#: Seconds to wait for a scheduler that is not there (the production default is longer;
#: a refused connection needs no more to be recognised).
UNREACHABLE_TIMEOUT_S = 2.0


def _where() -> tuple[int, dict]:
    """Runs in a worker: its pid and BLAS thread variables."""
    return os.getpid(), {v: os.environ.get(v) for v in BLAS_THREAD_VARIABLES}


def _boom(x: int) -> int:
    raise ArithmeticError(f"task {x} fails on purpose")


def test_one_worker_runs_in_this_process_and_keeps_exceptions_in_the_future():
    with open_executor(None, workers=1) as ex:
        assert isinstance(ex, InlineExecutor)
        pid, _ = ex.submit(_where).result()
        fut = ex.submit(_boom, 3)
    assert pid == os.getpid()
    with pytest.raises(ArithmeticError, match="task 3"):
        fut.result()


def test_local_processes_pin_blas_and_restore_the_parent_environment(monkeypatch):
    monkeypatch.setenv("OMP_NUM_THREADS", "4")
    monkeypatch.delenv("MKL_NUM_THREADS", raising=False)
    with open_executor("processes", workers=2) as ex:
        results = [f.result() for f in [ex.submit(_where) for _ in range(4)]]
    assert all(pid != os.getpid() for pid, _ in results)
    assert all(env == {v: "1" for v in BLAS_THREAD_VARIABLES} for _, env in results), results
    assert os.environ["OMP_NUM_THREADS"] == "4" and "MKL_NUM_THREADS" not in os.environ


@pytest.mark.parametrize("scheduler", ["dask", "tcp:/host", "tcp://", "http://localhost:8786", ""])
def test_bad_scheduler_string_names_the_option_and_value(scheduler):
    with pytest.raises(ExecutorError, match=re.escape(f"--scheduler = {scheduler!r}")):
        with open_executor(scheduler):
            pass


@pytest.mark.parametrize("workers", [0, -1, 1.5, True])
def test_bad_worker_count_names_the_option(workers):
    with pytest.raises(ExecutorError, match=r"--workers = "):
        with open_executor(None, workers=workers):
            pass


def test_unreachable_scheduler_is_a_typed_error(monkeypatch):
    monkeypatch.setattr(ex_mod, "CONNECT_TIMEOUT_S", UNREACHABLE_TIMEOUT_S)
    with pytest.raises(ExecutorError, match=r"--scheduler = 'tcp://127\.0\.0\.1:9'.*cannot reach"):
        with open_executor("tcp://127.0.0.1:9"):
            pass


def test_dask_local_cluster_pins_blas_and_an_unpinned_existing_cluster_is_named(monkeypatch):
    from distributed import LocalCluster

    # this environment would give every nanny-spawned worker 4 BLAS threads
    monkeypatch.setenv("OMP_NUM_THREADS", "4")
    with open_executor("local", workers=2) as ex:
        results = [f.result() for f in [ex.submit(_where) for _ in range(4)]]
        with pytest.raises(ArithmeticError, match="task 5"):
            ex.submit(_boom, 5).result()
    assert all(pid != os.getpid() for pid, _ in results)
    assert all(env == {v: "1" for v in BLAS_THREAD_VARIABLES} for _, env in results), results
    assert os.environ["OMP_NUM_THREADS"] == "4"
    # an existing cluster started from this environment, reached by address
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with pytest.warns(RuntimeWarning, match=r"1 Dask worker\(s\) run with more than one BLAS thread"):
            with open_executor(cluster.scheduler_address) as ex:
                pid, env = ex.submit(_where).result()
    assert pid != os.getpid() and env["OMP_NUM_THREADS"] == "4"
