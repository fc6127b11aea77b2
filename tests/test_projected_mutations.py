"""Mutated models on a fine mesh are judged on the glider's own modal basis.

References: a congruence with a complete orthogonal basis leaves every Floquet exponent
unchanged (linear algebra, not the code under test); on a fine mesh the reduced mutated
prediction is compared with the full, unreduced Floquet solve of the same mutated model.
"""

from __future__ import annotations

import numpy as np
import pytest

from linear_models.floquet import floquet
from linear_models.mesh_policy import ProjectedBuilder
from physical_description import default_description

from comparisons.harness.mutations import MUTATIONS
from comparisons.harness.validation import predict

#: A complete orthogonal basis is a congruence: the exponents change only by round-off of the
#: Floquet solve (measured ~1e-12 1/s on the paper mesh).
CONGRUENCE_TOL_1_S = 1e-8
#: The reduced mutated prediction against the full mutated Floquet solve on 4 elements per span:
#: the glider's own basis error there is <= 9e-5 1/s (docs/meshes.md); a mutation changes the
#: terms the basis keeps physical (tip slopes), so the same order is expected.
REDUCED_MUTATION_TOL_1_S = 5e-4


@pytest.mark.parametrize("name", sorted(MUTATIONS))
def test_a_complete_orthogonal_basis_leaves_every_mutated_exponent_unchanged(name):
    d = default_description()
    full = MUTATIONS[name](d, 1125.0)
    q, _ = np.linalg.qr(np.random.default_rng(7).standard_normal((full.n_dof, full.n_dof)))
    projected = ProjectedBuilder(MUTATIONS[name], q)(d, 1125.0)
    a = np.sort_complex(np.asarray(floquet(full).exponents))
    b = np.sort_complex(np.asarray(floquet(projected).exponents))
    np.testing.assert_allclose(b.real, a.real, rtol=0, atol=CONGRUENCE_TOL_1_S,
                               err_msg=f"{name}: Re rho changed under a congruence with a complete basis")


def test_the_paper_mesh_mutation_is_not_projected():
    d = default_description()
    p = predict(d, 1125.0, system_builder=MUTATIONS["no_delta_g"])
    f = floquet(MUTATIONS["no_delta_g"](d, 1125.0))
    assert p.modes_per_plane is None
    np.testing.assert_allclose(p.floquet_max_real_exponent, float(np.max(np.asarray(f.exponents).real)), rtol=0,
                               atol=0, err_msg="the paper mesh's mutated prediction must be the full model's")


@pytest.mark.slow
@pytest.mark.parametrize("name", ["no_delta_g", "doubled_delta_j"])
def test_a_fine_mesh_mutation_on_the_glider_basis_matches_its_full_solve(name):
    d = default_description().with_tube(elements_per_span=4)
    p = predict(d, 1125.0, system_builder=MUTATIONS[name])
    f = floquet(MUTATIONS[name](d, 1125.0))
    assert p.modes_per_plane is not None, "a fine mesh's mutated prediction is solved on the basis"
    np.testing.assert_allclose(p.floquet_max_real_exponent, float(np.max(np.asarray(f.exponents).real)), rtol=0,
                               atol=REDUCED_MUTATION_TOL_1_S,
                               err_msg=f"{name}: reduced mutated prediction against the full Floquet solve")


#: A mutated band's origin on the fine mesh's basis against the paper mesh's full-model origin
#: of the same mutation: the mechanism (kind, modes, whirls, order) is the same, the crossing
#: speed moves with the mesh as the glider's own does (0.21 rpm from 1 to 4 per span).
ORIGIN_CROSSING_RPM = 1.0


def test_a_mutated_band_origin_on_the_fine_mesh_basis_is_the_paper_meshes():
    """validate's findings explain a mutated model's moved band on the basis its band map was
    solved on (the full 64-DOF mast's mutated origins took minutes and ~3.5 GB)."""
    from linear_models.stability_map import stability_map

    from comparisons.harness.findings import mutation_origins
    from comparisons.harness.validate import band_map
    from comparisons.results import defaults

    name = "flipped_gyroscopic"
    found = {}
    for eps in (1, 4):
        d = default_description().with_tube(elements_per_span=eps)
        zeta = d.damping.modal_damping_ratio
        own = band_map(d, [zeta], [1.0], None)
        build = MUTATIONS[name] if own.builder is None else ProjectedBuilder(MUTATIONS[name], own.builder.basis)
        mut = stability_map(d, [zeta], [1.0], defaults.map_speeds_rpm(), method="hill", system_builder=build)
        entry = {"name": name, "band_rpm": [list(b) for b in mut.unstable_bands_rpm[0][0]]}
        found[eps] = mutation_origins(d, [entry], own.map.unstable_bands_rpm[0][0], basis_builder=own.builder)[name]
    assert found[1], "the flipped gyroscopic model's band moves on the paper mesh"
    assert len(found[4]) == len(found[1])
    for a, b in zip(found[4], found[1]):
        assert (a.kind, a.modes, a.whirls, a.order) == (b.kind, b.modes, b.whirls, b.order)
        np.testing.assert_allclose(a.crossing_rpm, b.crossing_rpm, atol=ORIGIN_CROSSING_RPM,
                                   err_msg="the mutated band's condition sits where the paper mesh has it")
