"""The command line: JSON keys, exit codes, one-line errors for bad input."""

import json

import numpy as np
import pytest

from scipy.optimize import brentq

from comparisons.cli import main, parse_speeds
from linear_models.rotating_frame import rotating_frame_exponents
from linear_models.fem import modes_at_rest
from physical_description import default_description, dumps_description, load_description


# The map refines band edges to 0.05 rpm; a speed-range decision needs better than 1 rpm.
EDGE_TOL_RPM = 0.1


def _run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_model_json_keys_and_values(capsys):
    rc, out, _ = _run(capsys, "model", "--json", "--no-convergence")
    assert rc == 0
    d = json.loads(out)
    assert d["dof"] == 10
    ref = modes_at_rest(default_description()).natural_frequencies_hz
    np.testing.assert_allclose(d["natural_frequencies_hz"], ref, rtol=1e-12, err_msg="model JSON frequencies")
    assert d["natural_frequencies_hz"] == sorted(d["natural_frequencies_hz"])


def test_init_writes_loadable_default(tmp_path, capsys):
    p = tmp_path / "glider.toml"
    rc, _, _ = _run(capsys, "init", str(p))
    assert rc == 0 and load_description(p) == default_description()
    assert "#" in p.read_text()  # commented
    rc, _, err = _run(capsys, "init", str(p))
    assert rc == 2 and "exists" in err


def test_stability_json_keys(capsys):
    rc, out, _ = _run(capsys, "stability", "--speed-rpm", "1300", "--json")
    d = json.loads(out)
    assert rc == 0
    for k in ("speed_rpm", "method", "exponents_1_s", "multipliers", "max_real_exponent", "max_multiplier_modulus", "stable"):
        assert k in d, k
    assert d["stable"] is False and d["max_multiplier_modulus"] > 1.0
    assert len(d["exponents_1_s"]) == 20 and all(len(z) == 2 for z in d["exponents_1_s"])
    rc, out, _ = _run(capsys, "stability", "--speed-rpm", "1300", "--fail-on-unstable")
    assert rc == 1


def test_stability_hill_and_floquet_agree(capsys):
    _, a, _ = _run(capsys, "stability", "--speed-rpm", "1300", "--json", "--method", "hill")
    _, b, _ = _run(capsys, "stability", "--speed-rpm", "1300", "--json", "--method", "floquet")
    # Hill L=2 vs Floquet on the glider: both within 1e-8 of the exact rotating-frame value
    assert abs(json.loads(a)["max_real_exponent"] - json.loads(b)["max_real_exponent"]) < 1e-7


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["stability", "--speed-rpm", "0"], "--speed-rpm"),
        (["stability", "--speed-rpm", "-5"], "--speed-rpm"),
        (["map", "--speeds-rpm", "300:100:5"], "--speeds-rpm"),
        (["map", "--speeds-rpm", "0:100:5"], "--speeds-rpm"),
        (["map", "--damping-ratios", "abc"], "--damping-ratios"),
        (["stability", "--speed-rpm", "1000", "--damping-ratio", "3"], "damping.modal_damping_ratio"),
        (["model", "--config", "/nonexistent/x.toml"], "cannot read"),
    ],
)
def test_bad_input_exit_2_one_line(capsys, argv, needle):
    rc, out, err = _run(capsys, *argv)
    assert rc == 2
    assert needle in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_bad_config_key_exit_2(tmp_path, capsys):
    p = tmp_path / "c.toml"
    main(["init", str(p)])
    capsys.readouterr()
    p.write_text(p.read_text().replace("length_m = 3.8", "length_mm = 3800"))
    rc, _, err = _run(capsys, "model", "--config", str(p))
    assert rc == 2 and "tube.length_mm" in err and "Traceback" not in err


def test_parse_speeds():
    np.testing.assert_allclose(parse_speeds("300:2500:400"), np.linspace(300, 2500, 400), err_msg="LO:HI:N")
    np.testing.assert_allclose(parse_speeds("100,200"), [100, 200], err_msg="list")


def test_map_small_grid_json_and_figure(tmp_path, capsys):
    rc, out, _ = _run(capsys, "map", "--damping-ratios", "0.02", "--asymmetry-factors", "1",
                      "--speeds-rpm", "1200:1400:21", "--json", "--out", str(tmp_path))
    assert rc == 0
    d = json.loads(out)
    for k in ("speeds_rpm", "damping_ratios", "asymmetry_factors", "max_real_exponent", "unstable_bands_rpm"):
        assert k in d
    (band,) = d["unstable_bands_rpm"][0][0]
    # edges from the exact rotating-frame solution (independent of Hill)
    f = lambda rpm: rotating_frame_exponents(default_description(), rpm).max_real_exponent  # noqa: E731
    lo, hi = brentq(f, 1270.0, 1300.0, xtol=1e-3), brentq(f, 1300.0, 1330.0, xtol=1e-3)
    assert abs(band[0] - lo) < EDGE_TOL_RPM and abs(band[1] - hi) < EDGE_TOL_RPM, (band, lo, hi)
    assert (tmp_path / "figures" / "stability_map.png").exists()


def test_stability_reports_modal_reduction(capsys):
    rc, out, _ = _run(capsys, "stability", "--speed-rpm", "1125", "--modes-per-plane", "5", "--json")
    d = json.loads(out)
    # all 5 modes per plane of the 10-DOF model: the reduction is exact
    assert rc == 0 and abs(d["reduction"]["delta_max_real_per_s"]) < 1e-9
    rc, out, _ = _run(capsys, "stability", "--speed-rpm", "1125", "--modes-per-plane", "1", "--json")
    assert abs(json.loads(out)["reduction"]["delta_max_real_per_s"]) > 1e-3


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["stability", "--speed-rpm", "1300", "--method", "hill", "--harmonics", "0"], "harmonics"),
        (["map", "--harmonics", "-2", "--speeds-rpm", "1250:1350:5"], "harmonics"),
        (["stability", "--speed-rpm", "1e-9"], "--speed-rpm"),
        (["campbell", "--n-modes", "0"], "--n-modes"),
        (["init", "/proc/no/such/dir/x.toml"], "/proc/no/such/dir/x.toml"),
        (["model", "--meshes", "1.5"], "--meshes"),
        (["map", "--speeds-rpm", "300:2500:1"], "--speeds-rpm"),
    ],
)
def test_more_bad_input_exit_2(capsys, argv, needle):
    rc, _, err = _run(capsys, *argv)
    assert rc == 2, err
    assert needle in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_undamped_marginal_point_is_not_unstable(tmp_path, capsys):
    # zeta = 0 far from the band: exponents are zero up to round-off (~1e-13 1/s); the
    # method's marginal tolerance must keep that from being reported as an instability
    cfg = tmp_path / "undamped.toml"
    cfg.write_text(dumps_description(default_description().with_damping_ratio(0.0)))
    rc, out, _ = _run(capsys, "stability", "--speed-rpm", "600", "--config", str(cfg), "--json", "--fail-on-unstable")
    d = json.loads(out)
    assert rc == 0 and d["stable"] is True and d["stability"] == "marginal"


def test_report_rejects_non_results_json(tmp_path, capsys):
    (tmp_path / "results.json").write_text("[1, 2]")
    rc, _, err = _run(capsys, "report", str(tmp_path))
    assert rc == 2 and "schema" in err
