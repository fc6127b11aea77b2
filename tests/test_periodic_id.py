"""Identification of Floquet exponents from sampled outputs (comparisons.testlab.periodic_id).

Reference values are independent of the code under test: a two-DOF linear periodic system
(periodic stiffness and a skew, gyroscope-like damping) whose monodromy matrix scipy's
``solve_ivp`` integrates over one period; its free decays, sampled at a rate that is no
integer multiple of the parameter frequency and at random phases, are the data.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from comparisons.testlab.periodic_id import PeriodicIdError, identify_free_decays, lift

#: Natural frequencies (rad/s), damping ratio and parameter frequency of the test system.
W = 2 * math.pi * np.array([3.0, 4.1])
ZETA = 0.02
OMEGA_P = 2 * math.pi * 7.3
PERIOD = 2 * math.pi / OMEGA_P
#: Sample rate, Hz: 27.4 samples per period (not an integer: phase locking must resample).
FS = 200.0
#: Integration tolerance of the reference runs (far below the 1 % measurement noise).
RTOL = 1e-9
#: Agreement asked of the leading exponent, in standard deviations of the estimate ...
SIGMAS = 3.0
#: ... plus this floor, 1/s: the spline resampling and the 1e-10 integration error (~1e-4).
FLOOR_1_S = 1e-3
#: Largest std accepted from 6 decays of 8 s at 1 % noise, 1/s (measured ~1e-3; a fit that
#: does not resolve the leading pair scatters by O(0.1) between hits).
MAX_STD_1_S = 0.05
#: The pumped system's growth rate must exceed this, 1/s (scipy gives +0.090).
MIN_GROWTH_1_S = 0.05
#: Lifting of a smooth function of the angle: the cubic spline's error bound
#: 5/384 (omega h)^4 at 11.5 samples per wave of the 4th harmonic of psi and the largest
#: jittered gap (1.6 / fs) is 7.6e-3 (measured 1.8e-3); a sample off by one phase step
#: (2 pi / 16 of a period) would be wrong by O(1).
SPLINE_TOL = 8e-3


def _jittered(duration_s: float, fs: float, rng) -> np.ndarray:
    """Uneven sample times: a rate ``fs`` with each sample moved by up to 30 % of the spacing."""
    return (np.arange(int(duration_s * fs)) + rng.uniform(-0.3, 0.3, int(duration_s * fs))) / fs + 0.3 / fs


def _system(eps_k: float, skew_k: float, omega_p: float = OMEGA_P):
    """x' = A(t) x with A(t) = A0 + cos(omega_p t) Ac + sin(omega_p t) As."""
    z = np.zeros((2, 2))
    c = np.diag(2 * ZETA * W) + np.array([[0, 0.8], [-0.8, 0]])
    a0 = np.block([[z, np.eye(2)], [-np.diag(W**2), -c]])
    ac = np.block([[z, z], [-eps_k * np.diag(W**2), z]])
    a_s = np.block([[z, z], [-skew_k * np.array([[0.0, 1.0], [1.0, 0.0]]), z]])

    def a(t):
        return a0 + math.cos(omega_p * t) * ac + math.sin(omega_p * t) * a_s
    return a


def _true_leading(a, period: float = PERIOD) -> float:
    phi = solve_ivp(lambda t, x: (a(t) @ x.reshape(4, 4)).ravel(), (0, period), np.eye(4).ravel(),
                    rtol=1e-12, atol=1e-12).y[:, -1].reshape(4, 4)
    return float(np.max(np.log(np.abs(np.linalg.eigvals(phi))) / period))


def _decays(a, hits: int, duration_s: float, noise: float, seed: int, period: float = PERIOD):
    """Free decays from random states at random phases, uneven sample times, noise of each RMS.

    One integration of the fundamental matrix X(t) (x(t) = X(t) X(t0)^-1 x0) serves all hits.
    """
    rng = np.random.default_rng(seed)
    t0s = rng.uniform(0, period, hits)  # the phase each decay starts at
    times = [_jittered(duration_s, FS, rng) for _ in range(hits)]
    t_all = np.concatenate([t0s] + [t + t0 for t, t0 in zip(times, t0s)])
    order = np.argsort(t_all)
    sol = solve_ivp(lambda t, x: (a(t) @ x.reshape(4, 4)).ravel(), (0, t_all.max()), np.eye(4).ravel(),
                    t_eval=t_all[order], rtol=RTOL, atol=1e-12, method="DOP853")
    fund = np.empty((t_all.size, 4, 4))
    fund[order] = sol.y.T.reshape(-1, 4, 4)
    recs, at = [], hits
    for j, (ts, t0) in enumerate(zip(times, t0s)):
        x0 = np.linalg.solve(fund[j], rng.normal(size=4))
        y = (fund[at:at + ts.size] @ x0)[:, :2].T
        at += ts.size
        y = y + noise * np.sqrt(np.mean(y**2, axis=1, keepdims=True)) * rng.normal(size=y.shape)
        recs.append(lift(ts, math.pi * (ts + t0) / period, y, start_s=0.0))
    return recs


@pytest.mark.parametrize("eps_k, skew_k", [(0.15, 20.0), pytest.param(0.6, 0.0, marks=pytest.mark.slow)],
                         ids=["coupled", "strongly-periodic"])
def test_leading_exponent_matches_the_monodromy_within_its_std(eps_k, skew_k):
    """Two stable systems (coupled planes; a 60 % stiffness modulation): the identified leading
    exponent agrees with the scipy monodromy's within 3 std + floor, 1 % noise, 6 decays."""
    a = _system(eps_k, skew_k)
    truth = _true_leading(a)
    res = identify_free_decays(_decays(a, 6, 8.0, 0.01, seed=1))
    err = abs(res.leading.real - truth)
    assert err <= SIGMAS * res.leading_std_1_s + FLOOR_1_S, (res.leading, truth, res.leading_std_1_s)
    assert 0 < res.leading_std_1_s < MAX_STD_1_S, res.leading_std_1_s
    assert res.records == 6 and res.jackknife_1_s.size == 6


def test_unstable_system_is_identified_unstable():
    """A system pumped inside its first parametric resonance (omega_P ~ 2 omega_1) grows;
    the sign and value of the growth rate come out of the decays."""
    omega_p = 2 * W[0]
    period = 2 * math.pi / omega_p
    a = _system(0.1, 0.0, omega_p)
    truth = _true_leading(a, period)
    assert truth > MIN_GROWTH_1_S, truth  # the reference itself must be unstable, or the test proves nothing
    res = identify_free_decays(_decays(a, 6, 8.0, 0.01, seed=2, period=period))
    assert res.leading.real > 0
    assert abs(res.leading.real - truth) <= SIGMAS * res.leading_std_1_s + FLOOR_1_S, (res.leading, truth)


def test_lifting_resamples_at_fixed_rotor_phases():
    """A channel that is a function of the angle alone lifts to the same row in every period."""
    rng = np.random.default_rng(0)
    ts = _jittered(2.0, 300.0, rng)
    psi = 3.0 + 41.0 * ts  # any start angle, 41 rad/s
    rec = lift(ts, psi, np.cos(4 * psi + 0.3)[None], start_s=0.2)
    k0 = math.ceil(np.interp(0.2, ts, psi) / math.pi)
    phases = math.pi * (k0 + np.arange(rec.data.shape[0])[:, None] + np.arange(rec.phases)[None, :] / rec.phases)
    np.testing.assert_allclose(rec.data, np.cos(4 * phases + 0.3), atol=SPLINE_TOL,
                               err_msg="lifted samples are not at the fixed phases psi = pi (k + j / m)")
    assert rec.start_s >= 0.2 and rec.data.shape[0] >= 20
    np.testing.assert_allclose(rec.period_s, math.pi / 41.0, rtol=1e-12, err_msg="period from the rotor angle")


def test_bad_data_is_refused_with_the_record_named():
    ts = np.arange(0, 1, 1 / FS)
    y = np.sin(ts)[None].copy()
    y[0, 10] = np.nan
    with pytest.raises(PeriodicIdError, match="hit 3: NaN"):
        lift(ts, 20 * ts, y, start_s=0.0, name="hit 3")
    with pytest.raises(PeriodicIdError, match="shorter than one period"):
        lift(ts[:20], 2 * ts[:20], np.sin(ts[:20])[None], start_s=0.0, name="hit 1")
    rec = lift(ts, 20 * ts, np.sin(ts)[None], start_s=0.0)
    with pytest.raises(PeriodicIdError, match="needs >= 2"):
        identify_free_decays([rec])
