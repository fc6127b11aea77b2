"""Band edges of `rotorstab model`'s convergence table: secant refinement, reduced solve, map search.

References are independent of the code under test: the exact rotating-frame exponents of the
isotropic tube (full model, no harmonic truncation, no modal reduction), a dense robust Hill
solve on the unrotated modal basis (no tracking, no basis rotation), the 400-speed stability
map with refined edges, and closed-form functions for the root finder.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from linear_models import convergence as cv
from linear_models.fem import structure_matrices
from linear_models.hill import hill_auto
from linear_models.hill_tracking import CoefficientFamily, coupling_support, reducible
from linear_models.reduction import plane_modes, reduce_periodic_system
from linear_models.rotating_frame import rotating_frame_exponents
from linear_models.rotor import glider_system, parameter_period_s
from linear_models.stability import unstable_margin
from linear_models.stability_map import stability_map
from physical_description import default_description

# Reference edges are brentq roots to this, rpm: ten times finer than the table's tolerance.
REF_XTOL_RPM = 1e-3
# The hook's edge vs the exact rotating-frame edge (isotropic): the edge tolerance
# (BAND_EDGE_TOL_RPM = 0.01) plus the reference's xtol plus the 8-mode reduction's edge shift
# (modal error <~1e-4 1/s over a band slope ~0.03 1/s per rpm: <~3e-3 rpm).
EXACT_EDGE_ATOL_RPM = cv.BAND_EDGE_TOL_RPM + REF_XTOL_RPM + 3e-3
# Same subspace, other algorithm (dense robust Hill on the unrotated basis): the edge tolerance
# plus the reference's xtol (both solve the same reduced model).
DENSE_EDGE_ATOL_RPM = cv.BAND_EDGE_TOL_RPM + REF_XTOL_RPM
# Rotating the basis inside its span changes the reduced eigenvalues by round-off only
# (measured 3e-11 1/s on max Re rho at 16 elements per span).
ROTATION_ABS_PER_S = 1e-8
# The stability map refines its edges to its own default tolerance (0.01 rpm), the hook to
# BAND_EDGE_TOL_RPM: both brackets contain the same root.
MAP_EDGE_ATOL_RPM = 2 * cv.BAND_EDGE_TOL_RPM
# Rotated columns rebuilt from the plain ones by least squares: round-off of an orthogonal
# rotation and of lstsq, relative to the largest entry.
SPAN_RTOL = 1e-10
# The secant slope over a final bracket <= 0.01 rpm wide of a function with slope 0.03 1/rpm
# and curvature 4e-4: exact to ~1e-5; 1e-3 leaves margin.
SLOPE_ATOL = 1e-3

ANISO = 0.95


def _ref_edge(max_re, x_rpm: float) -> float:
    """brentq root of the unstable margin of ``max_re`` within +-1 rpm of ``x_rpm``."""
    def g(rpm):
        return float(unstable_margin(max_re(rpm), parameter_period_s(rpm)))

    return float(brentq(g, x_rpm - 1.0, x_rpm + 1.0, xtol=REF_XTOL_RPM))


def _dense_unrotated(d):
    """rpm -> max Re rho by dense robust Hill on the first EDGE_MODES_PER_PLANE plane modes (no rotation)."""
    st = structure_matrices(d)
    pm = plane_modes(d, structure=st)
    m = min(cv.EDGE_MODES_PER_PLANE, *(f.size for f in pm.frequencies_hz))
    basis = np.hstack([pm.shapes[0][:, :m], pm.shapes[1][:, :m]])

    def f(rpm):
        s = glider_system(d, rpm, structure=st)
        if basis.shape[1] < s.n_dof:
            s = reduce_periodic_system(s, basis)
        return float(hill_auto(s, diagnostics=False).max_real_exponent)

    return f


def test_isotropic_edges_vs_exact_rotating_frame():
    d = default_description()
    hook = cv.band_edge_hook(d)
    for e in (1, 2, 4, 16):
        de = d.with_tube(elements_per_span=e)
        got = hook(de)
        st = structure_matrices(de)

        def exact(rpm, de=de, st=st):
            return rotating_frame_exponents(de, rpm, structure=st).max_real_exponent

        assert len(got) == 1, got
        ref = [_ref_edge(exact, x) for x in got[0]]
        np.testing.assert_allclose(got[0], ref, rtol=0, atol=EXACT_EDGE_ATOL_RPM,
                                   err_msg=f"isotropic band edges vs exact rotating frame, {e} el/span")


def test_anisotropic_edges_vs_dense_unrotated_solve():
    d = default_description().with_tube(stiffness_factor_z=ANISO)
    hook = cv.band_edge_hook(d)
    for e in (1, 2, 4):
        de = d.with_tube(elements_per_span=e)
        got = hook(de)
        assert len(got) == 1, got
        f = _dense_unrotated(de)
        ref = [_ref_edge(f, x) for x in got[0]]
        np.testing.assert_allclose(got[0], ref, rtol=0, atol=DENSE_EDGE_ATOL_RPM,
                                   err_msg=f"anisotropic band edges vs dense Hill, {e} el/span")


@pytest.mark.parametrize("z", [1.0, ANISO])
def test_coarsest_mesh_bands_equal_the_refined_map(z):
    d = default_description().with_tube(stiffness_factor_z=z)
    lo, hi, n = cv.BAND_SEARCH_RPM
    m = stability_map(d, [d.damping.modal_damping_ratio], [1.0], np.linspace(lo, hi, n))
    ref = m.unstable_bands_rpm[0][0]
    got = cv.band_edge_hook(d)(d)
    assert len(got) == len(ref) >= 1, (got, ref)
    np.testing.assert_allclose(np.array(got), np.array(ref), rtol=0, atol=MAP_EDGE_ATOL_RPM,
                               err_msg=f"coarsest-mesh bands vs the refined 400-speed map, EI_z/EI_y = {z}")


def test_tip_basis_keeps_the_span_and_moves_the_coupling_to_two_coordinates():
    d = default_description().with_tube(stiffness_factor_z=ANISO, elements_per_span=16)
    st = structure_matrices(d)
    pm = plane_modes(d, structure=st)
    s = glider_system(d, 1283.0, structure=st)
    sup = coupling_support(s)
    m = cv.EDGE_MODES_PER_PLANE
    plain = np.hstack([pm.shapes[0][:, :m], pm.shapes[1][:, :m]])
    rotated = np.hstack([cv._tip_basis(pm.shapes[p][:, :m], sup) for p in range(2)])
    # same span: projecting the rotated columns on the plain ones reproduces them
    coef, *_ = np.linalg.lstsq(plain, rotated, rcond=None)
    np.testing.assert_allclose(plain @ coef, rotated, rtol=0, atol=SPAN_RTOL * np.abs(rotated).max(),
                               err_msg="rotated basis leaves the span of the plane modes")
    red_plain, red_rot = reduce_periodic_system(s, plain), reduce_periodic_system(s, rotated)
    fam = CoefficientFamily.from_systems([red_rot])
    assert fam.support.size == 2 and reducible(fam), fam.support
    assert not reducible(CoefficientFamily.from_systems([red_plain]))
    a = hill_auto(red_plain, diagnostics=False)
    b = hill_auto(red_rot, diagnostics=False)
    np.testing.assert_allclose(b.max_real_exponent, a.max_real_exponent, rtol=0, atol=ROTATION_ABS_PER_S,
                               err_msg="max Re rho, rotated vs plain modal basis")


def _counted(fn):
    calls = []

    def g(x):
        calls.append(x)
        return fn(x)

    return g, calls


def test_secant_edge_brackets_within_the_tolerance():
    root = 1276.7291345
    g, calls = _counted(lambda x: 0.03 * (x - root) + 2e-4 * (x - root) ** 2)
    # start within half the tolerance with a slope 20 % off: two evaluations
    e, slope = cv._secant_edge(g, root + 0.003, 0.024, 300.0, 2500.0)
    assert abs(e - root) <= cv.BAND_EDGE_TOL_RPM and len(calls) == 2, (e, calls)
    assert abs(slope - 0.03) < SLOPE_ATOL, slope
    # 0.4 rpm away (the coarsest mesh's map estimate): still a bracket no wider than the tolerance
    g, calls = _counted(lambda x: np.tanh(0.03 * (x - root)) - 1e-3 * np.sin(x))
    ref = brentq(g, root - 2, root + 2, xtol=1e-12)
    calls.clear()
    e, _ = cv._secant_edge(g, ref - 0.4, 0.02, 300.0, 2500.0)
    assert abs(e - ref) <= cv.BAND_EDGE_TOL_RPM and len(calls) <= cv.EDGE_MAX_EVALUATIONS, (e, ref, calls)


def test_secant_edge_corrects_a_wrong_slope_and_hands_over_on_a_flat_margin():
    root = 1000.0

    def g(x):
        return 0.03 * (x - root)

    # a slope of the wrong sign costs one step: the secant update corrects it
    e, _ = cv._secant_edge(g, root + 0.5, -0.03, 300.0, 2500.0)
    assert abs(e - root) <= cv.BAND_EDGE_TOL_RPM
    # flat below the edge (zero secant slope): the secant gives up, the window search finds it
    edge = root + 1e-3 / 0.03

    def flat(x):
        return 0.03 * max(x - root, 0.0) - 1e-3

    assert cv._secant_edge(flat, root - 5.0, 0.03, 300.0, 2500.0) is None
    e, _ = cv._refine(flat, root - 5.0, 0.03, True, 300.0, 2500.0)
    assert abs(e - edge) <= cv.BAND_EDGE_TOL_RPM, e
    # no root at all (the band vanished): None from both
    assert cv._refine(lambda x: -1.0 - 0.0 * x, root, 0.03, True, 300.0, 2500.0) is None
    # an edge at the search range's end is kept there
    assert cv._refine(g, 300.0, None, True, 300.0, 2500.0) == (300.0, None)


def test_fine_first_mesh_is_searched_on_its_reduced_model():
    """A table starting at 4 elements per span maps the reduced model (the full 46-DOF map took 160 s)."""
    d = default_description().with_tube(stiffness_factor_z=ANISO, elements_per_span=4)
    assert cv._ReducedMaxRe(d).reduces
    got = cv.band_edge_hook(d)(d)
    assert len(got) == 1, got
    ref = [_ref_edge(_dense_unrotated(d), x) for x in got[0]]
    np.testing.assert_allclose(got[0], ref, rtol=0, atol=DENSE_EDGE_ATOL_RPM,
                               err_msg="band edges of a 4-element first mesh vs dense Hill")
