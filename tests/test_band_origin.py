"""Band origins: each unstable band explained by a resonance condition, checked independently.

References, none produced by :mod:`linear_models.band_origin` itself:
* crossing speeds: :func:`linear_models.campbell.critical_speeds` (Hermitian crossing
  pencil + damped brentq, not the sampled condition search of band_origin);
* combination conditions: :func:`linear_models.campbell.whirl_frequencies_hz` at the
  reported speed;
* the exponent's imaginary part: the exact rotating-frame solution (isotropic tubes) or
  Hill's method (anisotropic tubes, any builder) at the same speed, where band_origin
  uses the Floquet monodromy;
* bands: Hill stability maps on local grids, or the rotating-frame scan.
"""

import json
import warnings

import numpy as np
import pytest
from scipy import optimize

from comparisons.harness.mutations import flipped_gyroscopic
from linear_models.band_origin import (
    BandOriginError,
    band_origin,
    exponent_origin,
    imag_over_half_omega_p,
    map_band_origins,
)
from linear_models.campbell import critical_speeds, whirl_frequencies_hz
from linear_models.hill import hill
from linear_models.rotating_frame import exact_unstable_bands, rotating_frame_exponents
from linear_models.rotor import glider_system, speed_rad_s
from linear_models.stability_map import stability_map
from physical_description import default_description

# Two independent crossing searches, both refined by brentq to <= 1e-5 rpm.
CROSSING_AGREE_RPM = 1e-3
# r = |Im rho| / (Omega_P / 2): Floquet (Magnus, multipliers ~1e-11) against the exact
# rotating-frame eigenvalue or Hill; a real multiplier gives r = 1 to round-off.
IMAG_RATIO_TOL = 1e-6
# Re rho at the peak, Floquet vs the exact rotating-frame eigenvalue (README: 2.9e-11 1/s).
REAL_EXPONENT_TOL_1_S = 1e-8
# f_a + f_b - 2 n / 60 at the reported combination speed, relative to 2 n / 60: the speed
# is refined to 1e-6 rpm (~1e-9 relative) and the frequencies are exact eigenvalues.
CONDITION_RTOL = 1e-7
# Hill truncation for the anisotropic tubes (README: they need L ~ 4-6 by the edge weight).
ANISO_HARMONICS = 4

DEFAULT = default_description()


def _bands(desc, lo, hi, n, harmonics=2, builder=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # Hill edge-weight advice on anisotropic tubes
        m = stability_map(desc, [desc.damping.modal_damping_ratio], [1.0], np.linspace(lo, hi, n),
                          harmonics=harmonics, system_builder=builder)
    return m.unstable_bands_rpm[0][0]


def _hill_ratio(system):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        h = hill(system, harmonics=ANISO_HARMONICS)
    lead = h.exponents[int(np.argmax(h.exponents.real))]
    return imag_over_half_omega_p(lead.imag, system.parameter_frequency)


def _rotating_ratio(desc, speed_rpm):
    r = rotating_frame_exponents(desc, speed_rpm)
    lead = r.exponents[int(np.argmax(r.exponents.real))]
    return imag_over_half_omega_p(lead.imag, 2.0 * speed_rad_s(speed_rpm)), float(lead.real)


def _assert_principal(o, desc, whirl, mode, order):
    assert (o.kind, o.modes, o.whirls, o.order) == (f"{whirl}-critical", (mode,), (whirl,), order), o.to_dict()
    lo, hi = o.band_rpm
    assert lo <= o.crossing_rpm <= hi
    ref = critical_speeds(desc, order).first(whirl, mode - 1)
    np.testing.assert_allclose(o.crossing_rpm, ref, atol=CROSSING_AGREE_RPM,
                               err_msg="crossing of the explaining condition vs the Hermitian crossing pencil")
    assert any(c.whirl == whirl and c.mode == mode and c.order == order for c in o.campbell_crossings)


def test_default_band_is_the_forward_1x_critical_speed_of_mode_1():
    (band,) = _bands(DEFAULT, 1250.0, 1350.0, 21)
    o = band_origin(DEFAULT, band)
    _assert_principal(o, DEFAULT, "forward", 1, 1)
    r_exact, re_exact = _rotating_ratio(DEFAULT, o.speed_rpm)
    np.testing.assert_allclose(o.exponent_imag_over_half_omega_p, r_exact, atol=IMAG_RATIO_TOL,
                               err_msg="Im rho / (Omega_P/2): Floquet vs the exact rotating-frame solution")
    np.testing.assert_allclose(r_exact, 1.0, atol=IMAG_RATIO_TOL,
                               err_msg="a principal resonance of order 1 has a negative real multiplier")
    np.testing.assert_allclose(o.real_exponent_1_s, re_exact, atol=REAL_EXPONENT_TOL_1_S,
                               err_msg="Re rho at the peak: Floquet vs the exact rotating-frame solution")
    json.dumps(o.to_dict())


def test_isotropic_sum_condition_is_not_a_resonance():
    """omega_F + omega_B = Omega_P (the old hand-written finding) is stable on the isotropic glider."""
    def g(s):
        w = whirl_frequencies_hz(DEFAULT, s)
        return w.forward_hz[0] + w.backward_hz[0] - s / 30.0

    s_sum = optimize.brentq(g, 1100.0, 1250.0)
    assert 1150.0 < s_sum < 1220.0  # the hand-written sum-condition speed, 1185.4 rpm
    for z, f in ((0.02, 1.0), (0.005, 2.0)):
        d = DEFAULT.with_damping_ratio(z).with_asymmetry_factor(f)
        assert rotating_frame_exponents(d, s_sum).max_real_exponent < 0.0


def test_flipped_gyroscope_band_is_its_own_forward_critical_at_the_true_backward_speed():
    (band,) = _bands(DEFAULT, 1050.0, 1130.0, 17, builder=flipped_gyroscopic)
    o = band_origin(DEFAULT, band, system_builder=flipped_gyroscopic)
    # G -> -G swaps the whirl senses: the mutated model's forward branch is the correct
    # model's backward branch, so its forward 1x crossing is the true backward 1x speed
    assert (o.kind, o.modes, o.order) == ("forward-critical", (1,), 1), o.to_dict()
    true_backward = critical_speeds(DEFAULT, 1).first("backward", 0)
    np.testing.assert_allclose(o.crossing_rpm, true_backward, atol=CROSSING_AGREE_RPM,
                               err_msg="flipped model's forward 1x crossing vs the true backward 1x speed")
    assert [(c.whirl, c.mode, c.order) for c in o.campbell_crossings] == [("backward", 1, 1)]
    r_hill = _hill_ratio(flipped_gyroscopic(DEFAULT, o.speed_rpm))
    np.testing.assert_allclose(o.exponent_imag_over_half_omega_p, r_hill, atol=IMAG_RATIO_TOL,
                               err_msg="Im rho / (Omega_P/2): Floquet vs Hill on the mutated model")


def test_anisotropic_tube_band():
    d = DEFAULT.with_tube(stiffness_factor_z=0.95)
    (band,) = _bands(d, 1250.0, 1330.0, 17, harmonics=ANISO_HARMONICS)
    o = band_origin(d, band, harmonics=ANISO_HARMONICS)
    _assert_principal(o, d, "forward", 1, 1)
    np.testing.assert_allclose(o.exponent_imag_over_half_omega_p, _hill_ratio(glider_system(d, o.speed_rpm)),
                               atol=IMAG_RATIO_TOL, err_msg="Im rho / (Omega_P/2): Floquet vs Hill, anisotropic")


def test_low_damping_double_asymmetry_cell_through_the_map():
    m = stability_map(DEFAULT, [0.005], [2.0], np.linspace(1200.0, 1400.0, 21))
    origins = map_band_origins(DEFAULT, m)
    (o,) = origins.origins[0][0]
    d = DEFAULT.with_damping_ratio(0.005).with_asymmetry_factor(2.0)
    _assert_principal(o, d, "forward", 1, 1)
    r_exact, _ = _rotating_ratio(d, o.speed_rpm)
    np.testing.assert_allclose(o.exponent_imag_over_half_omega_p, r_exact, atol=IMAG_RATIO_TOL,
                               err_msg="Im rho / (Omega_P/2): Floquet vs rotating frame, zeta 0.5 %, f_dJ 2")
    assert origins.to_dict()["band_origins"][0][0][0]["band_rpm"] == list(m.unstable_bands_rpm[0][0][0])


def test_sum_combination_of_forward_and_backward_whirl_on_an_anisotropic_tube():
    d = DEFAULT.with_tube(stiffness_factor_z=0.8).with_damping_ratio(0.005)
    (band,) = _bands(d, 1100.0, 1140.0, 17, harmonics=ANISO_HARMONICS)
    o = band_origin(d, band, harmonics=ANISO_HARMONICS)
    assert (o.kind, sorted(zip(o.whirls, o.modes)), o.order) == (
        "sum-combination", [("backward", 1), ("forward", 1)], 1), o.to_dict()
    assert o.campbell_crossings == ()  # no critical speed in this band: the Campbell diagram cannot explain it
    w = whirl_frequencies_hz(d, o.crossing_rpm)
    np.testing.assert_allclose(w.forward_hz[0] + w.backward_hz[0], o.crossing_rpm / 30.0, rtol=CONDITION_RTOL,
                               err_msg="omega_F1 + omega_B1 = Omega_P at the reported speed")
    r = o.exponent_imag_over_half_omega_p
    np.testing.assert_allclose(r, _hill_ratio(glider_system(d, o.speed_rpm)), atol=IMAG_RATIO_TOL,
                               err_msg="Im rho / (Omega_P/2): Floquet vs Hill at a combination resonance")
    assert 0.05 < r < 0.95  # a complex multiplier pair, not a principal resonance


def test_tube_whose_second_mode_crosses_2x_in_range():
    """Middle sleeve moved to 2.0 m: mode 2 crosses the 2x line near 2200 rpm (forward and backward)."""
    d = DEFAULT.with_tube(sleeve_positions_m=(0.0, 2.0, 3.0))
    c2 = critical_speeds(d, 2, max_speed_rpm=2500.0)
    crossings_2x = [c2.first("forward", 1), c2.first("backward", 1)]
    assert all(300.0 < x < 2500.0 for x in crossings_2x), crossings_2x
    bands = exact_unstable_bands(d, 300.0, 2500.0, step_rpm=5.0)
    assert bands
    for band in bands:
        o = band_origin(d, band)
        _assert_principal(o, d, "forward", 1, 1)
        r_exact, _ = _rotating_ratio(d, o.speed_rpm)
        np.testing.assert_allclose(o.exponent_imag_over_half_omega_p, r_exact, atol=IMAG_RATIO_TOL,
                                   err_msg="Im rho / (Omega_P/2): Floquet vs rotating frame, 2x tube")
    # isotropic tube: a 2x crossing is no resonance (module docstring), so no band holds one
    assert not any(lo <= x <= hi for lo, hi in bands for x in crossings_2x)


def test_unexplained_band_says_so_and_names_what_the_exponent_is_made_of():
    """Strong asymmetry on an anisotropic tube: a narrow band whose averaged condition lies outside it."""
    d = (DEFAULT.with_tube(sleeve_positions_m=(0.0, 2.0, 3.0), stiffness_factor_z=0.9)
         .with_damping_ratio(0.005).with_asymmetry_factor(2.0))
    (band,) = _bands(d, 1255.0, 1295.0, 17, harmonics=ANISO_HARMONICS)
    o = band_origin(d, band, harmonics=ANISO_HARMONICS)
    assert (o.kind, o.modes, o.order, o.crossing_rpm) == ("unexplained", (), None, None), o.to_dict()
    assert not any(c.consistent for c in o.conditions)
    assert {(w, m) for w, m, _ in o.dominant_whirls} == {("forward", 1), ("backward", 1)}

    def g(s):
        w = whirl_frequencies_hz(d, s)
        return w.forward_hz[0] + w.backward_hz[0] - s / 30.0

    s_sum = optimize.brentq(g, 1200.0, 1400.0)
    assert not band[0] <= s_sum <= band[1]  # the averaged sum condition is outside: nothing to claim


def test_exponent_origin_at_one_speed():
    o = exponent_origin(DEFAULT, 1300.0)
    assert o is not None and o.kind == "forward-critical" and o.speed_rpm == 1300.0
    assert o.band_rpm[0] < 1298.77 < o.band_rpm[1]
    assert exponent_origin(DEFAULT, 1125.0) is None


def test_bad_bands_are_typed_errors():
    with pytest.raises(BandOriginError, match="band_rpm"):
        band_origin(DEFAULT, (1300.0, 1290.0))
    with pytest.raises(BandOriginError, match="no unstable speed"):
        band_origin(DEFAULT, (1400.0, 1450.0))
    with pytest.raises(BandOriginError, match="speed_rpm"):
        exponent_origin(DEFAULT, 0.0)
