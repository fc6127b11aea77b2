"""Speed sweep of the validation: choose the speeds, run them in parallel, keep every finished point.

Each finished speed is written at once to ``DIR/points/<rpm>.json`` (atomically), so an
interrupted sweep loses nothing finished and ``--resume`` continues it. Workers are
separate processes with one BLAS thread each (2-core machines oversubscribe badly), from
the common executor (:mod:`comparisons.harness.executor`).

The same pool also runs the job's *side jobs* (``side_jobs``: the paper-grid map, the time
history, the step study, the mutated predictions), submitted before the points because
they are the longest tasks: the job's serial tail after the sweep was ~20 s of one busy
core while the other idled (``results["timings_s"]`` of a run).
"""

from __future__ import annotations

import hashlib
import json
import time
from concurrent.futures import BrokenExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from physical_description import Description

from comparisons.results import defaults
from comparisons.results.jsonio import write_json
from comparisons.results.verdict_words import FAILED
from comparisons.harness.validation import SimulationSettings, Tolerances, validate_speed

__all__ = ["validation_speeds", "run_sweep", "description_hash", "point_path", "load_points", "speed_key", "write_json",
           "SideJob", "SideResult", "SweepOutcome"]

#: Edge points sit this far outside / inside each predicted band edge (rpm): far enough
#: that |Re rho| there (about 0.03 1/s per rpm for the glider) is well above the marginal
#: tolerance, close enough to pin the edge.
EDGE_OFFSET_RPM = 1.5


def band_edge_speeds(lo_rpm: float, hi_rpm: float, *, outside: bool = False) -> set[float]:
    """Check speeds at a band's edges: ``EDGE_OFFSET_RPM`` inside each edge (and outside too, if
    asked); a band narrower than twice the offset gets its centre (inside) instead."""
    if hi_rpm - lo_rpm <= 2 * EDGE_OFFSET_RPM:
        return {0.5 * (lo_rpm + hi_rpm)} | ({lo_rpm - EDGE_OFFSET_RPM, hi_rpm + EDGE_OFFSET_RPM} if outside else set())
    out = {lo_rpm + EDGE_OFFSET_RPM, hi_rpm - EDGE_OFFSET_RPM}
    return out | ({lo_rpm - EDGE_OFFSET_RPM, hi_rpm + EDGE_OFFSET_RPM} if outside else set())


def validation_speeds(bands_rpm: Sequence[Sequence[float]], *, n_uniform: int = 30, n_inside: int = 7,
                      minimum: int = 40) -> np.ndarray:
    """Uniform speeds plus dense points inside and at the edges of every predicted band.

    The uniform grid is enlarged until at least ``minimum`` distinct speeds result.
    """
    n = n_uniform
    while True:
        sp = set(np.round(np.linspace(*defaults.OPERATING_RANGE_RPM, n), 3).tolist()) | set(defaults.PAPER_SPEEDS_RPM)
        for lo, hi in bands_rpm:
            if hi - lo > 2 * EDGE_OFFSET_RPM:
                sp |= band_edge_speeds(lo, hi, outside=True)
            sp |= set(np.round(np.linspace(lo, hi, n_inside + 2)[1:-1], 3).tolist())
        arr = np.array(sorted(x for x in sp if x > 0))
        if len(arr) >= minimum:
            return arr
        n += minimum - len(arr)


def description_hash(desc: Description, settings: SimulationSettings, tol: Tolerances,
                     harmonics: int | None = None) -> str:
    """Identifies the inputs of a sweep; stored points are reused only under the same hash.

    The package version is part of it, so points computed by another release are not reused.
    """
    from importlib.metadata import PackageNotFoundError, version

    try:
        own = version("rotorstab")
    except PackageNotFoundError:
        own = "uninstalled"
    try:
        exu = version("exudyn")
    except PackageNotFoundError:
        exu = "none"
    blob = json.dumps([desc.to_dict(), settings.to_dict(), tol.to_dict(), None if harmonics is None else int(harmonics), own,
                       exu], sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def speed_key(speed_rpm: float) -> float:
    """Speeds are matched on resume at the resolution of the point file names (1e-3 rpm); whatever
    is paired with a resumed point (its mutated predictions) is matched by the same key."""
    return round(float(speed_rpm), 3)


def point_path(directory: Path, speed_rpm: float) -> Path:
    return directory / "points" / f"{speed_rpm:09.3f}rpm.json"


def load_points(directory: Path, run_hash: str) -> dict[float, dict]:
    """Finished points of an earlier run with the same inputs."""
    out = {}
    for p in sorted((directory / "points").glob("*rpm.json")):
        try:
            d = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError):
            continue
        if d.get("run_hash") == run_hash and d.get("status") == "ok":  # failed points are retried
            out[speed_key(float(d["speed_rpm"]))] = d
    return out


def _run_one(desc: Description, speed: float, settings: SimulationSettings, tol: Tolerances,
             harmonics: int | None) -> dict:
    return validate_speed(desc, speed, settings, tol, harmonics)


@dataclass(frozen=True)
class SideJob:
    """A task that runs on the sweep's pool: ``function(*args)`` (picklable, module level)."""

    function: Callable[..., Any]
    args: tuple = ()


@dataclass(frozen=True)
class SideResult:
    """What a side job returned, or the exception it raised (re-raised by :meth:`get`, never dropped)."""

    value: Any = None
    error: BaseException | None = None
    wall_time_s: float = 0.0

    def get(self) -> Any:
        if self.error is not None:
            raise self.error
        return self.value


@dataclass(frozen=True)
class SweepOutcome:
    points: tuple[dict, ...]
    reused: int
    side: Mapping[str, SideResult] = field(default_factory=dict)


def _run_side(job: SideJob) -> SideResult:
    t0 = time.perf_counter()
    try:
        return SideResult(value=job.function(*job.args), wall_time_s=time.perf_counter() - t0)
    except Exception as exc:  # noqa: BLE001 - kept and re-raised by SideResult.get in the caller
        return SideResult(error=exc, wall_time_s=time.perf_counter() - t0)


def run_sweep(desc: Description, speeds_rpm: Iterable[float], directory: Path | None, *,
              settings: SimulationSettings, tolerances: Tolerances, harmonics: int | None = None, workers: int = 2,
              resume: bool = False, progress: Callable[[int, int], None] | None = None,
              side_jobs: Mapping[str, SideJob] | None = None, scheduler: str | None = None) -> SweepOutcome:
    """Validate every speed; write each finished point under ``directory`` (if given).

    Returns the per-speed entries sorted by speed and the outcome of every side job
    (:class:`SideResult`, keyed as ``side_jobs``). A point that fails numerically
    (:func:`comparisons.harness.validation.numerical_failures`) or whose worker process dies
    is recorded with its message (``status = "failed"``) and the sweep goes on; any other
    exception is a bug and propagates (the queued points are dropped). ``scheduler`` selects the executor
    of :func:`comparisons.harness.executor.open_executor` (None: local processes); with
    ``workers <= 1`` everything runs here, one point after the other, each written at once.
    """
    speeds = [float(s) for s in speeds_rpm]
    side_jobs = dict(side_jobs or {})
    run_hash = description_hash(desc, settings, tolerances, harmonics)
    done: dict[float, dict] = {}
    if directory is not None and resume:
        stored = load_points(directory, run_hash)
        done = {s: stored[speed_key(s)] for s in speeds if speed_key(s) in stored}
    todo = [s for s in speeds if s not in done]
    total, reused = len(speeds), len(done)
    if progress:
        progress(len(done), total)

    def finish(entry: dict) -> None:
        entry["run_hash"] = run_hash
        done[float(entry["speed_rpm"])] = entry
        if directory is not None:
            write_json(point_path(directory, entry["speed_rpm"]), entry)
        if progress:
            progress(len(done), total)

    if workers <= 1 or len(todo) + len(side_jobs) <= 1:
        for s in todo:
            finish(_run_one(desc, s, settings, tolerances, harmonics))
        side = {name: _run_side(job) for name, job in side_jobs.items()}
    else:
        side = _run_pool(workers, side_jobs, [(s, (desc, s, settings, tolerances, harmonics)) for s in todo], finish,
                         scheduler)
    return SweepOutcome(points=tuple(done[s] for s in sorted(done)), reused=reused, side=side)


def _run_pool(workers: int, side_jobs: Mapping[str, SideJob], points: list[tuple[float, tuple]],
              finish: Callable[[dict], None], scheduler: str | None = None) -> dict[str, SideResult]:
    """Side jobs first (the longest tasks), then the points, on one executor; returns the side results.

    The executor is :func:`comparisons.harness.executor.open_executor` (local spawn processes with one
    BLAS thread each by default, or Dask); an interrupt drops the queued tasks at once
    (finished points are on disk).
    """
    from comparisons.harness.executor import open_executor

    side: dict[str, SideResult] = {}
    with open_executor(scheduler, workers) as pool:
        futs = {pool.submit(_run_side, job): ("side", name) for name, job in side_jobs.items()}
        futs.update({pool.submit(_run_one, *args): ("point", s) for s, args in points})
        for fut in as_completed(futs):
            kind, key = futs[fut]
            if kind == "side":
                try:
                    side[key] = fut.result()
                except Exception as exc:  # noqa: BLE001 - a crashed worker: kept, re-raised by SideResult.get
                    side[key] = SideResult(error=exc)
                continue
            try:
                entry = fut.result()
            except BrokenExecutor as exc:  # a worker process died: a failed point, not a lost sweep
                entry = {"speed_rpm": key, "status": "failed", "verdict": FAILED,
                         "message": f"worker crashed: {type(exc).__name__}: {exc}"}
            finish(entry)  # any other exception is a bug in the point's code and propagates (exit 3)
    return side
