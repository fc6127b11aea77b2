"""Campbell diagram: whirl directions, closed-form gyroscopic disc, critical speeds on the order lines."""

import warnings

import numpy as np
import pytest

from physical_description import default_description
from linear_models.campbell import (
    NotConvergedWarning,
    campbell,
    critical_speeds,
    whirl_frequencies_hz,
)

# At speed 0 the isotropic pairs are exactly degenerate; forward/backward come from one
# eigen-solve of a 20x20 matrix, so they agree to round-off of the eigenvalues.
DEGENERATE_RTOL = 1e-9
# Disc on a (nearly) massless tube: the tube's residual mass (wall 1 um, 10 kg/m^3,
# ~2.5e-6 kg/m) perturbs the tilt frequency by ~1e-6 relative; the FE is exact for the
# static tilt stiffness (Hermite cubics represent end-moment deflection exactly).
DISC_RTOL = 1e-5
# Critical speeds are refined with brentq to 1e-5 rpm; two independent crossing searches
# (tracked grid branch vs Hermitian pencil + damped brentq) must agree to this.
CRITICAL_AGREE_RPM = 1e-3
# ... relative part of that comparison (numpy's default rtol, formerly implicit: ~1e-4 rpm).
CRITICAL_AGREE_RTOL = 1e-7
# On the order line the branch frequency equals r n / 60 up to the brentq speed tolerance
# (1e-5 rpm, i.e. ~1e-8 relative) and eigen-solver round-off.
ON_LINE_RTOL = 1e-7
# Mass-weighted whirl ratio is +1 for pure forward, -1 for pure backward whirl: beyond
# +-0.5 a branch is mainly of its kind.
WHIRL_RATIO_MIN = 0.5

SPEEDS = np.linspace(0.0, 3000.0, 31)


def _disc_description():
    """Rigid disc (J_d = 0.16, J_e = 0.28 kg m^2, no mass) on the default sleeves, tube ~massless, undamped."""
    d = default_description()
    d = d.with_tube(density_kg_m3=10.0, added_mass_kg_per_m=0.0, wall_thickness_m=1e-6)
    d = d.with_rotor(mass_kg=0.0, inertia_asymmetry_kg_m2=0.0)
    return d.with_damping_ratio(0.0)


def _disc_tilt_stiffness(d):
    """Tip moment / tip slope of the tube on pinned sleeves at 0, l, 2l with overhang c.

    Three-moment equation: M_B = -M_C / 4 at the middle sleeve; slope at C from span BC
    is M_C l (1/3 - 1/24) / EI = 7 M_C l / (24 EI); the overhang adds M_C c / EI.
    """
    l, c = 1.5, 0.8
    return d.tube.bending_stiffness_y_n_m2 / (7.0 * l / 24.0 + c)


def test_degenerate_at_rest():
    w = whirl_frequencies_hz(default_description(), 0.0)
    np.testing.assert_allclose(w.forward_hz, w.backward_hz, rtol=DEGENERATE_RTOL,
                               err_msg="forward and backward whirl must coincide at rest (isotropic tube)")
    assert w.forward_hz.size == w.backward_hz.size == 5


def test_forward_stiffens_backward_softens():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NotConvergedWarning)
        r = campbell(default_description(), SPEEDS, n_modes=2)
    for i in range(2):
        assert np.all(np.diff(r.forward_hz[i]) > 0), f"mode {i}: forward whirl must rise with speed"
        assert np.all(np.diff(r.backward_hz[i]) < 0), f"mode {i}: backward whirl must fall with speed"
        assert np.all(r.forward_whirl_ratio[i, 1:] > WHIRL_RATIO_MIN)
        assert np.all(r.backward_whirl_ratio[i, 1:] < -WHIRL_RATIO_MIN)


def test_disc_closed_form():
    d = _disc_description()
    jd, je = d.rotor.mean_tilt_inertia_kg_m2, d.rotor.polar_inertia_kg_m2
    k = _disc_tilt_stiffness(d)
    r = campbell(d, SPEEDS, n_modes=1, warn_unconverged=False)
    w = SPEEDS * np.pi / 30.0
    root = np.sqrt(je**2 * w**2 + 4 * jd * k)
    nu_f = (je * w + root) / (2 * jd) / (2 * np.pi)
    nu_b = (-je * w + root) / (2 * jd) / (2 * np.pi)
    np.testing.assert_allclose(r.forward_hz[0], nu_f, rtol=DISC_RTOL, err_msg="disc forward whirl vs closed form")
    np.testing.assert_allclose(r.backward_hz[0], nu_b, rtol=DISC_RTOL, err_msg="disc backward whirl vs closed form")
    # crossings: nu = r omega in J_d nu^2 -+ J_e omega nu - k = 0
    crit = r.critical_speeds_rpm[0]
    rpm = 30.0 / np.pi
    assert crit["forward_1x"] == [], "J_e > J_d: the forward tilt whirl never meets the 1x line"
    np.testing.assert_allclose(crit["backward_1x"], [np.sqrt(k / (jd + je)) * rpm], rtol=DISC_RTOL,
                               err_msg="disc backward 1x critical speed")
    np.testing.assert_allclose(crit["forward_2x"], [np.sqrt(k / (4 * jd - 2 * je)) * rpm], rtol=DISC_RTOL,
                               err_msg="disc forward 2x critical speed")
    np.testing.assert_allclose(crit["backward_2x"], [np.sqrt(k / (4 * jd + 2 * je)) * rpm], rtol=DISC_RTOL,
                               err_msg="disc backward 2x critical speed")


def test_critical_speeds_on_lines_and_cross_method():
    d = default_description()
    r = campbell(d, np.linspace(0.0, 7000.0, 71), n_modes=1)
    c = r.critical_speeds_rpm[0]
    for key in ("forward_1x", "backward_1x", "forward_2x", "backward_2x"):
        assert len(c[key]) == 1, f"mode 0 must cross {key} once below 7000 rpm"
        order = int(key[-2])
        s = c[key][0]
        w = whirl_frequencies_hz(d, s)
        fam = w.forward_hz if key.startswith("forward") else w.backward_hz
        np.testing.assert_allclose(np.min(np.abs(fam - order * s / 60.0)) / (order * s / 60.0), 0.0,
                                   atol=ON_LINE_RTOL, err_msg=f"{key} at {s} rpm is not on the {order}x line")
    for order in (1, 2):
        cs = critical_speeds(d, order, n_modes=2)
        for fam in ("forward", "backward"):
            np.testing.assert_allclose(cs.first(fam, 0), c[f"{fam}_{order}x"][0],
                                       rtol=CRITICAL_AGREE_RTOL, atol=CRITICAL_AGREE_RPM,
                                       err_msg=f"{fam} {order}x: tracked-branch vs Hermitian-pencil search")
    # mode 1 from the full Campbell grid as well
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NotConvergedWarning)
        r2 = campbell(d, np.linspace(0.0, 7000.0, 71), n_modes=2)
    cs1 = critical_speeds(d, 1, n_modes=2)
    np.testing.assert_allclose(r2.critical_speeds_rpm[1]["backward_1x"], cs1.backward_rpm[1],
                               rtol=CRITICAL_AGREE_RTOL, atol=CRITICAL_AGREE_RPM, err_msg="mode 1 backward 1x: two methods")


def test_unconverged_mode_warns():
    d = default_description()
    with pytest.warns(NotConvergedWarning, match="not converged"):
        campbell(d, SPEEDS[:3], n_modes=2)
    with warnings.catch_warnings():
        warnings.simplefilter("error", NotConvergedWarning)
        campbell(d, SPEEDS[:3], n_modes=1)
        campbell(d.with_tube(elements_per_span=8), SPEEDS[:3], n_modes=3)


def test_to_dict_holds_the_closed_form_values():
    """Through JSON, the dict carries the disc's whirl frequencies and critical speeds (closed
    forms of ``test_disc_closed_form``) and the speed grid, not only the right keys."""
    import json

    d = _disc_description()
    jd, je = d.rotor.mean_tilt_inertia_kg_m2, d.rotor.polar_inertia_kg_m2
    k = _disc_tilt_stiffness(d)
    dd = json.loads(json.dumps(campbell(d, SPEEDS, n_modes=1, warn_unconverged=False).to_dict()))
    assert set(dd) == {"speeds_rpm", "forward_hz", "backward_hz", "critical_speeds_rpm"}
    np.testing.assert_array_equal(dd["speeds_rpm"], SPEEDS, err_msg="speed grid through JSON")
    w = SPEEDS * np.pi / 30.0
    root = np.sqrt(je**2 * w**2 + 4 * jd * k)
    np.testing.assert_allclose(dd["forward_hz"], [(je * w + root) / (2 * jd) / (2 * np.pi)], rtol=DISC_RTOL,
                               err_msg="forward_hz in the dict vs the disc's closed form")
    np.testing.assert_allclose(dd["backward_hz"], [(-je * w + root) / (2 * jd) / (2 * np.pi)], rtol=DISC_RTOL,
                               err_msg="backward_hz in the dict vs the disc's closed form")
    (crit,) = dd["critical_speeds_rpm"]
    assert set(crit) == {"forward_1x", "backward_1x", "forward_2x", "backward_2x"}
    assert crit["forward_1x"] == [], "J_e > J_d: the forward tilt whirl never meets the 1x line"
    rpm = 30.0 / np.pi
    for key, inertia in (("backward_1x", jd + je), ("forward_2x", 4 * jd - 2 * je), ("backward_2x", 4 * jd + 2 * je)):
        np.testing.assert_allclose(crit[key], [np.sqrt(k / inertia) * rpm], rtol=DISC_RTOL,
                                   err_msg=f"{key} in the dict vs the disc's closed form")
