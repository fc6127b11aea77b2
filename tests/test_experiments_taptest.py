"""Simulated tap test (paper Sec. 2.2): multibody hammer test + test-lab identification vs the linear model.

References are independent of the code under test: the linear model's damped eigenvalues at
rest with dM(psi0) (:func:`linear_models.calibration.modes_at_blade_angle`, a dense
eigenproblem of the FE matrices), and the default description's own parameters for the
calibration round trip. Records are the default 4 s per hit (the first mode must decay in
the boxcar window); each simulated direction costs ~1 s of solver time.
"""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from comparisons.cli import main
from comparisons.harness.rig_tests import run_taptest
from comparisons.results.schema import check
from linear_models.calibration import calibrate_from_taptest, modes_at_blade_angle
from physical_description import default_description

DESC = default_description()
#: Identified first-mode frequencies within 0.1 % of the linear model (the FRF's resolution is 0.25 Hz
#: but LSCF fits poles to ~1e-5; 0.1 % is 0.02 Hz, below the 4 % split it must resolve).
FREQUENCY_RTOL = 1e-3
#: ... and damping ratios within 5 % (measured with the default 1 % noise, 5 hits: <= 0.4 %).
DAMPING_RTOL = 0.05
#: Calibrate-from-taptest must return the default's stiffness (factor 1) within 0.2 %.
CALIBRATION_RTOL = 2e-3
#: Stiffness factor of the anisotropic tube to recover (its horizontal first mode ~9 % higher).
ANISOTROPIC_FACTOR_Z = 1.2


@pytest.fixture(scope="module")
def default_run():
    return run_taptest(DESC).payload


def _by_plane(rows):
    return {m["plane"]: m for m in rows}


def _assert_modes_match(payload, desc, angle_deg):
    ref = _by_plane(m.to_dict() for m in modes_at_blade_angle(desc, np.radians(angle_deg)))
    got = _by_plane(payload["modes"])
    assert set(got) == {"horizontal", "vertical"}
    for plane, r in ref.items():
        np.testing.assert_allclose(got[plane]["frequency_hz"], r["frequency_hz"], rtol=FREQUENCY_RTOL,
                                   err_msg=f"{plane} first mode frequency at blade angle {angle_deg} deg")
        np.testing.assert_allclose(got[plane]["damping_ratio"], r["damping_ratio"], rtol=DAMPING_RTOL,
                                   err_msg=f"{plane} first mode damping ratio at blade angle {angle_deg} deg")


def test_taptest_identifies_the_split_pair_of_the_model_at_rest(default_run):
    _assert_modes_match(default_run, DESC, 0.0)
    got = _by_plane(default_run["modes"])
    # at 0 deg the blades lie along y: the horizontal mode carries J_m + dJ, so it is the lower one
    assert got["horizontal"]["frequency_hz"] < got["vertical"]["frequency_hz"]


def test_taptest_split_follows_the_blade_angle():
    payload = run_taptest(DESC, blade_angle_deg=90.0, hits=3).payload
    _assert_modes_match(payload, DESC, 90.0)
    got = _by_plane(payload["modes"])
    assert got["horizontal"]["frequency_hz"] > got["vertical"]["frequency_hz"], "blades vertical: split reversed"


def test_calibration_from_the_taptest_returns_the_default(default_run):
    r = calibrate_from_taptest(DESC, default_run["modes"], default_run["blade_angle_deg"])
    np.testing.assert_allclose([r.horizontal_factor, r.stiffness_factor_y], [1.0, 1.0], rtol=CALIBRATION_RTOL,
                               err_msg="tap test on the default must calibrate back to stiffness factors 1")
    np.testing.assert_allclose(r.stiffness_factor_z, DESC.tube.stiffness_factor_z, rtol=CALIBRATION_RTOL,
                               err_msg="stiffness_factor_z of the default")


def test_calibration_recovers_an_anisotropic_tube_through_the_cli(tmp_path, capsys):
    aniso = DESC.with_tube(stiffness_factor_z=ANISOTROPIC_FACTOR_Z)
    from physical_description import dumps_description

    cfg = tmp_path / "aniso.toml"
    cfg.write_text(dumps_description(aniso), encoding="utf-8")
    out = tmp_path / "tt"
    assert main(["taptest", "--config", str(cfg), "--hits", "3", "--out", str(out), "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    check(payload, "taptest --json")
    check(json.loads((out / "results.json").read_text()), "taptest results.json")
    assert {p.name for p in out.iterdir()} >= {"results.json", "frf.png", "frf.svg", "frf.uff"}
    # calibrate the DEFAULT description (isotropic) to the anisotropic tube's tap test
    toml = tmp_path / "cal.toml"
    assert main(["calibrate", "--from-taptest", str(out / "results.json"), "-o", str(toml), "--json"]) == 0
    cal = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(cal["stiffness_factor_z"], ANISOTROPIC_FACTOR_Z, rtol=CALIBRATION_RTOL,
                               err_msg="recovered stiffness_factor_z of the anisotropic tube")
    np.testing.assert_allclose(cal["stiffness_factor_y"], 1.0, rtol=CALIBRATION_RTOL,
                               err_msg="vertical plane untouched")
    # the measured-data path: the UFF file just written, identified again, against the model
    assert main(["taptest", "--config", str(cfg), "--measured", str(out / "frf.uff"), "--json"]) == 0
    _assert_modes_match(json.loads(capsys.readouterr().out), aniso, 0.0)


@pytest.mark.parametrize("argv, needle", [
    (["taptest", "--noise-ratio", "-0.1"], "--noise-ratio"),
    (["taptest", "--hits", "0"], "--hits"),
    (["calibrate", "--from-taptest", "/nonexistent/results.json", "-o", "/tmp/x.toml"], "--from-taptest"),
    (["calibrate", "--from-taptest", sys.executable, "-o", "/tmp/x.toml"], "--from-taptest"),  # binary
])
def test_bad_taptest_input_is_one_line_exit_2(argv, needle, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1, err


def test_a_file_that_is_not_uff58_is_refused(tmp_path, capsys):
    bad = tmp_path / "x.uff"
    bad.write_text("not a universal file\n")
    assert main(["taptest", "--measured", str(bad)]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and err.count("\n") == 1, err


def test_calibration_refuses_a_taptest_at_a_diagonal_blade_angle(default_run, tmp_path, capsys):
    """At 45 deg the first pair is 50/50 in the planes (the model's own plane fractions): a
    per-plane calibration from per-direction identification would mislabel the modes."""
    from comparisons.results.schema import stamp

    model45 = [m.to_dict() for m in modes_at_blade_angle(DESC, np.radians(45.0))]
    assert all(0.4 < m["horizontal_fraction"] < 0.6 for m in model45)
    res = stamp({**default_run, "blade_angle_deg": 45.0, "model_modes": model45}, "taptest")
    p = tmp_path / "results.json"
    p.write_text(json.dumps(res))
    assert main(["calibrate", "--from-taptest", str(p), "-o", str(tmp_path / "c.toml")]) == 2
    err = capsys.readouterr().err
    assert "blade angle 45 deg" in err and err.count("\n") == 1, err


def test_measured_file_without_a_response_in_the_hit_direction_is_refused(tmp_path):
    from comparisons.harness.rig_tests import ExperimentError, taptest_from_uff
    from comparisons.testlab import write_uff58
    from comparisons.testlab.uff import frf_to_records

    f = np.arange(0.0, 64.0, 0.25)
    h = np.array([1.0 / (1 - (f / 19.35) ** 2 + 0.04j * f / 19.35)])
    recs = frf_to_records(f, h, outputs=[(1, "vertical")], reference=(3, "horizontal"))
    p = write_uff58(tmp_path / "cross.uff", recs)
    with pytest.raises(ExperimentError, match=r"cross\.uff.*horizontal hit.*no horizontal response"):
        taptest_from_uff(DESC, p)


def test_measured_directory_is_not_called_missing(tmp_path, capsys):
    assert main(["taptest", "--measured", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "is a directory" in err and "not found" not in err, err
