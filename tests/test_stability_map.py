"""Stability map: band edges by two methods, anisotropic tube, failing points recorded."""

import numpy as np
import pytest

from linear_models.rotor import glider_system
from linear_models.stability_map import MapError, stability_map
from physical_description import default_description

# Edges are refined to 0.05 rpm by Brent's method on each method's own max Re rho; two
# methods agreeing to ~1e-10 1/s in Re rho put them within the refinement tolerance.
EDGE_AGREEMENT_RPM = 0.1


def test_anisotropic_tube_band_hill_equals_floquet():
    d = default_description().with_tube(stiffness_factor_z=1.15)
    sp = np.linspace(1330.0, 1380.0, 26)
    h = stability_map(d, [0.02], [1.0], sp, method="hill")
    f = stability_map(d, [0.02], [1.0], sp, method="floquet")
    (bh,), (bf,) = h.unstable_bands_rpm[0][0], f.unstable_bands_rpm[0][0]
    np.testing.assert_allclose(bh, bf, atol=EDGE_AGREEMENT_RPM, err_msg="band edges Hill vs Floquet")
    assert bh[1] - bh[0] > 1.0


def _flaky(desc, speed_rpm, *, structure=None):
    if 1295.0 < speed_rpm < 1300.0:
        raise ValueError(f"speed_rpm = {speed_rpm}: injected failure")
    return glider_system(desc, speed_rpm, structure=structure)


def test_failing_point_is_recorded_and_map_goes_on():
    sp = np.linspace(1280.0, 1320.0, 41)
    m = stability_map(default_description(), [0.02], [1.0], sp, system_builder=_flaky, refine_edges=False)
    bad = np.isnan(m.max_real_exponent[0, 0])
    assert bad.sum() == 4 and len(m.failures) == 4
    assert all("injected failure" in f.message for f in m.failures)
    assert np.isfinite(m.max_real_exponent[0, 0][~bad]).all()
    d = m.to_dict()
    assert d["failures"][0]["speed_rpm"] == pytest.approx(1296.0)


@pytest.mark.parametrize("kw", [dict(speeds_rpm=[0.0, 100.0]), dict(speeds_rpm=[200.0, 100.0]),
                                dict(method="euler"), dict(damping_ratios=[])])
def test_bad_map_arguments(kw):
    args = dict(damping_ratios=[0.02], asymmetry_factors=[1.0], speeds_rpm=[500.0, 600.0])
    args.update(kw)
    method = args.pop("method", "hill")
    with pytest.raises(MapError):
        stability_map(default_description(), method=method, **args)
