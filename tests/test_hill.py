"""Tests of Hill's method (linear_models.hill) against independent references.

References: eigenvalues of constant systems (dense eig of the state matrix), Mathieu
transition curves (scipy.special.mathieu_a / mathieu_b), the exact damping shift
y = e^{-dt} z, the paper's first-order form Eq. (29) solved as a generalised
eigenproblem, a local tight monodromy (solve_ivp, DOP853, rtol 1e-11) and the
project's Floquet module (Magnus integrator, written independently).
"""

from __future__ import annotations

import dataclasses
import importlib
import warnings

import numpy as np
import pytest
from scipy import linalg
from scipy.integrate import solve_ivp
from scipy.optimize import linear_sum_assignment
from scipy.special import mathieu_a, mathieu_b

from linear_models.fem import structure_matrices
from linear_models.periodic import PeriodicSystem
from linear_models.rotor import glider_system
from physical_description import default_description

hill_mod = importlib.import_module("linear_models.hill")
HillError = hill_mod.HillError
hill = hill_mod.hill
hill_many = hill_mod.hill_many
hill_matrices = hill_mod.hill_matrices

# -- tolerances -------------------------------------------------------------------
# Constant systems: H is block diagonal, each block a shifted copy of the state
# matrix; dense eig agrees to round-off (~1e-13 relative), 1e-10 leaves margin.
CONST_RTOL = 1e-10
# Eq. (29) generalised eig vs companion eig: two different dense solvers on the same
# problem; the glider pencil has entries from 1e-2 to 1e7, so ~1e-10 relative.
PAPER_FORM_RTOL = 1e-8
# Undamped Mathieu outside the tongues: Hamiltonian, |mu| = 1; Re rho is round-off
# of a ~30x30 dense eig (~1e-13), bounded generously.
MARGINAL_ABS = 1e-8
# Just inside a tongue (5% of its width from an edge) the growth rate is of order
# sqrt(0.05) * (tongue depth) >~ 1e-2 for q = 1; anything above 1e-3 is unstable.
INSIDE_MIN_GROWTH = 1e-3
# Mathieu truncation: with L = 12 the Fourier coefficients of the q = 1 Mathieu
# functions decay far below round-off; the damping shift is exact algebra.
MATHIEU_L = 12
SHIFT_ABS = 1e-9
# relative part of the damping-shift check on Re rho ~ -0.05 (numpy's default rtol, formerly implicit).
SHIFT_RTOL = 1e-7
# multipliers are exp(rho T) of the returned exponents: round-off of exp only.
EXP_ROUNDOFF_RTOL = 1e-12
# in the principal band the unstable exponent is locked at Im rho = Omega / 2 (real negative
# multiplier): exact up to round-off of the Hill eigensolve.
HALF_FREQUENCY_RTOL = 1e-9
# Glider, dJ = 0: time-invariant, exact up to round-off of a 100x100 eig with
# entries spanning 1e-2..1e7 (relative to max |lambda| ~ 1e4).
GYRO_RTOL = 1e-9
# Hill L = 2 vs monodromy references. The default (isotropic) glider's periodic
# eigenvectors have exactly two harmonics, so Hill is exact to round-off; the
# references are accurate to ~1e-10 in the multipliers (rtol 1e-11 over one period).
# Re rho = ln|mu| / T with T ~ 0.02 s turns 1e-9 multiplier error into ~5e-8 1/s.
RE_ABS = 1e-6
MU_ABS = 1e-7
# Whole grid: Hill (robust) vs Floquet, max |dRe rho| bound (both at ~1e-8 1/s).
GRID_RE_ABS = 1e-5
# A verdict "unstable" by Floquet must be matched unless Floquet's growth rate is
# below this (then both are within their accuracy of the boundary).
VERDICT_MARGIN = 1e-6
# Truncation: residual of Eq. (35) for the glider with L = 2 (exact two-harmonic solution).
RESIDUAL_RATIO_MAX = 1e-8
RESIDUAL_DEV_MAX = 1e-6  # 1/s
# Anisotropic glider (EI_z/EI_y = 1.3) at 1500 rpm: measured edge weight 1.9e-4 at L = 6
# (0.42 at L = 2); 1e-3 asserts convergence with a 5x margin.
EDGE_CONVERGED = 1e-3
# Mathieu a = 2.5, q = 1: the Eq. (35) off-diagonal residual ratio is far below 1e-8 when
# converged (L = 10) and far above it with L = 1, so 1e-8 separates good from poor truncation.
MATHIEU_RESIDUAL_RATIO = 1e-8


# -- helpers ----------------------------------------------------------------------
def _match(a, b):
    """Optimal one-to-one matching of two complex sets: (a sorted, b permuted)."""
    a = np.asarray(a)
    b = np.asarray(b)
    cost = np.abs(a[:, None] - b[None, :])
    r, c = linear_sum_assignment(cost)
    return a[r], b[c]


def _state_eigenvalues(m, c, k):
    n = m.shape[0]
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:] = -np.linalg.solve(m, np.concatenate([k, c], axis=1))
    return np.linalg.eigvals(a)


def _reference_multipliers(system: PeriodicSystem) -> np.ndarray:
    """Independent monodromy: solve_ivp DOP853 rtol 1e-11 on x' = A(t) x."""
    n2 = 2 * system.n_dof

    def f(t, x):
        return (system.state_matrix_at(t) @ x.reshape(n2, n2)).ravel()

    sol = solve_ivp(f, (0.0, system.period_s), np.eye(n2).ravel(), method="DOP853", rtol=1e-11, atol=1e-13)
    assert sol.success, sol.message
    return np.linalg.eigvals(sol.y[:, -1].reshape(n2, n2))


def _mathieu(a, q, d=0.0):
    return PeriodicSystem(2.0, {0: np.eye(1)}, {0: [[2.0 * d]]}, {0: [[a]], 1: [[-q]]})


@pytest.fixture(scope="module")
def desc():
    return default_description()


# -- API and errors ---------------------------------------------------------------
@pytest.mark.parametrize("bad", [-1, 1.5, 2.0, "2", True, None])
def test_bad_harmonics(bad):
    with pytest.raises(HillError):
        hill(_mathieu(1.0, 0.1), harmonics=bad)


def test_bad_selection_and_systems():
    s = _mathieu(1.0, 0.1)
    with pytest.raises(HillError, match="selection"):
        hill(s, selection="middle")
    with pytest.raises(HillError, match="empty"):
        hill_many([])
    with pytest.raises(HillError, match="n_dof"):
        hill_many([s, PeriodicSystem(1.0, {0: np.eye(2)})])
    with pytest.raises(HillError, match="PeriodicSystem"):
        hill("not a system")
    assert issubclass(HillError, ValueError)


def test_result_is_frozen_and_json(desc):
    import json

    r = hill(glider_system(desc, 1000.0))
    with pytest.raises(dataclasses.FrozenInstanceError, match="'harmonics'"):
        r.harmonics = 3
    d = json.loads(json.dumps(r.to_dict()))
    assert len(d["exponents_1_s"]) == 20 and len(d["exponents_1_s"][0]) == 2
    np.testing.assert_allclose(r.multipliers, np.exp(r.exponents * r.period_s), rtol=EXP_ROUNDOFF_RTOL,
                               err_msg="multipliers must be exp(rho T)")
    assert r.stable == (r.max_real_exponent <= r.stability_tol_per_s)


# -- 1. constant coefficients -----------------------------------------------------
@pytest.mark.parametrize("selection", hill_mod.SELECTIONS)
@pytest.mark.parametrize("harmonics", [0, 1, 3])
def test_constant_system_exact(selection, harmonics):
    rng = np.random.default_rng(7)
    n = 3
    a = rng.standard_normal((n, n))
    m = a @ a.T + n * np.eye(n)
    c = 0.3 * np.eye(n) + (lambda g: g - g.T)(rng.standard_normal((n, n)))
    k = (lambda g: g @ g.T)(rng.standard_normal((n, n))) + np.eye(n)
    # Omega chosen incommensurate with the eigenvalue differences (no exact degeneracy)
    s = PeriodicSystem(0.7372, {0: m}, {0: c}, {0: k})
    lam = _state_eigenvalues(m, c, k)
    r = hill(s, harmonics=harmonics, selection=selection)
    got, ref = _match(r.exponents, lam)
    np.testing.assert_allclose(got, ref, rtol=0, atol=CONST_RTOL * np.max(np.abs(lam)),
                               err_msg=f"constant system, L={harmonics}, {selection}")


# -- formulation vs paper Eq. (29) ------------------------------------------------
def test_companion_equals_paper_first_order_form(desc):
    s = glider_system(desc, 1300.0)
    hm = hill_matrices(s, 2)
    lam_c = np.linalg.eigvals(hm.companion)
    lam_p = linalg.eigvals(-hm.a0_hat, hm.a1_hat)
    got, ref = _match(lam_c, lam_p)
    np.testing.assert_allclose(got, ref, rtol=0, atol=PAPER_FORM_RTOL * np.max(np.abs(lam_c)),
                               err_msg="companion form vs the paper's (rho A1 + A0) u = 0, Eq. (29)")


# -- 2. Mathieu ---------------------------------------------------------------------
MATHIEU_Q = 1.0


def _tongues(q, orders=(1, 2, 3)):
    return [(float(mathieu_b(r, q)), float(mathieu_a(r, q))) for r in orders]


def test_mathieu_tongues_inside_unstable_outside_marginal():
    q = MATHIEU_Q
    tongues = _tongues(q)
    a0 = float(mathieu_a(0, q))
    inside, outside = [], []
    for lo, hi in tongues:
        w = hi - lo
        inside += [lo + 0.05 * w, 0.5 * (lo + hi), hi - 0.05 * w]
        outside += [lo - 0.05 * w, hi + 0.05 * w]
    inside.append(a0 - 0.1)  # a < a_0(q): unstable
    outside.append(a0 + 0.05)
    for a in inside:
        r = hill(_mathieu(a, q), harmonics=MATHIEU_L)
        assert r.max_real_exponent > INSIDE_MIN_GROWTH, f"a={a:.4f}, q={q}: expected unstable, got {r.max_real_exponent}"
        assert r.stability == "unstable"
    for a in outside:
        r = hill(_mathieu(a, q), harmonics=MATHIEU_L)
        np.testing.assert_allclose(r.exponents.real, 0.0, atol=MARGINAL_ABS,
                                   err_msg=f"a={a:.4f}, q={q}: outside tongues Re rho must vanish")
        assert r.stable and r.stability == "marginal"


@pytest.mark.parametrize("a", [0.5, 1.0, 2.5, 4.2])
def test_mathieu_damping_shift(a):
    """y'' + 2d y' + (a - 2q cos 2t) y = 0 -> rho = -d + rho_undamped(a - d^2)."""
    q, d = MATHIEU_Q, 0.05
    r_d = hill(_mathieu(a, q, d), harmonics=MATHIEU_L)
    r_0 = hill(_mathieu(a - d * d, q), harmonics=MATHIEU_L)
    np.testing.assert_allclose(np.sort(r_d.exponents.real), np.sort(r_0.exponents.real) - d,
                               rtol=SHIFT_RTOL, atol=SHIFT_ABS,
                               err_msg=f"damping shift at a={a}")
    got, ref = _match(r_d.multipliers, r_0.multipliers * np.exp(-d * np.pi))
    np.testing.assert_allclose(got, ref, rtol=0, atol=SHIFT_ABS,
                               err_msg=f"damped multipliers = exp(-d T) * undamped, a={a}")


# -- 3. glider --------------------------------------------------------------------
@pytest.mark.parametrize("speed_rpm", [500.0, 1125.0, 2000.0])
def test_glider_without_asymmetry_equals_gyroscopic_eigenvalues(desc, speed_rpm):
    d0 = desc.with_asymmetry_factor(0.0)
    s = glider_system(d0, speed_rpm)
    lam = _state_eigenvalues(s.mass[0].real, s.damping[0].real, s.stiffness[0].real)
    for L in (0, 1, 2):
        for sel in hill_mod.SELECTIONS:
            r = hill(s, harmonics=L, selection=sel)
            got, ref = _match(r.exponents, lam)
            np.testing.assert_allclose(got, ref, rtol=0, atol=GYRO_RTOL * np.max(np.abs(lam)),
                                       err_msg=f"dJ=0, {speed_rpm} rpm, L={L}, {sel}")


def _unstable_band(desc, speeds):
    st = structure_matrices(desc)
    rs = hill_many([glider_system(desc, v, structure=st) for v in speeds])
    m = np.array([r.max_real_exponent for r in rs])
    return m


# speeds for the Floquet cross-check: below, at both edges of and inside the first
# unstable band of the default glider (located with this code: ~1293-1303 rpm), and above
GLIDER_CHECK_RPM = (600.0, 1125.0, 1290.0, 1297.0, 1303.0, 1800.0, 2500.0)


@pytest.mark.parametrize("speed_rpm", GLIDER_CHECK_RPM)
def test_glider_hill_vs_reference_monodromy(desc, speed_rpm):
    s = glider_system(desc, speed_rpm)
    r = hill(s)
    mu_ref = _reference_multipliers(s)
    got, ref = _match(r.multipliers, mu_ref)
    np.testing.assert_allclose(got, ref, rtol=0, atol=MU_ABS,
                               err_msg=f"Hill multipliers vs solve_ivp monodromy at {speed_rpm} rpm")
    re_ref = np.max(np.log(np.abs(mu_ref))) / s.period_s
    np.testing.assert_allclose(r.max_real_exponent, re_ref, rtol=0, atol=RE_ABS,
                               err_msg=f"max Re rho vs monodromy at {speed_rpm} rpm")
    np.testing.assert_allclose(np.sort(r.exponents.real), np.sort(np.log(np.abs(mu_ref)) / s.period_s),
                               rtol=0, atol=RE_ABS, err_msg=f"all Re rho at {speed_rpm} rpm")


def test_glider_band_exists_and_floquet_agrees(desc):
    floquet_mod = pytest.importorskip("linear_models.floquet")
    speeds = np.linspace(1280.0, 1320.0, 41)
    m = _unstable_band(desc, speeds)
    assert np.any(m > VERDICT_MARGIN), "expected an unstable band near 1300 rpm for the default glider"
    fl = floquet_mod.floquet_many([glider_system(desc, v) for v in speeds])
    mf = np.array([f.max_real_exponent for f in fl])
    np.testing.assert_allclose(m, mf, rtol=0, atol=RE_ABS, err_msg="Hill vs Floquet across the first band")


# -- 4. the trap ----------------------------------------------------------------------
def test_central_selection_trap_robust_safe(desc):
    """Inside the band the unstable multiplier is real negative (Im rho = Omega/2):
    its copies at +-Omega/2 tie in central weight and 'central' can drop it."""
    speeds = np.linspace(300.0, 2500.0, 400)
    band = speeds[(speeds > 1280) & (speeds < 1320)]
    st = structure_matrices(desc)
    systems = [glider_system(desc, v, structure=st) for v in band]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        rc = hill_many(systems, selection="central")
    rr = hill_many(systems, selection="robust")
    # the copy/guard rule itself (full L = 2 solve, no certified L = 1 shortcut)
    rf = hill_many(systems, selection="robust", fast_path=False)
    np.testing.assert_allclose([r.max_real_exponent for r in rf], [r.max_real_exponent for r in rr], rtol=0,
                               atol=RE_ABS, err_msg="robust rule without the fast path vs certified fast path")
    miss = [i for i in range(len(band)) if rr[i].max_real_exponent > VERDICT_MARGIN and not rc[i].max_real_exponent > VERDICT_MARGIN]
    assert miss, "documented behaviour: 'central' misses an unstable exponent on the paper grid"
    for i in miss:
        mu = _reference_multipliers(systems[i])
        re_ref = np.max(np.log(np.abs(mu))) / systems[i].period_s
        assert re_ref > VERDICT_MARGIN, f"{band[i]:.2f} rpm: reference must be unstable"
        np.testing.assert_allclose(rr[i].max_real_exponent, re_ref, rtol=0, atol=RE_ABS,
                                   err_msg=f"robust max Re rho at {band[i]:.2f} rpm")
        unstable = rr[i].exponents[np.argmax(rr[i].exponents.real)]
        np.testing.assert_allclose(abs(unstable.imag), systems[i].parameter_frequency / 2,
                                   rtol=HALF_FREQUENCY_RTOL,
                                   err_msg="unstable exponent in the band has Im rho = Omega/2")


# -- 5. paper grid vs Floquet -------------------------------------------------------
ZETAS = (0.005, 0.02, 0.05)
FACTORS = (0.1, 0.5, 1.0, 2.0)


def _grid_systems(desc, speeds):
    out, keys = [], []
    for z in ZETAS:
        for f in FACTORS:
            d = desc.with_damping_ratio(z).with_asymmetry_factor(f)
            st = structure_matrices(d)
            for v in speeds:
                out.append(glider_system(d, v, structure=st))
                keys.append((z, f, v))
    return out, keys


def _grid_check(desc, speeds, re_abs=GRID_RE_ABS):
    floquet_mod = pytest.importorskip("linear_models.floquet")
    systems, keys = _grid_systems(desc, speeds)
    rh = hill_many(systems)
    rf = floquet_mod.floquet_many(systems)
    mh = np.array([r.max_real_exponent for r in rh])
    mf = np.array([r.max_real_exponent for r in rf])
    false_stable = [keys[i] for i in range(len(keys)) if mf[i] > VERDICT_MARGIN and rh[i].stable]
    assert not false_stable, f"robust Hill says stable where Floquet says unstable: {false_stable[:5]}"
    false_unstable = [keys[i] for i in range(len(keys)) if mf[i] < -VERDICT_MARGIN and not rh[i].stable]
    assert not false_unstable, f"robust Hill says unstable where Floquet says stable: {false_unstable[:5]}"
    dmax = float(np.max(np.abs(mh - mf)))
    print(f"\nHill(robust, L=2) vs Floquet over {len(keys)} points: max |dRe rho| = {dmax:.3e} 1/s")
    np.testing.assert_allclose(mh, mf, rtol=0, atol=re_abs, err_msg="max Re rho, Hill vs Floquet over the grid")


def test_grid_subset_vs_floquet(desc):
    # every 20th speed of the paper grid plus the first band
    speeds = np.concatenate([np.linspace(300.0, 2500.0, 400)[::20], np.linspace(300.0, 2500.0, 400)[176:184]])
    _grid_check(desc, speeds)


# Anisotropic tube of the speed targets (EI_z / EI_y): the case without a rotor-frame shortcut.
ANISO_Z = 0.95
# Fixed L = 2 on the anisotropic tube is not resolved (edge weights up to 0.2): its truncation
# error in max Re rho measured 1.27e-2 1/s over the grid; the verdicts must still all agree.
L2_ANISO_RE_ABS = 2e-2


@pytest.mark.slow
@pytest.mark.parametrize("stiffness_factor_z", [1.0, ANISO_Z])
def test_whole_paper_grid_vs_floquet(desc, stiffness_factor_z):
    _grid_check(desc.with_tube(stiffness_factor_z=stiffness_factor_z), np.linspace(300.0, 2500.0, 400),
                GRID_RE_ABS if stiffness_factor_z == 1.0 else L2_ANISO_RE_ABS)


# -- 6. truncation ------------------------------------------------------------------
def test_edge_weight_decreases_with_harmonics_mathieu():
    s = _mathieu(2.5, 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        ew = [float(np.max(hill(s, harmonics=L).edge_weight)) for L in (2, 4, 6, 8)]
    assert all(b < a for a, b in zip(ew, ew[1:])), f"edge weight must decrease with L: {ew}"


def test_edge_weight_decreases_with_harmonics_anisotropic_glider(desc):
    # anisotropic tube: the periodic eigenvectors have infinitely many harmonics
    d = desc.with_tube(stiffness_factor_z=1.3)
    s = glider_system(d, 1500.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # small L warns "increase harmonics"
        ew = [float(np.max(hill(s, harmonics=L).edge_weight)) for L in (1, 2, 3, 4, 5, 6)]
    assert all(b < a for a, b in zip(ew, ew[1:])), f"edge weight must decrease with L: {ew}"
    assert ew[-1] < EDGE_CONVERGED, f"L = 6 should resolve the anisotropic glider: {ew}"


def test_residual_eq35_small_for_glider(desc):
    for v in (700.0, 1297.0, 2200.0):
        r = hill(glider_system(desc, v))
        assert r.residual_eq35.offdiag_ratio < RESIDUAL_RATIO_MAX, f"{v} rpm: {r.residual_eq35}"
        assert r.residual_eq35.max_diag_deviation_per_s < RESIDUAL_DEV_MAX, f"{v} rpm: {r.residual_eq35}"


def test_residual_eq35_detects_poor_truncation():
    s = _mathieu(2.5, 1.0)
    with pytest.warns(RuntimeWarning, match="increase harmonics"):  # the edge-weight check agrees
        coarse = hill(s, harmonics=1).residual_eq35
    fine = hill(s, harmonics=10).residual_eq35
    assert fine.offdiag_ratio < MATHIEU_RESIDUAL_RATIO < coarse.offdiag_ratio, f"coarse {coarse}, fine {fine}"
