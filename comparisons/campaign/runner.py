"""Run a campaign plan on any executor, recording every result in the store as it arrives.

Order of work: every variant's linear map is submitted at once; when a map arrives (or is
found in the store) its multibody checks are derived from it and submitted. A task whose
id is already ``done`` in the store is reused, not recomputed -- re-running a plan is
resuming it, and a changed plan recomputes only the tasks whose inputs changed.

Faults: a task that raises (or a Dask ``KilledWorker`` after too many worker deaths) is
recorded as ``failed`` with its message and traceback, and the campaign goes on. A local
process pool cannot replace a worker that died: every task in flight and every later one
is recorded ``failed`` (``BrokenProcessPool``) and the next run retries them; Dask reruns
such a task on another worker instead. On
Ctrl-C (``KeyboardInterrupt`` in the client) nothing more is submitted, queued tasks are
cancelled, the run is marked ``interrupted`` and :class:`CampaignInterrupted` is raised;
everything finished is already committed.
"""

from __future__ import annotations

import time
import traceback
from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, Executor, Future, wait
from dataclasses import dataclass
from typing import Any, Callable, Mapping

from comparisons.campaign.plan import CampaignPlan
from comparisons.campaign.store import CampaignStore
from comparisons.campaign.tasks import MAP, TaskSpec, execute_task, map_task, mbs_speeds_for, mbs_task, software_versions

__all__ = ["CampaignOutcome", "CampaignProgress", "CampaignInterrupted", "run_campaign"]


@dataclass(frozen=True)
class CampaignProgress:
    """Counts passed to the progress callback after every event (``total`` grows as maps arrive)."""

    total: int
    done: int
    failed: int
    running: int
    reused: int
    elapsed_s: float


@dataclass(frozen=True)
class CampaignOutcome:
    """What a run did: ``computed`` tasks ran now, ``reused`` came from the store."""

    variants: int
    tasks: int
    done: int
    failed: int
    computed: int
    reused: int
    store: str
    plan_id: int
    run_id: int

    def to_dict(self) -> dict:
        return {"variants": self.variants, "tasks": self.tasks, "done": self.done, "failed": self.failed,
                "computed": self.computed, "reused": self.reused, "store": self.store}


class CampaignInterrupted(KeyboardInterrupt):
    """Ctrl-C during a campaign; ``outcome`` holds the counts so far (all of it is stored)."""

    def __init__(self, outcome: CampaignOutcome):
        super().__init__(f"interrupted after {outcome.done} of {outcome.tasks} tasks")
        self.outcome = outcome


class _Run:
    """Book-keeping of one invocation (tasks known, futures in flight, counters)."""

    def __init__(self, plan: CampaignPlan, store: CampaignStore, executor: Executor,
                 task_function: Callable[[Mapping[str, Any]], dict],
                 progress: Callable[[CampaignProgress], None] | None, plan_id: int):
        self.plan, self.store, self.executor, self.fn = plan, store, executor, task_function
        self.plan_id = plan_id
        self.on_progress = progress
        self.versions = software_versions()
        self.variants = {v.id: v for v in plan.variants}
        self.known: set[str] = set()
        self.pending: dict[Future, TaskSpec] = {}
        self.done = self.failed = self.computed = self.reused = 0
        self.t0 = time.perf_counter()

    def schedule(self, spec: TaskSpec) -> None:
        if spec.id in self.known:  # two variants or speeds can collapse onto the same task
            return
        self.known.add(spec.id)
        self.store.register(self.plan_id, spec)
        stored = self.store.task(spec.id)
        if stored is not None and stored.status == "done":
            self.reused += 1
            self.done += 1
            self.followups(spec, stored.payload)
            return
        try:
            fut = self.executor.submit(self.fn, spec.to_dict())
        except BrokenExecutor as exc:  # a local pool whose worker died takes no more work
            self.store.record(spec, "failed", error=f"not submitted: {type(exc).__name__}: {exc}")
            self.failed += 1
            return
        self.pending[fut] = spec
        if fut.done():  # an in-process executor ran it already: record it now, not after the others
            self.collect(fut)
            self.notify()

    def followups(self, spec: TaskSpec, payload: Mapping[str, Any]) -> None:
        if spec.kind != MAP:
            return
        v = self.variants[spec.variant_id]
        for s in mbs_speeds_for(self.plan.run, payload):
            self.schedule(mbs_task(v, s, self.plan.run, self.versions))

    def collect(self, fut: Future) -> None:
        spec = self.pending.pop(fut)
        self.computed += 1
        try:
            res = fut.result()
        except Exception as exc:  # noqa: BLE001 - a failing task is recorded with its traceback; the rest goes on
            tb = "".join(traceback.format_exception(exc)).strip()
            self.store.record(spec, "failed", error=f"{type(exc).__name__}: {exc}\n{tb}")
            self.failed += 1
            return
        payload = res["payload"]
        ok = payload.get("status", "ok") == "ok"
        self.store.record(spec, "done" if ok else "failed", payload=payload, error=None if ok else payload.get("message"),
                          seconds=res.get("seconds"), worker=res.get("worker"))
        if ok:
            self.done += 1
            self.followups(spec, payload)
        else:
            self.failed += 1

    def notify(self) -> None:
        if self.on_progress is not None:
            self.on_progress(CampaignProgress(total=len(self.known), done=self.done, failed=self.failed,
                                              running=len(self.pending), reused=self.reused,
                                              elapsed_s=time.perf_counter() - self.t0))

    def outcome(self, run_id: int) -> CampaignOutcome:
        return CampaignOutcome(variants=len(self.plan.variants), tasks=len(self.known), done=self.done,
                               failed=self.failed, computed=self.computed, reused=self.reused,
                               store=str(self.store.path), plan_id=self.plan_id, run_id=run_id)


def run_campaign(plan: CampaignPlan, store: CampaignStore, executor: Executor, *, scheduler: str = "processes",
                 progress: Callable[[CampaignProgress], None] | None = None,
                 task_function: Callable[[Mapping[str, Any]], dict] = execute_task) -> CampaignOutcome:
    """Run (or resume) ``plan``; every result is committed to ``store`` as it arrives.

    Parameters
    ----------
    plan : a validated plan (:func:`~comparisons.campaign.plan.load_plan`).
    store : the open results database.
    executor : where tasks run (:func:`comparisons.harness.executor.open_executor`).
    scheduler : label recorded with the run.
    progress : called with a :class:`CampaignProgress` after every finished task.
    task_function : the worker function (a picklable top-level callable taking the task
        dict); the default runs the real map / multibody checks.

    Raises
    ------
    CampaignInterrupted
        On Ctrl-C, after cancelling what is queued and marking the run interrupted.
    """
    plan_id = store.add_plan(plan)
    run = _Run(plan, store, executor, task_function, progress, plan_id)
    run_id = store.begin_run(plan_id, scheduler, run.versions)
    status = "interrupted"
    try:
        for v in plan.variants:
            run.schedule(map_task(v, plan.run, run.versions))
        run.notify()
        while run.pending:
            finished, _ = wait(list(run.pending), return_when=FIRST_COMPLETED)
            for fut in finished:
                run.collect(fut)
            run.notify()
        status = "complete" if run.failed == 0 else "failed"
    except KeyboardInterrupt as exc:
        for fut in run.pending:
            fut.cancel()
        raise CampaignInterrupted(run.outcome(run_id)) from exc
    finally:
        store.end_run(run_id, status, computed=run.computed, reused=run.reused, failed=run.failed)
    return run.outcome(run_id)
