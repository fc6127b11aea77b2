"""Figures of the reports, one module per family, all built from plain JSON-able result dicts.

- :mod:`~comparisons.report.figures.style`: the input error, colours, readers of stored values
  and the shared axes styling;
- :mod:`~comparisons.report.figures.linear_plots`: multipliers, stability map, Campbell diagram,
  mesh convergence (the linear periodic model);
- :mod:`~comparisons.report.figures.agreement_plots`: exponents over speed, time history, step
  convergence, mutation tests (linear model against the multibody model);
- :mod:`~comparisons.report.figures.campaign_plots`: the figures of ``rotorstab campaign``;
- :mod:`~comparisons.report.figures.rig_plots`: tap test, run-up waterfall, order cuts, ramp rates.

Every public ``plot_*`` function takes exactly the dict produced by the ``to_dict()`` of a
result object (the same data stored in ``results.json``), so that ``rotorstab report DIR``
can rebuild every figure without recomputing anything; the agreement figures take the typed
``validate`` results (:mod:`comparisons.results.validate_results`) and read that dict with
the type's ``from_dict``. Complex numbers are ``[re, im]``
lists; ``None`` and NaN are accepted wherever a float is expected and mean "failed / not
available".

Each function returns a new :class:`matplotlib.figure.Figure` built with the
object-oriented API (``Figure()`` + ``FigureCanvasAgg``): no pyplot global state, nothing
is shown, nothing is saved. Saving is the job of :mod:`comparisons.report.html`.

A missing required key or malformed data raises :class:`PlotError` (a ``ValueError``)
naming the key (for the agreement figures: :class:`~comparisons.results.schema.SchemaError`
naming the key path). Optional keys are simply skipped. The plot functions are re-exported here, so
``from comparisons.report import figures; figures.plot_campbell(...)`` reads every family.
"""

from comparisons.report.figures.agreement_plots import (
    plot_exponents_vs_speed,
    plot_mutations,
    plot_step_convergence,
    plot_time_history,
)
from comparisons.report.figures.campaign_plots import (
    plot_campaign_mbs_agreement,
    plot_campaign_parameter_effects,
    plot_campaign_sensitivity,
    plot_instability_probability,
)
from comparisons.report.figures.linear_plots import (
    excitation_crossings,
    plot_campbell,
    plot_convergence_table,
    plot_multipliers,
    plot_stability_map,
)
from comparisons.report.figures.rig_plots import plot_order_cuts, plot_ramp_rates, plot_taptest_frf, plot_waterfall
from comparisons.report.figures.style import PlotError, speed_bands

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
    "plot_taptest_frf",
    "plot_waterfall",
    "plot_order_cuts",
    "plot_ramp_rates",
]
