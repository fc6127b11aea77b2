"""The compiled Hill kernels (``_rotorstab_hill``, csrc/rotorstab_hill.c) against independent evaluations.

* The log-derivative of the pole-free det S per root equals tr(S^{-1} S') of the dense S
  (``_s_matrix``, one LAPACK solve per root) plus the pole terms, and the numpy block
  recursion's value.
* The hyper-vectors and their spill equal those from the dense null vector of S
  (``_dense_null_couplings``, the path of any harmonics) and from the numpy recursion.
* A root's value alone equals its value in a batch, bit for bit (the serial and pooled
  maps are bit-identical because of it).
* Buffers of the wrong size or a speed index out of range raise a clear error instead of
  reading past an array.
* The map with the kernel equals the map without it (numpy recursion) to Newton tolerance
  where both chose the same L (to the truncation difference elsewhere), with the same bands.
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest

from linear_models.fem import structure_matrices
from linear_models.rotor import glider_system
from physical_description import default_description

tracking = importlib.import_module("linear_models.hill_tracking")
smap = importlib.import_module("linear_models.stability_map")

ANISO = 0.95
SPEEDS = np.linspace(300.0, 2500.0, 400)[::40]  # 10 speeds across the range
LS = (1, 2, 4, 6)
# Off-root exponents (each time-invariant eigenvalue + 0.3 1/s): the log-derivative is a
# sum of O(1e2) terms of either sign, evaluated by three orderings of the same exact
# formula; measured agreement <= 2e-10 relative, 1e-8 leaves margin for other BLAS builds.
LOG_DERIVATIVE_RTOL = 1e-8
# Unit hyper-vectors (entries <= 1) from the same null vector by three solves: measured
# <= 5e-12; the spill is a ratio of norms of such vectors.
VECTOR_ATOL = 1e-9
# The spill (a ratio of norms, ~1e-6..1e-1 here) carries ~1e-14 absolute round-off
# whatever its size (measured <= 1.2e-14): 1e-12 is far below the CERTIFY_RTOL (1e-9) it is
# compared with to call a vector exact.
SPILL_RTOL = 1e-8
SPILL_ATOL = 1e-12
# Map with vs without the kernel: where both chose the same L every root stops after a
# Newton step <= NEWTON_RTOL x max(Omega, |rho|) (<= 3e-7 1/s at 2500 rpm), the error left
# ~step^2 / gap far below (measured <= 5e-13 1/s). The L ladder follows each row's history
# (an edge weight within round-off of a threshold can send one path a rung up: measured on
# 3 % of the points), and two resolved truncations differ by ~weight^2 <= 3e-5 1/s (the
# RESOLVED_ABS_1_S of tests/test_map_grid.py).
MAP_ABS_1_S = 1e-7
RESOLVED_ABS_1_S = 3e-5
SAME_L_MIN_FRACTION = 0.9
# Band edges: bisected by both to the map's edge tolerance from the same grid bracket
# (measured: equal to 1e-12 rpm).
EDGE_ABS_RPM = 1e-6


def _kernel():
    k = tracking.compiled_kernel()
    assert k is not None, ("the compiled kernel _rotorstab_hill is not importable: install the package "
                           "(pip install .) on a machine with a C compiler")
    return k


def _family(speeds=SPEEDS):
    d = default_description().with_tube(stiffness_factor_z=ANISO).with_damping_ratio(0.005)
    st = structure_matrices(d)
    return tracking.CoefficientFamily.from_systems([glider_system(d, v, structure=st) for v in speeds])


def _roots(fam):
    lam, a, b, ab, vy, _ = tracking.modal_factors(fam)
    n2 = lam.shape[1]
    where = np.repeat(np.arange(fam.parameter_frequency.size), n2)
    rho = lam.ravel() + 0.3
    return where, rho, (lam[where], b[where], ab[where], vy[where])


def _kernel_log_derivative(fam, where, lam, ab, rho, L):
    _kernel()
    return tracking.compiled_log_derivative(tracking.kernel_inputs(fam, where, lam, ab), np.arange(rho.size), rho, L)


def _phase_aligned(u_ref, u):
    """u_ref with each vector's phase turned onto u's: at a root to round-off S w = 1 fixes w's
    direction, not its phase (that of the residual); certificate and edge weights do not depend on it."""
    c = np.sum(np.conj(u_ref) * u, axis=(1, 2))
    return u_ref * (c / np.abs(c))[:, None, None]


@pytest.mark.parametrize("L", LS)
def test_log_derivative_equals_the_dense_trace_and_the_numpy_recursion(L):
    fam = _family()
    where, rho, (lam, _, ab, _) = _roots(fam)
    got = _kernel_log_derivative(fam, where, lam, ab, rho, L)
    sm, dsm, _, _, pole_sum = tracking._s_matrix(fam, where, lam, ab, rho, L)
    dense = tracking._batched_trace_solve(sm, dsm) + pole_sum
    np.testing.assert_allclose(got, dense, rtol=LOG_DERIVATIVE_RTOL, atol=0,
                               err_msg=f"L = {L}: compiled recursion vs tr(S^-1 S') of the dense S")
    rec, _ = tracking.tridiagonal_log_derivative(fam, where, lam, ab, rho, L)
    np.testing.assert_allclose(got, rec, rtol=LOG_DERIVATIVE_RTOL, atol=0,
                               err_msg=f"L = {L}: compiled vs numpy block recursion")


@pytest.mark.parametrize("L", LS)
def test_hyper_vectors_equal_the_dense_null_vector_and_the_numpy_recursion(L, monkeypatch):
    fam = _family()
    (row,) = tracking.hill_sweep([fam], harmonics=L)
    lam_s, _, b_s, ab_s, vy_s, _ = tracking.modal_factors(fam)
    n2 = lam_s.shape[1]
    where = np.repeat(np.arange(fam.parameter_frequency.size), n2)
    # the hyper-vectors are taken at Newton-converged roots (S singular to ~1e-12): the
    # dense Hill roots polished by Newton, as the sweep does; not at the dense roots
    # themselves, whose ~1e-8 error leaves a non-null part that each solve amplifies differently
    rho, conv = tracking._newton(fam, where, lam_s[where], ab_s[where], row.exponents.ravel(), L)
    assert conv.mean() > 0.9, conv.mean()
    where, rho = where[conv], rho[conv]
    args = (fam, where, lam_s[where], b_s[where], ab_s[where], vy_s[where], rho, L)
    _kernel()
    u_k, spill_k = tracking.hyper_vectors(*args)
    monkeypatch.setattr(tracking, "_KERNEL", None)
    u_np, spill_np = tracking.hyper_vectors(*args)
    monkeypatch.setattr(tracking, "_tridiagonal_null_couplings", tracking._dense_null_couplings)
    u_d, spill_d = tracking.hyper_vectors(*args)
    for name, u, spill in (("dense null vector", u_d, spill_d), ("numpy recursion", u_np, spill_np)):
        np.testing.assert_allclose(u_k, _phase_aligned(u, u_k), rtol=0, atol=VECTOR_ATOL,
                                   err_msg=f"L = {L}: hyper-vectors, kernel vs {name}")
        np.testing.assert_allclose(spill_k, spill, rtol=SPILL_RTOL, atol=SPILL_ATOL,
                                   err_msg=f"L = {L}: spill, kernel vs {name}")


def test_a_roots_value_does_not_depend_on_its_batch():
    fam = _family()
    where, rho, (lam, b, ab, vy) = _roots(fam)
    L = 4
    together = _kernel_log_derivative(fam, where, lam, ab, rho, L)
    alone = np.array([_kernel_log_derivative(fam, where[k:k + 1], lam[k:k + 1], ab[k:k + 1], rho[k:k + 1], L)[0]
                      for k in range(rho.size)])
    np.testing.assert_array_equal(alone, together, err_msg="log-derivative: one root alone vs in a batch")
    u, spill = tracking.hyper_vectors(fam, where, lam, b, ab, vy, rho, L)
    for k in range(0, rho.size, 7):
        u1, s1 = tracking.hyper_vectors(fam, where[k:k + 1], lam[k:k + 1], b[k:k + 1], ab[k:k + 1], vy[k:k + 1],
                                         rho[k:k + 1], L)
        np.testing.assert_array_equal(u1[0], u[k], err_msg=f"hyper-vector of root {k}: alone vs in a batch")
        assert s1[0] == spill[k], (k, s1[0], spill[k])


def _synthetic_family(n, support, speeds=4, seed=3):
    """A random stable n-DOF family whose k = 1 coefficients act on ``support`` (p = its size)."""
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, n))
    p = len(support)

    def coefficient():
        return 0.1 * (rng.normal(size=(speeds, 1, p, p)) + 1j * rng.normal(size=(speeds, 1, p, p)))

    return tracking.CoefficientFamily(np.linspace(0.7, 1.3, speeds), np.tile(np.eye(n), (speeds, 1, 1)),
                                      np.tile(0.02 * np.eye(n), (speeds, 1, 1)),
                                      np.tile(a @ a.T + n * np.eye(n), (speeds, 1, 1)), (1,), coefficient(),
                                      coefficient(), coefficient(), np.array(support))


@pytest.mark.parametrize("n, support", [(3, [1]), (3, [0, 1, 2]), (5, [0, 1, 3, 4])])
def test_any_number_of_coupled_dofs(n, support, monkeypatch):
    """p = 1, 3, 4 (the glider has p = 2, whose 2 x 2 inverse is closed-form): Gauss-Jordan path."""
    fam = _synthetic_family(n, support)
    where, rho, (lam, b, ab, vy) = _roots(fam)
    rho = rho + 0.01j  # off the poles, off the roots
    for L in (1, 3):
        got = _kernel_log_derivative(fam, where, lam, ab, rho, L)
        sm, dsm, _, _, pole_sum = tracking._s_matrix(fam, where, lam, ab, rho, L)
        np.testing.assert_allclose(got, tracking._batched_trace_solve(sm, dsm) + pole_sum, rtol=LOG_DERIVATIVE_RTOL,
                                   err_msg=f"p = {len(support)}, L = {L}: compiled vs dense S")
        args = (fam, where, lam, b, ab, vy, rho, L)
        u_k, s_k = tracking.hyper_vectors(*args)
        monkeypatch.setattr(tracking, "_KERNEL", None)
        u_n, s_n = tracking.hyper_vectors(*args)
        monkeypatch.undo()
        np.testing.assert_allclose(u_k, _phase_aligned(u_n, u_k), rtol=0, atol=VECTOR_ATOL,
                                   err_msg=f"p = {len(support)}, L = {L}: hyper-vectors, compiled vs numpy")
        np.testing.assert_allclose(s_k, s_n, rtol=SPILL_RTOL, atol=SPILL_ATOL,
                                   err_msg=f"p = {len(support)}, L = {L}: spill, compiled vs numpy")


def test_a_root_on_a_pole_is_reported_not_finite():
    """Exactly on a pole lambda_k (or a singular pivot) the value is not finite, as in numpy: a failed root."""
    fam = _family(SPEEDS[:2])
    where, rho, (lam, b, ab, vy) = _roots(fam)
    rho = lam[np.arange(rho.size), np.arange(rho.size) % lam.shape[1]].copy()  # s_L = rho = lambda_k
    L = 2
    assert not np.any(np.isfinite(_kernel_log_derivative(fam, where, lam, ab, rho, L)))
    u, _ = tracking.hyper_vectors(fam, where, lam, b, ab, vy, rho, L)
    assert not np.any(np.all(np.isfinite(u), axis=(1, 2)))
    _, conv = tracking._newton(fam, where, lam, ab, rho, L)
    assert not conv.any(), "a root seeded on a pole must not be reported converged"


def test_real_modal_factors_are_accepted(monkeypatch):
    """An overdamped mean system has real eigenvalues (float64 from eig): same roots with and without the kernel."""
    n, speeds = 2, 3
    fam = tracking.CoefficientFamily(
        np.array([50.0, 60.0, 70.0]), np.tile(np.eye(n), (speeds, 1, 1)), np.tile(np.diag([10.0, 12.0]), (speeds, 1, 1)),
        np.tile(np.diag([1.0, 2.0]), (speeds, 1, 1)), (1,), np.zeros((speeds, 1, n, n), complex),
        np.zeros((speeds, 1, n, n), complex), np.tile(0.05 * np.array([[1, 0.3], [0.2, -1]], complex),
                                                      (speeds, 1, 1, 1)), np.arange(n))
    assert tracking.modal_factors(fam)[0].dtype == float
    _kernel()
    with_k = tracking.tracked_exponents(fam, 2)
    monkeypatch.setattr(tracking, "_KERNEL", None)
    without = tracking.tracked_exponents(fam, 2)
    np.testing.assert_array_equal(with_k.certified, without.certified, err_msg="certified, overdamped")
    assert with_k.certified.all()
    np.testing.assert_allclose(np.sort_complex(with_k.exponents), np.sort_complex(without.exponents), rtol=1e-9,
                               err_msg="overdamped exponents with vs without the kernel")


def test_wrong_sizes_and_indices_raise_instead_of_reading_past_an_array():
    k = _kernel()
    fam = _family(SPEEDS[:2])
    where, rho, (lam, _, ab, _) = _roots(fam)
    kin = list(tracking.kernel_inputs(fam, where, lam, ab))
    m, p = lam.shape[1], fam.support.size
    out = np.empty(rho.size, dtype=complex)
    idx = np.arange(rho.size, dtype=np.int64)
    with pytest.raises(ValueError, match="ab has"):
        k.log_derivative(rho, idx, kin[0], kin[1], kin[2][:-1], *kin[3:], out, 2, m, p)
    with pytest.raises(ValueError, match="out has"):
        k.log_derivative(rho, idx, *kin, out[:-1], 2, m, p)
    bad = idx.copy()
    bad[3] = rho.size
    with pytest.raises(IndexError, match=r"where\[3\]"):
        k.log_derivative(rho, bad, *kin, out, 2, m, p)
    for bad_dims in ((0, m, p), (1 << 28, m, p), (2, m, 1 << 30), (2, 1 << 30, p)):  # sizes that would overflow
        with pytest.raises(ValueError, match="outside"):
            k.log_derivative(rho, idx, *kin, out, *bad_dims)
    with pytest.raises(TypeError, match="where has format"):
        k.log_derivative(rho, idx.astype(float), *kin, out, 2, m, p)
    with pytest.raises(TypeError, match="rho has format"):
        k.log_derivative(rho.view(float), idx, *kin, out, 2, m, p)
    with pytest.raises(TypeError, match="C-contiguous"):
        k.log_derivative(np.repeat(rho, 2)[::2], idx, *kin, out, 2, m, p)
    ro = np.empty_like(out)
    ro.flags.writeable = False
    with pytest.raises(TypeError, match="writable"):
        k.log_derivative(rho, idx, *kin, ro, 2, m, p)
    n2 = 2 * fam.n_dof
    bvec, vy = np.zeros((rho.size, m, p), complex), np.zeros((rho.size, m, n2 // 2), complex)
    with pytest.raises(ValueError, match="u has"):  # L = 2 needs 5 blocks per root
        k.hyper_vectors(rho, idx, *kin[:3], bvec, vy, *kin[3:], np.empty((rho.size, 4, n2), complex),
                        np.empty(rho.size), 2, m, p, n2 // 2)
    k.hyper_vectors(rho, idx, *kin[:3], bvec, vy, *kin[3:], np.empty((rho.size, 5, n2), complex),
                    np.empty(rho.size), 2, m, p, n2 // 2)  # the right sizes pass


def test_the_map_with_and_without_the_kernel_agree(monkeypatch):
    d = default_description().with_tube(stiffness_factor_z=ANISO)
    sp = np.linspace(300.0, 2500.0, 120)
    grid = ((0.005, 0.02), (1.0, 2.0), sp)
    _kernel()
    with_k = smap.stability_map(d, *grid)
    monkeypatch.setattr(tracking, "_KERNEL", None)
    without = smap.stability_map(d, *grid)
    same = with_k.harmonics_used == without.harmonics_used
    assert same.mean() >= SAME_L_MIN_FRACTION, same.mean()
    np.testing.assert_allclose(with_k.max_real_exponent[same], without.max_real_exponent[same], rtol=0,
                               atol=MAP_ABS_1_S, err_msg="max Re rho with vs without the compiled kernel, same L")
    np.testing.assert_allclose(with_k.max_real_exponent, without.max_real_exponent, rtol=0, atol=RESOLVED_ABS_1_S,
                               err_msg="max Re rho with vs without the compiled kernel, any L")
    cells = [(iz, ia) for iz in range(len(grid[0])) for ia in range(len(grid[1]))]
    assert any(with_k.unstable_bands_rpm[iz][ia] for iz, ia in cells), "the grid must contain a band"
    for iz, ia in cells:
        rk, rn = with_k.unstable_bands_rpm[iz][ia], without.unstable_bands_rpm[iz][ia]
        assert len(rk) == len(rn), (rk, rn)
        np.testing.assert_allclose(np.array(rk, dtype=float).reshape(-1, 2), np.array(rn, dtype=float).reshape(-1, 2),
                                   rtol=0, atol=EDGE_ABS_RPM, err_msg="band edges with vs without the kernel")


def test_a_stale_or_missing_kernel_is_not_used(monkeypatch):
    """A build of another ABI warns and falls back to numpy; no build at all falls back silently."""
    import sys
    import types

    fake = types.ModuleType("_rotorstab_hill")
    fake.ABI = tracking.KERNEL_ABI + 1
    monkeypatch.setitem(sys.modules, "_rotorstab_hill", fake)
    with pytest.warns(RuntimeWarning, match="stale build"):
        assert tracking.load_kernel() is None
    monkeypatch.setitem(sys.modules, "_rotorstab_hill", None)  # makes the import raise ImportError
    assert tracking.load_kernel() is None
    monkeypatch.delitem(sys.modules, "_rotorstab_hill")
    assert tracking.load_kernel() is not None, "the installed kernel loads again"



class _Called(Exception):
    """Raised by the stand-in kernel: the solve called the kernel it was given."""


class _StandInKernel:
    def hyper_vectors(self, *args):
        raise _Called


def test_use_kernel_switches_the_path_and_restores_it():
    """Inside ``use_kernel(k)`` the solve calls ``k`` (``None``: the numpy recursion, the same
    hyper-vectors); the loaded kernel is back after the block, also when the block raises."""
    kernel = _kernel()
    fam = _family(SPEEDS[:2])
    where, rho, (lam, b, ab, vy) = _roots(fam)
    args = (fam, where, lam, b, ab, vy, rho, 2)
    u_c, s_c = tracking.hyper_vectors(*args)
    with tracking.use_kernel(None):
        assert tracking.compiled_kernel() is None
        u_n, s_n = tracking.hyper_vectors(*args)
    assert tracking.compiled_kernel() is kernel
    np.testing.assert_allclose(u_c, _phase_aligned(u_n, u_c), rtol=0, atol=VECTOR_ATOL,
                               err_msg="hyper-vectors: loaded kernel vs numpy recursion under use_kernel(None)")
    with pytest.raises(_Called):
        with tracking.use_kernel(_StandInKernel()):
            tracking.hyper_vectors(*args)
    assert tracking.compiled_kernel() is kernel, "restored after an exception"
