"""Plotting and HTML report: structure of the figures and self-containedness of the page.

Synthetic result dicts following the documented JSON schemas (no numerics are run). The
checks are structural (number of panels, presence of the unit circle, escaping, files
written), which is all these modules promise.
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
from comparisons.results.schema import SCHEMA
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
    return {"speed_rpm": speed, "method": "floquet", "multipliers": _c(mu),
            "max_multiplier_modulus": float(np.max(np.abs(mu))),
            "stability": "stable" if mmax < 1 else "unstable"}


def map_dict(n_d=3, n_a=4, n_s=12):
    speeds = np.linspace(300.0, 2500.0, n_s)
    data = -0.5 + 0.1 * np.random.default_rng(0).standard_normal((n_d, n_a, n_s))
    data[0, 2, 3:5] = 0.02  # an unstable band
    data[1, 0, 7] = np.nan  # a failed point
    bands = [[[] for _ in range(n_a)] for _ in range(n_d)]
    bands[0][2] = [[float(speeds[3]), float(speeds[4])]]
    nested = [[[None if math.isnan(x) else float(x) for x in row] for row in plane] for plane in data]
    return {"speeds_rpm": speeds.tolist(), "damping_ratios": [0.005, 0.02, 0.05][:n_d],
            "asymmetry_factors": [0.1, 0.5, 1.0, 2.0][:n_a], "max_real_exponent": nested,
            "unstable_bands_rpm": bands}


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
    ex = _c([lead + 120j, lead - 120j, -0.5 + 300j])
    ent = {"speed_rpm": sp, "status": status, "message": "" if status == "ok" else "<b>diverged</b>",
           "hill": {"exponents_1_s": ex, "max_real_exponent": lead},
           "floquet": {"exponents_1_s": ex, "max_real_exponent": lead, "max_multiplier_modulus": 0.9999},
           "identified": {"exponents_1_s": _c([lead + 2e-4 + 120j]), "max_real_exponent": lead + 2e-4,
                          "error_estimate": 1e-4, "model_order": 4},
           "matched": [{"predicted": ex[0], "identified": _c([lead + 2e-4 + 120j])[0],
                        "delta_re_1_s": 2e-4}],
           "leading_delta_re_1_s": 2e-4, "predicted_stable": True, "identified_stable": True,
           "verdict": "agree" if status == "ok" else "failed",
           "settings": {"step_s": 1e-4, "duration_s": 4.0, "amplitude_m": 1e-3, "periods": 40}}
    if status == "failed":
        ent["identified"] = {"exponents_1_s": [], "max_real_exponent": None, "error_estimate": None,
                             "model_order": None}
        ent["leading_delta_re_1_s"] = None
    return ent


def history_dict():
    t = np.linspace(0.0, 2.0, 400)
    return {"speed_rpm": 1125.0, "t_s": t.tolist(), "signal": (1e-3 * np.exp(-0.1 * t) * np.cos(120 * t)).tolist(),
            "signal_label": "w tip [m]", "envelope_t_s": t.tolist(),
            "envelope": (1e-3 * np.exp(-0.1 * t)).tolist(), "identified_exponent_1_s": -0.1}


def step_dict():
    h = np.array([4e-4, 2e-4, 1e-4, 5e-5])
    return {"speed_rpm": 1125.0, "step_s": h.tolist(),
            "leading_real_exponent_1_s": (-0.1 + 50.0 * h**2).tolist(),
            "extrapolated_1_s": -0.1, "reference_1_s": -0.10001}


def results_dict():
    speeds = [speed_entry(sp) for sp in (600.0, 1125.0, 2500.0)] + [speed_entry(1800.0, "failed")]
    return {
        "schema": SCHEMA, "kind": validate_page.VALIDATE_KIND, "created_utc": "2024-01-01T00:00:00Z",
        "software": {"rotorstab": "0.1.0", "numpy": np.__version__, "scipy": "x", "exudyn": "1.13.6",
                     "python": "3.11"},
        "config": {"tube": {"length_m": 3.5}, "rotor": {"delta_j_kg_m2": 0.066},
                   "damping": {"ratio": 0.02}},
        "settings": {"speeds_rpm": [600, 1125, 1800, 2500]},
        "tolerances": {"leading_exponent_1_s": 1e-3, "exponent_1_s": 1e-2, "exponent_window_1_s": -3.0},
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
        "mutations": [{"name": "no gyroscopic term", "flagged": True, "band_rpm": [[900.0, 1000.0]],
                       "note": "a & b"}],
    }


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
        (plotting.plot_exponents_vs_speed, {"speeds": [speed_entry(600.0)]}, "speeds"),
        (plotting.plot_time_history, history_dict(), "signal"),
        (plotting.plot_step_convergence, step_dict(), "step_s"),
    ],
)
def test_missing_required_key_raises_plot_error(fn, data, key):
    bad = copy.deepcopy(data)
    del bad[key]
    with pytest.raises(PlotError, match=re.escape(repr(key))):
        fn(bad)
    assert issubclass(PlotError, ValueError)


def test_optional_keys_may_be_missing():
    s = stab_dict()
    for k in ("method", "max_multiplier_modulus", "stability"):
        del s[k]
    assert isinstance(plotting.plot_multipliers(s), Figure)
    m = map_dict()
    del m["unstable_bands_rpm"]
    assert isinstance(plotting.plot_stability_map(m), Figure)
    h = {k: history_dict()[k] for k in ("speed_rpm", "t_s", "signal")}
    assert isinstance(plotting.plot_time_history(h), Figure)


# ---------------------------------------------------------------------------------------
# report
# ---------------------------------------------------------------------------------------
def test_full_report_is_self_contained_and_escaped():
    res = json.loads(json.dumps(results_dict()))  # exactly what results.json gives back
    figs = validate_page.build_validation_figures(res)
    assert {"stability_map", "multipliers_1125", "multipliers_2500", "exponents_vs_speed",
            "campbell", "time_history", "step_convergence"} <= set(figs)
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


def test_report_skips_missing_optional_sections():
    res = {"summary": {"verdict": "confirmed"}}
    figs = validate_page.build_validation_figures(res)
    assert figs == {}
    sections = validate_page.build_validation_report(res, figs)
    titles = [s.title for s in sections]
    assert titles == ["Summary"]
    html = report.render_html(sections, "t")
    assert 'class="verdict good"' in html and "<img" not in html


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


def test_beam_check_section_rendered_from_stored_dict():
    from comparisons.report.html import render_html
    from comparisons.report.validate_page import build_validation_report

    beam = {
        "n_elements": 24, "dashpot_n_s_m": 6.0, "first_mode_damping_ratio": 0.0147,
        "band": {"lower_rpm": 1274.9, "upper_rpm": 1314.4},
        "speeds": [{"speed_rpm": 1125.0, "role": "stable", "predicted_leading_1_s": -1.619035,
                    "identified_leading_1_s": -1.619036, "leading_difference_1_s": -1.1e-6, "agree": True}],
        "convergence": {"rows": [{"n_elements": 24, "f1_hz": 19.69, "f2_hz": 91.2}]},
    }
    html = render_html(build_validation_report({"summary": {"verdict": "confirmed"}, "beam_check": beam}, {}))
    assert "Second tube: Exudyn beam elements" in html
    assert "-1.619036" in html and "1274.90-1314.40" in html


def test_two_number_setting_is_a_list_not_a_complex_number():
    # steps_per_period = [200, 400] was shown as "200 + 400j": only matched exponents are complex
    html = report.render_html(validate_page.build_validation_report(
        {"summary": {"verdict": "confirmed"}, "settings": {"steps_per_period": [200, 400]}}, {}))
    assert "200, 400" in html and "400j" not in html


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
