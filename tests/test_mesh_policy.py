"""The fine-mesh policy (linear_models.mesh_policy): Craig-Bampton builder and the converged map.

References: the complete basis spans every DOF, so its exponents are the full model's
(cross-method: Floquet of the full system); the cached-matrix builder equals the explicit
Galerkin projection of the full glider system; the reduced map's band edges are compared
with the full map of the same mesh.
"""

from __future__ import annotations

import numpy as np
import pytest

from physical_description import default_description

from linear_models.floquet import floquet
from linear_models.mesh_policy import (
    FINE_MESH_DOF,
    MeshPolicyError,
    basis_ladder,
    converged_map,
    is_fine,
    modal_builder,
)
from linear_models.reduction import reduce_periodic_system
from linear_models.rotor import glider_system
from linear_models.stability_map import stability_map

# A complete basis is an invertible change of coordinates: the multipliers agree to the
# Floquet tolerance (1e-11 on mu, T ~ 0.03 s) times the basis's conditioning, 1/s.
COMPLETE_BASIS_ATOL_PER_S = 1e-7
# The builder's cached projections vs projecting the assembled matrices: round-off of a
# few products of O(1e3..1e8) entries, relative.
PROJECTION_RTOL = 1e-9
# The reduced edge differs from the full map's by its stated error estimate (the shift to the
# next basis) plus what the bases beyond it add: the error falls ~10x per basis doubling
# (measured on this mesh: 4.4e-3 / 7.0e-3 rpm stated, actual differences within 1e-5 of
# them), and the regula-falsi refinements of both maps end far below the 0.05 rpm bracket.
EDGE_SLACK_RPM = 1e-3


def _mesh(eps: int):
    return default_description().with_tube(elements_per_span=eps)


def test_threshold_splits_the_paper_mesh_from_fine_meshes():
    assert not is_fine(default_description())
    assert not is_fine(_mesh(2))  # 22 DOF: the full model is as cheap as the paper's
    assert is_fine(_mesh(4))  # 46 DOF
    assert 22 <= FINE_MESH_DOF < 46


def test_complete_basis_gives_the_full_exponents():
    d = _mesh(1)
    m_max = basis_ladder(d)[-1]
    b = modal_builder(d, m_max)
    full = floquet(glider_system(d, 1299.0))
    red = floquet(b(d, 1299.0))
    np.testing.assert_allclose(red.max_real_exponent, full.max_real_exponent, atol=COMPLETE_BASIS_ATOL_PER_S,
                               err_msg="complete Craig-Bampton basis vs full model")


def test_cached_builder_equals_the_projection_of_the_full_system():
    d = _mesh(3)
    b = modal_builder(d, 4)
    other = d.with_damping_ratio(0.035).with_asymmetry_factor(1.7)  # zeta and dJ only: cached path
    got = b(other, 1500.0)
    want = reduce_periodic_system(glider_system(other, 1500.0), b.basis)
    for which in ("mass", "damping", "stiffness"):
        for k in (0, 1):
            x, y = got.coefficient(which, k), want.coefficient(which, k)
            np.testing.assert_allclose(x, y, rtol=PROJECTION_RTOL, atol=PROJECTION_RTOL * np.max(np.abs(y)),
                                       err_msg=f"{which}[{k}]")
    # the periodic terms stay on the two tip-slope coordinates (the tracked solve needs that)
    nz = np.abs(got.coefficient("mass", 1)) > 0
    assert int(np.sum(nz.any(axis=0))) == 2


def test_other_tube_is_projected_in_full_and_bad_counts_refused():
    d = _mesh(3)
    b = modal_builder(d, 2)
    stiffer = d.with_tube(wall_thickness_m=d.tube.wall_thickness_m * 1.1)
    got = b(stiffer, 900.0)
    want = reduce_periodic_system(glider_system(stiffer, 900.0), b.basis)
    np.testing.assert_allclose(got.coefficient("stiffness", 0), want.coefficient("stiffness", 0),
                               rtol=PROJECTION_RTOL, err_msg="another tube: the builder must not use its cache")
    with pytest.raises(MeshPolicyError, match="modes_per_plane"):
        modal_builder(d, 0)
    with pytest.raises(MeshPolicyError, match="edge_agree_rpm"):
        converged_map(d, [0.02], [1.0], [1000.0, 1100.0, 1200.0], edge_agree_rpm=0.0)


def test_reduced_map_bands_match_the_full_map_within_the_stated_error():
    d = _mesh(2)
    sp = np.linspace(1200.0, 1400.0, 41)
    full = stability_map(d, [0.02], [1.0], sp)
    red = converged_map(d, [0.02], [1.0], sp)
    assert red.converged and red.modes_per_plane < basis_ladder(d)[-1]
    (want,) = full.unstable_bands_rpm[0][0]
    (got,) = red.map.unstable_bands_rpm[0][0]
    (err,) = red.band_edge_error_rpm[0][0]
    for g, w, e in zip(got, want, err):
        assert abs(g - w) <= e + EDGE_SLACK_RPM, f"edge {g} vs full {w}, stated error {e}"
    assert red.to_dict()["max_band_edge_error_rpm"] == max(err)


# The reduced modes' frequencies differ from the full mesh's by about their stated shift to
# the next basis (the error falls ~10x per basis doubling, so the next basis is close to
# complete): twice the stated value bounds it, plus the eigen-solves' round-off.
CAMPBELL_SLACK = 2.0
CAMPBELL_ROUNDOFF = 1e-9


def test_reduced_campbell_matches_the_full_diagram_within_the_stated_error():
    from linear_models.campbell import campbell
    from linear_models.mesh_policy import converged_campbell

    d = _mesh(3)
    sp = np.linspace(0.0, 2500.0, 26)
    red = converged_campbell(d, sp, 3)
    full = campbell(d, sp, 3, warn_unconverged=False)
    assert red.converged and red.campbell.n_modes == 3 and red.reduced_n_dof < red.full_n_dof
    for j in range(3):
        for got, want in ((red.campbell.forward_hz[j], full.forward_hz[j]), (red.campbell.backward_hz[j],
                                                                             full.backward_hz[j])):
            rel = float(np.max(np.abs(got - want) / np.abs(want)))
            assert rel <= CAMPBELL_SLACK * red.frequency_rel_error[j] + CAMPBELL_ROUNDOFF, (j, rel,
                                                                                           red.frequency_rel_error)
