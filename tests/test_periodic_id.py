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

from comparisons.testlab.periodic_id import PeriodicIdError, identify_ambient, identify_free_decays, lift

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
#: Time scale of the ambient test system: the two-DOF system run 5 x faster (modes at 15 and
#: 20.5 Hz, Re rho ~ -1.8 1/s, parameter frequency 36.5 Hz), as the glider's first modes, so
#: a minute holds as many periods (~2200) and decay times as a rig's ambient record.
AMBIENT_TIME_SCALE = 5.0
#: Steps per period of the ambient simulation (exact transition matrices between steps).
AMBIENT_STEPS = 32
#: Ambient records, s: the long one and a quarter of it.
AMBIENT_LONG_S, AMBIENT_SHORT_S = 60.0, 15.0
#: The jackknife std of an output-only damping estimate against the theory's
#: sqrt(|Re rho| / (2 T)) (relative std 1 / sqrt(2 zeta omega T)): covariance-driven SSI is
#: not the maximum-likelihood estimate, measured 1.8-2.2 x the theory on this system (three
#: seeds); a std off by 3 x either way is a wrong std or a wrong estimator.
AMBIENT_STD_RATIO = (1.0 / 3.0, 3.0)
#: The std of a record 4 x longer must shrink by sqrt(4) = 2 (measured 1.95-2.04); this
#: accepts the jackknife's own scatter (8 segments: ~25 % each) and refuses a std that does
#: not shrink (ratio 1) or that comes from a fixed number of pieces of a different size.
AMBIENT_SHRINK = (1.4, 2.9)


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


def _ambient(a, period: float, duration_s: float, noise: float, seed: int):
    """Response of ``a`` to white random velocity kicks on both DOF at every step, sampled at the steps.

    Exact transition matrices between the AMBIENT_STEPS steps of a period (one scipy
    integration of the fundamental matrix over one period); the displacements are the outputs,
    with measurement noise ``noise`` of each channel's RMS.
    """
    grid = np.arange(AMBIENT_STEPS + 1) * period / AMBIENT_STEPS
    fund = solve_ivp(lambda t, x: (a(t) @ x.reshape(4, 4)).ravel(), (0, period), np.eye(4).ravel(), t_eval=grid,
                     rtol=RTOL, atol=1e-12, method="DOP853").y.T.reshape(-1, 4, 4)
    steps = [fund[j + 1] @ np.linalg.inv(fund[j]) for j in range(AMBIENT_STEPS)]
    rng = np.random.default_rng(seed)
    n = int(duration_s / period) * AMBIENT_STEPS
    kicks = np.zeros((n, 4))
    kicks[:, 2:] = rng.standard_normal((n, 2))
    x, y = np.zeros(4), np.empty((n, 2))
    for k in range(n):
        y[k] = x[:2]
        x = steps[k % AMBIENT_STEPS] @ (x + kicks[k])
    y = y.T + noise * np.sqrt(np.mean(y.T**2, axis=1, keepdims=True)) * rng.normal(size=(2, n))
    return np.arange(n) * period / AMBIENT_STEPS, y


def _fast(a):
    """The system run AMBIENT_TIME_SCALE x faster: y(t) = x(s t) obeys y' = s A(s t) y."""
    return lambda t: AMBIENT_TIME_SCALE * a(AMBIENT_TIME_SCALE * t)


def test_ambient_estimate_and_its_std_follow_the_output_only_theory():
    """Output-only, 1 % noise: the truth (scipy monodromy) within 3 std at 60 s, the std near
    sqrt(|Re rho| / 2T) and shrinking by ~2 from 15 s to 60 s."""
    period = PERIOD / AMBIENT_TIME_SCALE
    a = _fast(_system(0.15, 20.0))
    truth = _true_leading(a, period)
    t, y = _ambient(a, period, AMBIENT_LONG_S, 0.01, seed=0)
    psi = math.pi * t / period
    long = identify_ambient(lift(t, psi, y, start_s=0.0))
    short_n = t < AMBIENT_SHORT_S
    short = identify_ambient(lift(t[short_n], psi[short_n], y[:, short_n], start_s=0.0))
    assert abs(long.leading.real - truth) <= SIGMAS * long.leading_std_1_s, (long.leading, truth, long.leading_std_1_s)
    theory = math.sqrt(abs(truth) / (2 * AMBIENT_LONG_S))
    assert AMBIENT_STD_RATIO[0] <= long.leading_std_1_s / theory <= AMBIENT_STD_RATIO[1], (long.leading_std_1_s, theory)
    shrink = short.leading_std_1_s / long.leading_std_1_s
    assert AMBIENT_SHRINK[0] <= shrink <= AMBIENT_SHRINK[1], (short.leading_std_1_s, long.leading_std_1_s)


def test_ambient_growing_response_is_identified_unstable():
    """Inside the parametric resonance the ambient response grows (e^13 over 30 s); the
    covariance factorisation still holds and the growth rate comes out within 3 std."""
    omega_p = 2 * W[0]
    period = 2 * math.pi / omega_p / AMBIENT_TIME_SCALE
    a = _fast(_system(0.1, 0.0, omega_p))
    truth = _true_leading(a, period)
    assert truth > MIN_GROWTH_1_S, truth
    t, y = _ambient(a, period, 30.0, 0.01, seed=1)
    res = identify_ambient(lift(t, math.pi * t / period, y, start_s=0.0))
    assert res.leading.real > 0
    assert abs(res.leading.real - truth) <= SIGMAS * res.leading_std_1_s + FLOOR_1_S, (res.leading, truth)


def test_ambient_record_too_short_is_refused():
    period = PERIOD / AMBIENT_TIME_SCALE
    t, y = _ambient(_fast(_system(0.15, 20.0)), period, 3.0, 0.01, seed=0)
    with pytest.raises(PeriodicIdError, match="ambient record: .* periods, need >="):
        identify_ambient(lift(t, math.pi * t / period, y, start_s=0.0))


@pytest.mark.parametrize("seed", range(5))
def test_ambient_noise_alone_never_gives_a_decided_exponent(seed):
    """Measurement noise without a system (white, two channels, 20 s): the identification
    refuses it (no pole stable across orders) or its std leaves 0 within 3 std."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 20.0, 1.0 / 640.0)
    rec = lift(t, math.pi * t / 0.05, rng.normal(size=(2, t.size)), start_s=0.0)
    try:
        res = identify_ambient(rec)
    except PeriodicIdError as exc:
        assert "not stable at orders" in str(exc), exc
        return
    assert abs(res.leading.real) <= SIGMAS * res.leading_std_1_s, (res.leading, res.leading_std_1_s)
