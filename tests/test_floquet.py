"""Floquet multipliers (linear_models.floquet) against independent references.

References: scipy.linalg.expm (constant coefficients), the Mathieu characteristic values
(scipy.special.mathieu_a / mathieu_b, cross-checked against the series of
Abramowitz & Stegun 20.2.25 / DLMF 28.6.1-28.6.5), Liouville's formula
det Phi(T) = exp(int tr A dt) with the integral by scipy.integrate.quad, the eigenvalues of
the constant gyroscopic system (dJ = 0), and a tight scipy.integrate.solve_ivp DOP853.
"""

from __future__ import annotations

import dataclasses
import json
import sys

import numpy as np
import pytest
from scipy import integrate, linalg, special
from scipy.optimize import linear_sum_assignment

from linear_models.periodic import PeriodicSystem
from linear_models.rotor import glider_system
from linear_models.stability import MARGINAL_TOL, Stability
from physical_description import default_description

import linear_models.floquet  # noqa: F401  (the package attribute `floquet` is the function)

fq = sys.modules["linear_models.floquet"]
from linear_models.floquet import (  # noqa: E402
    FloquetAccuracyWarning,
    FloquetError,
    FloquetResult,
    floquet,
    floquet_many,
)

# --- tolerances ---------------------------------------------------------------------
# Relative part of the absolute-tolerance checks below: numpy's default rtol, which they
# applied implicitly before; kept explicit so their strictness is unchanged.
ALLCLOSE_RTOL = 1e-7
# Multipliers: floquet's default tol is 1e-11 on the multipliers; 1e-10 leaves a factor
# 10 for the error estimate being an estimate, and is the accuracy the lead asked for.
MU_TOL = 1e-10
# Monodromy of a constant system vs expm(A T): entries O(1) after a few seconds of decay;
# Richardson-corrected Magnus is exact for constant A up to round-off of ~100 products.
EXPM_RTOL = 1e-11
EXPM_ATOL = 1e-12
# scipy.special.mathieu_a/b vs the 5th/4th-order series at q = 0.1: the first omitted term
# is <= 29 q^6 / 2304 = 1.3e-8 (a_0) and 1002401 q^6 / 79626240 = 1.3e-8 (a_2).
SERIES_ATOL = 2e-8
# Trace of the monodromy at a = a_r(q): scipy's characteristic values are accurate to
# ~1e-12, d(trace)/da = O(1..10), and the trace is a well-conditioned function of Phi.
TRACE_ATOL = 1e-8
# |mu| - 1 outside the tongues for the undamped Mathieu equation (det = 1, |mu| = 1 exactly).
UNIT_MODULUS_ATOL = 1e-9
# Inside the first tongue at q = 0.5 the Floquet exponent is ~0.24 (|mu| ~ 2 over T = pi);
# asking for > 1 + 100 * MARGINAL_TOL is a wide margin that still cannot pass by round-off.
TONGUE_MARGIN = 100 * MARGINAL_TOL
# Liouville: det Phi is a product of 20 multipliers each accurate to ~1e-11 relative;
# quad on a smooth periodic integrand is accurate to ~1e-13.
LIOUVILLE_RTOL = 1e-9
# Batch vs single call: the same levels, the same arithmetic, only the stacking differs.
BATCH_ATOL = 1e-13
# Rotor angle psi_0 only shifts time: the multipliers agree to their accuracy.
ANGLE_ATOL = MU_TOL
# Conjugate pairs come out of LAPACK's real eigensolver exactly; allow round-off of sorting.
CONJ_ATOL = 1e-14
# floquet's default multiplier tolerance; the returned error estimate must not exceed it.
DEFAULT_TOL = 1e-11
# At a double multiplier that is a Jordan block (transition curves) the eigenvalues split
# by ~sqrt(eps_Phi) with eps_Phi ~ 1e-13 the monodromy error: ~3e-7; 1e-4 is generous.
JORDAN_ATOL = 1e-4
# Sorting by modulus rounds |mu| to 1e-10 before tie-breaking by -Im.
SORT_ATOL = 1e-10
# exp(log(mu)) = mu to round-off.
LOG_RTOL = 1e-13
# Exponent of y'' + c y' + y = 0 is -c/2 + i...; multiplier accuracy 1e-10 over T = pi.
EXPONENT_RTOL = 1e-9
# Batched state-matrix evaluation vs PeriodicSystem.state_matrix_at (same formula).
STATE_RTOL = 1e-12


def _match(mu: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """nu permuted to best match mu (minimal total distance)."""
    d = np.abs(mu[:, None] - nu[None, :])
    r, c = linear_sum_assignment(d)
    out = np.empty_like(nu)
    out[r] = nu[c]
    return out


def _mathieu(a: float, q: float) -> PeriodicSystem:
    """y'' + (a - 2 q cos 2t) y = 0: Omega = 2 rad/s, K_1 = -q (2 Re(K_1 e^{2it}) = -2q cos 2t)."""
    return PeriodicSystem(2.0, {0: np.eye(1)}, {}, {0: [[a]], 1: [[-q]]})


def _ivp_monodromy(system: PeriodicSystem, rtol=1e-12, atol=1e-14) -> np.ndarray:
    n2 = 2 * system.n_dof

    def rhs(t, x):
        return (system.state_matrix_at(t) @ x.reshape(n2, n2)).ravel()

    sol = integrate.solve_ivp(rhs, (0.0, system.period_s), np.eye(n2).ravel(), method="DOP853", rtol=rtol, atol=atol)
    assert sol.success, sol.message
    return sol.y[:, -1].reshape(n2, n2)


@pytest.fixture(scope="module")
def desc():
    return default_description()


# --- 1. constant coefficients -------------------------------------------------------
def test_constant_system_monodromy_is_expm():
    rng = np.random.default_rng(7)
    n = 3
    q = rng.standard_normal((n, n))
    m = q @ q.T + n * np.eye(n)
    q = rng.standard_normal((n, n))
    k = 20.0 * (q @ q.T + n * np.eye(n))
    q = rng.standard_normal((n, n))
    c = 0.3 * (q @ q.T) + 0.5 * rng.standard_normal((n, n))  # damped plus a non-symmetric part
    sys_ = PeriodicSystem(3.0, {0: m}, {0: c}, {0: k})
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(m, k), -np.linalg.solve(m, c)]])
    ref = linalg.expm(a * sys_.period_s)
    res = floquet(sys_)
    np.testing.assert_allclose(res.monodromy, ref, rtol=EXPM_RTOL, atol=EXPM_ATOL,
                               err_msg="monodromy of a constant system != expm(A T)")
    assert res.error_estimate <= DEFAULT_TOL


# --- 2. Mathieu ---------------------------------------------------------------------
def test_mathieu_characteristic_values_match_series():
    q = 0.1
    series = {
        "a0": -q**2 / 2 + 7 * q**4 / 128,
        "b1": 1 - q - q**2 / 8 + q**3 / 64 - q**4 / 1536,
        "a1": 1 + q - q**2 / 8 - q**3 / 64 - q**4 / 1536,
        "b2": 4 - q**2 / 12 + 5 * q**4 / 13824,
        "a2": 4 + 5 * q**2 / 12 - 763 * q**4 / 13824,
    }
    exact = {
        "a0": special.mathieu_a(0, q), "b1": special.mathieu_b(1, q), "a1": special.mathieu_a(1, q),
        "b2": special.mathieu_b(2, q), "a2": special.mathieu_a(2, q),
    }
    for key in series:
        np.testing.assert_allclose(exact[key], series[key], rtol=ALLCLOSE_RTOL, atol=SERIES_ATOL,
                                   err_msg=f"scipy Mathieu value {key}(q={q}) vs A&S 20.2.25 series")


@pytest.mark.parametrize("q", [0.1, 0.5, 1.0])
@pytest.mark.parametrize("kind,order,sign", [("a", 0, 1), ("b", 1, -1), ("a", 1, -1), ("b", 2, 1), ("a", 2, 1)])
def test_mathieu_transition_curves_trace(q, kind, order, sign):
    a = special.mathieu_a(order, q) if kind == "a" else special.mathieu_b(order, q)
    res = floquet(_mathieu(float(a), q))
    tr = float(np.trace(res.monodromy))
    np.testing.assert_allclose(tr, 2.0 * sign, rtol=ALLCLOSE_RTOL, atol=TRACE_ATOL,
                               err_msg=f"trace Phi at a = {kind}_{order}({q}) should be {2 * sign}")
    np.testing.assert_allclose(res.multipliers, [sign, sign], rtol=ALLCLOSE_RTOL, atol=JORDAN_ATOL,
                               err_msg="double multiplier +-1 (Jordan block: ~sqrt(eps) splitting)")


@pytest.mark.parametrize("q", [0.2, 0.5, 1.0])
def test_mathieu_inside_and_outside_tongues(q):
    b1, a1 = special.mathieu_b(1, q), special.mathieu_a(1, q)
    b2 = special.mathieu_b(2, q)
    inside = floquet(_mathieu(0.5 * (b1 + a1), q))
    assert inside.max_multiplier_modulus > 1.0 + TONGUE_MARGIN, inside.multipliers
    assert inside.stability == "unstable"
    assert inside.max_real_exponent > 0.0
    # real multipliers -1 x -1 (det = 1) in the first tongue
    np.testing.assert_allclose(np.prod(inside.multipliers), 1.0,
                               rtol=ALLCLOSE_RTOL, atol=MU_TOL, err_msg="det Phi = 1 (undamped)")
    outside = floquet(_mathieu(0.5 * (a1 + b2), q))
    np.testing.assert_allclose(np.abs(outside.multipliers), 1.0, rtol=ALLCLOSE_RTOL, atol=UNIT_MODULUS_ATOL,
                               err_msg="|mu| = 1 between the tongues (undamped, det = 1)")
    assert outside.stability == "marginal"
    below = floquet(_mathieu(0.5 * (special.mathieu_a(0, q) + b1), q))
    np.testing.assert_allclose(np.abs(below.multipliers), 1.0, rtol=ALLCLOSE_RTOL, atol=UNIT_MODULUS_ATOL,
                               err_msg="|mu| = 1 between a_0 and b_1")


# --- 3. Liouville -------------------------------------------------------------------
@pytest.mark.parametrize("speed_rpm", [400.0, 1125.0, 2200.0])
def test_liouville_determinant(desc, speed_rpm):
    s = glider_system(desc, speed_rpm)

    def tr(t):
        return float(np.trace(np.linalg.solve(s.mass_at(t), s.damping_at(t))))

    integral, _ = integrate.quad(tr, 0.0, s.period_s, epsabs=0.0, epsrel=1e-13, limit=200)
    res = floquet(s)
    np.testing.assert_allclose(np.linalg.det(res.monodromy), np.exp(-integral), rtol=LIOUVILLE_RTOL,
                               err_msg=f"det Phi vs exp(-int tr M^-1 C) at {speed_rpm} rpm")
    np.testing.assert_allclose(np.prod(res.multipliers).real, np.exp(-integral), rtol=LIOUVILLE_RTOL,
                               err_msg="product of multipliers vs Liouville")


# --- 4. dJ = 0: constant gyroscopic system ------------------------------------------
@pytest.mark.parametrize("speed_rpm", [300.0, 1500.0])
def test_symmetric_rotor_exponents_are_eigenvalues(desc, speed_rpm):
    d0 = desc.with_rotor(inertia_asymmetry_kg_m2=0.0)
    s = glider_system(d0, speed_rpm)
    assert s.is_time_invariant
    m, c, k = s.mass_at(0.0), s.damping_at(0.0), s.stiffness_at(0.0)
    n = s.n_dof
    # generalized linearisation, independent of state_matrix_at: [[I,0],[0,M]] x' = [[0,I],[-K,-C]] x
    lam = linalg.eigvals(np.block([[np.zeros((n, n)), np.eye(n)], [-k, -c]]),
                         np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), m]]))
    ref = np.exp(lam * s.period_s)
    res = floquet(s)
    np.testing.assert_allclose(_match(res.multipliers, ref), res.multipliers, rtol=ALLCLOSE_RTOL, atol=MU_TOL,
                               err_msg="multipliers vs exp(lambda T) of the constant gyroscopic system")
    # exponents equal lambda modulo i Omega_P (pairing taken from the multipliers)
    om = s.parameter_frequency
    d = np.abs(res.multipliers[:, None] - ref[None, :])
    rows, cols = linear_sum_assignment(d)
    lam_m = np.empty_like(lam)
    lam_m[rows] = lam[cols]
    np.testing.assert_allclose(lam_m.real, res.exponents.real,
                               rtol=ALLCLOSE_RTOL, atol=MU_TOL / (s.period_s * np.min(np.abs(res.multipliers))),
                               err_msg="Re exponents vs Re lambda (d|mu| / (|mu| T))")
    k_int = (lam_m.imag - res.exponents.imag) / om
    np.testing.assert_allclose(k_int, np.round(k_int),
                               rtol=ALLCLOSE_RTOL, atol=MU_TOL, err_msg="Im exponents = Im lambda mod Omega_P")


# --- 5. batch vs single, rotor angle --------------------------------------------------
def test_batch_equals_single_and_rotor_angle_invariance(desc):
    speeds = [350.0, 1125.0, 2400.0]
    systems = [glider_system(desc, v) for v in speeds]
    many = floquet_many(systems)
    for v, s, r in zip(speeds, systems, many):
        one = floquet(s)
        np.testing.assert_allclose(r.multipliers, one.multipliers, rtol=0, atol=BATCH_ATOL,
                                   err_msg=f"batch vs single call at {v} rpm")
        assert r.steps == one.steps
    turned = floquet(glider_system(desc, 1125.0, rotor_angle_rad=0.7))
    np.testing.assert_allclose(_match(many[1].multipliers, turned.multipliers), many[1].multipliers,
                               rtol=ALLCLOSE_RTOL, atol=ANGLE_ATOL, err_msg="multipliers depend on the rotor angle psi_0")


def test_batch_mixed_periods_and_kinds():
    """Mathieu systems with different Omega in one batch equal their single results."""
    sys_a = _mathieu(2.5, 0.5)
    sys_b = PeriodicSystem(5.0, {0: np.eye(1), 1: [[0.1]]}, {0: [[0.05]]}, {0: [[30.0]], 2: [[1.0 + 0.5j]]})
    many = floquet_many([sys_a, sys_b])
    for s, r in zip((sys_a, sys_b), many):
        np.testing.assert_allclose(r.multipliers, floquet(s).multipliers, rtol=ALLCLOSE_RTOL, atol=BATCH_ATOL,
                                   err_msg="batch of different periods vs single")
        np.testing.assert_allclose(_match(r.multipliers, np.linalg.eigvals(_ivp_monodromy(s))), r.multipliers,
                                   rtol=ALLCLOSE_RTOL, atol=MU_TOL, err_msg="mixed batch vs solve_ivp")


# --- 6. conjugate pairs -------------------------------------------------------------
def test_multipliers_come_in_conjugate_pairs(desc):
    res = floquet(glider_system(desc, 900.0))
    mu = res.multipliers
    np.testing.assert_allclose(_match(mu, np.conj(mu)), mu,
                               rtol=ALLCLOSE_RTOL, atol=CONJ_ATOL, err_msg="multipliers not closed under conj")
    assert np.all(np.diff(np.abs(mu)) <= SORT_ATOL), "not sorted by descending modulus"
    np.testing.assert_allclose(np.exp(res.exponents * res.period_s), mu, rtol=LOG_RTOL,
                               err_msg="exponents = log(mu) / T")


# --- 7. accuracy vs solve_ivp -------------------------------------------------------
@pytest.mark.parametrize("speed_rpm", [300.0, 1125.0])
def test_glider_vs_tight_solve_ivp(desc, speed_rpm):
    s = glider_system(desc, speed_rpm)
    ref = np.linalg.eigvals(_ivp_monodromy(s))
    res = floquet(s)
    np.testing.assert_allclose(_match(res.multipliers, ref), res.multipliers, rtol=ALLCLOSE_RTOL, atol=MU_TOL,
                               err_msg=f"multipliers vs DOP853 rtol=1e-12 at {speed_rpm} rpm")
    assert res.error_estimate <= DEFAULT_TOL


# --- contract details ---------------------------------------------------------------
def test_batched_state_matrix_equals_state_matrix_at(desc):
    systems = [glider_system(desc, 700.0, rotor_angle_rad=0.3), glider_system(desc.with_asymmetry_factor(2), 1900.0)]
    batch = fq._Batch(systems)
    tau = np.linspace(0.0, 1.0, 11)
    a = batch.state_matrices(tau)
    for i, s in enumerate(systems):
        ref = s.state_matrix_at(tau * s.period_s)
        np.testing.assert_allclose(a[i], ref, rtol=STATE_RTOL, atol=STATE_RTOL * np.max(np.abs(ref)),
                                   err_msg="batched A(t) differs from PeriodicSystem.state_matrix_at")


def test_result_fields_and_to_dict(desc):
    res = floquet(glider_system(desc, 1500.0))
    assert isinstance(res, FloquetResult)
    n2 = 2 * 10
    assert res.multipliers.shape == (n2,) and res.monodromy.shape == (n2, n2)
    # 1500 rpm is outside the glider's unstable band (exact rotating-frame Re lambda < -1 1/s,
    # tests/test_rotor_model.py): the verdict is the enum member, written as its word
    assert res.stability is Stability.STABLE
    np.testing.assert_allclose(res.max_multiplier_modulus, np.max(np.abs(res.multipliers)), rtol=0,
                               err_msg="max_multiplier_modulus")
    np.testing.assert_allclose(res.max_real_exponent, np.max(res.exponents.real), rtol=0, err_msg="max_real_exponent")
    d = json.loads(json.dumps(res.to_dict(include_monodromy=True)))
    assert len(d["multipliers"]) == n2 and len(d["multipliers"][0]) == 2
    np.testing.assert_allclose(np.array(d["monodromy"]), res.monodromy, rtol=0, err_msg="to_dict monodromy")
    assert "monodromy" not in res.to_dict()
    assert d["stability"] == "stable" and d["marginal_tol"] == MARGINAL_TOL
    with pytest.raises(dataclasses.FrozenInstanceError, match="'steps'"):
        res.steps = 3


def test_stability_classification():
    damped = floquet(PeriodicSystem(2.0, {0: np.eye(1)}, {0: [[0.1]]}, {0: [[1.0]]}))
    assert damped.stability == "stable" and damped.max_real_exponent < 0
    neg = floquet(PeriodicSystem(2.0, {0: np.eye(1)}, {0: [[-0.1]]}, {0: [[1.0]]}))
    assert neg.stability == "unstable" and neg.max_real_exponent > 0
    np.testing.assert_allclose(neg.max_real_exponent, 0.05, rtol=EXPONENT_RTOL, err_msg="Re lambda = -c/2 for c = -0.1")


def test_fixed_steps_and_accuracy_warning():
    s = _mathieu(2.5, 0.5)
    r = floquet(s, steps_per_period=64)
    assert r.steps == 64
    with pytest.warns(FloquetAccuracyWarning):
        floquet(s, tol=1e-30, max_steps_per_period=64)


def test_errors():
    with pytest.raises(FloquetError):
        floquet_many([])
    with pytest.raises(FloquetError):
        floquet_many([_mathieu(1.0, 0.1), PeriodicSystem(1.0, {0: np.eye(2)})])
    with pytest.raises(FloquetError):
        floquet("not a system")
    with pytest.raises(FloquetError):
        floquet(_mathieu(1.0, 0.1), tol=-1.0)
    with pytest.raises(FloquetError):
        floquet(_mathieu(1.0, 0.1), steps_per_period=2)
    assert issubclass(FloquetError, ValueError)
