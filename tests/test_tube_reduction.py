"""The Craig-Bampton multibody tube: the fem tube reduced on its tip and its fixed-interface modes.

References:

* a complete basis (every fixed-interface mode kept) is a change of coordinates, so the
  reduced model must run exactly as the full GenericODE2 tube does (same Exudyn solver, same
  step): any error of assembly -- the tip's signs, the modal node's ordering, the beam state
  recovered from the sensors, the supports' springs and dashpots folded into the reduced
  matrices, the rotor's hub -- shows at once. Checked on the glider, the stepped example
  (elastic sleeves with dashpots, a 0.1 m hub) and the mast (clamped root, moved 0.12 m beyond the tip);
* the rest frequencies of the full structure (``scipy.linalg.eigh`` of the shared matrices)
  for a truncated basis: Craig-Bampton's error falls with the cutoff;
* the option's own contract (a cutoff is required, only for that tube).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import linalg

from physical_description import default_description, example_description
from linear_models.fem import structure_matrices

exu = pytest.importorskip("exudyn")

from mbs_models.exudyn_model import (  # noqa: E402
    TUBE_CRAIG_BAMPTON,
    ModelInputError,
    ModelOptions,
    TimeGrid,
    linearized_beam_system,
    simulate,
)
from mbs_models.modal_channels import modal_channels  # noqa: E402
from mbs_models.tube_reduction import CUTOFF_FREQUENCY_RATIO, TubeReductionError, craig_bampton_tube  # noqa: E402

#: A complete basis is a congruence of the full tube: the two runs differ by the Newton
#: iteration's tolerance (relative 1e-10, :class:`~mbs_models.exudyn_model.SolverSettings`,
#: met in other coordinates) carried over the run; measured below 1e-7 relative to the largest
#: state on the glider and the stepped tube, 2.7e-7 on the mast's velocities. A sign error on
#: one tip coordinate, a modal node read in the wrong order or a lost spring gives O(1).
CONGRUENT_RTOL = 1e-6
#: Every fixed-interface mode: no eigenvalue of the tube held at its tip exceeds this (rad/s).
COMPLETE_CUTOFF_RAD_S = 1e12
#: The glider at 4 elements per span observed up to its 12th rest mode (3815 rad/s): with the
#: harness's cutoff ratio the reduced structure's frequencies up there are within 7.2e-7
#: relative (measured); 1e-5 is that with margin, and a ratio of 2 (3.8e-5) fails it.
REST_FREQUENCY_RTOL = 1e-5
OBSERVED_TOP_RAD_S = 3815.0


@pytest.mark.parametrize("name", ["glider", "stepped", "mast"])
def test_a_complete_basis_runs_exactly_as_the_full_tube(name):
    desc = example_description(name)
    if name == "mast":  # the hub: the rotor beyond the tip
        desc = desc.with_rotor(offset_m=0.12)
    speed = 1125.0
    grid = TimeGrid(duration_s=3 * 30.0 / speed, steps_per_period=100, store_every_step=False)
    # the lowest rest modes (as the harness starts its runs): a random state of every coordinate
    # puts most of its energy into the mesh's kHz modes, where the Newton tolerance, not the
    # model, sets the difference (measured 1e-4 relative on the 16-element mast)
    y0 = modal_channels(desc, 4).perturbation(1e-6, 4)
    full = simulate(desc, speed, grid, ModelOptions(), initial_beam_state=y0)
    cb_opt = ModelOptions(tube=TUBE_CRAIG_BAMPTON, reduction_cutoff_rad_s=COMPLETE_CUTOFF_RAD_S)
    red = cb_opt.layout_for(desc).geometry.reduction
    assert red.n_coordinates == full.displacements.shape[1], "every interior coordinate is kept"
    cb = simulate(desc, speed, grid, cb_opt, initial_beam_state=y0)
    scale = np.max(np.abs(full.states))
    np.testing.assert_allclose(cb.states, full.states, rtol=0, atol=CONGRUENT_RTOL * scale,
                               err_msg=f"{name}: the complete Craig-Bampton tube runs as the full tube")
    np.testing.assert_allclose(cb.tip_displacement_m, full.tip_displacement_m, rtol=0,
                               atol=CONGRUENT_RTOL * scale, err_msg=f"{name}: the tip sensor reads the same")


def test_the_truncated_basis_keeps_the_observed_rest_frequencies():
    desc = default_description().with_tube(elements_per_span=4)
    s = structure_matrices(desc)
    full = np.sqrt(linalg.eigh(s.stiffness, s.mass, eigvals_only=True))
    n_obs = int(np.count_nonzero(full <= OBSERVED_TOP_RAD_S * (1 + 1e-9)))
    errors = {}
    for ratio in (2.0, CUTOFF_FREQUENCY_RATIO):
        t = craig_bampton_tube(s, ratio * OBSERVED_TOP_RAD_S).transform
        red = np.sqrt(linalg.eigh(t.T @ s.stiffness @ t, t.T @ s.mass @ t, eigvals_only=True))
        errors[ratio] = np.max(np.abs(red[:n_obs] - full[:n_obs]) / full[:n_obs])
        assert np.all(red[:n_obs] >= full[:n_obs] * (1 - 1e-12)), "a Ritz basis bounds the frequencies from above"
    assert errors[CUTOFF_FREQUENCY_RATIO] <= REST_FREQUENCY_RTOL, (
        f"the harness's cutoff keeps the observed rest frequencies: {errors}")
    assert errors[2.0] > REST_FREQUENCY_RTOL, f"a cutoff of twice the top would not (the check can fail): {errors}"


def test_the_reduced_tube_needs_its_cutoff_and_only_it_has_one():
    with pytest.raises(ModelInputError, match="reduction_cutoff_rad_s = None"):
        ModelOptions(tube=TUBE_CRAIG_BAMPTON)
    with pytest.raises(ModelInputError, match=r"reduction_cutoff_rad_s = -1\.0"):
        ModelOptions(tube=TUBE_CRAIG_BAMPTON, reduction_cutoff_rad_s=-1.0)
    with pytest.raises(ModelInputError, match="only the 'craig_bampton' tube"):
        ModelOptions(reduction_cutoff_rad_s=1e4)
    with pytest.raises(ModelInputError, match="tube = 'craig_bampton': its reduced coordinates"):
        linearized_beam_system(default_description(), tube=TUBE_CRAIG_BAMPTON)
    with pytest.raises(TubeReductionError, match="cutoff_rad_s = nan"):
        craig_bampton_tube(structure_matrices(default_description()), float("nan"))
