"""The spin-test page: the ``spintest`` payload (points across speed, the planning rows) as
report sections and figures. It renders and decides nothing: verdicts, agreements and the
planning numbers come from :mod:`comparisons.harness.spin_test`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from matplotlib.figure import Figure

from comparisons.report.figures.spin_plots import plot_models, plot_planning, plot_spin_sweep
from comparisons.report.html import ReportError, Section, Table, embed_figure

__all__ = ["build_spin_figures", "build_spin_report"]


def _points(payload: Mapping[str, Any]) -> list:
    pts = payload.get("points")
    if not isinstance(pts, list) or not pts:
        raise ReportError("spintest payload: 'points' must be a non-empty list")
    return pts


def build_spin_figures(payload: Mapping[str, Any]) -> dict[str, Figure]:
    """``{name: Figure}``: across speed (2+ speeds) or the models at the one speed, and the planning figure."""
    pts = _points(payload)
    figs = {"spin_sweep": plot_spin_sweep(pts)} if len(pts) > 1 else {"spin_models": plot_models(pts[0])}
    if payload.get("planning"):
        figs["spin_planning"] = plot_planning(payload["planning"])
    return figs


def build_spin_report(payload: Mapping[str, Any], figures: Mapping[str, Figure]) -> list[Section]:
    """The page's sections: summary, one row per speed with every model's agreement, planning."""
    pts = _points(payload)
    names = [m["name"] for m in pts[0]["models"]]
    rows, classes = [], []
    for p in pts:
        lead = p["leading"]
        agree = {m["name"]: m["agree"] for m in p["models"]}
        rows.append((p["speed_rpm"], lead["real_1_s"], lead["std_1_s"], p["verdict"],
                     *("agrees" if agree[n] else "disagrees" for n in names)))
        classes.append("good" if agree.get("configured") else "bad")
    summary = Section(
        "Spin test",
        paragraphs=(f"{payload.get('excitation')} excitation, {payload.get('hits')} hits x {payload.get('record_s')} s, "
                    f"noise {payload.get('noise_ratio')} of each channel's RMS, seed {payload.get('seed')}; method: "
                    f"{pts[0]['method']}. A model agrees when |identified - predicted| <= 3 std + the model "
                    "tolerance; the verdict is undecided when 0 lies within 3 std.",),
        tables=(Table(("speed rpm", "leading Re 1/s", "std 1/s", "verdict", *names), rows,
                      caption="identified leading exponent and the models", row_classes=classes),),
        figures=tuple(embed_figure(f, n) for n, f in figures.items() if n != "spin_planning"),
    )
    out = [summary]
    if payload.get("planning"):
        plan = payload["planning"]
        if payload.get("excitation") == "ambient":
            text = ("Record length (one ambient record per speed) needed for +-0.05 1/s at 3 std, for a decided "
                    "verdict and for rejecting the flipped-gyroscope model, from the identified std's "
                    "1/sqrt(record length) scaling (a stationary response's; inside an unstable band the std "
                    "falls faster, so these are upper bounds there); the growth factor of the response over "
                    "the record (the rig must survive it).")
            table = Table(("speed rpm", "std 1/s", "record s for +-0.05 1/s", "record s for a verdict",
                           "record s to reject flipped_gyroscopic", "growth per record"),
                          [(r["speed_rpm"], r["std_1_s"], r.get("record_s_for_target"), r.get("record_s_for_verdict"),
                            r.get("record_s_to_reject_flipped"), r["growth_per_record"]) for r in plan],
                          caption="planning")
        else:
            text = ("Hits of the tested record length needed for a decided verdict and for rejecting the "
                    "flipped-gyroscope model, from the identified std's 1/sqrt(hits) scaling; the growth "
                    "factor of the response during one record inside an unstable band (the rig must survive "
                    "it).")
            table = Table(("speed rpm", "std 1/s", "hits for a verdict", "hits to reject flipped_gyroscopic",
                           "growth per record"),
                          [(r["speed_rpm"], r["std_1_s"], r["hits_for_verdict"], r["hits_to_reject_flipped"],
                            r["growth_per_record"]) for r in plan], caption="planning")
        out.append(Section(
            "Planning the rig test",
            paragraphs=(text,),
            tables=(table,),
            figures=tuple(embed_figure(figures[n], n) for n in ("spin_planning",) if n in figures),
        ))
    return out
