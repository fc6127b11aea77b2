"""The ``validate`` report page: figures and sections built from the ``validate`` results.

Workflow used by the CLI (``rotorstab validate`` / ``rotorstab report DIR``)::

    figures = build_validation_figures(results)          # dict[str, Figure], no I/O
    sections = build_validation_report(results, figures)  # list[Section], no I/O
    html = render_html(sections, title="rotorstab validation")
    save_figures(figures, out_dir)                       # writes <name>.png and <name>.svg
    write_report(out_dir, html)                          # writes report.html

``results`` is a :class:`comparisons.results.validate_results.ValidateResults` (or the
``results.json`` object, read into one once at the entry of each ``build_*`` function, which
raises :class:`ReportError` naming the key path of a malformed payload). This module decides
what the page shows and in which order, never whether something agrees: every verdict on the
page is the one the harness stored. Rendering, escaping and file output are
:mod:`comparisons.report.html`.
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Mapping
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
from comparisons.results.schema import SchemaError
from comparisons.results.verdict_words import AGREE, DISAGREE, FAILED, NO_STEADY_STATE, NOT_RESOLVED
from comparisons.results.validate_results import (ABSENT, VALIDATE_KIND, BeamCheckRecord, ForcedRecord, Mutation,
                                                  SpeedPoint, ValidateResults, ValidateSettings, ValidateTolerances)

__all__ = [
    "build_validation_figures",
    "build_validation_report",
    "VALIDATE_KIND",
    "FIGURE_ORDER",
    "SWEEP_EXTRAS",
    "SWEEP_ONLY_NOTE",
    "beam_section",
    "forced_section",
    "figure_caption",
    "ordered_figure_names",
]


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


def _typed(results: ValidateResults | Mapping[str, Any]) -> ValidateResults:
    """The results as :class:`ValidateResults` (a ``results.json`` object is read once, here)."""
    if isinstance(results, ValidateResults):
        return results
    if not isinstance(results, Mapping):
        raise ReportError(f"results must be ValidateResults or a results.json dict, got {type(results).__name__}")
    try:
        return ValidateResults.from_dict(results)
    except SchemaError as exc:
        raise ReportError(f"results are not a validate payload: {exc}") from exc


def _present(v: Any) -> Any:
    """A stored value for a cell: an absent key shows like a null (an em dash)."""
    return None if v is ABSENT else v


def _campbell_band_origins(results: ValidateResults) -> list | None:
    """Band origins (``linear_models.band_origin``) for the Campbell figure of the described rotor.

    The results' own ``band_origins`` are used as they are. Otherwise the map's nested
    ``band_origins[damping][factor]`` is read at the description's own cell: its modal
    damping ratio and f_dJ = 1 (or the only cell of a one-cell map). None when neither exists.
    """
    if results.band_origins is not ABSENT:
        return list(results.band_origins)
    m = results.map
    if m is ABSENT or m.band_origins is ABSENT:
        return None
    own = results.modal_damping_ratio
    own = math.nan if own is None else float(own)
    iz = next((i for i, z in enumerate(m.damping_ratios) if math.isclose(z, own, rel_tol=1e-9)),
              0 if len(m.damping_ratios) == 1 else None)
    ia = next((i for i, f in enumerate(m.asymmetry_factors) if math.isclose(f, _OWN_ASYMMETRY_FACTOR)),
              0 if len(m.asymmetry_factors) == 1 else None)
    row = m.band_origins[iz] if iz is not None and iz < len(m.band_origins) else None
    if ia is None or row is None or ia >= len(row):
        warnings.warn("map band_origins has no cell for the described damping ratio and f_dJ = 1; "
                      "the Campbell figure shows no band origins", stacklevel=3)
        return None
    return row[ia]


def build_validation_figures(results: ValidateResults | Mapping[str, Any]) -> dict[str, Figure]:
    """Every figure that can be rebuilt from the ``validate`` results.

    Parts the results do not hold are skipped; a part that fails to plot (``PlotError``) is
    skipped with a warning so that one bad entry does not lose the whole report.

    Returns
    -------
    dict[str, Figure]
        Keys among ``stability_map``, ``multipliers_<rpm>`` (one per entry of
        ``results.multipliers``), ``exponents_vs_speed``, ``campbell``, ``time_history``,
        ``step_convergence``, ``mutations``, in the report order of :func:`ordered_figure_names`.
    """
    r = _typed(results)
    # the agreement figures draw the typed parts; the linear-model figures draw the parts kept as data
    jobs: list[tuple[str, Any, Any]] = []
    if r.map is not ABSENT:
        jobs.append(("stability_map", plotting.plot_stability_map, r.map.to_dict()))
    if r.multipliers is not ABSENT:
        for key, mset in r.multipliers.items():
            jobs.append((f"multipliers_{safe_name(key)}", plotting.plot_multipliers, mset.to_dict()))
    if r.speeds:
        jobs.append(("exponents_vs_speed", plotting.plot_exponents_vs_speed, r))
    if r.campbell is not ABSENT:
        jobs.append(("campbell", partial(plotting.plot_campbell, band_origins=_campbell_band_origins(r)),
                     r.campbell.to_dict()))
    if r.time_history is not ABSENT:
        jobs.append(("time_history", plotting.plot_time_history, r.time_history))
    if r.step_convergence is not ABSENT:
        jobs.append(("step_convergence", plotting.plot_step_convergence, r.step_convergence))
    if r.mutations:
        jobs.append(("mutations", plotting.plot_mutations, r))

    figures: dict[str, Figure] = {}
    for name, fn, part in jobs:
        try:
            figures[name] = fn(part)
        except plotting.PlotError as exc:
            warnings.warn(f"figure {name!r} skipped: {exc}", stacklevel=2)
    # in report order, so that save_figures writes them in the order the page shows them
    return {k: figures[k] for k in ordered_figure_names(figures)}


# ---------------------------------------------------------------------------------------
# sections
# ---------------------------------------------------------------------------------------
#: Fields only a full validation run writes (``rotorstab validate --sweep-only`` writes none).
SWEEP_EXTRAS = ValidateResults.EXTRAS
SWEEP_ONLY_NOTE = ("Sweep only (rotorstab validate --sweep-only): the paper-grid map, Campbell diagram, "
                   "multipliers, time history, step study, findings and mutation tests were not computed.")
#: Row class of each verdict word the harness stores (per speed, per forced-response cell).
VERDICT_CLASS = {AGREE: "good", DISAGREE: "bad", NOT_RESOLVED: "failed", FAILED: "failed", NO_STEADY_STATE: "failed"}


def _verdict_section(results: ValidateResults) -> Section:
    summary = results.summary
    cls = {"confirmed": "good", "not confirmed": "bad"}.get(summary.verdict, "unknown")
    counts = (("speeds", summary.n_speeds), ("agree", summary.n_agree), ("not resolved", _present(summary.n_not_resolved)),
              ("failed", summary.n_failed))
    facts = [f"{label}: {esc(fmt(v))}" for label, v in counts if v is not None]
    if summary.max_leading_delta_1_s is not None:
        t = results.tolerances.leading_exponent_1_s
        facts.append(f"max |&Delta; leading Re &rho;|: {esc(fmt(num(summary.max_leading_delta_1_s), '.3e'))} 1/s "
                     f"(tolerance {esc(fmt(t))} 1/s)")
    body = (
        f'<div class="verdict {cls}"><span class="label">Verdict</span>'
        f'<span class="value">{esc(summary.verdict)}</span></div>'
        f'<p class="facts">{" &middot; ".join(facts)}</p>'
        + (f'<p class="meta">created {esc(results.created_utc)} (UTC)</p>' if results.created_utc else "")
    )
    bands = plotting.speed_bands(results.unstable_bands_rpm)
    paragraphs = ["Predicted unstable speed bands: "
                  + (", ".join(f"{lo:.0f}-{hi:.0f} rpm" for lo, hi in bands) if bands else "none") + "."]
    if results.sweep_only:
        paragraphs.append(SWEEP_ONLY_NOTE)
    return Section("Summary", paragraphs=paragraphs, html_body=body)


def _leading(block: Any, name: str) -> Any:
    """``block.name`` for a cell, None when the block is absent (a failed point)."""
    return None if block is ABSENT else getattr(block, name)


def _speed_table(speeds: tuple[SpeedPoint, ...]) -> tuple[Table, Table | None]:
    cols = ("speed [rpm]", "Hill max Re \u03c1 [1/s]", "Floquet max Re \u03c1 [1/s]", "max |\u03bc|",
            "identified max Re \u03c1 [1/s]", "id. error est. [1/s]", "\u0394 lead (id \u2212 Floquet) [1/s]",
            "predicted stable", "identified stable", "verdict", "message", "judged window [1/s]",
            "tolerance lead / others [1/s]", "judged / not resolved")
    rows, classes, matched_rows = [], [], []
    entries = sorted(speeds, key=lambda e: e.speed_rpm if math.isfinite(e.speed_rpm) else math.inf)
    for e in entries:
        verdict = e.status if e.verdict is ABSENT else e.verdict
        sp = num(e.speed_rpm)
        tol = _present(e.tolerances)
        rows.append((
            fmt(sp, ".1f"),
            fmt(num(_leading(e.hill, "max_real_exponent"))),
            fmt(num(_leading(e.floquet, "max_real_exponent"))),
            fmt(num(_leading(e.floquet, "max_multiplier_modulus")), ".7f"),
            fmt(num(_leading(e.identified, "max_real_exponent"))),
            fmt(num(_leading(e.identified, "error_estimate")), ".2e"),
            fmt(num(_present(e.leading_delta_re_1_s)), ".3e"),
            fmt(_present(e.predicted_stable)),
            fmt(_present(e.identified_stable)),
            verdict,
            e.message,
            f"Re \u03c1 > {fmt(tol.exponent_window_1_s)}" if tol is not None else None,
            f"{fmt(tol.leading_exponent_1_s)} / {fmt(tol.exponent_1_s)}" if tol is not None else None,
            (f"{e.n_judged} / {e.n_not_resolved}" if _present(e.n_judged) is not None else None),
        ))
        classes.append(VERDICT_CLASS.get(verdict, ""))
        for mt in e.matched or ():
            resolved = _present(mt.resolved)
            matched_rows.append((fmt(sp, ".1f"), fmt_complex(mt.predicted), fmt_complex(mt.identified),
                                 fmt(num(mt.delta_re_1_s), ".3e"), fmt(mt.judged),
                                 fmt(num(_present(mt.error_estimate_1_s)), ".2e"),
                                 None if resolved is None else ("yes" if resolved else NOT_RESOLVED),
                                 fmt(num(_present(mt.mac)), ".6f"),
                                 fmt(num(_present(mt.mode_error_estimate)), ".1e"),
                                 None if _present(mt.mode_resolved) is None
                                 else ("yes" if mt.mode_resolved else NOT_RESOLVED)))
    main = Table(cols, rows, caption="Leading characteristic exponent per speed", row_classes=classes)
    matched = None
    if matched_rows:
        matched = Table(("speed [rpm]", "predicted \u03c1 [1/s]", "identified \u03c1 [1/s]",
                         "\u0394 Re \u03c1 [1/s]", "judged", "id. error est. [1/s]", "resolved", "MAC",
                         "shape error est. [1 \u2212 MAC]", "shape resolved"), matched_rows,
                        caption="Matched exponents (predicted Floquet vs identified)", collapsed=True)
    return main, matched


def _mutation_table(mutations: tuple[Mutation, ...]) -> Table:
    rows, classes = [], []
    for mt in mutations:
        bands = plotting.speed_bands(mt.band_rpm)
        rows.append((mt.name, fmt(mt.flagged), ", ".join(f"{lo:.0f}-{hi:.0f}" for lo, hi in bands) or "\u2014",
                     mt.note))
        classes.append("good" if mt.flagged else "bad")
    return Table(("mutation", "flagged", "unstable band [rpm]", "note"), rows,
                 caption="Mutation tests: a deliberately broken model must be flagged",
                 row_classes=classes)


def _step_text(steps: list, margin: float | None) -> str:
    """Which step pair each speed used (screened runs start with the half steps)."""
    if margin is None:
        return f"{esc(steps[0])} and {esc(steps[1])} steps per period"
    n1, n2 = steps
    return (f"{esc(n1 // 2)} and {esc(n1)} steps per period, and {esc(n1)} and {esc(n2)} where the identified "
            f"leading |Re \u03c1| is below {fmt(margin)} 1/s (near a stability boundary; each speed's "
            "steps are in its row of results.json)")


def _method_section(tol: ValidateTolerances, settings: ValidateSettings) -> Section:
    """What is compared, and the acceptance limits (from the results' tolerances)."""
    paras = (
        "At every speed the linear periodic model (Floquet multipliers; Hill exponents alongside) is compared "
        "with an independent Exudyn multibody model of the same tube and rigid two-blade rotor, whose "
        "gyroscopic and parametric terms come from rigid-body kinematics alone. The multibody model is "
        f"integrated at constant speed from {esc(settings.trajectories or 'several')} tiny random initial "
        f"states over {esc(settings.periods)} parameter periods at "
        f"{_step_text(settings.steps_per_period, _present(settings.screen_margin_1_s))}; "
        "the monodromy is identified from stroboscopic samples "
        "(full-state DMD) and the O(h^2) step error removed by Richardson extrapolation.",
        f"A speed agrees when the leading exponent is within {fmt(tol.leading_exponent_1_s)} 1/s of "
        f"Floquet, every exponent with Re \u03c1 > {fmt(tol.exponent_window_1_s)} 1/s is within "
        f"{fmt(tol.exponent_1_s)} 1/s, the matched Floquet mode shapes have MAC >= "
        f"{fmt(tol.mode_mac_min)}, and the stable/unstable verdicts are identical (a predicted "
        f"|Re \u03c1| < {fmt(tol.marginal_1_s)} 1/s counts as marginal).",
    )
    return Section("What is compared", paragraphs=paras)


def beam_section(beam: BeamCheckRecord) -> Section:
    """Beam-element tube (Exudyn ObjectBeamGeometricallyExact) vs its same-mesh Floquet model.

    The verdict column is the check's own (``agree`` per speed in ``beam_check.json``).
    """
    rows = [(fmt(p.speed_rpm, ".2f"), esc(p.role), fmt(p.predicted_leading_1_s, ".6f"),
             fmt(p.identified_leading_1_s, ".6f"), fmt(p.leading_difference_1_s, ".2e"),
             AGREE if p.agree else DISAGREE) for p in beam.speeds]
    t1 = Table(columns=("speed [rpm]", "role", "Floquet same mesh [1/s]", "identified [1/s]", "difference [1/s]",
                        "verdict"), rows=tuple(rows), caption="Leading exponent, beam-element tube")
    crow = [(esc(str(n)), fmt(f1, ".4f"), fmt(f2, ".4f")) for n, f1, f2 in beam.convergence_rows]
    tables = [t1]
    if crow:
        tables.append(Table(columns=("elements", "f1 [Hz]", "f2 [Hz]"), rows=tuple(crow),
                            caption="Beam-element tube convergence (shear-flexible; converges from above)"))
    lo, hi = beam.band_rpm if beam.band_rpm is not None else (None, None)
    zeta = num(beam.first_mode_damping_ratio)
    para = (f"{beam.n_elements} ObjectBeamGeometricallyExact elements, lumped lateral dashpots "
            f"{beam.dashpot_n_s_m} N s/m (first-mode damping {fmt(100 * zeta, '.2f')} %); same-mesh unstable band "
            f"{fmt(lo, '.2f')}-{fmt(hi, '.2f')} rpm.")
    return Section("Second tube: Exudyn beam elements", paragraphs=(para,), tables=tuple(tables))


def _settings_section(results: ValidateResults) -> Section:
    """Tolerances, settings, software, configuration and the per-speed integration settings."""
    tables = [t for t in (
        kv_table(results.tolerances.to_dict(), "Tolerances"),
        kv_table(results.settings.to_dict(), "Settings"),
        kv_table(results.software, "Software versions"),
        kv_table(results.config, "Configuration"),
    ) if t is not None]
    per_speed_settings = [(fmt(num(e.speed_rpm), ".1f"), fmt(e.settings.step_s, ".3g"),
                           fmt(num(e.settings.duration_s), ".4g"), fmt(num(e.settings.amplitude_m), ".3g"),
                           fmt(e.settings.periods))
                          for e in results.speeds if e.settings is not ABSENT]
    if per_speed_settings:
        tables.append(Table(("speed [rpm]", "steps [s]", "duration [s]", "amplitude [m]", "periods"),
                            per_speed_settings, caption="Time-integration settings per speed",
                            collapsed=True))
    return Section("Settings, tolerances and software", tables=tables)


def forced_section(f: ForcedRecord) -> Section:
    """Steady 1x unbalance response: multibody at constant speed vs harmonic balance (``rotorstab forced --mbs``).

    Errors and verdicts are the harness's (``amplitude_rel_error``, ``phase_error_deg``,
    ``mbs_verdict`` and the ``tolerances`` they were judged with); this only shows them.
    """
    if not f.has_mbs:
        raise ReportError("forced response without the multibody runs: nothing to compare")
    rows, classes = [], []
    for k, sp in enumerate(f.speeds_rpm):
        for si, name in enumerate(f.sensor_names):
            for di, dn in enumerate(f.directions):
                verdict = f.mbs_verdict[si][di][k]
                classes.append(VERDICT_CLASS.get(verdict, ""))
                if verdict == NO_STEADY_STATE:
                    rows.append((fmt(sp, ".1f"), esc(name), esc(dn), None, None, None, None, None, None, verdict))
                    continue
                rows.append((fmt(sp, ".1f"), esc(name), esc(dn), fmt(f.amplitude_m[si][di][k], ".4e"),
                             fmt(f.mbs_amplitude_m[si][di][k], ".4e"), fmt(f.amplitude_rel_error[si][di][k], ".2e"),
                             fmt(f.phase_deg[si][di][k], ".3f"), fmt(f.mbs_phase_deg[si][di][k], ".3f"),
                             fmt(f.phase_error_deg[si][di][k], ".3f"), verdict))
    t = Table(columns=("speed [rpm]", "sensor", "direction", "linear |A| [m]", "multibody |A| [m]", "rel. error",
                       "linear phase [deg]", "multibody phase [deg]", "phase error [deg]", "verdict"),
              rows=tuple(rows), caption="1x unbalance response per station and direction", row_classes=tuple(classes))
    para = (f"Static unbalance U = {fmt(_present(f.unbalance_kg_m), '.3g')} kg m. The multibody model runs at "
            "constant speed from rest to steady state; amplitude and phase of the 1x order are demodulated with "
            "the tachometer angle over whole revolutions. Bounds: amplitude "
            f"{100 * f.amplitude_rtol:g} %, phase {f.phase_tol_deg:g} deg.")
    return Section("Forced response: multibody vs harmonic balance", paragraphs=(para,), tables=(t,))


def build_validation_report(results: ValidateResults | Mapping[str, Any],
                            figures: Mapping[str, Figure]) -> list[Section]:
    """Sections of the validation report (no file I/O; figures are embedded as PNG data).

    Parameters
    ----------
    results : ValidateResults or dict
        The ``validate`` results (a ``results.json`` object is read into
        :class:`ValidateResults` first; a malformed one is a :class:`ReportError` naming the
        key). Parts the results do not hold (the extras after ``--sweep-only``, the beam
        check, the forced response) are skipped.
    figures : dict[str, Figure]
        Usually :func:`build_validation_figures` ``(results)``. Known keys (see
        :data:`FIGURE_ORDER`) get their captions and order, others follow alphabetically.

    Returns
    -------
    list[Section]
        Summary (verdict banner), method, per-speed comparison, figures, findings, mutation
        tests, beam check, forced response, settings / tolerances / configuration / software.
    """
    r = _typed(results)
    sections = [_verdict_section(r), _method_section(r.tolerances, r.settings)]
    if r.speeds:
        main, matched = _speed_table(r.speeds)
        sections.append(Section("Prediction vs identification per speed",
                                tables=(main,) + ((matched,) if matched else ())))

    has_mutations = bool(r.mutations)
    # the mutation figure sits with its table; every other figure in "Figures"
    own = {k: embed_figure(figures[k], k, figure_caption(k)) for k in _SECTION_FIGURES
           if k in figures and has_mutations}
    embedded = [embed_figure(figures[k], k, figure_caption(k))
                for k in ordered_figure_names(figures) if k not in own]
    if embedded:
        sections.append(Section("Figures", figures=embedded))

    if r.findings:
        sections.append(Section("Findings (comparison with the paper)", bullets=list(r.findings)))

    if has_mutations:
        sections.append(Section("Mutation tests", tables=(_mutation_table(r.mutations),),
                                figures=tuple(own.values())))

    if r.beam_check is not ABSENT and r.beam_check.speeds:
        sections.append(beam_section(r.beam_check))

    if r.forced_response is not ABSENT and r.forced_response.has_mbs:
        sections.append(forced_section(r.forced_response))

    sections.append(_settings_section(r))
    return sections
