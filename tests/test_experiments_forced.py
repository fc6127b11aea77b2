"""Steady unbalance response, multibody vs harmonic balance (constant speed, 1x), and the ``forced`` command.

Reference: :func:`linear_models.forced.unbalance_response` (harmonic balance on the Hill
matrices of the linear model): an independent method on an independent model. Speeds are
outside the unstable band (1291.6-1306.9 rpm for the default) and away from its edges.
Each multibody run: 6 s settling (exp(-15) of the free response at zeta 0.02, 20 Hz) + 10
revolutions at 200 steps per revolution (~7000-9000 steps, ~1-2 s each).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from comparisons.cli import main
from comparisons.harness.rig_tests import run_forced
from comparisons.results.schema import check
from linear_models.campbell import critical_speeds
from physical_description import default_description

DESC = default_description()
#: Two speeds outside the band, one below and one above it (four took 14 s of the suite for the
#: same comparison; the harmonic balance itself is checked at many more in tests/test_forced.py).
SPEEDS_RPM = (900.0, 1700.0)
#: Amplitude bound 1 % (a test-lab accelerometer's calibration class). Measured: <= 5e-4 at these speeds (trapezoidal-like
#: O((omega h)^2) error of generalized alpha at 200 steps/rev and the O(e^2) inertia terms).
AMPLITUDE_RTOL = 0.01
#: ... and phase 1 deg. Measured: <= 0.002 deg.
PHASE_TOL_DEG = 1.0
#: Circular orbit: |A_v| = |A_h| and arg A_v = arg A_h - 90 deg, to the step error of the run
#: (the isotropic check is of the multibody model itself; measured 1.3e-7 relative, 1.2e-6 deg).
CIRCULAR_RTOL = 1e-4
CIRCULAR_PHASE_TOL_DEG = 0.01


@pytest.fixture(scope="module")
def forced():
    return run_forced(DESC, SPEEDS_RPM, mbs=True)


def test_multibody_steady_response_matches_harmonic_balance(forced):
    assert not any(forced["unstable"])
    lin_a = np.array(forced["amplitude_m"], dtype=float)
    mbs_a = np.array(forced["mbs_amplitude_m"], dtype=float)
    np.testing.assert_allclose(mbs_a, lin_a, rtol=AMPLITUDE_RTOL, err_msg="1x amplitude [sensor][dir][speed]")
    dph = (np.array(forced["mbs_phase_deg"], float) - np.array(forced["phase_deg"], float) + 180) % 360 - 180
    np.testing.assert_allclose(dph, 0.0, atol=PHASE_TOL_DEG, err_msg="1x phase [sensor][dir][speed], deg")


def test_the_harness_judges_every_station_and_writes_its_bounds(forced):
    """run_forced carries the verdict (the report only shows it): all agree here, with the errors it judged."""
    assert forced["mbs_verdict"] == [[["agree"] * len(SPEEDS_RPM)] * 2] * len(forced["sensors"])
    assert forced["tolerances"] == {"amplitude_rtol": AMPLITUDE_RTOL, "phase_deg": PHASE_TOL_DEG}
    rel = np.array(forced["amplitude_rel_error"], dtype=float)
    lin_a, mbs_a = (np.array(forced[k], dtype=float) for k in ("amplitude_m", "mbs_amplitude_m"))
    np.testing.assert_array_equal(rel, mbs_a / lin_a - 1.0, err_msg="relative error = |A|_MBS / |A|_lin - 1")
    assert np.max(np.abs(rel)) <= AMPLITUDE_RTOL
    assert np.max(np.abs(np.array(forced["phase_error_deg"], dtype=float))) <= PHASE_TOL_DEG


def test_isotropic_tube_steady_orbit_is_circular(forced):
    """Why circular: tube isotropic, so the system (tube + asymmetric rotor) is time-invariant in the
    frame rotating with the rotor (the rotor's dJ is constant there), and the unbalance force is
    constant in that frame. The steady response is then constant in the rotating frame: a circle
    traversed at omega in the fixed frame, v = r cos(psi + a), w = r sin(psi + a), so the vertical
    1x phase lags the horizontal one by exactly 90 deg at every station."""
    a = np.array(forced["mbs_amplitude_m"], dtype=float)
    ph = np.array(forced["mbs_phase_deg"], dtype=float)
    np.testing.assert_allclose(a[:, 1], a[:, 0], rtol=CIRCULAR_RTOL, err_msg="|A_vertical| = |A_horizontal|")
    lag = (ph[:, 0] - ph[:, 1] + 180) % 360 - 180
    np.testing.assert_allclose(lag, 90.0, atol=CIRCULAR_PHASE_TOL_DEG, err_msg="vertical lags horizontal by 90 deg")


def test_forced_command_json_nulls_inside_the_band(capsys):
    fwd = critical_speeds(DESC, 1, n_modes=1).first("forward", 0)  # the band sits at the forward critical
    assert main(["forced", "--speeds-rpm", f"600,{fwd:.3f},2200", "--json"]) == 0
    p = json.loads(capsys.readouterr().out)
    check(p, "forced --json")
    assert p["kind"] == "forced" and p["unstable"] == [False, True, False]
    assert p["directions"] == ["horizontal", "vertical"] and [s["name"] for s in p["sensors"]] == \
        [s["name"] for s in DESC.rig.sensors]
    assert all(p["amplitude_m"][s][d][1] is None for s in range(2) for d in range(2))
    assert all(p["amplitude_m"][s][d][k] > 0 for s in range(2) for d in range(2) for k in (0, 2))


@pytest.mark.parametrize("argv, needle", [
    (["forced", "--speeds-rpm", "0:100:3"], "--speeds-rpm"),
    (["forced", "--unbalance-kg-m", "-1"], "--unbalance-kg-m"),
])
def test_bad_forced_input_is_one_line_exit_2(argv, needle, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1, err


def test_ctrl_c_keeps_the_speeds_done(tmp_path, capsys, monkeypatch):
    import mbs_models.experiments as mx

    real, calls = mx.simulate_steady, []

    def interrupted_second(*a, **k):
        calls.append(a)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*a, **k)

    monkeypatch.setattr(mx, "simulate_steady", interrupted_second)
    assert main(["forced", "--speeds-rpm", "600,2200", "--mbs", "--out", str(tmp_path), "--json"]) == 130
    p = json.loads((tmp_path / "forced.json").read_text())
    check(p, "forced.json after Ctrl-C")
    assert p["interrupted"] is True
    assert p["mbs_amplitude_m"][0][0][0] is not None and p["mbs_amplitude_m"][0][0][1] is None


def test_forced_out_is_checked_before_the_runs(monkeypatch, tmp_path, capsys):
    """An unwritable --out must be refused before the (long) runs, not after them."""
    import comparisons.harness.rig_tests as ex

    def no_run(*a, **k):
        raise AssertionError("run_forced called before --out was checked")

    monkeypatch.setattr(ex, "run_forced", no_run)
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["forced", "--out", str(blocker / "sub")]) == 2
    assert "--out" in capsys.readouterr().err
