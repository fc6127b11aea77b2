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
    _, tip_d, tip_a = em.tip_history(h)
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


# Hammer pulse vs scipy's DOP853 (rtol 1e-11) on Exudyn's own projected M, K, D at the
# same fixed blade angle: the trapezoidal rule at h = 1e-5 s leaves (omega h)^2 / 12 on the
# higher modes; measured 1e-4 of the peak tip displacement. 1e-3 still catches a force
# at the wrong station (3.8 instead of 3.41 m changes the response by ~20 %) or sign.
HAMMER_TIP_ATOL_FRACTION = 1e-3
#: Tolerances of the DOP853 reference itself: far below the compared HAMMER_TIP_ATOL_FRACTION
#: of the peak tip displacement, so the reference error does not enter the comparison.
REFERENCE_RTOL = 1e-11
REFERENCE_ATOL_M = 1e-16


def test_hammer_pulse_between_nodes_matches_an_independent_integration():
    from scipy.integrate import solve_ivp

    from mbs_models.coordinate_map import station_weights

    psi0, x_m, f0, tau, t_end, n = 0.3, 3.41, 10.0, 1e-3, 0.05, 5000
    (h,) = em.build_copies(DESC, em.Drive(em.DRIVE_FIXED_ANGLE, 0.0, psi0), [None])
    keep = em.add_point_force(h.mbs, h.part, x_m, PLANE_VERTICAL, f0, tau)
    h.mbs.Assemble()
    assert keep and em.solve(h, em.SolverSettings(), n, t_end / n).ok
    t, y, _ = em.beam_history(h)
    lin = em.linearized_beam_system(DESC, rotor_angle_rad=psi0)
    w = station_weights(h.beam_map, x_m, PLANE_VERTICAL)
    m_inv, k, d = np.linalg.inv(lin.mass), lin.stiffness, lin.damping
    nd = k.shape[0]

    def rhs(tt, z):
        f = f0 * math.sin(math.pi * tt / tau) if tt < tau else 0.0
        return np.concatenate([z[nd:], m_inv @ (w * f - k @ z[:nd] - d @ z[nd:])])

    ref = solve_ivp(rhs, (0, t_end), np.zeros(2 * nd), t_eval=t, rtol=REFERENCE_RTOL, atol=REFERENCE_ATOL_M, method="DOP853",
                    max_step=tau / 20).y[:nd].T
    i = h.beam_map.tip_displacements[1]
    np.testing.assert_allclose(y[:, i], ref[:, i], rtol=0, atol=HAMMER_TIP_ATOL_FRACTION * np.max(np.abs(ref[:, i])),
                               err_msg="vertical tip displacement after a hammer pulse at 3.41 m")
    with pytest.raises(em.ModelInputError, match="pulse_s"):
        em.add_point_force(h.mbs, h.part, x_m, PLANE_VERTICAL, f0, 0.0)


# Unbalance response started on the linear steady state: any mismatch in the 1x forcing
# (size m e omega^2, direction, phase) starts a transient of the same order as the orbit.
# Remaining: the trapezoidal phase error (omega h)^2 / 12 ~ 3e-4 at 100 steps per T_P over
# two revolutions, and the O(e^2) inertia terms; measured 7e-4 of the orbit radius (no
# unbalance: 1.3, opposite sign: 2.6).
UNBALANCE_ORBIT_ATOL_FRACTION = 5e-3


def test_static_unbalance_gives_the_linear_1x_orbit():
    from linear_models.rotor import rotor_terms

    d0 = DESC.with_asymmetry_factor(0.0)
    omega, psi0, u = em.speed_rad_s(SPEED_RPM), 0.2, 1e-4
    lin = em.linearized_beam_system(d0)
    g = rotor_terms(d0, omega, len(lin.labels), lin.tip_slopes, psi0).gyroscopic
    f = np.zeros(len(lin.labels), dtype=complex)
    f[lin.tip_displacements[0]], f[lin.tip_displacements[1]] = 1.0, -1j
    f *= u * omega**2 * np.exp(1j * psi0)
    amp = np.linalg.solve(lin.stiffness - omega**2 * lin.mass + 1j * omega * (lin.damping + g), f)
    drive = em.Drive(em.DRIVE_CONSTANT_SPEED, omega, psi0)
    (h,) = em.build_copies(d0, drive, [(amp.real, (1j * omega * amp).real)], unbalance_kg_m=u)
    n, step = 4 * STEPS_PER_PERIOD, math.pi / omega / STEPS_PER_PERIOD
    assert em.solve(h, em.SolverSettings(), n, step).ok
    t, y, _ = em.beam_history(h)
    ref = np.real(amp[None, :] * np.exp(1j * omega * t)[:, None])
    radius = float(np.max(np.abs(amp[list(lin.tip_displacements)])))
    for i in lin.tip_displacements:
        np.testing.assert_allclose(y[:, i], ref[:, i], rtol=0, atol=UNBALANCE_ORBIT_ATOL_FRACTION * radius,
                                   err_msg=f"1x unbalance orbit, {lin.labels[i]}")
