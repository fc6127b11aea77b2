"""Order analysis of a synthetic run-up with a known order content and a known resonance."""

from __future__ import annotations

import numpy as np
import pytest

from comparisons.testlab import OrderError, order_analysis

FS_HZ = 1024.0
DURATION_S = 60.0
RPM0, RPM1 = 300.0, 2500.0
FN_HZ = 20.0
ZETA = 0.05
A1_M = 1e-4    # 1x amplitude scale (the resonance curve's high-speed asymptote)
A2_M = 2e-6    # constant 2x amplitude
SENSORS = [{"name": "tip", "x_m": 3.8}]
# The tachometer speed is the window-weighted mean of psi' -- for a linear ramp exactly the
# speed at the window centre; round-off of np.gradient only.
SPEED_RTOL = 1e-9
# The quasi-static 1x amplitude varies by ~ +-2 % across a 1 s window near the peak
# (37 rpm/s ramp, half-power width ~120 rpm); the window average sits within 2 % of it.
AMPLITUDE_RTOL = 0.02
# Peak speed: smearing over the symmetric window shifts the peak by << the 37 rpm window
# span; 1 % of the peak speed (12 rpm) is the test's resolution.
PEAK_SPEED_RTOL = 0.01
# A constant 2x order: at 300 rpm a 1 s window holds only 5 revolutions and the 1x (4x larger
# there) leaks through the Hann side lobes one order away: measured 1.7 % at the lowest speeds,
# < 0.3 % above 600 rpm; noise (1e-8 m rms) adds < 1e-3 relative.
ORDER2_RTOL = 0.02


def _quasi_static_1x(rpm):
    r = (rpm / 60.0) / FN_HZ
    return A1_M * r**2 / (1 - r**2 + 2j * ZETA * r)


def _runup(seed=3):
    t = np.arange(int(FS_HZ * DURATION_S)) / FS_HZ
    w0, w1 = RPM0 * np.pi / 30, RPM1 * np.pi / 30
    alpha = (w1 - w0) / DURATION_S
    psi = w0 * t + 0.5 * alpha * t**2
    rpm = (w0 + alpha * t) * 30 / np.pi
    a1 = _quasi_static_1x(rpm)
    rng = np.random.default_rng(seed)
    v = np.real(a1 * np.exp(1j * psi)) + A2_M * np.cos(2 * psi)
    w = np.real(-1j * a1 * np.exp(1j * psi)) + A2_M * np.sin(2 * psi)
    x = np.array([[v, w]]) + 1e-8 * rng.standard_normal((1, 2, t.size))
    return t, psi, x, (w0, alpha)


def test_orders_speed_and_peak_from_a_synthetic_runup():
    t, psi, x, (w0, alpha) = _runup()
    r = order_analysis(x, np.mod(psi, 2 * np.pi), FS_HZ, sensors=SENSORS, window_s=1.0)
    true_rpm = (w0 + alpha * r.times_s) * 30 / np.pi
    np.testing.assert_allclose(r.speeds_rpm, true_rpm, rtol=SPEED_RTOL, err_msg="window speed from tachometer")
    c1 = r.order_cuts[0, 0]
    ref = np.abs(_quasi_static_1x(r.speeds_rpm))
    np.testing.assert_allclose(c1, np.vstack([ref, ref]), rtol=AMPLITUDE_RTOL, err_msg="1x order cut")
    np.testing.assert_allclose(r.order_cuts[1, 0], A2_M, rtol=ORDER2_RTOL, err_msg="2x order cut")
    peak_rpm = FN_HZ * 60 / np.sqrt(1 - 2 * ZETA**2)
    peak_amp = A1_M / (2 * ZETA * np.sqrt(1 - ZETA**2))  # max of r^2 / |1 - r^2 + 2 i zeta r|
    for p in r.order1_peaks:
        np.testing.assert_allclose(p["speed_rpm"], peak_rpm, rtol=PEAK_SPEED_RTOL, err_msg=f"1x peak speed {p}")
        np.testing.assert_allclose(p["amplitude_m"], peak_amp, rtol=AMPLITUDE_RTOL, err_msg=f"1x peak amplitude {p}")
    # the waterfall's dominant line is the 1x order: within one frequency line of speed/60
    df = r.freq_hz[1] - r.freq_hz[0]
    ridge = r.freq_hz[np.argmax(r.waterfall[0, 0], axis=0)]
    assert np.all(np.abs(ridge - r.speeds_rpm / 60) <= df), np.max(np.abs(ridge - r.speeds_rpm / 60))
    d = r.to_dict(include_waterfall=False)
    assert d["sensors"] == SENSORS and d["directions"] == ["horizontal", "vertical"]
    assert [p["direction"] for p in d["order1_peaks"]] == ["horizontal", "vertical"]


def test_runup_and_rundown_are_mirror_images():
    t, psi, x, _ = _runup()
    up = order_analysis(x, psi, FS_HZ, sensors=SENSORS, window_s=1.0)
    # time-reversed record: a run-down with the angle running backwards -> reflect to forward spin
    down = order_analysis(x[..., ::-1], -psi[::-1], FS_HZ, sensors=SENSORS, window_s=1.0)
    assert down.speeds_rpm[0] > down.speeds_rpm[-1]
    np.testing.assert_allclose(down.order1_peaks[0]["speed_rpm"], up.order1_peaks[0]["speed_rpm"],
                               rtol=PEAK_SPEED_RTOL, err_msg="a quasi-static run-down peaks at the same speed")


@pytest.mark.parametrize("kw, match", [
    ({"window_s": 100.0}, "window_s"),
    ({"overlap": 1.0}, "overlap"),
    ({"orders": (0,)}, "orders"),
])
def test_bad_options_name_the_option(kw, match):
    x = np.zeros((1, 2, 4096))
    with pytest.raises(OrderError, match=match):
        order_analysis(x, np.linspace(0, 100, 4096), FS_HZ, sensors=SENSORS, **kw)


# Whole revolutions, uniform samples: the discrete orthogonality of e^{i k psi} is exact to round-off.
EXACT_RTOL = 1e-10


def test_order_amplitude_of_a_steady_record_is_exact():
    """x = Re(A e^{i (psi - psi0)}) + Re(B e^{3 i (psi - psi0)}) over 7 revolutions at 1100 rpm."""
    from comparisons.testlab import order_amplitude

    om, n_rev, per_rev = 1100 * np.pi / 30, 7, 96
    psi0 = 0.4
    t = np.arange(n_rev * per_rev) * (2 * np.pi / om) / per_rev
    psi = psi0 + om * t
    a, b = 3e-5 * np.exp(-0.7j), 2e-7 * np.exp(1.1j)
    x = np.real(a * np.exp(1j * (psi - psi0)) + b * np.exp(3j * (psi - psi0)))
    np.testing.assert_allclose(order_amplitude(x, np.mod(psi, 2 * np.pi), 1, psi0), a, rtol=EXACT_RTOL,
                               err_msg="1x complex amplitude")
    np.testing.assert_allclose(order_amplitude(x, psi, 3, psi0), b, rtol=EXACT_RTOL, err_msg="3x complex amplitude")
    with pytest.raises(OrderError, match="revolutions"):
        order_amplitude(x[:10], psi[:10])


def test_acceleration_to_displacement_of_periodic_components():
    from comparisons.testlab import acceleration_to_displacement

    t = np.arange(4096) / FS_HZ  # 4 s: 20 Hz and 55.25 Hz are periodic in the record
    x = 1e-4 * np.sin(2 * np.pi * 20 * t) + 3e-6 * np.cos(2 * np.pi * 55.25 * t) + 1e-3  # offset: removed
    acc = -(2 * np.pi * 20) ** 2 * 1e-4 * np.sin(2 * np.pi * 20 * t) - (2 * np.pi * 55.25) ** 2 * 3e-6 * np.cos(
        2 * np.pi * 55.25 * t)
    got = acceleration_to_displacement(acc, FS_HZ, highpass_hz=2.0)
    np.testing.assert_allclose(got, x - 1e-3, rtol=0, atol=EXACT_RTOL * 1e-4 * 100,
                               err_msg="double integration of periodic components")
