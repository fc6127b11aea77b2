"""Simulated run-up / run-down (paper Sec. 2.3, Fig. 4): 1x peaks vs the linear critical speed.

References: the forward 1x critical speed of the linear Campbell problem
(:func:`linear_models.campbell.critical_speeds`) and the unstable band of the linear periodic
model (:func:`linear_models.ramp.band_amplification`), both independent of the multibody run.
Short ramps (1000 -> 1600 rpm in 6 s, 100 rpm/s: 2.5e4 steps each) keep the file fast; the
slower ramps that show the peak moving to the band's exit edge are ``slow``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from comparisons.cli import main
from comparisons.results.schema import check
from comparisons.testlab import order_analysis
from linear_models.campbell import critical_speeds
from linear_models.ramp import band_amplification, linear_ramp
from mbs_models.experiments import simulate_ramp
from physical_description import default_description

DESC = default_description()
FORWARD_1X_RPM = critical_speeds(DESC, 1, n_modes=1).first("forward", 0)
#: The ramps: 600 rpm in 4 s (150 rpm/s; 6 s took 23 s of the suite for the same checks).
RAMP_DURATION_S = 4.0
#: The 1x line in the waterfall: the spectral peak of each window lies within one line
#: (1 / window = 1 Hz) of the window-averaged speed / 60, plus the 1x drift inside the window
#: (rate x window / 60 = 150 rpm/s x 1 s / 60 = 2.5 Hz), which flattens the peak over those lines.
WATERFALL_LINE_TOL_HZ = 1.0 + 600.0 / RAMP_DURATION_S * 1.0 / 60.0
#: A 2/rev tip force of 1 N must lift the 2x order cut this far above the noise-only 2x cut.
TWO_PER_REV_MIN_GAIN = 10.0
#: The payload carries the Campbell critical speed itself (the same function, same input):
#: equal up to float round-off of its JSON round trip.
SAME_VALUE_RTOL = 1e-12


def _runup(capsys, tmp_path, frm, to, out=None):
    argv = ["runup", "--from-rpm", str(frm), "--to-rpm", str(to), "--duration-s", f"{RAMP_DURATION_S:g}", "--json"]
    if out:
        argv += ["--out", str(tmp_path / out)]
    assert main(argv) == 0
    p = json.loads(capsys.readouterr().out)
    check(p, "runup --json")
    return p


def test_runup_and_rundown_peaks_bracket_the_forward_critical_speed(capsys, tmp_path):
    up = _runup(capsys, tmp_path, 1000, 1600, out="up")
    down = _runup(capsys, tmp_path, 1600, 1000)
    assert up["sweep_rate_rpm_s"] > 0 > down["sweep_rate_rpm_s"]
    np.testing.assert_allclose(up["critical_speeds_rpm"]["forward_1x"], FORWARD_1X_RPM, rtol=SAME_VALUE_RTOL,
                               err_msg="the payload's forward critical is the Campbell one")
    for pu, pd in zip(up["order1_peaks"], down["order1_peaks"]):
        assert pd["speed_rpm"] < FORWARD_1X_RPM < pu["speed_rpm"], (pu, pd)
    # the linear band sits at the critical speed and this ramp crosses it far too fast to grow
    (band,) = up["band_amplification"]
    assert band["band_rpm"][0] < FORWARD_1X_RPM < band["band_rpm"][1] and 1.0 <= band["factor"] < 1.1
    rec = json.loads((tmp_path / "up" / "results.json").read_text())
    check(rec, "runup results.json")
    assert {p.name for p in (tmp_path / "up").iterdir()} >= {
        "results.json", "waterfall.png", "waterfall.svg", "order_cuts.png", "order_cuts.svg", "timeseries.uff"}
    w = rec["figure_data"]
    spec = np.array(w["waterfall"])[0, 0]  # rotor_end horizontal: (freq, window)
    f_peak = np.array(w["freq_hz"])[np.argmax(spec, axis=0)]
    np.testing.assert_allclose(f_peak, np.array(w["speeds_rpm"]) / 60.0, atol=WATERFALL_LINE_TOL_HZ,
                               err_msg="waterfall maximum on the 1x order line")


def test_two_per_rev_force_shows_on_the_2x_order():
    cuts = []
    for f2 in (0.0, 1.0):
        r = simulate_ramp(DESC, 600.0, 700.0, 2.0, two_per_rev_n=f2)
        rng = np.random.default_rng(0)
        x = r.displacement_m + 1e-9 * rng.standard_normal(r.displacement_m.shape)  # a noise floor
        cuts.append(order_analysis(x, r.tacho_rad, r.sample_rate_hz, sensors=list(r.sensors),
                                   window_s=0.5).order_cuts[1])
    assert np.median(cuts[1] / cuts[0]) > TWO_PER_REV_MIN_GAIN


@pytest.mark.parametrize("argv, needle", [
    (["runup", "--from-rpm", "900", "--to-rpm", "900"], "--from-rpm"),
    (["runup", "--duration-s", "-1"], "--duration-s"),
    (["runup", "--noise-ratio", "-1"], "--noise-ratio"),
    # refused before the simulation (each used to simulate and then fail, or fail inside the solver)
    (["runup", "--unbalance-kg-m", "0"], "--unbalance-kg-m"),
    (["runup", "--unbalance-kg-m", "1e30"], "--unbalance-kg-m"),
    (["runup", "--duration-s", "0.3"], "--duration-s"),
    (["runup", "--duration-s", "601"], "--duration-s"),
    (["forced", "--unbalance-kg-m", "1e30"], "--unbalance-kg-m"),
])
def test_bad_runup_input_is_one_line_exit_2(argv, needle, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1, err


@pytest.mark.slow
def test_slower_ramps_move_the_peak_to_where_the_ramp_leaves_the_band():
    """Run-up and run-down through 1250-1350 rpm at 10, 5 and 2.5 rpm/s (~3 min).

    Inside the band the forced 1x response has no steady state (it grows); on either side of it
    the steady response diverges towards the edges (an exponent reaches Re rho = 0 there). So as
    the ramp slows, the peak moves to the edge where the ramp leaves the band -- above it for a
    run-up, below for a run-down -- and grows, instead of converging to the critical speed."""
    times, speeds = linear_ramp(1250.0, 1350.0, 10.0)
    (band,) = band_amplification(DESC, times, speeds).bands
    lo, hi = band.band_rpm
    for frm, to, exit_edge in ((1250.0, 1350.0, hi), (1350.0, 1250.0, lo)):
        peaks = []
        for dur in (10.0, 20.0, 40.0):
            r = simulate_ramp(DESC, frm, to, dur)
            oa = order_analysis(r.displacement_m, r.tacho_rad, r.sample_rate_hz, sensors=list(r.sensors),
                                window_s=1.0, overlap=0.9)
            peaks.append(oa.order1_peaks[0])
        dist = [abs(p["speed_rpm"] - exit_edge) for p in peaks]
        amps = [p["amplitude_m"] for p in peaks]
        assert dist[0] > dist[1] > dist[2], (frm, to, peaks)
        assert amps[0] < amps[1] < amps[2], (frm, to, peaks)
        side = np.sign(to - frm)
        assert all(side * (p["speed_rpm"] - exit_edge) > 0 for p in peaks), "peaks lie beyond the exit edge"


def test_waterfall_of_an_all_zero_record_is_drawn():
    """A record with no response (U = 0 and no 2/rev force, through the library) must plot, not fail
    on a log colour scale with vmin > vmax."""
    from comparisons.report.figures.rig_plots import plot_waterfall

    w = {"freq_hz": [0.0, 1.0, 2.0], "speeds_rpm": [600.0, 650.0], "waterfall": np.zeros((1, 2, 3, 2)).tolist(),
         "sensors": [{"name": "tip", "x_m": 1.0}], "directions": ["horizontal", "vertical"], "window_s": 1.0}
    fig = plot_waterfall(w)
    assert any("no response" in t.get_text() for t in fig.axes[0].texts)
