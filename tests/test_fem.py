"""Beam FE against closed-form Euler-Bernoulli frequencies; matrix properties; mesh convergence."""

import numpy as np
from scipy import linalg, optimize

from physical_description import default_description
from linear_models.convergence import converged_modes, mesh_convergence
from linear_models.fem import beam_element_matrices, modes_at_rest, structure_matrices
from linear_models.reduction import plane_modes

EI = 2.5e4  # N m^2, of the order of the glider tube
RHO_A = 1.8  # kg/m
# Hermite cubic elements converge as h^4 in frequency: mode n of a span with N elements
# is off by ~(n/N)^4 / 20 (measured 5e-6 for n = 3, N = 32); N = 64 gives < 4e-7.
CLOSED_FORM_RTOL = 1e-6
# Symmetry of assembled matrices: exact up to round-off of the sums.
SYM_RTOL = 1e-13
# Phi^T B Phi = diag(2 zeta omega): eigh round-off on a 10x10 pencil.
MODAL_DAMPING_ATOL_REL = 1e-10
# Frequency error ratio between meshes h and h/2 for an h^4 method: 16; accept 12-20
# (pre-asymptotic for the coarsest pair).
H4_RATIO_RANGE = (12.0, 20.0)
# Critical speeds at 8 vs 32 elements per span (frequency errors ~2e-5 at 8).
CRITICAL_MESH_RTOL = 1e-4
# Per-plane vs joint eigen-solve of the same pencil: round-off only.
SPLIT_RTOL = 1e-12
# Mass normalisation Phi^T M Phi = I: round-off (absolute SPLIT_RTOL) plus numpy's default
# relative part on the unit diagonal (formerly implicit).
MASS_NORM_RTOL = 1e-7
# Published root of tan(bl) = tanh(bl), 3.9266, is given to 4 decimals.
PUBLISHED_ROOT_ATOL = 1e-4


def _beam(spans_m, n_el, clamped_left=False):
    """Pinned supports at the ends of consecutive spans (translations fixed); returns omega, rad/s."""
    xs = [0.0]
    for l in spans_m:
        xs += list(xs[-1] + l * np.arange(1, n_el + 1) / n_el)
    n = len(xs)
    k, m = np.zeros((2 * n, 2 * n)), np.zeros((2 * n, 2 * n))
    for e in range(n - 1):
        ke, me = beam_element_matrices(xs[e + 1] - xs[e], EI, RHO_A)
        idx = slice(2 * e, 2 * e + 4)
        k[idx, idx] += ke
        m[idx, idx] += me
    fixed = {2 * (j * n_el) for j in range(len(spans_m) + 1)}
    if clamped_left:
        fixed.add(1)
    keep = [i for i in range(2 * n) if i not in fixed]
    lam = linalg.eigh(k[np.ix_(keep, keep)], m[np.ix_(keep, keep)], eigvals_only=True)
    return np.sqrt(lam)


def _root(f, a, b):
    return optimize.brentq(f, a, b, xtol=1e-15)


def test_simply_supported_beam():
    length = 1.5
    w = _beam([length], 64)[:3]
    ref = (np.arange(1, 4) * np.pi / length) ** 2 * np.sqrt(EI / RHO_A)
    np.testing.assert_allclose(w, ref,
                               rtol=CLOSED_FORM_RTOL, err_msg="simply supported beam, (n pi / L)^2 sqrt(EI/rhoA)")


def test_two_span_continuous_beam():
    l = 1.5
    w = _beam([l, l], 64)[:2]
    # mode 1: each span vibrates as a simply supported span (antisymmetric about the middle support);
    # mode 2: symmetric, the middle support acts as a clamp: clamped-pinned span, tan(bl) = tanh(bl)
    bl = _root(lambda x: np.tan(x) - np.tanh(x), 3.9, 3.95)
    assert abs(bl - 3.9266) < PUBLISHED_ROOT_ATOL
    ref = np.array([np.pi**2, bl**2]) / l**2 * np.sqrt(EI / RHO_A)
    np.testing.assert_allclose(w, ref, rtol=CLOSED_FORM_RTOL, err_msg="two equal spans: SS span, then clamped-pinned")


def test_clamped_pinned_beam():
    l = 2.0
    w = _beam([l], 64, clamped_left=True)[0]
    bl = _root(lambda x: np.tan(x) - np.tanh(x), 3.9, 3.95)
    np.testing.assert_allclose(w, bl**2 / l**2 * np.sqrt(EI / RHO_A), rtol=CLOSED_FORM_RTOL,
                               err_msg="clamped-pinned beam, beta L = 3.9266")


def test_structure_matrices_symmetric_positive_definite():
    for e in (1, 4):
        s = structure_matrices(default_description().with_tube(elements_per_span=e))
        for name in ("mass", "stiffness", "damping"):
            a = getattr(s, name)
            np.testing.assert_allclose(a, a.T, rtol=0, atol=SYM_RTOL * np.max(np.abs(a)),
                                       err_msg=f"{name} must be symmetric (mesh {e})")
            assert np.min(np.linalg.eigvalsh(a)) > 0.0, f"{name} must be positive definite (mesh {e})"
        assert s.mass.shape == ((10, 10) if e == 1 else (4 * 3 * e + 4 - 6,) * 2)


def test_modal_damping_diagonal():
    d = default_description()
    s = structure_matrices(d)
    lam, phi = linalg.eigh(s.stiffness, s.mass)
    bm = phi.T @ s.damping @ phi
    ref = np.diag(2 * d.damping.modal_damping_ratio * np.sqrt(lam))
    np.testing.assert_allclose(bm, ref, rtol=0, atol=MODAL_DAMPING_ATOL_REL * np.max(ref),
                               err_msg="Phi^T B Phi = diag(2 zeta omega_i)")


def test_plane_modes_match_joint_solve():
    d = default_description()
    pm = plane_modes(d)
    joint = modes_at_rest(d).natural_frequencies_hz
    np.testing.assert_allclose(np.sort(np.concatenate(pm.frequencies_hz)), joint, rtol=SPLIT_RTOL,
                               err_msg="per-plane modes are the joint modes split by plane")
    s = structure_matrices(d)
    for sh in pm.shapes:
        np.testing.assert_allclose(sh.T @ s.mass @ sh, np.eye(sh.shape[1]),
                                   rtol=MASS_NORM_RTOL, atol=SPLIT_RTOL, err_msg="mass normalisation")


def test_mesh_convergence_h4_and_converged_modes():
    t = mesh_convergence(default_description(), elements_per_span=(2, 4, 8, 32), n_modes=3, critical_modes=2)
    err = np.abs(t.relative_error[:, 0, :])
    for j in range(3):
        ratio = err[0, j] / err[1, j], err[1, j] / err[2, j]
        for q in ratio:
            assert H4_RATIO_RANGE[0] < q < H4_RATIO_RANGE[1], f"mode {j}: error ratio {q:.3g} is not h^4"
    # 1x critical speeds converge with the frequencies: at 8 elements per span the mode-1
    # frequency error is ~2e-5, so the critical speeds agree with 32 elements to < 1e-4
    np.testing.assert_allclose(t.forward_1x_rpm[2], t.forward_1x_rpm[3], rtol=CRITICAL_MESH_RTOL,
                               err_msg="forward 1x vs mesh")
    np.testing.assert_allclose(t.backward_1x_rpm[2], t.backward_1x_rpm[3], rtol=CRITICAL_MESH_RTOL,
                               err_msg="backward 1x vs mesh")
    assert converged_modes(default_description()) == 1
    assert converged_modes(default_description().with_tube(elements_per_span=4)) >= 3
    hook = mesh_convergence(default_description(), elements_per_span=(1,), n_modes=2, critical_modes=1,
                            band_edges=lambda d: [[1000.0, 1100.0 + d.tube.elements_per_span]])
    assert hook.band_edges == (((1000.0, 1101.0),),)
    assert hook.to_dict()["band_edges"] == [[[1000.0, 1101.0]]]
