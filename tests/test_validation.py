"""MBS vs linear model: agreement, the harness catching wrong models, sweep bookkeeping.

The reference for the multibody side is the Floquet solution of the linear periodic
model; the two share only the tube's structural matrices, so agreement within the
harness's tolerances is a genuine cross-check of the rotor terms.
"""

import json

import numpy as np
import pytest

from comparisons.harness.mutations import MUTATIONS
from comparisons.harness.sweep import load_points, run_sweep, validation_speeds
from comparisons.harness.validation import SimulationSettings, Tolerances, compare, predict, validate_speed
from linear_models.rotating_frame import rotating_frame_exponents
from physical_description import default_description

TOL = Tolerances()
# A stable speed (the paper's Fig. 7 speed) and one inside this model's unstable band
# (the band centre of the exact rotating-frame solution lies near 1299 rpm).
STABLE_RPM, UNSTABLE_RPM = 1125.0, 1299.0


@pytest.fixture(scope="module")
def points():
    d = default_description()
    return {s: validate_speed(d, s) for s in (STABLE_RPM, UNSTABLE_RPM)}


def test_mbs_agrees_with_floquet_within_issue_tolerances(points):
    d = default_description()
    for s, e in points.items():
        assert e["status"] == "ok", e["message"]
        assert e["verdict"] == "agree", e["reasons"]
        exact = rotating_frame_exponents(d, s).max_real_exponent
        assert abs(e["identified"]["max_real_exponent"] - exact) < TOL.leading_exponent_1_s, s
        macs = [m["mac"] for m in e["matched"] if m["judged"]]
        assert macs and min(macs) > TOL.mode_mac_min
    assert points[STABLE_RPM]["identified_stable"] is True
    assert points[UNSTABLE_RPM]["identified_stable"] is False


@pytest.mark.parametrize("name", sorted(MUTATIONS))
def test_harness_flags_every_mutation(points, name):
    d = default_description()
    flagged = []
    for s, e in points.items():
        ident = np.array([complex(*z) for z in e["identified"]["exponents_1_s"]])
        modes = np.array([[complex(*z) for z in col] for col in e["identified"]["modes"]]).T
        # judged as validate judges it: with the exponents' and the mode shapes' error estimates
        est = np.asarray(e["identified"]["error_estimates"], dtype=float)
        mest = np.asarray(e["identified"]["mode_error_estimates"], dtype=float)
        c = compare(predict(d, s, system_builder=MUTATIONS[name]), ident, TOL, modes, est, mest)
        flagged.append(c.verdict == "disagree")
    assert all(flagged), f"mutation {name} not caught at every speed: {flagged}"


def test_no_delta_g_is_caught_by_mode_shapes_alone(points):
    # leaving dG out changes the monodromy only by a similarity: the exponents agree, the
    # Floquet eigenvectors do not
    d = default_description()
    for s, e in points.items():
        ident = np.array([complex(*z) for z in e["identified"]["exponents_1_s"]])
        modes = np.array([[complex(*z) for z in col] for col in e["identified"]["modes"]]).T
        c = compare(predict(d, s, system_builder=MUTATIONS["no_delta_g"]), ident, TOL, modes)
        assert abs(c.leading_delta_re_1_s) < TOL.leading_exponent_1_s
        assert c.min_mac < TOL.mode_mac_min and c.verdict == "disagree"


def test_validation_speeds_cover_band_and_paper_points():
    sp = validation_speeds([(1291.6, 1306.9)])
    assert len(sp) >= 40 and 1125.0 in sp and 2500.0 in sp
    inside = sp[(sp > 1291.6) & (sp < 1306.9)]
    assert len(inside) >= 7
    assert np.all(np.diff(sp) > 0)


def _diverges_at(speed_rpm: float, real):
    """``identify_mbs`` that fails numerically (a SimulationError, as a diverging run does) at one speed."""
    from mbs_models.exudyn_model import SimulationError

    def fake(desc, s, *args, **kwargs):
        if s == speed_rpm:
            raise SimulationError(f"simulation at {s} rpm diverged (made to, by the test)")
        return real(desc, s, *args, **kwargs)
    return fake


def test_sweep_records_failures_and_resumes(tmp_path, monkeypatch):
    import comparisons.harness.validation as validation

    monkeypatch.setattr(validation, "identify_mbs", _diverges_at(300.0, validation.identify_mbs))
    d = default_description()
    st = SimulationSettings(periods=25, steps_per_period=(40, 80), trajectories=2)  # 48 pairs >= 2 x 20 states
    out = run_sweep(d, [300.0, 2500.0], tmp_path, settings=st, tolerances=TOL, workers=1)
    by = {p["speed_rpm"]: p for p in out.points}
    assert by[300.0]["status"] == "failed" and "diverged" in by[300.0]["message"]
    assert "SimulationError" in by[300.0]["traceback"], "the failed point keeps its traceback"
    assert by[2500.0]["status"] == "ok"
    files = sorted((tmp_path / "points").glob("*.json"))
    assert len(files) == 2 and all(json.loads(f.read_text())["run_hash"] for f in files)
    again = run_sweep(d, [300.0, 2500.0], tmp_path, settings=st, tolerances=TOL, workers=1, resume=True)
    assert again.reused == 1  # the finished point; the failed one is retried
    by2 = {p["speed_rpm"]: p for p in again.points}
    assert by2[2500.0]["identified"] == by[2500.0]["identified"] and by2[300.0]["status"] == "failed"
    # other settings -> other hash -> nothing reused
    st2 = SimulationSettings(periods=26, steps_per_period=(40, 80), trajectories=2)
    assert load_points(tmp_path, "0" * 16) == {}
    assert run_sweep(d, [2500.0], tmp_path, settings=st2, tolerances=TOL, workers=1, resume=True).reused == 0


def test_a_bug_at_a_speed_propagates_instead_of_becoming_a_failed_point(tmp_path, monkeypatch):
    """Only numerical failures are failed points; a programming error (here a TypeError) reaches the
    caller, so the command exits 3 with its traceback instead of reporting a failed speed."""
    import comparisons.harness.validation as validation

    def broken(*args, **kwargs):
        raise TypeError("a bug, made by the test")

    monkeypatch.setattr(validation, "identify_mbs", broken)
    st = SimulationSettings(periods=25, steps_per_period=(40, 80), trajectories=2)
    with pytest.raises(TypeError, match="made by the test"):
        run_sweep(default_description(), [2500.0], tmp_path, settings=st, tolerances=TOL, workers=1)


# Accuracy target for the leading exponent, a tenth of the acceptance tolerance: the screened step pair
# must keep it, tighter than the harness's acceptance tolerance TOL.leading_exponent_1_s.
ISSUE_LEADING_1_S = 1e-4


def test_screened_step_pair_keeps_the_issue_accuracy(points):
    # reference: the exact rotating-frame solution (isotropic tube), independent of both sides
    d = default_description()
    st = SimulationSettings()
    for s, e in points.items():
        exact = rotating_frame_exponents(d, s).max_real_exponent
        near_boundary = abs(exact) < st.screen_margin_1_s
        want = list(st.steps_per_period) if near_boundary else list(st.screen_pair)
        assert e["identified"]["steps_per_period"] == want, (s, exact)
        assert abs(e["identified"]["max_real_exponent"] - exact) < ISSUE_LEADING_1_S, s


def test_step_study_reuses_the_same_computation_as_the_sweep_point(points):
    # the job takes the step study's values at the shown speed from the sweep point: that
    # is only right if a fresh run at the same steps is the same computation, bit for bit
    from comparisons.harness.validate import _step_study_run

    d = default_description()
    by = points[STABLE_RPM]["identified"]["leading_by_steps_1_s"]
    n = SimulationSettings().screen_pair[1]
    assert _step_study_run(d, STABLE_RPM, SimulationSettings(), n)[1] == by[str(n)]


def test_screen_pair_only_for_even_coarse_counts():
    assert SimulationSettings(steps_per_period=(200, 400)).screen_pair == (100, 200)
    assert SimulationSettings(steps_per_period=(201, 400)).screen_pair is None
    assert SimulationSettings(screen_margin_1_s=None).screen_pair is None
    with pytest.raises(ValueError, match="screen_margin_1_s"):
        SimulationSettings(screen_margin_1_s=-1.0)


@pytest.mark.parametrize("workers", [1, 2])
def test_side_jobs_return_values_and_keep_their_errors(workers):
    import math

    from comparisons.harness.sweep import SideJob

    d = default_description()
    out = run_sweep(d, [], None, settings=SimulationSettings(), tolerances=TOL, workers=workers,
                    side_jobs={"ok": SideJob(math.hypot, (3.0, 4.0)), "bad": SideJob(math.sqrt, (-1.0,))})
    assert out.points == () and out.side["ok"].get() == 5.0
    with pytest.raises(ValueError, match="math domain"):
        out.side["bad"].get()
