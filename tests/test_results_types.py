"""The typed results payloads against the schema document, and their round trips.

Every payload type of :mod:`comparisons.results.validate_results` names its ``$defs`` entry
(``SCHEMA_DEF``). On real outputs the keys a type writes are properties of its schema
definition, the keys it declares are exactly those properties, and the keys whose removal
makes ``from_dict`` fail are exactly the schema's required ones: a key added to one side
only fails here, so the type and the schema document cannot drift apart.

Real outputs: ``tests/data/validate_quick_1125_1299rpm.results.json.xz`` (written by
``rotorstab validate --speeds-rpm 1125,1299 --quick --workers 2 --out DIR``, the same run as
the module fixture of ``tests/test_cli_validation.py``) and ``tests/data/forced_mbs_600_1299rpm.json``
(``rotorstab forced --mbs --speeds-rpm 600,1299 --out DIR``). Regenerate both when a payload
gains a key. The beam check (minutes to run) is checked on a hand-made payload of the keys
the report reads.
"""

from __future__ import annotations

import copy
import json
import lzma
import re
from pathlib import Path

import pytest

from comparisons.harness.validate import StoredResultsError, load_results
from comparisons.results.schema import SchemaError, check, schema_document
from comparisons.results.validate_results import (ABSENT, PAYLOAD_TYPES, BeamCheckRecord, BeamSpeedCheck,
                                                  CampbellRecord, FloquetBlock, ForcedRecord, HillBlock,
                                                  IdentifiedBlock, MapRecord, MatchedPair, MultiplierSet, Mutation,
                                                  PointSettings, SpeedPoint, StepConvergence, TimeHistory,
                                                  ValidateResults, ValidateSettings, ValidateSummary,
                                                  ValidateTolerances)

DATA = Path(__file__).parent / "data"
VALIDATE = json.loads(lzma.open(DATA / "validate_quick_1125_1299rpm.results.json.xz").read())
FORCED = json.loads((DATA / "forced_mbs_600_1299rpm.json").read_text(encoding="utf-8"))
BEAM = {"schema": "rotorstab/2", "kind": "beam-check", "n_elements": 24, "dashpot_n_s_m": 6.0,
        "first_mode_damping_ratio": 0.0147, "judged_band_hz": 120.0,
        "band": {"lower_rpm": 1274.9, "upper_rpm": 1314.4, "centre_rpm": 1294.6},
        "speeds": [{"speed_rpm": 1125.0, "role": "stable", "predicted_leading_1_s": -1.619035,
                    "identified_leading_1_s": -1.619036, "leading_difference_1_s": -1.1e-6, "agree": True,
                    "period_s": 0.0267}],
        "convergence": {"rows": [{"n_elements": 24, "n_dof": 100, "f1_hz": 19.69, "f2_hz": 91.2}]},
        "all_agree": True}


def _ok_point() -> dict:
    return next(p for p in VALIDATE["speeds"] if p["status"] == "ok" and "as_measured_delta_re_1_s" in p)


#: (type, a real JSON object of it). Every type of the module has one.
EXAMPLES = [
    (ValidateResults, VALIDATE),
    (SpeedPoint, _ok_point()),
    (HillBlock, _ok_point()["hill"]),
    (FloquetBlock, _ok_point()["floquet"]),
    (IdentifiedBlock, _ok_point()["identified"]),
    (MatchedPair, _ok_point()["matched"][0]),
    (PointSettings, _ok_point()["settings"]),
    (ValidateSettings, VALIDATE["settings"]),
    (ValidateTolerances, VALIDATE["tolerances"]),
    (ValidateSummary, VALIDATE["summary"]),
    (MultiplierSet, VALIDATE["multipliers"]["1125"]),
    (MapRecord, VALIDATE["map"]),
    (CampbellRecord, VALIDATE["campbell"]),
    (TimeHistory, VALIDATE["time_history"]),
    (StepConvergence, VALIDATE["step_convergence"]),
    (Mutation, VALIDATE["mutations"][0]),
    (ForcedRecord, FORCED),
    (BeamCheckRecord, BEAM),
    (BeamSpeedCheck, BEAM["speeds"][0]),
]
IDS = [t.__name__ for t, _ in EXAMPLES]
#: Keys the hand-made beam payload carries beyond the ones the report reads (kept as data).
BEAM_EXTRA_KEYS = {"judged_band_hz", "all_agree", "period_s"}


def _definition(t) -> dict:
    return schema_document()["$defs"][t.SCHEMA_DEF]


def _schema_required(t, example: dict) -> set[str]:
    """The keys the schema definition requires of ``example`` (its conditional rules included)."""
    d = _definition(t)
    req = set(d.get("required", ()))
    cond = d.get("if", {}).get("properties", {})
    if cond and all(example.get(k) == v.get("const") for k, v in cond.items()):
        req |= set(d["then"].get("required", ()))
    for key, also in d.get("dependentRequired", {}).items():
        if key in example:
            req |= set(also)
    return req


def _type_required(t, example: dict) -> set[str]:
    """The keys whose removal makes ``t.from_dict`` fail (what the type requires)."""
    out = set()
    for k in example:
        d = dict(example)
        del d[k]
        try:
            t.from_dict(d)
        except SchemaError:
            out.add(k)
    return out


def test_every_type_has_a_schema_definition_and_an_example():
    assert {t for t, _ in EXAMPLES} == set(PAYLOAD_TYPES)
    missing = [t.__name__ for t in PAYLOAD_TYPES if t.SCHEMA_DEF not in schema_document()["$defs"]]
    assert not missing, f"no $defs entry for {missing}"


@pytest.mark.parametrize(("t", "example"), EXAMPLES, ids=IDS)
def test_declared_keys_are_the_schema_properties(t, example):
    props = set(_definition(t)["properties"])
    written = set(t.from_dict(example).to_dict())
    if t in (BeamCheckRecord, BeamSpeedCheck):
        written -= BEAM_EXTRA_KEYS
    assert written <= props, f"{t.__name__} writes keys its schema does not declare: {sorted(written - props)}"
    if hasattr(t, "KEYS"):
        assert set(t.KEYS) == props, (f"{t.__name__}: only in the type {sorted(set(t.KEYS) - props)}, "
                                      f"only in the schema {sorted(props - set(t.KEYS))}")
    else:  # a record kept as data: the real output holds every declared key
        assert written == props, f"{t.__name__}: declared but not in a real output: {sorted(props - written)}"


@pytest.mark.parametrize(("t", "example"), EXAMPLES, ids=IDS)
def test_required_keys_are_the_schema_required(t, example):
    assert _type_required(t, example) == _schema_required(t, example)


def test_the_schema_rejects_what_the_type_rejects_at_the_top_level():
    for k in _type_required(ValidateResults, VALIDATE):
        d = {key: v for key, v in VALIDATE.items() if key != k}
        with pytest.raises(SchemaError):
            check(d, f"results.json without {k}")


@pytest.mark.parametrize(("t", "example"), EXAMPLES, ids=IDS)
def test_real_output_round_trips(t, example):
    x = t.from_dict(example)
    assert x.to_dict() == example
    assert t.from_dict(x.to_dict()) == x


def test_written_json_is_byte_identical_key_order_included():
    assert json.dumps(ValidateResults.from_dict(VALIDATE).to_dict()) == json.dumps(VALIDATE)
    assert json.dumps(ForcedRecord.from_dict(FORCED).to_dict()) == json.dumps(FORCED)


def test_real_output_follows_the_schema_document():
    check(VALIDATE, "validate fixture")
    check(FORCED, "forced fixture")


def _hand_made() -> ValidateResults:
    point = SpeedPoint(
        speed_rpm=600.0, status="ok", message="", verdict="agree",
        hill=HillBlock(exponents_1_s=[[-0.1, 120.0], [-0.1, -120.0]], max_real_exponent=-0.1, max_edge_weight=1e-9,
                       harmonics=2),
        floquet=FloquetBlock(exponents_1_s=[[-0.1, 120.0], [-0.1, -120.0]], multipliers=[[0.9, 0.1], [0.9, -0.1]],
                             max_real_exponent=-0.1, max_multiplier_modulus=0.906),
        identified=IdentifiedBlock(modes=None, exponents_1_s=[[-0.1002, 120.0]], exponents_h1_1_s=[[-0.1004, 120.0]],
                                   exponents_h2_1_s=[[-0.1003, 120.0]], max_real_exponent=-0.1002,
                                   error_estimate=1e-4, error_estimates=[1e-4], model_order=2, residual=1e-7,
                                   as_measured=None, steps_per_period=[200, 400],
                                   leading_by_steps_1_s={"200": -0.1004, "400": -0.1003}),
        leading_delta_re_1_s=-2e-4, max_window_delta_re_1_s=2e-4, min_mac=0.99999,
        matched=(MatchedPair(predicted=[-0.1, 120.0], identified=[-0.1002, 120.0], delta_re_1_s=-2e-4, judged=True,
                             mac=0.99999),),
        predicted_stable=True, identified_stable=True, reasons=(),
        settings=PointSettings(step_s=[1e-4, 5e-5], periods=11, duration_s=1.1, amplitude_m=1e-6, trajectories=5,
                               max_amplitude_m=9e-7, richardson_order=2, wall_time_s=2.0, steps_per_period=[200, 400]),
        run_hash="0123456789abcdef")
    failed = SpeedPoint(speed_rpm=1800.0, status="failed", message="SimulationError: diverged", verdict="failed")
    points = (point, failed)
    return ValidateResults(
        created_utc="2026-01-01T00:00:00+00:00", software={"rotorstab": "0.1.0"},
        config={"damping": {"modal_damping_ratio": 0.02}},
        settings=ValidateSettings(periods=11, steps_per_period=[200, 400], trajectories=None, amplitude_m=1e-6, seed=1,
                                  harmonics=None, workers=2, integrator="Exudyn", identification="DMD",
                                  reused_points=0, screen_margin_1_s=1.0),
        tolerances=ValidateTolerances(leading_exponent_1_s=1e-3, exponent_1_s=1e-2, exponent_window_1_s=-3.0,
                                      marginal_1_s=1e-3, mode_mac_min=0.9999),
        summary=ValidateSummary.from_points(points), speeds=points, unstable_bands_rpm=[[1291.6, 1306.9]],
        mutations=(Mutation(name="no_delta_g", flagged=True, n_speeds_flagged=1, flagged_at_rpm=[600.0],
                            band_rpm=[], note="flagged at 1 of 1 speeds; predicted band none rpm"),),
        warnings=(), timings_s={"linear_band_map_s": 0.25}, wall_time_s=3.0)


def test_hand_made_payload_round_trips_and_follows_the_schema():
    x = _hand_made()
    d = json.loads(json.dumps(x.to_dict()))  # as stored
    check(d, "hand-made results")
    assert ValidateResults.from_dict(d) == x
    assert x.summary == ValidateSummary(verdict="not confirmed", n_speeds=2, n_failed=1, n_agree=1,
                                        max_leading_delta_1_s=2e-4, n_not_resolved=0)
    assert "campbell" not in d and "hill" not in d["speeds"][1], "absent parts are not written"
    assert x.speeds[1].hill is ABSENT and x.map is ABSENT


@pytest.mark.parametrize(("edit", "where"), [
    (lambda d: d["speeds"][1]["identified"].pop("error_estimate"), "speeds/1/identified/error_estimate: missing"),
    (lambda d: d["speeds"][0]["matched"][2].update(judged="yes"), "speeds/0/matched/2/judged: expected true or false"),
    (lambda d: d["speeds"][0]["floquet"]["multipliers"].__setitem__(3, [1.0]),
     "speeds/0/floquet/multipliers/3: expected an [re, im] pair"),
    (lambda d: d["summary"].update(verdict="maybe"), "summary/verdict: expected one of"),
    (lambda d: d["speeds"][0].update(verdict="fine"), "speeds/0/verdict: expected one of"),
    (lambda d: d["settings"].update(new_option=1), "settings/new_option: unknown key"),
    (lambda d: d["mutations"][0]["band_rpm"].append([2.0, 1.0]), "mutations/0/band_rpm/1: band [2.0, 1.0] has lo > hi"),
    (lambda d: d["time_history"]["signal"].pop(), "time_history/signal: expected 4332 entries (one per entry of t_s)"),
    (lambda d: d["time_history"]["envelope"].append(1.0),
     "time_history/envelope: expected 4332 entries (one per entry of envelope_t_s), got 4333"),
    (lambda d: d["step_convergence"]["leading_real_exponent_1_s"].pop(),
     "step_convergence/leading_real_exponent_1_s: expected 5 entries (one per entry of step_s), got 4"),
])
def test_malformed_key_is_a_schema_error_naming_its_path(edit, where):
    d = copy.deepcopy(VALIDATE)
    edit(d)
    with pytest.raises(SchemaError, match=re.escape(where)):
        ValidateResults.from_dict(d)


def test_load_results_returns_the_type_and_names_a_malformed_key(tmp_path):
    (tmp_path / "results.json").write_text(json.dumps(VALIDATE), encoding="utf-8")
    assert load_results(tmp_path) == ValidateResults.from_dict(VALIDATE)
    d = copy.deepcopy(VALIDATE)
    d["speeds"][0]["surprise"] = 1  # neither the schema nor the type lets an unknown key through
    with pytest.raises(SchemaError, match=re.escape("at speeds/0: Additional properties are not allowed")):
        check(d, "with an unknown key")
    (tmp_path / "results.json").write_text(json.dumps(d), encoding="utf-8")
    with pytest.raises(StoredResultsError, match=re.escape("at speeds/0: Additional properties are not allowed "
                                                           "('surprise' was unexpected)")):
        load_results(tmp_path)


def test_the_schema_lists_the_verdict_words_the_harness_writes():
    """The schema document's verdict enums are the words of ``verdict_words`` (one vocabulary)."""
    from comparisons.results.schema import schema_document
    from comparisons.results.verdict_words import FORCED_VERDICTS, POINT_VERDICTS

    defs = schema_document()["$defs"]
    assert tuple(defs["speed_point"]["properties"]["verdict"]["enum"]) == POINT_VERDICTS
    forced = defs["forced"]["properties"]["mbs_verdict"]["items"]["items"]["items"]["enum"]
    assert tuple(forced) == FORCED_VERDICTS
