"""Shared ground of every figure family: the input error, colours, font sizes, the readers of
stored JSON values and the axes styling, so that every figure looks and reads alike.

The readers accept ``None`` and NaN wherever a float is expected ("failed / not available");
a missing required key or malformed data raises :class:`PlotError` (a ``ValueError``) naming
the key.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib import ticker as mticker
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = [
    "PlotError",
    "COLOR_HILL",
    "COLOR_FLOQUET",
    "COLOR_IDENTIFIED",
    "COLOR_UNSTABLE",
    "COLOR_FAILED",
    "TITLE_FONTSIZE",
    "LEGEND_FONTSIZE",
    "ANNOTATION_FONTSIZE",
    "SPEED_LABEL",
    "require",
    "as_float",
    "floats",
    "complexes",
    "speed_bands",
    "new_figure",
    "fmt",
    "cell_edges",
    "style_axes",
    "legend_outside",
    "legend_below",
    "readable_log_ticks",
    "shade_bands",
]

#: Colours used consistently across figures.
COLOR_HILL = "tab:blue"
COLOR_FLOQUET = "tab:orange"
COLOR_IDENTIFIED = "tab:green"
COLOR_UNSTABLE = "tab:red"
COLOR_FAILED = "0.6"


class PlotError(ValueError):
    """Input dict for a plotting function is missing a required key or is malformed."""


# ---------------------------------------------------------------------------------------
# input helpers
# ---------------------------------------------------------------------------------------
def require(d: Any, key: str, where: str) -> Any:
    """``d[key]``; :class:`PlotError` naming ``where`` if ``d`` is not a dict or the key is missing / None."""
    if not isinstance(d, Mapping):
        raise PlotError(f"{where}: expected a dict, got {type(d).__name__}")
    if key not in d or d[key] is None:
        raise PlotError(f"{where}: missing required key {key!r}")
    return d[key]


def as_float(x: Any) -> float:
    """Float with None / non-numeric -> NaN."""
    if x is None:
        return math.nan
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def floats(seq: Any, key: str, where: str) -> np.ndarray:
    """1-D float array; None entries become NaN."""
    if isinstance(seq, (str, bytes)) or not isinstance(seq, Sequence | np.ndarray):
        raise PlotError(f"{where}: key {key!r} must be a list of numbers")
    return np.array([as_float(x) for x in seq], dtype=float)


def complexes(seq: Any, key: str, where: str) -> np.ndarray:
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
            out.append(complex(as_float(z[0]), as_float(z[1])))
        else:
            out.append(complex(as_float(z), 0.0))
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
            lo, hi = as_float(b[0]), as_float(b[1])
            if math.isfinite(lo) and math.isfinite(hi):
                out.append((min(lo, hi), max(lo, hi)))
    return out


def new_figure(figsize: tuple[float, float]) -> Figure:
    """A new constrained-layout figure with an Agg canvas (no pyplot state)."""
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def fmt(x: float, spec: str = ".4g") -> str:
    """``x`` formatted with ``spec`` for a title or annotation; ``'n/a'`` when not finite."""
    return "n/a" if not math.isfinite(x) else format(x, spec)


def cell_edges(centres: np.ndarray) -> np.ndarray:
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


def style_axes(ax, *, xlabel: str | None = None, ylabel: str | None = None,
                title: str | None = None, log_grid: bool = False) -> None:
    """Labels (with units), title and a light grid; ``log_grid`` adds the minor grid."""
    if xlabel is not None:
        ax.set_xlabel(xlabel)
    if ylabel is not None:
        ax.set_ylabel(ylabel)
    if title is not None:
        ax.set_title(title, fontsize=TITLE_FONTSIZE)
    ax.grid(True, which="both" if log_grid else "major", lw=0.4, alpha=0.5)


def legend_outside(ax, **kw: Any) -> None:
    """Legend to the right of the axes, so it never covers data (constrained layout makes room)."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0,
                  fontsize=LEGEND_FONTSIZE, **kw)


def legend_below(ax, ncol: int = 3) -> None:
    """Legend under the axes (for square, equal-aspect panels where the side is taken)."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=ncol,
                  fontsize=LEGEND_FONTSIZE, borderaxespad=0.0)


def readable_log_ticks(axis, values: np.ndarray) -> None:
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


def shade_bands(ax, bands: list[tuple[float, float]], label: str | None = "unstable band") -> None:
    """Shade each ``(lo, hi)`` speed band (a line if ``lo == hi``); only the first gets ``label``."""
    for i, (lo, hi) in enumerate(bands):
        if hi == lo:
            ax.axvline(lo, color=COLOR_UNSTABLE, alpha=0.4, lw=2, label=label if i == 0 else None)
        else:
            ax.axvspan(lo, hi, color=COLOR_UNSTABLE, alpha=0.15, lw=0, label=label if i == 0 else None)
