"""Figures a reviewer reads: what the axes show, checked as structure (no pixels).

The Campbell inputs are straight whirl lines f = f0 +- a * s, whose crossings with the
excitation lines f = k s / 60 are known in closed form, s = f0 / (k / 60 -+ a); the
linear-model figures get small synthetic dicts in the documented JSON shapes. The agreement
figures draw typed ``validate`` results: the real quick run of ``tests/data`` (the fixture of
``tests/test_results_types.py``) with the part under test replaced by a constructed one.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import lzma
import re
from pathlib import Path

import numpy as np
import pytest
from matplotlib import colors as mcolors

from comparisons.report import figures as plotting
from comparisons.report.figures import agreement_plots, linear_plots

from comparisons.report.figures import PlotError
from comparisons.results.schema import SchemaError
from comparisons.results.validate_results import (FloquetBlock, HillBlock, IdentifiedBlock, Mutation, SpeedPoint,
                                                  StepConvergence, TimeHistory, ValidateResults)

#: ``rotorstab validate --speeds-rpm 1125,1299 --quick`` as stored (see ``tests/test_results_types.py``).
VALIDATE = json.loads(lzma.open(Path(__file__).parent / "data" / "validate_quick_1125_1299rpm.results.json.xz").read())

#: Crossings of straight lines located by linear interpolation are exact up to round-off
#: of the interpolation formula (values ~1e3 rpm).
CROSSING_ATOL_RPM = 1e-9
#: "Round" unit circle: equal extents in display pixels, up to the pixel snapping of the
#: axes box (about one pixel at 100 dpi).
ROUND_CIRCLE_ATOL_PX = 1.5
#: A value the figure draws from the data it was given (marker position, tick at a step):
#: equal up to float round-off.
SAME_VALUE_RTOL = 1e-12
#: Whirl line of mode 1 (Hz at rest, Hz per rpm) and a second mode far above the 2x line.
F0_HZ, SLOPE_HZ_PER_RPM = 19.75, 0.0015
F_HIGH_HZ = 460.0
SPEEDS_RPM = np.linspace(0.0, 2500.0, 51)


def _campbell(f_high=F_HIGH_HZ, **extra):
    s = SPEEDS_RPM
    return {"speeds_rpm": s.tolist(),
            "forward_hz": [(F0_HZ + SLOPE_HZ_PER_RPM * s).tolist(), (f_high + 0.0 * s).tolist()],
            "backward_hz": [(F0_HZ - SLOPE_HZ_PER_RPM * s).tolist(), (f_high - 1.0 + 0.0 * s).tolist()],
            **extra}


def _closed_form_crossings():
    """(rpm, Hz) where f0 +- a s = k s / 60, for k = 1, 2, inside the speed range."""
    out = []
    for sign in (1.0, -1.0):
        for k in (1, 2):
            s = F0_HZ / (k / 60.0 - sign * SLOPE_HZ_PER_RPM)
            if SPEEDS_RPM[0] <= s <= SPEEDS_RPM[-1]:
                out.append((s, k * s / 60.0))
    return sorted(out)


def _origin(**kw):
    base = {"band_rpm": [1220.0, 1250.0], "kind": "forward-critical", "modes": [1], "order": 1,
            "crossing_rpm": 1234.0, "exponent_imag_over_half_omega_p": 0.0}
    return {**base, **kw}


def _legend_outside_axes(ax) -> bool:
    """The legend box lies beside or below the axes box, so it covers no data."""
    ax.figure.canvas.draw()
    leg = ax.get_legend()
    if leg is None:
        return False
    box, frame = leg.get_window_extent(), ax.get_window_extent()
    return box.x0 >= frame.x1 or box.y1 <= frame.y0


# ---------------------------------------------------------------------------------------
# Campbell
# ---------------------------------------------------------------------------------------
def test_excitation_crossings_match_the_closed_form():
    fig_data = _campbell()
    curves = [(0, "forward", np.array(fig_data["forward_hz"][0])),
              (0, "backward", np.array(fig_data["backward_hz"][0]))]
    got = sorted(plotting.excitation_crossings(SPEEDS_RPM, curves))
    want = _closed_form_crossings()
    assert len(got) == len(want) == 4
    np.testing.assert_allclose(np.array(got), np.array(want), rtol=0, atol=CROSSING_ATOL_RPM,
                               err_msg="1x/2x crossings of straight whirl lines")


def test_campbell_default_view_holds_the_crossings_not_the_high_modes():
    ax = plotting.plot_campbell(_campbell()).axes[0]
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    for s, f in _closed_form_crossings():
        assert x0 <= s <= x1 and y0 <= f < y1, f"crossing at {s:.0f} rpm, {f:.1f} Hz outside the view"
    assert y1 < 0.2 * F_HIGH_HZ, "the view must zoom on the crossings, not show the 460 Hz mode"
    assert "1 higher mode" in ax.get_title(), "a mode left out of the view must be counted"
    labels = ax.get_legend_handles_labels()[1]
    assert "mode 1" in labels and "mode 2" not in labels


def test_campbell_full_range_shows_every_mode():
    ax = plotting.plot_campbell(_campbell(), full_range=True).axes[0]
    assert ax.get_ylim()[1] >= F_HIGH_HZ
    assert "mode 2" in ax.get_legend_handles_labels()[1]
    assert "not shown" not in ax.get_title()


def test_campbell_without_crossings_still_shows_the_lines_and_the_lowest_mode():
    s = SPEEDS_RPM
    c = {"speeds_rpm": s.tolist(), "forward_hz": [(200.0 + 0 * s).tolist()],
         "backward_hz": [(199.0 + 0 * s).tolist()]}
    ax = plotting.plot_campbell(c).axes[0]
    assert ax.get_ylim()[1] > 200.0 > 2 * s[-1] / 60.0


def test_campbell_band_origin_is_shaded_and_its_crossing_starred_on_the_whirl_curve():
    o = _origin()
    ax = plotting.plot_campbell(_campbell(), band_origins=[o]).axes[0]
    spans = [p for p in ax.patches if p.get_label() == "unstable band"]
    assert len(spans) == 1
    x0 = spans[0].get_x()  # axvspan: a Rectangle in (data x, axes y)
    np.testing.assert_allclose([x0, x0 + spans[0].get_width()], o["band_rpm"], rtol=0, atol=CROSSING_ATOL_RPM,
                               err_msg="band shaded over band_rpm")
    stars = [ln for ln in ax.lines if ln.get_marker() == "*"]
    assert len(stars) == 1
    f_expected = F0_HZ + SLOPE_HZ_PER_RPM * o["crossing_rpm"]  # forward whirl of mode 1 there
    np.testing.assert_allclose([stars[0].get_xdata()[0], stars[0].get_ydata()[0]],
                               [o["crossing_rpm"], f_expected], rtol=SAME_VALUE_RTOL,
                               err_msg="star on the forward whirl of mode 1 at crossing_rpm")
    assert ax.get_ylim()[1] > f_expected
    texts = [t.get_text() for t in ax.texts]
    assert any("forward-critical" in t and "mode 1" in t and "1234 rpm" in t for t in texts), texts


def test_campbell_combination_origin_is_a_dashed_line_and_origins_may_come_in_the_dict():
    o = _origin(kind="sum-combination", modes=[1, 2], crossing_rpm=1500.0, band_rpm=[1490, 1510])
    ax = plotting.plot_campbell(_campbell(band_origins=[o])).axes[0]
    dashed = [ln for ln in ax.lines if ln.get_linestyle() == "--" and len(ln.get_xdata()) == 2
              and np.allclose(ln.get_xdata(), 1500.0)]
    assert dashed, "combination crossing drawn as a vertical dashed line"
    assert any("sum-combination" in t.get_text() and "1+2" in t.get_text() for t in ax.texts)


@pytest.mark.parametrize(("bad", "field"), [
    ({"kind": "resonance"}, "'kind' is 'resonance'"),
    ({"band_rpm": None}, "'band_rpm'"),
    ({"band_rpm": [1.0, "x"]}, "'band_rpm' must be [lo, hi]"),
    ({"modes": "1"}, "'modes'"),
])
def test_campbell_bad_band_origin_names_the_field(bad, field):
    with pytest.raises(PlotError, match=r"band_origins\[0\].*" + re.escape(field)):
        plotting.plot_campbell(_campbell(), band_origins=[_origin(**bad)])


def test_campbell_legend_outside_the_data():
    assert _legend_outside_axes(plotting.plot_campbell(_campbell()).axes[0])


# ---------------------------------------------------------------------------------------
# stability map
# ---------------------------------------------------------------------------------------
def _map(factors, n_s=8):
    speeds = np.linspace(300.0, 2500.0, n_s)
    data = np.array([[[-1.0 - 0.1 * a + 0.0 * s for s in speeds] for a in range(len(factors))]])
    data[0, 0, 3] = 0.5  # unstable cell on the row of the FIRST factor given
    bands = [[[[float(speeds[3]), float(speeds[3])]]] + [[] for _ in factors[1:]]]
    return {"speeds_rpm": speeds.tolist(), "damping_ratios": [0.02], "asymmetry_factors": list(factors),
            "max_real_exponent": data.tolist(), "unstable_bands_rpm": bands}


def test_stability_map_one_equal_row_per_factor_labelled_with_the_factor():
    factors = [2.0, 0.1, 1.0, 0.5]  # unsorted on purpose
    ax = plotting.plot_stability_map(_map(factors)).axes[0]
    n = len(factors)
    np.testing.assert_array_equal(ax.get_yticks(), np.arange(n), err_msg="one tick per row")
    assert [t.get_text() for t in ax.get_yticklabels()] == ["0.1", "0.5", "1", "2"]
    assert ax.get_ylim() == (-0.5, n - 0.5), "every row fully inside the axes (no clipped rows)"
    z = ax.collections[0].get_array()
    assert z.shape == (n, 8), "one mesh row per factor"
    # the data of factor 2.0 (given first) must sit in the top row (ascending order)
    assert z[n - 1, 3] == 0.5 and np.all(z[:n - 1, 3] < 0)
    outlines = [p for p in ax.patches if not p.get_fill()]
    assert len(outlines) == 1 and outlines[0].get_y() == n - 1 - 0.5 and outlines[0].get_height() == 1.0


def test_stability_map_accepts_a_zero_factor():
    ax = plotting.plot_stability_map(_map([0.0, 1.0])).axes[0]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["0", "1"]


# ---------------------------------------------------------------------------------------
# multipliers, exponents, time history, step convergence
# ---------------------------------------------------------------------------------------
def test_multiplier_axes_equal_aspect_and_the_unit_circle_is_round_on_screen():
    mu = [[0.5, 0.5], [0.5, -0.5], [-0.9, 0.1], [-0.9, -0.1]]
    fig = plotting.plot_multipliers({"speed_rpm": 1125.0, "multipliers": mu})
    fig.canvas.draw()
    for ax in fig.axes:
        assert ax.get_aspect() == 1.0
    ax = fig.axes[0]
    circle = next(ln for ln in ax.lines if ln.get_label() == "unit circle")
    px = ax.transData.transform(np.column_stack([circle.get_xdata(), circle.get_ydata()]))
    width, height = np.ptp(px[:, 0]), np.ptp(px[:, 1])
    assert abs(width - height) <= ROUND_CIRCLE_ATOL_PX, f"circle {width:.1f} x {height:.1f} px"
    assert _legend_outside_axes(ax), "legend must not cover multipliers near the circle"


def _results(**parts) -> ValidateResults:
    """The real quick run's results with ``parts`` (fields of :class:`ValidateResults`) replaced."""
    return dataclasses.replace(ValidateResults.from_dict(VALIDATE), **parts)


def _speed(sp, ex):
    """An agreeing point whose Hill, Floquet and identified exponents are ``ex``, leading values not stored."""
    return SpeedPoint(speed_rpm=sp, status="ok", message="", verdict="agree",
                      hill=HillBlock(exponents_1_s=ex, max_real_exponent=None, max_edge_weight=None),
                      floquet=FloquetBlock(exponents_1_s=ex, multipliers=ex, max_real_exponent=None,
                                           max_multiplier_modulus=None),
                      identified=IdentifiedBlock(modes=None, exponents_1_s=ex, exponents_h1_1_s=ex,
                                                 exponents_h2_1_s=ex, max_real_exponent=None, error_estimate=1e-4,
                                                 error_estimates=[1e-4], model_order=2, residual=None,
                                                 as_measured=None),
                      leading_delta_re_1_s=None)


def test_exponent_legends_outside_and_units_on_both_axes():
    fig = plotting.plot_exponents_vs_speed(_results(speeds=(_speed(600.0, [[-1.0, 120.0], [-1.0, -120.0]]),
                                                            _speed(1200.0, [[-0.5, 120.0], [-0.5, -120.0]]))))
    for ax in fig.axes:
        assert _legend_outside_axes(ax)
        assert "[1/s]" in ax.get_ylabel()
    assert fig.axes[1].get_xlabel() == "speed [rpm]"
    assert any("\u00b1" in str(p.get_label()) for p in fig.axes[1].patches), "tolerance shown as +-"
    lead = next(ln for ln in fig.axes[0].lines if ln.get_label() == "Hill (leading)")
    assert list(lead.get_xdata()) == [600.0, 1200.0] and list(lead.get_ydata()) == [-1.0, -0.5]


def test_time_history_units_outside_the_absolute_value_bars():
    t = np.linspace(0.0, 1.0, 200)
    fig = plotting.plot_time_history(TimeHistory(speed_rpm=1125.0, t_s=t.tolist(),
                                                 signal=(np.exp(-t) * np.cos(60 * t)).tolist(),
                                                 signal_label="tip displacement w [m]", envelope_t_s=t.tolist(),
                                                 envelope=np.exp(-t).tolist(), identified_exponent_1_s=-1.0))
    top, low = fig.axes
    assert top.get_ylabel() == "response [m]" and low.get_ylabel().startswith("|response| [m]")
    assert "tip displacement w" in top.get_title()
    assert all(_legend_outside_axes(ax) for ax in fig.axes)


def test_step_convergence_ticks_at_the_steps_used():
    h = [4.6e-4, 2.3e-4, 1.15e-4, 5.8e-5]
    s = StepConvergence(speed_rpm=1300.0, step_s=h, steps_per_period=[50, 100, 200, 400],
                        leading_real_exponent_1_s=[0.1 + 50 * x**2 for x in h], extrapolated_1_s=0.1,
                        reference_1_s=0.1)
    fig = plotting.plot_step_convergence(s)
    ax = fig.axes[0]
    np.testing.assert_allclose(sorted(ax.get_xticks()), sorted(h), rtol=SAME_VALUE_RTOL,
                               err_msg="major ticks exactly at the time steps")
    fig.canvas.draw()
    minor = [t.get_text() for t in ax.xaxis.get_minorticklabels() if t.get_text()]
    assert minor == [], f"minor tick labels crowd the axis: {minor}"


# ---------------------------------------------------------------------------------------
# mutation tests
# ---------------------------------------------------------------------------------------
def test_mutations_one_row_each_coloured_by_flagged_and_bands_in_view():
    v = _results(unstable_bands_rpm=[[1291.6, 1306.9]],
                 mutations=(Mutation(name="flipped_gyroscopic", flagged=True, n_speeds_flagged=1,
                                     flagged_at_rpm=[1125.0], band_rpm=[[1087.4, 1093.9]], note=""),
                            Mutation(name="harmless", flagged=False, n_speeds_flagged=0, flagged_at_rpm=[],
                                     band_rpm=[[1291.6, 1306.9]], note=""),
                            Mutation(name="no_band", flagged=True, n_speeds_flagged=0, flagged_at_rpm=[],
                                     band_rpm=[], note="")))
    assert [p.speed_rpm for p in v.speeds] == [1125.0, 1299.0], "the fixture's compared speeds"
    ax = plotting.plot_mutations(v).axes[0]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["as described", "flipped_gyroscopic",
                                                            "harmless", "no_band"]
    x0, x1 = ax.get_xlim()
    assert x0 < 1087.4 and 1306.9 < x1, "every band inside the speed axis"
    bars = ax.collections  # broken_barh: described, then one per mutation
    assert len(bars) == 4
    colours = [mcolors.to_hex(b.get_facecolor()[0]) for b in bars[1:3]]
    assert colours == [mcolors.to_hex(agreement_plots.COLOR_FLAGGED), mcolors.to_hex(agreement_plots.COLOR_MISSED)], \
        "flagged row green, missed row red"
    assert any(t.get_text() == "no unstable band" for t in ax.texts)
    crosses = [ln for ln in ax.lines if ln.get_marker() == "x"]
    assert [(c.get_xdata()[0], c.get_ydata()[0]) for c in crosses if len(c.get_xdata())] == [(1125.0, 1)]
    compared = [ln.get_xdata()[0] for ln in ax.lines if ln.get_linestyle() == ":"]
    assert compared == [1125.0, 1299.0], "both compared speeds lie in the view and are drawn"
    assert _legend_outside_axes(ax)


def test_mutations_from_stored_json_without_a_name_name_the_key_path():
    d = copy.deepcopy(VALIDATE)
    del d["mutations"][1]["name"]
    with pytest.raises(SchemaError, match=re.escape("at mutations/1/name: missing")):
        plotting.plot_mutations(d)


def test_stability_map_zooms_on_narrow_bands_and_the_window_holds_them():
    m = _map([0.5, 1.0, 2.0], n_s=221)  # 10 rpm cells; the band is one cell
    m["unstable_bands_rpm"] = [[[], [[1291.6, 1306.9]], [[1250.0, 1352.0]]]]
    fig = plotting.plot_stability_map(m)
    zoomed = [ax for ax in fig.axes if ax.get_label() == linear_plots.MAP_ZOOM_LABEL]
    assert len(zoomed) == 1 and len(fig.axes) == 3, "full panel, zoom panel, colour bar"
    x0, x1 = zoomed[0].get_xlim()
    assert x0 < 1250.0 and 1352.0 < x1, "zoom window must hold every band"
    assert x1 - x0 < linear_plots.MAP_ZOOM_MAX_FRACTION * (2500.0 - 300.0)
    assert len(plotting.plot_stability_map(m, zoom=False).axes) == 2, "zoom=False: no zoom row"


def test_multiplier_title_carries_the_stored_word_or_the_one_rule():
    mu = [[1.0, 0.0], [0.5, 0.0]]
    title = plotting.plot_multipliers({"speed_rpm": 900.0, "multipliers": mu,
                                       "stability": "marginal"}).axes[0].get_title()
    assert "(marginal)" in title
    # |mu| = 1 exactly: growth per period ln 1 = 0 is marginal by the one rule, not "stable"
    title = plotting.plot_multipliers({"speed_rpm": 900.0, "multipliers": mu}).axes[0].get_title()
    assert "(marginal)" in title
    with pytest.raises(PlotError, match="'stability' is 'ok'"):
        plotting.plot_multipliers({"speed_rpm": 900.0, "multipliers": mu, "stability": "ok"})


def test_exponents_read_under_the_schema_name():
    ex = [[-0.4, 120.0], [-0.4, -120.0], [-2.0, 300.0]]
    ax = plotting.plot_exponents_vs_speed(_results(speeds=(_speed(800.0, ex),))).axes[0]
    assert ax.containers, "identified exponents (exponents_1_s) drawn with error bars"
    lead = next(ln for ln in ax.lines if ln.get_label() == "Floquet (leading)")
    assert lead.get_ydata()[0] == -0.4


def test_campbell_critical_speed_explaining_a_band_is_labelled_once():
    crit = [{"forward_1x": [1234.0], "backward_1x": [1100.0]}]
    ax = plotting.plot_campbell(_campbell(critical_speeds_rpm=crit), band_origins=[_origin()]).axes[0]
    texts = [t.get_text() for t in ax.texts]
    assert sum("1234 rpm" in t for t in texts) == 1, texts
    assert "1100 rpm" in texts, "other critical speeds keep their label"


def test_the_mesh_cost_figure_draws_the_stored_tables():
    """``benchmarks/bench_mesh.py`` stores its cost tables next to the figure and draws it from them:
    the stored files read back into one line per command, the multibody table on its own axes."""
    figures = Path(__file__).resolve().parents[1] / "docs" / "figures"
    data = json.loads((figures / "mesh_cost.json").read_text(encoding="utf-8"))
    data["multibody"] = json.loads((figures / "mesh_cost_validate.json").read_text(encoding="utf-8"))
    fig = linear_plots.plot_mesh_cost(data)
    left, right = fig.axes[:2]
    assert {ln.get_label() for ln in left.get_lines()} == set(data["cpu_s"])
    (line,) = right.get_lines()
    np.testing.assert_array_equal(line.get_ydata(), data["multibody"]["cpu_s"]["validate --sweep-only"],
                                  err_msg="the validate panel draws the stored CPU times")
    bad = dict(data, multibody={"elements_per_span": [1, 2], "cpu_s": {"validate": [1.0]}})
    with pytest.raises(PlotError, match=r"multibody\.cpu_s\.validate' has 1 values for 2 meshes"):
        linear_plots.plot_mesh_cost(bad)
