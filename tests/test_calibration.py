"""Calibration of the tube to a measured natural frequency at rest."""

import numpy as np
import pytest

from physical_description import default_description
from linear_models.calibration import CalibrationError, calibrate
from linear_models.reduction import plane_modes

# The TOML stores the calibrated wall thickness to 1e-9 m (7 digits); the exact solution
# must round to it, so it lies within half a unit, 5e-10 m, of the stored value.
THICKNESS_ATOL_M = 5e-10
# Scaling EI of one plane scales all its frequencies by sqrt(factor) exactly (K -> c K),
# so the calibrated factor is (f_target / f_0)^2 up to the brentq tolerance (1e-13).
FACTOR_RTOL = 1e-10
# Frequencies of the untouched plane: E and stiffness_factor_z change by reciprocal
# factors, EI_z = s_z E I is reproduced to round-off.
UNCHANGED_RTOL = 1e-12
# Achieved vs target frequency: brentq stops at 1e-13 relative in the parameter.
ACHIEVED_RTOL = 1e-12


def test_wall_thickness_reproduces_toml():
    d = default_description()
    r = calibrate(d, "wall_thickness_m", 19.75)
    np.testing.assert_allclose(r.value, 0.001924768, rtol=0, atol=THICKNESS_ATOL_M,
                               err_msg="calibrated wall thickness vs the TOML's 0.001924768 m")
    np.testing.assert_allclose(r.achieved_frequency_hz, 19.75, rtol=ACHIEVED_RTOL, err_msg="achieved frequency")
    assert r.description.tube.wall_thickness_m == r.value and r.iterations > 0


@pytest.mark.parametrize("parameter, plane, target", [("stiffness_factor_z", 0, 25.0), ("stiffness_factor_y", 1, 15.0)])
def test_plane_stiffness_factor(parameter, plane, target):
    d = default_description()
    f0 = plane_modes(d).frequencies_hz
    r = calibrate(d, parameter, target)
    np.testing.assert_allclose(r.value, (target / f0[plane][0]) ** 2, rtol=FACTOR_RTOL,
                               err_msg=f"{parameter}: factor must be (f/f0)^2")
    f1 = plane_modes(r.description).frequencies_hz
    np.testing.assert_allclose(f1[plane], f0[plane] * np.sqrt(r.value), rtol=FACTOR_RTOL,
                               err_msg=f"{parameter}: all modes of the plane scale by sqrt(factor)")
    np.testing.assert_allclose(f1[1 - plane], f0[1 - plane], rtol=UNCHANGED_RTOL,
                               err_msg=f"{parameter}: the other plane must be unchanged")


def test_higher_mode_target():
    d = default_description().with_tube(elements_per_span=4)
    r = calibrate(d, "stiffness_factor_z", 100.0, mode=1)
    np.testing.assert_allclose(plane_modes(r.description).frequencies_hz[0][1], 100.0, rtol=ACHIEVED_RTOL,
                               err_msg="second horizontal mode calibrated")


def test_unreachable_target():
    with pytest.raises(CalibrationError, match=r"stiffness_factor_z.*10000 Hz.*\[0\.001, 1000\]"):
        calibrate(default_description(), "stiffness_factor_z", 1.0e4)
    with pytest.raises(CalibrationError, match="wall_thickness_m"):
        calibrate(default_description(), "wall_thickness_m", 1.0e4)
    with pytest.raises(CalibrationError, match="must be one of"):
        calibrate(default_description(), "length_m", 20.0)
