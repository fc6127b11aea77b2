"""The glider's periodic model: structure properties and the rotating-frame exact solution.

References here are independent of Floquet/Hill: the rotor-frame transformation
(exact for the isotropic tube) and a tight general-purpose ODE integration.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from linear_models.fem import structure_matrices
from linear_models.rotating_frame import NotIsotropicError, rotating_frame_exponents
from linear_models.rotor import glider_system, speed_rad_s
from linear_models.stability import Stability
from physical_description import default_description

# Symmetry of assembled matrices: pure round-off of sums of element entries.
SYMMETRY_RTOL = 1e-13
# Monodromy by DOP853 at rtol 1e-12 reproduces multipliers to ~1e-9 (checked by
# halving rtol); the comparison with the exact rotating-frame values uses this.
IVP_MULTIPLIER_ATOL = 1e-8
# The glider's unstable band with zeta = 2 %, f_dJ = 1 (found by the rotating-frame
# solution) lies near 1300 rpm; these speeds sit inside and outside it.
SPEEDS_RPM = (300.0, 1125.0, 1300.0, 2500.0)


def _ivp_monodromy(sys_):
    n2 = 2 * sys_.n_dof

    def rhs(t, x):
        return (sys_.state_matrix_at(t) @ x.reshape(n2, n2)).ravel()

    sol = solve_ivp(rhs, (0.0, sys_.period_s), np.eye(n2).ravel(), method="DOP853", rtol=1e-12, atol=1e-14)
    assert sol.success, sol.message
    return sol.y[:, -1].reshape(n2, n2)


def _match(a, b):
    """Distance between two multiplier sets (greedy nearest; both sets small)."""
    from scipy.optimize import linear_sum_assignment

    cost = np.abs(a[:, None] - b[None, :])
    r, c = linear_sum_assignment(cost)
    return float(cost[r, c].max())


def test_structure_matrices_symmetric_positive_definite():
    s = structure_matrices(default_description())
    for name in ("mass", "stiffness", "damping", "mass_tube"):
        m = getattr(s, name)
        np.testing.assert_allclose(m, m.T, rtol=SYMMETRY_RTOL, atol=0, err_msg=f"{name} not symmetric")
        assert np.linalg.eigvalsh(m).min() > 0, f"{name} not positive definite"


def test_rotor_terms_structure():
    d = default_description()
    sys_ = glider_system(d, 1125.0)
    g = sys_.damping[0] - structure_matrices(d).damping
    np.testing.assert_allclose(g, -g.T, atol=1e-14, err_msg="G must be skew")
    je, om = d.rotor.polar_inertia_kg_m2, speed_rad_s(1125.0)
    assert np.isclose(np.abs(g).max(), je * om)
    ts = np.linspace(0, sys_.period_s, 9)
    m = sys_.mass_at(ts)
    # dM(t) is traceless and of norm dJ on the tip-slope block; M(t) stays positive definite
    dm = m - structure_matrices(d).mass
    np.testing.assert_allclose(np.trace(dm, axis1=1, axis2=2), 0.0, atol=1e-14, err_msg="dM traceless")
    np.testing.assert_allclose(np.linalg.norm(dm, 2, axis=(1, 2)), d.rotor.inertia_asymmetry_kg_m2,
                               rtol=1e-12, err_msg="dM has eigenvalues +-dJ")
    assert np.linalg.eigvalsh(m).min() > 0
    # dG = d/dt dM (central difference)
    h = 1e-6
    ddm = (sys_.mass_at(0.3 * sys_.period_s + h) - sys_.mass_at(0.3 * sys_.period_s - h)) / (2 * h)
    dg = sys_.damping_at(0.3 * sys_.period_s) - sys_.damping[0].real
    np.testing.assert_allclose(dg, ddm, rtol=1e-6, atol=1e-8, err_msg="dG must equal d(dM)/dt")


@pytest.mark.parametrize("speed_rpm", SPEEDS_RPM)
def test_rotating_frame_matches_direct_integration(speed_rpm):
    d = default_description()
    exact = rotating_frame_exponents(d, speed_rpm)
    mu_ivp = np.linalg.eigvals(_ivp_monodromy(glider_system(d, speed_rpm)))
    err = _match(exact.multipliers, mu_ivp)
    assert err < IVP_MULTIPLIER_ATOL, f"{speed_rpm} rpm: multiplier mismatch {err:.3g}"


def test_band_near_1300_rpm_is_unstable_and_outside_is_stable():
    d = default_description()
    assert rotating_frame_exponents(d, 1300.0).max_real_exponent > 0.05
    for rpm in (1125.0, 1250.0, 1350.0, 2500.0):
        assert rotating_frame_exponents(d, rpm).max_real_exponent < -1.0


def test_rotating_frame_rejects_anisotropic_tube():
    d = default_description().with_tube(stiffness_factor_z=1.2)
    with pytest.raises(NotIsotropicError, match="stiffness_factor_z"):
        rotating_frame_exponents(d, 1000.0)


def test_multipliers_invariant_to_initial_rotor_angle():
    d = default_description()
    a = np.linalg.eigvals(_ivp_monodromy(glider_system(d, 1300.0)))
    b = np.linalg.eigvals(_ivp_monodromy(glider_system(d, 1300.0, rotor_angle_rad=0.9)))
    assert _match(a, b) < IVP_MULTIPLIER_ATOL


def test_exact_bands_of_an_undamped_tube_exclude_marginal_speeds():
    from linear_models.rotating_frame import exact_unstable_bands

    d = default_description().with_damping_ratio(0.0)
    assert exact_unstable_bands(d, 300.0, 500.0, step_rpm=10.0) == []
    (band,) = exact_unstable_bands(d, 1200.0, 1400.0, step_rpm=2.0)
    assert band[0] < 1299.0 < band[1]


def test_rotating_frame_verdict_uses_the_one_rule():
    """Words of the exact solution: inside the band, outside, and an undamped tube (|mu| = 1)."""
    d = default_description()
    assert rotating_frame_exponents(d, 1300.0).stability is Stability.UNSTABLE
    assert rotating_frame_exponents(d, 1500.0).stability is Stability.STABLE
    assert rotating_frame_exponents(d.with_damping_ratio(0.0), 1000.0).stability is Stability.MARGINAL
    assert rotating_frame_exponents(d, 1500.0).to_dict()["stability"] == "stable"
