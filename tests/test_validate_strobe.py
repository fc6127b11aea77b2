"""Sensors written once per T_P (``TimeGrid(store_every_step=False)``), what validation identifies from.

The reference is the same run stored every step and sampled at k T_P: the solver does the
same steps, only Exudyn's sensor write schedule differs.
"""

import math

import numpy as np
import pytest

from physical_description import default_description

#: Same solver steps, only the sensor write schedule differs: the samples are the same numbers.
SAME_RUN_TOL = 0.0
#: Sample times are k T_P (the step count times h, rounded to the step grid).
TIME_TOL_S = 1e-12


@pytest.fixture(scope="module")
def desc():
    return default_description()


@pytest.mark.parametrize("speed_rpm, steps", [(300.0, 100), (1297.367, 200)])
def test_once_per_period_equals_every_step_sampled(desc, speed_rpm, steps):
    from mbs_models.exudyn_model import ModelOptions, TimeGrid, default_perturbation, simulate

    tp = math.pi / (speed_rpm * math.pi / 30.0)
    y0 = default_perturbation(desc, 1e-6, seed=3)
    opt = ModelOptions(tip_sensors=True)
    every = simulate(desc, speed_rpm, TimeGrid(duration_s=7 * tp, steps_per_period=steps), opt, initial_beam_state=y0)
    strobe = simulate(desc, speed_rpm, TimeGrid(duration_s=7 * tp, steps_per_period=steps, store_every_step=False),
                      opt, initial_beam_state=y0)
    assert strobe.times_s.shape == (8,) and not strobe.stored_every_step and every.stored_every_step
    np.testing.assert_allclose(strobe.times_s, tp * np.arange(8), rtol=0, atol=TIME_TOL_S,
                               err_msg="stroboscopic sample times are not k T_P")
    np.testing.assert_allclose(strobe.states, every.states, rtol=0, atol=SAME_RUN_TOL,
                               err_msg="states at k T_P differ between the two write schedules")
    np.testing.assert_allclose(strobe.tip_stroboscopic_m, every.tip_stroboscopic_m, rtol=0, atol=SAME_RUN_TOL,
                               err_msg="tip displacement at k T_P differs between the two write schedules")
    assert strobe.tip_times_s.shape == (8,)
    assert every.tip_times_s.shape == (7 * steps + 1,)


def test_once_per_period_bad_options_name_the_field(desc):
    from mbs_models.exudyn_model import ModelInputError, TimeGrid, simulate

    tp = math.pi / (1125.0 * math.pi / 30.0)
    with pytest.raises(ModelInputError, match="store_every_step = False with sample = 'every_step'"):
        TimeGrid(duration_s=3 * tp, steps_per_period=50, sample="every_step", store_every_step=False)
    with pytest.raises(ModelInputError, match="duration_s = .* whole number of parameter periods"):
        simulate(desc, 1125.0, TimeGrid(duration_s=2.5 * tp, steps_per_period=50, store_every_step=False))
