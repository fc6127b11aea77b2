"""Figures of the rig experiments: tap-test FRF (paper Fig. 3), run-up waterfall (Fig. 4), order
cuts and ramp rates, built from the payloads of :mod:`comparisons.harness.rig_tests`.

Every ``plot_*`` function takes the JSON-able dict stored in ``results.json`` and returns a new
figure (object-oriented API, nothing shown or saved); malformed input raises
:class:`~comparisons.report.figures.style.PlotError` naming the key.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib import colors as mcolors
from matplotlib.figure import Figure

from comparisons.report.figures.style import (
    COLOR_UNSTABLE,
    PlotError,
    as_float,
    cell_edges,
    floats,
    new_figure,
    require,
)

__all__ = [
    "plot_taptest_frf",
    "plot_waterfall",
    "plot_order_cuts",
    "plot_ramp_rates",
]

#: Colours of the two bending planes / hit directions.
_PLANE_COLORS = {"horizontal": "tab:blue", "vertical": "tab:orange"}


def plot_taptest_frf(t: Mapping[str, Any]) -> Figure:
    """FRF magnitude and phase of every hit (in-plane outputs), identified modes marked, coherence below."""
    blocks = require(t, "frf", "taptest")
    modes = require(t, "modes", "taptest")
    model = t.get("model_modes") or []
    fig = new_figure((8.0, 7.5))
    gs = fig.add_gridspec(3, 1, height_ratios=(2.2, 1.2, 1.0), hspace=0.08)
    ax_m, ax_p, ax_c = (fig.add_subplot(gs[i]) for i in range(3))
    for b in blocks:
        hit = str(require(b, "hit", "taptest.frf"))
        f = floats(require(b, "freq_hz", "taptest.frf"), "freq_hz", "taptest.frf")
        h = np.asarray(require(b, "h1_re", "taptest.frf"), float) + 1j * np.asarray(b["h1_im"], float)
        outs = list(require(b, "outputs", "taptest.frf"))
        coh = b.get("coherence")
        for i, name in enumerate(outs):
            if not str(name).endswith("/" + hit) and coh is not None:
                continue  # cross-plane outputs carry only the coupling (zero at 0 / 90 deg): not drawn
            style = "-" if i < 2 else "--"
            lab = f"hit {hit}: {name}"
            ax_m.semilogy(f, np.abs(h[i]), style, color=_PLANE_COLORS.get(hit), lw=1.0, label=lab)
            ax_p.plot(f, np.degrees(np.angle(h[i])), style, color=_PLANE_COLORS.get(hit), lw=0.8)
            if coh is not None:
                ax_c.plot(f, np.asarray(coh[i], float), style, color=_PLANE_COLORS.get(hit), lw=0.8)
    lines = []
    for m in modes:
        fm = as_float(m.get("frequency_hz"))
        if math.isfinite(fm):
            for ax in (ax_m, ax_p, ax_c):
                ax.axvline(fm, color=_PLANE_COLORS.get(m.get("plane"), "k"), lw=0.8, ls=":")
            lines.append(f"identified {m.get('plane')}: {fm:.3f} Hz, ζ = {100 * as_float(m.get('damping_ratio')):.2f} %")
    for m in model:
        fm = as_float(m.get("frequency_hz"))
        if math.isfinite(fm):
            ax_m.plot([fm], [0.03], "^", color=_PLANE_COLORS.get(m.get("plane"), "k"), ms=7,
                      transform=ax_m.get_xaxis_transform())
            lines.append(f"model {m.get('plane')}: {fm:.3f} Hz, ζ = {100 * as_float(m.get('damping_ratio')):.2f} %")
    if lines:
        ax_m.text(0.98, 0.06, "\n".join(lines), transform=ax_m.transAxes, va="bottom", ha="right", fontsize=7,
                  bbox={"facecolor": "white", "alpha": 0.8, "lw": 0})
    ax_m.set_ylabel("|H1| (m/s² / N)")
    ax_p.set_ylabel("phase (deg)")
    ax_p.set_yticks([-180, -90, 0, 90, 180])
    ax_c.set_ylabel("coherence γ²")
    ax_c.set_ylim(0, 1.05)
    ax_c.set_xlabel("frequency (Hz)")
    for ax in (ax_m, ax_p):
        ax.tick_params(labelbottom=False)
    for ax in (ax_m, ax_p, ax_c):
        ax.grid(True, alpha=0.3)
        ax.set_xlim(0, max(ax.get_xlim()[1], 1.0))
    ax_m.legend(fontsize=7, loc="upper right")
    ang = as_float(t.get("blade_angle_deg"))
    ax_m.set_title(f"Tap test at rest, blade angle {ang:g}°, {t.get('source', '')}\n"
                   "dotted: identified modes; ▲: linear model at rest with ΔM(ψ0)", fontsize=9)
    return fig


def _waterfall_channel(w: Mapping[str, Any], sensor: int, direction: int) -> tuple[np.ndarray, ...]:
    f = floats(require(w, "freq_hz", "waterfall"), "freq_hz", "waterfall")
    sp = floats(require(w, "speeds_rpm", "waterfall"), "speeds_rpm", "waterfall")
    a = np.asarray(require(w, "waterfall", "waterfall"), dtype=float)
    if a.ndim != 4 or a.shape[2] != f.size or a.shape[3] != sp.size:
        raise PlotError(f"waterfall: shape {a.shape} does not match (sensors, 2, {f.size}, {sp.size})")
    return f, sp, a[sensor, direction]


def plot_waterfall(w: Mapping[str, Any], sensor: int = 0, direction: int = 0) -> Figure:
    """Campbell-style waterfall (speed vs frequency, colour = amplitude) with 1x / 2x orders and linear whirls."""
    f, sp, a = _waterfall_channel(w, sensor, direction)
    fig = new_figure((8.0, 5.5))
    ax = fig.add_subplot(1, 1, 1)
    top = float(np.nanmax(a)) if np.any(np.isfinite(a)) else 0.0
    # a log colour scale needs a positive maximum; an all-zero record (nothing excited) is drawn flat
    norm = (mcolors.LogNorm(vmin=max(top * 1e-4, 1e-300), vmax=top) if top > 0
            else mcolors.Normalize(vmin=0.0, vmax=1.0))
    order = np.argsort(sp)
    mesh = ax.pcolormesh(cell_edges(sp[order]), cell_edges(f), a[:, order], shading="flat", norm=norm,
                         cmap="viridis")
    if not top > 0:
        ax.text(0.5, 0.5, "no response (all amplitudes zero)", transform=ax.transAxes, ha="center", color="w")
    fig.colorbar(mesh, ax=ax, label="amplitude (m)")
    s_line = np.array([sp.min(), sp.max()])
    for k in w.get("orders", (1, 2)):
        ax.plot(s_line, k * s_line / 60.0, "w--", lw=1.0)
        ax.annotate(f"{k}×", (s_line[1], k * s_line[1] / 60.0), color="w", fontsize=8, ha="right", va="bottom")
    wl = w.get("whirl_lines")
    if wl:
        ws = floats(wl["speeds_rpm"], "speeds_rpm", "whirl_lines")
        for key, style, lab in (("forward_hz", "-", "linear forward whirl"), ("backward_hz", ":", "linear backward whirl")):
            vals = np.asarray(wl[key], dtype=float)
            for j in range(vals.shape[1] if vals.ndim == 2 else 0):
                ax.plot(ws, vals[:, j], style, color="tab:red", lw=1.4, label=lab if j == 0 else None)
    for b in w.get("bands_rpm") or []:
        ax.axvspan(float(b[0]), float(b[1]), color=COLOR_UNSTABLE, alpha=0.25, lw=0, label="unstable band (linear)")
    cs = w.get("critical_speeds_rpm") or {}
    for key, ls in (("forward_1x", "-"), ("backward_1x", ":")):
        v = as_float(cs.get(key))
        if math.isfinite(v):
            ax.axvline(v, color="w", lw=0.6, ls=ls)
    ax.set_xlim(sp.min(), sp.max())
    ax.set_ylim(f[0], f[-1])
    ax.set_xlabel("speed from the tachometer, window average (rpm)")
    ax.set_ylabel("frequency (Hz)")
    sen = w["sensors"][sensor]["name"]
    ax.set_title(f"Waterfall, {sen} {w['directions'][direction]} (window {as_float(w.get('window_s')):g} s)", fontsize=9)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="upper left")
    return fig


def plot_order_cuts(w: Mapping[str, Any]) -> Figure:
    """1x and 2x order amplitude versus speed per sensor and direction, 1x peaks and critical speeds marked."""
    sp = floats(require(w, "speeds_rpm", "order_cuts"), "speeds_rpm", "order_cuts")
    cuts = np.asarray(require(w, "order_cuts", "order_cuts"), dtype=float)
    orders = list(require(w, "orders", "order_cuts"))
    sensors = require(w, "sensors", "order_cuts")
    dirs = require(w, "directions", "order_cuts")
    if cuts.shape[:3] != (len(orders), len(sensors), len(dirs)):
        raise PlotError(f"order_cuts: shape {cuts.shape} does not match (orders, sensors, directions)")
    fig = new_figure((8.0, 3.0 * len(orders)))
    cs = w.get("critical_speeds_rpm") or {}
    for a, k in enumerate(orders):
        ax = fig.add_subplot(len(orders), 1, a + 1)
        for s, sen in enumerate(sensors):
            for d, dn in enumerate(dirs):
                ax.semilogy(sp, cuts[a, s, d], "-" if d == 0 else "--", lw=1.0, label=f"{sen['name']} {dn}")
        if k == 1:
            for p in w.get("order1_peaks") or []:
                ax.plot([p["speed_rpm"]], [p["amplitude_m"]], "kx", ms=6)
        for key, ls, lab in (("forward_1x", "-", "forward 1× critical"), ("backward_1x", ":", "backward 1× critical")):
            v = as_float(cs.get(key))
            if math.isfinite(v):
                ax.axvline(v, color="k", lw=0.8, ls=ls, label=lab)
        for b in w.get("bands_rpm") or []:
            ax.axvspan(float(b[0]), float(b[1]), color=COLOR_UNSTABLE, alpha=0.25, lw=0)
        ax.set_ylabel(f"{k}× amplitude (m)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    ax.set_xlabel("speed (rpm)")
    return fig


def plot_ramp_rates(runs: Sequence[Mapping[str, Any]], bands_rpm: Sequence[Sequence[float]] = (),
                    critical_rpm: float | None = None) -> Figure:
    """1x order cut of one channel for ramps of several rates: the peak moving to the band's exit edge.

    ``runs``: ``[{"label", "speeds_rpm", "amplitude_m"}, ...]`` (e.g. the rotor-end horizontal
    1x cut of each :func:`comparisons.harness.rig_tests.run_runup` figure_data).
    """
    fig = new_figure((8.0, 4.5))
    ax = fig.add_subplot(1, 1, 1)
    for r in runs:
        sp = floats(require(r, "speeds_rpm", "ramp run"), "speeds_rpm", "ramp run")
        a = floats(require(r, "amplitude_m", "ramp run"), "amplitude_m", "ramp run")
        ax.semilogy(sp, a, "-" if "up" in str(r.get("label", "")) else "--", lw=1.1, label=str(r.get("label", "")))
    for b in bands_rpm:
        ax.axvspan(float(b[0]), float(b[1]), color=COLOR_UNSTABLE, alpha=0.25, lw=0, label="unstable band (linear)")
    if critical_rpm is not None and math.isfinite(critical_rpm):
        ax.axvline(critical_rpm, color="k", lw=0.8, label="forward 1× critical (linear)")
    ax.set_xlabel("speed (rpm)")
    ax.set_ylabel("1× amplitude, rotor end horizontal (m)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return fig
