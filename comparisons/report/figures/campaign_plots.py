"""Figures of a campaign (``rotorstab campaign``): parameter effects on the band, multibody
agreement per variant, the probability of instability and the sensitivities. Inputs are
parts of the campaign results dict (:mod:`comparisons.campaign.summary`).

Every ``plot_*`` function takes the JSON-able dict stored in ``results.json`` and returns a new
figure (object-oriented API, nothing shown or saved); malformed input raises
:class:`~comparisons.report.figures.style.PlotError` naming the key.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from comparisons.results.verdict_words import AGREE, DISAGREE, FAILED
from comparisons.report.figures.style import (
    COLOR_FAILED,
    COLOR_HILL,
    COLOR_IDENTIFIED,
    COLOR_UNSTABLE,
    PlotError,
    as_float,
    floats,
    new_figure,
    require,
    speed_bands,
)

__all__ = [
    "plot_campaign_parameter_effects",
    "plot_campaign_mbs_agreement",
    "plot_instability_probability",
    "plot_campaign_sensitivity",
]

#: Colours of the multibody checks per verdict.
_CAMPAIGN_VERDICT_COLORS = {AGREE: COLOR_IDENTIFIED, DISAGREE: COLOR_UNSTABLE, FAILED: COLOR_FAILED}
#: Smallest |delta| shown on the log axis of the agreement figure (1/s): an exact match
#: would otherwise vanish from a log scale.
_CAMPAIGN_DELTA_FLOOR_1_S = 1e-9


def _campaign_value(v: Mapping[str, Any], key: str) -> float:
    return as_float(require(v, "parameters", "campaign variant").get(key))


def plot_campaign_parameter_effects(variants: Sequence[Mapping[str, Any]], parameters: Sequence[str]) -> Figure:
    """Band edges (top row) and peak growth (bottom row) against each varied parameter.

    Parameters
    ----------
    variants : the ``variants`` list of a campaign results dict (``parameters``,
        ``unstable_bands_rpm``, ``max_real_exponent_peak`` per entry).
    parameters : the varied dotted keys, one column each.

    Returns
    -------
    Figure
        Small multiples, 2 x len(parameters); a vertical bar per band from its lower to its
        upper edge; variants without a band appear only in the bottom row.
    """
    if not parameters:
        raise PlotError("plot_campaign_parameter_effects: no varied parameters")
    n = len(parameters)
    fig = new_figure((3.2 * n + 0.8, 5.6))
    axes = np.atleast_2d(fig.subplots(2, n, sharex="col", squeeze=False))
    for j, key in enumerate(parameters):
        top, bottom = axes[0, j], axes[1, j]
        for v in variants:
            x = _campaign_value(v, key)
            for lo, hi in speed_bands(v.get("unstable_bands_rpm")):
                top.plot([x, x], [lo, hi], "-", color=COLOR_UNSTABLE, lw=3, alpha=0.5)
                top.plot([x, x], [lo, hi], "_", color="k", ms=10)
            bottom.plot(x, as_float(v.get("max_real_exponent_peak")), "o", color=COLOR_HILL, ms=4)
        bottom.axhline(0.0, color="k", lw=0.6)
        bottom.set_xlabel(key, fontsize=8)
        top.grid(True, lw=0.4, alpha=0.5)
        bottom.grid(True, lw=0.4, alpha=0.5)
    axes[0, 0].set_ylabel("unstable band [rpm]")
    axes[1, 0].set_ylabel("peak max Re(rho) [1/s]")
    fig.suptitle("Band edges and peak growth per varied parameter", fontsize=10)
    return fig


def plot_campaign_mbs_agreement(variants: Sequence[Mapping[str, Any]], tolerance_1_s: float) -> Figure:
    """|Delta leading Re rho| of every multibody check, per variant, with the tolerance.

    Parameters
    ----------
    variants : campaign variants with their ``mbs`` lists (``speed_rpm``, ``status``,
        ``agree``, ``delta_leading_1_s``).
    tolerance_1_s : the leading-exponent tolerance (1/s), drawn as a line.
    """
    fig = new_figure((max(6.0, 0.35 * len(variants) + 2.0), 4.2))
    ax = fig.subplots()
    seen: set[str] = set()
    for i, v in enumerate(variants):
        for m in v.get("mbs") or []:
            verdict = FAILED if m.get("status") != "done" else (AGREE if m.get("agree") else DISAGREE)
            d = abs(as_float(m.get("delta_leading_1_s")))
            y = max(d, _CAMPAIGN_DELTA_FLOOR_1_S) if math.isfinite(d) else tolerance_1_s
            ax.plot(i, y, "x" if verdict == "failed" else "o", color=_CAMPAIGN_VERDICT_COLORS[verdict], ms=5,
                    label=verdict if verdict not in seen else None)
            seen.add(verdict)
    ax.axhline(tolerance_1_s, color="k", ls="--", lw=0.8, label=f"tolerance {tolerance_1_s:g} 1/s")
    ax.set_yscale("log")
    ax.set_xlabel("variant")
    ax.set_ylabel("|Re rho_MBS - Re rho_Floquet| leading [1/s]")
    ax.set_title("Multibody agreement per variant (failed checks drawn at the tolerance)", fontsize=10)
    ax.grid(True, which="both", lw=0.4, alpha=0.5)
    ax.legend(fontsize=8)
    return fig


def plot_instability_probability(p: Mapping[str, Any]) -> Figure:
    """Probability of instability against speed with its confidence band.

    Parameters
    ----------
    p : ``{"speeds_rpm", "probability", "low", "high", "confidence_level", "n"}``
        (``analysis.instability_probability`` of a samples campaign).
    """
    where = "plot_instability_probability"
    sp = floats(require(p, "speeds_rpm", where), "speeds_rpm", where)
    prob, lo, hi = (floats(require(p, k, where), k, where) for k in ("probability", "low", "high"))
    level = as_float(p.get("confidence_level"))
    fig = new_figure((7.0, 4.0))
    ax = fig.subplots()
    ax.fill_between(sp, lo, hi, color=COLOR_UNSTABLE, alpha=0.2, lw=0,
                    label=f"{100 * level:.0f} % confidence (Wilson)" if math.isfinite(level) else "confidence band")
    ax.plot(sp, prob, "-", color=COLOR_UNSTABLE, lw=1.5, label="fraction of variants unstable")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("speed [rpm]")
    ax.set_ylabel("P(max Re rho > 0)")
    ax.set_title(f"Probability of instability ({p.get('n', '?')} variants)", fontsize=10)
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(fontsize=8)
    return fig


def plot_campaign_sensitivity(rows: Sequence[Mapping[str, Any]]) -> Figure:
    """Spearman rank correlation of band edges and peak growth with each parameter (bars).

    Parameters
    ----------
    rows : ``analysis.sensitivity`` of a samples campaign: per parameter the correlations
        ``band_lower_edge_rpm``, ``band_upper_edge_rpm``, ``max_real_exponent_peak``
        (None where too few variants have a value).
    """
    if not rows:
        raise PlotError("plot_campaign_sensitivity: no parameters")
    targets = ("band_lower_edge_rpm", "band_upper_edge_rpm", "max_real_exponent_peak")
    fig = new_figure((7.0, 1.0 + 0.8 * len(rows)))
    ax = fig.subplots()
    y = np.arange(len(rows))
    h = 0.8 / len(targets)
    for k, t in enumerate(targets):
        vals = np.array([as_float(r.get(t)) for r in rows])
        ax.barh(y + (k - 1) * h, np.nan_to_num(vals), height=h, label=t)
    ax.set_yticks(y, [str(require(r, "parameter", "plot_campaign_sensitivity")) for r in rows], fontsize=8)
    ax.axvline(0.0, color="k", lw=0.6)
    ax.set_xlim(-1.05, 1.05)
    ax.set_xlabel("Spearman rank correlation")
    ax.set_title("Sensitivity of the band edges and peak growth", fontsize=10)
    ax.legend(fontsize=8)
    return fig
