"""The multibody model's parts: stations between nodes, k copies in one system, drive options."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mbs_models import exudyn_model as em
from mbs_models.coordinate_map import PLANE_HORIZONTAL, PLANE_VERTICAL
from physical_description import default_description

DESC = default_description()
SPEED_RPM = 1125.0
PERIODS = 4
STEPS_PER_PERIOD = 100
# Station at the tip vs Exudyn's own Displacement / Acceleration output of the tip node: the
# Hermite weights there select the node coordinate exactly, so only round-off remains
# (relative to the ~1e-6 m and ~1e-2 m/s^2 signal sizes).
TIP_STATION_RTOL = 1e-12
TIP_STATION_DISP_ATOL_M = 1e-18
TIP_STATION_ACC_ATOL_M_S2 = 1e-14
# Two independent copies in one system vs each alone: the same equations, but Newton runs on
# the joint residual (relative tolerance 1e-10 of SolverSettings), so the trajectories agree
# to that tolerance times the amplitude, not bitwise.
COPY_RTOL = 1e-8
COPY_ATOL_M = 1e-15
COPY_ATOL_M_S = 1e-12


def _steps() -> tuple[int, float]:
    h = math.pi / em.speed_rad_s(SPEED_RPM) / STEPS_PER_PERIOD
    return PERIODS * STEPS_PER_PERIOD, h


def test_station_at_the_tip_is_exudyns_tip_output():
    drive = em.Drive(em.DRIVE_CONSTANT_SPEED, em.speed_rad_s(SPEED_RPM), 0.0)
    (h,) = em.build_copies(DESC, drive, [em.default_perturbation(DESC)], tip_sensors=True, accelerations=True)
    n, step = _steps()
    assert em.solve(h, em.SolverSettings(), n, step).ok
    _, tip_d, tip_a = em._tip_history(h)
    tip_x = DESC.tube.span_ends_m[-1]
    for plane in (PLANE_HORIZONTAL, PLANE_VERTICAL):
        st = em.station_response(h, tip_x, plane)
        np.testing.assert_allclose(st.displacement_m, tip_d[:, plane], rtol=TIP_STATION_RTOL,
                                   atol=TIP_STATION_DISP_ATOL_M, err_msg=f"tip displacement, plane {plane}")
        np.testing.assert_allclose(st.acceleration_m_s2, tip_a[:, plane], rtol=TIP_STATION_RTOL,
                                   atol=TIP_STATION_ACC_ATOL_M_S2, err_msg=f"tip acceleration, plane {plane}")


def test_k_copies_in_one_system_equal_separate_runs():
    drive = em.Drive(em.DRIVE_CONSTANT_SPEED, em.speed_rad_s(SPEED_RPM), 0.3)
    states = [em.default_perturbation(DESC, seed=k) for k in range(3)]
    n, step = _steps()
    copies = em.build_copies(DESC, drive, states)
    assert em.solve(copies[0], em.SolverSettings(), n, step).ok
    for k, (state, h) in enumerate(zip(states, copies)):
        (alone,) = em.build_copies(DESC, drive, [state])
        assert em.solve(alone, em.SolverSettings(), n, step).ok
        _, y_k, yd_k = em.beam_history(h)
        _, y_1, yd_1 = em.beam_history(alone)
        np.testing.assert_allclose(y_k, y_1, rtol=COPY_RTOL, atol=COPY_ATOL_M, err_msg=f"copy {k}: displacements")
        np.testing.assert_allclose(yd_k, yd_1, rtol=COPY_RTOL, atol=COPY_ATOL_M_S, err_msg=f"copy {k}: velocities")
    assert np.max(np.abs(em.beam_history(copies[0])[1] - em.beam_history(copies[1])[1])) > 0, \
        "copies started differently must differ"


def test_drive_and_station_inputs_are_typed_errors():
    with pytest.raises(em.ModelInputError, match="drive mode"):
        em.Drive("spin-up")
    with pytest.raises(em.ModelInputError, match="speed_rad_s"):
        em.Drive(em.DRIVE_FIXED_ANGLE, 10.0, 0.0)
    with pytest.raises(em.ModelInputError, match="initial_states"):
        em.build_copies(DESC, em.Drive(), [])
    (h,) = em.build_copies(DESC, em.Drive(em.DRIVE_FIXED_ANGLE, 0.0, 0.2), [None])
    with pytest.raises(em.ModelInputError, match="acceleration sensors"):
        em.station_response(h, 1.0, PLANE_HORIZONTAL)


# A ramp drive's spin vs the closed-form integral of omega(t): the velocity constraint is
# integrated by the trapezoidal rule, exact for a piecewise-linear omega with the kink on a
# step; measured 8e-13 rad over 24 rad.
RAMP_ANGLE_ATOL_RAD = 1e-9


def test_speed_ramp_follows_the_integral_of_omega():
    w1 = em.speed_rad_s(300.0)
    drive = em.Drive(em.DRIVE_SPEED_RAMP, 0.0, 0.4, final_speed_rad_s=w1, ramp_s=0.5)
    (h,) = em.build_copies(DESC, drive, [None])
    assert h.part.user_functions, "the ramp's symbolic function must be kept alive with the model"
    assert em.solve(h, em.SolverSettings(), 2000, 1.0 / 2000).ok
    spin = np.asarray(h.mbs.GetSensorStoredData(h.sensors["spin"]))
    t = spin[:, 0]
    exact = 0.4 + np.where(t <= 0.5, w1 * t**2 / (2 * 0.5), w1 * 0.5 / 2 + w1 * (t - 0.5))
    np.testing.assert_allclose(spin[:, 4], exact, rtol=0, atol=RAMP_ANGLE_ATOL_RAD, err_msg="psi(t) of the ramp")
    with pytest.raises(em.ModelInputError, match="ramp_s"):
        em.Drive(em.DRIVE_SPEED_RAMP, 0.0, 0.0, final_speed_rad_s=w1, ramp_s=0.0)
