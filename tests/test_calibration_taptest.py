"""Tap-test model modes (rotor at rest at a blade angle) and calibration from identified modes.

The identified modes come from the test-lab chain (FRFs of the linear model at rest, computed
by direct frequency-response solves, then LSCF with automatic pole selection), independent
of the state-space eigen-solve in :func:`modes_at_blade_angle`.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from comparisons.testlab import bands_around, identify_modes
from linear_models.calibration import CalibrationError, calibrate_from_taptest, modes_at_blade_angle
from linear_models.fem import structure_matrices
from linear_models.reduction import plane_modes
from linear_models.rotor import glider_at_rest
from physical_description import default_description

# Calibrated stiffness factors within 0.2 % (the identified frequency's 0.1 %, squared in EI).
FACTOR_RTOL = 2e-3
# Identified vs model modes (frequencies within 0.1 %, damping within 5 %).
FREQ_RTOL = 1e-3
DAMPING_RTOL = 0.05
# Undamped eigen-solve vs the plane eigenproblem with the tilt inertia replaced: same
# matrices, two solvers; round-off only.
EXACT_RTOL = 1e-9
# Ignoring the blade angle must make the default tube look anisotropic by more than this:
# the split J_m -+ dJ moves the first pair apart by ~4 %, i.e. ~8 % in stiffness.
NAIVE_MIN_ERROR = 0.01
NOISE_RATIO = 0.01
ANISOTROPY = 1.3
FREQ_LINES_HZ = np.arange(0.0, 256.0, 0.125)
BAND_CENTRE_HZ = 20.0
BAND_HALF_WIDTH = 0.2  # 16-24 Hz holds the first modes of both planes of every tube tested here (19.4-22.4 Hz)


def _synthetic_taptest(desc, blade_angle_deg: float, seed: int = 7) -> list[dict]:
    """FRFs of the tip (driving point per plane) from (K - w^2 M + i w B)^-1, noise seeded, then EMA."""
    s = structure_matrices(desc)
    m, b, k = glider_at_rest(desc, math.radians(blade_angle_deg), structure=s)
    w = 2 * np.pi * FREQ_LINES_HZ
    rng = np.random.default_rng(seed)
    out = []
    for plane, dof in zip(("horizontal", "vertical"), s.dofs.tip_displacements):
        e = np.zeros(m.shape[0])
        e[dof] = 1.0
        h = np.array([np.linalg.solve(k - wi**2 * m + 1j * wi * b, e)[dof] for wi in w])
        h = h + NOISE_RATIO * np.sqrt(np.mean(np.abs(h) ** 2)) * (rng.standard_normal(h.size)
                                                                   + 1j * rng.standard_normal(h.size)) / np.sqrt(2)
        (mode,) = identify_modes(FREQ_LINES_HZ, h[None, :], bands_around([BAND_CENTRE_HZ], BAND_HALF_WIDTH), planes=[plane])
        out.append(mode.to_dict())
    return out


def test_rest_modes_split_by_tilt_inertia():
    """At blade angle 0 the horizontal first mode carries J_m + dJ, the vertical J_m - dJ."""
    d = default_description().with_damping_ratio(0.0)
    got = {m.plane: m.frequency_hz for m in modes_at_blade_angle(d, 0.0)}
    jm, dj = d.rotor.mean_tilt_inertia_kg_m2, d.rotor.inertia_asymmetry_kg_m2
    # J_e enters only through G ~ omega (zero at rest); keep it admissible for the disc
    ref_h, ref_v = (plane_modes(d.with_rotor(polar_inertia_kg_m2=2 * j, mean_tilt_inertia_kg_m2=j,
                                             inertia_asymmetry_kg_m2=0.0)).frequencies_hz[p][0]
                    for p, j in ((0, jm + dj), (1, jm - dj)))
    np.testing.assert_allclose([got["horizontal"], got["vertical"]], [ref_h, ref_v], rtol=EXACT_RTOL,
                               err_msg="rest modes with dM(0) vs tilt inertia J_m +- dJ per plane")
    got90 = {m.plane: m.frequency_hz for m in modes_at_blade_angle(d, math.pi / 2)}
    np.testing.assert_allclose([got90["horizontal"], got90["vertical"]], [ref_v, ref_h], rtol=EXACT_RTOL,
                               err_msg="at 90 deg the split is reversed")


def test_identified_modes_match_model_modes():
    d = default_description()
    ident = {m["plane"]: m for m in _synthetic_taptest(d, 0.0)}
    for mm in modes_at_blade_angle(d, 0.0):
        np.testing.assert_allclose(ident[mm.plane]["frequency_hz"], mm.frequency_hz, rtol=FREQ_RTOL,
                                   err_msg=f"{mm.plane}: identified vs model frequency")
        np.testing.assert_allclose(ident[mm.plane]["damping_ratio"], mm.damping_ratio, rtol=DAMPING_RTOL,
                                   err_msg=f"{mm.plane}: identified vs model damping ratio")


def test_default_tube_calibrates_back_to_factors_one():
    d = default_description()
    r = calibrate_from_taptest(d, _synthetic_taptest(d, 0.0), blade_angle_deg=0.0)
    np.testing.assert_allclose([r.stiffness_factor_z, r.stiffness_factor_y, r.horizontal_factor], 1.0,
                               rtol=FACTOR_RTOL, err_msg="default tap test must calibrate back to factors 1")
    # the same data read without the rotor at rest (dJ ignored) invents an anisotropy
    naive = calibrate_from_taptest(d.with_asymmetry_factor(0.0), _synthetic_taptest(d, 0.0))
    assert abs(naive.stiffness_factor_z - 1.0) > NAIVE_MIN_ERROR


@pytest.mark.parametrize("blade_angle_deg", [0.0, 30.0])
def test_anisotropic_tube_factor_recovered(blade_angle_deg):
    measured = default_description().with_tube(stiffness_factor_z=ANISOTROPY)
    r = calibrate_from_taptest(default_description(), _synthetic_taptest(measured, blade_angle_deg),
                               blade_angle_deg=blade_angle_deg)
    np.testing.assert_allclose(r.stiffness_factor_z, ANISOTROPY, rtol=FACTOR_RTOL,
                               err_msg=f"stiffness_factor_z recovered at blade angle {blade_angle_deg}")
    np.testing.assert_allclose(r.stiffness_factor_y, 1.0, rtol=FACTOR_RTOL, err_msg="vertical factor stays 1")


@pytest.mark.parametrize("modes, match", [
    ([], "no identified mode"),
    ([{"plane": "axial", "frequency_hz": 20.0}], "modes\\[0\\].plane"),
    ([{"plane": "horizontal", "frequency_hz": -1.0}], "modes\\[0\\].frequency_hz"),
    ([{"frequency_hz": 20.0}], "modes\\[0\\]"),
])
def test_bad_modes_name_the_field(modes, match):
    with pytest.raises(CalibrationError, match=match):
        calibrate_from_taptest(default_description(), modes)
