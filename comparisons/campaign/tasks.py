"""Campaign tasks: what runs on a worker, and how a task is identified.

A task is coarse -- one variant's linear stability map, or one multibody check at one
speed -- so the scheduler's per-task overhead (milliseconds) is negligible against its
cost (a second to a minute). Tasks travel as plain dicts (:meth:`TaskSpec.to_dict`) and
return plain dicts, so any executor can ship them; workers never touch the results
database.

A task's id is the content hash of everything its result depends on: the description,
the kind, the speed, the settings and the software versions. The same inputs give the
same id in every run and every plan, which is what makes resuming and reusing work.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from comparisons.harness.sweep import band_edge_speeds
from comparisons.campaign.plan import MBS_BAND_EDGES, MBS_NONE, RunSpec, Variant, content_hash

__all__ = ["TaskSpec", "map_task", "mbs_task", "execute_task", "mbs_speeds_for", "software_versions",
           "MAP", "MBS", "SPEED_DECIMALS"]

MAP, MBS = "map", "mbs"
#: Multibody speeds derived from a map are rounded to this many decimals (1e-3 rpm, the
#: resolution of ``validate``'s point files) so that their task ids are stable.
SPEED_DECIMALS = 3


def software_versions() -> dict[str, str]:
    """Versions a result depends on (part of every task id; stored with every run)."""
    import platform
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for name in ("rotorstab", "numpy", "scipy", "exudyn"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "uninstalled"
    return out


@dataclass(frozen=True)
class TaskSpec:
    """One unit of work: ``kind`` is ``"map"`` or ``"mbs"`` (then ``speed_rpm`` is set)."""

    id: str
    variant_id: str
    kind: str
    speed_rpm: float | None
    description: Mapping[str, Any]
    settings: Mapping[str, Any]

    def to_dict(self) -> dict:
        return {"id": self.id, "variant_id": self.variant_id, "kind": self.kind, "speed_rpm": self.speed_rpm,
                "description": dict(self.description), "settings": dict(self.settings)}


def _spec(variant: Variant, kind: str, speed_rpm: float | None, settings: dict, versions: Mapping[str, str]) -> TaskSpec:
    desc = variant.description.to_dict()
    tid = content_hash([desc, kind, speed_rpm, settings, dict(versions)])
    return TaskSpec(id=tid, variant_id=variant.id, kind=kind, speed_rpm=speed_rpm, description=desc,
                    settings=settings)


def map_task(variant: Variant, run: RunSpec, versions: Mapping[str, str]) -> TaskSpec:
    """The linear stability map of one variant over ``run.speeds_rpm``."""
    settings = {"speeds_rpm": list(run.speeds_rpm), "method": run.method, "harmonics": run.harmonics}
    return _spec(variant, MAP, None, settings, versions)


def mbs_task(variant: Variant, speed_rpm: float, run: RunSpec, versions: Mapping[str, str]) -> TaskSpec:
    """The per-speed multibody validation of one variant at one speed."""
    settings = {"simulation": run.simulation.to_dict(), "tolerances": run.tolerances.to_dict(),
                "harmonics": run.harmonics}
    return _spec(variant, MBS, round(float(speed_rpm), SPEED_DECIMALS), settings, versions)


def mbs_speeds_for(run: RunSpec, map_payload: Mapping[str, Any]) -> list[float]:
    """Speeds of the multibody checks of a variant, from its map (see :class:`RunSpec`).

    ``"band-edges"``: both edges of every unstable band and its peak (the grid speed of the
    largest Re rho inside it); a variant without a band gets its least stable grid speed,
    so that every variant is checked at least once. ``("band-edges", *speeds)``: the same
    band speeds and the listed ones (then no fallback: the listed speeds check every variant). The edge checks sit
    ``EDGE_OFFSET_RPM`` inside the band (the centre of a band narrower than twice that),
    as in ``validate``: exactly at an edge two multipliers coincide, the identification is
    ill-conditioned (measured: a leading-exponent error of 2.8e-3 1/s at a Hill edge,
    3x the tolerance, with 11-period runs) and the verdict would be marginal anyway.
    """
    if run.mbs_speeds == MBS_NONE:
        return []
    listed = [] if isinstance(run.mbs_speeds, str) else [s for s in run.mbs_speeds if s != MBS_BAND_EDGES]
    if run.mbs_speeds != MBS_BAND_EDGES and MBS_BAND_EDGES not in run.mbs_speeds:
        return sorted({round(float(s), SPEED_DECIMALS) for s in listed})
    sp = np.asarray(map_payload["speeds_rpm"], dtype=float)
    v = np.array([np.nan if x is None else x for x in map_payload["max_real_exponent"]], dtype=float)
    out = set()
    for lo, hi in map_payload["unstable_bands_rpm"]:
        inside = np.isfinite(v) & (sp >= lo) & (sp <= hi)
        out |= band_edge_speeds(lo, hi)
        if inside.any():
            out.add(float(sp[inside][np.argmax(v[inside])]))
    if not out and not listed and map_payload.get("peak_speed_rpm") is not None:
        out.add(map_payload["peak_speed_rpm"])
    return sorted({round(float(s), SPEED_DECIMALS) for s in out | {float(s) for s in listed}})


def _run_map(desc, settings: Mapping[str, Any]) -> dict:
    """The map payload; warnings (e.g. Hill's edge-weight warning) travel in it, as in ``validate_speed``."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        payload = _map_payload(desc, settings)
    if caught:
        payload["warnings"] = sorted({f"{w.category.__name__}: {w.message}" for w in caught})
    return payload


def _map_payload(desc, settings: Mapping[str, Any]) -> dict:
    from linear_models.stability_map import stability_map

    m = stability_map(desc=desc, damping_ratios=[desc.damping.modal_damping_ratio], asymmetry_factors=[1.0],
                      speeds_rpm=settings["speeds_rpm"], method=settings["method"], harmonics=settings["harmonics"])
    vals = np.asarray(m.max_real_exponent[0, 0], dtype=float)
    ok = np.isfinite(vals)
    peak = int(np.argmax(np.where(ok, vals, -np.inf))) if ok.any() else None
    return {
        "speeds_rpm": [float(s) for s in m.speeds_rpm],
        "max_real_exponent": [float(x) if math.isfinite(x) else None for x in vals],
        "unstable_bands_rpm": [[float(a), float(b)] for a, b in m.unstable_bands_rpm[0][0]],
        "max_real_exponent_peak": float(vals[peak]) if peak is not None else None,
        "peak_speed_rpm": float(m.speeds_rpm[peak]) if peak is not None else None,
        "failures": [f.to_dict() for f in m.failures],
        "status": "ok" if ok.all() else "failed",
        "message": "" if ok.all() else f"{int((~ok).sum())} of {ok.size} map points failed",
    }


def _run_mbs(desc, speed_rpm: float, settings: Mapping[str, Any]) -> dict:
    from comparisons.harness.validation import SimulationSettings, Tolerances, validate_speed

    sim = dict(settings["simulation"])
    sim["steps_per_period"] = tuple(sim["steps_per_period"])
    entry = validate_speed(desc, speed_rpm, SimulationSettings(**sim), Tolerances(**settings["tolerances"]),
                           settings["harmonics"])
    # wall time is not a result: it would break "same inputs, same payload bit for bit"
    entry.get("settings", {}).pop("wall_time_s", None)
    return entry


def execute_task(spec: Mapping[str, Any]) -> dict:
    """Run one task (on a worker); returns ``{"payload", "seconds", "worker"}``.

    ``payload["status"]`` is ``"ok"`` or ``"failed"`` (with ``payload["message"]``); an
    exception raised here reaches the client through the future and is recorded there.
    """
    from physical_description import description_from_dict

    from comparisons.harness.executor import worker_label

    t0 = time.perf_counter()
    desc = description_from_dict(spec["description"], source=f"task {spec['id']}")
    if spec["kind"] == MAP:
        payload = _run_map(desc, spec["settings"])
    elif spec["kind"] == MBS:
        payload = _run_mbs(desc, float(spec["speed_rpm"]), spec["settings"])
    else:
        raise ValueError(f"task {spec['id']}: unknown kind {spec['kind']!r}")
    return {"payload": payload, "seconds": time.perf_counter() - t0, "worker": worker_label()}
