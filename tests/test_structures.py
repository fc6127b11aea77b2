"""Structures beyond the glider: tube sections, clamped / pinned / elastic supports, the rotor offset.

Reference values come from closed forms (a stepped cantilever's tip deflection, Eq. (1) from an
independent eigen-solve), from the glider's own pinned model (stiff springs must reproduce it) and
from an independent construction of the same physics (an offset hub as an extra, near-rigid tube
segment) -- never from the code path under test itself.
"""

from __future__ import annotations

import dataclasses
import tomllib

import numpy as np
import pytest
from scipy import linalg

from comparisons.cli import main
from linear_models.fem import (
    assemble_tube,
    build_dof_map,
    structure_matrices,
    support_damping,
    support_stiffness,
)
from linear_models.fine_mesh import leading_exponent
from linear_models.mesh_policy import is_fine
from linear_models.reduction import plane_modes
from linear_models.rotating_frame import exact_unstable_bands, rotating_frame_exponents
from linear_models.rotor import glider_system, speed_rad_s, unbalance_force
from physical_description import (
    EXAMPLES,
    DescriptionError,
    SupportSpec,
    TubeSectionSpec,
    default_description,
    default_toml_text,
    description_from_dict,
    dumps_description,
    example_description,
    load_description,
)
from physical_description.variants import apply_overrides

#: Stiff springs (1e12 N/m) against the glider's pinned sleeves: the springs' compliance is
#: ~1e-8 of the tube's (measured: first five frequencies per plane off by <= 1.5e-6, band edges
#: by 1.2e-7); the required agreement is 1e-5 (the pinned glider is the reference).
RIGID_SPRING_N_M = 1.0e12
RIGID_RTOL = 1.0e-5
#: A rotor offset against the same rotor at the end of an extra near-rigid tube segment (E 1e13 Pa,
#: a 10 m thin-walled section: EI 1.6e5 times the tube's, 6e-5 kg over 0.2 m against the 2.8 kg
#: rotor): the segment's flexibility and mass shift the frequencies by ~1e-5 (measured); the required
#: agreement is 1e-4. The static response to the unbalance force agrees to 8e-9 (measured).
OFFSET_RTOL = 1.0e-4
#: The Hermite cubic beam element is exact for a static tip load on a piecewise-uniform cantilever
#: (the deflection is a cubic per element): round-off only.
STATIC_RTOL = 1.0e-10
#: Phi^T B Phi = diag(2 zeta omega) on a 16-DOF pencil with springs: eigh round-off.
MODAL_ATOL_REL = 1.0e-9
#: Soft springs (rigid-body limit): omega^2 of a mode on springs is linear in k while k is far
#: below the tube's bending stiffness (1e-2 and 1 N/m against ~1e5 N/m): sqrt(100) = 10 to ~1e-5.
SOFT_RATIO_RTOL = 1.0e-4
#: Near-rigid modes (the glider on three 1e-2 N/m springs): the leading exponent at 1000 rpm, Hill on
#: the modal basis, measured -2.1e-6 1/s; 1e-4 is a margin of ~50 on it, still far below the flexible
#: modes' decay rates (zeta omega = 2.5 1/s for the 19.75 Hz mode at zeta = 2 %).
NEAR_RIGID_EXPONENT_1_S = 1.0e-4
#: Copied values, no arithmetic (a spring or dashpot as given, the unbalance moment): exact.
EXACT = 0.0
#: (B_modal + C) - B_modal recovers the dashpot C up to the round-off of the sum at B's scale.
SUM_RTOL = 1.0e-12
#: Soft springs of 1e-2 N/m: the rigid-body modes lie below this, Hz (measured 0.0060 and 0.0127 Hz) ...
RIGID_BODY_BELOW_HZ = 0.1
#: ... and the first bending mode stays near the pinned glider's 19.75 Hz, above this.
BENDING_ABOVE_HZ = 10.0
SPEED_IN_BAND_RPM = 1299.2855  # the glider's band peak (README)


def _glider_dict() -> dict:
    return tomllib.loads(default_toml_text())


def _with_supports(supports: list[dict], **tube) -> dict:
    d = _glider_dict()
    del d["tube"]["sleeve_positions_m"]
    if "length_m" in tube:  # the glider's stations are on its 3.8 m tube: the defaults follow the new one
        del d["rig"]
    d["tube"].update(tube)
    d["supports"] = supports
    return d


def _elastic_glider(k: float, c: float = 0.0) -> object:
    return description_from_dict(_with_supports(
        [{"x_m": x, "kind": "elastic", "stiffness_n_m": k, "damping_n_s_m": c} for x in (0.0, 1.5, 3.0)]))


# -- the description: errors name the key and the index --------------------------------------------
PINNED3 = [{"x_m": 0.0, "kind": "pinned"}, {"x_m": 1.5, "kind": "pinned"}, {"x_m": 3.0, "kind": "pinned"}]


@pytest.mark.parametrize("change, key", [
    (lambda d: d["supports"][2].update(x_m=4.1), "supports[2].x_m = 4.1: outside the tube [0, 3.8]"),
    (lambda d: d["supports"][1].update(kind="hinged"), "supports[1].kind = 'hinged': unknown kind"),
    (lambda d: d["supports"][0].update(stiffness_n_m=1.0e6), "supports[0].stiffness_n_m = 1000000.0: only an elastic"),
    (lambda d: d["supports"][0].update(kind="elastic", stiffness_n_m=-1.0), "supports[0].stiffness_n_m = -1.0: must be >= 0"),
    (lambda d: d["supports"][0].update(kind="elastic", damping_n_s_m=float("nan")), "supports[0].damping_n_s_m = nan"),
    (lambda d: d["supports"][2].update(x_m=1.5), "supports[2].x_m = 1.5: the same position as supports[1]"),
    (lambda d: d["supports"][1].update(bogus=1), "unknown key 'supports[1].bogus'"),
    (lambda d: d["supports"][1].pop("kind"), "missing key 'supports[1].kind'"),
    (lambda d: d["tube"].update(sleeve_positions_m=[0.0, 1.5]), "tube.sleeve_positions_m = [0.0, 1.5]: give either"),
    (lambda d: d["tube"].update(sections=[{"x_end_m": 1.5}, {"x_end_m": 1.0}]),
     "tube.sections[1].x_end_m = 1.0: must be greater than tube.sections[0].x_end_m"),
    (lambda d: d["tube"].update(sections=[{"x_end_m": 1.5}, {"x_end_m": 3.7}]),
     "tube.sections[1].x_end_m = 3.7: the sections must cover the tube exactly"),
    (lambda d: d["tube"].update(sections=[{"x_end_m": 3.8, "outer_diameter_m": 80.0}]),
     "tube.sections[0].outer_diameter_m = 80.0: outside the plausible range"),
    (lambda d: d["tube"].update(sections=[{"x_end_m": 3.8, "wall_thickness_m": 0.05}]),
     "tube.sections[0].wall_thickness_m = 0.05: the section's wall"),
    (lambda d: d["rotor"].update(offset_m=-0.1), "rotor.offset_m = -0.1: must be >= 0"),
    (lambda d: d["supports"].append({"x_m": 3.8, "kind": "pinned"}),
     "supports[3].x_m = 3.8: a pinned support at the rotor end, which must be free"),
    (lambda d: d["supports"][2].update(x_m=3.8, kind="clamped"),
     "supports[2].x_m = 3.8: a clamped support at the rotor end, which must be free"),
])
def test_bad_structures_name_the_key_and_index(change, key):
    d = _with_supports([dict(s) for s in PINNED3])
    change(d)
    with pytest.raises(DescriptionError) as exc:
        description_from_dict(d)
    assert str(exc.value).startswith(key) or key in str(exc.value), str(exc.value)


@pytest.mark.parametrize("change, says", [
    (lambda d: d["supports"].append({"x_m": 1.5000000001, "kind": "pinned"}),
     "supports[3].x_m = 1.5000000001: 1e-10 m from supports[1].x_m = 1.5; spans shorter than 0.00038 m"),
    (lambda d: d["tube"].update(sections=[{"x_end_m": 1.5000000001}, {"x_end_m": 3.8}]),
     "tube.sections[0].x_end_m = 1.5000000001: 1e-10 m from supports[1].x_m = 1.5"),
    (lambda d: d["tube"].update(sections=[{"x_end_m": 3.7999999999}, {"x_end_m": 3.8}]),
     "tube.sections[0].x_end_m = 3.7999999999: 1e-10 m from tube.length_m = 3.8"),
    (lambda d: d["supports"][0].update(x_m=1.0e-10), "supports[0].x_m = 1e-10: 1e-10 m from the tube's root x = 0.0"),
])
def test_span_ends_closer_than_the_minimum_span_are_refused_naming_the_later_key(change, says):
    """The minimum span is MIN_SPAN_FRACTION = 1e-4 of the length (0.00038 m on the glider's 3.8 m tube)."""
    d = _with_supports([dict(s) for s in PINNED3])
    change(d)
    with pytest.raises(DescriptionError) as exc:
        description_from_dict(d)
    assert str(exc.value).startswith(says), str(exc.value)


def test_span_ends_at_the_same_x_or_a_minimum_span_apart_are_accepted():
    d = _with_supports([dict(s) for s in PINNED3], sections=[{"x_end_m": 1.5}, {"x_end_m": 1.5 + 3.8e-4},
                                                             {"x_end_m": 3.8}])
    assert description_from_dict(d).span_ends_m == (0.0, 1.5, 1.5 + 3.8e-4, 3.0, 3.8)


@pytest.mark.parametrize("supports, says", [
    ([{"x_m": 0.0, "kind": "pinned"}], "rigid-body rotation mode"),
    ([{"x_m": 0.0, "kind": "elastic", "stiffness_n_m": 0.0}, {"x_m": 1.5, "kind": "elastic"}],
     "rigid-body translation mode"),
    ([{"x_m": 0.0, "kind": "elastic", "stiffness_n_m": 1.0e6}], "rigid-body rotation mode"),
    ([{"x_m": x, "kind": "elastic", "stiffness_n_m": 1.0e-300} for x in (0.0, 1.5, 3.0)],
     "a softer spring is a rigid-body mode to round-off"),
    ([{"x_m": 0.0, "kind": "pinned"}, {"x_m": 1.5, "kind": "elastic", "stiffness_n_m": 1.0e-300}],
     "rigid-body rotation mode"),
])
def test_supports_that_leave_a_rigid_body_mode_are_refused(supports, says):
    with pytest.raises(DescriptionError, match=says):
        description_from_dict(_with_supports(supports))


def test_an_empty_supports_list_without_sleeves_names_both_alternatives():
    with pytest.raises(DescriptionError, match=r"missing key 'tube.sleeve_positions_m' .* at least one \[\[supports\]\]"):
        description_from_dict(_with_supports([]))


def test_one_clamp_or_a_spring_with_a_rotational_spring_holds_the_tube():
    description_from_dict(_with_supports([{"x_m": 0.0, "kind": "clamped"}]))
    description_from_dict(_with_supports([{"x_m": 0.0, "kind": "elastic", "stiffness_n_m": 1e6,
                                           "rotational_stiffness_n_m_rad": 1e4}]))


def test_an_elastic_support_at_the_rotor_end_is_a_spring_on_the_free_tip():
    d = description_from_dict(_with_supports([*PINNED3, {"x_m": 3.8, "kind": "elastic", "stiffness_n_m": 1.0e5}]))
    s = structure_matrices(d)
    tip = list(s.dofs.tip_displacements)
    assert min(tip) >= 0 and np.all(np.diag(s.stiffness - s.stiffness_tube)[tip] == 1.0e5), tip


def test_a_held_rotor_end_that_bypassed_the_description_is_an_internal_error_not_a_wrong_dof():
    """A Description built without validation (the dataclass alone) with the tip pinned: fem refuses
    it instead of putting the rotor on index -1, i.e. on the last free DOF."""
    d0 = default_description()
    bad = dataclasses.replace(d0, tube=dataclasses.replace(d0.tube, sleeve_positions_m=()),
                              supports=(SupportSpec(0.0, "pinned"), SupportSpec(3.8, "pinned")))
    with pytest.raises(RuntimeError, match="rotor node's displacements are held"):
        structure_matrices(bad)


def test_default_sensors_stay_apart_with_an_elastic_support_at_the_tip():
    """The overhang station is taken from the outermost support short of the tip, not the tip spring."""
    d = description_from_dict(_with_supports([{"x_m": 0.0, "kind": "clamped"},
                                              {"x_m": 1.5, "kind": "elastic", "stiffness_n_m": 1.0e5}],
                                             length_m=1.5))
    assert d.rig.sensor_positions_m == (1.5, 0.75), d.rig.sensor_positions_m
    g = _with_supports([*PINNED3, {"x_m": 3.8, "kind": "elastic", "stiffness_n_m": 1.0e5}])
    del g["rig"]
    assert description_from_dict(g).rig.sensor_positions_m == (3.8, 3.4)


def test_two_sensors_at_one_position_are_refused():
    g = _with_supports([dict(s) for s in PINNED3])
    g["rig"]["sensor_positions_m"] = [3.8, 3.8]
    with pytest.raises(DescriptionError, match=r"^rig.sensor_positions_m\[1\] = 3.8: the same position as "
                                               r"rig.sensor_positions_m\[0\]"):
        description_from_dict(g)


def test_bad_support_exits_2_with_one_line(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text(dumps_description(description_from_dict(_with_supports(PINNED3))).replace("x_m = 3.0", "x_m = 4.1"))
    rc = main(["model", "--config", str(p), "--no-convergence"])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "supports[2].x_m = 4.1" in err, err


def test_the_default_writes_exactly_the_keys_it_always_did():
    """No new key in the default's TOML or its to_dict (so every JSON output that holds it is unchanged)."""
    d = default_description().to_dict()
    assert list(d) == ["tube", "rotor", "damping", "rig"]
    assert list(d["tube"]) == ["youngs_modulus_pa", "density_kg_m3", "outer_diameter_m", "wall_thickness_m",
                               "added_mass_kg_per_m", "sleeve_positions_m", "length_m", "elements_per_span",
                               "stiffness_factor_z"]
    assert list(d["rotor"]) == ["mass_kg", "polar_inertia_kg_m2", "mean_tilt_inertia_kg_m2",
                                "inertia_asymmetry_kg_m2"]


@pytest.mark.parametrize("name", list(EXAMPLES))
def test_examples_load_and_survive_dumps_and_load(tmp_path, name):
    d = example_description(name)
    p = tmp_path / f"{name}.toml"
    p.write_text(dumps_description(d), encoding="utf-8")
    assert load_description(p) == d


def test_init_example_and_list(tmp_path, capsys):
    assert main(["init", "--list"]) == 0
    out = capsys.readouterr().out
    assert all(n in out for n in ("glider", "mast", "stepped"))
    p = tmp_path / "m.toml"
    assert main(["init", str(p), "--example", "mast"]) == 0
    assert load_description(p) == example_description("mast") and "#" in p.read_text()
    assert main(["init", str(tmp_path / "x.toml"), "--example", "boom"]) == 2
    assert "--example = 'boom'" in capsys.readouterr().err


def test_variants_address_supports_and_sections():
    base = example_description("stepped")
    v = apply_overrides(base, {"supports[1].stiffness_n_m": 3.0e6, "tube.sections[0].wall_thickness_m": 0.0025,
                               "rotor.offset_m": 0.2})
    assert v.supports[1].stiffness_n_m == 3.0e6 and v.tube.sections[0].wall_thickness_m == 0.0025
    assert v.rotor.offset_m == 0.2 and v.supports[0] == base.supports[0]
    with pytest.raises(DescriptionError, match=r"supports\[7\]\.x_m"):
        apply_overrides(base, {"supports[7].x_m": 1.0})


@pytest.mark.parametrize("kind", ["pinned", "clamped"])
def test_a_variant_makes_an_elastic_support_rigid_and_back(kind):
    """Rubber sleeves against rigid ones: the kind alone changes, the base's springs and dashpots go."""
    base = example_description("stepped")
    v = apply_overrides(base, {"supports[0].kind": kind, "supports[1].kind": "pinned"})
    assert v.supports[0] == SupportSpec(0.0, kind) and v.supports[1] == SupportSpec(1.5, "pinned")
    assert v.supports[2] == base.supports[2]
    assert apply_overrides(v, {"supports[0].kind": "elastic", "supports[0].stiffness_n_m": 2.0e6}).supports[0] == \
        SupportSpec(0.0, "elastic", stiffness_n_m=2.0e6)
    with pytest.raises(DescriptionError, match=r"supports\[0\]\.stiffness_n_m = 1000000.0: only an elastic"):
        apply_overrides(base, {"supports[0].kind": kind, "supports[0].stiffness_n_m": 1.0e6})


# -- the mesh and the matrices ---------------------------------------------------------------------
def test_pinned_supports_are_the_sleeve_model_bit_for_bit():
    d0 = default_description()
    d1 = description_from_dict(_with_supports(PINNED3))
    s0, s1 = structure_matrices(d0), structure_matrices(d1)
    assert build_dof_map(d0) == build_dof_map(d1)
    for name in ("mass", "stiffness", "damping", "mass_tube"):
        assert np.array_equal(getattr(s0, name), getattr(s1, name)), name


def test_sections_equal_to_the_tube_change_nothing():
    d0 = default_description()
    d1 = dataclasses.replace(d0, tube=dataclasses.replace(d0.tube, sections=(TubeSectionSpec(1.5),
                                                                              TubeSectionSpec(3.8))))
    assert np.array_equal(structure_matrices(d0).stiffness, structure_matrices(d1).stiffness)
    assert np.array_equal(structure_matrices(d0).mass, structure_matrices(d1).mass)


def test_stepped_cantilever_tip_deflection_is_the_closed_form():
    """Clamped at 0, EI1 on [0, a], EI2 on [a, L], tip force P (both planes):
    delta = P [(L^3 - (L - a)^3) / (3 EI1) + (L - a)^3 / (3 EI2)] (integral of M(x)(L - x)/EI(x))."""
    d = description_from_dict(_with_supports(
        [{"x_m": 0.0, "kind": "clamped"}], length_m=1.5, elements_per_span=3,
        sections=[{"x_end_m": 0.6, "wall_thickness_m": 0.004, "youngs_modulus_pa": 2.1e11}, {"x_end_m": 1.5}]))
    t = assemble_tube(d)
    seg = d.tube.segments
    ei1, ei2 = seg[0].bending_stiffness_y_n_m2, seg[1].bending_stiffness_y_n_m2
    length, a, p = 1.5, 0.6, 1.0
    want = p * ((length**3 - (length - a) ** 3) / (3 * ei1) + (length - a) ** 3 / (3 * ei2))
    dm = t.dofs
    f = np.zeros(dm.n_dof)
    f[list(dm.tip_displacements)] = p
    got = np.linalg.solve(t.stiffness, f)[list(dm.tip_displacements)]
    np.testing.assert_allclose(got, [want, want], rtol=STATIC_RTOL, err_msg="stepped cantilever tip deflection")
    assert dm.clamped_nodes == (0,) and dm.index(0, 0, 1) == -1 and dm.index(1, 0, 0) == -1


def test_springs_and_dashpots_sit_where_the_supports_are():
    s = structure_matrices(_elastic_glider(2.0e6, 150.0))
    dm = s.dofs
    assert dm.sleeve_nodes == () and dm.n_dof == 16
    nodes = [dm.node_x_m.index(x) for x in (0.0, 1.5, 3.0)]
    disp = sorted(dm.index(p, n, 0) for p in range(2) for n in nodes)
    k_extra = s.stiffness - s.stiffness_tube
    np.testing.assert_allclose(np.diag(k_extra)[disp], 2.0e6, rtol=EXACT, err_msg="springs on the displacements")
    assert np.count_nonzero(k_extra) == len(disp)
    c_extra = s.damping - s.damping_modal
    np.testing.assert_allclose(np.diag(c_extra)[disp], 150.0, rtol=SUM_RTOL, err_msg="dashpots on the displacements")
    np.testing.assert_allclose(support_damping(_elastic_glider(2.0e6, 150.0), dm)[np.ix_(disp, disp)],
                               150.0 * np.eye(len(disp)), rtol=EXACT, err_msg="support_damping")
    assert np.array_equal(support_stiffness(_elastic_glider(2.0e6, 150.0), dm), k_extra)


def test_modal_damping_is_eq1_of_the_sprung_structure():
    """Phi^T B_modal Phi = diag(2 zeta omega_i), Phi the mass-normalised modes of (M, K with springs),
    from an independent generalised eigen-solve."""
    d = _elastic_glider(2.0e6, 150.0)
    s = structure_matrices(d)
    lam, phi = linalg.eigh(s.stiffness, s.mass)
    got = phi.T @ s.damping_modal @ phi
    want = np.diag(2.0 * d.damping.modal_damping_ratio * np.sqrt(lam))
    np.testing.assert_allclose(got, want, atol=MODAL_ATOL_REL * np.max(want), err_msg="Eq. (1) with springs")


def test_without_elastic_supports_the_split_parts_are_the_whole():
    s = structure_matrices(example_description("mast"))
    assert s.stiffness_tube is s.stiffness and s.damping_modal is s.damping


# -- stiff springs: the pinned glider; soft springs: rigid-body modes ------------------------------
def test_stiff_springs_reproduce_the_pinned_glider():
    d0, d1 = default_description(), _elastic_glider(RIGID_SPRING_N_M)
    f0, f1 = plane_modes(d0).frequencies_hz, plane_modes(d1).frequencies_hz
    for p in range(2):
        np.testing.assert_allclose(f1[p][:5], f0[p][:5], rtol=RIGID_RTOL, err_msg=f"plane {p} frequencies")
    b0 = exact_unstable_bands(d0, 1280.0, 1320.0, 2.0, 1e-6)
    b1 = exact_unstable_bands(d1, 1280.0, 1320.0, 2.0, 1e-6)
    assert len(b0) == len(b1) == 1
    np.testing.assert_allclose(b1[0], b0[0], rtol=RIGID_RTOL, err_msg="band edges (rotating frame)")
    # the harness's own route for elastic supports: Hill on the modal basis
    assert is_fine(d1)
    r0 = rotating_frame_exponents(d0, SPEED_IN_BAND_RPM).max_real_exponent
    r1 = leading_exponent(d1, SPEED_IN_BAND_RPM).hill.max_real_exponent
    np.testing.assert_allclose(r1, r0, rtol=RIGID_RTOL, err_msg="leading exponent at the band peak")


def test_full_model_floquet_is_refused_only_for_a_support_mode_above_its_frequency_limit():
    """Rubber mounts (the stepped example, highest mode 672 Hz on the glider's sleeves) may use the full
    model's Floquet solve; 1e12 N/m springs (a support mode at 3.7e5 Hz, where it overflows) may not."""
    from comparisons.results.limits import FLOQUET_MAX_FREQUENCY_HZ, UsageError, check_floquet_size

    check_floquet_size(example_description("stepped"))
    check_floquet_size(_elastic_glider(2.0e6, 100.0))
    with pytest.raises(UsageError, match=f"above {FLOQUET_MAX_FREQUENCY_HZ:g} Hz"):
        check_floquet_size(_elastic_glider(RIGID_SPRING_N_M))


def test_soft_springs_give_the_rigid_body_modes_and_the_harness_calls_them_not_unstable():
    """All three sleeves on springs -> 0: per plane a translation and a rotation mode, omega ~ sqrt(k)."""
    lo = plane_modes(_elastic_glider(1.0e-2)).frequencies_hz
    hi = plane_modes(_elastic_glider(1.0)).frequencies_hz
    for p in range(2):
        assert np.all(lo[p][:2] < RIGID_BODY_BELOW_HZ) and lo[p][2] > BENDING_ABOVE_HZ, lo[p][:3]
        np.testing.assert_allclose(hi[p][:2] / lo[p][:2], 10.0, rtol=SOFT_RATIO_RTOL,
                                   err_msg=f"plane {p}: rigid-body modes on springs, omega proportional to sqrt(k)")
    r = leading_exponent(_elastic_glider(1.0e-2), 1000.0).hill
    assert not r.stability.is_unstable and abs(r.max_real_exponent) < NEAR_RIGID_EXPONENT_1_S, r.max_real_exponent


# -- the rotor offset --------------------------------------------------------------------------------
def test_offset_zero_is_todays_model_bit_for_bit():
    d = _glider_dict()
    d["rotor"]["offset_m"] = 0.0
    d1, d0 = description_from_dict(d), default_description()
    s0, s1 = structure_matrices(d0), structure_matrices(d1)
    for name in ("mass", "stiffness", "damping"):
        assert np.array_equal(getattr(s0, name), getattr(s1, name)), name
    p0, p1 = glider_system(d0, 1300.0), glider_system(d1, 1300.0)
    for which in ("mass", "damping", "stiffness"):
        for k in (0, 1):
            assert np.array_equal(p0.coefficient(which, k), p1.coefficient(which, k)), (which, k)


def _offset_pair(a: float):
    """(the glider with rotor.offset_m = a, the glider with a near-rigid massless tube segment of length a)."""
    d = _glider_dict()
    d["rotor"]["offset_m"] = a
    with_offset = description_from_dict(d)
    d = _glider_dict()
    d["tube"]["length_m"] = 3.8 + a
    d["tube"]["sections"] = [{"x_end_m": 3.8},
                             {"x_end_m": 3.8 + a, "youngs_modulus_pa": 1.0e13, "outer_diameter_m": 10.0,
                              "wall_thickness_m": 1.0e-6, "density_kg_m3": 10.0, "added_mass_kg_per_m": 0.0}]
    del d["rig"]
    return with_offset, description_from_dict(d)


def test_offset_matches_a_near_rigid_extra_segment():
    off, seg = _offset_pair(0.2)
    f_off, f_seg = plane_modes(off).frequencies_hz, plane_modes(seg).frequencies_hz
    for p in range(2):
        np.testing.assert_allclose(f_off[p][:4], f_seg[p][:4], rtol=OFFSET_RTOL, err_msg=f"plane {p} frequencies")
    f0 = plane_modes(default_description()).frequencies_hz[0][0]
    assert f_off[0][0] < f0 * (1 - 10 * OFFSET_RTOL)  # the offset matters at this tolerance
    for rpm in (1100.0, 1250.0):
        e_off = rotating_frame_exponents(off, rpm).max_real_exponent
        e_seg = rotating_frame_exponents(seg, rpm).max_real_exponent
        np.testing.assert_allclose(e_off, e_seg, rtol=OFFSET_RTOL, err_msg=f"leading exponent at {rpm} rpm")
    # the band at zeta = 0.5 % (the 0.2 m hub lowers the critical speed, at 2 % the band closes)
    b_off = exact_unstable_bands(off.with_damping_ratio(0.005), 900.0, 1500.0, 4.0, 1e-4)
    b_seg = exact_unstable_bands(seg.with_damping_ratio(0.005), 900.0, 1500.0, 4.0, 1e-4)
    assert len(b_off) == len(b_seg) == 1
    np.testing.assert_allclose(b_off[0], b_seg[0], rtol=OFFSET_RTOL, err_msg="band edges")


def test_offset_unbalance_response_matches_the_force_at_the_end_of_an_extra_segment():
    """The unbalance on the offset rotor's centre, T^T (f, 0) on the tip, against the plain force f at
    the end node of the near-rigid extra segment: the tube's static displacement and slope at x = 3.8
    must agree (a moment of the wrong sign or size is off by ~50 %, measured)."""
    off, seg = _offset_pair(0.2)
    om = speed_rad_s(1000.0)
    responses = []
    for d, offset in ((off, 0.2), (seg, 0.0)):
        t = assemble_tube(d)
        dm = t.dofs
        f = unbalance_force(dm.n_dof, dm.tip_displacements, 1e-4, om, tip_slopes=dm.tip_slopes, offset_m=offset)
        q = np.linalg.solve(t.stiffness, f)
        node = dm.node_x_m.index(3.8)
        responses.append(q[[dm.index(p, node, kind) for p in range(2) for kind in range(2)]])
    np.testing.assert_allclose(responses[0], responses[1], rtol=OFFSET_RTOL,
                               err_msg="(v, v', w, w') at x = 3.8: offset hub vs extra segment")


def test_a_campaign_plan_varies_a_support_and_a_section():
    from pathlib import Path

    from comparisons.campaign.plan import plan_from_dict

    examples = Path(__file__).resolve().parents[1] / "physical_description" / "examples"
    plan = plan_from_dict({"base": "stepped.toml",
                           "grid": {"supports[1].stiffness_n_m": [1.0e6, 4.0e6],
                                    "tube.sections[0].wall_thickness_m": [0.0025, 0.003]},
                           "run": {"speeds_rpm": "900:1300:5", "mbs_speeds": "none"}}, base_dir=examples)
    got = sorted((v.description.supports[1].stiffness_n_m, v.description.tube.sections[0].wall_thickness_m)
                 for v in plan.variants)
    assert got == [(1.0e6, 0.0025), (1.0e6, 0.003), (4.0e6, 0.0025), (4.0e6, 0.003)]
