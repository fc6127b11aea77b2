"""The verdict a user can trust on any description: the step chosen from the judged modes, the
"not resolved" verdict for an exponent the identification cannot resolve, and bugs that are not
turned into failed points.

Reference values are closed forms (steps per cycle of a given frequency, exponents built by hand
with a known difference), never outputs of the code under test.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from comparisons.harness.validation import (CHECK_FRACTION, RESOLVE_MARGIN_1_S, STEPS_PER_MODE_CYCLE, Prediction,
                                            StepPlan, Tolerances, compare, step_plan)
from comparisons.results.validate_results import SpeedPoint, ValidateSummary
from comparisons.results.verdict_words import AGREE, DISAGREE, NOT_RESOLVED

TOL = Tolerances()
#: Parameter period of the hand-made prediction (s): 300 rpm, T_P = 30 / rpm.
PERIOD_S = 0.1


def _prediction(exponents: np.ndarray, hill: np.ndarray | None = None) -> Prediction:
    """A prediction with the given Floquet exponents (Hill: the same unless given); no mode shapes."""
    e = np.asarray(exponents, dtype=complex)
    return Prediction(speed_rpm=300.0, period_s=PERIOD_S, floquet_exponents=e, floquet_multipliers=np.exp(e * PERIOD_S),
                      hill_exponents=e if hill is None else np.asarray(hill, dtype=complex),
                      hill_max_real_exponent=float(np.max(e.real)), hill_edge_weight=0.0)


# two judged pairs (the leading at -0.6 1/s, one at -2.5 1/s) and one outside the window
EXPONENTS = np.array([-0.6 + 4.0j, -0.6 - 4.0j, -2.5 + 3.0j, -2.5 - 3.0j, -9.0 + 1.0j, -9.0 - 1.0j])
NO_MAC = Tolerances(mode_mac_min=0.0)  # hand-made exponents carry no mode shapes
#: The difference put on the second judged pair: five times the exponent tolerance.
SHIFT_1_S = 5 * TOL.exponent_1_s


def _shifted() -> np.ndarray:
    ident = EXPONENTS.copy()
    ident[2:4] += SHIFT_1_S
    return ident


def test_a_difference_within_the_error_estimate_is_not_resolved_never_disagree():
    pred = _prediction(EXPONENTS)
    est = np.full(len(EXPONENTS), 1e-6)
    est[2:4] = SHIFT_1_S  # the identification cannot resolve this pair within its tolerance
    c = compare(pred, _shifted(), NO_MAC, None, est)
    assert c.verdict == NOT_RESOLVED, c.reasons
    assert (c.n_judged, c.n_not_resolved) == (4, 2)
    rows = [r for r in c.matched if r["judged"]]
    assert sorted(r["resolved"] for r in rows) == [False, False, True, True]
    assert c.max_window_delta_re_1_s < TOL.exponent_1_s, "an unresolved exponent's delta is not judged"


def test_a_resolved_difference_beyond_the_tolerance_disagrees():
    pred = _prediction(EXPONENTS)
    c = compare(pred, _shifted(), NO_MAC, None, np.full(len(EXPONENTS), 1e-6))
    assert c.verdict == DISAGREE and c.n_not_resolved == 0
    assert math.isclose(c.max_window_delta_re_1_s, SHIFT_1_S, rel_tol=1e-9)
    assert compare(pred, EXPONENTS, NO_MAC, None, np.full(len(EXPONENTS), 1e-6)).verdict == AGREE


def test_an_unresolved_leading_pair_is_not_judged_unless_it_differs_beyond_its_estimate():
    pred = _prediction(EXPONENTS)
    ident = EXPONENTS.copy()
    ident[:2] += 2 * TOL.leading_exponent_1_s  # twice the leading tolerance
    est = np.full(len(EXPONENTS), 1e-6)
    est[:2] = 2 * TOL.leading_exponent_1_s  # ... and the identification's estimate as large
    c = compare(pred, ident, NO_MAC, None, est)
    assert c.verdict == NOT_RESOLVED and c.predicted_stable is None, c.reasons
    assert c.n_not_resolved == 2, "both exponents of the leading pair are judged with the leading tolerance"
    ident[:2] = EXPONENTS[:2] + 0.9  # identified unstable (+0.3 1/s): more than any estimate explains
    assert compare(pred, ident, NO_MAC, None, est).verdict == DISAGREE
    est[:2] = 1e-6
    assert compare(pred, EXPONENTS, NO_MAC, None, est).verdict == AGREE


def test_step_plan_resolves_the_fastest_judged_mode_at_the_named_steps_per_cycle():
    # folded Floquet exponents, Hill exponents at the modes' own frequencies (rad/s)
    omega_judged, omega_below, omega_far = 632.0, 629.0, 900.0
    hill = np.array([-0.6 + 120j, -2.99 + omega_judged * 1j, TOL.exponent_window_1_s - RESOLVE_MARGIN_1_S / 2
                     + omega_below * 1j, -4.0 + omega_far * 1j])
    plan = step_plan(_prediction(EXPONENTS, hill), TOL)
    assert plan.resolve_rad_s == omega_judged, "a mode just below the window is resolved, a far one is not"
    want = math.ceil(STEPS_PER_MODE_CYCLE * omega_judged * PERIOD_S / (2 * math.pi))
    assert plan.min_coarse_steps == want
    assert math.isclose(plan.steps_per_mode_cycle(want, PERIOD_S), STEPS_PER_MODE_CYCLE, rel_tol=1e-2)


def test_the_third_step_runs_only_where_an_estimate_nears_its_tolerance():
    plan = StepPlan(resolve_rad_s=632.0, min_coarse_steps=403)
    low = np.full(len(EXPONENTS), 1e-7)
    assert not plan.needs_check(EXPONENTS, low, low)
    near = low.copy()
    near[2] = CHECK_FRACTION * TOL.exponent_1_s
    assert plan.needs_check(EXPONENTS, near, low)
    far_out = low.copy()
    far_out[4] = 10 * TOL.exponent_1_s  # outside the window: not judged, no check
    assert not plan.needs_check(EXPONENTS, far_out, far_out)
    big_step = low.copy()
    big_step[3] = 2 * TOL.exponent_1_s  # the extrapolation moved a judged exponent by more than the tolerance
    assert plan.needs_check(EXPONENTS, low, big_step)


def test_the_last_halving_runs_only_where_the_verdict_would_be_not_resolved():
    plan = StepPlan(resolve_rad_s=632.0, min_coarse_steps=403)
    near = np.full(len(EXPONENTS), 1e-7)
    near[2] = CHECK_FRACTION * TOL.exponent_1_s  # asks for a check, but is within its tolerance
    assert plan.needs_check(EXPONENTS, near, near) and not plan.unresolved(EXPONENTS, near, near)
    est = np.full(len(EXPONENTS), 1e-6)
    est[2:4] = SHIFT_1_S  # the estimate of the not-resolved case above: the rule and the verdict agree
    assert plan.unresolved(EXPONENTS, est, est)
    assert compare(_prediction(EXPONENTS), _shifted(), NO_MAC, None, est).verdict == NOT_RESOLVED
    lead = np.full(len(EXPONENTS), 1e-6)
    lead[1] = 2 * TOL.leading_exponent_1_s  # the leading pair's conjugate: judged with the leading tolerance
    assert plan.unresolved(EXPONENTS, lead, lead)
    far_out = np.full(len(EXPONENTS), 1e-6)
    far_out[4] = 10 * TOL.exponent_1_s  # outside the window: not judged
    assert not plan.unresolved(EXPONENTS, far_out, far_out)
    mode_err = np.zeros(len(EXPONENTS))
    mode_err[3] = 2 * (1 - TOL.mode_mac_min)  # a judged shape's estimate above the MAC tolerance
    low = np.full(len(EXPONENTS), 1e-6)
    assert plan.unresolved(EXPONENTS, low, low, mode_err)


def test_summary_counts_the_points_not_resolved_and_is_not_confirmed():
    pts = (SpeedPoint(speed_rpm=300.0, status="ok", message="", verdict=NOT_RESOLVED, leading_delta_re_1_s=1e-6),
           SpeedPoint(speed_rpm=600.0, status="ok", message="", verdict=AGREE, leading_delta_re_1_s=2e-6))
    s = ValidateSummary.from_points(pts)
    assert (s.verdict, s.n_agree, s.n_not_resolved) == ("not confirmed", 1, 1)


def test_a_bug_in_the_point_code_exits_3_not_a_failed_point(tmp_path, monkeypatch, capsys):
    import comparisons.harness.validation as validation
    from comparisons.cli import main

    def broken(*args, **kwargs):
        raise TypeError("a bug, made by the test")

    monkeypatch.setattr(validation, "identify_mbs", broken)
    rc = main(["validate", "--sweep-only", "--speeds-rpm", "2500", "--workers", "1", "--periods", "9",
               "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 3, err
    assert not (tmp_path / "out" / "points").exists() or not any((tmp_path / "out" / "points").iterdir()), \
        "no failed point was written for a bug"


#: Descriptions the paper discusses (lower damping, anisotropic supports, a larger asymmetry) on
#: which the two models agree: validate must confirm them at every default speed.
CONSISTENT_DESCRIPTIONS = ("glider_zeta_0p5pct.toml", "glider_stiffness_z_0p8_zeta_0p5pct.toml",
                           "glider_stiffness_z_0p9_zeta_1pct_dj_0p132.toml")
#: The lowest default sweep speed, where the step set by T_P alone was too coarse for the judged modes.
LOWEST_SPEED_RPM = 300.0


@pytest.mark.slow
@pytest.mark.parametrize("name", CONSISTENT_DESCRIPTIONS)
def test_validate_confirms_consistent_descriptions_at_every_speed(name, tmp_path, capsys):
    import json
    from pathlib import Path

    from comparisons.cli import main

    cfg = Path(__file__).parent / "data" / name
    out = tmp_path / "out"
    rc = main(["validate", "--config", str(cfg), "--sweep-only", "--out", str(out)])
    text = capsys.readouterr().out
    res = json.loads((out / "results.json").read_text())
    bad = [(p["speed_rpm"], p.get("verdict"), p.get("reasons") or p.get("message")) for p in res["speeds"]
           if p.get("verdict") != AGREE]
    assert rc == 0 and not bad, (text, bad)
    assert LOWEST_SPEED_RPM in [p["speed_rpm"] for p in res["speeds"]]
    t = res["tolerances"]
    for p in res["speeds"]:
        for m in p["matched"]:
            if m["judged"]:
                assert m["resolved"] and abs(m["delta_re_1_s"]) <= t["exponent_1_s"], (p["speed_rpm"], m)


def test_a_campaign_checks_the_band_edges_and_the_listed_speeds():
    """``mbs_speeds = ["band-edges", 300, 2500]``: validate's sweep at few speeds, per variant."""
    from comparisons.campaign.plan import MBS_BAND_EDGES, plan_from_dict
    from comparisons.campaign.tasks import mbs_speeds_for
    from comparisons.harness.sweep import EDGE_OFFSET_RPM

    plan = plan_from_dict({"grid": {"damping.modal_damping_ratio": [0.02]},
                           "run": {"mbs_speeds": [MBS_BAND_EDGES, 300, 2500]}})
    band, peak = (1290.0, 1310.0), 1300.0
    payload = {"speeds_rpm": [300.0, peak, 2500.0], "max_real_exponent": [-2.0, 0.1, -1.0],
               "unstable_bands_rpm": [list(band)], "peak_speed_rpm": peak}
    want = [300.0, band[0] + EDGE_OFFSET_RPM, peak, band[1] - EDGE_OFFSET_RPM, 2500.0]
    assert mbs_speeds_for(plan.run, payload) == want
    payload.update(unstable_bands_rpm=[], max_real_exponent=[-2.0, -0.1, -1.0])
    assert mbs_speeds_for(plan.run, payload) == [300.0, 2500.0], "no band: the listed speeds only"


# -- mode shapes: their own error estimate -----------------------------------------------------

#: 1 - MAC put on the second judged pair's identified shapes: three times the MAC tolerance.
MODE_OFF = 3 * (1 - TOL.mode_mac_min)


def _modes_with_prediction(one_minus_mac: float):
    """A prediction carrying unit mode shapes, and identified shapes with exactly ``one_minus_mac``
    on the second judged pair (rotated by theta toward an orthogonal vector: MAC = cos^2 theta)."""
    rng = np.random.default_rng(7)
    n = len(EXPONENTS)
    v = np.linalg.qr(rng.normal(size=(n, n)) + 1j * rng.normal(size=(n, n)))[0]
    pred = dataclasses.replace(_prediction(EXPONENTS), floquet_modes=v)
    theta = math.asin(math.sqrt(one_minus_mac))
    ident = v.copy()
    for k, w in ((2, 5), (3, 4)):  # rotate toward a column orthogonal to it
        ident[:, k] = math.cos(theta) * v[:, k] + math.sin(theta) * v[:, w]
    return pred, ident


def test_a_mode_shape_within_its_error_estimate_is_not_resolved_never_disagree():
    pred, modes = _modes_with_prediction(MODE_OFF)
    est = np.full(len(EXPONENTS), 1e-6)
    assert compare(pred, EXPONENTS, TOL, modes, est, np.full(len(EXPONENTS), 1e-6)).verdict == DISAGREE
    unresolved = np.full(len(EXPONENTS), 1e-6)
    unresolved[2:4] = 2 * MODE_OFF  # the shape's estimate exceeds the MAC tolerance and covers 1 - MAC
    c = compare(pred, EXPONENTS, TOL, modes, est, unresolved)
    assert c.verdict == NOT_RESOLVED and c.n_not_resolved == 2, c.reasons
    assert sorted(r["mode_resolved"] for r in c.matched if r["judged"]) == [False, False, True, True]
    assert c.min_mac > TOL.mode_mac_min, "an unresolved shape's MAC is not judged"


def test_a_mode_shape_beyond_tolerance_plus_estimate_still_disagrees():
    pred, modes = _modes_with_prediction(10 * MODE_OFF)
    est = np.full(len(EXPONENTS), 1e-6)
    mest = np.full(len(EXPONENTS), 1e-6)
    mest[2:4] = MODE_OFF  # above the tolerance, but 1 - MAC exceeds tolerance + estimate
    c = compare(pred, EXPONENTS, TOL, modes, est, mest)
    assert c.verdict == DISAGREE and c.n_not_resolved == 0, c.reasons
    assert math.isclose(1 - c.min_mac, 10 * MODE_OFF, rel_tol=1e-6)


def test_an_unresolved_mode_shape_asks_for_the_third_step():
    plan = StepPlan(resolve_rad_s=600.0, min_coarse_steps=100)
    low = np.full(len(EXPONENTS), 1e-7)
    mode_err = np.zeros(len(EXPONENTS))
    assert not plan.needs_check(EXPONENTS, low, low, mode_err)
    mode_err[3] = 2 * (1 - TOL.mode_mac_min)
    assert plan.needs_check(EXPONENTS, low, low, mode_err)
    mode_err[3], mode_err[4] = 0.0, 1.0  # outside the window: not judged, no check
    assert not plan.needs_check(EXPONENTS, low, low, mode_err)


# -- a mutated model that cannot be solved ----------------------------------------------------

#: A one-DOF runaway model: stiffness -1e8 N/m on 1 kg, rho = 1e4 1/s, e^(rho T_P) = e^1000 at
#: 300 rpm (T_P = 0.1 s), past the float range (e^709): its Floquet monodromy is not finite.
RUNAWAY_STIFFNESS = -1e8


def _runaway(desc, speed_rpm, **kw):
    from linear_models.periodic import PeriodicSystem

    return PeriodicSystem(2 * math.pi / PERIOD_S, {0: np.eye(1)}, {0: np.zeros((1, 1))},
                          {0: RUNAWAY_STIFFNESS * np.eye(1)})


def test_an_unsolvable_model_is_a_typed_prediction_failure_and_a_rejected_mutation():
    import warnings

    from comparisons.harness.validate import FailedPrediction, judge_mutations
    from comparisons.harness.validation import PredictionError, numerical_failures, predict
    from physical_description import default_description

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the Floquet accuracy warning of a runaway model is expected
        with pytest.raises(PredictionError, match="300 rpm"):
            predict(default_description(), 300.0, system_builder=_runaway)
    assert PredictionError in numerical_failures()
    pts = (SpeedPoint(speed_rpm=300.0, status="ok", message="", verdict=AGREE, leading_delta_re_1_s=1e-6),)
    (m,) = judge_mutations(pts, TOL, {"runaway": ([FailedPrediction(300.0, "monodromy not finite")], [])})
    assert m.flagged and m.flagged_at_rpm == [300.0], m
    assert "rejected: prediction failed at 1 speed(s) (monodromy not finite)" in m.note


def test_a_resumed_point_is_paired_with_its_mutated_prediction_at_the_resume_resolution():
    """A resumed point keeps its stored speed (777.190547 rpm), while the mutated predictions are
    computed at the requested one (here 2e-4 rpm away: a band edge of this run's map, which moved
    within the map's edge tolerance): they are paired as the sweep pairs them on resume (the
    1e-3 rpm of the point files). Matched at 1e-6 rpm this was a KeyError, exit 3."""
    from comparisons.harness.validate import FailedPrediction, judge_mutations

    pts = (SpeedPoint(speed_rpm=777.190547, status="ok", message="", verdict=AGREE, leading_delta_re_1_s=1e-6),)
    (m,) = judge_mutations(pts, TOL, {"runaway": ([FailedPrediction(777.190747, "monodromy not finite")], [])})
    assert m.flagged and m.flagged_at_rpm == [777.190547], m
