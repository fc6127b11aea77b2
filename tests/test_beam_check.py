"""Beam-element tube (Exudyn ObjectBeamGeometricallyExact) vs its same-mesh linear periodic model.

References are independent of the code under test: symmetry / definiteness (mechanics),
the rotor terms' closed form (J_e omega, dJ / 2), the h^2 convergence of a linear-interpolation
beam element from above, the Timoshenko shear deficit estimate against the converged
Euler-Bernoulli model, and cross-method agreement of Exudyn's time integration with the
same-mesh Floquet exponents.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import linalg

from comparisons.harness.beam_check import (
    DEFAULT_DASHPOT_N_S_M,
    BeamCheckError,
    beam_convergence,
    beam_element_check,
    beam_linear_system,
    first_mode_damping_ratio,
)
from mbs_models.exudyn_model import beam_tube_linearization
from physical_description import default_description

# Symmetry of Exudyn's projected M, K: they are symmetrised in the projection; anything
# beyond round-off of the 94 x 94 null-space product would be a wrong projection.
SYMMETRY_RTOL = 1e-12
# Rotor terms are inserted exactly (closed form J_e omega and dJ / 2): round-off only.
ROTOR_TERM_RTOL = 1e-12
# The symmetric part of the periodic model's damping is the dashpot matrix copied in:
# round-off only (absolute, N s/m, against the 6 N s/m default dashpot).
DAMPING_COPY_ATOL = 1e-12
# f1 of the same mesh by two eigensolves of the same (K, M): round-off of eigh.
SAME_MESH_F1_RTOL = 1e-9
# Linear-interpolation (SE(3)) beam elements converge as h^2: successive differences on meshes
# 12, 24, 48 shrink by ~4 (measured f1: 4.6, f2: 3.8); accept 3 .. 6. The 6-element mesh is
# pre-asymptotic for mode 2 (ratio 6.8), so only the finest ratio is judged.
CONVERGENCE_RATIO_RANGE = (3.0, 6.0)
# Shear-flexible tube converges below Euler-Bernoulli. Timoshenko estimate of the first-mode
# deficit: Delta f / f ~ (1/2) (pi / L_w)^2 EI / (k G A) with EI / (k G A) = 2 (1 + nu) r^2 / k
# ~ 4e-3 m^2 (k = 1/2, r = 39 mm) and a half-wave L_w ~ 1.5 .. 2 m: 0.5 .. 0.9 %; measured
# 0.61 %. Accept 0.1 .. 1.5 % (a deficit <= 0 or well above the estimate is a wrong section).
SHEAR_DEFICIT_RANGE = (1e-3, 1.5e-2)
# Dashpot design target: first mode 1 .. 2 % damped, around the glider's modal 2 %.
DAMPING_RATIO_RANGE = (0.01, 0.02)
# The harness's limit for the leading exponent (1/s); measured 2e-5 (6 elements) and
# <= 1e-4 (24 elements), so the test has a factor >= 10 margin.
LEADING_EXPONENT_TOL_1_S = 1e-3

DESC = default_description()


def test_same_mesh_system_structure():
    n_el, rpm = 24, 1125.0
    lin = beam_tube_linearization(DESC, n_el, lateral_dashpot_n_s_m=DEFAULT_DASHPOT_N_S_M)
    s = beam_linear_system(DESC, rpm, n_el, DEFAULT_DASHPOT_N_S_M)
    m0 = s.coefficient("mass", 0).real
    k0 = s.coefficient("stiffness", 0).real
    c0 = s.coefficient("damping", 0).real
    assert s.n_dof == lin.n_dof == 94
    for name, a in (("M", m0), ("K", k0)):
        np.testing.assert_allclose(a, a.T, rtol=0, atol=SYMMETRY_RTOL * np.max(np.abs(a)),
                                   err_msg=f"{name} of the same-mesh model is not symmetric")
        assert np.min(np.linalg.eigvalsh(a)) > 0.0, f"{name} is not positive definite"
    # rotor: mass and J_m on the tip (locked-rotor linearisation), G and dM_1 closed form
    i, j = lin.tip_slopes
    om = rpm * math.pi / 30.0
    r = DESC.rotor
    a = lin.tip_displacements[0]
    np.testing.assert_allclose([m0[i, i] - lin.mass_tube[i, i], m0[a, a] - lin.mass_tube[a, a]],
                               [r.mean_tilt_inertia_kg_m2, r.mass_kg], rtol=ROTOR_TERM_RTOL,
                               err_msg="rotor J_m / mass missing or doubled on the tip")
    skew = 0.5 * (c0 - c0.T)
    g = np.zeros_like(skew)
    g[i, j], g[j, i] = r.polar_inertia_kg_m2 * om, -r.polar_inertia_kg_m2 * om
    np.testing.assert_allclose(skew, g, rtol=0, atol=ROTOR_TERM_RTOL * abs(g[i, j]),
                               err_msg="gyroscopic term is not J_e omega [[0, 1], [-1, 0]] on (v', w') at the tip")
    np.testing.assert_allclose(0.5 * (c0 + c0.T), lin.damping, rtol=0, atol=DAMPING_COPY_ATOL,
                               err_msg="symmetric damping is not the dashpot matrix")
    m1 = s.coefficient("mass", 1)
    np.testing.assert_allclose(np.abs(m1[np.ix_([i, j], [i, j])]), 0.5 * r.inertia_asymmetry_kg_m2,
                               rtol=ROTOR_TERM_RTOL, err_msg="|dM_1| on the tip slopes is not dJ / 2")
    assert np.count_nonzero(np.abs(m1) > 0) == 4, "dM_1 outside the tip-slope block"
    # first frequency of (K, M) = the beam tube's free-vibration value at rest
    f1 = math.sqrt(linalg.eigh(k0, m0, eigvals_only=True)[0]) / (2 * math.pi)
    conv = beam_convergence(DESC, (12, 24))
    np.testing.assert_allclose(f1, conv.rows[-1].f1_hz, rtol=SAME_MESH_F1_RTOL,
                               err_msg="f1 of the same-mesh model differs from the beam tube's linearisation")


def test_convergence_from_above_below_euler_bernoulli():
    t = beam_convergence(DESC, (6, 12, 24, 48))
    json.dumps(t.to_dict())
    for key in ("f1_hz", "f2_hz"):
        f = np.array([getattr(r, key) for r in t.rows])
        d = -np.diff(f)
        assert np.all(d > 0), f"{key} does not converge from above: {f}"
        ratio = d[-2] / d[-1]
        lo, hi = CONVERGENCE_RATIO_RANGE
        assert lo < ratio < hi, f"{key}: finest difference ratio {ratio:.3f} not ~4 (h^2); f = {f}"
    deficit = 1.0 - t.extrapolated_f1_hz / t.euler_bernoulli_f1_hz
    lo, hi = SHEAR_DEFICIT_RANGE
    assert lo < deficit < hi, (f"converged f1 {t.extrapolated_f1_hz:.4f} Hz vs Euler-Bernoulli "
                               f"{t.euler_bernoulli_f1_hz:.4f} Hz: deficit {deficit:.3%}")


def test_default_dashpot_damping_ratio():
    z = first_mode_damping_ratio(DESC, 24, DEFAULT_DASHPOT_N_S_M)
    assert DAMPING_RATIO_RANGE[0] < z < DAMPING_RATIO_RANGE[1], f"zeta_1 = {z:.4%}"


def test_bad_input():
    with pytest.raises(BeamCheckError):
        beam_linear_system(DESC, 1125.0, 6, -1.0)
    with pytest.raises(BeamCheckError):
        beam_element_check(DESC, [1125.0], n_elements=6, steps_per_period=(400, 200))


def test_coarse_mesh_mbs_matches_same_mesh_floquet():
    """End-to-end on a 6-element tube (22 DOF, ~6 s): Exudyn beam elements vs same-mesh Floquet."""
    r = beam_element_check(DESC, [1125.0], n_elements=6, periods=40, convergence_elements=(6, 12))
    json.dumps(r.to_dict())
    (s,) = r.speeds
    assert s.predicted_stable is True and s.identified_stable is True, s.reasons
    np.testing.assert_allclose(s.identified_leading_1_s, s.predicted_leading_1_s, rtol=0,
                               atol=LEADING_EXPONENT_TOL_1_S,
                               err_msg=f"leading exponent at 1125 rpm, 6 elements: {s.reasons}")
    assert s.agree, s.reasons


@pytest.mark.slow
def test_full_two_speed_beam_check():
    """24 elements, 1125 rpm and the centre of the same-mesh unstable band (minutes)."""
    r = beam_element_check(DESC)
    json.dumps(r.to_dict())
    assert r.band is not None and r.band.lower_rpm < r.band.centre_rpm < r.band.upper_rpm
    stable, centre = r.speeds
    assert stable.predicted_stable is True and stable.identified_stable is True
    assert centre.predicted_stable is False and centre.identified_stable is False
    for s in r.speeds:
        np.testing.assert_allclose(s.identified_leading_1_s, s.predicted_leading_1_s, rtol=0,
                                   atol=LEADING_EXPONENT_TOL_1_S,
                                   err_msg=f"leading exponent at {s.speed_rpm:.2f} rpm ({s.role}): {s.reasons}")
    assert r.all_agree, [s.reasons for s in r.speeds]
