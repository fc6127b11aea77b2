"""The optional [rig] table: defaults, round trip, and validation naming key and value."""

from __future__ import annotations

import math
import tomllib

import pytest

from physical_description import (
    DescriptionError,
    default_description,
    default_toml_text,
    description_from_dict,
    dumps_description,
)

# ISO 21940-11 grade G 6.3: e_per * Omega = 6.3 mm/s; the default is that at 2500 rpm times the
# rotor mass, rounded to two digits -> within 1 % of the exact value.
GRADE_RTOL = 0.01


def _with_rig(**rig):
    d = default_description().to_dict()
    d.pop("rig")
    d["rig"] = rig
    return d


def test_defaults_present_and_match_the_rotor_end():
    d = default_description()
    assert d.rig.sensors[0] == {"name": "rotor_end", "x_m": d.tube.length_m}
    x2 = d.rig.sensors[1]["x_m"]
    assert d.tube.sleeve_positions_m[-1] < x2 < d.tube.length_m  # on the overhang
    e_per = 6.3e-3 / (2500 * 2 * math.pi / 60)
    assert abs(d.rig.unbalance_kg_m / (d.rotor.mass_kg * e_per) - 1) < GRADE_RTOL


def test_rig_is_optional_and_defaults_follow_the_tube_length():
    d = default_description().to_dict()
    d.pop("rig")
    d["tube"]["length_m"] = 4.0
    desc = description_from_dict(d)
    assert desc.rig.sensor_positions_m == (4.0, 3.4)


def test_init_text_has_the_rig_table_and_round_trips():
    text = default_toml_text()
    assert "[rig]" in text and "G 6.3" in text
    d = default_description()
    assert description_from_dict(tomllib.loads(dumps_description(d))) == d


@pytest.mark.parametrize(
    "rig, key, value",
    [
        ({"sensor_names": ["a"], "sensor_positions_m": [3.9]}, "rig.sensor_positions_m[0]", 3.9),
        ({"sensor_names": ["a"], "sensor_positions_m": [-0.1]}, "rig.sensor_positions_m[0]", -0.1),
        ({"sensor_names": ["a", "b"], "sensor_positions_m": [3.8, 1.5]}, "rig.sensor_positions_m[1]", 1.5),
        ({"sensor_names": ["a", "a"], "sensor_positions_m": [3.8, 3.4]}, "rig.sensor_names", ["a", "a"]),
        ({"sensor_names": ["a"], "sensor_positions_m": [3.8, 3.4]}, "rig.sensor_positions_m", (3.8, 3.4)),
        ({"noise_ratio": -0.1}, "rig.noise_ratio", -0.1),
        ({"unbalance_kg_m": -1e-5}, "rig.unbalance_kg_m", -1e-5),
        ({"unbalance_kg_m": 67.0}, "rig.unbalance_kg_m", 67.0),
        ({"sample_rate_hz": 0.0}, "rig.sample_rate_hz", 0.0),
        ({"hammer_pulse_s": 1.0}, None, None),
        ({"hammer_pulse_s": 1e-4}, "rig.hammer_pulse_s", 1e-4),
        ({"hammer_pulse_s": 2.0}, "rig.hammer_pulse_s", 2.0),
        ({"blade_angle_deg": "zero"}, "rig.blade_angle_deg", "zero"),
        ({"sensor_names": ["a"]}, "rig.sensor_positions_m", None),
        ({"gain": 1.0}, "rig.gain", 1.0),
    ],
)
def test_bad_rig_values_name_key_and_value(rig, key, value):
    if key is None:  # a valid edge case: must load
        description_from_dict(_with_rig(**rig))
        return
    with pytest.raises(DescriptionError) as exc:
        description_from_dict(_with_rig(**rig))
    assert exc.value.key == key
    assert key in str(exc.value)
    if value is not None:
        assert exc.value.value == value
