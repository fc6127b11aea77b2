"""Every payload follows the one versioned results schema (checked on real command output)."""

from __future__ import annotations

import json

import pytest

from comparisons.harness.baseline import default_baseline_path, load_baseline
from comparisons.cli import main
from comparisons.results.schema import SCHEMA, SchemaError, check, schema_document, stamp

LINEAR_COMMANDS = [
    ["stability", "--speed-rpm", "1300", "--json"],
    ["stability", "--speed-rpm", "1300", "--method", "hill", "--json"],
    ["map", "--speeds-rpm", "1250:1350:11", "--damping-ratios", "0.02", "--asymmetry-factors", "1,2", "--json",
     "--workers", "1"],
    ["campbell", "--speeds-rpm", "0:2500:51", "--json"],
    ["model", "--json", "--no-convergence"],
    ["init", "--json", "--force", "{tmp}/x.toml"],
]


@pytest.mark.parametrize("argv", LINEAR_COMMANDS, ids=lambda a: " ".join(a[:3]))
def test_command_json_follows_the_schema(argv, capsys, tmp_path):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    assert main(argv) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["schema"] == SCHEMA and payload["kind"] == argv[0]
    check(payload, " ".join(argv))


def test_written_map_json_follows_the_schema(tmp_path, capsys):
    assert main(["map", "--speeds-rpm", "1250:1350:5", "--damping-ratios", "0.02", "--asymmetry-factors", "1",
                 "--workers", "1", "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "map.json").read_text())
    assert data["kind"] == "map"
    check(data, "map.json")


def test_shipped_baseline_follows_the_schema():
    check(load_baseline(default_baseline_path()), "glider baseline")


@pytest.mark.parametrize("bad, where", [
    ({"exponents": [[0.0, 1.0]]}, "exponents"),  # an old name for the exponents
    ({"speed_rpm": 1.0, "method": "hill", "exponents_1_s": [[0.0]], "multipliers": [], "max_real_exponent": 0.0,
      "max_multiplier_modulus": 1.0, "stable": True, "stability": "stable"}, "exponents_1_s"),  # not a pair
    ({"speed_rpm": 1.0, "method": "hill", "exponents_1_s": [], "multipliers": [], "max_real_exponent": 0.0,
      "max_multiplier_modulus": 1.0, "stable": True, "stability": "fine"}, "stability"),  # unknown word
])
def test_schema_rejects_what_it_should(bad, where):
    with pytest.raises(SchemaError, match=where):
        check(stamp(bad, "stability"), "planted")


def test_old_name_is_found_at_any_depth():
    nested = stamp({"speeds": [{"hill": {"exponents_per_s": []}}]}, "campaign")
    with pytest.raises(SchemaError):
        check(nested)


def test_schema_file_and_code_name_the_same_version():
    assert schema_document()["properties"]["schema"]["const"] == SCHEMA
    assert schema_document()["$id"].endswith(SCHEMA.split("/")[1])


@pytest.mark.parametrize("payload", [
    stamp({"speeds": [{"hill": {"exponents_per_s": []}}]}, "campaign"),
    stamp({"a": [[{"b": {"identified_exponents": 1}}]]}, "campaign"),
    stamp({"exponents": []}, "map"),
])
def test_check_and_the_shipped_schema_reject_the_same_old_names(payload):
    """check() walks the keys in Python; the shipped document's own rule must say the same."""
    import jsonschema

    assert not jsonschema.Draft202012Validator(schema_document()).is_valid(payload)
    with pytest.raises(SchemaError, match="old name"):
        check(payload)


def test_check_accepts_an_old_name_as_a_value_not_a_key():
    """Only keys are names: a string value 'exponents' is data (the shipped schema agrees)."""
    import jsonschema

    payload = stamp({"note": "exponents", "list": ["exponents_per_s"]}, "campaign")
    assert jsonschema.Draft202012Validator(schema_document()).is_valid(payload)
    check(payload)
