"""Self-contained HTML validation report, built as data (sections) and then rendered.

Workflow used by the CLI (``rotorstab validate`` / ``rotorstab report DIR``)::

    figures = build_validation_figures(results)          # dict[str, Figure], no I/O
    sections = build_validation_report(results, figures)  # list[Section], no I/O
    html = render_html(sections, title="rotorstab validation")
    save_figures(figures, out_dir)                       # writes <name>.png and <name>.svg
    write_report(out_dir, html)                          # writes report.html

``results`` is the ``validate`` payload (schema :data:`comparisons.results.schema.SCHEMA`) stored in ``results.json``. Only
:func:`save_figures` and :func:`write_report` touch the file system. All text coming from
``results`` (findings, messages, config values, ...) is HTML-escaped; figures are embedded as
base64 PNG ``<img>`` so the page has no external resources.
"""

from __future__ import annotations

import base64
import html as _html
import io
import math
import re
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from comparisons.report import figures as plotting
from comparisons.results.schema import SCHEMA

__all__ = [
    "ReportError",
    "Table",
    "EmbeddedFigure",
    "Section",
    "embed_figure",
    "build_validation_figures",
    "build_validation_report",
    "render_html",
    "save_figures",
    "write_report",
    "VALIDATE_KIND",
    "FIGURE_ORDER",
]

#: ``kind`` of the results payload this module renders (its ``schema`` is :data:`SCHEMA`).
VALIDATE_KIND = "validate"
#: Resolution of the PNGs embedded in the HTML page (small page, still readable).
EMBED_DPI = 110
#: Resolution of the PNG files written by :func:`save_figures`.
SAVE_DPI = 150

#: Known figure keys in report order, with their captions. Other keys follow alphabetically.
FIGURE_ORDER: dict[str, str] = {
    "stability_map": "Stability map: max Re \u03c1 over speed, one row per inertia asymmetry "
    "factor f_dJ, one panel per damping ratio (cf. paper Fig. 6); narrow bands get a second row "
    "zoomed on them. Dark red = unstable; black outlines = unstable bands; grey hatched = failed "
    "points.",
    "multipliers_1125": "Characteristic multipliers at 1125 rpm with the unit circle "
    "(cf. paper Fig. 7, one multiplier reported barely above 1).",
    "multipliers_2500": "Characteristic multipliers at 2500 rpm with the unit circle "
    "(cf. paper Fig. 8, all multipliers reported inside).",
    "exponents_vs_speed": "Real parts of the characteristic exponents: Hill and Floquet "
    "prediction against identification from the Exudyn time response; lower panel: leading "
    "difference with the tolerance band.",
    "campbell": "Campbell diagram: forward (solid) and backward (dashed) whirl with 1\u00d7 and "
    "2\u00d7 excitation; markers are critical speeds, shown up to just above the highest crossing "
    "(higher modes are counted in the title); a shaded band with a star is an unstable band and "
    "the crossing that explains it.",
    "time_history": "Exudyn time response with the envelope a exp(\u03c3 t) of the leading exponent "
    "identified from the multibody response, anchored on the last third of the record where the "
    "leading mode dominates (the early transient is the faster-decaying modes); lower panel on a "
    "log scale, where a single exponential is a straight line.",
    "step_convergence": "Convergence of the identified leading exponent with the time step "
    "(slope-2 guide).",
    "mutations": "Mutation tests: predicted unstable band of each deliberately broken linear model "
    "(green = the comparison with the multibody model flagged it, red = missed) against the band of "
    "the model as described (grey); dotted lines are the compared speeds.",
    "convergence_table": "Mesh convergence of the natural frequencies.",
}


#: Figures shown in their own section (next to the table they illustrate), not in "Figures".
_SECTION_FIGURES = ("mutations",)


class ReportError(ValueError):
    """Report input (results dict, sections, output directory) is unusable."""


# ---------------------------------------------------------------------------------------
# report data model
# ---------------------------------------------------------------------------------------
def _tuple(x: Iterable[Any] | None) -> tuple:
    return tuple(x) if x is not None else ()


@dataclass(frozen=True)
class Table:
    """A table of plain values; every cell is escaped at render time.

    Parameters
    ----------
    columns : sequence of str
        Header cells.
    rows : sequence of sequences
        Cell values (str, int, float, bool, None); floats are formatted with ``'.6g'``,
        None/NaN shown as an em dash.
    caption : str
        Caption shown above the table.
    row_classes : sequence of str
        Optional CSS class per row: ``"good"``, ``"bad"``, ``"failed"`` or ``""``.
    collapsed : bool
        Render inside a closed ``<details>`` element (for long tables).
    align_numbers : bool
        Right-align cells that read as numbers (columns of numbers); off for key/value
        tables, whose value column mixes numbers and text.
    """

    columns: tuple[str, ...]
    rows: tuple[tuple[Any, ...], ...]
    caption: str = ""
    row_classes: tuple[str, ...] = ()
    collapsed: bool = False
    align_numbers: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "columns", tuple(str(c) for c in self.columns))
        object.__setattr__(self, "rows", tuple(tuple(r) for r in self.rows))
        object.__setattr__(self, "row_classes", _tuple(self.row_classes))
        n = len(self.columns)
        for i, r in enumerate(self.rows):
            if len(r) != n:
                raise ReportError(f"Table {self.caption!r}: row {i} has {len(r)} cells, expected {n}")


@dataclass(frozen=True)
class EmbeddedFigure:
    """A figure already rendered to a base64 PNG (so sections are plain data)."""

    name: str
    caption: str
    png_base64: str


@dataclass(frozen=True)
class Section:
    """One report section.

    Parameters
    ----------
    title : str
        Heading (escaped).
    paragraphs : sequence of str
        Plain-text paragraphs (escaped).
    tables, figures : sequences of :class:`Table` / :class:`EmbeddedFigure`
    bullets : sequence of str
        Plain-text list items (escaped).
    html_body : str
        Trusted, already-escaped HTML placed first in the section. Only this module builds
        it (e.g. the verdict banner); never put unescaped user text here.
    """

    title: str
    paragraphs: tuple[str, ...] = ()
    tables: tuple[Table, ...] = ()
    figures: tuple[EmbeddedFigure, ...] = ()
    bullets: tuple[str, ...] = ()
    html_body: str = ""

    def __post_init__(self) -> None:
        for name in ("paragraphs", "tables", "figures", "bullets"):
            object.__setattr__(self, name, _tuple(getattr(self, name)))


# ---------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------
def _esc(x: Any) -> str:
    return _html.escape(str(x), quote=True)


def _num(x: Any) -> float:
    if x is None or isinstance(x, bool):
        return math.nan
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def _fmt(x: Any, spec: str = ".6g") -> str:
    """Format a cell: floats with ``spec``, None/NaN as an em dash, bools as yes/no."""
    if x is None:
        return "\u2014"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return "\u2014" if math.isnan(x) else format(x, spec)
    if isinstance(x, int):
        return str(x)
    if isinstance(x, (list, tuple)):  # complex [re, im] pairs are formatted by _fmt_complex only
        return ", ".join(_fmt(v, spec) for v in x)
    return str(x)


def _fmt_complex(z: Any) -> str:
    if not isinstance(z, (list, tuple)) or len(z) != 2:
        return _fmt(z)
    re_, im = _num(z[0]), _num(z[1])
    if not (math.isfinite(re_) and math.isfinite(im)):
        return "\u2014"
    return f"{re_:.6g} {'+' if im >= 0 else '-'} {abs(im):.6g}j"


def _flatten(d: Any, prefix: str = "") -> list[tuple[str, Any]]:
    """Nested dict -> [(dotted.key, value)] (lists kept as values)."""
    out: list[tuple[str, Any]] = []
    if isinstance(d, Mapping):
        for k in d:
            key = f"{prefix}.{k}" if prefix else str(k)
            v = d[k]
            if isinstance(v, Mapping):
                out.extend(_flatten(v, key))
            else:
                out.append((key, v))
    return out


#: Lists longer than this are summarised (count, min, max) in key/value tables.
_MAX_LIST_CELL = 12


def _fmt_setting(v: Any) -> str:
    if isinstance(v, (list, tuple)) and len(v) > _MAX_LIST_CELL:
        nums = [_num(x) for x in v]
        fin = [x for x in nums if math.isfinite(x)]
        if len(fin) == len(v):
            return f"{len(v)} values from {min(fin):.6g} to {max(fin):.6g}"
        return f"{len(v)} values: " + ", ".join(_fmt(x) for x in v[:_MAX_LIST_CELL]) + ", ..."
    return _fmt(v)


def _kv_table(d: Any, caption: str) -> Table | None:
    rows = _flatten(d)
    if not rows:
        return None
    return Table(("key", "value"), [(k, _fmt_setting(v)) for k, v in rows], caption=caption,
                 align_numbers=False)


def _safe_name(name: str) -> str:
    s = re.sub(r"[^A-Za-z0-9_.-]+", "_", str(name)).strip("._")
    return s or "figure"


def _png_bytes(fig: Figure, dpi: int) -> bytes:
    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def embed_figure(fig: Figure, name: str, caption: str = "", dpi: int = EMBED_DPI) -> EmbeddedFigure:
    """Render ``fig`` to an in-memory PNG and wrap it for a :class:`Section` (no file I/O)."""
    if not isinstance(fig, Figure):
        raise ReportError(f"figure {name!r} is a {type(fig).__name__}, not a matplotlib Figure")
    data = base64.b64encode(_png_bytes(fig, dpi)).decode("ascii")
    return EmbeddedFigure(name=str(name), caption=str(caption), png_base64=data)


def _speed_of(name: str) -> float:
    """Speed in a figure key like ``multipliers_1125`` or ``multipliers_1125rpm`` (NaN if none)."""
    mt = re.search(r"(\d+(?:\.\d+)?)", name)
    return float(mt.group(1)) if mt else math.nan


def _figure_caption(name: str) -> str:
    if name in FIGURE_ORDER:
        return FIGURE_ORDER[name]
    if name.startswith("multipliers_"):
        sp = _speed_of(name)
        for known in ("multipliers_1125", "multipliers_2500"):
            if sp == _speed_of(known):
                return FIGURE_ORDER[known]
        if math.isfinite(sp):
            return f"Characteristic multipliers at {sp:g} rpm with the unit circle."
    return name.replace("_", " ")


def _ordered_figure_names(figures: Mapping[str, Any]) -> list[str]:
    """Known keys in :data:`FIGURE_ORDER` order (all ``multipliers_<rpm>`` together, by rpm),
    then the other keys alphabetically."""
    order = list(FIGURE_ORDER)
    mult_pos = order.index("multipliers_1125")

    def rank(k: str) -> tuple[int, float, str]:
        if k.startswith("multipliers_"):
            sp = _speed_of(k)
            return (mult_pos, sp if math.isfinite(sp) else math.inf, k)
        if k in FIGURE_ORDER:
            return (order.index(k), 0.0, k)
        return (len(order), 0.0, k)

    return sorted(figures, key=rank)


# ---------------------------------------------------------------------------------------
# figures from results
# ---------------------------------------------------------------------------------------
#: Asymmetry factor of the description itself (the map's f_dJ multiplies the described ΔJ).
_OWN_ASYMMETRY_FACTOR = 1.0


def _campbell_band_origins(results: Mapping[str, Any]) -> list | None:
    """Band origins (``linear_models.band_origin``) for the Campbell figure of the described rotor.

    A flat ``results["band_origins"]`` list is used as is. Otherwise the map's nested
    ``band_origins[damping][factor]`` is read at the description's own cell: its modal
    damping ratio and f_dJ = 1 (or the only cell of a one-cell map). None when neither exists.
    """
    flat = results.get("band_origins")
    if isinstance(flat, Sequence) and not isinstance(flat, str):
        return list(flat)
    m = results.get("map")
    nested = m.get("band_origins") if isinstance(m, Mapping) else None
    if not isinstance(nested, Sequence) or isinstance(nested, str):
        return None
    zetas = [_num(z) for z in m.get("damping_ratios") or []]
    factors = [_num(f) for f in m.get("asymmetry_factors") or []]
    cfg = results.get("config") if isinstance(results.get("config"), Mapping) else {}
    damping = cfg.get("damping") if isinstance(cfg.get("damping"), Mapping) else {}
    own = _num(damping.get("modal_damping_ratio"))
    iz = next((i for i, z in enumerate(zetas) if math.isclose(z, own, rel_tol=1e-9)),
              0 if len(zetas) == 1 else None)
    ia = next((i for i, f in enumerate(factors) if math.isclose(f, _OWN_ASYMMETRY_FACTOR)),
              0 if len(factors) == 1 else None)
    row = nested[iz] if iz is not None and iz < len(nested) else None
    if ia is None or not isinstance(row, Sequence) or ia >= len(row):
        warnings.warn("map band_origins has no cell for the described damping ratio and f_dJ = 1; "
                      "the Campbell figure shows no band origins", stacklevel=3)
        return None
    return row[ia]


def build_validation_figures(results: Mapping[str, Any]) -> dict[str, Figure]:
    """Every figure that can be rebuilt from a ``validate`` results dict.

    Missing optional sections are skipped; a section that fails to plot (``PlotError``) is
    skipped with a warning so that one bad entry does not lose the whole report.

    Returns
    -------
    dict[str, Figure]
        Keys among ``stability_map``, ``multipliers_<rpm>`` (one per entry of
        ``results["multipliers"]``), ``exponents_vs_speed``, ``campbell``,
        ``time_history``, ``step_convergence``, ``convergence_table``.
    """
    if not isinstance(results, Mapping):
        raise ReportError(f"results must be a dict, got {type(results).__name__}")
    jobs: list[tuple[str, Any, Any]] = []
    if results.get("map") is not None:
        jobs.append(("stability_map", plotting.plot_stability_map, results["map"]))
    mult = results.get("multipliers")
    if isinstance(mult, Mapping):
        for key, stab in mult.items():
            jobs.append((f"multipliers_{_safe_name(key)}", plotting.plot_multipliers, stab))
    if results.get("speeds"):
        jobs.append(("exponents_vs_speed", plotting.plot_exponents_vs_speed, results))
    if results.get("campbell") is not None:
        jobs.append(("campbell", partial(plotting.plot_campbell, band_origins=_campbell_band_origins(results)),
                     results["campbell"]))
    for key, fn in (("time_history", plotting.plot_time_history),
                    ("step_convergence", plotting.plot_step_convergence)):
        if results.get(key) is not None:
            jobs.append((key, fn, results[key]))
    if results.get("mutations"):
        jobs.append(("mutations", plotting.plot_mutations, results))
    conv = results.get("convergence_table", results.get("mesh_convergence"))
    if conv is not None:
        jobs.append(("convergence_table", plotting.plot_convergence_table, conv))

    figures: dict[str, Figure] = {}
    for name, fn, data in jobs:
        try:
            figures[name] = fn(data)
        except plotting.PlotError as exc:
            warnings.warn(f"figure {name!r} skipped: {exc}", stacklevel=2)
    return figures


# ---------------------------------------------------------------------------------------
# sections
# ---------------------------------------------------------------------------------------
#: Keys only a full validation run writes (``rotorstab validate --sweep-only`` writes none).
SWEEP_EXTRAS = ("map", "campbell", "multipliers", "time_history", "step_study", "findings", "mutations")
SWEEP_ONLY_NOTE = ("Sweep only (rotorstab validate --sweep-only): the paper-grid map, Campbell diagram, "
                   "multipliers, time history, step study, findings and mutation tests were not computed.")


def _verdict_section(results: Mapping[str, Any]) -> Section:
    summary = results.get("summary") if isinstance(results.get("summary"), Mapping) else {}
    verdict = str(summary.get("verdict", "unknown"))
    cls = {"confirmed": "good", "not confirmed": "bad"}.get(verdict, "unknown")
    tol = results.get("tolerances") if isinstance(results.get("tolerances"), Mapping) else {}
    facts = []
    for label, key in (("speeds", "n_speeds"), ("agree", "n_agree"), ("failed", "n_failed")):
        v = summary.get(key)
        if v is not None:
            facts.append(f"{label}: {_esc(_fmt(v))}")
    mld = summary.get("max_leading_delta_1_s")
    if mld is not None:
        t = tol.get("leading_exponent_1_s")
        extra = f" (tolerance {_esc(_fmt(t))} 1/s)" if t is not None else ""
        facts.append(f"max |&Delta; leading Re &rho;|: {_esc(_fmt(_num(mld), '.3e'))} 1/s{extra}")
    created = results.get("created_utc")
    body = (
        f'<div class="verdict {cls}"><span class="label">Verdict</span>'
        f'<span class="value">{_esc(verdict)}</span></div>'
        + (f'<p class="facts">{" &middot; ".join(facts)}</p>' if facts else "")
        + (f'<p class="meta">created {_esc(created)} (UTC)</p>' if created else "")
    )
    bands = plotting.speed_bands(results.get("unstable_bands_rpm"))
    paragraphs = []
    if results.get("unstable_bands_rpm") is not None:
        paragraphs.append("Predicted unstable speed bands: "
                          + (", ".join(f"{lo:.0f}-{hi:.0f} rpm" for lo, hi in bands) if bands else "none")
                          + ".")
    if not any(k in results for k in SWEEP_EXTRAS):
        paragraphs.append(SWEEP_ONLY_NOTE)
    return Section("Summary", paragraphs=paragraphs, html_body=body)


def _speed_table(speeds: Sequence[Any]) -> tuple[Table, Table | None]:
    cols = ("speed [rpm]", "Hill max Re \u03c1 [1/s]", "Floquet max Re \u03c1 [1/s]", "max |\u03bc|",
            "identified max Re \u03c1 [1/s]", "id. error est. [1/s]", "\u0394 lead (id \u2212 Floquet) [1/s]",
            "predicted stable", "identified stable", "verdict", "message")
    rows, classes, matched_rows = [], [], []
    entries = sorted((e for e in speeds if isinstance(e, Mapping)),
                     key=lambda e: (_num(e.get("speed_rpm")) if math.isfinite(_num(e.get("speed_rpm")))
                                    else math.inf))
    for e in entries:
        hill = e.get("hill") if isinstance(e.get("hill"), Mapping) else {}
        flo = e.get("floquet") if isinstance(e.get("floquet"), Mapping) else {}
        ide = e.get("identified") if isinstance(e.get("identified"), Mapping) else {}
        verdict = str(e.get("verdict", e.get("status", "")))
        sp = _num(e.get("speed_rpm"))
        rows.append((
            _fmt(sp, ".1f"),
            _fmt(_num(hill.get("max_real_exponent"))),
            _fmt(_num(flo.get("max_real_exponent"))),
            _fmt(_num(flo.get("max_multiplier_modulus")), ".7f"),
            _fmt(_num(ide.get("max_real_exponent"))),
            _fmt(_num(ide.get("error_estimate")), ".2e"),
            _fmt(_num(e.get("leading_delta_re_1_s")), ".3e"),
            _fmt(e.get("predicted_stable")),
            _fmt(e.get("identified_stable")),
            verdict,
            str(e.get("message") or ""),
        ))
        classes.append({"agree": "good", "disagree": "bad", "failed": "failed"}.get(verdict, ""))
        for mt in e.get("matched") or []:
            if isinstance(mt, Mapping):
                matched_rows.append((_fmt(sp, ".1f"), _fmt_complex(mt.get("predicted")),
                                     _fmt_complex(mt.get("identified")),
                                     _fmt(_num(mt.get("delta_re_1_s")), ".3e")))
    main = Table(cols, rows, caption="Leading characteristic exponent per speed", row_classes=classes)
    matched = None
    if matched_rows:
        matched = Table(("speed [rpm]", "predicted \u03c1 [1/s]", "identified \u03c1 [1/s]",
                         "\u0394 Re \u03c1 [1/s]"), matched_rows,
                        caption="Matched exponents (predicted Floquet vs identified)", collapsed=True)
    return main, matched


def _mutation_table(mutations: Sequence[Any]) -> Table:
    rows, classes = [], []
    for mt in mutations:
        if not isinstance(mt, Mapping):
            continue
        bands = plotting.speed_bands(mt.get("band_rpm"))
        flagged = mt.get("flagged")
        rows.append((str(mt.get("name", "")), _fmt(flagged),
                     ", ".join(f"{lo:.0f}-{hi:.0f}" for lo, hi in bands) or "\u2014",
                     str(mt.get("note") or "")))
        classes.append("good" if flagged else "bad")
    return Table(("mutation", "flagged", "unstable band [rpm]", "note"), rows,
                 caption="Mutation tests: a deliberately broken model must be flagged",
                 row_classes=classes)


def _step_text(steps, settings: Mapping[str, Any]) -> str:
    """Which step pair each speed used (screened runs start with the half steps)."""
    margin = settings.get("screen_margin_1_s")
    if margin is None or "?" in steps:
        return f"{_esc(steps[0])} and {_esc(steps[1])} steps per period"
    n1, n2 = steps
    return (f"{_esc(n1 // 2)} and {_esc(n1)} steps per period, and {_esc(n1)} and {_esc(n2)} where the identified "
            f"leading |Re \u03c1| is below {_fmt(margin)} 1/s (near a stability boundary; each speed's "
            "steps are in its row of results.json)")


def _method_section(tol: Mapping[str, Any], settings: Mapping[str, Any]) -> Section:
    """What is compared, and the acceptance limits (from results['tolerances'])."""
    steps = settings.get("steps_per_period") or ["?", "?"]
    paras = (
        "At every speed the linear periodic model (Floquet multipliers; Hill exponents alongside) is compared "
        "with an independent Exudyn multibody model of the same tube and rigid two-blade rotor, whose "
        "gyroscopic and parametric terms come from rigid-body kinematics alone. The multibody model is "
        f"integrated at constant speed from {_esc(settings.get('trajectories') or 'several')} tiny random initial "
        f"states over {_esc(settings.get('periods', '?'))} parameter periods at {_step_text(steps, settings)}; "
        "the monodromy is identified from stroboscopic samples "
        "(full-state DMD) and the O(h^2) step error removed by Richardson extrapolation.",
        f"A speed agrees when the leading exponent is within {_fmt(tol.get('leading_exponent_1_s'))} 1/s of "
        f"Floquet, every exponent with Re \u03c1 > {_fmt(tol.get('exponent_window_1_s'))} 1/s is within "
        f"{_fmt(tol.get('exponent_1_s'))} 1/s, the matched Floquet mode shapes have MAC >= "
        f"{_fmt(tol.get('mode_mac_min'))}, and the stable/unstable verdicts are identical (a predicted "
        f"|Re \u03c1| < {_fmt(tol.get('marginal_1_s'))} 1/s counts as marginal).",
    )
    return Section("What is compared", paragraphs=paras)


def _beam_section(beam: Mapping[str, Any]) -> Section:
    """Beam-element tube (Exudyn ObjectBeamGeometricallyExact) vs its same-mesh Floquet model."""
    rows = []
    for p in beam["speeds"]:
        rows.append((_fmt(p.get("speed_rpm"), ".2f"), _esc(p.get("role", "")),
                     _fmt(p.get("predicted_leading_1_s"), ".6f"), _fmt(p.get("identified_leading_1_s"), ".6f"),
                     _fmt(p.get("leading_difference_1_s"), ".2e"), "agree" if p.get("agree") else "disagree"))
    t1 = Table(columns=("speed [rpm]", "role", "Floquet same mesh [1/s]", "identified [1/s]", "difference [1/s]",
                        "verdict"), rows=tuple(rows), caption="Leading exponent, beam-element tube")
    conv = beam.get("convergence", {})
    crow = [(_esc(str(r.get("n_elements"))), _fmt(r.get("f1_hz"), ".4f"), _fmt(r.get("f2_hz"), ".4f"))
            for r in conv.get("rows", [])]
    tables = [t1]
    if crow:
        tables.append(Table(columns=("elements", "f1 [Hz]", "f2 [Hz]"), rows=tuple(crow),
                            caption="Beam-element tube convergence (shear-flexible; converges from above)"))
    band = beam.get("band") or {}
    para = (f"{beam.get('n_elements')} ObjectBeamGeometricallyExact elements, lumped lateral dashpots "
            f"{beam.get('dashpot_n_s_m')} N s/m (first-mode damping "
            f"{100 * float(beam.get('first_mode_damping_ratio', float('nan'))):.2f} %); same-mesh unstable band "
            f"{_fmt(band.get('lower_rpm'), '.2f')}-{_fmt(band.get('upper_rpm'), '.2f')} rpm.")
    return Section("Second tube: Exudyn beam elements", paragraphs=(para,), tables=tuple(tables))


def _settings_section(results: Mapping[str, Any], speeds: Any) -> Section | None:
    """Tolerances, settings, software, configuration and the per-speed integration settings."""
    tables = [t for t in (
        _kv_table(results.get("tolerances"), "Tolerances"),
        _kv_table(results.get("settings"), "Settings"),
        _kv_table(results.get("software"), "Software versions"),
        _kv_table(results.get("config"), "Configuration"),
    ) if t is not None]
    per_speed_settings = []
    if isinstance(speeds, Sequence):
        for e in speeds:
            st = e.get("settings") if isinstance(e, Mapping) else None
            if isinstance(st, Mapping):
                per_speed_settings.append((_fmt(_num(e.get("speed_rpm")), ".1f"),
                                           _fmt(_num(st.get("step_s")), ".3g"),
                                           _fmt(_num(st.get("duration_s")), ".4g"),
                                           _fmt(_num(st.get("amplitude_m")), ".3g"),
                                           _fmt(st.get("periods"))))
    if per_speed_settings:
        tables.append(Table(("speed [rpm]", "step [s]", "duration [s]", "amplitude [m]", "periods"),
                            per_speed_settings, caption="Time-integration settings per speed",
                            collapsed=True))
    return Section("Settings, tolerances and software", tables=tables) if tables else None


#: The forced-response bounds (multibody vs harmonic balance, 1x at each station): 1 % and 1 deg,
#: 20x the measured agreement away from the band (5e-4, 0.002 deg) and still 2x at 33 rpm above it.
FORCED_AMPLITUDE_RTOL = 0.01
FORCED_PHASE_TOL_DEG = 1.0


def _forced_section(f: Mapping[str, Any]) -> Section:
    """Steady 1x unbalance response: multibody at constant speed vs harmonic balance (``rotorstab forced --mbs``)."""
    rows, classes = [], []
    names = [s.get("name", "?") for s in f.get("sensors", [])]
    dirs = list(f.get("directions", ()))
    for k, sp in enumerate(f.get("speeds_rpm", [])):
        for si, name in enumerate(names):
            for di, dn in enumerate(dirs):
                a, m = f["amplitude_m"][si][di][k], f["mbs_amplitude_m"][si][di][k]
                ph, mph = f["phase_deg"][si][di][k], f["mbs_phase_deg"][si][di][k]
                if a is None or m is None:
                    rows.append((_fmt(sp, ".1f"), _esc(name), _esc(dn), None, None, None, None, None, None,
                                 "unstable: no steady state"))
                    classes.append("failed")
                    continue
                rel, dph = m / a - 1.0, (mph - ph + 180.0) % 360.0 - 180.0
                ok = abs(rel) <= FORCED_AMPLITUDE_RTOL and abs(dph) <= FORCED_PHASE_TOL_DEG
                rows.append((_fmt(sp, ".1f"), _esc(name), _esc(dn), _fmt(a, ".4e"), _fmt(m, ".4e"), _fmt(rel, ".2e"),
                             _fmt(ph, ".3f"), _fmt(mph, ".3f"), _fmt(dph, ".3f"), "agree" if ok else "disagree"))
                classes.append("good" if ok else "bad")
    t = Table(columns=("speed [rpm]", "sensor", "direction", "linear |A| [m]", "multibody |A| [m]", "rel. error",
                       "linear phase [deg]", "multibody phase [deg]", "phase error [deg]", "verdict"),
              rows=tuple(rows), caption="1x unbalance response per station and direction", row_classes=tuple(classes))
    para = (f"Static unbalance U = {_fmt(f.get('unbalance_kg_m'), '.3g')} kg m. The multibody model runs at constant "
            "speed from rest to steady state; amplitude and phase of the 1x order are demodulated with the "
            "tachometer angle over whole revolutions. Bounds: amplitude "
            f"{100 * FORCED_AMPLITUDE_RTOL:g} %, phase {FORCED_PHASE_TOL_DEG:g} deg.")
    return Section("Forced response: multibody vs harmonic balance", paragraphs=(para,), tables=(t,))


def build_validation_report(results: Mapping[str, Any], figures: Mapping[str, Figure]) -> list[Section]:
    """Sections of the validation report (no file I/O; figures are embedded as PNG data).

    Parameters
    ----------
    results : dict
        ``validate`` results (see ``results.json``). Every top-level key except
        being a dict is optional; missing parts are skipped.
    figures : dict[str, Figure]
        Usually :func:`build_validation_figures` ``(results)``. Known keys (see
        :data:`FIGURE_ORDER`) get their captions and order, others follow alphabetically.

    Returns
    -------
    list[Section]
        Summary (verdict banner), per-speed comparison, figures, findings, mutation tests,
        settings / tolerances / configuration / software.
    """
    if not isinstance(results, Mapping):
        raise ReportError(f"results must be a dict, got {type(results).__name__}")
    schema = results.get("schema")
    kind = results.get("kind")
    if (schema is not None and schema != SCHEMA) or (kind is not None and kind != VALIDATE_KIND):
        warnings.warn(f"results (schema, kind) = ({schema!r}, {kind!r}) is not ({SCHEMA!r}, "
                      f"{VALIDATE_KIND!r}); rendering anyway",
                      stacklevel=2)
    sections = [_verdict_section(results)]
    tol = results.get("tolerances")
    if isinstance(tol, Mapping) and tol:
        sections.append(_method_section(tol, results.get("settings") or {}))

    speeds = results.get("speeds")
    if isinstance(speeds, Sequence) and speeds:
        main, matched = _speed_table(speeds)
        sections.append(Section("Prediction vs identification per speed",
                                tables=(main,) + ((matched,) if matched else ())))

    mutations = results.get("mutations")
    has_mutations = isinstance(mutations, Sequence) and not isinstance(mutations, str) and bool(mutations)
    # the mutation figure sits with its table; every other figure in "Figures"
    own = {k: embed_figure(figures[k], k, _figure_caption(k)) for k in _SECTION_FIGURES
           if k in figures and has_mutations}
    embedded = [embed_figure(figures[k], k, _figure_caption(k))
                for k in _ordered_figure_names(figures) if k not in own]
    if embedded:
        sections.append(Section("Figures", figures=embedded))

    findings = results.get("findings")
    if isinstance(findings, Sequence) and not isinstance(findings, str) and findings:
        sections.append(Section("Findings (comparison with the paper)",
                                bullets=[str(f) for f in findings]))

    if has_mutations:
        sections.append(Section("Mutation tests", tables=(_mutation_table(mutations),),
                                figures=tuple(own.values())))

    beam = results.get("beam_check")
    if isinstance(beam, Mapping) and beam.get("speeds"):
        sections.append(_beam_section(beam))

    forced = results.get("forced_response")
    if isinstance(forced, Mapping) and forced.get("mbs_amplitude_m"):
        sections.append(_forced_section(forced))

    settings = _settings_section(results, speeds)
    if settings is not None:
        sections.append(settings)
    return sections


# ---------------------------------------------------------------------------------------
# rendering
# ---------------------------------------------------------------------------------------
_CSS = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; margin: 2em auto;
       max-width: 1200px; padding: 0 1em; color: #222; line-height: 1.4; }
h1 { border-bottom: 2px solid #444; padding-bottom: .2em; }
h2 { border-bottom: 1px solid #bbb; padding-bottom: .1em; margin-top: 1.8em; }
nav ul { columns: 2; }
.verdict { display: inline-block; padding: .5em 1.2em; border-radius: 8px; font-size: 2em;
           font-weight: bold; color: #fff; margin: .3em 0; }
.verdict .label { font-size: .5em; font-weight: normal; margin-right: .8em; opacity: .85; }
.verdict.good { background: #2e7d32; } .verdict.bad { background: #c62828; }
.verdict.unknown { background: #757575; }
.facts { font-size: 1.1em; } .meta { color: #666; font-size: .9em; }
table { border-collapse: collapse; margin: .6em 0 1.2em 0; font-size: .88em; }
caption { caption-side: top; text-align: left; font-weight: bold; padding: .3em 0; }
th, td { border: 1px solid #ccc; padding: .25em .5em; text-align: left; vertical-align: top; }
th { background: #eee; text-align: center; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
tr.good td { background: #e8f5e9; } tr.bad td { background: #ffebee; }
tr.failed td { background: #eeeeee; color: #555; font-style: italic; }
.table-wrap { overflow-x: auto; max-width: 100%; }
nav ul ul { columns: 1; font-size: .92em; } nav > ul > li { break-inside: avoid; }
figure { margin: 1em 0 2em 0; } figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: .9em; color: #444; max-width: 900px; }
details summary { cursor: pointer; font-weight: bold; }
"""


#: A cell that reads as a number (or the em dash for "none") is right-aligned.
_NUMERIC_CELL = re.compile(r"^\s*(\u2014|[-+\u2212]?(\d[\d,]*\.?\d*|\.\d+)([eE][-+]?\d+)?(\s*[-+]\s*\S+j)?)\s*$")


def _cell(v: Any, align_numbers: bool) -> str:
    text = _fmt(v)
    cls = ' class="num"' if align_numbers and _NUMERIC_CELL.match(text) else ""
    return f"<td{cls}>{_esc(text)}</td>"


def _render_table(t: Table) -> str:
    head = "".join(f"<th>{_esc(c)}</th>" for c in t.columns)
    body = []
    for i, row in enumerate(t.rows):
        cls = t.row_classes[i] if i < len(t.row_classes) and t.row_classes[i] else ""
        attr = f' class="{_esc(cls)}"' if cls else ""
        body.append(f"<tr{attr}>" + "".join(_cell(v, t.align_numbers) for v in row) + "</tr>")
    cap = f"<caption>{_esc(t.caption)}</caption>" if t.caption and not t.collapsed else ""
    html = (f'<div class="table-wrap"><table>{cap}<thead><tr>{head}</tr></thead>'
            f"<tbody>{''.join(body)}</tbody></table></div>")
    if t.collapsed:
        n = len(t.rows)
        html = (f"<details><summary>{_esc(t.caption or 'table')} ({n} row{'' if n == 1 else 's'})"
                f"</summary>{html}</details>")
    return html


def _figure_anchor(f: EmbeddedFigure) -> str:
    return f"fig-{_safe_name(f.name)}"


def _render_figure(f: EmbeddedFigure) -> str:
    return (f'<figure id="{_esc(_figure_anchor(f))}"><img alt="{_esc(f.caption or f.name)}" '
            f'src="data:image/png;base64,{f.png_base64}"/>'
            f"<figcaption><b>{_esc(f.name)}</b>: {_esc(f.caption)}</figcaption></figure>")


def _section_anchor(title: str, used: set[str]) -> str:
    """Readable, unique id from a section title (``"Mutation tests"`` -> ``mutation-tests``)."""
    base = re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-") or "section"
    anchor, n = base, 2
    while anchor in used:
        anchor, n = f"{base}-{n}", n + 1
    used.add(anchor)
    return anchor


def _toc_entry(s: Section, anchor: str) -> str:
    """Table-of-contents line; a section with figures lists them, so a reader can jump to one."""
    sub = ""
    if s.figures:
        sub = "<ul>" + "".join(f'<li><a href="#{_esc(_figure_anchor(f))}">{_esc(f.name.replace("_", " "))}'
                               "</a></li>" for f in s.figures) + "</ul>"
    return f'<li><a href="#{_esc(anchor)}">{_esc(s.title)}</a>{sub}</li>'


def render_html(sections: Sequence[Section], title: str = "rotorstab validation report") -> str:
    """One self-contained HTML page (inline CSS, base64 images, no external resources).

    Parameters
    ----------
    sections : sequence of Section
    title : str
        Page title and top heading (escaped).

    Returns
    -------
    str
        The HTML document.
    """
    parts = []
    toc = []
    used: set[str] = set()
    for i, s in enumerate(sections):
        if not isinstance(s, Section):
            raise ReportError(f"sections[{i}] is a {type(s).__name__}, not a Section")
        anchor = _section_anchor(s.title, used)
        toc.append(_toc_entry(s, anchor))
        body = [f'<section id="{_esc(anchor)}"><h2>{_esc(s.title)}</h2>']
        if s.html_body:
            body.append(s.html_body)
        body.extend(f"<p>{_esc(p)}</p>" for p in s.paragraphs)
        if s.bullets:
            body.append("<ul>" + "".join(f"<li>{_esc(b)}</li>" for b in s.bullets) + "</ul>")
        body.extend(_render_table(t) for t in s.tables)
        body.extend(_render_figure(f) for f in s.figures)
        body.append("</section>")
        parts.append("\n".join(body))
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n"
        '<meta name="viewport" content="width=device-width, initial-scale=1"/>\n'
        f"<title>{_esc(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
        f"<h1>{_esc(title)}</h1>\n<nav><ul>{''.join(toc)}</ul></nav>\n"
        + "\n".join(parts)
        + "\n</body>\n</html>\n"
    )


# ---------------------------------------------------------------------------------------
# file output (the only functions that write)
# ---------------------------------------------------------------------------------------
def save_figures(figures: Mapping[str, Figure], directory: str | Path) -> list[Path]:
    """Write every figure as ``<name>.png`` and ``<name>.svg`` into ``directory``.

    The directory is created if needed; names are sanitised to ``[A-Za-z0-9_.-]``.

    Returns
    -------
    list[Path]
        Written paths, PNG then SVG per figure, in the report order.
    """
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for name in _ordered_figure_names(figures):
        fig = figures[name]
        if not isinstance(fig, Figure):
            raise ReportError(f"figure {name!r} is a {type(fig).__name__}, not a matplotlib Figure")
        if not isinstance(fig.canvas, FigureCanvasAgg):
            FigureCanvasAgg(fig)
        stem = _safe_name(name)
        for ext, kw in (("png", {"dpi": SAVE_DPI}), ("svg", {})):
            p = out / f"{stem}.{ext}"
            fig.savefig(p, format=ext, **kw)
            written.append(p)
    return written


def write_report(directory: str | Path, html: str, filename: str = "report.html") -> Path:
    """Write the rendered HTML to ``directory/filename`` (UTF-8) and return the path."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    p = out / filename
    p.write_text(html, encoding="utf-8")
    return p
