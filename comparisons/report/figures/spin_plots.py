"""Figures of a spin test (``rotorstab identify`` / ``spintest``): stabilisation diagram, lifted
free decay with the identified envelope, identified leading exponent +- 3 std beside every
model's prediction, and across speed for a sweep.

Each ``plot_*`` takes JSON-able dicts: ``ident`` is
:meth:`comparisons.testlab.periodic_id.PeriodicIdentification.to_dict`, ``payload`` the
``identify`` JSON (``speed_rpm``, ``leading``, ``models``, ...). Returns a new figure;
malformed input raises :class:`~comparisons.report.figures.style.PlotError` naming the key.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from comparisons.report.figures.style import (
    COLOR_FLOQUET,
    COLOR_IDENTIFIED,
    COLOR_UNSTABLE,
    SPEED_LABEL,
    as_float,
    floats,
    new_figure,
    require,
    style_axes,
)

__all__ = ["plot_stabilisation", "plot_lifted_decay", "plot_models", "plot_spin_sweep", "plot_planning"]

#: Standard deviations of the error bars (the verdict's decision width).
SIGMAS = 3.0


def plot_stabilisation(ident: Mapping[str, Any]) -> Figure:
    """Real part of every pole against model order; stable poles filled, the chosen order marked."""
    fig = new_figure((7.0, 4.2))
    ax = fig.add_subplot(111)
    rows = require(ident, "stabilisation", "identification")
    for row in rows:
        n = as_float(require(row, "order", "stabilisation[]"))
        e = np.asarray(require(row, "exponents_1_s", "stabilisation[]"), dtype=float).reshape(-1, 2)
        st = np.asarray(require(row, "stable", "stabilisation[]"), dtype=bool)
        keep = e[:, 1] >= 0
        ax.plot(e[keep & ~st, 0], np.full(int(np.sum(keep & ~st)), n), "o", mfc="none", color="0.6", ms=4)
        ax.plot(e[keep & st, 0], np.full(int(np.sum(keep & st)), n), "o", color=COLOR_IDENTIFIED, ms=4)
    order = as_float(require(ident, "model_order", "identification"))
    lead = require(ident, "leading", "identification")
    ax.axhline(order, color="k", lw=0.8, ls=":", label=f"chosen order {order:g}")
    ax.axvline(as_float(lead["real_1_s"]), color=COLOR_UNSTABLE, lw=1.0, label="leading exponent")
    ax.axvline(0.0, color="k", lw=0.5)
    lo = min(-5.0, 2.0 * as_float(lead["real_1_s"]) - 1.0)
    ax.set_xlim(lo, max(1.0, -0.2 * lo))
    style_axes(ax, xlabel="Re rho, 1/s", ylabel="model order", title="stabilisation diagram (filled: stable pole)")
    ax.legend(fontsize=8, loc="upper left")
    return fig


def plot_lifted_decay(ident: Mapping[str, Any]) -> Figure:
    """Per-period norm of the first hit's lifted decay, with exp(Re rho_leading t) through its start."""
    t = floats(require(ident, "envelope_t_s", "identification"), "envelope_t_s", "identification")
    v = floats(require(ident, "envelope", "identification"), "envelope", "identification")
    lead = as_float(require(ident, "leading", "identification")["real_1_s"])
    fig = new_figure((7.0, 4.0))
    ax = fig.add_subplot(111)
    ax.semilogy(t, v, ".", color=COLOR_IDENTIFIED, ms=3, label="lifted data, norm per period")
    k = max(1, t.size // 10)  # anchor the envelope after the fast modes have decayed
    ax.semilogy(t, v[k] * np.exp(lead * (t - t[k])), color=COLOR_UNSTABLE, lw=1.2,
                label=f"exp({lead:.4g} t)")
    style_axes(ax, xlabel="time after the blow, s", ylabel="|Y_k|", title="lifted free decay, first hit")
    ax.legend(fontsize=8)
    return fig


def plot_models(payload: Mapping[str, Any]) -> Figure:
    """Identified leading exponent +- 3 std (band) beside each model's predicted leading exponent."""
    lead = require(payload, "leading", "identify")
    re, std = as_float(lead["real_1_s"]), as_float(lead["std_1_s"])
    models = require(payload, "models", "identify")
    fig = new_figure((7.0, 0.9 + 0.45 * len(models)))
    ax = fig.add_subplot(111)
    ax.axvspan(re - SIGMAS * std, re + SIGMAS * std, color=COLOR_IDENTIFIED, alpha=0.25,
               label=f"identified +- {SIGMAS:g} std")
    ax.axvline(re, color=COLOR_IDENTIFIED)
    for i, m in enumerate(models):
        p = as_float(require(m, "predicted_leading_1_s", "models[]"))
        ax.plot([p], [i], "o" if m.get("agree") else "x", color=COLOR_FLOQUET if m.get("agree") else COLOR_UNSTABLE)
    ax.set_yticks(range(len(models)), [f"{m['name']} ({'agrees' if m.get('agree') else 'disagrees'})"
                                       for m in models])
    ax.axvline(0.0, color="k", lw=0.5)
    style_axes(ax, xlabel="leading Re rho, 1/s",
               title=f"{as_float(payload.get('speed_rpm')):.2f} rpm: {payload.get('verdict')}")
    ax.legend(fontsize=8, loc="lower right")
    return fig


def plot_spin_sweep(points: Sequence[Mapping[str, Any]]) -> Figure:
    """Identified leading exponent +- 3 std against speed, with every model's prediction."""
    fig = new_figure((8.0, 4.5))
    ax = fig.add_subplot(111)
    sp = np.array([as_float(p["speed_rpm"]) for p in points])
    re = np.array([as_float(p["leading"]["real_1_s"]) for p in points])
    sd = np.array([as_float(p["leading"]["std_1_s"]) for p in points])
    names = [m["name"] for m in points[0]["models"]] if points else []
    for j, name in enumerate(names):
        pred = [as_float(p["models"][j]["predicted_leading_1_s"]) for p in points]
        ax.plot(sp, pred, "-" if j == 0 else "--", lw=1.5 if j == 0 else 0.8,
                color=COLOR_FLOQUET if j == 0 else None, label=f"{name} (Floquet)")
    ax.errorbar(sp, re, yerr=SIGMAS * sd, fmt="o", color=COLOR_IDENTIFIED, ms=4, capsize=3,
                label=f"identified +- {SIGMAS:g} std")
    ax.axhline(0.0, color="k", lw=0.5)
    style_axes(ax, xlabel=SPEED_LABEL, ylabel="leading Re rho, 1/s", title="spin test across speed")
    ax.legend(fontsize=7)
    return fig


def plot_planning(rows: Sequence[Mapping[str, Any]]) -> Figure:
    """Hits (hammer) or record length (ambient) needed per speed for a decided verdict and for rejecting the
    flipped-gyroscope model (ambient also: for +-0.05 1/s at 3 std)."""
    fig = new_figure((8.0, 4.2))
    ax = fig.add_subplot(111)
    sp = [as_float(r["speed_rpm"]) for r in rows]
    if any(r.get("record_s_for_target") is not None for r in rows):  # ambient: record length
        for key, label in (("record_s_for_target", "+-0.05 1/s at 3 std"), ("record_s_for_verdict", "decided verdict"),
                           ("record_s_to_reject_flipped", "reject flipped_gyroscopic")):
            ax.semilogy(sp, [as_float(r.get(key)) for r in rows], "o-", label=label)
        ylabel = "record length needed, s"
    else:
        for key, label in (("hits_for_verdict", "decided verdict"),
                           ("hits_to_reject_flipped", "reject flipped_gyroscopic")):
            ax.semilogy(sp, [as_float(r.get(key)) for r in rows], "o-", label=label)
        ylabel = "hits needed (of the tested record length)"
    style_axes(ax, xlabel=SPEED_LABEL, ylabel=ylabel, title="planning the rig test")
    ax.legend(fontsize=8)
    return fig
