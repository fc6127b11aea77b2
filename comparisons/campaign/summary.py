"""From the store to ``results.json``, the campaign analysis and the flat export (reads the store, writes nothing).

``results.json`` (the results schema, kind ``campaign-results``) has ``variants``: one entry per variant
of the plan, ``{"id", "parameters", "unstable_bands_rpm", "max_real_exponent_peak",
"mbs": [{"speed_rpm", "agree", "verdict", "delta_leading_1_s"}, ...]}`` (``verdict`` the
harness's word, e.g. "not resolved", where ``agree`` is false) plus the map itself and the
task status, and ``analysis``:

* grid and samples: per varied parameter, band edges and peak growth per variant;
* samples: the probability of instability versus speed (the fraction of variants with
  a band containing the speed) with a Wilson score 95 % confidence band, and the
  sensitivity of the band edges and of the peak growth to each parameter as Spearman
  rank correlations (monotone, scale-free; a correlation needs >= 3 variants with a band).
"""

from __future__ import annotations

import math
from typing import Any, Iterable

import numpy as np

from comparisons.results.schema import stamp
from comparisons.results.verdict_words import AGREE
from comparisons.campaign.plan import CampaignPlan
from comparisons.campaign.runner import CampaignOutcome
from comparisons.campaign.store import CampaignStore, StoredTask
from comparisons.campaign.tasks import MAP, MBS

__all__ = ["RESULTS_KIND", "campaign_results", "instability_probability", "sensitivities", "export_rows",
           "CONFIDENCE_LEVEL", "MIN_SENSITIVITY_SAMPLES"]

#: ``kind`` of ``results.json`` in the results schema (:mod:`comparisons.results.schema`).
RESULTS_KIND = "campaign-results"
#: Two-sided level of the confidence band on the probability of instability.
CONFIDENCE_LEVEL = 0.95
#: Speeds at which the probability of instability is evaluated (plus every band edge).
PROBABILITY_POINTS = 1001
#: Fewest variants with a value for a rank correlation to be reported (two points always correlate +-1).
MIN_SENSITIVITY_SAMPLES = 3


def _first_line(text: str | None) -> str | None:
    return text.splitlines()[0] if text else None


def _variant_entry(vid: str, params: dict, tasks: list[StoredTask]) -> dict:
    maps = [t for t in tasks if t.kind == MAP]
    m = maps[0] if maps else None
    p = m.payload if m is not None and m.payload is not None else {}
    # agree: null unless the check ran to the end (a failed or pending check neither agrees nor disagrees)
    mbs = [{"speed_rpm": t.speed_rpm, "status": t.status,
            "agree": (t.payload or {}).get("verdict") == AGREE if t.status == "done" else None,
            "verdict": (t.payload or {}).get("verdict") if t.status == "done" else None,
            "delta_leading_1_s": (t.payload or {}).get("leading_delta_re_1_s"),
            "error": _first_line(t.error) if t.status == "failed" else None}
           for t in sorted((t for t in tasks if t.kind == MBS), key=lambda t: t.speed_rpm)]
    return {"id": vid, "parameters": params, "map_status": m.status if m else "missing",
            "unstable_bands_rpm": p.get("unstable_bands_rpm", []), "max_real_exponent_peak": p.get("max_real_exponent_peak"),
            "peak_speed_rpm": p.get("peak_speed_rpm"), "speeds_rpm": p.get("speeds_rpm"),
            "max_real_exponent": p.get("max_real_exponent"), "warnings": p.get("warnings", []), "mbs": mbs}


def instability_probability(variants: list[dict], level: float = CONFIDENCE_LEVEL) -> dict | None:
    """Fraction of variants unstable at each speed, with a Wilson score interval.

    A variant is unstable at a speed inside one of its (Brent-refined) bands, so the curve
    resolves the edges to the map's edge tolerance, not to its grid; it is evaluated at
    ``PROBABILITY_POINTS`` speeds over the map range plus every band edge. Variants are
    independent draws of the uncertain parameters, so the count of unstable ones is
    binomial; the Wilson interval keeps its coverage near p = 0 and 1, where the normal
    approximation collapses to zero width. Variants whose map failed are left out (``n``).
    """
    from scipy.stats import binomtest

    rows = [v for v in variants if v.get("map_status") == "done" and v.get("speeds_rpm")]
    if not rows:
        return None
    lo_rpm = min(v["speeds_rpm"][0] for v in rows)
    hi_rpm = max(v["speeds_rpm"][-1] for v in rows)
    edges = [e for v in rows for b in v["unstable_bands_rpm"] for e in b]
    sp = np.unique(np.concatenate([np.linspace(lo_rpm, hi_rpm, PROBABILITY_POINTS), edges]))
    n = len(rows)
    p, low, high = [], [], []
    for s in sp:
        k = sum(1 for v in rows if any(a <= s <= b for a, b in v["unstable_bands_rpm"]))
        ci = binomtest(k, n).proportion_ci(confidence_level=level, method="wilson")
        p.append(k / n), low.append(float(ci.low)), high.append(float(ci.high))
    return {"speeds_rpm": sp.tolist(), "probability": p, "low": low, "high": high, "n": n, "confidence_level": level}


def _band_summary(v: dict) -> tuple[float, float]:
    """Lowest lower edge and highest upper edge of a variant's bands (NaN without a band)."""
    b = v["unstable_bands_rpm"]
    return (min(x[0] for x in b), max(x[1] for x in b)) if b else (math.nan, math.nan)


def sensitivities(variants: list[dict], parameters: Iterable[str]) -> list[dict]:
    """Spearman rank correlation of band edges and peak growth with each varied parameter."""
    from scipy.stats import spearmanr

    out = []
    targets = {"band_lower_edge_rpm": lambda v: _band_summary(v)[0],
               "band_upper_edge_rpm": lambda v: _band_summary(v)[1],
               "max_real_exponent_peak": lambda v: v["max_real_exponent_peak"]}
    for key in parameters:
        row: dict[str, Any] = {"parameter": key}
        x = np.array([float(v["parameters"].get(key, math.nan)) for v in variants])
        for name, f in targets.items():
            y = np.array([math.nan if f(v) is None else float(f(v)) for v in variants])
            ok = np.isfinite(x) & np.isfinite(y)
            if ok.sum() < MIN_SENSITIVITY_SAMPLES or np.ptp(x[ok]) == 0 or np.ptp(y[ok]) == 0:
                row[name] = None
                continue
            row[name] = float(spearmanr(x[ok], y[ok]).statistic)
        out.append(row)
    return out


def campaign_results(plan: CampaignPlan, store: CampaignStore, outcome: CampaignOutcome | None = None) -> dict:
    """The ``campaign-results`` dict of ``plan`` (stamped with the results schema) from what ``store`` holds."""
    pid = store.plan_id(plan)
    variants = [_variant_entry(v.id, dict(v.parameters), list(store.tasks(v.id, pid))) for v in plan.variants]
    runs = store.runs()
    analysis: dict[str, Any] = {}
    if plan.kind == "samples":
        analysis["instability_probability"] = instability_probability(variants)
        analysis["sensitivity"] = sensitivities(variants, plan.parameters)
    n_mbs = [m for v in variants for m in v["mbs"] if m["status"] == "done"]
    return stamp({
        "plan": plan.to_dict(),
        "summary": {**(outcome.to_dict() if outcome else {}),
                    "variants_with_band": sum(1 for v in variants if v["unstable_bands_rpm"]),
                    "mbs_checks": len(n_mbs), "mbs_agree": sum(1 for m in n_mbs if m["agree"])},
        "software": store.versions(runs[-1]["id"]) if runs else {},
        "runs": runs,
        "variants": variants,
        "analysis": analysis,
    }, RESULTS_KIND)


def export_rows(store: CampaignStore, plan_id: int | None = None) -> list[dict]:
    """One flat row per task of a plan (default: the newest): parameters, status, key numbers."""
    rows = []
    plan_id = store.newest_plan_id() if plan_id is None else plan_id
    pv = store.plan_variants(plan_id)
    keys = list(dict.fromkeys(k for _, p in pv for k in p))
    for vid, params in pv:
        for t in store.tasks(vid, plan_id):
            p = t.payload or {}
            row = {"variant_id": vid, **{k: params.get(k) for k in keys}, "task_id": t.id, "kind": t.kind,
                   "speed_rpm": t.speed_rpm, "status": t.status, "seconds": t.seconds, "worker": t.worker,
                   "attempts": t.attempts, "error": _first_line(t.error)}
            if t.kind == MAP:
                b = p.get("unstable_bands_rpm") or []
                row.update({"unstable_bands_rpm": "; ".join(f"{lo:.3f}-{hi:.3f}" for lo, hi in b),
                            "max_real_exponent_peak": p.get("max_real_exponent_peak"),
                            "peak_speed_rpm": p.get("peak_speed_rpm")})
            else:
                row.update({"verdict": p.get("verdict"), "delta_leading_1_s": p.get("leading_delta_re_1_s"),
                            "floquet_max_real_exponent": (p.get("floquet") or {}).get("max_real_exponent"),
                            "identified_max_real_exponent": (p.get("identified") or {}).get("max_real_exponent")})
            rows.append(row)
    return rows
