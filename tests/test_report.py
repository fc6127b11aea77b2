"""Plotting and HTML report: structure of the figures, the page's reading of its typed input.

Synthetic result dicts of the shape ``rotorstab validate`` writes (every one reads into
:class:`comparisons.results.validate_results.ValidateResults`; no numerics are run). The
figure checks are structural (number of panels, presence of the unit circle, files written);
the page checks read back the values it shows, and that every verdict on it is the stored one.
"""

from __future__ import annotations

import base64
import copy
import json
import math
import re

import numpy as np
import pytest
from matplotlib.figure import Figure

from comparisons.report import figures as plotting

from comparisons.report import html as report
from comparisons.report import validate_page
from comparisons.results.schema import SCHEMA, SchemaError, check
from comparisons.results.validate_results import ForcedRecord, ValidateResults
from comparisons.report.figures import PlotError

#: Distance tolerance for "this line is the unit circle" (the circle is drawn with 721
#: samples, so every point lies on |z| = 1 up to float rounding).
UNIT_CIRCLE_ATOL = 1e-12
#: PNG signature (first 8 bytes of every PNG file).
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


# ---------------------------------------------------------------------------------------
# synthetic inputs
# ---------------------------------------------------------------------------------------
def _c(z):
    return [[float(np.real(v)), float(np.imag(v))] for v in z]


def stab_dict(speed=1125.0, mmax=1.0004):
    mu = np.array([mmax * np.exp(0.3j), mmax * np.exp(-0.3j), 0.9 * np.exp(2.0j), 0.9 * np.exp(-2.0j)])
    return {"speed_rpm": speed, "method": "floquet", "multipliers": _c(mu), "exponents_1_s": _c(np.log(mu) / 0.1),
            "max_real_exponent": float(np.log(mmax) / 0.1), "max_multiplier_modulus": float(np.max(np.abs(mu))),
            "stable": mmax < 1, "stability": "stable" if mmax < 1 else "unstable"}


def map_dict(n_d=3, n_a=4, n_s=12):
    speeds = np.linspace(300.0, 2500.0, n_s)
    data = -0.5 + 0.1 * np.random.default_rng(0).standard_normal((n_d, n_a, n_s))
    data[0, 2, 3:5] = 0.02  # an unstable band
    data[1, 0, 7] = np.nan  # a failed point
    bands = [[[] for _ in range(n_a)] for _ in range(n_d)]
    bands[0][2] = [[float(speeds[3]), float(speeds[4])]]
    nested = [[[None if math.isnan(x) else float(x) for x in row] for row in plane] for plane in data]
    return {"method": "hill", "speeds_rpm": speeds.tolist(), "damping_ratios": [0.005, 0.02, 0.05][:n_d],
            "asymmetry_factors": [0.1, 0.5, 1.0, 2.0][:n_a], "max_real_exponent": nested,
            "unstable_bands_rpm": bands, "failures": []}


def campbell_dict():
    s = np.linspace(0.0, 2500.0, 26)
    return {"speeds_rpm": s.tolist(),
            "forward_hz": [(19.75 + 0.002 * s).tolist(), (60.0 + 0.004 * s).tolist()],
            "backward_hz": [(19.75 - 0.002 * s).tolist(), (60.0 - 0.004 * s).tolist()],
            "critical_speeds_rpm": [{"forward_1x": [1240.0], "backward_1x": [1110.0],
                                     "forward_2x": [605.0], "backward_2x": [585.0]},
                                    {"forward_1x": [], "backward_1x": [], "forward_2x": [],
                                     "backward_2x": []}]}


def speed_entry(sp, status="ok", lead=-0.1):
    """A per-speed entry as the sweep writes it; a failed one as a crashed worker leaves it."""
    if status == "failed":
        return {"speed_rpm": sp, "status": "failed", "verdict": "failed", "message": "<b>diverged</b>"}
    ex = _c([lead + 120j, lead - 120j, -0.5 + 300j])
    ident = _c([lead + 2e-4 + 120j])
    return {"speed_rpm": sp, "status": status, "message": "",
            "hill": {"exponents_1_s": ex, "max_real_exponent": lead, "max_edge_weight": 1e-9, "harmonics": 2},
            "floquet": {"exponents_1_s": ex, "multipliers": ex, "max_real_exponent": lead,
                        "max_multiplier_modulus": 0.9999},
            "identified": {"modes": None, "exponents_1_s": ident, "exponents_h1_1_s": ident,
                           "exponents_h2_1_s": ident, "max_real_exponent": lead + 2e-4, "error_estimate": 1e-4,
                           "error_estimates": [1e-4], "model_order": 4, "residual": 1e-6, "as_measured": None,
                           "steps_per_period": [200, 400], "leading_by_steps_1_s": {"200": lead, "400": lead}},
            "leading_delta_re_1_s": 2e-4, "max_window_delta_re_1_s": 2e-4, "min_mac": 0.99999,
            "matched": [{"predicted": ex[0], "identified": ident[0], "delta_re_1_s": 2e-4, "judged": True,
                         "mac": 0.99999}],
            "predicted_stable": True, "identified_stable": True, "verdict": "agree", "reasons": [],
            "settings": {"step_s": [1e-4, 5e-5], "steps_per_period": [200, 400], "periods": 40, "duration_s": 4.0,
                         "amplitude_m": 1e-3, "trajectories": 5, "max_amplitude_m": 1e-3, "richardson_order": 2,
                         "wall_time_s": 1.0}}


def history_dict():
    t = np.linspace(0.0, 2.0, 400)
    return {"speed_rpm": 1125.0, "t_s": t.tolist(), "signal": (1e-3 * np.exp(-0.1 * t) * np.cos(120 * t)).tolist(),
            "signal_label": "w tip [m]", "envelope_t_s": t.tolist(),
            "envelope": (1e-3 * np.exp(-0.1 * t)).tolist(), "identified_exponent_1_s": -0.1}


def step_dict():
    h = np.array([4e-4, 2e-4, 1e-4, 5e-5])
    return {"speed_rpm": 1125.0, "step_s": h.tolist(), "steps_per_period": [50, 100, 200, 400],
            "leading_real_exponent_1_s": (-0.1 + 50.0 * h**2).tolist(),
            "extrapolated_1_s": -0.1, "reference_1_s": -0.10001}


def results_dict():
    speeds = [speed_entry(sp) for sp in (600.0, 1125.0, 2500.0)] + [speed_entry(1800.0, "failed")]
    return {
        "schema": SCHEMA, "kind": validate_page.VALIDATE_KIND, "created_utc": "2024-01-01T00:00:00Z",
        "software": {"rotorstab": "0.1.0", "numpy": np.__version__, "scipy": "x", "exudyn": "1.13.6",
                     "python": "3.11"},
        "config": {"tube": {"length_m": 3.5}, "rotor": {"delta_j_kg_m2": 0.066},
                   "damping": {"modal_damping_ratio": 0.02}},
        "settings": {"periods": 40, "steps_per_period": [200, 400], "trajectories": None, "amplitude_m": 1e-3,
                     "seed": 1, "screen_margin_1_s": 1.0, "harmonics": None, "workers": 2, "integrator": "Exudyn",
                     "identification": "DMD", "reused_points": 0},
        "tolerances": {"leading_exponent_1_s": 1e-3, "exponent_1_s": 1e-2, "exponent_window_1_s": -3.0,
                       "marginal_1_s": 1e-3, "mode_mac_min": 0.9999},
        "summary": {"verdict": "not confirmed", "n_speeds": 4, "n_failed": 1, "n_agree": 3,
                    "max_leading_delta_1_s": 2e-4},
        "speeds": speeds,
        "unstable_bands_rpm": [[1100.0, 1150.0]],
        "map": map_dict(),
        "campbell": campbell_dict(),
        "multipliers": {"1125": stab_dict(), "2500": stab_dict(2500.0, 0.98)},
        "time_history": history_dict(),
        "step_convergence": step_dict(),
        "findings": ["<script>alert('x')</script> the paper's band is not reproduced"],
        "mutations": [{"name": "no gyroscopic term", "flagged": True, "n_speeds_flagged": 3,
                       "flagged_at_rpm": [600.0, 1125.0, 2500.0], "band_rpm": [[900.0, 1000.0]], "note": "a & b"}],
    }


def sweep_only_dict():
    """:func:`results_dict` as ``rotorstab validate --sweep-only`` writes it (no extras)."""
    return {k: v for k, v in results_dict().items() if k not in ValidateResults.EXTRAS}


def _table(sections, title, caption=None):
    """The table of the section ``title`` (the one with ``caption`` if given)."""
    (sec,) = [s for s in sections if s.title == title]
    return [t for t in sec.tables if caption is None or t.caption == caption][0]


def _is_unit_circle(line) -> bool:
    x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
    return x.size > 100 and np.allclose(np.hypot(x, y), 1.0, atol=UNIT_CIRCLE_ATOL)


# ---------------------------------------------------------------------------------------
# plotting
# ---------------------------------------------------------------------------------------
def test_multipliers_has_unit_circle_equal_aspect_and_zoom():
    fig = plotting.plot_multipliers(stab_dict())
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 2, "main plane + zoom axes expected"
    for ax in fig.axes:
        assert sum(_is_unit_circle(ln) for ln in ax.lines) == 1, "exactly one unit circle per axes"
        assert ax.get_aspect() == 1.0
    title = fig.axes[0].get_title()
    assert "1125" in title and "1.0004" in title and "UNSTABLE" in title
    # zoom window contains the largest multiplier
    mu = 1.0004 * np.exp(0.3j)
    (x0, x1), (y0, y1) = fig.axes[1].get_xlim(), fig.axes[1].get_ylim()
    assert x0 < mu.real < x1 and y0 < mu.imag < y1
    assert x1 - x0 < 0.5, "zoom axes should be much narrower than the full plane"


def test_stability_map_one_panel_per_damping_ratio_with_centred_norm():
    m = map_dict()
    fig = plotting.plot_stability_map(m)
    panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert len(panels) == 3, "one panel per damping ratio"
    assert len(fig.axes) == 4, "three panels + one colour bar"
    norm = panels[0].collections[0].norm
    assert norm.vcenter == 0.0, "diverging scale must be centred at 0"
    assert "0.5" in panels[0].get_title() and "2" in panels[1].get_title()
    # failed point hatched in panel 1, unstable band outlined in panel 0
    assert any(p.get_hatch() for p in panels[1].patches), "failed point must be hatched"
    assert any(not p.get_fill() for p in panels[0].patches), "unstable band outline missing"
    assert [t.get_text() for t in panels[0].get_yticklabels()] == ["0.1", "0.5", "1", "2"], \
        "one row per asymmetry factor, labelled with the factor"


def test_stability_map_shape_mismatch_raises():
    m = map_dict()
    m["speeds_rpm"] = m["speeds_rpm"][:-1]
    with pytest.raises(PlotError, match="max_real_exponent"):
        plotting.plot_stability_map(m)


def test_campbell_lines_and_critical_markers():
    fig = plotting.plot_campbell(campbell_dict())
    ax = fig.axes[0]
    styles = [ln.get_linestyle() for ln in ax.lines if len(ln.get_xdata())]  # not legend keys
    assert styles.count("-") >= 2 + 1, "two forward curves + the 1x line"
    assert styles.count("--") == 2, "two backward curves dashed"
    assert styles.count(":") == 1, "one 2x line"
    assert len(ax.texts) == 4, "each critical speed annotated"
    # a 2x critical marker sits on the 2x line
    xs = [(ln.get_xdata()[0], ln.get_ydata()[0]) for ln in ax.lines if ln.get_marker() == "s"]
    assert xs and math.isclose(xs[0][1], 2 * xs[0][0] / 60.0)


def test_exponents_vs_speed_two_panels_tolerance_and_failed():
    res = results_dict()
    fig = plotting.plot_exponents_vs_speed(res)
    assert len(fig.axes) == 2
    ax, axd = fig.axes
    labels = [ln.get_label() for ln in ax.lines]
    assert "Hill (leading)" in labels and "Floquet (leading)" in labels and "failed speed" in labels
    assert ax.containers, "identified exponents drawn with error bars"
    assert any("tolerance" in str(p.get_label()) for p in axd.patches), "tolerance band missing"
    delta = [ln for ln in axd.lines if ln.get_label() == "identified - Floquet"][0]
    y = np.asarray(delta.get_ydata(), float)
    assert np.isnan(y).sum() == 1, "failed speed has no difference"


def test_time_history_step_and_mesh_convergence():
    fig = plotting.plot_time_history(history_dict())
    assert len(fig.axes) == 2 and fig.axes[1].get_yscale() == "log"
    assert len(fig.axes[0].lines) == 3, "signal and +- envelope"
    fig = plotting.plot_step_convergence(step_dict())
    ax = fig.axes[0]
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    guide = [ln for ln in ax.lines if ln.get_label() == "slope 2"]
    assert len(guide) == 1
    x, y = np.asarray(guide[0].get_xdata()), np.asarray(guide[0].get_ydata())
    slope = np.log(y[1] / y[0]) / np.log(x[1] / x[0])
    assert math.isclose(slope, 2.0, rel_tol=1e-12)
    fig = plotting.plot_convergence_table({"elements_per_span": [1, 2, 4],
                                           "relative_error": [[1e-2, 5e-2], [6e-4, 3e-3], [4e-5, 2e-4]]})
    assert len(fig.axes[0].lines) == 2


@pytest.mark.parametrize(
    ("fn", "data", "key"),
    [
        (plotting.plot_multipliers, stab_dict(), "multipliers"),
        (plotting.plot_stability_map, map_dict(), "damping_ratios"),
        (plotting.plot_campbell, campbell_dict(), "backward_hz"),
    ],
)
def test_missing_required_key_raises_plot_error(fn, data, key):
    bad = copy.deepcopy(data)
    del bad[key]
    with pytest.raises(PlotError, match=re.escape(repr(key))):
        fn(bad)


@pytest.mark.parametrize(
    ("fn", "data", "edit", "where"),
    [
        (plotting.plot_exponents_vs_speed, results_dict(), lambda d: d.pop("speeds"), "at speeds: missing"),
        (plotting.plot_exponents_vs_speed, results_dict(), lambda d: d["speeds"][2]["floquet"].pop("exponents_1_s"),
         "at speeds/2/floquet/exponents_1_s: missing"),
        (plotting.plot_mutations, results_dict(), lambda d: d["mutations"][0].update(flagged="yes"),
         "at mutations/0/flagged: expected true or false"),
        (plotting.plot_time_history, history_dict(), lambda d: d.pop("signal"), "at signal: missing"),
        (plotting.plot_time_history, history_dict(), lambda d: d["envelope"].pop(),
         "at envelope: expected 400 entries (one per entry of envelope_t_s), got 399"),
        (plotting.plot_step_convergence, step_dict(), lambda d: d.pop("step_s"), "at step_s: missing"),
    ],
)
def test_agreement_figures_read_stored_json_with_its_type_and_name_the_bad_key(fn, data, edit, where):
    bad = copy.deepcopy(data)
    edit(bad)
    with pytest.raises(SchemaError, match=re.escape(where)):
        fn(bad)


def test_optional_keys_may_be_missing_and_are_then_computed_or_left_out():
    # without method, max |mu| and the stability word the title computes |mu| from the multipliers
    s = stab_dict()
    for k in ("method", "max_multiplier_modulus", "stability"):
        del s[k]
    title = plotting.plot_multipliers(s).axes[0].get_title()
    assert title == "Multipliers at 1125.0 rpm\nmax |\u03bc| = 1.000400 (UNSTABLE)", title
    # without the stored bands the map outlines none (with them: the one band of panel 0)
    m = map_dict()
    outlines = [sum(not p.get_fill() for p in ax.patches) for ax in plotting.plot_stability_map(m).axes]
    assert outlines == [1, 0, 0, 0], outlines
    del m["unstable_bands_rpm"]
    outlines = [sum(not p.get_fill() for p in ax.patches) for ax in plotting.plot_stability_map(m).axes]
    assert outlines == [0, 0, 0, 0], outlines
    # without a signal label the time history calls its signal "signal" (the envelope beside it)
    h = dict(history_dict(), signal_label="")
    assert [ln.get_label() for ln in plotting.plot_time_history(h).axes[0].lines][:2] == \
        ["signal", "identified envelope (\u03c3 = -0.1 1/s)"]


# ---------------------------------------------------------------------------------------
# report
# ---------------------------------------------------------------------------------------
def test_synthetic_results_follow_the_schema_and_read_back():
    res = results_dict()
    check(res, "results_dict()")
    assert ValidateResults.from_dict(res).to_dict() == res


def test_full_report_is_self_contained_and_escaped():
    res = json.loads(json.dumps(results_dict()))  # exactly what results.json gives back
    figs = validate_page.build_validation_figures(res)
    assert list(figs) == ["stability_map", "multipliers_1125", "multipliers_2500", "exponents_vs_speed",
                          "campbell", "time_history", "step_convergence", "mutations"]
    sections = validate_page.build_validation_report(res, figs)
    html = report.render_html(sections, title="rotorstab <validation>")
    assert html.startswith("<!DOCTYPE html>")
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(https?:)?//""", html), "external resource"
    assert "http" not in html
    imgs = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', html)
    assert len(imgs) == len(figs)
    assert base64.b64decode(imgs[0])[:8] == PNG_MAGIC
    assert "<script>" not in html and "&lt;script&gt;" in html
    assert "&lt;b&gt;diverged&lt;/b&gt;" in html, "failure message escaped"
    assert "rotorstab &lt;validation&gt;" in html
    assert 'class="verdict bad"' in html and "not confirmed" in html
    assert "no gyroscopic term" in html and "a &amp; b" in html
    assert html.index("Verdict") < html.index("data:image/png")


def test_typed_and_dict_input_give_the_same_page():
    res = results_dict()
    typed = ValidateResults.from_dict(res)
    a = report.render_html(validate_page.build_validation_report(res, {}))
    b = report.render_html(validate_page.build_validation_report(typed, {}))
    assert a == b


def test_speed_table_shows_the_stored_values_and_verdicts():
    res = results_dict()
    res["speeds"][1]["verdict"] = "disagree"  # the page shows the harness's word, it does not judge
    table = _table(validate_page.build_validation_report(res, {}), "Prediction vs identification per speed",
                   "Leading characteristic exponent per speed")
    assert [r[0] for r in table.rows] == ["600.0", "1125.0", "1800.0", "2500.0"], "sorted by speed"
    assert [r[9] for r in table.rows] == ["agree", "disagree", "failed", "agree"]
    assert table.row_classes == ("good", "bad", "failed", "good")
    assert table.rows[0][1:7] == ("-0.1", "-0.1", "0.9999000", "-0.0998", "1.00e-04", "2.000e-04")
    assert table.rows[2][1:9] == ("\u2014",) * 8, "a failed point has no values"
    assert table.rows[2][10] == "<b>diverged</b>"  # escaped at render time (see the test above)


def test_malformed_results_are_a_report_error_naming_the_key():
    res = results_dict()
    del res["speeds"][0]["identified"]["max_real_exponent"]
    with pytest.raises(report.ReportError, match=re.escape("speeds/0/identified/max_real_exponent: missing")):
        validate_page.build_validation_report(res, {})
    res = results_dict()
    res["summary"]["n_agree"] = "3"
    with pytest.raises(report.ReportError, match=re.escape("summary/n_agree: expected an integer")):
        validate_page.build_validation_figures(res)


def test_sweep_only_report_has_no_extras_and_says_so():
    res = sweep_only_dict()
    figs = validate_page.build_validation_figures(res)
    assert list(figs) == ["exponents_vs_speed"]
    sections = validate_page.build_validation_report(res, figs)
    assert [s.title for s in sections] == ["Summary", "What is compared", "Prediction vs identification per speed",
                                           "Figures", "Settings, tolerances and software"]
    assert sections[0].paragraphs == ("Predicted unstable speed bands: 1100-1150 rpm.",
                                      validate_page.SWEEP_ONLY_NOTE)
    html = report.render_html(sections, "t")
    assert 'class="verdict bad"' in html and html.count("<img") == 1


def test_section_is_frozen_and_table_checks_width():
    s = report.Section("x", paragraphs=["a"])
    with pytest.raises(AttributeError):
        s.title = "y"  # type: ignore[misc]
    assert s.paragraphs == ("a",)
    with pytest.raises(report.ReportError):
        report.Table(("a", "b"), [(1,)])


def test_save_figures_and_write_report(tmp_path):
    figs = {"multipliers_1125": plotting.plot_multipliers(stab_dict()),
            "campbell": plotting.plot_campbell(campbell_dict())}
    paths = report.save_figures(figs, tmp_path / "figures")
    assert sorted(p.name for p in paths) == ["campbell.png", "campbell.svg",
                                             "multipliers_1125.png", "multipliers_1125.svg"]
    for p in paths:
        assert p.is_file() and p.stat().st_size > 0
        if p.suffix == ".png":
            assert p.read_bytes()[:8] == PNG_MAGIC
        else:
            assert "<svg" in p.read_text(encoding="utf-8")
    out = report.write_report(tmp_path, "<html></html>")
    assert out == tmp_path / "report.html" and out.read_text(encoding="utf-8") == "<html></html>"


def test_campbell_uses_the_band_origins_of_the_described_cell():
    # map cells [damping][f_dJ]: the described rotor is zeta = 0.02 (config), f_dJ = 1
    here = {"band_rpm": [1220.0, 1250.0], "kind": "forward-critical", "modes": [1], "order": 1,
            "crossing_rpm": 1234.0, "exponent_imag_over_half_omega_p": 0.0}
    other = {**here, "crossing_rpm": 900.0, "band_rpm": [890.0, 910.0]}
    res = results_dict()
    res["map"]["band_origins"] = [[[other] for _ in range(4)] for _ in range(3)]
    res["map"]["band_origins"][1][2] = [here]
    stars = [ln for ln in validate_page.build_validation_figures(res)["campbell"].axes[0].lines
             if ln.get_marker() == "*"]
    assert [ln.get_xdata()[0] for ln in stars] == [here["crossing_rpm"]], "cell (2 %, f_dJ 1) expected"
    assert math.isfinite(stars[0].get_ydata()[0])
    res["band_origins"] = [other]  # the results' own band origins come first
    stars = [ln for ln in validate_page.build_validation_figures(res)["campbell"].axes[0].lines
             if ln.get_marker() == "*"]
    assert [ln.get_xdata()[0] for ln in stars] == [other["crossing_rpm"]]


def test_beam_check_section_rendered_from_stored_dict():
    from comparisons.report.html import render_html
    from comparisons.report.validate_page import build_validation_report

    beam = {
        "n_elements": 24, "dashpot_n_s_m": 6.0, "first_mode_damping_ratio": 0.0147,
        "band": {"lower_rpm": 1274.9, "upper_rpm": 1314.4},
        "speeds": [{"speed_rpm": 1125.0, "role": "stable", "predicted_leading_1_s": -1.619035,
                    "identified_leading_1_s": -1.619036, "leading_difference_1_s": -1.1e-6, "agree": False}],
        "convergence": {"rows": [{"n_elements": 24, "f1_hz": 19.69, "f2_hz": 91.2}]},
    }
    sections = build_validation_report({**sweep_only_dict(), "beam_check": beam}, {})
    table = _table(sections, "Second tube: Exudyn beam elements", "Leading exponent, beam-element tube")
    assert table.rows == (("1125.00", "stable", "-1.619035", "-1.619036", "-1.10e-06", "disagree"),), \
        "the stored agree flag, not a judgement of the page"
    (para,) = [s for s in sections if s.title.startswith("Second tube")][0].paragraphs
    assert "1.47 %" in para and "1274.90-1314.40 rpm" in para
    assert "-1.619036" in render_html(sections)
    del beam["speeds"][0]["agree"]
    with pytest.raises(report.ReportError, match=re.escape("beam_check/speeds/0/agree: missing")):
        build_validation_report({**sweep_only_dict(), "beam_check": beam}, {})


def _forced_payload():
    """A forced.json with the multibody runs and the harness's verdicts (one sensor, three speeds)."""
    return {"schema": SCHEMA, "kind": "forced", "speeds_rpm": [600.0, 1299.0, 2200.0],
            "sensors": [{"name": "rotor_end", "x_m": 3.8}], "directions": ["horizontal", "vertical"],
            "unbalance_kg_m": 6.7e-5, "unstable": [False, True, False],
            "amplitude_m": [[[1e-5, None, 2e-5]] * 2], "phase_deg": [[[10.0, None, -170.0]] * 2],
            "mbs_amplitude_m": [[[1.005e-5, None, 2.04e-5]] * 2], "mbs_phase_deg": [[[10.2, None, -170.1]] * 2],
            "amplitude_rel_error": [[[5e-3, None, 2e-2]] * 2], "phase_error_deg": [[[0.2, None, -0.1]] * 2],
            "mbs_verdict": [[["agree", "no steady state", "disagree"]] * 2],
            "tolerances": {"amplitude_rtol": 0.01, "phase_deg": 1.0}}


def test_forced_section_shows_the_stored_errors_and_verdicts():
    f = _forced_payload()
    sec = validate_page.forced_section(ForcedRecord.from_dict(f))
    (table,) = sec.tables
    assert [r[-1] for r in table.rows] == ["agree", "agree", "no steady state", "no steady state",
                                           "disagree", "disagree"]
    assert table.row_classes == ("good", "good", "failed", "failed", "bad", "bad")
    assert table.rows[0][3:9] == ("1.0000e-05", "1.0050e-05", "5.00e-03", "10.000", "10.200", "0.200")
    assert "amplitude 1 %, phase 1 deg" in sec.paragraphs[0]
    # the verdict is read, not made: a stored "disagree" stays one whatever the errors say
    f["mbs_verdict"][0][0][0] = "disagree"
    (table,) = validate_page.forced_section(ForcedRecord.from_dict(f)).tables
    assert table.rows[0][-1] == "disagree"
    # and the page finds the section in the results
    sections = validate_page.build_validation_report({**sweep_only_dict(), "forced_response": f}, {})
    assert any(s.title == "Forced response: multibody vs harmonic balance" for s in sections)


def test_forced_payload_without_the_verdicts_is_an_error_naming_the_key():
    f = _forced_payload()
    del f["mbs_verdict"]
    with pytest.raises(ValueError, match=re.escape("forced_response/mbs_verdict: missing")):
        ForcedRecord.from_dict(f, ("forced_response",))
    f = _forced_payload()
    f["mbs_verdict"][0][1] = ["agree", "maybe", "agree"]
    with pytest.raises(ValueError, match=re.escape("mbs_verdict/0/1/1: expected one of")):
        ForcedRecord.from_dict(f)


def test_two_number_setting_is_a_list_not_a_complex_number():
    # steps_per_period = [200, 400] was shown as "200 + 400j": only matched exponents are complex
    sections = validate_page.build_validation_report(results_dict(), {})
    table = _table(sections, "Settings, tolerances and software", "Settings")
    assert ("steps_per_period", "200, 400") in table.rows
    assert "400j" not in report.render_html(sections)
    per_speed = _table(sections, "Settings, tolerances and software", "Time-integration settings per speed")
    assert per_speed.rows[0] == ("600.0", "0.0001, 5e-05", "4", "0.001", "40")


def test_section_ids_are_readable_unique_and_figures_are_in_the_contents():
    res = json.loads(json.dumps(results_dict()))
    figs = {"campbell": plotting.plot_campbell(campbell_dict())}
    sections = validate_page.build_validation_report(res, figs) + [report.Section("Summary")]
    html = report.render_html(sections)
    ids = re.findall(r'\sid="([^"]+)"', html)
    assert len(ids) == len(set(ids)), "duplicate element ids"
    assert {"summary", "summary-2", "figures", "fig-campbell"} <= set(ids)
    assert set(re.findall(r'href="#([^"]+)"', html)) <= set(ids), "a contents link points nowhere"
    assert 'href="#fig-campbell"' in html


def test_mutation_figure_sits_with_the_mutation_table():
    res = json.loads(json.dumps(results_dict()))
    figs = validate_page.build_validation_figures(res)
    assert "mutations" in figs
    sections = {s.title: s for s in validate_page.build_validation_report(res, figs)}
    assert [f.name for f in sections["Mutation tests"].figures] == ["mutations"]
    assert "mutations" not in [f.name for f in sections["Figures"].figures]
