"""The multibody model of structures beyond the glider: clamped, elastic and pinned supports,
a rotor on a rigid hub beyond the tip, a stepped tube.

What these tests check is the multibody *assembly* -- Exudyn's constraints, spring-dampers,
the hub's joint marker and the per-section beam elements -- not the Euler-Bernoulli beam: the
GenericODE2 tube carries the shared fem matrices. The references are

* the frequency equation of an Euler-Bernoulli beam with a root spring / clamp and a rigid
  tip body on a hub, solved by the exact field transfer matrix of each uniform section
  (Pestel & Leckie, *Matrix Methods in Elastomechanics*, 1963; the natural boundary
  conditions of springs and a rigid tip body follow from the beam's energy by Hamilton's
  principle, e.g. Meirovitch, *Fundamentals of Vibrations*, 2001), written here from the
  textbook, not from the fem code;
* the rest frequencies of :func:`linear_models.fem.modes_at_rest` (the shared structural
  matrices plus the rotor's constant inertia as the linear model adds it), an independent
  implementation of supports and hub on the linear side;
* the description's own spring and dashpot values.
"""

from __future__ import annotations

import dataclasses
import tomllib

import numpy as np
import pytest
from scipy import linalg, optimize

from physical_description import default_toml_text, description_from_dict
from linear_models.fem import build_dof_map, modes_at_rest, structure_matrices

exu = pytest.importorskip("exudyn")

from mbs_models.coordinate_map import DOF_SLOPE, fem_coordinate_map  # noqa: E402
from mbs_models.exudyn_model import (  # noqa: E402
    DEFAULT_BEAM_ELEMENTS,
    TUBE_BEAM_ELEMENTS,
    ModelLayout,
    build_model,
    default_perturbation,
    element_segments,
    linearized_beam_system,
)

#: Exudyn's linearisation of the GenericODE2 tube against the same structure assembled on the
#: linear side: the same fem matrices, so only round-off of the null-space projection
#: (SVD of the constraint Jacobian, measured ~1e-12 relative) separates them.
SAME_MATRICES_RTOL = 1e-8
#: The 16-element fem mast against the exact transfer-matrix frequencies: the discretisation
#: error of cubic Hermite elements (O(h^4), from above); measured for the first three distinct
#: frequencies 4e-9 / 4e-7 / 5.4e-6 (clamped), 1e-9 / 1.4e-7 / 7e-7 (elastic root),
#: 2e-9 / 6e-7 / 6.8e-6 (hub), 1.5e-8 / 7.8e-7 / 9.7e-6 (stepped), so 3e-5; a wrong support
#: (pinned for clamped, a lost spring), a hub at the tip or a uniform tube moves them by percent.
FEM_MAST_RTOL = 3e-5
#: The beam-element tube (Timoshenko with rotary inertia, linear interpolation, 24 elements)
#: against the Euler-Bernoulli transfer matrix of the stepped mast: shear and rotary inertia
#: of the thick section lower the first frequency (measured -4.1e-3; -4.3e-3 with 48 elements,
#: so it is not the discretisation); 1 % separates that from the uniform tube's 31 % difference.
BEAM_ELEMENT_RTOL = 1e-2
#: "Rigid" elastic supports against pinned sleeves: k = 1e12 N/m against the glider's
#: span stiffness 12 EI/l^3 ~ 1e5 N/m leaves a compliance ~1e-7 of the span's; measured
#: frequency shifts up to 1.5e-6 relative, inside the 1e-5 the limit k -> infinity is asked to meet.
RIGID_SPRING_N_M = 1.0e12
RIGID_SPRING_RTOL = 1e-5
#: A frequency this small (Hz) is a rigid-body mode: a root rotation on 1e-6 N m/rad gives
#: 2.1e-4 Hz (one plane) and 0 (the other, round-off clipped), the first elastic mode 34 Hz.
RIGID_MODE_HZ = 1e-3


# --------------------------------------------------------------------------- descriptions

def _glider_table() -> dict:
    return tomllib.loads(default_toml_text())


def _mast_table(supports: list[dict], offset_m: float = 0.0, sections: list[dict] | None = None) -> dict:
    """The glider's tube section, material and rotor on a 1.5 m mast, 16 elements, zeta 0.5 %."""
    data = _glider_table()
    tube = {k: v for k, v in data["tube"].items() if k != "sleeve_positions_m"}
    tube.update(length_m=1.5, elements_per_span=16)
    if sections:
        tube["sections"] = sections
        tube["elements_per_span"] = 8
    data.update(tube=tube, supports=supports, damping={"modal_damping_ratio": 0.005})
    data["rotor"] = {**data["rotor"], "offset_m": offset_m}
    data.pop("rig", None)
    return data


CLAMPED = [{"x_m": 0.0, "kind": "clamped"}]
#: An elastic root of the mast: translational and rotational springs of the order of the mast's
#: own EI/L^3 ~ 7e3 N/m and EI/L ~ 1.7e4 N m/rad, so both move the frequencies by tens of percent.
ELASTIC_ROOT = [{"x_m": 0.0, "kind": "elastic", "stiffness_n_m": 5.0e4, "rotational_stiffness_n_m_rad": 2.0e4,
                 "damping_n_s_m": 30.0}]
OFFSET_M = 0.25
#: Stepped mast: a thicker first section (outer diameter 0.1 m, wall 3 mm) to 0.6 m.
STEPS = [{"x_end_m": 0.6, "outer_diameter_m": 0.1, "wall_thickness_m": 0.003}, {"x_end_m": 1.5}]


def _mast(supports=CLAMPED, offset_m=0.0, sections=None):
    return description_from_dict(_mast_table(supports, offset_m, sections))


# --------------------------------------------------------------------------- the reference

def _segment_transfer(length_m: float, ei: float, rho_a: float, omega: float) -> np.ndarray:
    """Exact field transfer matrix of a uniform Euler-Bernoulli segment at frequency omega.

    State z = (W, W', M = EI W'', V = EI W'''): W' = W', W'' = M / EI, M' = V,
    V' = EI W'''' = rho A omega^2 W, so z(l) = expm(A l) z(0).
    """
    a = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0 / ei, 0.0], [0.0, 0.0, 0.0, 1.0],
                  [rho_a * omega**2, 0.0, 0.0, 0.0]])
    return linalg.expm(a * length_m)


def _frequency_determinant(omega: float, segments, ei_name: str, root: dict, tip: tuple) -> float:
    """det of the two tip conditions over the two free root states (zero at a natural frequency).

    Root (x = 0): clamped W = W' = 0; elastic EI W''' = -k W, EI W'' = k_r W' (natural conditions).
    Tip body of mass m and rotary inertia J about its centre at distance d beyond the tip:
    centre displacement U = W + d W', EI W''' = -omega^2 m U, EI W'' = omega^2 (J W' + m d U).
    """
    t = np.eye(4)
    for seg in segments:
        t = _segment_transfer(seg.length_m, getattr(seg, ei_name), seg.mass_per_length_kg_m, omega) @ t
    if root["kind"] == "clamped":
        z0 = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    else:
        k, kr = root["stiffness_n_m"], root["rotational_stiffness_n_m_rad"]
        z0 = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, kr], [-k, 0.0]])
    zl = t @ z0  # columns: tip state per unit root unknown
    m, j, d = tip
    w, wp, mom, v = zl
    u = w + d * wp
    rows = np.array([v + omega**2 * m * u, mom - omega**2 * (j * wp + m * d * u)])
    return float(np.linalg.det(rows))


def transfer_matrix_frequencies_hz(desc, root: dict, plane: str, n: int) -> np.ndarray:
    """The first ``n`` natural frequencies (Hz) of the mast in one plane from the frequency equation."""
    ei_name = "bending_stiffness_z_n_m2" if plane == "horizontal" else "bending_stiffness_y_n_m2"
    r = desc.rotor
    tip = (r.mass_kg, r.mean_tilt_inertia_kg_m2, float(r.offset_m))
    f = lambda w: _frequency_determinant(w, desc.tube.segments, ei_name, root, tip)  # noqa: E731
    grid = 2 * np.pi * np.geomspace(0.05, 2000.0, 3000)
    vals = np.array([f(w) for w in grid])
    out = []
    for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
        if np.sign(fa) != np.sign(fb):
            out.append(optimize.brentq(f, a, b, xtol=1e-14, rtol=1e-14) / (2 * np.pi))
            if len(out) == n:
                return np.array(out)
    raise AssertionError(f"only {len(out)} roots of the frequency equation found")


# --------------------------------------------------------------------------- helpers

def _rest_frequencies_hz(lin) -> np.ndarray:
    lam = linalg.eigh(lin.stiffness, lin.mass, eigvals_only=True)
    return np.sqrt(np.clip(lam, 0.0, None)) / (2 * np.pi)


def _mbs_rest(desc, **kw):
    """Exudyn's linearisation at rest, rotor locked, dJ = 0 (the structure the references describe)."""
    return linearized_beam_system(desc.with_asymmetry_factor(0.0), **kw)


@pytest.fixture(scope="module")
def mast():
    return _mast()


# --------------------------------------------------------------------------- coordinates

def test_clamped_slopes_are_no_coordinates_in_either_model(mast):
    """The clamped root holds displacements and slopes: the map drops all four, like the fem DOF map."""
    dm = build_dof_map(mast)
    cmap = fem_coordinate_map(mast, list(range(dm.n_nodes)))
    assert cmap.labels == tuple(dm.labels())
    assert cmap.n_dof == 4 * dm.n_nodes - 4
    assert all(x > 0.0 for x in (cmap.node_x_m[n] for n in cmap.node_of_dof)), "a root coordinate is left"
    lin = _mbs_rest(mast)
    assert lin.labels == tuple(dm.labels())
    assert sum(k == DOF_SLOPE for k in lin.dof_kinds) == 2 * (dm.n_nodes - 1)


# --------------------------------------------------------------------------- (a) the clamped mast

def test_clamped_mast_at_rest_is_the_shared_structure(mast):
    """Exudyn's assembled mast (clamp constraints + GenericODE2 tube + rigid rotor) = fem M, K."""
    lin = _mbs_rest(mast)
    s = structure_matrices(mast)
    np.testing.assert_allclose(lin.mass, s.mass, rtol=SAME_MATRICES_RTOL, atol=1e-12 * np.abs(s.mass).max(),
                               err_msg="mass of the clamped mast at rest")
    np.testing.assert_allclose(lin.stiffness, s.stiffness, rtol=SAME_MATRICES_RTOL,
                               atol=1e-12 * np.abs(s.stiffness).max(), err_msg="stiffness of the clamped mast")
    np.testing.assert_allclose(_rest_frequencies_hz(lin), modes_at_rest(mast).natural_frequencies_hz,
                               rtol=SAME_MATRICES_RTOL, err_msg="rest frequencies of the clamped mast")


def test_clamped_mast_frequencies_are_the_clamped_free_beam_with_tip_body(mast):
    f_mbs = _rest_frequencies_hz(_mbs_rest(mast))
    ref = transfer_matrix_frequencies_hz(mast, CLAMPED[0], "vertical", 3)
    # stiffness_factor_z = 1: each frequency appears once per plane
    np.testing.assert_allclose(f_mbs[:6], np.repeat(ref, 2), rtol=FEM_MAST_RTOL,
                               err_msg="clamped mast against the clamped-free beam with tip mass and inertia")


# --------------------------------------------------------------------------- (b) elastic supports

def test_elastic_root_springs_give_the_spring_supported_beam():
    desc = _mast(ELASTIC_ROOT)
    f_mbs = _rest_frequencies_hz(_mbs_rest(desc))
    ref = transfer_matrix_frequencies_hz(desc, ELASTIC_ROOT[0], "vertical", 3)
    np.testing.assert_allclose(f_mbs[:6], np.repeat(ref, 2), rtol=FEM_MAST_RTOL,
                               err_msg="mast on root springs against the frequency equation")
    clamped = transfer_matrix_frequencies_hz(desc, CLAMPED[0], "vertical", 1)
    assert f_mbs[0] < 0.9 * clamped[0], "the springs should lower the first frequency well below the clamp's"
    np.testing.assert_allclose(f_mbs, modes_at_rest(desc).natural_frequencies_hz, rtol=SAME_MATRICES_RTOL,
                               err_msg="elastic root: Exudyn's spring-dampers against the linear model's springs")


def test_elastic_root_dashpot_is_the_described_one_on_the_root_displacements():
    """Damping of the linearisation minus the modal part = the support dashpot on u_y, u_z of its node."""
    desc = _mast(ELASTIC_ROOT)
    lin = _mbs_rest(desc)
    s = structure_matrices(desc.with_asymmetry_factor(0.0))
    extra = lin.damping - s.damping_modal
    expected = np.zeros_like(extra)
    for i, label in enumerate(lin.labels):
        if label in ("v@0.00", "w@0.00"):
            expected[i, i] = ELASTIC_ROOT[0]["damping_n_s_m"]
    assert np.count_nonzero(expected) == 2
    np.testing.assert_allclose(extra, expected, rtol=0.0, atol=1e-9 * np.abs(s.damping_modal).max(),
                               err_msg="support dashpot in Exudyn's linearised damping")


def test_rigid_elastic_sleeves_are_the_pinned_glider():
    data = _glider_table()
    sleeves = data["tube"].pop("sleeve_positions_m")
    data["supports"] = [{"x_m": x, "kind": "elastic", "stiffness_n_m": RIGID_SPRING_N_M} for x in sleeves]
    f_elastic = _rest_frequencies_hz(_mbs_rest(description_from_dict(data)))
    f_pinned = _rest_frequencies_hz(_mbs_rest(description_from_dict(_glider_table())))
    # the elastic model keeps the sleeve displacements as coordinates: 6 extra, very high modes
    assert f_elastic.size == f_pinned.size + 6
    np.testing.assert_allclose(f_elastic[:f_pinned.size], f_pinned, rtol=RIGID_SPRING_RTOL,
                               err_msg="elastic sleeves with k -> infinity against the pinned glider")


def test_a_nearly_free_elastic_rotation_is_a_rigid_body_mode():
    """k -> 0: an elastic root whose rotational spring is all but gone (1e-6 N m/rad; the
    description refuses exactly 0 here, a rigid-body mode) leaves the mast free to rotate
    about its root -- one near-zero frequency per plane; the rest is the beam on a
    translational spring (the frequency equation with the same root)."""
    root = {**ELASTIC_ROOT[0], "rotational_stiffness_n_m_rad": 1.0e-6}
    desc = _mast([root])
    f_mbs = _rest_frequencies_hz(_mbs_rest(desc))
    assert np.all(f_mbs[:2] < RIGID_MODE_HZ), f"expected two rigid rotations, lowest frequencies {f_mbs[:3]} Hz"
    assert f_mbs[2] > 100 * RIGID_MODE_HZ
    ref = transfer_matrix_frequencies_hz(desc, root, "vertical", 2)
    np.testing.assert_allclose(f_mbs[2:6], np.repeat(ref, 2), rtol=FEM_MAST_RTOL,
                               err_msg="elastic modes of the mast on a translational root spring")


# --------------------------------------------------------------------------- (c) the rotor on a hub

def test_rotor_offset_is_the_rigid_hub_of_the_frequency_equation():
    desc = _mast(offset_m=OFFSET_M)
    f_mbs = _rest_frequencies_hz(_mbs_rest(desc))
    ref = transfer_matrix_frequencies_hz(desc, CLAMPED[0], "vertical", 3)
    np.testing.assert_allclose(f_mbs[:6], np.repeat(ref, 2), rtol=FEM_MAST_RTOL,
                               err_msg="clamped mast with the rotor on a 0.25 m hub against the frequency equation")
    at_tip = transfer_matrix_frequencies_hz(_mast(), CLAMPED[0], "vertical", 1)
    assert f_mbs[0] < 0.9 * at_tip[0], "the hub should lower the first frequency"
    np.testing.assert_allclose(f_mbs, modes_at_rest(desc).natural_frequencies_hz, rtol=SAME_MATRICES_RTOL,
                               err_msg="rotor offset: Exudyn's hub marker against the linear model's transformation")


def test_rotor_initial_state_follows_the_hub():
    """A tip slope at t = 0 puts the rotor centre at w + d w' (and its velocity at w_t + d w'_t)."""
    desc = _mast(offset_m=OFFSET_M)
    y0, yd0 = default_perturbation(desc)
    h = build_model(desc, 1125.0, initial_state=(y0, yd0))
    q = np.asarray(h.mbs.GetNodeOutput(h.rotor_node, exu.OutputVariableType.Displacement))
    v = np.asarray(h.mbs.GetNodeOutput(h.rotor_node, exu.OutputVariableType.Velocity))
    (iv, iw), (jv, jw) = h.beam_map.tip_displacements, h.beam_map.tip_slopes
    # small rotations: first-order kinematics of the hub (the state is ~1e-6, second order ~1e-12)
    np.testing.assert_allclose(q[1:], [y0[iv] + OFFSET_M * y0[jv], y0[iw] + OFFSET_M * y0[jw]], rtol=0,
                               atol=1e-11, err_msg="rotor centre displacement on the hub")
    np.testing.assert_allclose(v[1:], [yd0[iv] + OFFSET_M * yd0[jv], yd0[iw] + OFFSET_M * yd0[jw]], rtol=0,
                               atol=1e-9, err_msg="rotor centre velocity on the hub")
    # exactly (finite rotation): rotor centre = tip position + R_tip (d, 0, 0), the rigid hub
    ovt = exu.OutputVariableType
    p_tip = np.asarray(h.mbs.GetNodeOutput(h.tube_nodes[-1], ovt.Position))
    r_tip = np.asarray(h.mbs.GetNodeOutput(h.tube_nodes[-1], ovt.RotationMatrix)).reshape(3, 3)
    p_rot = np.asarray(h.mbs.GetNodeOutput(h.rotor_node, ovt.Position))
    np.testing.assert_allclose(p_rot, p_tip + r_tip @ [OFFSET_M, 0.0, 0.0], rtol=0, atol=1e-15,
                               err_msg="rotor node off the rigid hub at t = 0")


def test_beam_tube_mass_without_the_rotor_does_not_depend_on_the_hub():
    """beam_tube_linearization removes the rotor on its hub, m [[1, d], [d, d^2]] + J_m on the tip
    (displacement, slope): what is left is the tube's own mass, the same with or without a hub."""
    from mbs_models.exudyn_model import beam_tube_linearization

    on_hub = beam_tube_linearization(_mast(offset_m=OFFSET_M))
    at_tip = beam_tube_linearization(_mast())
    assert on_hub.labels == at_tip.labels
    np.testing.assert_allclose(on_hub.mass_tube, at_tip.mass_tube, rtol=0.0,
                               atol=SAME_MATRICES_RTOL * np.abs(at_tip.mass_tube).max(),
                               err_msg="beam-element tube mass with the rotor on a hub removed")
    i, j = on_hub.tip_displacements[1], on_hub.tip_slopes[1]
    r = _mast().rotor
    assert abs((on_hub.mass - at_tip.mass)[i, j] - r.mass_kg * OFFSET_M) < 1e-9, "hub coupling m d missing"


# --------------------------------------------------------------------------- sections, beam elements

def test_beam_elements_take_each_sections_properties():
    desc = _mast(sections=STEPS)
    layout = ModelLayout.build(desc, TUBE_BEAM_ELEMENTS, DEFAULT_BEAM_ELEMENTS)
    segs = element_segments(desc, layout.geometry.node_x_m)
    x = np.asarray(layout.geometry.node_x_m)
    mids = 0.5 * (x[1:] + x[:-1])
    assert [int(m > 0.6) for m in mids] == list(segs)
    lin = _mbs_rest(desc, tube=TUBE_BEAM_ELEMENTS, n_elements=DEFAULT_BEAM_ELEMENTS, coordinates="lateral")
    f_beam = _rest_frequencies_hz(lin)[0]
    ref = transfer_matrix_frequencies_hz(desc, CLAMPED[0], "vertical", 1)[0]
    uniform = transfer_matrix_frequencies_hz(_mast(), CLAMPED[0], "vertical", 1)[0]
    assert abs(uniform / ref - 1.0) > 5 * BEAM_ELEMENT_RTOL, "the step must matter for this test to mean anything"
    np.testing.assert_allclose(f_beam, ref, rtol=BEAM_ELEMENT_RTOL,
                               err_msg="beam-element stepped mast against the stepped Euler-Bernoulli beam")


def test_stepped_generic_ode2_tube_is_the_stepped_beam():
    desc = _mast(sections=STEPS)
    f_mbs = _rest_frequencies_hz(_mbs_rest(desc))
    ref = transfer_matrix_frequencies_hz(desc, CLAMPED[0], "vertical", 3)
    np.testing.assert_allclose(f_mbs[:6], np.repeat(ref, 2), rtol=FEM_MAST_RTOL,
                               err_msg="stepped GenericODE2 mast against the stepped frequency equation")


# --------------------------------------------------------------------------- the harness on the mast

#: Speeds inside the unstable band of the inertia asymmetry (dJ) of each mast, found with the
#: linear prediction (Floquet, in 25 and 4 rpm steps: 785 rpm in [760, 810) for the mast, whose
#: band is 778.7-791.0 rpm in the rotating frame; 644 rpm in [640, 652) for the mast with the
#: hub); each test asserts that the prediction is
#: unstable there, so a moved band fails loudly instead of testing a stable point.
MAST_BAND_RPM = 785.0
HUB_MAST_BAND_RPM = 644.0


def _validate_unstable_point(desc, speed_rpm: float) -> None:
    from comparisons.harness.validation import validate_speed
    from comparisons.results.verdict_words import AGREE

    entry = validate_speed(desc, speed_rpm)
    assert entry["status"] == "ok", entry.get("message")
    assert entry["predicted_stable"] is False, "the speed is meant to lie in the predicted unstable band"
    assert entry["verdict"] == AGREE, entry["reasons"]
    assert entry["identified_stable"] is False


@pytest.mark.slow
def test_validate_one_speed_in_the_band_of_the_mast(mast):
    """Harness on the clamped mast at one speed (measured: agree, leading delta 5e-5 1/s, 127 s)."""
    _validate_unstable_point(mast, MAST_BAND_RPM)


@pytest.mark.slow
def test_validate_one_speed_in_the_band_of_the_mast_with_a_hub():
    """Harness on the clamped mast with the rotor on a 0.25 m hub: the hub's gyroscopic and
    parametric terms come from Exudyn's rigid body on its body marker, the linear model's from
    its hub transformation."""
    _validate_unstable_point(_mast(offset_m=OFFSET_M), HUB_MAST_BAND_RPM)
