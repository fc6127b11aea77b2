"""Modal reduction (paper Appendix B): exactness with all modes, size of the 1-mode-per-plane effect."""

import numpy as np
import pytest

from physical_description import default_description
from linear_models.reduction import ReductionError, reduce_system, reduction_effect
from linear_models.rotating_frame import rotating_frame_exponents

# With every mode kept the reduction is a change of basis: exponents agree up to the
# Floquet integrator's accuracy (tol 1e-11 on multipliers, T_P ~ 0.03 s -> ~1e-9 1/s).
FULL_BASIS_ATOL_PER_S = 1e-7
# Reduced matrices: M_0 = I, K_0 = diag(omega^2), Phi^T B Phi = diag(2 zeta omega) to round-off.
PROJECTION_RTOL = 1e-10
# One mode per plane (paper Figs 7-8) moves the leading exponent (~ -2.1 ... -2.3 1/s) by
# 0.019 (1125 rpm) and 0.022 1/s (2500 rpm) with the default mesh; bound it by 0.05 1/s
# (~2 % of the leading real part), which would still flag a matching or projection error.
ONE_MODE_LEADING_ATOL_PER_S = 0.05
# The reference for the full model: the exact rotating-frame exponents (isotropic tube);
# Floquet and the rotating-frame solution agree to ~1e-9 1/s.
EXACT_ATOL_PER_S = 1e-7
# ... relative part on the ~ -2 1/s leading exponent (numpy's default rtol, formerly implicit).
EXACT_RTOL = 1e-7
# Phi^T M Phi = I: relative part on the unit diagonal (numpy's default rtol, formerly implicit).
MASS_IDENTITY_RTOL = 1e-7
# Identity of matched imaginary parts (same numbers picked): round-off only.
SAME_VALUES_RTOL = 1e-12


@pytest.mark.parametrize("speed_rpm", [1125.0, 2500.0])
def test_full_basis_reproduces_exponents(speed_rpm):
    d = default_description()
    e = reduction_effect(d, speed_rpm, 5)
    np.testing.assert_allclose(e.delta_real_per_s, 0.0, atol=FULL_BASIS_ATOL_PER_S,
                               err_msg="all modes kept: matched exponents must not move")
    assert sorted(e.matched_full_index.tolist()) == list(range(20))
    np.testing.assert_allclose(e.full_max_real_exponent, rotating_frame_exponents(d, speed_rpm).max_real_exponent,
                               rtol=EXACT_RTOL, atol=EXACT_ATOL_PER_S,
                               err_msg="full-model leading exponent vs rotating-frame exact")


@pytest.mark.parametrize("speed_rpm", [1125.0, 2500.0])
def test_one_mode_per_plane(speed_rpm):
    e = reduction_effect(default_description(), speed_rpm, 1)
    assert e.reduced_exponents.size == 4, "2 bending modes -> 4 states"
    assert abs(e.delta_max_real_per_s) < ONE_MODE_LEADING_ATOL_PER_S
    assert 0.0 < abs(e.delta_max_real_per_s), "truncation must have some effect (else the test is vacuous)"
    # the retained modes are the first bending pair: reduced exponents match the slowest full ones
    full_slow = np.sort(np.abs(e.full_exponents.imag))[:4]
    np.testing.assert_allclose(np.sort(np.abs(e.full_exponents.imag[e.matched_full_index])), full_slow,
                               rtol=SAME_VALUES_RTOL,
                               err_msg="reduced exponents must be matched to the first bending pair")
    assert set(e.to_dict()) >= {"full_exponents_1_s", "reduced_exponents_1_s", "delta_max_real_per_s"}


def test_reduced_matrices_are_modal():
    d = default_description()
    r = reduce_system(d, 1125.0, 2)
    s = r.system
    om = 2 * np.pi * r.natural_frequencies_hz
    np.testing.assert_allclose(s.mass[0].real, np.eye(4), rtol=MASS_IDENTITY_RTOL, atol=PROJECTION_RTOL,
                               err_msg="Phi^T M Phi = I")
    np.testing.assert_allclose(s.stiffness[0].real, np.diag(om**2), rtol=0, atol=PROJECTION_RTOL * om.max() ** 2,
                               err_msg="Phi^T K Phi = diag(omega^2)")
    c0 = s.damping[0].real
    np.testing.assert_allclose(np.diag(c0), 2 * d.damping.modal_damping_ratio * om, rtol=PROJECTION_RTOL,
                               err_msg="diagonal of Phi^T (B + G) Phi = 2 zeta omega (G skew)")
    assert r.planes == (0, 0, 1, 1)
    assert 1 in s.mass and np.max(np.abs(s.mass[1])) > 0, "the parametric dM_1 term must survive the projection"


def test_bad_mode_count():
    with pytest.raises(ReductionError, match="n_modes_per_plane"):
        reduce_system(default_description(), 1125.0, 6)
