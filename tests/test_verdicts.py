"""The harness's verdicts (comparisons.harness.verdicts) on constructed values whose answer is known.

The stability words are linear_models.stability.classify at the speed's T_P on both sides; the
sign resolution only decides whether the two words are compared; the forced-response verdict
follows its named bounds element by element.
"""

from __future__ import annotations

import numpy as np
import pytest

from comparisons.harness.validation import Tolerances
from comparisons.harness.verdicts import (
    FORCED_AMPLITUDE_RTOL,
    FORCED_PHASE_TOL_DEG,
    judge_forced,
    judge_leading_exponent,
)
from linear_models.stability import MARGINAL_TOL, Stability, StabilityError

# T_P at 1200 rpm (30 / rpm), s.
PERIOD_S = 0.025
TOL = Tolerances()
# Wrapped phase differences of decimal inputs near +-180 deg: round-off of one subtraction of
# numbers ~180, a few 1e-14 deg.
PHASE_ATOL_DEG = 1e-9


def _judge(pred, ident, tolerance_1_s=TOL.leading_exponent_1_s):
    return judge_leading_exponent(pred, ident, period_s=PERIOD_S, tolerance_1_s=tolerance_1_s,
                                  sign_resolution_1_s=TOL.marginal_1_s)


def test_agreeing_stable_point():
    j = _judge(-0.5, -0.5002)
    assert (j.predicted_stable, j.identified_stable, j.reasons) == (True, True, ())
    assert (j.predicted, j.identified) == (Stability.STABLE, Stability.STABLE)


def test_opposite_signs_disagree_in_value_and_in_word():
    j = _judge(0.1, -0.1)
    assert (j.predicted_stable, j.identified_stable) == (False, True)
    assert len(j.reasons) == 2
    assert j.reasons[0].startswith("leading exponent differs by -2.000e-01 1/s")
    assert j.reasons[1] == "stability verdict differs: linear unstable, multibody stable"


def test_within_the_sign_resolution_the_words_are_not_compared():
    j = _judge(4e-4, -4e-4)
    assert j.predicted_stable is None and j.identified_stable is True and j.reasons == ()
    assert j.predicted is Stability.UNSTABLE  # the rule's word is still recorded: g = 1e-5 > MARGINAL_TOL


def test_identified_word_is_the_one_rule_not_the_sign():
    """A tiny positive identified exponent (g = 2.5e-9 << MARGINAL_TOL) is marginal, i.e. not unstable."""
    ident = 0.1 * MARGINAL_TOL / PERIOD_S
    j = _judge(-2e-3, ident, tolerance_1_s=1e-2)
    assert j.identified is Stability.MARGINAL
    assert (j.predicted_stable, j.identified_stable, j.reasons) == (True, True, ())
    just_unstable = _judge(-2e-3, 2.0 * MARGINAL_TOL / PERIOD_S, tolerance_1_s=1e-2)
    assert just_unstable.identified is Stability.UNSTABLE and just_unstable.identified_stable is False
    assert just_unstable.reasons == ("stability verdict differs: linear stable, multibody unstable",)


def test_no_identified_exponent_never_agrees():
    j = _judge(-0.5, float("nan"))
    assert j.identified is None and j.identified_stable is False
    assert j.reasons == ("leading exponent differs by +nan 1/s (> 0.001)",
                         "stability verdict differs: linear stable, multibody not identified")


def test_a_failed_prediction_disagrees_with_its_reason():
    j = _judge(float("nan"), -0.5)
    assert j.predicted is None and j.predicted_stable is None
    assert j.identified is Stability.STABLE and j.identified_stable is True
    assert j.reasons == ("no linear prediction: the predicted leading exponent is NaN",)


def test_no_verdict_on_a_period_that_is_not_positive():
    with pytest.raises(StabilityError, match="period_s"):
        judge_leading_exponent(-0.5, -0.5, period_s=0.0, tolerance_1_s=1e-3, sign_resolution_1_s=1e-3)


def test_forced_verdicts_follow_the_named_bounds():
    lin_a = np.array([1.0, 1.0, 1.0, 1.0, np.nan, 1.0])
    lin_ph = np.array([10.0, 10.0, 10.0, -179.9, np.nan, 10.0])
    mbs_a = 1.0 + np.array([0.99, 1.01, 0.0, 0.0, 0.0, np.nan]) * FORCED_AMPLITUDE_RTOL
    mbs_ph = np.array([10.0, 10.0, 10.0 + 1.01 * FORCED_PHASE_TOL_DEG, 179.8, 0.0, 10.0])
    c = judge_forced(lin_a, lin_ph, mbs_a, mbs_ph)
    assert c.verdict.tolist() == ["agree", "disagree", "disagree", "agree", "no steady state", "no steady state"]
    # the phase error wraps across +-180 deg: 179.8 against -179.9 is -0.3 deg
    np.testing.assert_allclose(c.phase_error_deg[3], -0.3, rtol=0, atol=PHASE_ATOL_DEG,
                               err_msg="phase error wrapped to [-180, 180)")
    assert c.tolerances() == {"amplitude_rtol": FORCED_AMPLITUDE_RTOL, "phase_deg": FORCED_PHASE_TOL_DEG}
    assert judge_forced(lin_a, lin_ph, mbs_a, mbs_ph, amplitude_rtol=0.02).verdict[1] == "agree"
