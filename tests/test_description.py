"""The shared physical description: parsing, validation, round trip."""

import copy
import dataclasses
import math

import pytest

from physical_description import (
    DescriptionError,
    default_description,
    default_toml_text,
    description_from_dict,
    dumps_description,
    load_description,
)
import tomllib


def _base() -> dict:
    return tomllib.loads(default_toml_text())


def test_default_matches_issue_values():
    d = default_description()
    assert d.tube.outer_diameter_m == 0.080
    assert d.tube.wall_thickness_m == 0.001924768
    assert d.tube.sleeve_positions_m == (0.0, 1.5, 3.0)
    assert d.rotor.inertia_asymmetry_kg_m2 == 0.066
    assert d.damping.modal_damping_ratio == 0.02


def test_section_properties_closed_form():
    t = default_description().tube
    ro, ri = 0.04, 0.04 - 0.001924768
    assert math.isclose(t.area_m2, math.pi * (ro**2 - ri**2), rel_tol=1e-14)
    assert math.isclose(t.second_moment_m4, math.pi / 4 * (ro**4 - ri**4), rel_tol=1e-14)


@pytest.mark.parametrize(
    "mutate, key",
    [
        (lambda c: c["tube"].update(colour="red"), "tube.colour"),
        (lambda c: c.update(extra={}), "extra"),
        (lambda c: c["tube"].pop("length_m"), "tube.length_m"),
        (lambda c: c["tube"].update(length_m=-1.0), "tube.length_m"),
        (lambda c: c["tube"].update(length_m="3.8 m"), "tube.length_m"),
        (lambda c: c["tube"].update(outer_diameter_m=80.0), "tube.outer_diameter_m"),
        (lambda c: c["tube"].update(youngs_modulus_pa=70.0), "tube.youngs_modulus_pa"),
        (lambda c: c["tube"].update(wall_thickness_m=0.05), "tube.wall_thickness_m"),
        (lambda c: c["tube"].update(sleeve_positions_m=[0.0, 1.5, 4.0]), "tube.sleeve_positions_m[2]"),
        (lambda c: c["tube"].update(sleeve_positions_m=[0.0, 3.0, 1.5]), "tube.sleeve_positions_m"),
        (lambda c: c["tube"].update(elements_per_span=1.5), "tube.elements_per_span"),
        (lambda c: c["rotor"].update(inertia_asymmetry_kg_m2=0.2), "rotor.inertia_asymmetry_kg_m2"),
        (lambda c: c["rotor"].update(polar_inertia_kg_m2=0.5), "rotor.polar_inertia_kg_m2"),
        (lambda c: c["damping"].update(modal_damping_ratio=2.0), "damping.modal_damping_ratio"),
        (lambda c: c["damping"].update(modal_damping_ratio=True), "damping.modal_damping_ratio"),
    ],
)
def test_bad_input_names_key(mutate, key):
    cfg = _base()
    mutate(cfg)
    with pytest.raises(DescriptionError) as info:
        description_from_dict(cfg)
    assert info.value.key == key
    assert key.split("[")[0] in str(info.value) or key in str(info.value)


def test_indefinite_mass_message_mentions_indefinite():
    cfg = _base()
    cfg["rotor"]["inertia_asymmetry_kg_m2"] = -0.16
    with pytest.raises(DescriptionError, match="indefinite"):
        description_from_dict(cfg)


def test_round_trip_through_toml(tmp_path):
    d = default_description().with_tube(elements_per_span=3, stiffness_factor_z=1.1)
    p = tmp_path / "c.toml"
    p.write_text(dumps_description(d, header="test"))
    assert load_description(p) == d


def test_unreadable_and_invalid_files(tmp_path):
    with pytest.raises(DescriptionError, match="cannot read"):
        load_description(tmp_path / "missing.toml")
    p = tmp_path / "bad.toml"
    p.write_text("[tube\n")
    with pytest.raises(DescriptionError, match="not valid TOML"):
        load_description(p)


def test_replacements_are_validated_and_frozen():
    d = default_description()
    assert d.with_asymmetry_factor(2.0).rotor.inertia_asymmetry_kg_m2 == pytest.approx(0.132)
    with pytest.raises(DescriptionError):
        d.with_damping_ratio(-0.1)
    with pytest.raises(dataclasses.FrozenInstanceError, match="'length_m'"):
        d.tube.length_m = 1.0
