"""Figures of the agreement between the linear model and the Exudyn multibody model: exponents
over speed, the time history with its identified envelope, the step convergence of the
identified exponent and the mutation tests.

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

from comparisons.report.figures.style import (
    ANNOTATION_FONTSIZE,
    COLOR_FAILED,
    COLOR_FLOQUET,
    COLOR_HILL,
    COLOR_IDENTIFIED,
    COLOR_UNSTABLE,
    PlotError,
    SPEED_LABEL,
    as_float,
    complexes,
    floats,
    fmt,
    legend_outside,
    new_figure,
    readable_log_ticks,
    require,
    shade_bands,
    speed_bands,
    style_axes,
)

__all__ = [
    "COLOR_FLAGGED",
    "COLOR_MISSED",
    "plot_exponents_vs_speed",
    "plot_time_history",
    "plot_step_convergence",
    "plot_mutations",
]

# ---------------------------------------------------------------------------------------
# exponents over speed (validation)
# ---------------------------------------------------------------------------------------
def _exponents(block: Mapping[str, Any], where: str) -> np.ndarray:
    """The exponent list of a per-speed block (the results schema's one name)."""
    return complexes(block.get("exponents_1_s"), "exponents_1_s", where)


def _leading(block: Any) -> float:
    if not isinstance(block, Mapping):
        return math.nan
    v = as_float(block.get("max_real_exponent"))
    if math.isfinite(v):
        return v
    z = _exponents(block, "plot_exponents_vs_speed")
    re = z.real[np.isfinite(z.real)]
    return float(re.max()) if re.size else math.nan


def plot_exponents_vs_speed(v: Mapping[str, Any]) -> Figure:
    """Real parts of predicted (Hill, Floquet) and identified exponents over speed.

    Parameters
    ----------
    v : dict
        ``{"speeds": [{"speed_rpm", "status", "hill": {"exponents_1_s"}, "floquet":
        {"exponents_1_s"}, "identified": {"exponents_1_s", "error_estimate"}} ...],
        "unstable_bands_rpm": [[lo, hi]] (optional), "tolerances":
        {"leading_exponent_1_s", "exponent_window_1_s"} (optional)}``. The full
        ``results.json`` of ``rotorstab validate`` has this shape and can be passed directly.
        Per-speed ``max_real_exponent`` and ``leading_delta_re_1_s`` are used when present,
        otherwise computed from the exponents.

    Returns
    -------
    Figure
        ``axes[0]``: all real parts (small markers: Hill dots, Floquet crosses; identified
        green squares with error bars = ``error_estimate``), the leading Hill/Floquet real
        part as lines, the zero line, unstable bands shaded, failed speeds marked by grey
        crosses on the zero line. ``axes[1]``: leading difference identified - Floquet with
        the +-tolerance band shaded.
    """
    where = "plot_exponents_vs_speed"
    entries = require(v, "speeds", where)
    if not isinstance(entries, Sequence):
        raise PlotError(f"{where}: key 'speeds' must be a list of per-speed dicts")
    tol = v.get("tolerances") or {}
    tol_lead = as_float(tol.get("leading_exponent_1_s")) if isinstance(tol, Mapping) else math.nan
    window = as_float(tol.get("exponent_window_1_s")) if isinstance(tol, Mapping) else math.nan

    rows = []
    for i, e in enumerate(entries):
        sp = as_float(require(e, "speed_rpm", f"{where}: speeds[{i}]"))
        rows.append((sp, e))
    rows.sort(key=lambda r: r[0])
    series = _exponent_series(rows, where)
    bands = speed_bands(v.get("unstable_bands_rpm"))

    fig = new_figure((10.0, 6.5))
    ax, axd = fig.subplots(2, 1, sharex=True, height_ratios=[2.2, 1.0])
    _draw_exponents(ax, series, bands, window)
    _draw_leading_delta(axd, series, bands, tol_lead)
    return fig


def _exponent_series(rows: Sequence[tuple[float, Mapping[str, Any]]], where: str) -> dict[str, Any]:
    """Per-speed leading values, all real parts and failed speeds of sorted ``(speed, entry)``."""
    lead: dict[str, list[float]] = {"hill": [], "floquet": [], "identified": []}
    pts: dict[str, tuple[list[float], list[float]]] = {"hill": ([], []), "floquet": ([], [])}
    idp: tuple[list[float], list[float], list[float]] = ([], [], [])
    failed, delta = [], []
    for sp, e in rows:
        ok = str(e.get("status", "ok")) != "failed"
        for name in ("hill", "floquet"):
            blk = e.get(name)
            lead[name].append(_leading(blk))
            if isinstance(blk, Mapping):
                for re_part in _exponents(blk, where).real:
                    pts[name][0].append(sp)
                    pts[name][1].append(re_part)
        blk = e.get("identified")
        lead["identified"].append(_leading(blk) if ok else math.nan)
        if isinstance(blk, Mapping) and ok:
            err = as_float(blk.get("error_estimate"))
            for re_part in _exponents(blk, where).real:
                idp[0].append(sp)
                idp[1].append(re_part)
                idp[2].append(err if math.isfinite(err) else 0.0)
        if not ok:
            failed.append(sp)
        d = as_float(e.get("leading_delta_re_1_s"))
        if not math.isfinite(d) and ok:
            d = lead["identified"][-1] - lead["floquet"][-1]
        delta.append(d if ok else math.nan)
    return {"speeds": np.array([r[0] for r in rows], dtype=float), "lead": lead, "points": pts,
            "identified": idp, "failed": failed, "delta": delta}


def _draw_exponents(ax, series: Mapping[str, Any], bands: list[tuple[float, float]],
                    window: float) -> None:
    shade_bands(ax, bands)
    ax.axhline(0.0, color="black", lw=0.9)
    pts, lead, idp, sp = series["points"], series["lead"], series["identified"], series["speeds"]
    ax.plot(pts["hill"][0], pts["hill"][1], ".", color=COLOR_HILL, ms=3, alpha=0.5, label="Hill (all)")
    ax.plot(pts["floquet"][0], pts["floquet"][1], "x", color=COLOR_FLOQUET, ms=3, alpha=0.5,
            label="Floquet (all)")
    ax.plot(sp, lead["hill"], "-", color=COLOR_HILL, lw=1.5, label="Hill (leading)")
    ax.plot(sp, lead["floquet"], "--", color=COLOR_FLOQUET, lw=1.5, label="Floquet (leading)")
    if idp[0]:
        ax.errorbar(idp[0], idp[1], yerr=idp[2], fmt="s", color=COLOR_IDENTIFIED, ms=4,
                    mfc="none", capsize=2, lw=0.8, label="identified (Exudyn)")
    if series["failed"]:
        ax.plot(series["failed"], np.zeros(len(series["failed"])), "x", color=COLOR_FAILED, ms=8,
                mew=2, label="failed speed")
    if math.isfinite(window):  # drawn only if inside the data range; never rescales the axes
        ylim = ax.get_ylim()
        ax.axhline(window, color="0.5", lw=0.8, ls=":", label=f"comparison window {window:g} 1/s")
        ax.set_ylim(ylim)
    style_axes(ax, ylabel=r"Re $\rho$ [1/s]",
                title="Characteristic exponents: prediction vs identification")
    legend_outside(ax)


def _draw_leading_delta(axd, series: Mapping[str, Any], bands: list[tuple[float, float]],
                        tol_lead: float) -> None:
    shade_bands(axd, bands, label=None)
    if math.isfinite(tol_lead):
        axd.axhspan(-tol_lead, tol_lead, color="tab:green", alpha=0.15, lw=0,
                    label=f"tolerance \u00b1{tol_lead:g} 1/s")
    axd.axhline(0.0, color="black", lw=0.8)
    axd.plot(series["speeds"], series["delta"], "o-", color="black", ms=4, lw=1.0,
             label="identified - Floquet")
    style_axes(axd, xlabel=SPEED_LABEL, ylabel=r"$\Delta$ Re $\rho_{lead}$ [1/s]")
    legend_outside(axd)


# ---------------------------------------------------------------------------------------
# time history
# ---------------------------------------------------------------------------------------
#: Lower limit of the log panel relative to the smallest envelope / signal peak value.
_TIME_HISTORY_LOG_DECADES_BELOW = 1e-2


def plot_time_history(h: Mapping[str, Any]) -> Figure:
    """Simulated response with the +- identified exponential envelope.

    Parameters
    ----------
    h : dict
        ``{"speed_rpm": float, "t_s": [...], "signal": [...], "signal_label": str
        (optional), "envelope_t_s": [...] (optional), "envelope": [...] (optional,
        a*exp(sigma t)), "identified_exponent_1_s": float (optional)}``.

    Returns
    -------
    Figure
        ``axes[0]``: signal and +-envelope (linear); ``axes[1]``: |signal| and envelope on a
        log scale (a straight envelope line = a single exponential).
    """
    where = "plot_time_history"
    speed = as_float(require(h, "speed_rpm", where))
    t = floats(require(h, "t_s", where), "t_s", where)
    y = floats(require(h, "signal", where), "signal", where)
    if t.size != y.size:
        raise PlotError(f"{where}: 't_s' ({t.size}) and 'signal' ({y.size}) differ in length")
    label = str(h.get("signal_label") or "signal")
    sigma = as_float(h.get("identified_exponent_1_s"))
    et = floats(h["envelope_t_s"], "envelope_t_s", where) if h.get("envelope_t_s") is not None else None
    ev = floats(h["envelope"], "envelope", where) if h.get("envelope") is not None else None
    if et is not None and ev is not None and et.size != ev.size:
        et = ev = None

    fig = new_figure((10.0, 6.0))
    ax, axl = fig.subplots(2, 1, sharex=True)
    name, unit = _split_unit(label)
    ax.plot(t, y, "-", color="tab:blue", lw=0.7, label=name)
    env_lab = "identified envelope" + (f" (\u03c3 = {sigma:.4g} 1/s)" if math.isfinite(sigma) else "")
    if et is not None:
        ax.plot(et, ev, "-", color=COLOR_UNSTABLE, lw=1.3, label=env_lab)
        ax.plot(et, -ev, "-", color=COLOR_UNSTABLE, lw=1.3)
    unit_txt = f" [{unit}]" if unit else ""
    style_axes(ax, ylabel="response" + unit_txt, title=f"Time history at {fmt(speed, '.1f')} rpm: {name}")
    legend_outside(ax)

    ay = np.abs(y)
    ay = np.where(ay > 0, ay, np.nan)
    axl.plot(t, ay, "-", color="tab:blue", lw=0.6, label=f"|{name}|")
    if et is not None:
        ev_pos = np.where(np.abs(ev) > 0, np.abs(ev), np.nan)
        axl.plot(et, ev_pos, "-", color=COLOR_UNSTABLE, lw=1.3, label=env_lab)
    if np.isfinite(ay).any() or (et is not None and np.isfinite(ev).any()):
        axl.set_yscale("log")
        # zero crossings give arbitrarily deep dips: keep the view on the envelope decades
        tops = [np.nanmax(ay)] if np.isfinite(ay).any() else []
        lows = list(tops)
        if et is not None and np.isfinite(ev_pos).any():
            tops.append(np.nanmax(ev_pos))
            lows.append(np.nanmin(ev_pos))
        axl.set_ylim(bottom=_TIME_HISTORY_LOG_DECADES_BELOW * min(lows), top=2.0 * max(tops))
    style_axes(axl, xlabel="time t [s]", ylabel="|response|" + unit_txt + ", log scale")
    legend_outside(axl)
    return fig


def _split_unit(label: str) -> tuple[str, str]:
    """``"tip displacement w [m]"`` -> ``("tip displacement w", "m")``; no unit -> ``(label, "")``."""
    head, sep, tail = label.rpartition(" [")
    if sep and tail.endswith("]") and head:
        return head, tail[:-1]
    return label, ""


# ---------------------------------------------------------------------------------------
# step convergence
# ---------------------------------------------------------------------------------------
def plot_step_convergence(s: Mapping[str, Any]) -> Figure:
    """Error of the identified leading real exponent against the time step, log-log.

    Parameters
    ----------
    s : dict
        ``{"speed_rpm": float, "step_s": [...], "leading_real_exponent_1_s": [...],
        "extrapolated_1_s": float (optional, Richardson), "reference_1_s": float
        (optional, Floquet)}``.

    Returns
    -------
    Figure
        One log-log axes: |value - reference| (Floquet) and |value - extrapolated| over the
        step with a slope-2 guide anchored at the finest step. Non-positive errors are
        dropped from the log plot.
    """
    where = "plot_step_convergence"
    speed = as_float(require(s, "speed_rpm", where))
    h = floats(require(s, "step_s", where), "step_s", where)
    val = floats(require(s, "leading_real_exponent_1_s", where), "leading_real_exponent_1_s", where)
    if h.size != val.size:
        raise PlotError(f"{where}: 'step_s' ({h.size}) and 'leading_real_exponent_1_s' "
                        f"({val.size}) differ in length")
    ext = as_float(s.get("extrapolated_1_s"))
    ref = as_float(s.get("reference_1_s"))

    fig = new_figure((8.0, 4.8))
    ax = fig.subplots()
    anchor = None
    for target, name, style in ((ref, "Floquet", "o-"), (ext, "Richardson", "s--")):
        if not math.isfinite(target):
            continue
        err = np.abs(val - target)
        ok = np.isfinite(err) & (err > 0) & np.isfinite(h) & (h > 0)
        if ok.any():
            ax.loglog(h[ok], err[ok], style, ms=5,
                      label=rf"$|\rho_h - \rho_{{\mathrm{{{name}}}}}|$")
            if anchor is None:
                j = np.flatnonzero(ok)[np.argmin(h[ok])]
                anchor = (h[j], err[j])
    hp = h[np.isfinite(h) & (h > 0)]
    if anchor is not None and hp.size:
        hg = np.array([hp.min(), hp.max()])
        ax.loglog(hg, anchor[1] * (hg / anchor[0]) ** 2, ":", color="black", label="slope 2")
    elif hp.size:  # nothing to compare with: show the raw values
        ax.semilogx(hp, val[np.isfinite(h) & (h > 0)], "o-", label=r"leading Re $\rho_h$")
    if hp.size:
        readable_log_ticks(ax.xaxis, hp)
    sub = []
    if math.isfinite(ref):
        sub.append(f"Floquet {ref:.6g}")
    if math.isfinite(ext):
        sub.append(f"extrapolated {ext:.6g}")
    style_axes(ax, xlabel="time step h [s]", ylabel=r"error of leading Re $\rho$ [1/s]",
                title=f"Step convergence at {fmt(speed, '.1f')} rpm"
                + (f"\n{', '.join(sub)} 1/s" if sub else ""), log_grid=True)
    legend_outside(ax)
    return fig


# ---------------------------------------------------------------------------------------
# mutation tests
# ---------------------------------------------------------------------------------------
#: Colours of a mutation row: flagged (the harness caught the broken model) or missed.
COLOR_FLAGGED = "tab:green"
COLOR_MISSED = COLOR_UNSTABLE
#: Margin around the bands on the speed axis, as a fraction of their span (at least
#: :data:`_MUTATION_MIN_PAD_RPM`): the bands are a few rpm wide in a sweep of thousands.
_MUTATION_PAD_FRACTION = 0.15
_MUTATION_MIN_PAD_RPM = 20.0


def _mutation_rows(v: Mapping[str, Any], where: str) -> list[tuple[str, list[tuple[float, float]], Any, list[float]]]:
    entries = require(v, "mutations", where)
    if not isinstance(entries, Sequence) or isinstance(entries, (str, bytes)):
        raise PlotError(f"{where}: key 'mutations' must be a list of dicts")
    rows = []
    for i, e in enumerate(entries):
        at = f"{where}: mutations[{i}]"
        name = str(require(e, "name", at))
        flagged_at = [x for x in (as_float(r) for r in (e.get("flagged_at_rpm") or [])) if math.isfinite(x)]
        rows.append((name, speed_bands(e.get("band_rpm")), e.get("flagged"), flagged_at))
    return rows


def plot_mutations(v: Mapping[str, Any]) -> Figure:
    """Unstable bands of each deliberately broken model next to the model as described.

    Parameters
    ----------
    v : dict
        ``{"mutations": [{"name": str, "flagged": bool, "band_rpm": [[lo, hi], ...],
        "flagged_at_rpm": [...] (optional)}], "unstable_bands_rpm": [[lo, hi]] (optional,
        the described model), "speeds": [{"speed_rpm"}, ...] (optional, the compared
        speeds)}``; the ``results.json`` of ``rotorstab validate`` has this shape.

    Returns
    -------
    Figure
        One axes: a row per mutation (green = flagged, red = missed) with its predicted
        band(s) as bars, the described model's band in the top row and shaded behind, the
        compared speeds as dotted vertical lines (crosses where a mutation was flagged).
        The speed axis spans the bands with a margin.
    """
    where = "plot_mutations"
    rows = _mutation_rows(v, where)
    nominal = speed_bands(v.get("unstable_bands_rpm"))
    compared = [as_float(e.get("speed_rpm")) for e in (v.get("speeds") or []) if isinstance(e, Mapping)]
    labels = ["as described"] + [r[0] for r in rows]
    fig = new_figure((9.0, 1.6 + 0.45 * len(labels)))
    ax = fig.subplots()
    shade_bands(ax, nominal, label="described band")
    ax.broken_barh([(lo, max(hi - lo, 0.5)) for lo, hi in nominal], (-0.3, 0.6), color="0.3")
    edges = [x for b in nominal for x in b]
    for y, (_, bands, flagged, flagged_at) in enumerate(rows, start=1):
        colour = COLOR_FLAGGED if flagged else COLOR_MISSED
        ax.broken_barh([(lo, max(hi - lo, 0.5)) for lo, hi in bands], (y - 0.3, 0.6), color=colour)
        if not bands:
            ax.text(0.01, y, "no unstable band", transform=ax.get_yaxis_transform(), va="center",
                    fontsize=ANNOTATION_FONTSIZE + 1, color="0.3")
        ax.plot(flagged_at, [y] * len(flagged_at), "x", color="black", ms=7, mew=1.5)
        edges += [x for b in bands for x in b]
    if edges:
        lo, hi = min(edges), max(edges)
        pad = max(_MUTATION_MIN_PAD_RPM, _MUTATION_PAD_FRACTION * (hi - lo))
        ax.set_xlim(lo - pad, hi + pad)
        x0, x1 = ax.get_xlim()
        for i, sp in enumerate(s for s in compared if math.isfinite(s) and x0 <= s <= x1):
            ax.axvline(sp, color="0.4", ls=":", lw=0.9, zorder=0, label="compared speed" if i == 0 else None)
    ax.plot([], [], "s", color=COLOR_FLAGGED, label="flagged by the comparison")
    ax.plot([], [], "s", color=COLOR_MISSED, label="missed (not flagged)")
    ax.set_yticks(range(len(labels)), labels)
    ax.set_ylim(len(labels) - 0.5, -0.5)
    style_axes(ax, xlabel=SPEED_LABEL, title="Mutation tests: predicted unstable bands of broken models")
    ax.grid(True, axis="x", lw=0.4, alpha=0.5)
    ax.grid(False, axis="y")
    legend_outside(ax)
    return fig
