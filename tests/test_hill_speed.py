"""The fast linear paths against independent references.

References: the dense robust Hill solve (companion matrix, a different formulation from
the reduced Schur-complement Newton solve), the exact rotor-frame exponents of the
isotropic tube (linear_models.rotating_frame), the batched Magnus Floquet integrator, and
the serial run (for the executor paths, which must be bit-identical to it).
"""

from __future__ import annotations

import importlib
import multiprocessing
import warnings
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from linear_models.fem import structure_matrices
from linear_models.rotating_frame import exact_unstable_bands, rotating_frame_exponents
from linear_models.rotor import glider_system
from physical_description import default_description

hill_mod = importlib.import_module("linear_models.hill")
tracking = importlib.import_module("linear_models.hill_tracking")
smap = importlib.import_module("linear_models.stability_map")
fine_mesh = importlib.import_module("linear_models.fine_mesh")
convergence = importlib.import_module("linear_models.convergence")

# Same truncation L, two solvers (dense eig of the companion matrix vs Newton on the
# reduced determinant): both are accurate to round-off of the larger problem (~1e-13 of
# |rho| ~ 3e3 1/s, so ~1e-9 1/s); 1e-7 1/s leaves margin for ill-conditioned roots.
SAME_L_ABS = 1e-7
# Different truncations L (each with every edge weight <= EDGE_RESOLVED_TOL = 1e-2): the
# truncation error of Re rho is ~weight^2 times the coupling scale; measured <= 9e-6 1/s
# over the anisotropic map against hill_auto, so 3e-5 1/s.
TRUNCATION_ABS = 3e-5
# Isotropic tube: Hill is exact at L >= 1 and the rotor-frame solution is exact; both are
# round-off of 20x20 .. 100x100 eigenproblems (~1e-12 1/s measured); bound 1e-9 1/s.
EXACT_ABS = 1e-9
# Anisotropic stiffness of the brief's test case (EI_z / EI_y).
ANISO = 0.95
# Fine mesh by modal reduction vs the exact rotor frame on the same 16-element mesh:
# within the reported error estimate (the estimate bounds the modal error, module doc).
# Band edges of the convergence table vs an independent exact scan: both refined to
# 0.01 rpm, so they agree within two tolerances.
EDGE_AGREE_RPM = 0.02
# Affine interpolation of the glider coefficients vs building the system: two-point linear
# interpolation of exactly affine data, round-off ~1e-15 of the coefficient scale.
AFFINE_RTOL = 1e-12
# Tracked sweep over the default anisotropic row: at least this fraction must be tracked
# (measured 99 %), otherwise the tracking has silently become a dense solve.
MIN_TRACKED_FRACTION = 0.9


@pytest.fixture(scope="module")
def aniso():
    return default_description().with_tube(stiffness_factor_z=ANISO)


def _row_family(desc, speeds):
    st = structure_matrices(desc)
    return tracking.CoefficientFamily.from_systems([glider_system(desc, v, structure=st) for v in speeds])


@pytest.mark.parametrize("speed_rpm", [500.0, 1125.0, 1283.0, 2200.0])
def test_reduced_newton_equals_dense_hill_same_truncation(aniso, speed_rpm):
    s = glider_system(aniso, speed_rpm)
    dense = hill_mod.hill(s, harmonics=4, fast_path=False)
    fam = tracking.CoefficientFamily.from_systems([s])
    tr = tracking.tracked_exponents(fam, 4, seeds=dense.exponents[None, :])
    assert tr.certified[0], f"{speed_rpm} rpm: the dense exponents must certify as seeds"
    got = np.sort_complex(tr.exponents[0])
    # every tracked root is a hyper-eigenvalue of the same truncated problem
    dist = np.min(np.abs(got[:, None] - dense.hyper_eigenvalues[None, :]), axis=1)
    np.testing.assert_allclose(dist, 0.0, atol=SAME_L_ABS, err_msg=f"roots vs dense hyper-eigenvalues, {speed_rpm} rpm")
    np.testing.assert_allclose(tr.max_real_exponent[0], dense.max_real_exponent, rtol=0, atol=SAME_L_ABS,
                               err_msg=f"max Re rho, reduced vs dense, {speed_rpm} rpm")


def test_affine_family_equals_built_systems(aniso):
    speeds = np.array([300.0, 777.0, 1299.0, 2500.0])
    st = structure_matrices(aniso)
    known = [300.0, 2500.0, 1400.0]
    fam = tracking.CoefficientFamily.affine([glider_system(aniso, v, structure=st) for v in known], known, speeds)
    ref = _row_family(aniso, speeds)
    for k in ("parameter_frequency", "mass0", "damping0", "stiffness0", "mass_k", "damping_k"):
        np.testing.assert_allclose(getattr(fam, k), getattr(ref, k), rtol=AFFINE_RTOL,
                                   atol=AFFINE_RTOL * np.max(np.abs(getattr(ref, k))),
                                   err_msg=f"affine interpolation of {k}")


def test_affine_family_rejects_speed_dependent_model(aniso):
    known = [300.0, 2500.0, 1400.0]
    # damping ratio quadratic in the speed: not affine, the interpolation must refuse
    systems = [glider_system(aniso.with_damping_ratio(0.01 + (v / 1e4) ** 2), v) for v in known]
    assert tracking.CoefficientFamily.affine(systems, known, np.array([500.0])) is None


def test_isotropic_sweep_equals_exact_rotor_frame():
    d = default_description()
    speeds = np.linspace(300.0, 2500.0, 120)
    (row,) = tracking.hill_sweep([_row_family(d, speeds)])
    exact = np.array([rotating_frame_exponents(d, v).max_real_exponent for v in speeds])
    np.testing.assert_allclose(row.max_real_exponent, exact, rtol=0, atol=EXACT_ABS,
                               err_msg="tracked sweep vs exact rotor frame, isotropic tube")
    assert row.tracked.mean() >= MIN_TRACKED_FRACTION, f"tracked fraction {row.tracked.mean():.2f}"


def test_anisotropic_sweep_vs_dense_and_floquet(aniso):
    floquet_mod = pytest.importorskip("linear_models.floquet")
    speeds = np.linspace(1200.0, 1400.0, 60)
    fam = _row_family(aniso, speeds)
    (row,) = tracking.hill_sweep([fam])
    assert row.tracked.mean() >= MIN_TRACKED_FRACTION, f"tracked fraction {row.tracked.mean():.2f}"
    pick = np.arange(0, len(speeds), 7)
    ref = np.array([hill_mod.hill_auto(fam.system(i), diagnostics=False).max_real_exponent for i in pick])
    np.testing.assert_allclose(row.max_real_exponent[pick], ref, rtol=0, atol=TRUNCATION_ABS,
                               err_msg="tracked sweep vs dense hill_auto")
    fl = floquet_mod.floquet_many([fam.system(i) for i in pick])
    np.testing.assert_allclose(row.max_real_exponent[pick], [f.max_real_exponent for f in fl], rtol=0,
                               atol=TRUNCATION_ABS, err_msg="tracked sweep vs Floquet")
    assert np.all((row.max_real_exponent[pick] > 0) == (np.array([f.max_real_exponent for f in fl]) > 0))
    assert np.all(row.harmonics >= 1) and np.all(np.isin(row.harmonics, hill_mod.HARMONICS_LADDER))


def test_hill_auto_resolves_and_reports_l(aniso):
    r = hill_mod.hill_auto(glider_system(aniso, 1500.0))
    assert np.max(r.edge_weight) <= hill_mod.EDGE_RESOLVED_TOL
    assert r.harmonics > 1, "the anisotropic tube is not resolved at L = 1"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # the unresolved L says "increase harmonics"
        lower = hill_mod.hill(glider_system(aniso, 1500.0), harmonics=hill_mod.HARMONICS_LADDER[
            hill_mod.HARMONICS_LADDER.index(r.harmonics) - 1])
    assert np.max(lower.edge_weight) > hill_mod.EDGE_RESOLVED_TOL, "hill_auto must pick the smallest resolved L"
    with pytest.raises(hill_mod.HillError, match="ladder"):
        hill_mod.hill_auto(glider_system(aniso, 1500.0), ladder=(3, 2))


def test_map_reports_harmonics_and_has_no_warnings(aniso, recwarn):
    sp = np.linspace(1250.0, 1320.0, 30)
    m = smap.stability_map(aniso, [0.02], [1.0], sp)
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)], [str(w.message) for w in recwarn]
    assert m.harmonics is None and m.harmonics_used.shape == m.max_real_exponent.shape
    assert np.all(m.harmonics_used >= 1)
    d = m.to_dict()
    assert d["tracked_points"] == int(m.tracked.sum()) and len(d["harmonics_used"][0][0]) == len(sp)
    assert len(m.unstable_bands_rpm[0][0]) == 1


def test_map_executor_is_bit_identical_to_serial(aniso):
    sp = np.linspace(1260.0, 1310.0, 12)
    args = (aniso, [0.02, 0.05], [0.5, 1.0], sp)
    serial = smap.stability_map(*args)
    with ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("spawn")) as ex:
        par = smap.stability_map(*args, executor=ex)
    np.testing.assert_array_equal(par.max_real_exponent, serial.max_real_exponent,
                                  err_msg="map through an executor vs serial")
    assert par.unstable_bands_rpm == serial.unstable_bands_rpm
    np.testing.assert_array_equal(par.harmonics_used, serial.harmonics_used, err_msg="L per point")
    with pytest.raises(smap.MapError, match="executor"):
        smap.stability_map(*args, executor=2)


def test_hill_many_executor_is_bit_identical_to_serial():
    d = default_description()
    systems = [glider_system(d, v) for v in np.linspace(1200.0, 1400.0, 2 * hill_mod._CHUNK + 5)]
    serial = hill_mod.hill_many(systems, diagnostics=False)
    with ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("spawn")) as ex:
        par = hill_mod.hill_many(systems, diagnostics=False, executor=ex)
    np.testing.assert_array_equal([r.max_real_exponent for r in par], [r.max_real_exponent for r in serial],
                                  err_msg="hill_many through an executor vs serial")
    with pytest.raises(hill_mod.HillError, match="executor"):
        hill_mod.hill_many(systems[:1], executor="pool")


@pytest.mark.parametrize("speed_rpm", [1125.0, 1299.0])
def test_fine_mesh_reduction_vs_exact(speed_rpm):
    d = default_description().with_tube(elements_per_span=16)
    r = fine_mesh.leading_exponent(d, speed_rpm)
    exact = rotating_frame_exponents(d, speed_rpm).max_real_exponent
    assert r.full_n_dof == 190 and r.modes_per_plane < 95
    assert abs(r.max_real_exponent - exact) <= r.error_estimate_per_s, (r.max_real_exponent, exact,
                                                                        r.error_estimate_per_s)
    assert r.error_estimate_per_s <= fine_mesh.DEFAULT_ABS_TOL_PER_S
    with pytest.raises(fine_mesh.FineMeshError):
        fine_mesh.leading_exponent(d, speed_rpm, abs_tol_per_s=0.0)


def test_band_edge_hook_vs_exact_scan():
    d = default_description()
    hook = convergence.band_edge_hook(d)
    for e in (1, 2):
        de = d.with_tube(elements_per_span=e)
        got = hook(de)
        ref = exact_unstable_bands(de, 1250.0, 1350.0, step_rpm=1.0)
        assert len(got) == len(ref) == 1
        np.testing.assert_allclose(got[0], ref[0], rtol=0, atol=EDGE_AGREE_RPM,
                                   err_msg=f"band edges, {e} elements per span")


def test_no_import_cycle_between_campbell_and_convergence():
    import ast
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "linear_models"
    tree = ast.parse((root / "campbell.py").read_text())
    names = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    assert "convergence" not in names, "campbell must not import convergence (cycle)"


def test_map_time_invariant_row_and_invalid_speed():
    """f_dJ = 0 makes the system time invariant (no reduced solve): max Re of the constant state matrix."""
    d = default_description()
    sp = [0.5, 900.0, 1300.0]
    m = smap.stability_map(d, [0.02], [0.0], sp)
    assert np.isnan(m.max_real_exponent[0, 0, 0]) and "speed_rpm" in m.failures[0].message
    for k, v in enumerate(sp[1:], start=1):
        s = glider_system(d.with_asymmetry_factor(0.0), v)
        n = s.n_dof
        a = np.zeros((2 * n, 2 * n))
        a[:n, n:] = np.eye(n)
        a[n:] = -np.linalg.solve(s.mass[0].real, np.hstack([s.stiffness[0].real, s.damping[0].real]))
        np.testing.assert_allclose(m.max_real_exponent[0, 0, k], np.max(np.linalg.eigvals(a).real), rtol=0,
                                   atol=EXACT_ABS, err_msg=f"time-invariant row at {v} rpm")
