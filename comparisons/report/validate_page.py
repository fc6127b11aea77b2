"""The ``validate`` report page: figures and sections built from a ``validate`` results dict.

Workflow used by the CLI (``rotorstab validate`` / ``rotorstab report DIR``)::

    figures = build_validation_figures(results)          # dict[str, Figure], no I/O
    sections = build_validation_report(results, figures)  # list[Section], no I/O
    html = render_html(sections, title="rotorstab validation")
    save_figures(figures, out_dir)                       # writes <name>.png and <name>.svg
    write_report(out_dir, html)                          # writes report.html

``results`` is the ``validate`` payload (schema :data:`comparisons.results.schema.SCHEMA`)
stored in ``results.json``. This module decides what the page shows and in which order;
rendering, escaping and file output are :mod:`comparisons.report.html`.
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Mapping, Sequence
from functools import partial
from typing import Any

from matplotlib.figure import Figure

from comparisons.report import figures as plotting
from comparisons.report.html import (
    ReportError,
    Section,
    Table,
    embed_figure,
    esc,
    fmt,
    fmt_complex,
    kv_table,
    num,
    safe_name,
)
from comparisons.results.schema import SCHEMA

__all__ = [
    "build_validation_figures",
    "build_validation_report",
    "VALIDATE_KIND",
    "FIGURE_ORDER",
    "SWEEP_EXTRAS",
    "SWEEP_ONLY_NOTE",
    "FORCED_AMPLITUDE_RTOL",
    "FORCED_PHASE_TOL_DEG",
    "figure_caption",
    "ordered_figure_names",
]

#: ``kind`` of the results payload this module renders (its ``schema`` is :data:`SCHEMA`).
VALIDATE_KIND = "validate"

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


def _speed_of(name: str) -> float:
    """Speed in a figure key like ``multipliers_1125`` or ``multipliers_1125rpm`` (NaN if none)."""
    mt = re.search(r"(\d+(?:\.\d+)?)", name)
    return float(mt.group(1)) if mt else math.nan


def figure_caption(name: str) -> str:
    """Caption of figure ``name``: its :data:`FIGURE_ORDER` entry, a multipliers caption, or the key in words."""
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


def ordered_figure_names(figures: Mapping[str, Any]) -> list[str]:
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
    zetas = [num(z) for z in m.get("damping_ratios") or []]
    factors = [num(f) for f in m.get("asymmetry_factors") or []]
    cfg = results.get("config") if isinstance(results.get("config"), Mapping) else {}
    damping = cfg.get("damping") if isinstance(cfg.get("damping"), Mapping) else {}
    own = num(damping.get("modal_damping_ratio"))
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
        ``time_history``, ``step_convergence``, ``convergence_table``, in the report order
        of :func:`ordered_figure_names`.
    """
    if not isinstance(results, Mapping):
        raise ReportError(f"results must be a dict, got {type(results).__name__}")
    jobs: list[tuple[str, Any, Any]] = []
    if results.get("map") is not None:
        jobs.append(("stability_map", plotting.plot_stability_map, results["map"]))
    mult = results.get("multipliers")
    if isinstance(mult, Mapping):
        for key, stab in mult.items():
            jobs.append((f"multipliers_{safe_name(key)}", plotting.plot_multipliers, stab))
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
    # in report order, so that save_figures writes them in the order the page shows them
    return {k: figures[k] for k in ordered_figure_names(figures)}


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
            facts.append(f"{label}: {esc(fmt(v))}")
    mld = summary.get("max_leading_delta_1_s")
    if mld is not None:
        t = tol.get("leading_exponent_1_s")
        extra = f" (tolerance {esc(fmt(t))} 1/s)" if t is not None else ""
        facts.append(f"max |&Delta; leading Re &rho;|: {esc(fmt(num(mld), '.3e'))} 1/s{extra}")
    created = results.get("created_utc")
    body = (
        f'<div class="verdict {cls}"><span class="label">Verdict</span>'
        f'<span class="value">{esc(verdict)}</span></div>'
        + (f'<p class="facts">{" &middot; ".join(facts)}</p>' if facts else "")
        + (f'<p class="meta">created {esc(created)} (UTC)</p>' if created else "")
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
                     key=lambda e: (num(e.get("speed_rpm")) if math.isfinite(num(e.get("speed_rpm")))
                                    else math.inf))
    for e in entries:
        hill = e.get("hill") if isinstance(e.get("hill"), Mapping) else {}
        flo = e.get("floquet") if isinstance(e.get("floquet"), Mapping) else {}
        ide = e.get("identified") if isinstance(e.get("identified"), Mapping) else {}
        verdict = str(e.get("verdict", e.get("status", "")))
        sp = num(e.get("speed_rpm"))
        rows.append((
            fmt(sp, ".1f"),
            fmt(num(hill.get("max_real_exponent"))),
            fmt(num(flo.get("max_real_exponent"))),
            fmt(num(flo.get("max_multiplier_modulus")), ".7f"),
            fmt(num(ide.get("max_real_exponent"))),
            fmt(num(ide.get("error_estimate")), ".2e"),
            fmt(num(e.get("leading_delta_re_1_s")), ".3e"),
            fmt(e.get("predicted_stable")),
            fmt(e.get("identified_stable")),
            verdict,
            str(e.get("message") or ""),
        ))
        classes.append({"agree": "good", "disagree": "bad", "failed": "failed"}.get(verdict, ""))
        for mt in e.get("matched") or []:
            if isinstance(mt, Mapping):
                matched_rows.append((fmt(sp, ".1f"), fmt_complex(mt.get("predicted")),
                                     fmt_complex(mt.get("identified")),
                                     fmt(num(mt.get("delta_re_1_s")), ".3e")))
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
        rows.append((str(mt.get("name", "")), fmt(flagged),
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
        return f"{esc(steps[0])} and {esc(steps[1])} steps per period"
    n1, n2 = steps
    return (f"{esc(n1 // 2)} and {esc(n1)} steps per period, and {esc(n1)} and {esc(n2)} where the identified "
            f"leading |Re \u03c1| is below {fmt(margin)} 1/s (near a stability boundary; each speed's "
            "steps are in its row of results.json)")


def _method_section(tol: Mapping[str, Any], settings: Mapping[str, Any]) -> Section:
    """What is compared, and the acceptance limits (from results['tolerances'])."""
    steps = settings.get("steps_per_period") or ["?", "?"]
    paras = (
        "At every speed the linear periodic model (Floquet multipliers; Hill exponents alongside) is compared "
        "with an independent Exudyn multibody model of the same tube and rigid two-blade rotor, whose "
        "gyroscopic and parametric terms come from rigid-body kinematics alone. The multibody model is "
        f"integrated at constant speed from {esc(settings.get('trajectories') or 'several')} tiny random initial "
        f"states over {esc(settings.get('periods', '?'))} parameter periods at {_step_text(steps, settings)}; "
        "the monodromy is identified from stroboscopic samples "
        "(full-state DMD) and the O(h^2) step error removed by Richardson extrapolation.",
        f"A speed agrees when the leading exponent is within {fmt(tol.get('leading_exponent_1_s'))} 1/s of "
        f"Floquet, every exponent with Re \u03c1 > {fmt(tol.get('exponent_window_1_s'))} 1/s is within "
        f"{fmt(tol.get('exponent_1_s'))} 1/s, the matched Floquet mode shapes have MAC >= "
        f"{fmt(tol.get('mode_mac_min'))}, and the stable/unstable verdicts are identical (a predicted "
        f"|Re \u03c1| < {fmt(tol.get('marginal_1_s'))} 1/s counts as marginal).",
    )
    return Section("What is compared", paragraphs=paras)


def _beam_section(beam: Mapping[str, Any]) -> Section:
    """Beam-element tube (Exudyn ObjectBeamGeometricallyExact) vs its same-mesh Floquet model."""
    rows = []
    for p in beam["speeds"]:
        rows.append((fmt(p.get("speed_rpm"), ".2f"), esc(p.get("role", "")),
                     fmt(p.get("predicted_leading_1_s"), ".6f"), fmt(p.get("identified_leading_1_s"), ".6f"),
                     fmt(p.get("leading_difference_1_s"), ".2e"), "agree" if p.get("agree") else "disagree"))
    t1 = Table(columns=("speed [rpm]", "role", "Floquet same mesh [1/s]", "identified [1/s]", "difference [1/s]",
                        "verdict"), rows=tuple(rows), caption="Leading exponent, beam-element tube")
    conv = beam.get("convergence", {})
    crow = [(esc(str(r.get("n_elements"))), fmt(r.get("f1_hz"), ".4f"), fmt(r.get("f2_hz"), ".4f"))
            for r in conv.get("rows", [])]
    tables = [t1]
    if crow:
        tables.append(Table(columns=("elements", "f1 [Hz]", "f2 [Hz]"), rows=tuple(crow),
                            caption="Beam-element tube convergence (shear-flexible; converges from above)"))
    band = beam.get("band") or {}
    para = (f"{beam.get('n_elements')} ObjectBeamGeometricallyExact elements, lumped lateral dashpots "
            f"{beam.get('dashpot_n_s_m')} N s/m (first-mode damping "
            f"{100 * float(beam.get('first_mode_damping_ratio', float('nan'))):.2f} %); same-mesh unstable band "
            f"{fmt(band.get('lower_rpm'), '.2f')}-{fmt(band.get('upper_rpm'), '.2f')} rpm.")
    return Section("Second tube: Exudyn beam elements", paragraphs=(para,), tables=tuple(tables))


def _settings_section(results: Mapping[str, Any], speeds: Any) -> Section | None:
    """Tolerances, settings, software, configuration and the per-speed integration settings."""
    tables = [t for t in (
        kv_table(results.get("tolerances"), "Tolerances"),
        kv_table(results.get("settings"), "Settings"),
        kv_table(results.get("software"), "Software versions"),
        kv_table(results.get("config"), "Configuration"),
    ) if t is not None]
    per_speed_settings = []
    if isinstance(speeds, Sequence):
        for e in speeds:
            st = e.get("settings") if isinstance(e, Mapping) else None
            if isinstance(st, Mapping):
                per_speed_settings.append((fmt(num(e.get("speed_rpm")), ".1f"),
                                           fmt(num(st.get("step_s")), ".3g"),
                                           fmt(num(st.get("duration_s")), ".4g"),
                                           fmt(num(st.get("amplitude_m")), ".3g"),
                                           fmt(st.get("periods"))))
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
                    rows.append((fmt(sp, ".1f"), esc(name), esc(dn), None, None, None, None, None, None,
                                 "unstable: no steady state"))
                    classes.append("failed")
                    continue
                rel, dph = m / a - 1.0, (mph - ph + 180.0) % 360.0 - 180.0
                ok = abs(rel) <= FORCED_AMPLITUDE_RTOL and abs(dph) <= FORCED_PHASE_TOL_DEG
                rows.append((fmt(sp, ".1f"), esc(name), esc(dn), fmt(a, ".4e"), fmt(m, ".4e"), fmt(rel, ".2e"),
                             fmt(ph, ".3f"), fmt(mph, ".3f"), fmt(dph, ".3f"), "agree" if ok else "disagree"))
                classes.append("good" if ok else "bad")
    t = Table(columns=("speed [rpm]", "sensor", "direction", "linear |A| [m]", "multibody |A| [m]", "rel. error",
                       "linear phase [deg]", "multibody phase [deg]", "phase error [deg]", "verdict"),
              rows=tuple(rows), caption="1x unbalance response per station and direction", row_classes=tuple(classes))
    para = (f"Static unbalance U = {fmt(f.get('unbalance_kg_m'), '.3g')} kg m. The multibody model runs at constant "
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
    own = {k: embed_figure(figures[k], k, figure_caption(k)) for k in _SECTION_FIGURES
           if k in figures and has_mutations}
    embedded = [embed_figure(figures[k], k, figure_caption(k))
                for k in ordered_figure_names(figures) if k not in own]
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
