"""Plan validation refuses what would fail (or exhaust memory) at run time, before anything runs;
the per-variant multibody summary never counts a check that did not finish as a disagreement."""

from __future__ import annotations

import pytest

from comparisons.campaign.plan import PlanError, plan_from_dict
from comparisons.campaign.summary import _variant_entry
from comparisons.campaign.store import StoredTask
from comparisons.cli.options import LIMITS, MIN_PERIODIC_SPEED_RPM

GRID = {"damping.modal_damping_ratio": [0.01, 0.02]}


def _plan(grid=GRID, **run):
    return plan_from_dict({"grid": grid, "run": {"mbs_speeds": "none", **run}})


@pytest.mark.parametrize("run, needle", [
    ({"speeds_rpm": f"{MIN_PERIODIC_SPEED_RPM / 2}:100:5"}, "speeds_rpm"),
    ({"mbs_speeds": [0.5]}, "mbs_speeds"),
    ({"harmonics": LIMITS["harmonics"] + 1}, "harmonics"),
])
def test_run_values_the_cli_would_refuse_are_refused_naming_the_key(run, needle):
    with pytest.raises(PlanError, match=needle):
        _plan(**run)


def test_variants_times_speeds_above_the_map_point_limit_is_refused():
    n = LIMITS["map_points"] // 3 + 1  # within the per-map speed limit, three variants exceed the total
    assert n <= LIMITS["speeds"]
    with pytest.raises(PlanError, match="3 variants x .* map points"):
        _plan(grid={"damping.modal_damping_ratio": [0.01, 0.015, 0.02]}, speeds_rpm=f"300:2500:{n}")


def test_too_many_samples_or_grid_points_are_refused_before_drawing_them():
    with pytest.raises(PlanError, match=r"\[samples\] n"):
        plan_from_dict({"samples": {"n": LIMITS["map_points"] + 1, "tube.stiffness_factor_z": {"low": 0.9,
                                                                                                "high": 1.1}}})
    side = int(LIMITS["map_points"] ** 0.5) + 1
    with pytest.raises(PlanError, match=r"\[grid\].*variants"):
        _plan(grid={"damping.modal_damping_ratio": [0.02] * side, "tube.stiffness_factor_z": [1.0] * side})


def test_a_hill_problem_too_large_for_memory_is_refused_per_variant():
    with pytest.raises(PlanError, match=r"variant 1.*harmonics"):
        _plan(grid={"tube.elements_per_span": [2, 200]}, harmonics=LIMITS["harmonics"])


def _task(status: str, verdict: str | None) -> StoredTask:
    return StoredTask(id=status, variant_id="v", kind="mbs", speed_rpm=1300.0, status=status,
                      payload={"verdict": verdict} if verdict else None, error="boom" if status == "failed" else None,
                      seconds=None, worker=None, attempts=1)


def test_a_failed_or_pending_multibody_check_has_agree_null():
    rows = _variant_entry("v", {}, [_task("done", "agree"), _task("done", "disagree"), _task("failed", None),
                                    _task("pending", None)])["mbs"]
    assert [m["agree"] for m in rows] == [True, False, None, None]
