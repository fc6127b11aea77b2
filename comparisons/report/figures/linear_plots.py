"""Figures of the linear periodic model: characteristic multipliers (paper Figs. 7-8), the
stability map (Fig. 6), the Campbell diagram and the mesh convergence of the frequencies.

Every ``plot_*`` function takes the JSON-able dict stored in ``results.json`` and returns a new
figure (object-oriented API, nothing shown or saved); malformed input raises
:class:`~comparisons.report.figures.style.PlotError` naming the key.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib
import numpy as np
from matplotlib import colors as mcolors
from matplotlib import ticker as mticker
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from linear_models.stability import Stability, classify
from comparisons.report.figures.style import (
    ANNOTATION_FONTSIZE,
    COLOR_FAILED,
    COLOR_UNSTABLE,
    LEGEND_FONTSIZE,
    PlotError,
    SPEED_LABEL,
    TITLE_FONTSIZE,
    as_float,
    cell_edges,
    complexes,
    floats,
    fmt,
    legend_below,
    legend_outside,
    new_figure,
    require,
    shade_bands,
    speed_bands,
    style_axes,
)

__all__ = [
    "MAP_CMAP",
    "MAP_ZOOM_LABEL",
    "MAP_ZOOM_MAX_FRACTION",
    "CAMPBELL_ORDERS",
    "CAMPBELL_HEADROOM",
    "BAND_ORIGIN_KINDS",
    "plot_multipliers",
    "plot_stability_map",
    "plot_campbell",
    "excitation_crossings",
    "plot_convergence_table",
]

#: Diverging colormap for max Re(rho); positive (unstable) values come out dark red.
MAP_CMAP = "RdBu_r"
#: Half-width (in 1/s) of the colour scale used when a map has no finite data at all.
_EMPTY_MAP_HALF_RANGE_1_S = 1.0
# ---------------------------------------------------------------------------------------
# multipliers (paper Figs. 7-8)
# ---------------------------------------------------------------------------------------
#: Half-width of the zoom window around the largest multiplier, in multiples of ||mu|max - 1|,
#: so the gap between multiplier and circle is always a visible fraction of the window.
_ZOOM_GAP_FACTOR = 4.0
#: Smallest zoom half-width: a multiplier (numerically) on the circle still gets a window.
_ZOOM_MIN_HALF_WIDTH = 1e-4


def _multiplier_verdict(word: Any, max_modulus: float) -> Stability | None:
    """The stored stability word, else the one rule of :mod:`linear_models.stability` applied
    to ``max |mu|`` (its growth per period is ``ln max|mu|``, i.e. exponent ``ln max|mu|`` over a
    period of 1); None when neither is available."""
    if word is not None:
        try:
            return Stability(word)
        except ValueError as exc:
            raise PlotError(f"plot_multipliers: key 'stability' is {word!r}, expected one of "
                            f"{', '.join(s.value for s in Stability)}") from exc
    if math.isfinite(max_modulus) and max_modulus > 0.0:
        return classify(math.log(max_modulus), 1.0)
    return None


def plot_multipliers(stab: Mapping[str, Any]) -> Figure:
    """Characteristic (Floquet) multipliers in the complex plane with the unit circle.

    Parameters
    ----------
    stab : dict
        ``{"speed_rpm": float, "multipliers": [[re, im], ...], "method": str (optional),
        "max_multiplier_modulus": float (optional, computed if absent),
        "stability": "stable" | "marginal" | "unstable" (optional, else decided from
        max |mu| by :func:`linear_models.stability.classify`)}``.

    Returns
    -------
    Figure
        Two axes: ``axes[0]`` the full complex plane (equal aspect, unit circle in red as in
        the paper), ``axes[1]`` a zoom on the unit circle around the largest multiplier.
    """
    where = "plot_multipliers"
    speed = as_float(require(stab, "speed_rpm", where))
    mu = complexes(require(stab, "multipliers", where), "multipliers", where)
    method = str(stab.get("method") or "")
    mod = np.abs(mu)
    finite = np.isfinite(mod)
    mmax = as_float(stab.get("max_multiplier_modulus"))
    if not math.isfinite(mmax):
        mmax = float(np.max(mod[finite])) if finite.any() else math.nan
    verdict = _multiplier_verdict(stab.get("stability"), mmax)

    fig = new_figure((10.0, 4.8))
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
        style_axes(a, xlabel=r"Re $\mu$", ylabel=r"Im $\mu$")

    r = max(1.05, float(np.max(mod[finite])) * 1.05 if finite.any() else 1.05)
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_aspect("equal", adjustable="box")
    legend_below(ax)
    state = "" if verdict is None else f" ({verdict.upper() if verdict.is_unstable else verdict.value})"
    head = f"{method[:1].upper()}{method[1:]} multipliers" if method else "Multipliers"
    ax.set_title(f"{head} at {fmt(speed, '.1f')} rpm\nmax |\u03bc| = {fmt(mmax, '.6f')}{state}",
                 fontsize=TITLE_FONTSIZE)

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
        # in the corner: the window is centred between multiplier and circle, so text there
        # covers neither
        axz.text(0.03, 0.97, f"|\u03bc| = {abs(zc):.7f}\n|\u03bc| \u2212 1 = {abs(zc) - 1.0:+.2e}",
                 transform=axz.transAxes, va="top", ha="left", fontsize=LEGEND_FONTSIZE,
                 bbox={"boxstyle": "round,pad=0.3", "fc": "white", "ec": "0.7", "alpha": 0.9})
    for axis in (axz.xaxis, axz.yaxis):  # zoom ticks are long decimals: few of them
        axis.set_major_locator(mticker.MaxNLocator(4))
    axz.set_aspect("equal", adjustable="box")
    axz.set_title("zoom on the largest multiplier", fontsize=TITLE_FONTSIZE)
    return fig


# ---------------------------------------------------------------------------------------
# stability map (paper Fig. 6)
# ---------------------------------------------------------------------------------------
def _damping_label(z: float) -> str:
    """Damping ratio (fraction) shown in percent, as in the paper (D = 0.5, 2, 5 %)."""
    return f"D = {fmt(100.0 * z, '.3g')} %"


def _map_norm(data: np.ndarray) -> mcolors.TwoSlopeNorm:
    """Diverging colour scale centred at 0 over the finite values of ``data``."""
    fin = data[np.isfinite(data)]
    lo = float(fin.min()) if fin.size else -_EMPTY_MAP_HALF_RANGE_1_S
    hi = float(fin.max()) if fin.size else _EMPTY_MAP_HALF_RANGE_1_S
    span = max(abs(lo), abs(hi), 1e-12)
    return mcolors.TwoSlopeNorm(vcenter=0.0, vmin=min(lo, -1e-6 * span), vmax=max(hi, 1e-6 * span))


def _outline_map_bands(ax, per_a: Any, row_of: Sequence[int], speeds_sorted: np.ndarray,
                       x_edges: np.ndarray) -> None:
    """Black outline around each unstable band, on the row of its asymmetry factor."""
    if not isinstance(per_a, Sequence):
        return
    for a_idx, row in enumerate(row_of):
        if a_idx >= len(per_a):
            continue
        for blo, bhi in speed_bands(per_a[a_idx]):
            w = max(bhi - blo, 0.0)
            if w == 0.0:  # single point: one cell wide
                j = int(np.argmin(np.abs(speeds_sorted - blo)))
                blo, w = x_edges[j], x_edges[j + 1] - x_edges[j]
            ax.add_patch(Rectangle((blo, row - 0.5), w, 1.0, fill=False, edgecolor="black",
                                   lw=1.4, zorder=3))


def _hatch_failed(ax, bad: np.ndarray, x_edges: np.ndarray) -> int:
    """Grey hatched cell under every failed (NaN) map point (row index = y position); returns
    their number. The axes face stays white so only failed cells are grey."""
    ax.set_facecolor("white")
    for row, s_idx in zip(*np.nonzero(bad)):
        ax.add_patch(Rectangle((x_edges[s_idx], row - 0.5), x_edges[s_idx + 1] - x_edges[s_idx], 1.0,
                               facecolor=COLOR_FAILED, edgecolor="0.3", hatch="xx", lw=0, zorder=0.5))
    return int(bad.sum())


def _map_arrays(m: Mapping[str, Any], where: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Speeds [S], damping ratios [D], factors [A] and max Re rho [D, A, S] of a map dict."""
    speeds = floats(require(m, "speeds_rpm", where), "speeds_rpm", where)
    damping = floats(require(m, "damping_ratios", where), "damping_ratios", where)
    factors = floats(require(m, "asymmetry_factors", where), "asymmetry_factors", where)
    raw = require(m, "max_real_exponent", where)
    n_s, n_d, n_a = speeds.size, damping.size, factors.size
    if n_s == 0 or n_d == 0 or n_a == 0:
        raise PlotError(f"{where}: speeds_rpm, damping_ratios and asymmetry_factors must be non-empty")
    try:
        data = np.array([[[as_float(x) for x in row] for row in plane] for plane in raw], dtype=float)
    except (TypeError, ValueError) as exc:  # not nested, or ragged (numpy: inhomogeneous shape)
        raise PlotError(f"{where}: key 'max_real_exponent' must be nested [D][A][S]") from exc
    if data.shape != (n_d, n_a, n_s):
        raise PlotError(f"{where}: key 'max_real_exponent' has shape {data.shape}, "
                        f"expected (D, A, S) = {(n_d, n_a, n_s)}")
    return speeds, damping, factors, data


def plot_stability_map(m: Mapping[str, Any], *, zoom: bool = True) -> Figure:
    """Stability map: max Re(rho) over speed, one row per asymmetry factor f_dJ, one panel per
    damping ratio.

    Parameters
    ----------
    m : dict
        ``{"speeds_rpm": [S], "damping_ratios": [D] (fractions, shown in %),
        "asymmetry_factors": [A] (f_dJ), "max_real_exponent": [D][A][S] in 1/s
        (NaN/None = failed point), "unstable_bands_rpm": [D][A] -> [[lo, hi], ...]
        (optional)}``.
    zoom : bool
        Add a second row of the same panels zoomed on the unstable bands when they are
        narrow (see :data:`MAP_ZOOM_MAX_FRACTION`); those axes are labelled
        :data:`MAP_ZOOM_LABEL`.

    Returns
    -------
    Figure
        ``D`` map panels (``axes[:D]``, in the order of ``damping_ratios``), then ``D`` zoom
        panels if any, all sharing one diverging colour scale centred at 0 (``axes[-1]`` is
        the colour bar). Each factor
        is one row of equal height at y = 0, 1, ... (ascending f_dJ), its tick labelled with
        the factor itself: the factors are a handful of chosen values, not a continuum, so
        drawing them at log10 positions gave rows of unequal, clipped heights. Positive
        (unstable) values are dark red, unstable bands are outlined in black, failed points
        are grey and hatched.
    """
    where = "plot_stability_map"
    speeds, damping, factors, data = _map_arrays(m, where)
    n_d, n_a = damping.size, factors.size
    bands_all = m.get("unstable_bands_rpm")

    s_order = np.argsort(speeds)
    a_order = np.argsort(factors, kind="stable")
    row_of = np.empty(n_a, dtype=int)
    row_of[a_order] = np.arange(n_a)
    x_edges = cell_edges(speeds[s_order])
    y_edges = np.arange(n_a + 1) - 0.5
    norm = _map_norm(data)
    # failed points are transparent so the hatched grey patches underneath show through
    cmap = matplotlib.colormaps[MAP_CMAP].with_extremes(bad=(0.0, 0.0, 0.0, 0.0))

    window = _map_zoom_window(bands_all, x_edges) if zoom else None
    n_rows = 2 if window is not None else 1
    fig = new_figure((4.2 * n_d + 1.2, n_rows * (1.6 + 0.55 * max(n_a, 3))))
    grid = fig.subplots(n_rows, n_d, sharey=True, squeeze=False)
    mesh = None
    for r, row_axes in enumerate(grid):
        for i, ax in enumerate(row_axes):
            z = data[i][np.ix_(a_order, s_order)]
            mesh = ax.pcolormesh(x_edges, y_edges, np.ma.masked_invalid(z), cmap=cmap, norm=norm,
                                 shading="flat", zorder=1)
            if isinstance(bands_all, Sequence) and i < len(bands_all):
                _outline_map_bands(ax, bands_all[i], row_of, speeds[s_order], x_edges)
            n_bad = _hatch_failed(ax, ~np.isfinite(z), x_edges)
            title = _damping_label(damping[i]) + (f" ({n_bad} failed)" if n_bad else "")
            if r == 1:
                title += ", zoom on the unstable bands"
                ax.set_label(MAP_ZOOM_LABEL)
            style_axes(ax, xlabel=SPEED_LABEL, title=title)
            ax.grid(False)
            ax.set_xlim(*(window if r == 1 else (x_edges[0], x_edges[-1])))
            ax.set_ylim(y_edges[0], y_edges[-1])
            ax.set_yticks(np.arange(n_a), [f"{f:g}" for f in factors[a_order]])
        row_axes[0].set_ylabel(r"inertia asymmetry factor $f_{dJ}$")
    cb = fig.colorbar(mesh, ax=list(grid.ravel()), shrink=0.9)
    cb.set_label(r"max Re $\rho$ [1/s]")
    cb.ax.axhline(0.0, color="black", lw=1.0)
    return fig


#: Axes label of the zoomed map panels (``fig.axes`` order: full panels, zoom panels, colour bar).
MAP_ZOOM_LABEL = "zoom"
#: The map gets a zoom row when all unstable bands (with margin) span less than this
#: fraction of the speed range: a 15 rpm band in a 2200 rpm sweep is a 3-pixel sliver.
MAP_ZOOM_MAX_FRACTION = 0.3
#: Margin of the zoom window on each side: this many map cells, or this fraction of the
#: bands' span, whichever is larger.
_MAP_ZOOM_PAD_CELLS = 4
_MAP_ZOOM_PAD_FRACTION = 0.25


def _map_zoom_window(bands_all: Any, x_edges: np.ndarray) -> tuple[float, float] | None:
    """Speed window around every unstable band of the map, or None if no zoom is needed."""
    ends = [x for per_a in (bands_all if isinstance(bands_all, Sequence) else [])
            if isinstance(per_a, Sequence)
            for cell in per_a for b in speed_bands(cell) for x in b]
    if not ends:
        return None
    lo, hi = min(ends), max(ends)
    cell = float(np.median(np.diff(x_edges)))
    pad = max(_MAP_ZOOM_PAD_CELLS * cell, _MAP_ZOOM_PAD_FRACTION * (hi - lo))
    lo, hi = max(lo - pad, x_edges[0]), min(hi + pad, x_edges[-1])
    if hi - lo >= MAP_ZOOM_MAX_FRACTION * (x_edges[-1] - x_edges[0]):
        return None
    return lo, hi


# ---------------------------------------------------------------------------------------
# Campbell diagram
# ---------------------------------------------------------------------------------------
_CRIT_STYLE = {
    "forward_1x": ("^", 1.0),
    "backward_1x": ("v", 1.0),
    "forward_2x": ("s", 2.0),
    "backward_2x": ("D", 2.0),
}
#: Legend text of the critical-speed markers.
_CRIT_LABEL = {
    "forward_1x": "1\u00d7 forward critical",
    "backward_1x": "1\u00d7 backward critical",
    "forward_2x": "2\u00d7 forward critical",
    "backward_2x": "2\u00d7 backward critical",
}
#: Excitation orders drawn as lines (the two-blade rotor excites at 1x and 2x running speed).
CAMPBELL_ORDERS = (1, 2)
#: Default view: up to this multiple of the highest 1x/2x crossing frequency, so the
#: crossings sit in the lower ~3/4 of the axes with the whirl curves around them in view.
CAMPBELL_HEADROOM = 1.35
#: A critical speed this close to a labelled band-origin crossing (fraction of the speed
#: axis, about a marker's width) gets no second rpm label.
_CRIT_LABEL_MERGE_FRACTION = 0.01
#: Kinds of band origin (``linear_models.band_origin``'s vocabulary).
BAND_ORIGIN_KINDS = ("forward-critical", "backward-critical", "sum-combination",
                     "difference-combination", "unexplained")


def _campbell_curves(c: Mapping[str, Any], n_speeds: int, where: str) -> list[tuple[int, str, np.ndarray]]:
    """``[(mode index 0-based, "forward" | "backward", freq_hz[S]), ...]`` from the dict."""
    out = []
    for name, whirl in (("forward_hz", "forward"), ("backward_hz", "backward")):
        curves = require(c, name, where)
        if not isinstance(curves, Sequence) or isinstance(curves, (str, bytes)):
            raise PlotError(f"{where}: key {name!r} must be a list [mode][S]")
        for k, curve in enumerate(curves):
            y = floats(curve, name, where)
            if y.size != n_speeds:
                raise PlotError(f"{where}: key {name!r} mode {k} has {y.size} values, "
                                f"expected {n_speeds}")
            out.append((k, whirl, y))
    return out


def excitation_crossings(speeds_rpm: np.ndarray, curves: Sequence[tuple[int, str, np.ndarray]],
                         orders: Sequence[int] = CAMPBELL_ORDERS) -> list[tuple[float, float]]:
    """Where the ``order x`` excitation lines cross the whirl curves inside the speed range.

    A crossing is a sign change of ``f(s) - order * s / 60`` between two neighbouring speeds,
    located by linear interpolation. Returns ``[(speed_rpm, freq_hz), ...]``.
    """
    s = np.asarray(speeds_rpm, dtype=float)
    order_idx = np.argsort(s)
    s = s[order_idx]
    out = []
    for _, _, y in curves:
        y = np.asarray(y, dtype=float)[order_idx]
        for k in orders:
            g = y - k * s / 60.0
            ok = np.isfinite(g[:-1]) & np.isfinite(g[1:])
            for j in np.flatnonzero(ok & (np.sign(g[:-1]) * np.sign(g[1:]) <= 0) & (g[:-1] != g[1:])):
                x = s[j] - g[j] * (s[j + 1] - s[j]) / (g[j + 1] - g[j])
                out.append((float(x), k * float(x) / 60.0))
    return out


def _campbell_top_hz(crossings_hz: Sequence[float], curves: Sequence[tuple[int, str, np.ndarray]],
                     s_hi: float, full_range: bool) -> float:
    """Upper frequency limit: all modes (``full_range``) or the crossings that matter."""
    finite = [y[np.isfinite(y)] for _, _, y in curves]
    f_all = max((float(v.max()) for v in finite if v.size), default=0.0)
    full = 1.05 * max(f_all, max(CAMPBELL_ORDERS) * s_hi / 60.0)
    if full_range:
        return full
    if crossings_hz:
        return min(full, CAMPBELL_HEADROOM * max(crossings_hz))
    # no crossing in range: the excitation lines and the lowest mode (which lies above them)
    f_low = min((float(v.min()) for v in finite if v.size), default=0.0)
    return min(full, 1.1 * max(f_low, max(CAMPBELL_ORDERS) * s_hi / 60.0))


def _band_origins(seq: Any, where: str) -> list[dict[str, Any]]:
    """Validated band origins (``BandOrigin.to_dict()``'s format); a malformed entry raises :class:`PlotError`."""
    if seq is None:
        return []
    if not isinstance(seq, Sequence) or isinstance(seq, (str, bytes)):
        raise PlotError(f"{where}: 'band_origins' must be a list of dicts")
    out = []
    for i, o in enumerate(seq):
        at = f"{where}: band_origins[{i}]"
        band = speed_bands([require(o, "band_rpm", at)])
        if not band:
            raise PlotError(f"{at}: 'band_rpm' must be [lo, hi] in rpm, got {o['band_rpm']!r}")
        kind = require(o, "kind", at)
        if kind not in BAND_ORIGIN_KINDS:
            raise PlotError(f"{at}: 'kind' is {kind!r}, expected one of {', '.join(BAND_ORIGIN_KINDS)}")
        modes = o.get("modes") or []
        if not isinstance(modes, Sequence) or isinstance(modes, (str, bytes)):
            raise PlotError(f"{at}: 'modes' must be a list of 1-based mode numbers, got {modes!r}")
        out.append({"band": band[0], "kind": kind, "modes": [int(k) for k in modes],
                    "order": as_float(o.get("order")), "crossing_rpm": as_float(o.get("crossing_rpm"))})
    return out


def _origin_label(o: Mapping[str, Any]) -> str:
    modes = o["modes"]
    joiner = {"sum-combination": "+", "difference-combination": "\u2212"}.get(o["kind"], ", ")
    text = o["kind"]
    if modes:
        text += f", mode{'s' if len(modes) > 1 else ''} {joiner.join(str(k) for k in modes)}"
    if math.isfinite(o["order"]):
        text += f", {o['order']:g}\u00d7"
    if math.isfinite(o["crossing_rpm"]):
        text += f"\n{o['crossing_rpm']:.0f} rpm"
    return text


def _origin_point_hz(o: Mapping[str, Any], speeds: np.ndarray,
                     curves: Sequence[tuple[int, str, np.ndarray]]) -> float:
    """Frequency of a critical-speed crossing: the named whirl curve at ``crossing_rpm``
    (independent of how ``order`` is counted), else ``order * rpm / 60``; NaN for others."""
    x = o["crossing_rpm"]
    if not math.isfinite(x) or o["kind"] not in ("forward-critical", "backward-critical"):
        return math.nan
    whirl = o["kind"].split("-")[0]
    s_order = np.argsort(speeds)
    for k, w, y in curves:
        if o["modes"] and k == o["modes"][0] - 1 and w == whirl:
            ys = y[s_order]
            ok = np.isfinite(ys)
            if ok.sum() >= 2:
                return float(np.interp(x, speeds[s_order][ok], ys[ok]))
    return o["order"] * x / 60.0 if math.isfinite(o["order"]) else math.nan


def _mark_band_origins(ax, origins: Sequence[Mapping[str, Any]], speeds: np.ndarray,
                       curves: Sequence[tuple[int, str, np.ndarray]], top_hz: float) -> None:
    """Shade each band on the speed axis and mark (star) the crossing that explains it."""
    shade_bands(ax, [o["band"] for o in origins], label="unstable band")
    for o in origins:
        x = o["crossing_rpm"]
        if not math.isfinite(x):
            x = 0.5 * sum(o["band"])  # unexplained: label the band itself
        f = _origin_point_hz(o, speeds, curves)
        if math.isfinite(f):
            ax.plot([x], [f], "*", color=COLOR_UNSTABLE, mec="black", ms=14, zorder=5)
            xy, xytext = (x, f), (12, 18)
        else:
            if math.isfinite(o["crossing_rpm"]):
                ax.axvline(x, color=COLOR_UNSTABLE, ls="--", lw=1.0, zorder=2)
            xy, xytext = (x, 0.9 * top_hz), (6, 0)
        ax.annotate(_origin_label(o), xy, xytext=xytext, textcoords="offset points",
                    fontsize=ANNOTATION_FONTSIZE + 1, color="darkred", zorder=6,
                    bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "darkred", "alpha": 0.9},
                    arrowprops={"arrowstyle": "-", "color": "darkred", "lw": 0.8})


def _critical_points(crit: Any) -> list[tuple[int, str, float, float]]:
    """``[(mode index 0-based, style key, speed_rpm, freq_hz)]`` from ``critical_speeds_rpm``;
    the frequency is on the excitation line crossed (order * rpm / 60)."""
    out = []
    for k, entry in enumerate(crit if isinstance(crit, Sequence) else []):
        if not isinstance(entry, Mapping):
            continue
        for key, (_, order) in _CRIT_STYLE.items():
            for r in (as_float(x) for x in (entry.get(key) or [])):
                if math.isfinite(r):
                    out.append((k, key, r, order * r / 60.0))
    return out


def _mark_critical_speeds(ax, points: Sequence[tuple[int, str, float, float]],
                          colour_of: Sequence[str], labelled_rpm: Sequence[float] = ()) -> None:
    """Critical-speed markers (one legend entry per kind) annotated with their rpm, except
    where a band-origin label already gives it (``labelled_rpm``, within a marker's width)."""
    used: set[str] = set()
    x0, x1 = ax.get_xlim()
    near = _CRIT_LABEL_MERGE_FRACTION * abs(x1 - x0)
    for k, key, r, f in points:
        ax.plot([r], [f], _CRIT_STYLE[key][0], color=colour_of[k % len(colour_of)], mec="black",
                ms=7, zorder=4, label=None if key in used else _CRIT_LABEL[key])
        used.add(key)
        if any(abs(r - x) < near for x in labelled_rpm):
            continue
        ax.annotate(f"{r:.0f} rpm", (r, f), xytext=(5, -12 if "backward" in key else 5),
                    textcoords="offset points", fontsize=ANNOTATION_FONTSIZE,
                    bbox={"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.7})


def plot_campbell(c: Mapping[str, Any], *, full_range: bool = False,
                  band_origins: Sequence[Mapping[str, Any]] | None = None) -> Figure:
    """Campbell diagram: whirl frequencies over speed with 1x and 2x excitation lines.

    Parameters
    ----------
    c : dict
        ``{"speeds_rpm": [S], "forward_hz": [mode][S], "backward_hz": [mode][S],
        "critical_speeds_rpm": [{"forward_1x": [rpm...], "backward_1x": [...],
        "forward_2x": [...], "backward_2x": [...]} per mode] (optional),
        "band_origins": [...] (optional, used when the keyword is not given)}``.
    full_range : bool
        Show every mode (up to the highest frequency). By default the frequency axis ends
        :data:`CAMPBELL_HEADROOM` times above the highest crossing of the 1x/2x lines with a
        whirl curve inside the speed range, where the crossings that matter are readable;
        modes above are left out and counted in the title.
    band_origins : list of dict, optional
        ``BandOrigin.to_dict()``'s format ``{"band_rpm": [lo, hi], "kind": one of BAND_ORIGIN_KINDS,
        "modes": [1-based], "order": k, "crossing_rpm": x, ...}``. Each band is shaded on
        the speed axis; the crossing that explains it is starred (critical kinds, on the
        named whirl curve at ``crossing_rpm``) or drawn as a dashed line (combinations),
        and labelled with kind, mode(s), order and rpm.

    Returns
    -------
    Figure
        One axes (``axes[0]``): forward whirl solid, backward whirl dashed (one colour per
        mode), the 1x line black solid and 2x black dotted, critical speeds marked on the
        line they cross (frequency = order * rpm / 60) and annotated with their rpm; legend
        outside the axes.
    """
    where = "plot_campbell"
    speeds = floats(require(c, "speeds_rpm", where), "speeds_rpm", where)
    if speeds.size == 0 or not np.isfinite(speeds).any():
        raise PlotError(f"{where}: key 'speeds_rpm' must hold at least one finite speed")
    curves = _campbell_curves(c, speeds.size, where)
    origins = _band_origins(band_origins if band_origins is not None else c.get("band_origins"), where)
    s_lo, s_hi = float(np.nanmin(speeds)), float(np.nanmax(speeds))

    fig = new_figure((8.5, 5.0))
    ax = fig.subplots()
    colour_of = [f"C{k}" for k in range(10)]
    crit = _critical_points(c.get("critical_speeds_rpm"))
    cross_hz = [f for _, f in excitation_crossings(speeds, curves)] + [p[3] for p in crit]
    cross_hz += [f for f in (_origin_point_hz(o, speeds, curves) for o in origins) if math.isfinite(f)]
    top = _campbell_top_hz(cross_hz, curves, s_hi, full_range)

    shown: set[int] = set()
    for k, whirl, y in curves:
        if not (np.isfinite(y).any() and float(np.nanmin(y)) < top):
            continue
        ax.plot(speeds, y, "-" if whirl == "forward" else "--", color=colour_of[k % 10], lw=1.6,
                label=None if k in shown else f"mode {k + 1}")
        shown.add(k)
    hidden = {k for k, _, _ in curves} - shown
    s_line = np.array([0.0, s_hi])
    ax.plot(s_line, s_line / 60.0, "-", color="black", lw=0.9, label="1\u00d7 running speed")
    ax.plot(s_line, 2.0 * s_line / 60.0, ":", color="black", lw=1.1, label="2\u00d7 running speed")
    ax.plot([], [], "-", color="0.5", label="forward whirl")
    ax.plot([], [], "--", color="0.5", label="backward whirl")
    ax.set_xlim(s_lo, s_hi)
    _mark_critical_speeds(ax, crit, colour_of, [o["crossing_rpm"] for o in origins])
    _mark_band_origins(ax, origins, speeds, curves, top)
    ax.set_ylim(0.0, top)
    title = "Campbell diagram"
    if hidden:
        title += (f"\n({len(hidden)} higher mode{'s' if len(hidden) > 1 else ''} above "
                  f"{top:.0f} Hz not shown)")
    style_axes(ax, xlabel=SPEED_LABEL, ylabel="whirl frequency [Hz]", title=title)
    legend_outside(ax)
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
    n = floats(require(c, "elements_per_span", where), "elements_per_span", where)
    raw = require(c, "relative_error", where)
    try:
        err = np.array([[as_float(x) for x in row] for row in raw], dtype=float)
    except TypeError as exc:
        raise PlotError(f"{where}: key 'relative_error' must be nested [mesh][mode]") from exc
    if err.ndim != 2 or err.shape[0] != n.size:
        raise PlotError(f"{where}: key 'relative_error' has shape {err.shape}, expected ({n.size}, n_modes)")
    fig = new_figure((6.5, 4.8))
    ax = fig.subplots()
    for k in range(err.shape[1]):
        e = np.abs(err[:, k])
        ok = np.isfinite(e) & (e > 0) & (n > 0)
        ax.plot(n[ok], e[ok], "o-", label=f"mode {k + 1}")
    if np.any(np.isfinite(err) & (err != 0)):
        ax.set_xscale("log")
        ax.set_yscale("log")
    style_axes(ax, xlabel="elements per span", ylabel="relative frequency error [-]",
                title="Mesh convergence", log_grid=True)
    legend_outside(ax)
    return fig


def _cost_lines(ax, n: np.ndarray, cost: Any, key: str, where: str) -> None:
    """One line per command of ``cost`` ({command: [one CPU time per mesh]}) against ``n``."""
    if not isinstance(cost, Mapping) or not cost:
        raise PlotError(f"{where}: key {key!r} must map command names to one time per mesh")
    for name, vals in cost.items():
        v = floats(vals, f"{key}.{name}", where)
        if v.size != n.size:
            raise PlotError(f"{where}: key '{key}.{name}' has {v.size} values for {n.size} meshes")
        ax.plot(n, v, "o-", label=str(name))
    ax.set_xscale("log", base=2)
    ax.set_ylim(bottom=0.0)


def plot_mesh_cost(c: Mapping[str, Any]) -> Figure:
    """CPU time of the commands against the mesh (``benchmarks/bench_mesh.py``).

    Parameters
    ----------
    c : dict
        ``{"elements_per_span": [n_mesh], "cpu_s": {command: [n_mesh]}}``, optionally with
        ``"multibody": {"elements_per_span": [k], "cpu_s": {command: [k]}}`` (``validate``:
        minutes, not seconds, so on a second axes).

    Returns
    -------
    Figure
        One log-x axes, one line per command; two side by side with ``multibody``.
    """
    where = "plot_mesh_cost"
    n = floats(require(c, "elements_per_span", where), "elements_per_span", where)
    mb = c.get("multibody")
    fig = new_figure((11.0, 4.2) if mb is not None else (6.5, 4.2))
    axes = fig.subplots(1, 2 if mb is not None else 1, squeeze=False)[0]
    _cost_lines(axes[0], n, require(c, "cpu_s", where), "cpu_s", where)
    style_axes(axes[0], xlabel="elements per span", ylabel="CPU time [s]", title="Cost against the mesh")
    legend_outside(axes[0])
    if mb is not None:
        if not isinstance(mb, Mapping):
            raise PlotError(f"{where}: key 'multibody' must be a dict with elements_per_span and cpu_s")
        nm = floats(require(mb, "elements_per_span", f"{where}.multibody"), "multibody.elements_per_span", where)
        _cost_lines(axes[1], nm, require(mb, "cpu_s", f"{where}.multibody"), "multibody.cpu_s", where)
        style_axes(axes[1], xlabel="elements per span", ylabel="CPU time [s]",
                   title="validate --sweep-only (42 speeds)")
        legend_outside(axes[1])
    return fig
