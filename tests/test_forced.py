"""Steady unbalance response by harmonic balance vs independent references.

References: the exact rotor-frame steady state of the isotropic tube (a constant solution
of a time-invariant system), and DOP853 time integration of the periodic system to its
periodic steady state (shooting over one forcing period), for isotropic and anisotropic tubes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import linalg
from scipy.integrate import solve_ivp

from linear_models.fem import build_dof_map, structure_matrices
from linear_models.forced import ForcedResponseError, sensor_matrix, unbalance_response
from linear_models.rotating_frame import exact_unstable_bands, rotation_generator
from linear_models.rotor import glider_system, speed_rad_s, unbalance_force
from physical_description import default_description

# Harmonic balance and the rotor-frame solve are both direct linear solves of the same
# physics; they agree to round-off of a 260x260 complex solve (condition ~1e6 near resonance).
EXACT_RTOL = 1e-8
# DOP853 at rtol 1e-11 / atol tiny over one forcing period, then a 2n x 2n shooting solve:
# the 1x coefficient is good to ~1e-8; 1e-6 leaves room and is far below the 1 % target.
TIME_RTOL = 1e-6
# A circle: |A_v| = |A_w| and a 90 deg lag of w, to round-off of the solve.
CIRCLE_RTOL = 1e-9
# An ellipse of the anisotropic tube: backward-whirl part at least 0.5 % of the forward part
# (measured 1 % at 2500 rpm on the overhang, where the response tends to the mass line, up to
# 108 % at 1100 rpm, between the split criticals; a circle has exactly 0, to round-off).
ELLIPSE_MIN_BACKWARD = 0.005
SPEEDS_OUTSIDE_BANDS_RPM = (600.0, 1100.0, 1500.0, 2500.0)
ANISOTROPY = 1.3


def _forward_backward(a_v, a_w):
    """Forward and backward circular parts of the orbit Re((a_v, a_w) e^{i w t})."""
    return 0.5 * (a_v + 1j * a_w), 0.5 * (a_v - 1j * a_w)


def test_isotropic_orbit_is_circular():
    """In the rotor frame the isotropic system is time invariant and the unbalance force
    constant, so the steady response is constant in the rotor frame: a circle traversed at
    omega in the inertial frame (|A_v| = |A_w|, w lagging v by 90 deg, no 3x part)."""
    r = unbalance_response(default_description(), SPEEDS_OUTSIDE_BANDS_RPM)
    a = r.complex_amplitude_m
    np.testing.assert_allclose(a[:, 1], -1j * a[:, 0], rtol=CIRCLE_RTOL, atol=0,
                               err_msg="isotropic orbit: w must equal v delayed by 90 deg, same amplitude")
    assert np.all(r.order3_amplitude_m <= CIRCLE_RTOL * r.amplitude_m)


def test_isotropic_matches_rotor_frame_steady_state():
    """Rotor frame: K_rot z = f(0) with K_rot = -w^2 M + w C J + K; y(t) = exp(w t J) z."""
    d = default_description()
    st = structure_matrices(d)
    jg = rotation_generator(st.dofs)
    smat = sensor_matrix(st.dofs, [s["x_m"] for s in d.rig.sensors])
    r = unbalance_response(d, SPEEDS_OUTSIDE_BANDS_RPM)
    for k, rpm in enumerate(SPEEDS_OUTSIDE_BANDS_RPM):
        sys0 = glider_system(d, rpm, structure=st)
        om = speed_rad_s(rpm)
        m0, c0, k0 = sys0.mass_at(0.0), sys0.damping_at(0.0), sys0.stiffness_at(0.0)
        k_rot = -(om**2) * m0 + om * c0 @ jg + k0
        f0 = np.real(unbalance_force(st.mass.shape[0], st.dofs.tip_displacements, d.rig.unbalance_kg_m, om))
        z = np.linalg.solve(k_rot, f0)
        ref = smat @ ((np.eye(jg.shape[0]) - 1j * jg) @ z)  # Re((z - iJz) e^{iwt}) = R(wt) z
        np.testing.assert_allclose(r.complex_amplitude_m[:, :, k], ref, rtol=EXACT_RTOL, atol=0,
                                   err_msg=f"harmonic balance vs rotor-frame steady state at {rpm} rpm")


def _shooting_1x(desc, rpm):
    """1x complex amplitude of the tip (v, w) by DOP853 integration to the periodic steady state."""
    st = structure_matrices(desc)
    system = glider_system(desc, rpm, structure=st)
    om = speed_rad_s(rpm)
    n = system.n_dof
    f = unbalance_force(n, st.dofs.tip_displacements, desc.rig.unbalance_kg_m, om)
    period = 2 * np.pi / om

    def rhs(t, x):
        a = system.state_matrix_at(t)
        xm = x.reshape(2 * n, -1)
        out = a @ xm
        out[n:, -1] += np.linalg.solve(system.mass_at(t), np.real(f * np.exp(1j * om * t)))
        return out.ravel()

    x0 = np.hstack([np.eye(2 * n), np.zeros((2 * n, 1))]).ravel()
    sol = solve_ivp(rhs, (0, period), x0, method="DOP853", rtol=1e-11, atol=1e-20)
    xt = sol.y[:, -1].reshape(2 * n, -1)
    start = np.linalg.solve(np.eye(2 * n) - xt[:, :-1], xt[:, -1])  # periodic initial state
    ts = np.linspace(0, period, 64, endpoint=False)
    run = solve_ivp(rhs, (0, period), np.hstack([np.zeros((2 * n, 2 * n)), start[:, None]]).ravel(),
                    method="DOP853", rtol=1e-11, atol=1e-20, t_eval=ts)
    y = run.y.reshape(2 * n, 2 * n + 1, -1)[:n, -1, :]
    iv, iw = st.dofs.tip_displacements
    coef = 2.0 / ts.size * (y @ np.exp(-1j * om * ts))
    return coef[[iv, iw]]


@pytest.mark.parametrize("factor, rpm", [(1.0, 1100.0), (ANISOTROPY, 600.0), (ANISOTROPY, 1500.0),
                                         (ANISOTROPY, 2500.0)])
def test_matches_time_integration(factor, rpm):
    d = default_description().with_tube(stiffness_factor_z=factor)
    tip = [{"name": "tip", "x_m": d.tube.length_m}]
    r = unbalance_response(d, [rpm], sensors=tip)
    ref = _shooting_1x(d, rpm)
    np.testing.assert_allclose(r.complex_amplitude_m[0, :, 0], ref, rtol=TIME_RTOL, atol=0,
                               err_msg=f"harmonic balance vs DOP853 steady state, factor {factor}, {rpm} rpm")


def test_anisotropic_orbit_is_an_ellipse():
    d = default_description().with_tube(stiffness_factor_z=ANISOTROPY)
    r = unbalance_response(d, SPEEDS_OUTSIDE_BANDS_RPM)
    fw, bw = _forward_backward(r.complex_amplitude_m[:, 0], r.complex_amplitude_m[:, 1])
    assert np.all(np.abs(bw) > ELLIPSE_MIN_BACKWARD * np.abs(fw)), np.abs(bw) / np.abs(fw)


def test_unstable_band_gives_nan_and_flag():
    d = default_description()
    (lo, hi), = exact_unstable_bands(d, 1200.0, 1400.0, 5.0)
    r = unbalance_response(d, [lo - 20.0, 0.5 * (lo + hi), hi + 20.0])
    assert list(r.unstable) == [False, True, False]
    assert np.all(np.isnan(r.amplitude_m[:, :, 1])) and np.all(np.isfinite(r.amplitude_m[:, :, [0, 2]]))
    dd = r.to_dict()
    # to_dict keeps NaN (the JSON writers turn it into null once, comparisons.results.jsonio.finite_json)
    assert math.isnan(dd["amplitude_m"][0][0][1]) and dd["unstable"][1] is True
    assert dd["sensors"] == list(d.rig.sensors) and dd["directions"] == ["horizontal", "vertical"]


def test_sensor_matrix_interpolates_a_cubic_exactly():
    """Hermite cubics reproduce any cubic field from its nodal values and slopes."""
    dofs = build_dof_map(default_description())
    c = np.array([0.3, -0.2, 0.05, 0.01])
    w = lambda x: c[0] + c[1] * x + c[2] * x**2 + c[3] * x**3  # noqa: E731
    dw = lambda x: c[1] + 2 * c[2] * x + 3 * c[3] * x**2  # noqa: E731
    q = np.zeros(dofs.n_dof)
    xs = dofs.node_x_m[-2:]  # the overhang element (no fixed DOF at its tip)
    for node, x in zip((dofs.n_nodes - 2, dofs.n_nodes - 1), xs):
        for kind, val in ((0, w(x)), (1, dw(x))):
            if dofs.index(1, node, kind) >= 0:
                q[dofs.index(1, node, kind)] = val
    xq = [3.1, 3.4, 3.77]
    got = sensor_matrix(dofs, xq)[:, 1] @ q
    # the sleeve node at 3.0 m holds w = 0: subtract that nodal term from the reference
    n1 = lambda x: 1 - 3 * ((x - 3.0) / 0.8) ** 2 + 2 * ((x - 3.0) / 0.8) ** 3  # noqa: E731
    ref = np.array([w(x) - w(3.0) * n1(x) for x in xq])
    np.testing.assert_allclose(got, ref, rtol=1e-12, err_msg="Hermite interpolation of a cubic")
    with pytest.raises(ForcedResponseError, match="3.9"):
        sensor_matrix(dofs, [3.9])
