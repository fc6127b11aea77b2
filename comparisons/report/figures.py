"""Figures for the validation report, built from plain JSON-able result dicts.

Every public ``plot_*`` function takes exactly the dict produced by the ``to_dict()`` of a
result object (the same data stored in ``results.json``), so that ``rotorstab report DIR``
can rebuild every figure without recomputing anything. Complex numbers are ``[re, im]``
lists; ``None`` and NaN are accepted wherever a float is expected and mean "failed / not
available".

Each function returns a new :class:`matplotlib.figure.Figure` built with the
object-oriented API (``Figure()`` + ``FigureCanvasAgg``): no pyplot global state, nothing
is shown, nothing is saved. Saving is the job of :mod:`comparisons.report.html`.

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
from matplotlib import ticker as mticker
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from linear_models.stability import Stability, classify

__all__ = [
    "PlotError",
    "plot_multipliers",
    "plot_stability_map",
    "plot_campbell",
    "excitation_crossings",
    "plot_exponents_vs_speed",
    "plot_time_history",
    "plot_step_convergence",
    "plot_mutations",
    "speed_bands",
    "plot_convergence_table",
    "plot_campaign_parameter_effects",
    "plot_campaign_mbs_agreement",
    "plot_instability_probability",
    "plot_campaign_sensitivity",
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


def speed_bands(seq: Any) -> list[tuple[float, float]]:
    """Finite ``(lo, hi)`` speed bands (sorted ends) from a stored ``[[lo, hi], ...]`` list.

    Malformed entries are ignored: a figure or report line drawn from stored JSON shows the
    bands it can read (the results schema check is where a malformed file is rejected).
    """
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


# ---------------------------------------------------------------------------------------
# shared axes styling (every figure uses these, so new plots look like the old ones)
# ---------------------------------------------------------------------------------------
#: Font size of titles, legends and annotations.
TITLE_FONTSIZE = 10
LEGEND_FONTSIZE = 8
ANNOTATION_FONTSIZE = 7
#: Axis label of every speed axis.
SPEED_LABEL = "speed [rpm]"


def _style_axes(ax, *, xlabel: str | None = None, ylabel: str | None = None,
                title: str | None = None, log_grid: bool = False) -> None:
    """Labels (with units), title and a light grid; ``log_grid`` adds the minor grid."""
    if xlabel is not None:
        ax.set_xlabel(xlabel)
    if ylabel is not None:
        ax.set_ylabel(ylabel)
    if title is not None:
        ax.set_title(title, fontsize=TITLE_FONTSIZE)
    ax.grid(True, which="both" if log_grid else "major", lw=0.4, alpha=0.5)


def _legend_outside(ax, **kw: Any) -> None:
    """Legend to the right of the axes, so it never covers data (constrained layout makes room)."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0,
                  fontsize=LEGEND_FONTSIZE, **kw)


def _legend_below(ax, ncol: int = 3) -> None:
    """Legend under the axes (for square, equal-aspect panels where the side is taken)."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=ncol,
                  fontsize=LEGEND_FONTSIZE, borderaxespad=0.0)


def _readable_log_ticks(axis, values: np.ndarray) -> None:
    """Label a log axis at the given data values only (e.g. the time steps used).

    matplotlib labels minor ticks when the range spans less than a decade or two, which
    gives overlapping ``3x10^-5 4x10^-5`` labels; ticks at the data values are what a
    reader wants to read off.
    """
    v = np.unique(values[np.isfinite(values) & (values > 0)])
    if v.size == 0:
        return
    axis.set_major_locator(mticker.FixedLocator(v))
    axis.set_major_formatter(mticker.FixedFormatter([f"{x:.3g}" if 1e-3 <= x < 1e4 else f"{x:.2e}"
                                                     for x in v]))
    axis.set_minor_formatter(mticker.NullFormatter())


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
    speed = _float(_require(stab, "speed_rpm", where))
    mu = _complex(_require(stab, "multipliers", where), "multipliers", where)
    method = str(stab.get("method") or "")
    mod = np.abs(mu)
    finite = np.isfinite(mod)
    mmax = _float(stab.get("max_multiplier_modulus"))
    if not math.isfinite(mmax):
        mmax = float(np.max(mod[finite])) if finite.any() else math.nan
    verdict = _multiplier_verdict(stab.get("stability"), mmax)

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
        _style_axes(a, xlabel=r"Re $\mu$", ylabel=r"Im $\mu$")

    r = max(1.05, float(np.max(mod[finite])) * 1.05 if finite.any() else 1.05)
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_aspect("equal", adjustable="box")
    _legend_below(ax)
    state = "" if verdict is None else f" ({verdict.upper() if verdict.is_unstable else verdict.value})"
    head = f"{method[:1].upper()}{method[1:]} multipliers" if method else "Multipliers"
    ax.set_title(f"{head} at {_fmt(speed, '.1f')} rpm\nmax |\u03bc| = {_fmt(mmax, '.6f')}{state}",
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
    return f"D = {_fmt(100.0 * z, '.3g')} %"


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
    speeds = _floats(_require(m, "speeds_rpm", where), "speeds_rpm", where)
    damping = _floats(_require(m, "damping_ratios", where), "damping_ratios", where)
    factors = _floats(_require(m, "asymmetry_factors", where), "asymmetry_factors", where)
    raw = _require(m, "max_real_exponent", where)
    n_s, n_d, n_a = speeds.size, damping.size, factors.size
    if n_s == 0 or n_d == 0 or n_a == 0:
        raise PlotError(f"{where}: speeds_rpm, damping_ratios and asymmetry_factors must be non-empty")
    try:
        data = np.array([[[_float(x) for x in row] for row in plane] for plane in raw], dtype=float)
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
    x_edges = _cell_edges(speeds[s_order])
    y_edges = np.arange(n_a + 1) - 0.5
    norm = _map_norm(data)
    # failed points are transparent so the hatched grey patches underneath show through
    cmap = matplotlib.colormaps[MAP_CMAP].with_extremes(bad=(0.0, 0.0, 0.0, 0.0))

    window = _map_zoom_window(bands_all, x_edges) if zoom else None
    n_rows = 2 if window is not None else 1
    fig = _new_figure((4.2 * n_d + 1.2, n_rows * (1.6 + 0.55 * max(n_a, 3))))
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
            _style_axes(ax, xlabel=SPEED_LABEL, title=title)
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
        curves = _require(c, name, where)
        if not isinstance(curves, Sequence) or isinstance(curves, (str, bytes)):
            raise PlotError(f"{where}: key {name!r} must be a list [mode][S]")
        for k, curve in enumerate(curves):
            y = _floats(curve, name, where)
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
        band = speed_bands([_require(o, "band_rpm", at)])
        if not band:
            raise PlotError(f"{at}: 'band_rpm' must be [lo, hi] in rpm, got {o['band_rpm']!r}")
        kind = _require(o, "kind", at)
        if kind not in BAND_ORIGIN_KINDS:
            raise PlotError(f"{at}: 'kind' is {kind!r}, expected one of {', '.join(BAND_ORIGIN_KINDS)}")
        modes = o.get("modes") or []
        if not isinstance(modes, Sequence) or isinstance(modes, (str, bytes)):
            raise PlotError(f"{at}: 'modes' must be a list of 1-based mode numbers, got {modes!r}")
        out.append({"band": band[0], "kind": kind, "modes": [int(k) for k in modes],
                    "order": _float(o.get("order")), "crossing_rpm": _float(o.get("crossing_rpm"))})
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
    _shade_bands(ax, [o["band"] for o in origins], label="unstable band")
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
            for r in (_float(x) for x in (entry.get(key) or [])):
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
    speeds = _floats(_require(c, "speeds_rpm", where), "speeds_rpm", where)
    if speeds.size == 0 or not np.isfinite(speeds).any():
        raise PlotError(f"{where}: key 'speeds_rpm' must hold at least one finite speed")
    curves = _campbell_curves(c, speeds.size, where)
    origins = _band_origins(band_origins if band_origins is not None else c.get("band_origins"), where)
    s_lo, s_hi = float(np.nanmin(speeds)), float(np.nanmax(speeds))

    fig = _new_figure((8.5, 5.0))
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
    _style_axes(ax, xlabel=SPEED_LABEL, ylabel="whirl frequency [Hz]", title=title)
    _legend_outside(ax)
    return fig


# ---------------------------------------------------------------------------------------
# exponents over speed (validation)
# ---------------------------------------------------------------------------------------
def _exponents(block: Mapping[str, Any], where: str) -> np.ndarray:
    """The exponent list of a per-speed block (the results schema's one name)."""
    return _complex(block.get("exponents_1_s"), "exponents_1_s", where)


def _leading(block: Any) -> float:
    if not isinstance(block, Mapping):
        return math.nan
    v = _float(block.get("max_real_exponent"))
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
    series = _exponent_series(rows, where)
    bands = speed_bands(v.get("unstable_bands_rpm"))

    fig = _new_figure((10.0, 6.5))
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
            err = _float(blk.get("error_estimate"))
            for re_part in _exponents(blk, where).real:
                idp[0].append(sp)
                idp[1].append(re_part)
                idp[2].append(err if math.isfinite(err) else 0.0)
        if not ok:
            failed.append(sp)
        d = _float(e.get("leading_delta_re_1_s"))
        if not math.isfinite(d) and ok:
            d = lead["identified"][-1] - lead["floquet"][-1]
        delta.append(d if ok else math.nan)
    return {"speeds": np.array([r[0] for r in rows], dtype=float), "lead": lead, "points": pts,
            "identified": idp, "failed": failed, "delta": delta}


def _draw_exponents(ax, series: Mapping[str, Any], bands: list[tuple[float, float]],
                    window: float) -> None:
    _shade_bands(ax, bands)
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
    _style_axes(ax, ylabel=r"Re $\rho$ [1/s]",
                title="Characteristic exponents: prediction vs identification")
    _legend_outside(ax)


def _draw_leading_delta(axd, series: Mapping[str, Any], bands: list[tuple[float, float]],
                        tol_lead: float) -> None:
    _shade_bands(axd, bands, label=None)
    if math.isfinite(tol_lead):
        axd.axhspan(-tol_lead, tol_lead, color="tab:green", alpha=0.15, lw=0,
                    label=f"tolerance \u00b1{tol_lead:g} 1/s")
    axd.axhline(0.0, color="black", lw=0.8)
    axd.plot(series["speeds"], series["delta"], "o-", color="black", ms=4, lw=1.0,
             label="identified - Floquet")
    _style_axes(axd, xlabel=SPEED_LABEL, ylabel=r"$\Delta$ Re $\rho_{lead}$ [1/s]")
    _legend_outside(axd)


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

    fig = _new_figure((10.0, 6.0))
    ax, axl = fig.subplots(2, 1, sharex=True)
    name, unit = _split_unit(label)
    ax.plot(t, y, "-", color="tab:blue", lw=0.7, label=name)
    env_lab = "identified envelope" + (f" (\u03c3 = {sigma:.4g} 1/s)" if math.isfinite(sigma) else "")
    if et is not None:
        ax.plot(et, ev, "-", color=COLOR_UNSTABLE, lw=1.3, label=env_lab)
        ax.plot(et, -ev, "-", color=COLOR_UNSTABLE, lw=1.3)
    unit_txt = f" [{unit}]" if unit else ""
    _style_axes(ax, ylabel="response" + unit_txt, title=f"Time history at {_fmt(speed, '.1f')} rpm: {name}")
    _legend_outside(ax)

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
    _style_axes(axl, xlabel="time t [s]", ylabel="|response|" + unit_txt + ", log scale")
    _legend_outside(axl)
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
    speed = _float(_require(s, "speed_rpm", where))
    h = _floats(_require(s, "step_s", where), "step_s", where)
    val = _floats(_require(s, "leading_real_exponent_1_s", where), "leading_real_exponent_1_s", where)
    if h.size != val.size:
        raise PlotError(f"{where}: 'step_s' ({h.size}) and 'leading_real_exponent_1_s' "
                        f"({val.size}) differ in length")
    ext = _float(s.get("extrapolated_1_s"))
    ref = _float(s.get("reference_1_s"))

    fig = _new_figure((8.0, 4.8))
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
        _readable_log_ticks(ax.xaxis, hp)
    sub = []
    if math.isfinite(ref):
        sub.append(f"Floquet {ref:.6g}")
    if math.isfinite(ext):
        sub.append(f"extrapolated {ext:.6g}")
    _style_axes(ax, xlabel="time step h [s]", ylabel=r"error of leading Re $\rho$ [1/s]",
                title=f"Step convergence at {_fmt(speed, '.1f')} rpm"
                + (f"\n{', '.join(sub)} 1/s" if sub else ""), log_grid=True)
    _legend_outside(ax)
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
    entries = _require(v, "mutations", where)
    if not isinstance(entries, Sequence) or isinstance(entries, (str, bytes)):
        raise PlotError(f"{where}: key 'mutations' must be a list of dicts")
    rows = []
    for i, e in enumerate(entries):
        at = f"{where}: mutations[{i}]"
        name = str(_require(e, "name", at))
        flagged_at = [x for x in (_float(r) for r in (e.get("flagged_at_rpm") or [])) if math.isfinite(x)]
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
    compared = [_float(e.get("speed_rpm")) for e in (v.get("speeds") or []) if isinstance(e, Mapping)]
    labels = ["as described"] + [r[0] for r in rows]
    fig = _new_figure((9.0, 1.6 + 0.45 * len(labels)))
    ax = fig.subplots()
    _shade_bands(ax, nominal, label="described band")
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
    _style_axes(ax, xlabel=SPEED_LABEL, title="Mutation tests: predicted unstable bands of broken models")
    ax.grid(True, axis="x", lw=0.4, alpha=0.5)
    ax.grid(False, axis="y")
    _legend_outside(ax)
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
    _style_axes(ax, xlabel="elements per span", ylabel="relative frequency error [-]",
                title="Mesh convergence", log_grid=True)
    _legend_outside(ax)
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
            for lo, hi in speed_bands(v.get("unstable_bands_rpm")):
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


# =====================================================================================
# Experiments: tap-test FRF (paper Fig. 3), run-up waterfall (Fig. 4), order cuts.
# Built from the payloads of comparisons.harness.rig_tests (results.json); never saved here.
# =====================================================================================
__all__ += ["plot_taptest_frf", "plot_waterfall", "plot_order_cuts", "plot_ramp_rates"]

#: Colours of the two bending planes / hit directions.
_PLANE_COLORS = {"horizontal": "tab:blue", "vertical": "tab:orange"}


def plot_taptest_frf(t: Mapping[str, Any]) -> Figure:
    """FRF magnitude and phase of every hit (in-plane outputs), identified modes marked, coherence below."""
    blocks = _require(t, "frf", "taptest")
    modes = _require(t, "modes", "taptest")
    model = t.get("model_modes") or []
    fig = _new_figure((8.0, 7.5))
    gs = fig.add_gridspec(3, 1, height_ratios=(2.2, 1.2, 1.0), hspace=0.08)
    ax_m, ax_p, ax_c = (fig.add_subplot(gs[i]) for i in range(3))
    for b in blocks:
        hit = str(_require(b, "hit", "taptest.frf"))
        f = _floats(_require(b, "freq_hz", "taptest.frf"), "freq_hz", "taptest.frf")
        h = np.asarray(_require(b, "h1_re", "taptest.frf"), float) + 1j * np.asarray(b["h1_im"], float)
        outs = list(_require(b, "outputs", "taptest.frf"))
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
        fm = _float(m.get("frequency_hz"))
        if math.isfinite(fm):
            for ax in (ax_m, ax_p, ax_c):
                ax.axvline(fm, color=_PLANE_COLORS.get(m.get("plane"), "k"), lw=0.8, ls=":")
            lines.append(f"identified {m.get('plane')}: {fm:.3f} Hz, ζ = {100 * _float(m.get('damping_ratio')):.2f} %")
    for m in model:
        fm = _float(m.get("frequency_hz"))
        if math.isfinite(fm):
            ax_m.plot([fm], [0.03], "^", color=_PLANE_COLORS.get(m.get("plane"), "k"), ms=7,
                      transform=ax_m.get_xaxis_transform())
            lines.append(f"model {m.get('plane')}: {fm:.3f} Hz, ζ = {100 * _float(m.get('damping_ratio')):.2f} %")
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
    ang = _float(t.get("blade_angle_deg"))
    ax_m.set_title(f"Tap test at rest, blade angle {ang:g}°, {t.get('source', '')}\n"
                   "dotted: identified modes; ▲: linear model at rest with ΔM(ψ0)", fontsize=9)
    return fig


def _waterfall_channel(w: Mapping[str, Any], sensor: int, direction: int) -> tuple[np.ndarray, ...]:
    f = _floats(_require(w, "freq_hz", "waterfall"), "freq_hz", "waterfall")
    sp = _floats(_require(w, "speeds_rpm", "waterfall"), "speeds_rpm", "waterfall")
    a = np.asarray(_require(w, "waterfall", "waterfall"), dtype=float)
    if a.ndim != 4 or a.shape[2] != f.size or a.shape[3] != sp.size:
        raise PlotError(f"waterfall: shape {a.shape} does not match (sensors, 2, {f.size}, {sp.size})")
    return f, sp, a[sensor, direction]


def plot_waterfall(w: Mapping[str, Any], sensor: int = 0, direction: int = 0) -> Figure:
    """Campbell-style waterfall (speed vs frequency, colour = amplitude) with 1x / 2x orders and linear whirls."""
    f, sp, a = _waterfall_channel(w, sensor, direction)
    fig = _new_figure((8.0, 5.5))
    ax = fig.add_subplot(1, 1, 1)
    top = float(np.nanmax(a)) if np.any(np.isfinite(a)) else 0.0
    # a log colour scale needs a positive maximum; an all-zero record (nothing excited) is drawn flat
    norm = (mcolors.LogNorm(vmin=max(top * 1e-4, 1e-300), vmax=top) if top > 0
            else mcolors.Normalize(vmin=0.0, vmax=1.0))
    order = np.argsort(sp)
    mesh = ax.pcolormesh(_cell_edges(sp[order]), _cell_edges(f), a[:, order], shading="flat", norm=norm,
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
        ws = _floats(wl["speeds_rpm"], "speeds_rpm", "whirl_lines")
        for key, style, lab in (("forward_hz", "-", "linear forward whirl"), ("backward_hz", ":", "linear backward whirl")):
            vals = np.asarray(wl[key], dtype=float)
            for j in range(vals.shape[1] if vals.ndim == 2 else 0):
                ax.plot(ws, vals[:, j], style, color="tab:red", lw=1.4, label=lab if j == 0 else None)
    for b in w.get("bands_rpm") or []:
        ax.axvspan(float(b[0]), float(b[1]), color=COLOR_UNSTABLE, alpha=0.25, lw=0, label="unstable band (linear)")
    cs = w.get("critical_speeds_rpm") or {}
    for key, ls in (("forward_1x", "-"), ("backward_1x", ":")):
        v = _float(cs.get(key))
        if math.isfinite(v):
            ax.axvline(v, color="w", lw=0.6, ls=ls)
    ax.set_xlim(sp.min(), sp.max())
    ax.set_ylim(f[0], f[-1])
    ax.set_xlabel("speed from the tachometer, window average (rpm)")
    ax.set_ylabel("frequency (Hz)")
    sen = w["sensors"][sensor]["name"]
    ax.set_title(f"Waterfall, {sen} {w['directions'][direction]} (window {_float(w.get('window_s')):g} s)", fontsize=9)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="upper left")
    return fig


def plot_order_cuts(w: Mapping[str, Any]) -> Figure:
    """1x and 2x order amplitude versus speed per sensor and direction, 1x peaks and critical speeds marked."""
    sp = _floats(_require(w, "speeds_rpm", "order_cuts"), "speeds_rpm", "order_cuts")
    cuts = np.asarray(_require(w, "order_cuts", "order_cuts"), dtype=float)
    orders = list(_require(w, "orders", "order_cuts"))
    sensors = _require(w, "sensors", "order_cuts")
    dirs = _require(w, "directions", "order_cuts")
    if cuts.shape[:3] != (len(orders), len(sensors), len(dirs)):
        raise PlotError(f"order_cuts: shape {cuts.shape} does not match (orders, sensors, directions)")
    fig = _new_figure((8.0, 3.0 * len(orders)))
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
            v = _float(cs.get(key))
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
    fig = _new_figure((8.0, 4.5))
    ax = fig.add_subplot(1, 1, 1)
    for r in runs:
        sp = _floats(_require(r, "speeds_rpm", "ramp run"), "speeds_rpm", "ramp run")
        a = _floats(_require(r, "amplitude_m", "ramp run"), "amplitude_m", "ramp run")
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
