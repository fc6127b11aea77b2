"""'Could the rig see the instability?': amplification through the unstable band along a ramp.

Reference: the exact rotor-frame exponents of the isotropic tube, integrated over the band
in speed (for a linear ramp int Re rho dt = (1 / rate) int Re rho d rpm) with Simpson's rule
on a denser grid, and the band edges from :func:`exact_unstable_bands`.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import simpson

from linear_models.ramp import RampError, band_amplification, linear_ramp
from linear_models.rotating_frame import exact_unstable_bands, rotating_frame_exponents
from physical_description import default_description

# Band edges: both refined by Brent to <= 0.05 rpm (map) / 0.01 rpm (exact).
EDGE_ATOL_RPM = 0.1
# The log-factor: trapezoid over 81 Hill samples vs Simpson over 801 exact samples; the
# exponent rises like sqrt near the edges, where both quadratures lose accuracy: 1 %.
LOG_FACTOR_RTOL = 0.01
# Peak exponent on an 81-point grid over a ~15 rpm band vs a 801-point scan: the peak is
# smooth (quadratic), grid error ~(0.19 rpm)^2 curvature: < 1e-3 relative.
PEAK_RTOL = 1e-3
#: The hold adds T max Re rho; the difference of two band integrals doubles the quadrature
#: error of each and the peak exponent is known to PEAK_RTOL, so ten times that.
HOLD_RTOL = 10 * PEAK_RTOL
METHOD = "hill"  # the isotropic tube: Hill agrees with the exact exponents; 5x faster than Floquet


def _reference():
    d = default_description()
    ((lo, hi),) = exact_unstable_bands(d, 1200.0, 1400.0, 5.0)
    sp = np.linspace(lo, hi, 801)
    re = np.array([rotating_frame_exponents(d, s).max_real_exponent for s in sp])
    return d, (lo, hi), simpson(np.clip(re, 0, None), x=sp), float(re.max())


@pytest.mark.parametrize("from_rpm, to_rpm", [(300.0, 2500.0), (2500.0, 300.0)])
def test_linear_ramp_through_the_band(from_rpm, to_rpm):
    d, (lo, hi), integral, peak = _reference()
    duration = 60.0
    r = band_amplification(d, *linear_ramp(from_rpm, to_rpm, duration), method=METHOD, grid_step_rpm=10.0)
    (b,) = r.bands
    np.testing.assert_allclose(b.band_rpm, (lo, hi), atol=EDGE_ATOL_RPM, rtol=0, err_msg="band edges")
    rate = abs(to_rpm - from_rpm) / duration
    np.testing.assert_allclose(b.log_factor, integral / rate, rtol=LOG_FACTOR_RTOL,
                               err_msg="log amplification = (1/rate) int Re rho d rpm")
    np.testing.assert_allclose(b.dwell_s_for_10x, np.log(10) / peak, rtol=PEAK_RTOL, err_msg="x10 dwell")
    np.testing.assert_allclose(b.time_in_band_s, (hi - lo) / rate, rtol=LOG_FACTOR_RTOL, err_msg="time in band")
    assert r.sweep_rate_rpm_s == pytest.approx((to_rpm - from_rpm) / duration)
    dd = r.to_dict()
    assert dd["band_amplification"][0]["factor"] == pytest.approx(np.exp(integral / rate), rel=LOG_FACTOR_RTOL)


def test_dwell_at_the_peak_grows_as_predicted():
    """Ramp to the band peak, hold there T, ramp on: the log factor gains T * max Re rho."""
    d, (lo, hi), integral, peak = _reference()
    r0 = band_amplification(d, *linear_ramp(1200.0, 1400.0, 20.0), method=METHOD)
    pk = r0.bands[0].peak_speed_rpm
    hold = 5.0
    t = [0.0, (pk - 1200.0) / 10.0, (pk - 1200.0) / 10.0 + hold, 20.0 + hold]
    r1 = band_amplification(d, t, [1200.0, pk, pk, 1400.0], method=METHOD)
    np.testing.assert_allclose(r1.bands[0].log_factor - r0.bands[0].log_factor, hold * peak, rtol=HOLD_RTOL,
                               err_msg="hold at the peak adds T max Re rho")


def test_outside_every_band_nothing_to_report():
    r = band_amplification(default_description(), *linear_ramp(300.0, 1000.0, 10.0), method=METHOD)
    assert r.bands == () and r.to_dict()["band_amplification"] == []


@pytest.mark.parametrize("args, match", [((300.0, 300.0, 60.0), "from_rpm = to_rpm"),
                                         ((300.0, 2500.0, -1.0), "duration_s"),
                                         ((300.0, float("nan"), 60.0), "to_rpm")])
def test_bad_ramp(args, match):
    with pytest.raises(RampError, match=match):
        linear_ramp(*args)
