"""Whole-grid proofs of the tracked stability map against Floquet (slow), and its batched helpers.

The slow tests run the paper's 3 x 4 x 400 map (robust Hill, L per point, edges refined)
for the anisotropic tube (EI_z / EI_y = 0.95, the case that counts) and the isotropic
default, and check every one of the 4800 points against the Floquet monodromy of the same
system (an independent method: time integration, no truncation in harmonics).
"""

from __future__ import annotations

import importlib
import warnings

import numpy as np
import pytest

from linear_models.fem import structure_matrices
from linear_models.rotor import glider_system, parameter_period_s
from linear_models.stability import MARGINAL_TOL, unstable_margin
from physical_description import default_description

hill_mod = importlib.import_module("linear_models.hill")
tracking = importlib.import_module("linear_models.hill_tracking")
smap = importlib.import_module("linear_models.stability_map")
origin = importlib.import_module("linear_models.band_origin")

ZETAS = (0.005, 0.02, 0.05)
FACTORS = (0.1, 0.5, 1.0, 2.0)
SPEEDS = np.linspace(300.0, 2500.0, 400)
ANISO = 0.95
# Map vs Floquet at every grid point: the map's truncation error at edge weight <= 1e-2 of
# every decisive exponent is ~10 1/s x weight^2 <= 1e-3 1/s (hill_tracking module doc);
# measured max over the whole grid 8.2e-6 1/s (anisotropic, bench_map.py, this change),
# so 1e-4 1/s keeps a margin and is still far below any decision (bands are ~0.1 1/s high).
GRID_ABS_1_S = 1e-4
# Hill at L per point vs hill_auto at the same speed (both pick the smallest resolved L from
# the same ladder; different seeds, same truncated roots to Newton tolerance ~1e-9 1/s), or
# at a different resolved L: truncation ~weight^2, measured <= 9e-6 1/s (test_hill_speed).
RESOLVED_ABS_1_S = 3e-5
# Band edges of the batched refinement vs the closed-form root: both within the refinement
# tolerance of the true edge.
EDGE_TOL_RPM = 0.05
# The batched peak search vs Brent on the same resolved function: Re rho is flat at the peak
# (quadratic), so the peak values agree far better than the peak speeds; both searches stop
# at PEAK_XTOL_RPM, and the peak value changes by ~curvature x (0.01 rpm)^2 < 1e-6 1/s.
PEAK_RPM_AGREE = 0.05
PEAK_VALUE_ABS_1_S = 1e-6


def _grid_floquet(desc):
    from linear_models.floquet import floquet_many

    systems = []
    for z in ZETAS:
        for f in FACTORS:
            d = desc.with_damping_ratio(z).with_asymmetry_factor(f)
            st = structure_matrices(d)
            systems += [glider_system(d, v, structure=st) for v in SPEEDS]
    return np.array([r.max_real_exponent for r in floquet_many(systems)]).reshape(len(ZETAS), len(FACTORS), -1)


@pytest.mark.slow
@pytest.mark.parametrize("stiffness_factor_z", [ANISO, 1.0])
def test_whole_grid_no_false_stable_against_floquet(stiffness_factor_z, recwarn):
    desc = default_description().with_tube(stiffness_factor_z=stiffness_factor_z)
    m = smap.stability_map(desc, ZETAS, FACTORS, SPEEDS)
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)], [str(w.message) for w in recwarn]
    fl = _grid_floquet(desc)
    np.testing.assert_allclose(m.max_real_exponent, fl, rtol=0, atol=GRID_ABS_1_S,
                               err_msg=f"map vs Floquet over the whole grid, EI_z/EI_y = {stiffness_factor_z}")
    unstable_fl = unstable_margin(fl, parameter_period_s(SPEEDS)) > 0
    unstable_map = unstable_margin(m.max_real_exponent, parameter_period_s(SPEEDS)) > 0
    false_stable = unstable_fl & ~unstable_map
    assert not false_stable.any(), f"{int(false_stable.sum())} points unstable by Floquet, stable on the map"
    false_unstable = (fl < -GRID_ABS_1_S) & unstable_map  # clearly stable by Floquet, unstable on the map
    assert not false_unstable.any(), f"{int(false_unstable.sum())} points stable by Floquet, unstable on the map"
    assert unstable_fl.any(), "the grid must contain unstable points for the proof to mean anything"
    assert np.all(np.isin(m.harmonics_used, hill_mod.HARMONICS_LADDER))


def test_conjugate_halving_splits_generic_speeds_only():
    d = default_description().with_tube(stiffness_factor_z=ANISO)
    fam = tracking.CoefficientFamily.from_systems([glider_system(d, 700.0), glider_system(d, 1284.0)])
    dense = [hill_mod.hill_auto(fam.system(i), diagnostics=False) for i in range(2)]
    seeds = np.array([r.exponents for r in dense])
    solve, partner = tracking._conjugate_pairs(seeds, fam.parameter_frequency)
    assert solve[0].sum() == seeds.shape[1] // 2, "700 rpm: a generic speed is solved by halves"
    # inside the band the leading pair is self-conjugate (Im rho = Omega_P / 2): solved whole
    assert solve[1].all()
    om = fam.parameter_frequency[0]
    q = np.nonzero(~solve[0])[0]
    d_conj = seeds[0, q] - np.conj(seeds[0, partner[0, q]])
    np.testing.assert_allclose(np.abs(d_conj - 1j * om * np.rint(d_conj.imag / om)), 0.0, atol=1e-6,
                               err_msg="each unsolved class is the conjugate of its partner (mod i Omega)")
    tr = tracking.tracked_exponents(fam, max(r.harmonics for r in dense), seeds=seeds)
    assert tr.certified.all()
    np.testing.assert_allclose(tr.max_real_exponent, [r.max_real_exponent for r in dense], rtol=0,
                               atol=RESOLVED_ABS_1_S, err_msg="halved tracked solve vs dense hill_auto")


def test_batched_edges_match_closed_form_roots():
    """Margins of two rows given in closed form: the bracket refinement finds their roots."""
    sp = np.linspace(1000.0, 1100.0, 21)
    roots = {0: (1012.34, 1071.0), 1: (1049.99, 1050.2 + 40.0)}

    def g(r, rpm):  # > 0 between the two roots of row r, smooth, curved
        lo, hi = roots[r]
        return 1e-3 * (rpm - lo) * (hi - rpm) * (1.0 + 0.01 * (rpm - 1000.0))

    def margins(points):
        return np.array([g(r, v) for r, v in points])

    # values whose margins are g (invert unstable_margin: margin = value * T_P - MARGINAL_TOL)
    rows = [(sp, (np.array([g(r, v) for v in sp]) + MARGINAL_TOL) / parameter_period_s(sp))
            for r in (0, 1)]
    got = smap._bands_many(rows, margins, EDGE_TOL_RPM)
    for r in (0, 1):
        (band,) = got[r]
        np.testing.assert_allclose(band, roots[r], rtol=0, atol=EDGE_TOL_RPM, err_msg=f"row {r} band edges")


def test_resolve_many_and_near_grid_values_vs_hill_auto():
    d = default_description().with_tube(stiffness_factor_z=ANISO)
    sp = np.linspace(1200.0, 1360.0, 33)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        m = smap.stability_map(d, [0.02], [1.0, 2.0], sp)
    pts = [(0, ia, v) for ia in (0, 1) for v in (1203.1, 1266.6, 1284.0, 1301.7, 1357.2)]
    got = smap.max_real_exponents_near(d, m, pts)
    ref = [hill_mod.hill_auto(glider_system(d.with_damping_ratio(0.02).with_asymmetry_factor((1.0, 2.0)[ia]), v),
                              diagnostics=False).max_real_exponent for _, ia, v in pts]
    np.testing.assert_allclose(got, ref, rtol=0, atol=RESOLVED_ABS_1_S,
                               err_msg="max Re rho near the grid (tracked from it) vs dense hill_auto")
    fam = tracking.CoefficientFamily.from_systems([glider_system(d, v) for v in (1284.0, 1500.0)])
    # seeds from far away and L = 1: the solve must climb the ladder or go dense, never stay unresolved
    seeds = np.array([hill_mod.hill_auto(glider_system(d, 1290.0), diagnostics=False).exponents] * 2)
    vals = tracking.resolve_many(fam, seeds, [1, 1], None)
    np.testing.assert_allclose(vals, [hill_mod.hill_auto(fam.system(i), diagnostics=False).max_real_exponent
                                      for i in range(2)], rtol=0, atol=RESOLVED_ABS_1_S,
                               err_msg="resolve_many from poor seeds vs hill_auto")


def test_map_band_origins_resolved_and_peak_matches_brent(recwarn):
    d = default_description().with_tube(stiffness_factor_z=ANISO)
    m = smap.stability_map(d, [0.02], [1.0], np.linspace(1240.0, 1330.0, 19))
    o = origin.map_band_origins(d, m)
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)], [str(w.message) for w in recwarn]
    (got,) = o.origins[0][0]
    (band,) = m.unstable_bands_rpm[0][0]
    dd = d.with_damping_ratio(0.02).with_asymmetry_factor(1.0)
    lo, hi = band
    ref_rpm, ref_re = origin._peak(dd, lo, hi, np.linspace(lo, hi, origin.N_SAMPLES), "hill", None, None)
    assert abs(got.peak_rpm - ref_rpm) <= PEAK_RPM_AGREE, (got.peak_rpm, ref_rpm)
    np.testing.assert_allclose(got.peak_real_exponent_1_s, ref_re, rtol=0, atol=PEAK_VALUE_ABS_1_S,
                               err_msg="batched peak search vs bounded Brent on hill_auto")
    assert got.kind == "forward-critical" and got.modes == (1,)


def test_two_tasks_through_a_process_pool_are_bit_identical_to_serial():
    """8 rows = two tasks of HILL_ROWS_PER_TASK: each runs in its own worker (the paper's map on 2 workers)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    d = default_description().with_tube(stiffness_factor_z=ANISO)
    args = (d, [0.02, 0.05], [0.1, 0.5, 1.0, 2.0], np.linspace(1260.0, 1310.0, 12))
    assert 2 * len(args[2]) > smap.HILL_ROWS_PER_TASK, "the grid must make more than one task"
    serial = smap.stability_map(*args)
    with ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("spawn")) as ex:
        par = smap.stability_map(*args, executor=ex)
    np.testing.assert_array_equal(par.max_real_exponent, serial.max_real_exponent,
                                  err_msg="two tasks through a process pool vs serial")
    np.testing.assert_array_equal(par.exponents, serial.exponents, err_msg="exponents kept by the map")
    assert par.unstable_bands_rpm == serial.unstable_bands_rpm
