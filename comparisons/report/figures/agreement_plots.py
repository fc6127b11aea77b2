"""Figures of the agreement between the linear model and the Exudyn multibody model: exponents
over speed, the time history with its identified envelope, the step convergence of the
identified exponent and the mutation tests.

Every ``plot_*`` function takes the typed part of the ``validate`` results it draws
(:mod:`comparisons.results.validate_results`) and only renders it, returning a new figure
(object-oriented API, nothing shown or saved). The stored JSON form of that part (as in
``results.json``) is accepted too and read with the type's ``from_dict`` at the entry, so a
malformed one is a :class:`~comparisons.results.schema.SchemaError` naming its key path.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, TypeVar

import numpy as np
from matplotlib.figure import Figure

from comparisons.report.figures.style import (
    ANNOTATION_FONTSIZE,
    COLOR_FAILED,
    COLOR_FLOQUET,
    COLOR_HILL,
    COLOR_IDENTIFIED,
    COLOR_UNSTABLE,
    SPEED_LABEL,
    fmt,
    legend_outside,
    new_figure,
    readable_log_ticks,
    shade_bands,
    speed_bands,
    style_axes,
)
from comparisons.results.validate_results import (ABSENT, FloquetBlock, HillBlock, IdentifiedBlock, SpeedPoint,
                                                  StepConvergence, TimeHistory, ValidateResults)

__all__ = [
    "COLOR_FLAGGED",
    "COLOR_MISSED",
    "plot_exponents_vs_speed",
    "plot_time_history",
    "plot_step_convergence",
    "plot_mutations",
]

_Part = TypeVar("_Part", ValidateResults, TimeHistory, StepConvergence)


def _read(part: _Part | Mapping[str, Any], kind: type[_Part]) -> _Part:
    """``part`` as the type ``kind``; its stored JSON form is read with ``kind.from_dict`` (the one check)."""
    return kind.from_dict(part) if isinstance(part, Mapping) else part


def _value(x: float | None) -> float:
    """A stored float, null (not available) as NaN."""
    return math.nan if x is None else float(x)


# ---------------------------------------------------------------------------------------
# exponents over speed (validation)
# ---------------------------------------------------------------------------------------
_Block = HillBlock | FloquetBlock | IdentifiedBlock


def _exponents(block: _Block) -> np.ndarray:
    """The exponents of a per-speed block as complex numbers (a null part is NaN)."""
    return np.array([complex(_value(re), _value(im)) for re, im in block.exponents_1_s], dtype=complex)


def _leading(block: _Block | Any) -> float:
    """The stored leading real part of ``block``, else the largest finite real part; NaN if absent."""
    if block is ABSENT:
        return math.nan
    v = _value(block.max_real_exponent)
    if math.isfinite(v):
        return v
    re = _exponents(block).real
    re = re[np.isfinite(re)]
    return float(re.max()) if re.size else math.nan


def plot_exponents_vs_speed(results: ValidateResults | Mapping[str, Any]) -> Figure:
    """Real parts of predicted (Hill, Floquet) and identified exponents over speed.

    Parameters
    ----------
    results : ValidateResults or dict
        The ``validate`` results (or their ``results.json`` object): the per-speed points,
        the unstable bands and the tolerances are drawn. A point's stored
        ``max_real_exponent`` and ``leading_delta_re_1_s`` are used when not null, otherwise
        computed from its exponents.

    Returns
    -------
    Figure
        ``axes[0]``: all real parts (small markers: Hill dots, Floquet crosses; identified
        green squares with error bars = ``error_estimate``), the leading Hill/Floquet real
        part as lines, the zero line, unstable bands shaded, failed speeds marked by grey
        crosses on the zero line. ``axes[1]``: leading difference identified - Floquet with
        the +-tolerance band shaded.
    """
    r = _read(results, ValidateResults)
    tol_lead = float(r.tolerances.leading_exponent_1_s)
    window = float(r.tolerances.exponent_window_1_s)
    series = _exponent_series(sorted(r.speeds, key=lambda p: p.speed_rpm))
    bands = speed_bands(r.unstable_bands_rpm)

    fig = new_figure((10.0, 6.5))
    ax, axd = fig.subplots(2, 1, sharex=True, height_ratios=[2.2, 1.0])
    _draw_exponents(ax, series, bands, window)
    _draw_leading_delta(axd, series, bands, tol_lead)
    return fig


def _exponent_series(points: Sequence[SpeedPoint]) -> dict[str, Any]:
    """Per-speed leading values, all real parts and failed speeds of the points sorted by speed."""
    lead: dict[str, list[float]] = {"hill": [], "floquet": [], "identified": []}
    pts: dict[str, tuple[list[float], list[float]]] = {"hill": ([], []), "floquet": ([], [])}
    idp: tuple[list[float], list[float], list[float]] = ([], [], [])
    failed, delta = [], []
    for p in points:
        sp = float(p.speed_rpm)
        for name in ("hill", "floquet"):
            blk = getattr(p, name)
            lead[name].append(_leading(blk))
            if blk is not ABSENT:
                for re_part in _exponents(blk).real:
                    pts[name][0].append(sp)
                    pts[name][1].append(re_part)
        blk = p.identified
        lead["identified"].append(_leading(blk) if p.ok else math.nan)
        if blk is not ABSENT and p.ok:
            err = _value(blk.error_estimate)
            for re_part in _exponents(blk).real:
                idp[0].append(sp)
                idp[1].append(re_part)
                idp[2].append(err if math.isfinite(err) else 0.0)
        if not p.ok:
            failed.append(sp)
        d = math.nan if p.leading_delta_re_1_s is ABSENT else _value(p.leading_delta_re_1_s)
        if not math.isfinite(d) and p.ok:
            d = lead["identified"][-1] - lead["floquet"][-1]
        delta.append(d if p.ok else math.nan)
    return {"speeds": np.array([p.speed_rpm for p in points], dtype=float), "lead": lead, "points": pts,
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


def plot_time_history(h: TimeHistory | Mapping[str, Any]) -> Figure:
    """Simulated response with the +- identified exponential envelope.

    Parameters
    ----------
    h : TimeHistory or dict
        The ``time_history`` of the ``validate`` results (or its stored JSON object): the
        signal over ``t_s`` and the envelope a exp(sigma t) over ``envelope_t_s``. An empty
        ``signal_label`` is shown as "signal".

    Returns
    -------
    Figure
        ``axes[0]``: signal and +-envelope (linear); ``axes[1]``: |signal| and envelope on a
        log scale (a straight envelope line = a single exponential).
    """
    h = _read(h, TimeHistory)
    speed = float(h.speed_rpm)
    t = np.array(h.t_s, dtype=float)
    y = np.array(h.signal, dtype=float)
    label = h.signal_label or "signal"
    sigma = float(h.identified_exponent_1_s)
    et = np.array(h.envelope_t_s, dtype=float)
    ev = np.array(h.envelope, dtype=float)

    fig = new_figure((10.0, 6.0))
    ax, axl = fig.subplots(2, 1, sharex=True)
    name, unit = _split_unit(label)
    ax.plot(t, y, "-", color="tab:blue", lw=0.7, label=name)
    env_lab = "identified envelope" + (f" (\u03c3 = {sigma:.4g} 1/s)" if math.isfinite(sigma) else "")
    ax.plot(et, ev, "-", color=COLOR_UNSTABLE, lw=1.3, label=env_lab)
    ax.plot(et, -ev, "-", color=COLOR_UNSTABLE, lw=1.3)
    unit_txt = f" [{unit}]" if unit else ""
    style_axes(ax, ylabel="response" + unit_txt, title=f"Time history at {fmt(speed, '.1f')} rpm: {name}")
    legend_outside(ax)

    ay = np.abs(y)
    ay = np.where(ay > 0, ay, np.nan)
    axl.plot(t, ay, "-", color="tab:blue", lw=0.6, label=f"|{name}|")
    ev_pos = np.where(np.abs(ev) > 0, np.abs(ev), np.nan)
    axl.plot(et, ev_pos, "-", color=COLOR_UNSTABLE, lw=1.3, label=env_lab)
    if np.isfinite(ay).any() or np.isfinite(ev).any():
        axl.set_yscale("log")
        # zero crossings give arbitrarily deep dips: keep the view on the envelope decades
        tops = [np.nanmax(ay)] if np.isfinite(ay).any() else []
        lows = list(tops)
        if np.isfinite(ev_pos).any():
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
def plot_step_convergence(s: StepConvergence | Mapping[str, Any]) -> Figure:
    """Error of the identified leading real exponent against the time step, log-log.

    Parameters
    ----------
    s : StepConvergence or dict
        The ``step_convergence`` of the ``validate`` results (or its stored JSON object): the
        leading real exponent per step, its Richardson limit and Floquet's value.

    Returns
    -------
    Figure
        One log-log axes: |value - reference| (Floquet) and |value - extrapolated| over the
        step with a slope-2 guide anchored at the finest step. Non-positive errors are
        dropped from the log plot.
    """
    s = _read(s, StepConvergence)
    speed = float(s.speed_rpm)
    h = np.array(s.step_s, dtype=float)
    val = np.array(s.leading_real_exponent_1_s, dtype=float)
    ext = float(s.extrapolated_1_s)
    ref = float(s.reference_1_s)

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


def plot_mutations(results: ValidateResults | Mapping[str, Any]) -> Figure:
    """Unstable bands of each deliberately broken model next to the model as described.

    Parameters
    ----------
    results : ValidateResults or dict
        The ``validate`` results (or their ``results.json`` object): the mutations (none
        after ``--sweep-only``: then only the described row), the described model's unstable
        bands and the compared speeds are drawn.

    Returns
    -------
    Figure
        One axes: a row per mutation (green = flagged, red = missed) with its predicted
        band(s) as bars, the described model's band in the top row and shaded behind, the
        compared speeds as dotted vertical lines (crosses where a mutation was flagged).
        The speed axis spans the bands with a margin.
    """
    r = _read(results, ValidateResults)
    rows = [(m.name, speed_bands(m.band_rpm), m.flagged,
             [x for x in (float(a) for a in m.flagged_at_rpm) if math.isfinite(x)]) for m in (r.mutations or ())]
    nominal = speed_bands(r.unstable_bands_rpm)
    compared = [float(p.speed_rpm) for p in r.speeds]
    labels = ["as described"] + [row[0] for row in rows]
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
