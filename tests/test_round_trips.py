"""Every file a command writes is read back by the command a user runs next, through the disk.

One test per writer -> reader chain, each run as a user would (``main([...])`` with the paths
the first command wrote). References are independent of the writer: the description the user
started from run through ``model`` itself, the target a calibration was asked for, the other
reader of the same file (pyuff's own next to ours), the page the first command wrote.

Cheap chains run in the default suite (one tap test of one hit, shared by its readers); the
chains behind a validate sweep, a beam-element run, a full baseline or a campaign are ``slow``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from comparisons.cli import main
from comparisons.results.schema import check
from comparisons.testlab import read_uff58
from physical_description import default_description, dumps_description, load_description

DESC = default_description()
DATA = Path(__file__).parent / "data"
#: Stiffness ratio EI_z / EI_y of the tube the tap test measures (its horizontal mode ~9 % up).
ANISOTROPIC_FACTOR_Z = 1.2
#: A frequency of the calibrated description vs the same frequency of the tube it was fitted
#: to: the fitted stiffness is within 2e-3 (one noisy hit, tests/test_experiments_taptest.py)
#: and f ~ sqrt(EI), so 1e-3; far below the 9 % the anisotropy moves the horizontal mode.
CALIBRATED_FREQUENCY_RTOL = 1e-3
#: calibrate's root finder stops at 1e-12 relative in the parameter; the frequency it reaches
#: is then exact to well below 1e-9 of the target.
TARGET_FREQUENCY_RTOL = 1e-9
#: A UFF 58b record holds float64 values: written and read back they are the same numbers.
UFF_EXACT_RTOL = 0.0


def _json(capsys, argv: list[str], rc: int = 0) -> dict:
    got = main([*argv, "--json"])
    out, err = capsys.readouterr()
    assert got == rc, err
    payload = json.loads(out)
    check(payload, " ".join(argv[:1]))
    return payload


def _frequencies(capsys, config=None) -> np.ndarray:
    argv = ["model", "--no-convergence"] + (["--config", str(config)] if config else [])
    return np.array(_json(capsys, argv)["natural_frequencies_hz"])


# -- init -> --config ------------------------------------------------------------------------
def test_init_file_is_read_by_config_as_the_embedded_glider(tmp_path, capsys):
    path = tmp_path / "glider.toml"
    _json(capsys, ["init", str(path)])
    assert load_description(path) == DESC
    np.testing.assert_array_equal(_frequencies(capsys, path), _frequencies(capsys),
                                  err_msg="model --config of the init file vs the embedded glider")


# -- calibrate (target) -> --config ------------------------------------------------------------
@pytest.mark.parametrize("parameter", ["wall_thickness_m", "stiffness_factor_y", "stiffness_factor_z"])
def test_calibrated_file_puts_the_mode_at_the_target(parameter, tmp_path, capsys):
    target_hz = 21.0
    path = tmp_path / "cal.toml"
    _json(capsys, ["calibrate", "--parameter", parameter, "--target-hz", str(target_hz), "-o", str(path)])
    model = _json(capsys, ["model", "--no-convergence", "--config", str(path)])
    # mode 1 of the plane the parameter moves (EI_z: horizontal, EI_y: vertical), of all for the wall
    plane = {"stiffness_factor_z": "horizontal", "stiffness_factor_y": "vertical"}.get(parameter)
    got = next(f for f, p in zip(model["natural_frequencies_hz"], model["planes"]) if plane in (None, p))
    np.testing.assert_allclose(got, target_hz, rtol=TARGET_FREQUENCY_RTOL,
                               err_msg=f"model --config of calibrate --parameter {parameter}")


# -- taptest -> calibrate --from-taptest -> --config; taptest -> --measured; its UFF -------------
@pytest.fixture(scope="module")
def taptest_dir(tmp_path_factory):
    """``rotorstab taptest --out DIR`` on an anisotropic tube (one hit: the readers are the subject)."""
    root = tmp_path_factory.mktemp("tap")
    cfg = root / "aniso.toml"
    cfg.write_text(dumps_description(DESC.with_tube(stiffness_factor_z=ANISOTROPIC_FACTOR_Z)), encoding="utf-8")
    out = root / "tap"
    assert main(["taptest", "--config", str(cfg), "--hits", "1", "--out", str(out), "-q"]) == 0
    return cfg, out


def test_taptest_calibration_file_is_read_by_model(taptest_dir, tmp_path, capsys):
    """The documented chain: the calibrated TOML must load and give the measured tube's modes."""
    cfg, out = taptest_dir
    cal = tmp_path / "cal.toml"
    _json(capsys, ["calibrate", "--from-taptest", str(out / "results.json"), "-o", str(cal)])
    got, want = _frequencies(capsys, cal), _frequencies(capsys, cfg)
    np.testing.assert_allclose(got[:2], want[:2], rtol=CALIBRATED_FREQUENCY_RTOL,
                               err_msg="first mode per plane: calibrated description vs the tube tapped")
    assert got[:2].max() / _frequencies(capsys)[:2].max() - 1.0 > 0.05, "the stiffer plane must show in the file"


def test_measured_uff_gives_the_modes_the_run_stored(taptest_dir, capsys):
    cfg, out = taptest_dir
    stored = json.loads((out / "results.json").read_text(encoding="utf-8"))
    check(stored, "taptest results.json")  # the written file, not only the --json payload
    again = _json(capsys, ["taptest", "--config", str(cfg), "--measured", str(out / "frf.uff")])
    for a, b in zip(sorted(again["modes"], key=lambda m: m["plane"]), sorted(stored["modes"], key=lambda m: m["plane"])):
        assert a["plane"] == b["plane"]
        # the same FRFs (float64 in the file) through the same identification: the same modes
        np.testing.assert_allclose([a["frequency_hz"], a["damping_ratio"]], [b["frequency_hz"], b["damping_ratio"]],
                                   rtol=1e-12, err_msg=f"{a['plane']} mode from frf.uff vs results.json")


def _pyuff_sets(path):
    import pyuff

    sets = pyuff.UFF(str(path)).read_sets()
    return [sets] if isinstance(sets, dict) else sets


def test_taptest_uff_is_read_alike_by_pyuff_and_ours_and_holds_the_stored_frfs(taptest_dir):
    _, out = taptest_dir
    ours, theirs = read_uff58(out / "frf.uff"), _pyuff_sets(out / "frf.uff")
    assert len(ours) == len(theirs) > 0
    for r, s in zip(ours, theirs):
        assert (r["response_node"], r["response_dir"], r["reference_node"], r["reference_dir"]) == (
            int(s["rsp_node"]), int(s["rsp_dir"]), int(s["ref_node"]), int(s["ref_dir"]))
        np.testing.assert_array_equal(r["x"], np.asarray(s["x"], dtype=float), err_msg=r["name"])
        np.testing.assert_array_equal(r["data"], np.asarray(s["data"]).astype(r["data"].dtype), err_msg=r["name"])
    stored = json.loads((out / "results.json").read_text(encoding="utf-8"))
    frfs = [r for r in ours if r["kind"] == "frf"]
    n_out = sum(len(f["outputs"]) for f in stored["frf"])
    assert len(frfs) == n_out
    by_ref: dict = {}
    for r in frfs:
        by_ref.setdefault((r["reference_node"], r["reference_dir"]), []).append(r)
    for f, recs in zip(stored["frf"], by_ref.values()):  # one hit direction per reference, in order
        h1 = np.array(f["h1_re"]) + 1j * np.array(f["h1_im"])
        n = len(f["freq_hz"])  # results.json keeps the FRFs up to FRF_STORED_MAX_HZ, the file all lines
        np.testing.assert_allclose(np.array([r["data"][:n] for r in recs]), h1, rtol=UFF_EXACT_RTOL, atol=0,
                                   err_msg=f"frf.uff vs results.json H1 of the {f['hit']} hit")
        np.testing.assert_allclose(recs[0]["x"][:n], f["freq_hz"], rtol=UFF_EXACT_RTOL, atol=0,
                                   err_msg="frequency axis")


# -- runup UFF -> pyuff and ours -------------------------------------------------------------------
@pytest.mark.slow
def test_runup_uff_is_read_alike_by_pyuff_and_ours(tmp_path):
    out = tmp_path / "ru"
    duration_s = 1.5
    assert main(["runup", "--from-rpm", "1000", "--to-rpm", "1100", "--duration-s", str(duration_s),
                 "--out", str(out), "-q"]) == 0
    stored = json.loads((out / "results.json").read_text(encoding="utf-8"))
    check(stored, "runup results.json")
    ours, theirs = read_uff58(out / "timeseries.uff"), _pyuff_sets(out / "timeseries.uff")
    assert len(ours) == len(theirs) > 0 and all(r["kind"] == "time" for r in ours)
    for r, s in zip(ours, theirs):
        assert r["name"] == str(s["id1"]).strip()
        np.testing.assert_array_equal(r["x"], np.asarray(s["x"], dtype=float), err_msg=r["name"])
        np.testing.assert_array_equal(r["data"], np.asarray(s["data"]).real, err_msg=r["name"])
        # the record spans the ramp at the rig's sampling rate (the description's, not the writer's word)
        np.testing.assert_allclose(np.diff(r["x"]), 1.0 / DESC.rig.sample_rate_hz, rtol=1e-9,
                                   err_msg=f"{r['name']}: sample spacing")
        assert abs(r["x"][-1] - r["x"][0] - duration_s) <= 2.0 / DESC.rig.sample_rate_hz, r["name"]
    names = " ".join(r["name"] for r in ours)
    for sensor in stored["sensors"]:  # every station the results name has its records in the file
        assert sensor["name"] in names, (sensor, names)


# -- validate / forced / beam-check -> report DIR -----------------------------------------------
@pytest.mark.slow
def test_validate_forced_and_beam_check_files_make_one_page_again(tmp_path):
    out = tmp_path / "val"
    assert main(["validate", "--speeds-rpm", "1125", "--sweep-only", "--workers", "1", "--out", str(out), "-q"]) == 0
    first = (out / "report.html").read_bytes()
    assert main(["report", str(out), "-q"]) == 0
    assert (out / "report.html").read_bytes() == first, "report DIR must rebuild the page validate wrote"
    assert main(["forced", "--speeds-rpm", "1125", "--mbs", "--out", str(out), "-q"]) == 0
    assert main(["beam-check", "--n-elements", "6", "--speeds-rpm", "1125", "--out", str(out), "-q"]) == 0
    assert main(["report", str(out), "-q"]) == 0
    html = (out / "report.html").read_text(encoding="utf-8")
    stored_forced = json.loads((out / "forced.json").read_text(encoding="utf-8"))
    # every file written follows its own schema: the beam check's exponent lists once had an old name
    check(stored_forced, "forced.json")
    check(json.loads((out / "beam_check.json").read_text(encoding="utf-8")), "beam_check.json")
    # validate again (the point reused): results.json now carries both attached files
    assert main(["validate", "--speeds-rpm", "1125", "--sweep-only", "--workers", "1", "--resume", "--out", str(out),
                 "-q"]) == 0
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert results.get("beam_check") is not None and results.get("forced_response") is not None
    check(results, "results.json")
    assert "Forced response: multibody vs harmonic balance" in html
    assert "Second tube: Exudyn beam elements" in html
    for verdict in {v for rows in stored_forced["mbs_verdict"] for cols in rows for v in cols}:
        assert verdict in html, verdict


def test_a_beam_check_file_with_the_old_exponent_names_is_attached_under_the_current_ones(tmp_path):
    """beam_check.json files written before the rename are still read, and results.json follows the schema."""
    import lzma

    from comparisons.harness.validate import attach_stored_files
    from comparisons.results.schema import SchemaError
    from comparisons.results.validate_results import ValidateResults

    stored = json.loads(lzma.open(DATA / "validate_quick_1125_1299rpm.results.json.xz").read())
    old = {"schema": "rotorstab/2", "kind": "beam-check", "n_elements": 6, "dashpot_n_s_m": 6.0,
           "first_mode_damping_ratio": 0.0147, "band": None,
           "speeds": [{"speed_rpm": 1125.0, "role": "stable", "predicted_leading_1_s": -1.62,
                       "identified_leading_1_s": -1.61, "leading_difference_1_s": 0.01, "agree": True,
                       "identified_exponents": [[-1.61, 123.4]], "identified_exponents_h1": [[-1.6, 123.4]],
                       "identified_exponents_h2": [[-1.61, 123.4]], "predicted_exponents": [[-1.62, 123.4]]}],
           "convergence": {"rows": [{"n_elements": 6, "f1_hz": 19.7, "f2_hz": 91.2}]}}
    with pytest.raises(SchemaError, match="old name"):
        check(old, "old beam_check.json")
    (tmp_path / "beam_check.json").write_text(json.dumps(old), encoding="utf-8")
    results = attach_stored_files(ValidateResults.from_dict(stored), tmp_path).to_dict()
    check(results, "results.json with the old file attached")
    speed = results["beam_check"]["speeds"][0]
    assert speed["identified_exponents_1_s"] == [[-1.61, 123.4]]
    assert speed["predicted_exponents_1_s"] == [[-1.62, 123.4]]


# -- regress --update -> regress --------------------------------------------------------------
@pytest.mark.slow
def test_updated_baseline_is_read_by_regress(tmp_path, capsys):
    base = tmp_path / "baseline.json"
    _json(capsys, ["regress", "--baseline", str(base), "--update"])
    result = _json(capsys, ["regress", "--baseline", str(base)])
    assert result["ok"], [r for r in result["rows"] if r["status"] != "ok"]


# -- campaign --template -> campaign -> campaign-export -> pyarrow ------------------------------
@pytest.mark.slow
def test_template_plan_runs_and_its_export_is_read_by_pyarrow(tmp_path, capsys):
    pa_csv = pytest.importorskip("pyarrow.csv")
    pq = pytest.importorskip("pyarrow.parquet")
    plan, out = tmp_path / "plan.toml", tmp_path / "camp"
    _json(capsys, ["campaign", str(plan), "--template"])
    summary = _json(capsys, ["campaign", str(plan), "--out", str(out), "--workers", "1"])
    assert summary["failed"] == 0 and summary["done"] == summary["tasks"] > 0
    _json(capsys, ["campaign-export", str(out), "--csv", str(tmp_path / "flat.csv")])
    _json(capsys, ["campaign-export", str(out), "--parquet", str(tmp_path / "flat.parquet")])
    from_csv = pa_csv.read_csv(tmp_path / "flat.csv").to_pylist()
    from_parquet = pq.read_table(tmp_path / "flat.parquet").to_pylist()
    assert len(from_csv) == len(from_parquet) == summary["tasks"]
    for a, b in zip(from_csv, from_parquet):
        assert (a["task_id"], a["kind"], a["status"]) == (b["task_id"], b["kind"], b["status"])
        for key in ("speed_rpm", "max_real_exponent_peak", "delta_leading_1_s"):
            if b.get(key) is not None:  # CSV writes the shortest exact decimal: the same float back
                assert float(a[key]) == b[key], (key, a[key], b[key])
