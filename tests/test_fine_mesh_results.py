"""validate's predictions and the forced response on a fine mesh use the mesh policy's basis.

References are independent of the reduction: the exact exponents of the full, unreduced
isotropic tube in the rotor frame (:mod:`linear_models.rotating_frame`, eigenvalues of a
time-invariant system) and the harmonic balance of the full, unreduced mesh.
"""

import numpy as np
import pytest
from scipy.optimize import brentq

from comparisons.harness.validation import predict
from linear_models import convergence as cv
from linear_models import forced
from linear_models.fem import structure_matrices
from linear_models.fine_mesh import DEFAULT_ABS_TOL_PER_S
from linear_models.hill import hill_auto
from linear_models.mesh_policy import is_fine, modal_builder
from linear_models.reduction import plane_modes, reduce_periodic_system
from linear_models.rotating_frame import rotating_frame_exponents
from linear_models.rotor import glider_system, parameter_period_s, speed_rad_s, unbalance_force
from linear_models.stability import unstable_margin
from linear_models.stability_map import DEFAULT_EDGE_TOL_RPM, max_real_exponent_at, stability_map
from physical_description import default_description

#: The 4-element-per-span tube (46 DOF) is the smallest fine mesh: its full solves are cheap
#: enough for a reference, and the reduction applies to it as to 32 elements per span.
FINE = 4
PEAK_RPM = 1299.2855  # inside the zeta 2 %, f_dJ 1 band (the leading exponent is positive)
#: The forced response's stated error (next basis vs this one) against its true error (vs
#: the full mesh): measured 1.01-1.04 on this tube (the next basis is ~50x closer to the full
#: mesh), so a factor 2 holds with margin and still fails an estimate that is off in order.
ESTIMATE_FACTOR = 2.0
#: The model table's stated edge error against the true one (the reduced model's edge vs the
#: exact full-mesh edge, both found to EDGE_XTOL_RPM): measured within 1 % (3.4e-4 and 1.4e-3
#: rpm on this tube), so 25 % fails an estimate that is off in order but not its round-off.
EDGE_ESTIMATE_RTOL = 0.25
EDGE_XTOL_RPM = 1e-5  # 30x below the smallest stated error (3.4e-4 rpm)


def test_predict_on_a_fine_mesh_is_the_reduced_one_with_its_error():
    d = default_description().with_tube(elements_per_span=FINE)
    assert is_fine(d)
    p = predict(d, PEAK_RPM)
    exact = rotating_frame_exponents(d, PEAK_RPM).max_real_exponent
    assert p.modes_per_plane is not None and p.reduction_error_1_s is not None
    assert p.reduction_error_1_s <= DEFAULT_ABS_TOL_PER_S
    # the stated error bounds the true one (the modal error falls >= 10x per doubling)
    assert abs(p.floquet_max_real_exponent - exact) <= p.reduction_error_1_s, (p.floquet_max_real_exponent, exact)
    assert abs(p.hill_max_real_exponent - exact) <= p.reduction_error_1_s, (p.hill_max_real_exponent, exact)
    # modes come back in the full state [y, y'] of the mesh, the multibody model's coordinates
    n = structure_matrices(d).mass.shape[0]
    assert p.floquet_modes.shape == (2 * n, p.floquet_exponents.size)
    assert "reduction" not in str(p.to_dict())  # results.json's speed point has no key for it


def test_predict_below_the_threshold_solves_the_full_mesh():
    d = default_description()
    assert not is_fine(d)
    p = predict(d, 1125.0)
    assert p.modes_per_plane is None and p.reduction_error_1_s is None
    assert p.floquet_exponents.size == 2 * structure_matrices(d).mass.shape[0]


def test_forced_on_a_fine_mesh_matches_the_full_balance():
    # anisotropic, so the response has a 3x part and the planes differ
    d = default_description().with_tube(elements_per_span=FINE, stiffness_factor_z=1.3)
    speeds = [900.0, 2400.0]
    r = forced.unbalance_response(d, speeds)
    red = r.reduction
    assert red is not None and red.converged and red.full_n_dof == 46 and red.reduced_n_dof < 46
    assert red.max_amplitude_rel_error <= forced.FORCED_REDUCTION_RTOL
    st = structure_matrices(d)
    smat = forced.sensor_matrix(st.dofs, [s["x_m"] for s in r.sensors])
    for k, rpm in enumerate(speeds):
        # full mesh, stability taken from the reduced result (both far from a band)
        sys_full = glider_system(d, rpm, structure=st)
        om = speed_rad_s(rpm)
        f = unbalance_force(st.mass.shape[0], st.dofs.tip_displacements, d.rig.unbalance_kg_m, om, 0.0)
        full = forced.harmonic_response(sys_full, om, f, max_real_exponent=float(r.max_real_exponent[k]))
        a_full = smat @ forced.order_amplitude(full, 1)
        err = np.max(np.abs(a_full - r.complex_amplitude_m[:, :, k])) / np.max(np.abs(a_full))
        assert err <= ESTIMATE_FACTOR * red.amplitude_rel_error[k], (rpm, err, red.amplitude_rel_error[k])
    assert set(r.to_dict()["fine_mesh_reduction"]) >= {"modes_per_plane", "amplitude_rel_error", "converged"}


def test_forced_below_the_threshold_writes_no_reduction():
    r = forced.unbalance_response(default_description(), [1125.0])
    assert r.reduction is None and "fine_mesh_reduction" not in r.to_dict()


def test_model_table_states_the_reduced_edges_error():
    d = default_description().with_tube(elements_per_span=FINE)
    hook = cv.band_edge_hook(d)
    bands = hook(d)
    (errs,) = hook.edge_error_rpm
    table = cv.ConvergenceTable((FINE,), (46,), np.zeros((1, 2, 1)), np.zeros((1, 2, 1)), 1, np.zeros((1, 1)),
                                np.zeros((1, 1)), (tuple(bands),), (errs,))
    assert table.to_dict()["band_edge_error_rpm"] == [[list(p) for p in errs]]
    # the table's reduced model (its first EDGE_MODES_PER_PLANE modes per plane), unrotated and
    # solved densely: a rotation inside the span changes its eigenvalues by round-off only
    pm = plane_modes(d)
    basis = np.hstack([sh[:, :cv.EDGE_MODES_PER_PLANE] for sh in pm.shapes])

    def reduced(x):
        return hill_auto(reduce_periodic_system(glider_system(d, x), basis), diagnostics=False).max_real_exponent

    def margin(f):
        return lambda x: unstable_margin(f(x), parameter_period_s(x))

    def exact(x):
        return rotating_frame_exponents(d, x).max_real_exponent

    for band, band_err in zip(bands, errs):
        for x, stated in zip(band, band_err):
            x_red = brentq(margin(reduced), x - 0.02, x + 0.02, xtol=EDGE_XTOL_RPM)
            x_full = brentq(margin(exact), x - 0.02, x + 0.02, xtol=EDGE_XTOL_RPM)
            true = abs(x_red - x_full)
            np.testing.assert_allclose(stated, true, rtol=EDGE_ESTIMATE_RTOL,
                                       err_msg=f"stated vs true error of the edge at {x:.3f} rpm")


def test_tracked_map_keeps_the_unstable_root_where_a_pair_splits_on_the_half_frequency_line():
    # the reduced anisotropic tube where the tracked set once lost the unstable root at
    # 1309.02 rpm (a certified set not closed under conjugation) and the edge came out there
    d = (default_description().with_tube(elements_per_span=8, stiffness_factor_z=0.95)
         .with_damping_ratio(0.005))
    b = modal_builder(d, 4)
    sp = np.linspace(300.0, 2500.0, 400)  # the paper grid's speeds around the band (the lost root's grid)
    sp = sp[(sp > 1250.0) & (sp < 1350.0)]
    m = stability_map(d, [0.005], [1.0], sp, method="hill", system_builder=b)

    def margin(x):  # dense robust Hill on the same reduced system: no tracking
        return unstable_margin(max_real_exponent_at(d, x, "hill", None, b), parameter_period_s(x))

    (lo, hi), = [band for band in m.unstable_bands_rpm[0][0] if band[0] < 1300.0 < band[1]]
    ref = brentq(margin, 1309.5, 1314.0, xtol=EDGE_XTOL_RPM)
    np.testing.assert_allclose(hi, ref, atol=2 * DEFAULT_EDGE_TOL_RPM, err_msg="upper band edge, tracked vs dense")


if __name__ == "__main__":  # pragma: no cover
    pytest.main([__file__, "-q"])
