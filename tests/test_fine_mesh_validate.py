"""validate on fine meshes: the multibody runs observed through a modal basis of the rest structure.

References: multipliers chosen in closed form (a state map built from them), numpy's
eigenvalues of a full map, the glider's calibration target (19.75 Hz at rest), the trajectory
rule of ``SimulationSettings`` evaluated by hand; the 16-per-span point: the linear prediction;
the band origins: the paper mesh's, whose mechanism does not depend on the mesh.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from comparisons.harness.validation import (OBSERVE_FREQUENCY_RATIO, Prediction, SimulationSettings, Tolerances,
                                            compare, n_trajectories, observation_channels, predict, step_plan)
from comparisons.results.verdict_words import AGREE, DISAGREE, NOT_RESOLVED
from mbs_models.identification import identify_through_channels
from physical_description import default_description

#: A noise-free map whose observed part is closed gives its multipliers to round-off; 1e-9 1/s
#: leaves the DMD's conditioning (cond ~1e3 of the snapshot matrix here) a wide margin.
EXACT_1_S = 1e-9
#: M-orthonormality of the rest modes: eigh's residual on a 47 x 47 pencil, relative.
ORTHO_TOL = 1e-10
#: The glider's first bending frequency at rest is calibrated to 19.75 Hz on the paper mesh; the
#: first mode converges fast with the mesh (the 4-per-span tube is within 0.1 %), 0.5 % allows it.
F1_RTOL = 5e-3
#: The transient of an unobserved mode that feeds back into the observed ones biases a fit of
#: every sample far above round-off (the reason the runs leave it out); 1e-6 1/s is far below
#: that bias (0.67 1/s here) and far above what the fit after TRANSIENT_DECAY leaves (the
#: transient's share of the data times the exponents' sensitivity, measured 4e-10 1/s).
SKIPPED_1_S = 1e-6
#: The slowest unobserved mode's decay over the left-out samples.
TRANSIENT_DECAY = 1e-10

N_DOF = 6
N_OBSERVED = 2            # basis columns (rest modes) observed
PERIOD_S = 0.05
# closed-form exponents of the observed block: two lightly damped whirl pairs
OBSERVED_EXPONENTS = np.array([-0.8 + 40.0j, -0.8 - 40.0j, -2.5 + 25.0j, -2.5 - 25.0j])


def _pencil(seed: int = 3):
    """A random SPD mass and stiffness, their M-orthonormal modes (ascending)."""
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(N_DOF, N_DOF))
    mass = a @ a.T + N_DOF * np.eye(N_DOF)
    b = rng.normal(size=(N_DOF, N_DOF))
    stiff = b @ b.T + N_DOF * np.eye(N_DOF)
    from scipy.linalg import eigh

    _, phi = eigh(stiff, mass)
    return mass, phi


def _real_block(exponents: np.ndarray, rng) -> np.ndarray:
    """A real one-period map with multipliers exp(rho T_P) of the given conjugate pairs."""
    blocks = []
    for rho in exponents[::2]:
        mu = np.exp(rho * PERIOD_S)
        blocks.append(np.array([[mu.real, -mu.imag], [mu.imag, mu.real]]))
    d = np.zeros((2 * len(blocks), 2 * len(blocks)))
    for i, blk in enumerate(blocks):
        d[2 * i:2 * i + 2, 2 * i:2 * i + 2] = blk
    s = rng.normal(size=d.shape) + 3 * np.eye(d.shape[0])
    return s @ d @ np.linalg.inv(s)


def _runs(full_map: np.ndarray, n_runs: int, n_samples: int, seed: int = 5) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    runs = []
    for _ in range(n_runs):
        x = rng.uniform(-1, 1, full_map.shape[0])
        xs = [x]
        for _ in range(n_samples - 1):
            x = full_map @ x
            xs.append(x)
        runs.append(np.array(xs))
    return runs


def _state_basis(phi: np.ndarray) -> np.ndarray:
    """E = blockdiag(phi, phi): modal coordinates and velocities -> [y, y']."""
    z = np.zeros_like(phi)
    return np.block([[phi, z], [z, phi]])


def _layout(phi: np.ndarray) -> np.ndarray:
    """Columns of blockdiag(phi, phi) reordered: observed (q_b, q'_b) first, unobserved after."""
    k, n = N_OBSERVED, N_DOF
    obs = list(range(k)) + [n + i for i in range(k)]
    unobs = list(range(k, n)) + [n + i for i in range(k, n)]
    return _state_basis(phi)[:, obs + unobs]


def _full_map(phi: np.ndarray, *, feedback: float, seed: int = 7) -> np.ndarray:
    """[y, y'] map: the observed modes' block with OBSERVED_EXPONENTS; the unobserved modes fast
    (|mu| 0.05 per period), driven by the observed ones and feeding ``feedback`` back into them."""
    rng = np.random.default_rng(seed)
    k2, u2 = 2 * N_OBSERVED, 2 * (N_DOF - N_OBSERVED)
    a_obs = _real_block(OBSERVED_EXPONENTS, rng)
    a_un = 0.05 * np.linalg.qr(rng.normal(size=(u2, u2)))[0]
    blk = np.zeros((k2 + u2, k2 + u2))
    blk[:k2, :k2] = a_obs
    blk[k2:, k2:] = a_un
    blk[k2:, :k2] = 0.3 * rng.normal(size=(u2, k2))
    blk[:k2, k2:] = feedback * rng.normal(size=(k2, u2))
    e = _layout(phi)
    return e @ blk @ np.linalg.inv(e)


def _sorted(z: np.ndarray) -> np.ndarray:
    z = np.asarray(z, dtype=complex)
    return z[np.lexsort((z.imag, z.real))]


def test_channels_recover_closed_form_multipliers():
    """Observed block closed (the unobserved modes are driven, not driving): the M-orthogonal
    projection of every state gives the chosen exponents to round-off, although the initial
    states excite every mode; a Euclidean projection (phi^T y) would let the unobserved in."""
    mass, phi = _pencil()
    c = _full_map(phi, feedback=0.0)
    runs = _runs(c, 4, 12)
    basis = phi[:, :N_OBSERVED]
    res = identify_through_channels(runs, PERIOD_S, basis.T @ mass, basis)
    np.testing.assert_allclose(_sorted(res.exponents), _sorted(OBSERVED_EXPONENTS), atol=EXACT_1_S, rtol=0,
                               err_msg="exponents seen through the modal channels differ from the chosen ones")
    assert res.modes.shape == (2 * N_DOF, 2 * N_OBSERVED)
    euclid = identify_through_channels(runs, PERIOD_S, basis.T, basis)
    assert np.max(np.abs(_sorted(euclid.exponents) - _sorted(OBSERVED_EXPONENTS))) > 1e3 * EXACT_1_S, \
        "a non-M-orthogonal projection should not see the observed block alone"


def test_left_out_transient_removes_the_feedback_bias():
    """Unobserved modes that feed back: the fit of every sample is biased by their start-up
    transient; leaving out the samples until the slowest of them has decayed by TRANSIENT_DECAY
    gives the full map's eigenvalues (numpy's, of the whole map) of the observed modes."""
    mass, phi = _pencil()
    c = _full_map(phi, feedback=0.2)
    mu = np.linalg.eigvals(c)
    slow = mu[np.abs(mu) > 0.5]
    ref = _sorted(np.log(slow.astype(complex)) / PERIOD_S)
    skip = math.ceil(math.log(TRANSIENT_DECAY) / math.log(np.max(np.abs(mu[np.abs(mu) <= 0.5]))))
    basis = phi[:, :N_OBSERVED]
    runs = _runs(c, 4, skip + 12)
    biased = identify_through_channels(runs, PERIOD_S, basis.T @ mass, basis)
    skipped = identify_through_channels(runs, PERIOD_S, basis.T @ mass, basis, skip_samples=skip)
    assert np.max(np.abs(_sorted(biased.exponents) - ref)) > 1e2 * SKIPPED_1_S, "the transient should bias the fit"
    np.testing.assert_allclose(_sorted(skipped.exponents), ref, atol=SKIPPED_1_S, rtol=0,
                               err_msg="the fit after the transient differs from the full map's eigenvalues")


def test_paper_mesh_keeps_full_state_identification():
    """The paper mesh (10 DOF) is below the fine-mesh size: every state observed, 5 runs of
    20 states (ceil(20 / 4); 2 pairs per state need ceil(40 / 10) = 4)."""
    desc = default_description()
    pred = predict(desc, 1125.0)
    assert observation_channels(desc, step_plan(pred)) is None
    assert n_trajectories(desc, SimulationSettings()) == 5
    assert pred.modes_per_plane is None and pred.reduction_error_1_s is None


def test_fine_mesh_channels_hold_the_judged_modes():
    """4 elements per span (46 DOF): the basis holds the rest modes up to twice the fastest judged
    mode plus the margin, M-orthonormal; its first mode is the calibrated 19.75 Hz; the runs are
    those of its states (7 for 28), not of the 92 full states (23)."""
    desc = default_description().with_tube(elements_per_span=4)
    plan = step_plan(predict(desc, 1125.0))
    ch = observation_channels(desc, plan)
    assert ch is not None
    assert ch.top_rad_s >= OBSERVE_FREQUENCY_RATIO * plan.resolve_rad_s
    gram = ch.shapes.T @ ch.mass @ ch.shapes
    np.testing.assert_allclose(gram, np.eye(gram.shape[0]), atol=ORTHO_TOL, rtol=0,
                               err_msg="rest modes are not mass-normalised and M-orthogonal")
    np.testing.assert_allclose(np.min(ch.frequencies_rad_s) / (2 * math.pi), 19.75, rtol=F1_RTOL,
                               err_msg="first rest mode is not the calibrated 19.75 Hz")
    st = SimulationSettings()
    assert n_trajectories(desc, st, ch) == max(2, math.ceil(ch.n_states / 4), math.ceil(2 * ch.n_states / 10))
    assert n_trajectories(desc, st) == 23
    assert n_trajectories(desc, st, ch) < 10


def _fake_prediction() -> Prediction:
    """T_P = 0.02 s (1500 rpm): a judged pair at 100 rad/s and one at 500 rad/s (Floquet folds it to -128)."""
    tp = 0.02
    hill = np.array([-1 + 100j, -1 - 100j, -2 + 500j, -2 - 500j])
    om = 2 * math.pi / tp
    folded = hill.real + 1j * (np.remainder(hill.imag + om / 2, om) - om / 2)
    return Prediction(speed_rpm=1500.0, period_s=tp, floquet_exponents=folded,
                      floquet_multipliers=np.exp(folded * tp), hill_exponents=hill,
                      hill_max_real_exponent=-1.0, hill_edge_weight=0.0)


def test_mode_above_the_basis_is_not_observed():
    """A judged mode above the observed basis is 'not observed' (not resolved), never 'disagree';
    the same missing mode with every state observed is a disagreement."""
    pred = _fake_prediction()
    ident = np.array([-1 + 100j, -1 - 100j])
    tol = Tolerances(mode_mac_min=0.0)
    seen = compare(pred, ident, tol, observed_top_rad_s=300.0)
    assert seen.verdict == NOT_RESOLVED
    assert seen.n_not_resolved == 2
    assert any("not observed" in r for r in seen.reasons)
    full = compare(pred, ident, tol)
    assert full.verdict == DISAGREE
    both = compare(pred, ident, tol, observed_top_rad_s=600.0)
    assert both.verdict == DISAGREE, "a mode inside the basis that is not identified still disagrees"


def test_one_speed_of_validate_on_sixteen_elements_per_span_agrees_on_the_reduced_tube():
    """One speed of validate on 16 elements per span (190 DOF) agrees: the runs observed through
    the modal basis, made on the Craig-Bampton multibody tube (~8 s of CPU; the full tube ~10
    min). The point's entry, with the tube's optional keys, reads back as the results file's type."""
    from comparisons.harness.validation import validate_speed
    from comparisons.results.validate_results import SpeedPoint

    desc = default_description().with_tube(elements_per_span=16)
    entry = validate_speed(desc, 1125.0)
    assert entry["status"] == "ok", entry["message"]
    assert entry["verdict"] == AGREE, entry["reasons"]
    st = entry["settings"]
    assert st["observed_modes_per_plane"] >= 1
    assert st["trajectories"] < n_trajectories(desc, SimulationSettings())
    assert entry["reduction_error_1_s"] is not None
    assert 1 <= st["mbs_tube_modes"] < 2 * 16 * 3, "the multibody tube is reduced to a few modes"
    assert st["mbs_tube_cutoff_rad_s"] > st["observed_top_rad_s"], "its modes reach above the observed ones"
    back = SpeedPoint.from_dict(entry, ("speeds", 0))
    assert back.settings.mbs_tube_modes == st["mbs_tube_modes"]


#: The glider's band moves by 0.14 / 0.29 rpm (lower / upper edge) from 1 to 4 elements per span;
#: its peak (1299.284 rpm on the paper mesh) moves by as much, 0.5 rpm allows it.
ORIGIN_PEAK_RPM = 0.5


def test_a_reduced_band_map_gives_its_band_origins_on_its_own_basis():
    """validate's band map on a fine mesh is the reduced map, and its band origins are solved on the
    same basis: the full model's family does not fit a reduced map's seeds (on the mast this was
    a ValueError after the sweep). Reference: the paper mesh's origin of the same band (its
    mechanism does not depend on the mesh; the full 46-DOF origin costs ~35 s)."""
    from linear_models.band_origin import band_origin, map_band_origins

    from comparisons.harness.validate import band_map

    paper = default_description()
    desc = paper.with_tube(elements_per_span=4)
    zeta = desc.damping.modal_damping_ratio
    reduced = band_map(desc, [zeta], [1.0], None)
    assert reduced.builder is not None, "a 4-per-span glider is a fine mesh: its band map must be the reduced one"
    bands = reduced.map.unstable_bands_rpm[0][0]
    assert bands, "the glider at its own damping has an unstable band"
    found = map_band_origins(desc, reduced.map, system_builder=reduced.builder).origins[0][0]
    alone = band_origin(desc, bands[0], system_builder=reduced.builder)
    ref = band_origin(paper, band_map(paper, [zeta], [1.0], None).map.unstable_bands_rpm[0][0][0])
    for got, how in ((found[0], "map_band_origins"), (alone, "band_origin")):
        assert (got.kind, got.modes, got.whirls, got.order) == (ref.kind, ref.modes, ref.whirls, ref.order), (
            f"{how} on the reduced basis explains the band as the paper mesh does")
        np.testing.assert_allclose(got.peak_rpm, ref.peak_rpm, atol=ORIGIN_PEAK_RPM,
                                   err_msg=f"{how}: the reduced band's peak is the paper mesh's")
