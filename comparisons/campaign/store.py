"""The campaign's results database: SQLite in WAL mode, written only by the client.

Workers return payloads; the client records each one as it arrives, in its own
transaction, with ``synchronous = FULL`` so that a committed result survives a killed
client or a power loss (WAL: the commit is durable once the log is synced; a half-written
transaction is rolled back on the next open). Nothing is ever kept only in memory.

Tables
------
``plans``          every plan run against this directory (JSON, hash).
``variants``       designs by content hash: parameters (as first seen), description.
``plan_variants``  which variants (and with which parameters) a plan has, in order.
``plan_tasks``     which tasks a plan uses (a task may serve several plans).
``tasks``          id (content hash of the inputs), variant, kind, speed, status
                   (``pending`` / ``done`` / ``failed``), payload (JSON), error, seconds,
                   worker, attempts, finished time.
``runs``           each invocation: plan, start/end, scheduler, outcome counts.
``software``       package versions per run.

A ``done`` task is never overwritten (so a task Dask reran after a worker died is recorded
once); a ``failed`` one is retried by the next run.

One client writes a store at a time: the first write takes ``DIR/.campaign.lock``
(:class:`comparisons.results.dir_lock.DirectoryLock`, held until :meth:`CampaignStore.close`),
so a second ``campaign --out DIR`` is refused before it records anything; readers
(``campaign-export``, the report) take no lock.
"""

from __future__ import annotations

import json
import sqlite3
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Iterator, Mapping

from comparisons.results.dir_lock import DirectoryLock
from comparisons.results.jsonio import finite_json, json_default
from comparisons.campaign.plan import CampaignPlan, content_hash
from comparisons.campaign.tasks import TaskSpec

__all__ = ["CampaignStore", "StoredTask", "StoreError", "STORE_NAME", "dumps_payload"]

STORE_NAME = "campaign.sqlite"
SCHEMA_VERSION = 1

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS plans (id INTEGER PRIMARY KEY, hash TEXT UNIQUE NOT NULL, created_utc TEXT NOT NULL,
                                  plan TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS variants (id TEXT PRIMARY KEY, parameters TEXT NOT NULL, description TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS plan_variants (plan_id INTEGER NOT NULL REFERENCES plans(id), position INTEGER NOT NULL,
                                          variant_id TEXT NOT NULL REFERENCES variants(id), parameters TEXT NOT NULL,
                                          PRIMARY KEY (plan_id, position));
CREATE TABLE IF NOT EXISTS tasks (id TEXT PRIMARY KEY, variant_id TEXT NOT NULL REFERENCES variants(id),
                                  kind TEXT NOT NULL, speed_rpm REAL, status TEXT NOT NULL, payload TEXT,
                                  error TEXT, seconds REAL, worker TEXT, attempts INTEGER NOT NULL DEFAULT 0,
                                  finished_utc TEXT);
CREATE INDEX IF NOT EXISTS tasks_variant ON tasks (variant_id);
CREATE TABLE IF NOT EXISTS plan_tasks (plan_id INTEGER NOT NULL REFERENCES plans(id),
                                       task_id TEXT NOT NULL REFERENCES tasks(id), PRIMARY KEY (plan_id, task_id));
CREATE TABLE IF NOT EXISTS runs (id INTEGER PRIMARY KEY, plan_id INTEGER NOT NULL REFERENCES plans(id),
                                 started_utc TEXT NOT NULL, finished_utc TEXT, status TEXT NOT NULL,
                                 scheduler TEXT, computed INTEGER, reused INTEGER, failed INTEGER);
CREATE TABLE IF NOT EXISTS software (run_id INTEGER NOT NULL REFERENCES runs(id), package TEXT NOT NULL,
                                     version TEXT NOT NULL, PRIMARY KEY (run_id, package));
"""


class StoreError(ValueError):
    """The results database cannot be opened or belongs to another schema."""


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def dumps_payload(payload: Any) -> str:
    """Canonical JSON text of a payload (sorted keys, NaN -> null): equal results, equal text."""
    return json.dumps(finite_json(payload), sort_keys=True, allow_nan=False, default=json_default)


@dataclass(frozen=True)
class StoredTask:
    """A task row as stored (payload decoded)."""

    id: str
    variant_id: str
    kind: str
    speed_rpm: float | None
    status: str
    payload: Any
    error: str | None
    seconds: float | None
    worker: str | None
    attempts: int


class CampaignStore:
    """Open (creating if needed) ``DIR/campaign.sqlite``; use as a context manager."""

    def __init__(self, directory: str | Path):
        self.directory = Path(directory)
        self.path = self.directory / STORE_NAME
        self._lock: DirectoryLock | None = None
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            self._db = sqlite3.connect(self.path, isolation_level=None)  # explicit transactions only
            self._db.execute("PRAGMA journal_mode = WAL")
            self._db.execute("PRAGMA synchronous = FULL")
            self._db.execute("PRAGMA foreign_keys = ON")
            self._db.executescript(_SCHEMA)
        except (OSError, sqlite3.Error) as exc:
            raise StoreError(f"--out = {str(self.directory)!r}: cannot open the results database {self.path}: "
                             f"{exc}") from exc
        row = self._db.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone()
        if row is None:
            self._db.execute("INSERT INTO meta VALUES ('schema', ?)", (str(SCHEMA_VERSION),))
        elif row[0] != str(SCHEMA_VERSION):
            raise StoreError(f"{self.path}: schema version {row[0]}, this rotorstab writes {SCHEMA_VERSION}")

    def close(self) -> None:
        self._db.close()
        if self._lock is not None:
            self._lock.release()

    def _writing(self) -> None:
        """Before the first write: hold the directory's lock (a second writing client is refused)."""
        if self._lock is None:
            self._lock = DirectoryLock(self.directory, "campaign", guards=STORE_NAME)

    def __enter__(self) -> "CampaignStore":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    # -- writing (client only) ------------------------------------------------------------
    def _tx(self, statements: list[tuple[str, tuple]]) -> None:
        self._writing()
        with self._db:  # BEGIN ... COMMIT, or ROLLBACK on error
            self._db.execute("BEGIN")
            for sql, params in statements:
                self._db.execute(sql, params)

    def add_plan(self, plan: CampaignPlan) -> int:
        """Record the plan and its variants; returns the plan's row id (same plan, same id)."""
        text = json.dumps(finite_json(plan.to_dict()), sort_keys=True, default=str)
        h = _plan_hash(plan)
        stmts = [("INSERT OR IGNORE INTO plans (hash, created_utc, plan) VALUES (?, ?, ?)", (h, _now(), text))]
        for v in plan.variants:
            params = json.dumps(dict(v.parameters), sort_keys=True)
            stmts.append(("INSERT OR IGNORE INTO variants VALUES (?, ?, ?)",
                          (v.id, params, json.dumps(v.description.to_dict(), sort_keys=True))))
        self._tx(stmts)
        pid = self._db.execute("SELECT id FROM plans WHERE hash = ?", (h,)).fetchone()[0]
        self._tx([("INSERT OR IGNORE INTO plan_variants VALUES (?, ?, ?, ?)",
                   (pid, v.index, v.id, json.dumps(dict(v.parameters), sort_keys=True))) for v in plan.variants])
        return pid

    def plan_id(self, plan: CampaignPlan) -> int:
        """Row id of a plan recorded earlier (:meth:`add_plan`)."""
        row = self._db.execute("SELECT id FROM plans WHERE hash = ?", (_plan_hash(plan),)).fetchone()
        if row is None:
            raise StoreError(f"{self.path}: this plan has not run here")
        return int(row[0])

    def begin_run(self, plan_id: int, scheduler: str, versions: Mapping[str, str]) -> int:
        self._writing()
        cur = self._db.execute("INSERT INTO runs (plan_id, started_utc, status, scheduler) VALUES (?, ?, 'running', ?)",
                               (plan_id, _now(), scheduler))
        rid = int(cur.lastrowid)
        self._tx([("INSERT INTO software VALUES (?, ?, ?)", (rid, k, v)) for k, v in sorted(versions.items())])
        return rid

    def end_run(self, run_id: int, status: str, *, computed: int, reused: int, failed: int) -> None:
        self._writing()
        self._db.execute("UPDATE runs SET finished_utc = ?, status = ?, computed = ?, reused = ?, failed = ? "
                         "WHERE id = ?", (_now(), status, computed, reused, failed, run_id))

    def register(self, plan_id: int, spec: TaskSpec) -> None:
        """Make the task known (``pending`` unless it already has a state) and part of the plan."""
        self._tx([("INSERT OR IGNORE INTO tasks (id, variant_id, kind, speed_rpm, status) VALUES (?, ?, ?, ?, "
                   "'pending')", (spec.id, spec.variant_id, spec.kind, spec.speed_rpm)),
                  ("INSERT OR IGNORE INTO plan_tasks VALUES (?, ?)", (plan_id, spec.id))])

    def record(self, spec: TaskSpec, status: str, *, payload: Any = None, error: str | None = None,
               seconds: float | None = None, worker: str | None = None) -> bool:
        """Store a finished task (one committed transaction); a ``done`` row is never replaced.

        Returns True if the row was written.
        """
        if status not in ("done", "failed"):
            raise ValueError(f"status = {status!r}: expected 'done' or 'failed'")
        self._writing()
        text = None if payload is None else dumps_payload(payload)
        cur = self._db.execute(
            "INSERT INTO tasks (id, variant_id, kind, speed_rpm, status, payload, error, seconds, worker, attempts, "
            "finished_utc) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, 1, ?) ON CONFLICT(id) DO UPDATE SET "
            "status = excluded.status, payload = excluded.payload, error = excluded.error, "
            "seconds = excluded.seconds, worker = excluded.worker, attempts = tasks.attempts + 1, "
            "finished_utc = excluded.finished_utc WHERE tasks.status != 'done'",
            (spec.id, spec.variant_id, spec.kind, spec.speed_rpm, status, text, error, seconds, worker, _now()))
        return cur.rowcount == 1

    # -- reading --------------------------------------------------------------------------
    def task(self, task_id: str) -> StoredTask | None:
        row = self._db.execute(f"SELECT {_COLS} FROM tasks WHERE id = ?", (task_id,)).fetchone()
        return _stored(row) if row else None

    def tasks(self, variant_id: str | None = None, plan_id: int | None = None) -> Iterator[StoredTask]:
        """Every task (of one variant, of one plan), by variant, kind, speed."""
        where, args = [], []
        if variant_id is not None:
            where.append("variant_id = ?")
            args.append(variant_id)
        if plan_id is not None:
            where.append("id IN (SELECT task_id FROM plan_tasks WHERE plan_id = ?)")
            args.append(plan_id)
        sql = f"SELECT {_COLS} FROM tasks" + (" WHERE " + " AND ".join(where) if where else "")
        for row in self._db.execute(sql + " ORDER BY variant_id, kind, speed_rpm", args):
            yield _stored(row)

    def newest_plan_id(self) -> int:
        """The plan of the latest run."""
        row = self._db.execute("SELECT plan_id FROM runs ORDER BY id DESC LIMIT 1").fetchone()
        if row is None:
            raise StoreError(f"{self.path}: no campaign has run here yet")
        return int(row[0])

    def payload_texts(self) -> dict[str, str]:
        """``{task id: payload JSON text}`` of every done task (for bit-for-bit comparisons)."""
        return dict(self._db.execute("SELECT id, payload FROM tasks WHERE status = 'done'"))

    def plan_variants(self, plan_id: int | None = None) -> list[tuple[str, dict]]:
        """``[(variant id, parameters)]`` of a plan (default: the newest one), in plan order."""
        if plan_id is None:
            plan_id = self.newest_plan_id()
        rows = self._db.execute("SELECT variant_id, parameters FROM plan_variants WHERE plan_id = ? "
                                "ORDER BY position", (plan_id,))
        return [(vid, json.loads(p)) for vid, p in rows]

    def runs(self) -> list[dict]:
        cur = self._db.execute("SELECT * FROM runs ORDER BY id")
        names = [c[0] for c in cur.description]
        return [dict(zip(names, r)) for r in cur]

    def versions(self, run_id: int) -> dict[str, str]:
        return dict(self._db.execute("SELECT package, version FROM software WHERE run_id = ?", (run_id,)))


def _plan_hash(plan: CampaignPlan) -> str:
    """Identity of a plan: its run settings and its variants with their parameters, in order."""
    return content_hash([plan.to_dict()["run"], [v.id for v in plan.variants],
                         [dict(v.parameters) for v in plan.variants]])


_COLS = "id, variant_id, kind, speed_rpm, status, payload, error, seconds, worker, attempts"


def _stored(row: tuple) -> StoredTask:
    tid, vid, kind, speed, status, payload, error, seconds, worker, attempts = row
    return StoredTask(id=tid, variant_id=vid, kind=kind, speed_rpm=speed, status=status,
                      payload=json.loads(payload) if payload is not None else None, error=error, seconds=seconds,
                      worker=worker, attempts=attempts)
