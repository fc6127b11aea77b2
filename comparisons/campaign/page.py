"""The campaign's outputs: ``results.json``, figures and one self-contained ``report.html``.

Built like the validation report (:mod:`comparisons.report.validate_page`, rendered by
:mod:`comparisons.report.html`): figures from the results
dict (:func:`build_campaign_figures`, no I/O), sections as data
(:func:`build_campaign_report`), then rendered and written (:func:`write_campaign_outputs`).
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any, Mapping

from matplotlib.figure import Figure

from comparisons.report import figures as plotting
from comparisons.results.jsonio import write_json
from comparisons.report.html import Section, Table, embed_figure, render_html, save_figures, write_report

__all__ = ["build_campaign_figures", "build_campaign_report", "write_campaign_outputs", "CAMPAIGN_CAPTIONS"]

CAMPAIGN_CAPTIONS = {
    "campaign_parameters": "Unstable bands (top, one bar per band from its lower to its upper edge) and the "
                           "largest real exponent over the speed grid (bottom) against each varied parameter.",
    "campaign_mbs_agreement": "Leading-exponent difference between the multibody identification and Floquet "
                              "at every multibody check, per variant, with the tolerance.",
    "campaign_instability_probability": "Fraction of sampled variants that are unstable at each speed, with a "
                                        "Wilson score confidence band.",
    "campaign_sensitivity": "Spearman rank correlation of the band edges and of the peak growth with each "
                            "sampled parameter (no bar: too few variants with a band).",
}


def build_campaign_figures(results: Mapping[str, Any]) -> dict[str, Figure]:
    """Every campaign figure the results support (a figure that cannot be drawn is skipped with a warning)."""
    variants = results["variants"]
    params = results["plan"]["parameters"]
    tol = results["plan"]["run"]["tolerances"]["leading_exponent_1_s"]
    analysis = results.get("analysis") or {}
    jobs = [("campaign_parameters", plotting.plot_campaign_parameter_effects, (variants, params))]
    if any(v["mbs"] for v in variants):
        jobs.append(("campaign_mbs_agreement", plotting.plot_campaign_mbs_agreement, (variants, tol)))
    if analysis.get("instability_probability"):
        jobs.append(("campaign_instability_probability", plotting.plot_instability_probability,
                     (analysis["instability_probability"],)))
    if analysis.get("sensitivity"):
        jobs.append(("campaign_sensitivity", plotting.plot_campaign_sensitivity, (analysis["sensitivity"],)))
    figures = {}
    for name, fn, args in jobs:
        try:
            figures[name] = fn(*args)
        except plotting.PlotError as exc:
            warnings.warn(f"figure {name!r} skipped: {exc}", stacklevel=2)
    return figures


def _bands_text(bands: list) -> str:
    return ", ".join(f"{lo:.1f}-{hi:.1f}" for lo, hi in bands) or "none"


def _variant_table(results: Mapping[str, Any]) -> Table:
    params = results["plan"]["parameters"]
    rows, classes = [], []
    for i, v in enumerate(results["variants"]):
        mbs = [m for m in v["mbs"] if m["status"] == "done"]
        agree = sum(1 for m in mbs if m["agree"])
        failed = len(v["mbs"]) - len(mbs) + (v["map_status"] != "done")
        rows.append((i, *[v["parameters"].get(k) for k in params], _bands_text(v["unstable_bands_rpm"]),
                     v["max_real_exponent_peak"], f"{agree}/{len(mbs)}", failed, v["id"]))
        classes.append("failed" if failed else ("good" if agree == len(mbs) else "bad"))
    return Table(columns=("#", *params, "unstable bands [rpm]", "peak max Re rho [1/s]", "MBS agree", "failed",
                          "variant id"), rows=rows, row_classes=classes, caption="Variants",
                 collapsed=len(rows) > 40)


def _failure_bullets(results: Mapping[str, Any]) -> list[str]:
    out = []
    for i, v in enumerate(results["variants"]):
        out += [f"variant {i} at {m['speed_rpm']:g} rpm: {m['error']}" for m in v["mbs"] if m["status"] == "failed"]
        if v["map_status"] == "failed":
            out.append(f"variant {i}: linear map failed")
    return out


def build_campaign_report(results: Mapping[str, Any], figures: Mapping[str, Figure]) -> list[Section]:
    """Sections of the campaign page: summary, variants, figures, failures, software."""
    s = results["summary"]
    plan = results["plan"]
    facts = [f"{plan['kind']} of {len(results['variants'])} variants over {', '.join(plan['parameters'])}; "
             f"base {plan['base']}; {s.get('tasks', '?')} tasks: {s.get('done', '?')} done, "
             f"{s.get('failed', '?')} failed ({s.get('computed', '?')} computed in the last run, "
             f"{s.get('reused', '?')} reused from the store)",
             f"{s['variants_with_band']} variant(s) with an unstable band; multibody checks agree at "
             f"{s['mbs_agree']} of {s['mbs_checks']}"]
    sections = [Section("Summary", paragraphs=tuple(facts)), Section("Variants", tables=(_variant_table(results),))]
    figs = tuple(embed_figure(f, name, CAMPAIGN_CAPTIONS.get(name, "")) for name, f in figures.items())
    if figs:
        sections.append(Section("Figures", figures=figs))
    failures = _failure_bullets(results)
    if failures:
        sections.append(Section("Failed tasks", bullets=tuple(failures),
                                paragraphs=("Failed tasks are retried by the next run of the same plan.",)))
    warned: dict[str, list[int]] = {}
    for i, v in enumerate(results["variants"]):
        for w in v.get("warnings", []):
            warned.setdefault(w, []).append(i)
    if warned:
        sections.append(Section("Warnings of the linear maps", bullets=tuple(
            f"{w} (variants {', '.join(map(str, ix))})" for w, ix in sorted(warned.items()))))
    sw = results.get("software") or {}
    sections.append(Section("Software", tables=(Table(columns=("package", "version"), rows=sorted(sw.items()),
                                                      caption="Versions of the last run"),)))
    return sections


def write_campaign_outputs(results: Mapping[str, Any], out: str | Path) -> Path:
    """Write ``results.json``, ``figures/*.png|svg`` and ``report.html`` into ``out``; return the page."""
    out = Path(out)
    write_json(out / "results.json", results)
    figures = build_campaign_figures(results)
    save_figures(figures, out / "figures")
    html = render_html(build_campaign_report(results, figures), "rotorstab campaign report")
    return write_report(out, html)
