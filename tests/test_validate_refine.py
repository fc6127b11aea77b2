"""Points predicted near a stability boundary skip the step screen (``identify_mbs(refine=True)``).

Reference: the screened path at a speed where the screen refines on its own runs the same
(n1, n2) simulations, so the two paths must give the same numbers.
"""

import numpy as np
import pytest

from physical_description import default_description

#: Same simulations (same speed, steps, seeds), same identification: identical results.
SAME_RUNS_TOL_1_S = 0.0
#: Inside the default tube's band (Floquet Re rho ~ +0.1 1/s): the screen refines here.
IN_BAND_RPM = 1297.367
#: Far from any band (Re rho ~ -2 1/s): the screen keeps its half-step pair.
FAR_RPM = 700.0


@pytest.fixture(scope="module")
def desc():
    return default_description()


@pytest.fixture(scope="module")
def small():
    from comparisons.harness.validation import SimulationSettings

    # short runs and coarse steps: this checks which runs are made, not their accuracy
    return SimulationSettings(periods=5, steps_per_period=(40, 80))


def test_refine_skips_the_screen_and_matches_the_screened_refinement(desc, small):
    from comparisons.harness.validation import identify_mbs, predict, predicted_near_boundary

    assert predicted_near_boundary(predict(desc, IN_BAND_RPM), small)
    screened = identify_mbs(desc, IN_BAND_RPM, small)
    direct = identify_mbs(desc, IN_BAND_RPM, small, refine=True)
    assert screened.steps_per_period == direct.steps_per_period == (40, 80)
    assert sorted(screened.leading_by_steps_1_s) == [20, 40, 80]
    assert sorted(direct.leading_by_steps_1_s) == [40, 80]
    np.testing.assert_allclose(direct.exponents, screened.exponents, rtol=0, atol=SAME_RUNS_TOL_1_S,
                               err_msg="refine=True and the screened refinement ran the same simulations")


def test_far_from_a_band_the_screen_pair_is_kept(desc, small):
    from comparisons.harness.validation import identify_mbs, predict, predicted_near_boundary

    assert not predicted_near_boundary(predict(desc, FAR_RPM), small)
    far = identify_mbs(desc, FAR_RPM, small)
    assert far.steps_per_period == (20, 40)


def test_submission_puts_speeds_near_band_edges_first():
    from comparisons.harness.validate import _submission_order

    speeds = [300.0, 1200.0, 1286.0, 1297.0, 2500.0]
    order = _submission_order(speeds, [[1285.0, 1308.0]])
    assert order[:2] == [1286.0, 1297.0] and sorted(order) == speeds
    assert _submission_order(speeds, []) == speeds
