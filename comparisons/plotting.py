"""Figures for the validation report, built from plain JSON-able result dicts.

Every public ``plot_*`` function takes exactly the dict produced by the ``to_dict()`` of a
result object (the same data stored in ``results.json``), so that ``rotorstab report DIR``
can rebuild every figure without recomputing anything. Complex numbers are ``[re, im]``
lists; ``None`` and NaN are accepted wherever a float is expected and mean "failed / not
available".

Each function returns a new :class:`matplotlib.figure.Figure` built with the
object-oriented API (``Figure()`` + ``FigureCanvasAgg``): no pyplot global state, nothing
is shown, nothing is saved. Saving is the job of :mod:`comparisons.report`.

A missing required key or malformed data raises :class:`PlotError` (a ``ValueError``)
naming the key. Optional keys are simply skipped.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib
import numpy as np
from matplotlib import colors as mcolors
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

__all__ = [
    "PlotError",
    "plot_multipliers",
    "plot_stability_map",
    "plot_campbell",
    "plot_exponents_vs_speed",
    "plot_time_history",
    "plot_step_convergence",
    "plot_convergence_table",
]

#: Colours used consistently across figures.
COLOR_HILL = "tab:blue"
COLOR_FLOQUET = "tab:orange"
COLOR_IDENTIFIED = "tab:green"
COLOR_UNSTABLE = "tab:red"
COLOR_FAILED = "0.6"
#: Diverging colormap for max Re(rho); positive (unstable) values come out dark red.
MAP_CMAP = "RdBu_r"
#: Half-width (in 1/s) of the colour scale used when a map has no finite data at all.
_EMPTY_MAP_HALF_RANGE_1_S = 1.0


class PlotError(ValueError):
    """Input dict for a plotting function is missing a required key or is malformed."""


# ---------------------------------------------------------------------------------------
# input helpers
# ---------------------------------------------------------------------------------------
def _require(d: Any, key: str, where: str) -> Any:
    if not isinstance(d, Mapping):
        raise PlotError(f"{where}: expected a dict, got {type(d).__name__}")
    if key not in d or d[key] is None:
        raise PlotError(f"{where}: missing required key {key!r}")
    return d[key]


def _float(x: Any) -> float:
    """Float with None / non-numeric -> NaN."""
    if x is None:
        return math.nan
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def _floats(seq: Any, key: str, where: str) -> np.ndarray:
    """1-D float array; None entries become NaN."""
    if isinstance(seq, (str, bytes)) or not isinstance(seq, Sequence | np.ndarray):
        raise PlotError(f"{where}: key {key!r} must be a list of numbers")
    return np.array([_float(x) for x in seq], dtype=float)


def _complex(seq: Any, key: str, where: str) -> np.ndarray:
    """Array of complex numbers from a list of ``[re, im]`` pairs (a bare number = real)."""
    if seq is None:
        return np.zeros(0, dtype=complex)
    if isinstance(seq, (str, bytes)) or not isinstance(seq, Sequence | np.ndarray):
        raise PlotError(f"{where}: key {key!r} must be a list of [re, im] pairs")
    out = []
    for z in seq:
        if isinstance(z, Sequence | np.ndarray) and not isinstance(z, (str, bytes)):
            if len(z) != 2:
                raise PlotError(f"{where}: key {key!r} entries must be [re, im] pairs")
            out.append(complex(_float(z[0]), _float(z[1])))
        else:
            out.append(complex(_float(z), 0.0))
    return np.array(out, dtype=complex)


def _bands(seq: Any) -> list[tuple[float, float]]:
    """List of finite (lo, hi) speed bands; malformed entries are ignored."""
    out: list[tuple[float, float]] = []
    if not isinstance(seq, Sequence) or isinstance(seq, (str, bytes)):
        return out
    for b in seq:
        if isinstance(b, Sequence) and not isinstance(b, (str, bytes)) and len(b) == 2:
            lo, hi = _float(b[0]), _float(b[1])
            if math.isfinite(lo) and math.isfinite(hi):
                out.append((min(lo, hi), max(lo, hi)))
    return out


def _new_figure(figsize: tuple[float, float]) -> Figure:
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _fmt(x: float, spec: str = ".4g") -> str:
    return "n/a" if not math.isfinite(x) else format(x, spec)


def _cell_edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges (midpoints, extrapolated at the ends) for sorted, possibly uneven centres."""
    c = np.asarray(centres, dtype=float)
    if c.size == 1:
        half = 0.5 * (abs(c[0]) if c[0] != 0 else 1.0)
        return np.array([c[0] - half, c[0] + half])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


def _shade_bands(ax, bands: list[tuple[float, float]], label: str | None = "unstable band") -> None:
    for i, (lo, hi) in enumerate(bands):
        if hi == lo:
            ax.axvline(lo, color=COLOR_UNSTABLE, alpha=0.4, lw=2, label=label if i == 0 else None)
        else:
            ax.axvspan(lo, hi, color=COLOR_UNSTABLE, alpha=0.15, lw=0, label=label if i == 0 else None)


# ---------------------------------------------------------------------------------------
# multipliers (paper Figs. 7-8)
# ---------------------------------------------------------------------------------------
#: Half-width of the zoom window around the largest multiplier, in multiples of ||mu|max - 1|,
#: so the gap between multiplier and circle is always a visible fraction of the window.
_ZOOM_GAP_FACTOR = 4.0
#: Smallest zoom half-width: a multiplier (numerically) on the circle still gets a window.
_ZOOM_MIN_HALF_WIDTH = 1e-4


def plot_multipliers(stab: Mapping[str, Any]) -> Figure:
    """Characteristic (Floquet) multipliers in the complex plane with the unit circle.

    Parameters
    ----------
    stab : dict
        ``{"speed_rpm": float, "multipliers": [[re, im], ...], "method": str (optional),
        "max_multiplier_modulus": float (optional, computed if absent),
        "stable": bool (optional)}``.

    Returns
    -------
    Figure
        Two axes: ``axes[0]`` the full complex plane (equal aspect, unit circle in red as in
        the paper), ``axes[1]`` a zoom on the unit circle around the largest multiplier.
    """
    where = "plot_multipliers"
    speed = _float(_require(stab, "speed_rpm", where))
    mu = _complex(_require(stab, "multipliers", where), "multipliers", where)
    method = str(stab.get("method") or "")
    mod = np.abs(mu)
    finite = np.isfinite(mod)
    mmax = _float(stab.get("max_multiplier_modulus"))
    if not math.isfinite(mmax):
        mmax = float(np.max(mod[finite])) if finite.any() else math.nan
    stable = stab.get("stable")
    if stable is None and math.isfinite(mmax):
        stable = bool(mmax < 1.0)

    fig = _new_figure((10.0, 4.8))
    ax, axz = fig.subplots(1, 2)
    theta = np.linspace(0.0, 2.0 * np.pi, 721)
    for a in (ax, axz):
        a.plot(np.cos(theta), np.sin(theta), color="red", lw=1.2, label="unit circle")
        a.axhline(0.0, color="0.7", lw=0.6, zorder=0)
        a.axvline(0.0, color="0.7", lw=0.6, zorder=0)
        out = finite & (mod > 1.0)
        a.plot(mu[finite & ~out].real, mu[finite & ~out].imag, "o", mfc="none", mec="tab:blue",
               mew=1.5, label=r"$|\mu| \leq 1$")
        if out.any():
            a.plot(mu[out].real, mu[out].imag, "o", color=COLOR_UNSTABLE, mew=1.5,
                   label=r"$|\mu| > 1$")
        a.set_xlabel(r"Re $\mu$")
        a.set_ylabel(r"Im $\mu$")
        a.grid(True, lw=0.4, alpha=0.5)

    r = max(1.05, float(np.max(mod[finite])) * 1.05 if finite.any() else 1.05)
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_aspect("equal", adjustable="box")
    ax.legend(loc="upper right", fontsize=8)
    state = "" if stable is None else (" (stable)" if stable else " (UNSTABLE)")
    head = f"{method} multipliers" if method else "Multipliers"
    ax.set_title(f"{head} at {_fmt(speed, '.1f')} rpm\nmax |mu| = {_fmt(mmax, '.6f')}{state}",
                 fontsize=10)

    # zoom near the unit circle around the largest multiplier
    if finite.any():
        k = int(np.argmax(np.where(finite, mod, -np.inf)))
        zc = mu[k]
        half = max(_ZOOM_MIN_HALF_WIDTH, _ZOOM_GAP_FACTOR * abs(abs(zc) - 1.0))
        # centre on the circle point nearest the multiplier so both stay in view
        centre = zc / abs(zc) if abs(zc) > 0 else 1.0 + 0.0j
        cz = 0.5 * (centre + zc)
        axz.set_xlim(cz.real - half, cz.real + half)
        axz.set_ylim(cz.imag - half, cz.imag + half)
        axz.annotate(f"|mu| = {abs(zc):.7f}\n|mu| - 1 = {abs(zc) - 1.0:+.2e}", (zc.real, zc.imag),
                     xytext=(6, 6),
                     textcoords="offset points", fontsize=8)
    axz.set_aspect("equal", adjustable="box")
    axz.set_title("zoom on the largest multiplier", fontsize=10)
    return fig


# ---------------------------------------------------------------------------------------
# stability map (paper Fig. 6)
# ---------------------------------------------------------------------------------------
def _damping_label(z: float) -> str:
    """Damping ratio (fraction) shown in percent, as in the paper (D = 0.5, 2, 5 %)."""
    return f"D = {_fmt(100.0 * z, '.3g')} %"


def plot_stability_map(m: Mapping[str, Any]) -> Figure:
    """Stability map: max Re(rho) over speed x log10(f_dJ), one panel per damping ratio.

    Parameters
    ----------
    m : dict
        ``{"speeds_rpm": [S], "damping_ratios": [D] (fractions, shown in %),
        "asymmetry_factors": [A] (f_dJ), "max_real_exponent": [D][A][S] in 1/s
        (NaN/None = failed point), "unstable_bands_rpm": [D][A] -> [[lo, hi], ...]
        (optional)}``.

    Returns
    -------
    Figure
        ``D`` map panels (``axes[:D]``, in the order of ``damping_ratios``) sharing one
        diverging colour scale centred at 0 (``axes[-1]`` is the colour bar). Positive
        (unstable) values are dark red, unstable bands are outlined in black, failed points
        are grey and hatched. The y axis is log10(f_dJ) when every factor is > 0, else f_dJ.
    """
    where = "plot_stability_map"
    speeds = _floats(_require(m, "speeds_rpm", where), "speeds_rpm", where)
    damping = _floats(_require(m, "damping_ratios", where), "damping_ratios", where)
    factors = _floats(_require(m, "asymmetry_factors", where), "asymmetry_factors", where)
    raw = _require(m, "max_real_exponent", where)
    n_s, n_d, n_a = speeds.size, damping.size, factors.size
    if n_s == 0 or n_d == 0 or n_a == 0:
        raise PlotError(f"{where}: speeds_rpm, damping_ratios and asymmetry_factors must be non-empty")
    try:
        data = np.array([[[_float(x) for x in row] for row in plane] for plane in raw], dtype=float)
    except TypeError as exc:
        raise PlotError(f"{where}: key 'max_real_exponent' must be nested [D][A][S]") from exc
    if data.shape != (n_d, n_a, n_s):
        raise PlotError(f"{where}: key 'max_real_exponent' has shape {data.shape}, "
                        f"expected (D, A, S) = {(n_d, n_a, n_s)}")
    bands_all = m.get("unstable_bands_rpm")

    use_log = bool(np.all(factors > 0))
    yvals = np.log10(factors) if use_log else factors
    ylabel = r"$\log_{10}(f_{dJ})$" if use_log else r"$f_{dJ}$"
    s_order = np.argsort(speeds)
    y_order = np.argsort(yvals)
    x_edges = _cell_edges(speeds[s_order])
    y_edges = _cell_edges(yvals[y_order])

    fin = data[np.isfinite(data)]
    lo = float(fin.min()) if fin.size else -_EMPTY_MAP_HALF_RANGE_1_S
    hi = float(fin.max()) if fin.size else _EMPTY_MAP_HALF_RANGE_1_S
    span = max(abs(lo), abs(hi), 1e-12)
    norm = mcolors.TwoSlopeNorm(vcenter=0.0, vmin=min(lo, -1e-6 * span), vmax=max(hi, 1e-6 * span))
    # failed points are transparent so the hatched grey patches underneath show through
    cmap = matplotlib.colormaps[MAP_CMAP].with_extremes(bad=(0.0, 0.0, 0.0, 0.0))

    fig = _new_figure((4.2 * n_d + 1.2, 3.8))
    axes = fig.subplots(1, n_d, sharey=True, squeeze=False)[0]
    mesh = None
    for i, ax in enumerate(axes):
        z = data[i][np.ix_(y_order, s_order)]
        mesh = ax.pcolormesh(x_edges, y_edges, np.ma.masked_invalid(z), cmap=cmap, norm=norm,
                             shading="flat", zorder=1)
        bad = ~np.isfinite(z)
        for a_idx, s_idx in zip(*np.nonzero(bad)):
            ax.add_patch(Rectangle((x_edges[s_idx], y_edges[a_idx]),
                                   x_edges[s_idx + 1] - x_edges[s_idx],
                                   y_edges[a_idx + 1] - y_edges[a_idx],
                                   facecolor=COLOR_FAILED, edgecolor="0.3", hatch="xx", lw=0,
                                   zorder=0.5))
        ax.set_facecolor("white")
        # unstable bands: outline per asymmetry row
        if isinstance(bands_all, Sequence) and i < len(bands_all):
            per_a = bands_all[i]
            if isinstance(per_a, Sequence):
                for a_pos, a_idx in enumerate(y_order):
                    if a_idx >= len(per_a):
                        continue
                    for blo, bhi in _bands(per_a[a_idx]):
                        w = max(bhi - blo, 0.0)
                        if w == 0.0:  # single point: one cell wide
                            j = int(np.argmin(np.abs(speeds[s_order] - blo)))
                            blo, w = x_edges[j], x_edges[j + 1] - x_edges[j]
                        ax.add_patch(Rectangle((blo, y_edges[a_pos]), w,
                                               y_edges[a_pos + 1] - y_edges[a_pos],
                                               fill=False, edgecolor="black", lw=1.4, zorder=3))
        n_bad = int(bad.sum())
        extra = f" ({n_bad} failed)" if n_bad else ""
        ax.set_title(_damping_label(damping[i]) + extra, fontsize=10)
        ax.set_xlabel("speed [rpm]")
        ax.set_xlim(x_edges[0], x_edges[-1])
        ax.set_ylim(y_edges[0], y_edges[-1])
        ax.set_yticks(yvals[y_order])
    axes[0].set_ylabel(ylabel)
    cb = fig.colorbar(mesh, ax=list(axes), shrink=0.9)
    cb.set_label(r"max Re $\rho$ [1/s]")
    cb.ax.axhline(0.0, color="black", lw=1.0)
    return fig


# ---------------------------------------------------------------------------------------
# Campbell diagram
# ---------------------------------------------------------------------------------------
_CRIT_STYLE = {
    "forward_1x": ("^", 1.0),
    "backward_1x": ("v", 1.0),
    "forward_2x": ("s", 2.0),
    "backward_2x": ("D", 2.0),
}


def plot_campbell(c: Mapping[str, Any]) -> Figure:
    """Campbell diagram: whirl frequencies over speed with 1x and 2x excitation lines.

    Parameters
    ----------
    c : dict
        ``{"speeds_rpm": [S], "forward_hz": [mode][S], "backward_hz": [mode][S],
        "critical_speeds_rpm": [{"forward_1x": [rpm...], "backward_1x": [...],
        "forward_2x": [...], "backward_2x": [...]} per mode] (optional)}``.

    Returns
    -------
    Figure
        One axes: forward whirl solid, backward whirl dashed (one colour per mode), the 1x
        and 2x lines in black, critical speeds marked on the excitation line they cross
        (frequency = order * rpm / 60) and annotated with their rpm.
    """
    where = "plot_campbell"
    speeds = _floats(_require(c, "speeds_rpm", where), "speeds_rpm", where)
    fwd = _require(c, "forward_hz", where)
    bwd = _require(c, "backward_hz", where)
    crit = c.get("critical_speeds_rpm") or []

    fig = _new_figure((7.5, 5.0))
    ax = fig.subplots()
    cycle = [f"C{k}" for k in range(10)]
    fmax = 0.0
    for name, curves, ls in (("forward_hz", fwd, "-"), ("backward_hz", bwd, "--")):
        if not isinstance(curves, Sequence):
            raise PlotError(f"{where}: key {name!r} must be a list [mode][S]")
        for k, curve in enumerate(curves):
            y = _floats(curve, name, where)
            if y.size != speeds.size:
                raise PlotError(f"{where}: key {name!r} mode {k} has {y.size} values, "
                                f"expected {speeds.size}")
            lab = f"mode {k + 1} {'forward' if ls == '-' else 'backward'}"
            ax.plot(speeds, y, ls, color=cycle[k % 10], lw=1.6, label=lab)
            if np.isfinite(y).any():
                fmax = max(fmax, float(np.nanmax(y)))
    s_hi = float(np.nanmax(speeds)) if speeds.size else 1.0
    s_line = np.array([0.0, s_hi])
    ax.plot(s_line, s_line / 60.0, "-", color="black", lw=0.9, label="1x")
    ax.plot(s_line, 2.0 * s_line / 60.0, ":", color="black", lw=1.1, label="2x")

    for k, entry in enumerate(crit if isinstance(crit, Sequence) else []):
        if not isinstance(entry, Mapping):
            continue
        for key, (marker, order) in _CRIT_STYLE.items():
            rpms = [r for r in (_float(x) for x in (entry.get(key) or [])) if math.isfinite(r)]
            for r in rpms:
                f = order * r / 60.0
                ax.plot([r], [f], marker, color=cycle[k % 10], mec="black", ms=7, zorder=4)
                ax.annotate(f"{r:.0f} rpm", (r, f), xytext=(4, -12 if "backward" in key else 5),
                            textcoords="offset points", fontsize=7)
    ax.set_xlim(float(np.nanmin(speeds)) if speeds.size else 0.0, s_hi)
    ax.set_ylim(0.0, 1.1 * max(fmax, 2.0 * s_hi / 60.0 if fmax == 0.0 else fmax))
    ax.set_xlabel("speed [rpm]")
    ax.set_ylabel("frequency [Hz]")
    ax.set_title("Campbell diagram (^/v: 1x forward/backward, s/D: 2x forward/backward)",
                 fontsize=10)
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(fontsize=8, loc="upper left")
    return fig


# ---------------------------------------------------------------------------------------
# exponents over speed (validation)
# ---------------------------------------------------------------------------------------
def _leading(block: Any) -> float:
    if not isinstance(block, Mapping):
        return math.nan
    v = _float(block.get("max_real_exponent"))
    if math.isfinite(v):
        return v
    z = _complex(block.get("exponents"), "exponents", "plot_exponents_vs_speed")
    re = z.real[np.isfinite(z.real)]
    return float(re.max()) if re.size else math.nan


def plot_exponents_vs_speed(v: Mapping[str, Any]) -> Figure:
    """Real parts of predicted (Hill, Floquet) and identified exponents over speed.

    Parameters
    ----------
    v : dict
        ``{"speeds": [{"speed_rpm", "status", "hill": {"exponents"}, "floquet":
        {"exponents"}, "identified": {"exponents", "error_estimate"}} ...],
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
    entries = _require(v, "speeds", where)
    if not isinstance(entries, Sequence):
        raise PlotError(f"{where}: key 'speeds' must be a list of per-speed dicts")
    tol = v.get("tolerances") or {}
    tol_lead = _float(tol.get("leading_exponent_1_s")) if isinstance(tol, Mapping) else math.nan
    window = _float(tol.get("exponent_window_1_s")) if isinstance(tol, Mapping) else math.nan

    rows = []
    for i, e in enumerate(entries):
        sp = _float(_require(e, "speed_rpm", f"{where}: speeds[{i}]"))
        rows.append((sp, e))
    rows.sort(key=lambda r: r[0])

    fig = _new_figure((8.5, 6.5))
    ax, axd = fig.subplots(2, 1, sharex=True, height_ratios=[2.2, 1.0])
    _shade_bands(ax, _bands(v.get("unstable_bands_rpm")))
    ax.axhline(0.0, color="black", lw=0.9)

    lead = {"hill": [], "floquet": [], "identified": []}
    pts = {"hill": ([], []), "floquet": ([], [])}
    idp = ([], [], [])
    failed, delta = [], []
    for sp, e in rows:
        status = str(e.get("status", "ok"))
        for name in ("hill", "floquet"):
            blk = e.get(name)
            lead[name].append(_leading(blk))
            if isinstance(blk, Mapping):
                for re in _complex(blk.get("exponents"), "exponents", where).real:
                    pts[name][0].append(sp)
                    pts[name][1].append(re)
        blk = e.get("identified")
        lead["identified"].append(_leading(blk) if status != "failed" else math.nan)
        if isinstance(blk, Mapping) and status != "failed":
            err = _float(blk.get("error_estimate"))
            for re in _complex(blk.get("exponents"), "exponents", where).real:
                idp[0].append(sp)
                idp[1].append(re)
                idp[2].append(err if math.isfinite(err) else 0.0)
        if status == "failed":
            failed.append(sp)
        d = _float(e.get("leading_delta_re_1_s"))
        if not math.isfinite(d) and status != "failed":
            d = lead["identified"][-1] - lead["floquet"][-1]
        delta.append(d if status != "failed" else math.nan)

    sp_arr = np.array([r[0] for r in rows], dtype=float)
    ax.plot(pts["hill"][0], pts["hill"][1], ".", color=COLOR_HILL, ms=3, alpha=0.5)
    ax.plot(pts["floquet"][0], pts["floquet"][1], "x", color=COLOR_FLOQUET, ms=3, alpha=0.5)
    ax.plot(sp_arr, lead["hill"], "-", color=COLOR_HILL, lw=1.5, label="Hill (leading)")
    ax.plot(sp_arr, lead["floquet"], "--", color=COLOR_FLOQUET, lw=1.5, label="Floquet (leading)")
    if idp[0]:
        ax.errorbar(idp[0], idp[1], yerr=idp[2], fmt="s", color=COLOR_IDENTIFIED, ms=4,
                    mfc="none", capsize=2, lw=0.8, label="identified (Exudyn)")
    if failed:
        ax.plot(failed, np.zeros(len(failed)), "x", color=COLOR_FAILED, ms=8, mew=2,
                label="failed speed")
    if math.isfinite(window):  # drawn only if inside the data range; never rescales the axes
        ylim = ax.get_ylim()
        ax.axhline(window, color="0.5", lw=0.8, ls=":", label=f"comparison window {window:g} 1/s")
        ax.set_ylim(ylim)
    ax.set_ylabel(r"Re $\rho$ [1/s]")
    ax.set_title("Characteristic exponents: prediction vs identification", fontsize=10)
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(fontsize=8, loc="best")

    _shade_bands(axd, _bands(v.get("unstable_bands_rpm")), label=None)
    if math.isfinite(tol_lead):
        axd.axhspan(-tol_lead, tol_lead, color="tab:green", alpha=0.15, lw=0,
                    label=f"tolerance +-{tol_lead:g} 1/s")
    axd.axhline(0.0, color="black", lw=0.8)
    axd.plot(sp_arr, delta, "o-", color="black", ms=4, lw=1.0, label="identified - Floquet")
    axd.set_xlabel("speed [rpm]")
    axd.set_ylabel(r"$\Delta$ Re $\rho_{lead}$ [1/s]")
    axd.grid(True, lw=0.4, alpha=0.5)
    axd.legend(fontsize=8, loc="best")
    return fig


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
    speed = _float(_require(h, "speed_rpm", where))
    t = _floats(_require(h, "t_s", where), "t_s", where)
    y = _floats(_require(h, "signal", where), "signal", where)
    if t.size != y.size:
        raise PlotError(f"{where}: 't_s' ({t.size}) and 'signal' ({y.size}) differ in length")
    label = str(h.get("signal_label") or "signal")
    sigma = _float(h.get("identified_exponent_1_s"))
    et = _floats(h["envelope_t_s"], "envelope_t_s", where) if h.get("envelope_t_s") is not None else None
    ev = _floats(h["envelope"], "envelope", where) if h.get("envelope") is not None else None
    if et is not None and ev is not None and et.size != ev.size:
        et = ev = None

    fig = _new_figure((8.5, 6.0))
    ax, axl = fig.subplots(2, 1, sharex=True)
    ax.plot(t, y, "-", color="tab:blue", lw=0.7, label=label)
    env_lab = "identified envelope" + (f" (sigma = {sigma:.4g} 1/s)" if math.isfinite(sigma) else "")
    if et is not None:
        ax.plot(et, ev, "-", color=COLOR_UNSTABLE, lw=1.3, label=env_lab)
        ax.plot(et, -ev, "-", color=COLOR_UNSTABLE, lw=1.3)
    ax.set_ylabel(label)
    ax.set_title(f"Time history at {_fmt(speed, '.1f')} rpm", fontsize=10)
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(fontsize=8, loc="best")

    ay = np.abs(y)
    ay = np.where(ay > 0, ay, np.nan)
    axl.plot(t, ay, "-", color="tab:blue", lw=0.6, label=f"|{label}|")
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
    axl.set_xlabel("t [s]")
    axl.set_ylabel(f"|{label}|")
    axl.grid(True, which="both", lw=0.4, alpha=0.5)
    axl.legend(fontsize=8, loc="lower left")
    return fig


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
    speed = _float(_require(s, "speed_rpm", where))
    h = _floats(_require(s, "step_s", where), "step_s", where)
    val = _floats(_require(s, "leading_real_exponent_1_s", where), "leading_real_exponent_1_s", where)
    if h.size != val.size:
        raise PlotError(f"{where}: 'step_s' ({h.size}) and 'leading_real_exponent_1_s' "
                        f"({val.size}) differ in length")
    ext = _float(s.get("extrapolated_1_s"))
    ref = _float(s.get("reference_1_s"))

    fig = _new_figure((6.5, 4.8))
    ax = fig.subplots()
    anchor = None
    for target, name, style in ((ref, "Floquet reference", "o-"), (ext, "Richardson extrapolation", "s--")):
        if not math.isfinite(target):
            continue
        err = np.abs(val - target)
        ok = np.isfinite(err) & (err > 0) & np.isfinite(h) & (h > 0)
        if ok.any():
            ax.loglog(h[ok], err[ok], style, ms=5, label=f"|rho_h - {name}|")
            if anchor is None:
                j = np.flatnonzero(ok)[np.argmin(h[ok])]
                anchor = (h[j], err[j])
    hp = h[np.isfinite(h) & (h > 0)]
    if anchor is not None and hp.size:
        hg = np.array([hp.min(), hp.max()])
        ax.loglog(hg, anchor[1] * (hg / anchor[0]) ** 2, ":", color="black", label="slope 2")
    elif hp.size:  # nothing to compare with: show the raw values
        ax.semilogx(hp, val[np.isfinite(h) & (h > 0)], "o-", label="leading Re rho")
    ax.set_xlabel("time step h [s]")
    ax.set_ylabel("error of leading Re rho [1/s]")
    sub = []
    if math.isfinite(ref):
        sub.append(f"Floquet {ref:.6g}")
    if math.isfinite(ext):
        sub.append(f"extrapolated {ext:.6g}")
    ax.set_title(f"Step convergence at {_fmt(speed, '.1f')} rpm" + (f"\n{', '.join(sub)} 1/s" if sub else ""),
                 fontsize=10)
    ax.grid(True, which="both", lw=0.4, alpha=0.5)
    ax.legend(fontsize=8, loc="best")
    return fig


# ---------------------------------------------------------------------------------------
# mesh convergence
# ---------------------------------------------------------------------------------------
def plot_convergence_table(c: Mapping[str, Any]) -> Figure:
    """Relative frequency error per mode against mesh refinement.

    Parameters
    ----------
    c : dict
        ``{"elements_per_span": [n_mesh], "relative_error": [mesh][mode]}``.

    Returns
    -------
    Figure
        One log-log axes, one line per mode (non-positive errors dropped).
    """
    where = "plot_convergence_table"
    n = _floats(_require(c, "elements_per_span", where), "elements_per_span", where)
    raw = _require(c, "relative_error", where)
    try:
        err = np.array([[_float(x) for x in row] for row in raw], dtype=float)
    except TypeError as exc:
        raise PlotError(f"{where}: key 'relative_error' must be nested [mesh][mode]") from exc
    if err.ndim != 2 or err.shape[0] != n.size:
        raise PlotError(f"{where}: key 'relative_error' has shape {err.shape}, expected ({n.size}, n_modes)")
    fig = _new_figure((6.5, 4.8))
    ax = fig.subplots()
    for k in range(err.shape[1]):
        e = np.abs(err[:, k])
        ok = np.isfinite(e) & (e > 0) & (n > 0)
        ax.plot(n[ok], e[ok], "o-", label=f"mode {k + 1}")
    if np.any(np.isfinite(err) & (err != 0)):
        ax.set_xscale("log")
        ax.set_yscale("log")
    ax.set_xlabel("elements per span")
    ax.set_ylabel("relative frequency error")
    ax.set_title("Mesh convergence", fontsize=10)
    ax.grid(True, which="both", lw=0.4, alpha=0.5)
    ax.legend(fontsize=8)
    return fig


# =======================================================================================
# campaigns (``rotorstab campaign``): appended section, owned by the campaign slice.
# Inputs are parts of the ``rotorstab.campaign/1`` results dict (comparisons.campaign.results).
# =======================================================================================
#: Colours of the multibody checks per verdict.
_CAMPAIGN_VERDICT_COLORS = {"agree": COLOR_IDENTIFIED, "disagree": COLOR_UNSTABLE, "failed": COLOR_FAILED}
#: Smallest |delta| shown on the log axis of the agreement figure (1/s): an exact match
#: would otherwise vanish from a log scale.
_CAMPAIGN_DELTA_FLOOR_1_S = 1e-9


def _campaign_value(v: Mapping[str, Any], key: str) -> float:
    return _float(_require(v, "parameters", "campaign variant").get(key))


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
    fig = _new_figure((3.2 * n + 0.8, 5.6))
    axes = np.atleast_2d(fig.subplots(2, n, sharex="col", squeeze=False))
    for j, key in enumerate(parameters):
        top, bottom = axes[0, j], axes[1, j]
        for v in variants:
            x = _campaign_value(v, key)
            for lo, hi in _bands(v.get("unstable_bands_rpm")):
                top.plot([x, x], [lo, hi], "-", color=COLOR_UNSTABLE, lw=3, alpha=0.5)
                top.plot([x, x], [lo, hi], "_", color="k", ms=10)
            bottom.plot(x, _float(v.get("max_real_exponent_peak")), "o", color=COLOR_HILL, ms=4)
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
    fig = _new_figure((max(6.0, 0.35 * len(variants) + 2.0), 4.2))
    ax = fig.subplots()
    seen: set[str] = set()
    for i, v in enumerate(variants):
        for m in v.get("mbs") or []:
            verdict = "failed" if m.get("status") != "done" else ("agree" if m.get("agree") else "disagree")
            d = abs(_float(m.get("delta_leading_1_s")))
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
    sp = _floats(_require(p, "speeds_rpm", where), "speeds_rpm", where)
    prob, lo, hi = (_floats(_require(p, k, where), k, where) for k in ("probability", "low", "high"))
    level = _float(p.get("confidence_level"))
    fig = _new_figure((7.0, 4.0))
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
    fig = _new_figure((7.0, 1.0 + 0.8 * len(rows)))
    ax = fig.subplots()
    y = np.arange(len(rows))
    h = 0.8 / len(targets)
    for k, t in enumerate(targets):
        vals = np.array([_float(r.get(t)) for r in rows])
        ax.barh(y + (k - 1) * h, np.nan_to_num(vals), height=h, label=t)
    ax.set_yticks(y, [str(_require(r, "parameter", "plot_campaign_sensitivity")) for r in rows], fontsize=8)
    ax.axvline(0.0, color="k", lw=0.6)
    ax.set_xlim(-1.05, 1.05)
    ax.set_xlabel("Spearman rank correlation")
    ax.set_title("Sensitivity of the band edges and peak growth", fontsize=10)
    ax.legend(fontsize=8)
    return fig
