"""End-to-end multibody commands: simulate, validate (small sweep), report, regress."""

import json
import shutil

import pytest

from comparisons.harness.baseline import default_baseline_path, load_baseline
from comparisons.cli import main
from comparisons.report.validate_page import SWEEP_EXTRAS, SWEEP_ONLY_NOTE
from comparisons.results.schema import check
from linear_models.rotating_frame import rotating_frame_exponents
from physical_description import default_description, dumps_description

# The harness's acceptance limit for the leading exponent (1/s), Tolerances' default.
LEADING_TOL_1_S = 1e-3


def _run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_simulate_json(capsys):
    rc, out, _ = _run(capsys, "simulate", "--speed-rpm", "1125", "--json")
    assert rc == 0
    d = json.loads(out)
    for k in ("speed_rpm", "exponents_1_s", "max_real_exponent", "settings", "error_estimate_1_s"):
        assert k in d
    exact = rotating_frame_exponents(default_description(), 1125.0).max_real_exponent
    assert abs(d["max_real_exponent"] - exact) < LEADING_TOL_1_S
    assert d["settings"]["step_s"][1] < d["settings"]["step_s"][0]


def test_simulate_bad_speed_exit_2(capsys):
    rc, _, err = _run(capsys, "simulate", "--speed-rpm", "0")
    assert rc == 2 and "--speed-rpm" in err and "Traceback" not in err


@pytest.fixture(scope="module")
def validated(tmp_path_factory):
    # 1299.2855 rpm is the band centre, where the time history and step study are shown: the
    # extras reuse that point's runs instead of identifying the speed again (~7 s)
    out = tmp_path_factory.mktemp("val")
    rc = main(["validate", "--speeds-rpm", "1125,1299.2855", "--quick", "--workers", "2", "--out", str(out)])
    return rc, out


def test_validate_small_sweep_confirms_and_writes_report(validated):
    rc, out = validated
    assert rc == 0
    res = json.loads((out / "results.json").read_text())
    check(res, "results.json")  # the one results schema
    assert res["summary"]["verdict"] == "confirmed"
    assert [p["speed_rpm"] for p in res["speeds"]] == [1125.0, 1299.2855]
    for p in res["speeds"]:
        for k in ("speed_rpm", "hill", "floquet", "identified", "leading_delta_re_1_s", "settings", "verdict"):
            assert k in p, k
    assert {m["name"] for m in res["mutations"]} == {"flipped_gyroscopic", "no_delta_g", "doubled_delta_j",
                                                     "damping_from_omega1"}
    assert all(m["flagged"] for m in res["mutations"])
    html = (out / "report.html").read_text()
    assert "data:image/png;base64" in html and "src=\"http" not in html
    assert SWEEP_ONLY_NOTE not in html
    for name in ("campbell", "stability_map", "multipliers_1125", "multipliers_2500", "exponents_vs_speed",
                 "time_history", "step_convergence"):
        assert (out / "figures" / f"{name}.png").exists(), name
        assert (out / "figures" / f"{name}.svg").exists(), name
    assert len(list((out / "points").glob("*.json"))) == 2


def test_report_rebuilds_without_recomputing(validated, tmp_path, capsys):
    _, out = validated
    shutil.copy(out / "results.json", tmp_path / "results.json")
    rc, _, _ = _run(capsys, "report", str(tmp_path))
    assert rc == 0 and (tmp_path / "report.html").exists()
    rc, _, err = _run(capsys, "report", str(tmp_path / "nothing"))
    assert rc == 2 and "results.json" in err


def test_regress_unchanged_model_passes(capsys):
    rc, out, _ = _run(capsys, "regress", "--linear-only", "--json")
    d = json.loads(out)
    assert rc == 0 and d["ok"], [r for r in d["rows"] if r["status"] != "ok"]


def test_regress_perturbed_model_fails_with_diff_table(tmp_path, capsys):
    d = default_description().with_tube(wall_thickness_m=0.00195)
    p = tmp_path / "perturbed.toml"
    p.write_text(dumps_description(d))
    rc, out, _ = _run(capsys, "regress", "--linear-only", "--config", str(p))
    assert rc == 1
    assert "REGRESSION" in out and "natural_frequencies_hz" in out


def test_regress_update_writes_and_reports_changes(tmp_path, capsys):
    base = tmp_path / "b.json"
    shutil.copy(default_baseline_path(), base)
    d = default_description().with_tube(wall_thickness_m=0.00195)
    cfg = tmp_path / "c.toml"
    cfg.write_text(dumps_description(d))
    rc, out, _ = _run(capsys, "regress", "--config", str(cfg), "--baseline", str(base), "--update")
    assert rc == 0 and "changed" in out
    assert load_baseline(base)["config"]["tube"]["wall_thickness_m"] == 0.00195
    rc, _, err = _run(capsys, "regress", "--linear-only", "--update", "--baseline", str(base))
    assert rc == 2 and "--linear-only" in err


def test_diverging_simulation_exit_2_names_speed(tmp_path, capsys):
    # undamped, strongly asymmetric rotor in its band: the response grows past the
    # simulation's growth limit (1e4 x the initial amplitude) -> a clear error, exit 2
    d = default_description().with_damping_ratio(0.0).with_rotor(inertia_asymmetry_kg_m2=0.13)
    cfg = tmp_path / "wild.toml"
    cfg.write_text(dumps_description(d))
    rc, _, err = _run(capsys, "simulate", "--config", str(cfg), "--speed-rpm", "1300", "--periods", "400",
                      "--steps-per-period", "20,40")
    assert rc == 2, err
    assert "speed_rpm = 1300" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_validate_records_failed_point_and_exits_1(tmp_path, capsys):
    d = default_description().with_damping_ratio(0.0).with_rotor(inertia_asymmetry_kg_m2=0.13)
    cfg = tmp_path / "wild.toml"
    cfg.write_text(dumps_description(d))
    out = tmp_path / "out"
    # --sweep-only: the failure handling is the sweep's; the extras (paper-grid map, step study,
    # mutations) are covered by the fixture above and would triple this test's time
    # the failing speed only: an undamped tube has every mode in the judged window, so the step
    # resolves the fastest (463 Hz) and an ok point would cost minutes; that the sweep goes on past
    # a failed point is checked in process (tests/test_validation.py)
    rc, _, _ = _run(capsys, "validate", "--config", str(cfg), "--speeds-rpm", "1300", "--sweep-only",
                    "--workers", "1", "--periods", "100", "--steps-per-period", "20,40", "--out", str(out))
    assert rc == 1
    res = json.loads((out / "results.json").read_text())
    check(res, "results.json")
    by = {p["speed_rpm"]: p for p in res["speeds"]}
    assert by[1300.0]["status"] == "failed" and "speed_rpm = 1300" in by[1300.0]["message"]
    assert "SimulationError" in by[1300.0]["traceback"], "a failed point keeps its traceback"
    assert res["summary"]["verdict"] == "not confirmed" and res["summary"]["n_failed"] >= 1
    assert not any(k in res for k in SWEEP_EXTRAS), "--sweep-only computed an extra"
    html = (out / "report.html").read_text()
    assert SWEEP_ONLY_NOTE in html, "the report must say what a sweep-only run left out"
