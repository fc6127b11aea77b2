"""The cheap parts of map_band_origins against independent references.

* The Newton peak search of a map (``_map_peaks``) on synthetic humps with closed-form
  maximisers: a tongue-shaped hump, one whose peak is off-centre, two humps of which the
  higher is off-centre, and a band whose maximum is at its edge (the last three need the
  zoom fallback or its guard).
* Condition roots from the interpolated whirl frequencies (``_condition_roots``) on a
  synthetic spectrum whose condition speeds solve a quadratic in closed form, and on the
  glider's anisotropic tube against brentq on the eigen-solve itself (cross-method).
* The Campbell crossings shared by the bands of one damping ratio against the uncached
  ones of each band (``critical_speeds`` per band).
"""

from types import SimpleNamespace

import numpy as np
import pytest

from linear_models import band_origin as bo
from linear_models.stability_map import stability_map
from physical_description import default_description

# The Newton search reports the stencil centre once its step is <= PEAK_XTOL_RPM / 2; the
# step is the remaining distance to the maximiser to first order, so PEAK_XTOL_RPM leaves a
# factor 2 for the second-order rest (the synthetic humps are resolved far better).
PEAK_RPM_TOL = bo.PEAK_XTOL_RPM
# The hump is flat at its peak: value error <= curvature x (PEAK_XTOL_RPM)^2 / 2; the
# synthetic humps have curvature <= 0.1 1/s/rpm^2 -> 5e-6 1/s.
PEAK_VALUE_TOL_1_S = 5e-6
# Condition speeds: brentq's tolerance, CONDITION_XTOL_RPM, is what either path promises.
ROOT_RPM_TOL = bo.CONDITION_XTOL_RPM
# Both paths (interpolated and brentq on the eigen-solve) are within CONDITION_XTOL_RPM of
# the root, so they agree within twice that.
CROSS_METHOD_RPM_TOL = 2 * bo.CONDITION_XTOL_RPM
# np.roots of the closed-form quadratics: a real root comes back with |Im| at round-off of
# the coefficients (~1e-13 of ~1e3 rpm); complex pairs here are ~1e1 rpm off the axis.
REAL_ROOT_IMAG_RPM = 1e-9
# The veering-like branch bends within ~d_rpm of s_v: the test needs a condition root there.
NEAR_BEND_RPM = 5.0

ANISO = 0.95


def _fake_map(fn, lo, hi, grid_step_rpm=5.0):
    """A one-cell map whose max Re rho is ``fn`` (grid values too), and a counter of batches."""
    sp = np.arange(lo - 20.0, hi + 20.0, grid_step_rpm)
    smap = SimpleNamespace(speeds_rpm=sp, max_real_exponent=fn(sp)[None, None, :])
    calls = []

    def near(desc, m, points, system_builder=None):
        calls.append(len(points))
        return fn(np.array([p[2] for p in points], dtype=float))

    return smap, calls, near


def _tongue(s0, half_width, height):
    """(Re rho + c)^2 + kappa^2 (s - s0)^2 = eps^2: the principal-resonance tongue, max at s0."""
    c = 0.5

    def fn(s):
        s = np.asarray(s, dtype=float)
        return np.sqrt(np.clip((height + c) ** 2 * (1 - ((s - s0) / half_width) ** 2), 0.0, None)) - c

    # band edges where fn = 0, closed form
    w = half_width * np.sqrt(1 - (c / (height + c)) ** 2)
    return fn, (s0 - w, s0 + w)


def _peaks(monkeypatch, fn, band):
    smap, calls, near = _fake_map(fn, *band)
    monkeypatch.setattr(bo, "max_real_exponents_near", near)
    (pk,) = bo._map_peaks(None, smap, [(0, 0, band)], None)
    return pk, calls


def test_newton_peak_of_a_tongue_off_the_band_middle(monkeypatch):
    fn, band = _tongue(1284.0, 30.0, 2.0)
    band = (band[0] + 0.8, band[1])  # the middle 0.4 rpm off the maximiser
    (rpm, val), calls = _peaks(monkeypatch, fn, band)
    assert abs(rpm - 1284.0) <= PEAK_RPM_TOL, rpm
    np.testing.assert_allclose(val, 2.0, rtol=0, atol=PEAK_VALUE_TOL_1_S, err_msg="tongue peak value")
    # the Newton search, not the zoom: a few batches of 3 points
    assert len(calls) <= 3 and set(calls) == {3}, calls


def test_skewed_hump_falls_back_and_finds_the_closed_form_peak(monkeypatch):
    lo, hi = 1200.0, 1300.0

    def fn(s):  # (s - lo) (hi - s)^2, max at lo + (hi - lo) / 3
        x = (np.asarray(s, dtype=float) - lo) / (hi - lo)
        return 10.0 * x * (1 - x) ** 2

    (rpm, val), calls = _peaks(monkeypatch, fn, (lo, hi))
    assert abs(rpm - (lo + (hi - lo) / 3)) <= PEAK_RPM_TOL, rpm
    np.testing.assert_allclose(val, 10.0 * 4 / 27, rtol=0, atol=PEAK_VALUE_TOL_1_S, err_msg="skewed peak value")


def test_higher_second_hump_is_not_missed(monkeypatch):
    lo, hi = 1200.0, 1300.0
    f1, _ = _tongue(1250.0, 10.0, 1.0)  # centred, lower
    f2, _ = _tongue(1280.0, 12.0, 3.0)  # off-centre, higher

    def fn(s):
        return np.maximum(np.maximum(f1(s), f2(s)), 1e-3)

    (rpm, val), _ = _peaks(monkeypatch, fn, (lo, hi))
    assert abs(rpm - 1280.0) <= PEAK_RPM_TOL, rpm
    np.testing.assert_allclose(val, 3.0, rtol=0, atol=PEAK_VALUE_TOL_1_S, err_msg="higher hump's peak value")


def test_peak_at_the_band_edge(monkeypatch):
    lo, hi = 2400.0, 2500.0  # e.g. the map ends inside a band

    def fn(s):
        return 0.01 * (np.asarray(s, dtype=float) - lo)

    (rpm, val), _ = _peaks(monkeypatch, fn, (lo, hi))
    assert abs(rpm - hi) <= PEAK_RPM_TOL, rpm
    np.testing.assert_allclose(val, fn(hi), rtol=0, atol=PEAK_VALUE_TOL_1_S, err_msg="edge peak value")


def _quadratic_spectrum(coefs):
    """_labelled replacement: whirl (label) -> f(s) = c0 + c1 s + c2 s^2 Hz."""

    def labelled(sys, s):
        return {lab: c0 + c1 * s + c2 * s * s for lab, (c0, c1, c2) in coefs.items()}

    return labelled


def test_interpolated_roots_match_the_closed_form(monkeypatch):
    coefs = {("forward", 1): (16.0, 2.0e-3, 1.0e-6), ("backward", 1): (20.0, -1.5e-3, -2.0e-6),
             ("forward", 2): (45.0, 4.0e-3, 3.0e-6)}
    monkeypatch.setattr(bo, "_labelled", _quadratic_spectrum(coefs))
    brentq_calls = []
    real_brentq = bo.optimize.brentq
    monkeypatch.setattr(bo.optimize, "brentq", lambda *a, **k: brentq_calls.append(1) or real_brentq(*a, **k))
    lo, hi = 1000.0, 1300.0
    roots = bo._condition_roots(None, np.linspace(lo, hi, bo.N_SAMPLES), 1150.0)
    assert roots and not brentq_calls, (len(roots), len(brentq_calls))

    def poly(a, b, op):  # value(s) as (c0, c1, c2)
        ca, cb = np.array(coefs[a]), np.array(coefs[b])
        return {"principal": 2 * ca, "sum": ca + cb}.get(op, ca - cb)

    expected = []
    for a, b, op in {(r[0], r[1], r[2]) for r in roots}:
        c0, c1, c2 = poly(a, b, op)
        for k in range(1, 20):
            for sign in (1.0, -1.0):  # |value| = k s / 30 with value of either sign
                for x in np.roots([sign * c2, sign * c1 - k / 30.0, sign * c0]):
                    if abs(x.imag) < REAL_ROOT_IMAG_RPM and lo <= x.real <= hi and sign * (c0 + c1 * x.real + c2 * x.real ** 2) > 0:
                        expected.append((a, b, op, k, float(x.real)))
    assert len(roots) == len(expected), (sorted(roots), sorted(expected))
    assert {"principal", "sum", "difference"} <= {r[2] for r in roots}, roots
    for r in roots:
        best = min((e for e in expected if e[:4] == r[:4]), key=lambda e: abs(e[4] - r[4]))
        assert abs(best[4] - r[4]) <= ROOT_RPM_TOL, (r, best)


def test_strongly_curved_branch_is_solved_on_the_spectrum_itself(monkeypatch):
    """A veering-like branch f = A + B s + C sqrt((s - s_v)^2 + D^2): the interpolant is poor near s_v."""
    a_hz, b_hz, c_hz, s_v, d_rpm = 16.86, 2.0e-3, 1.0e-2, 1150.0, 1.0

    def labelled(sys, s):
        return {("forward", 1): a_hz + b_hz * s + c_hz * np.sqrt((s - s_v) ** 2 + d_rpm ** 2)}

    monkeypatch.setattr(bo, "_labelled", labelled)
    lo, hi = 1000.0, 1300.0
    roots = bo._condition_roots(None, np.linspace(lo, hi, bo.N_SAMPLES), 1150.0)
    # 2 f = k s / 30  <=>  2 C sqrt(...) = (k / 30 - 2 B) s - 2 A =: R(s) >= 0, squared: a quadratic
    expected = []
    for k in range(1, 4):
        r1, r0 = k / 30.0 - 2 * b_hz, -2 * a_hz
        quad = [r1 ** 2 - 4 * c_hz ** 2, 2 * r1 * r0 + 8 * c_hz ** 2 * s_v,
                r0 ** 2 - 4 * c_hz ** 2 * (s_v ** 2 + d_rpm ** 2)]
        expected += [(k, float(x.real)) for x in np.roots(quad)
                     if abs(x.imag) < REAL_ROOT_IMAG_RPM and lo <= x.real <= hi and r1 * x.real + r0 >= 0]
    assert expected and any(abs(x - s_v) < NEAR_BEND_RPM for _, x in expected), expected  # a root where f bends
    assert sorted(r[3] for r in roots) == sorted(k for k, _ in expected), (roots, expected)
    for r in roots:
        best = min((x for k, x in expected if k == r[3]), key=lambda x: abs(x - r[4]))
        assert abs(best - r[4]) <= ROOT_RPM_TOL, (r, best)


@pytest.fixture(scope="module")
def aniso_map():
    d = default_description().with_tube(stiffness_factor_z=ANISO)
    return d, stability_map(d, [0.02], [1.0, 2.0], np.linspace(1220.0, 1350.0, 27))


def test_interpolated_roots_agree_with_brentq_on_the_eigen_solve(aniso_map, monkeypatch):
    from linear_models.campbell import gyroscopic_system

    d, m = aniso_map
    (band,) = m.unstable_bands_rpm[0][1]
    sys = gyroscopic_system(d.with_damping_ratio(0.02))
    samples = np.linspace(*band, bo.N_SAMPLES)
    fast = bo._condition_roots(sys, samples, 0.5 * sum(band))
    monkeypatch.setattr(bo, "_interpolated_roots", lambda *a: [None] * len(a[-1]))
    slow = bo._condition_roots(sys, samples, 0.5 * sum(band))
    assert len(fast) == len(slow) > 10, (len(fast), len(slow))
    assert [r[:4] for r in fast] == [r[:4] for r in slow]
    np.testing.assert_allclose([r[4] for r in fast], [r[4] for r in slow], rtol=0, atol=CROSS_METHOD_RPM_TOL,
                               err_msg="interpolated condition speeds vs brentq on the eigen-solve")


def test_shared_campbell_crossings_equal_each_bands_own(aniso_map):
    d, m = aniso_map
    o = bo.map_band_origins(d, m)
    bands = [(ia, b) for ia in range(2) for b in o.origins[0][ia]]
    assert len(bands) == 2, bands
    for ia, b in bands:
        dd = d.with_damping_ratio(0.02).with_asymmetry_factor(float(m.asymmetry_factors[ia]))
        own = bo._campbell_crossings(dd, *b.band_rpm)
        assert own, b.band_rpm  # the 1x forward critical speed of mode 1 is inside
        assert b.campbell_crossings == own, (b.campbell_crossings, own)
