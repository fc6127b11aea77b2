"""The validation job: linear prediction, multibody sweep, extras and the written report.

No argparse here: :func:`run_validation` takes a description and settings and returns the
results as a :class:`comparisons.results.validate_results.ValidateResults` (points are written
under ``out`` as they finish, see :mod:`comparisons.harness.sweep`), built from typed parts
rather than by filling in a dict; :func:`write_outputs` writes its ``to_dict()`` as
``results.json``, the figures and ``report.html``; :func:`load_results` reads a stored
``results.json`` back into the same type.
"""

from __future__ import annotations

import dataclasses
import json
import platform
import time
import warnings
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from physical_description import Description
from physical_description.results import pairs_to_complex
from linear_models.rotor import parameter_period_s

from comparisons.results import defaults
from comparisons.results.jsonio import cplx, write_json
from comparisons.results.payload_fields import ABSENT
from comparisons.results.schema import SCHEMA, SchemaError, check
from comparisons.results.verdict_words import DISAGREE
from comparisons.results.validate_results import (VALIDATE_KIND, BeamCheckRecord, CampbellRecord, ForcedRecord, MapRecord,
                                                  MultiplierSet, Mutation, SpeedPoint, StepConvergence, TimeHistory,
                                                  ValidateResults, ValidateSettings, ValidateSummary,
                                                  ValidateTolerances)
from comparisons.harness.beam_check import with_current_names
from comparisons.harness.sweep import SideJob, SideResult, run_sweep, speed_key, validation_speeds
from comparisons.harness.verdicts import with_forced_verdicts
from comparisons.harness.validation import (CHECK_FRACTION, RESOLVE_MARGIN_1_S, STEPS_PER_MODE_CYCLE,
                                            Prediction, PredictionError, SimulationSettings, Tolerances, compare,
                                            fit_at_steps, identify_mbs, multibody_options, observation_channels,
                                            predict, predicted_near_boundary, step_plan)

if TYPE_CHECKING:
    from mbs_models.modal_channels import ModalChannels

__all__ = ["StoredResultsError", "run_validation", "validate_lock", "attach_stored_files", "write_outputs",
           "load_results", "rebuild_report", "judge_mutations", "FailedPrediction",
           "BandMap", "band_map"]



class StoredResultsError(ValueError):
    """A stored results directory cannot be read back (the message names the file)."""


# Speed at which the step-size convergence study and the time history are shown when the
# linear model predicts no band (the paper's "critical" speed).
FALLBACK_SHOW_SPEED_RPM = defaults.PAPER_SPEEDS_RPM[0]
#: Duration (s) and steps per T_P of the time-history figure.
TIME_HISTORY_S, TIME_HISTORY_STEPS = 8.0, 100
#: Step counts per T_P of the convergence study (each doubling quarters an O(h^2) error).
CONVERGENCE_STEPS = (50, 100, 200, 400, 800)
#: The step study shows how the identified exponent converges with the step; it runs the
#: default identification length, not a longer --periods of the sweep (400 periods at 800
#: steps each cost 58 s of a 60 s test for a figure; the h^2 convergence is the same).
STEP_STUDY_MAX_PERIODS = 15
#: A sweep point this close to the shown speed (rpm) is the shown speed (its runs are reused).
SAME_SPEED_RPM = 0.01


def _versions() -> dict:
    import exudyn
    import scipy

    from importlib.metadata import PackageNotFoundError, version

    try:
        own = version("rotorstab")
    except PackageNotFoundError:
        own = "uninstalled"
    return {"rotorstab": own, "numpy": np.__version__, "scipy": scipy.__version__,
            "exudyn": exudyn.__version__, "python": platform.python_version()}


# -- validate -------------------------------------------------------------------------
def _stab_payload(desc: Description, speed_rpm: float) -> MultiplierSet:
    """Floquet multipliers at one speed; on a fine mesh those of the point's converged modal basis
    (:func:`linear_models.fine_mesh.converged_basis`, as ``stability`` solves it): the full
    64-DOF mast took minutes here, with the Campbell diagram."""
    from linear_models.floquet import floquet
    from linear_models.mesh_policy import is_fine
    from linear_models.rotor import glider_system

    if is_fine(desc):
        from linear_models.fine_mesh import converged_basis

        r = floquet(converged_basis(desc, speed_rpm).builder(desc, speed_rpm))
    else:
        r = floquet(glider_system(desc, speed_rpm))
    mu = np.asarray(r.multipliers)
    return MultiplierSet(speed_rpm=speed_rpm, method="floquet", multipliers=cplx(mu), exponents_1_s=cplx(r.exponents),
                         max_real_exponent=float(r.max_real_exponent),
                         max_multiplier_modulus=float(np.max(np.abs(mu))), stable=not r.stability.is_unstable,
                         stability=r.stability.value)


def _time_history_run(desc: Description, speed: float, st: SimulationSettings,
                      channels: ModalChannels | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The time-history simulation (a side job of the sweep): tip times and horizontal displacement.

    ``channels``: the shown speed's modal channels (:func:`_show_channels`), whose tube the run uses."""
    from mbs_models.exudyn_model import TimeGrid, default_perturbation, simulate

    # Long enough for the damped modes (Re rho ~ -2 1/s) to die out so that the leading
    # mode's envelope is visible; the figure needs no Richardson accuracy, so a coarser step.
    grid = TimeGrid(duration_s=TIME_HISTORY_S, steps_per_period=TIME_HISTORY_STEPS, sample="stroboscopic")
    # the sweep's tube: on a fine mesh the Craig-Bampton tube of the point's channels
    r = simulate(desc, speed, grid, multibody_options(channels),
                 initial_beam_state=default_perturbation(desc, st.amplitude_m, seed=st.seed))
    return r.tip_times_s, r.tip_displacement_m[:, 0]


def _time_history(speed: float, t: np.ndarray, sig: np.ndarray, sigma: float) -> TimeHistory:
    """The time-history payload: the signal and the envelope of the identified leading exponent."""
    # envelope a exp(sigma t) anchored on the last third of the record (leading mode dominant)
    k0 = 2 * len(t) // 3
    a = float(np.max(np.abs(sig[k0:]) * np.exp(-sigma * t[k0:]))) if len(t) else 0.0
    stride = max(1, len(t) // 4000)
    return TimeHistory(speed_rpm=speed, t_s=t[::stride].tolist(), signal=sig[::stride].tolist(),
                       signal_label="tip displacement v (horizontal) [m]", envelope_t_s=t[::stride].tolist(),
                       envelope=(a * np.exp(sigma * t[::stride])).tolist(), identified_exponent_1_s=sigma)


def _show_channels(desc: Description, pred: Prediction) -> ModalChannels | None:
    """The modal channels of the shown speed, from its prediction (:func:`observation_channels`, the
    sweep's rule): the time history and the step study run on their tube. None on the paper mesh."""
    return observation_channels(desc, step_plan(pred))


def _step_study_run(desc: Description, speed: float, st: SimulationSettings, steps: int,
                    channels: ModalChannels | None = None) -> tuple[float, float]:
    """One step count of the step study (a side job): (step s, identified leading Re rho 1/s).

    A fine mesh is observed through the shown speed's modal channels (:func:`_show_channels`)."""
    idn, runs = fit_at_steps(desc, speed, steps, st, channels=channels, options=multibody_options(channels))
    return runs[0].step_s, float(idn.max_real_exponent)


def _step_convergence(speed: float, by_steps: dict[int, tuple[float, float]], reference: float) -> StepConvergence:
    """Step study payload from (step, leading exponent) per step count (CONVERGENCE_STEPS, all present)."""
    from mbs_models.identification import richardson

    h = [by_steps[n][0] for n in CONVERGENCE_STEPS]
    lead = [by_steps[n][1] for n in CONVERGENCE_STEPS]
    ext = float(richardson(lead[-2], lead[-1], h[-2], h[-1], order=2))
    return StepConvergence(speed_rpm=speed, step_s=h, steps_per_period=list(CONVERGENCE_STEPS),
                           leading_real_exponent_1_s=lead, extrapolated_1_s=ext, reference_1_s=reference)


def _mutation_predictions(desc: Description, name: str, speeds: list[float], harmonics: int | None,
                          speeds_grid: np.ndarray, map_basis: np.ndarray | None = None) -> tuple[list, list]:
    """A side job: the mutated model's predictions at the sweep speeds and its band map.

    A speed where the mutated model cannot be solved (:class:`PredictionError`: its monodromy
    is not finite) has the error's message in place of its prediction. ``map_basis``: on a
    fine mesh, the basis of the glider's own reduced band map (:attr:`ModalBuilder.basis`),
    on which the mutated model's band map is solved too; None: the full mesh.
    """
    from linear_models.mesh_policy import ProjectedBuilder
    from linear_models.stability_map import stability_map

    from comparisons.harness.mutations import MUTATIONS

    builder = MUTATIONS[name]
    preds = []
    for s in speeds:
        try:
            preds.append(predict(desc, s, harmonics=harmonics, system_builder=builder))
        except PredictionError as exc:  # the mutated model, not the harness: judged at that speed
            preds.append(FailedPrediction(speed_rpm=float(s), reason=str(exc)))
    # on a fine mesh the mutated model on the basis of the glider's own reduced map
    map_builder = builder if map_basis is None else ProjectedBuilder(builder, map_basis)
    m = stability_map(desc, [desc.damping.modal_damping_ratio], [1.0], speeds_grid, method="hill",
                      harmonics=harmonics, system_builder=map_builder)
    return preds, [list(b) for b in m.unstable_bands_rpm[0][0]]


@dataclasses.dataclass(frozen=True)
class FailedPrediction:
    """A mutated model's prediction that could not be computed at one speed (:class:`PredictionError`)."""

    speed_rpm: float
    reason: str


def judge_mutations(points: tuple[SpeedPoint, ...], tol: Tolerances,
                    computed: dict[str, tuple[list, list]]) -> tuple[Mutation, ...]:
    """Judge every ok point against each mutated model (``computed``: name -> predictions, bands).

    A speed where the mutated model could not be solved (:class:`FailedPrediction`) rejects it
    there: a model that cannot predict the measured, finite response is not consistent with it
    (the note says "prediction failed" and why)."""
    out = []
    ok = [p for p in points if p.ok]
    for name, (preds, band) in computed.items():
        # a resumed point carries its stored speed, matched to the requested one within speed_key's resolution
        by_speed = {speed_key(pr.speed_rpm): pr for pr in preds}
        flagged_at = []
        failed = []
        for p in ok:
            pred = by_speed[speed_key(p.speed_rpm)]
            if isinstance(pred, FailedPrediction):
                flagged_at.append(p.speed_rpm)
                failed.append(pred)
                continue
            ident = np.array(pairs_to_complex(p.identified.exponents_1_s, field="identified.exponents_1_s"))
            modes = p.identified.modes
            modes = np.array([[complex(*z) for z in col] for col in modes]).T if modes else None
            est = np.array([np.inf if e is None else e for e in p.identified.error_estimates], dtype=float)
            mest = p.identified.mode_error_estimates
            mest = None if mest is ABSENT or mest is None else np.array(
                [np.inf if e is None else e for e in mest], dtype=float)
            # rejected where it disagrees; an exponent or mode shape the identification did not
            # resolve rejects nothing (the same estimate makes it "not resolved" for the real model)
            if compare(pred, ident, tol, modes, est, mest).verdict == DISAGREE:
                flagged_at.append(p.speed_rpm)
        out.append(Mutation(name=name, flagged=bool(flagged_at), n_speeds_flagged=len(flagged_at),
                            flagged_at_rpm=flagged_at, band_rpm=band,
                            note=f"flagged at {len(flagged_at)} of {len(ok)} speeds; predicted band "
                            f"{', '.join(f'{a:.1f}-{b:.1f}' for a, b in band) or 'none'} rpm"
                            + (f"; rejected: prediction failed at {len(failed)} speed(s) ({failed[0].reason})"
                               if failed else "")))
    return tuple(out)


def validate_lock(out: Path):
    """The lock of one validate writing ``out`` (:class:`~comparisons.results.dir_lock.DirectoryLock`).

    Held from before the sweep until results.json and the report are written, so a second
    client on ``out`` is refused (exit 2, naming the lock) for the whole first run.
    """
    from comparisons.results.dir_lock import DirectoryLock

    return DirectoryLock(out, "validate", guards="work (points/, results.json, the report)")


def run_validation(desc: Description, out: Path | None, *, settings: SimulationSettings, tol: Tolerances,
                   harmonics: int | None = None, workers: int = 2, speeds=None, resume: bool = False, progress=None,
                   extras: bool = True, full_map: bool = True, scheduler: str | None = None,
                   lock_held: bool = False) -> ValidateResults:
    """The whole validation job (:func:`_validation_job`, same keywords) with ``out`` locked.

    One validate writes ``out`` at a time: a second one is refused here, before any work
    (:func:`validate_lock`), and the lock is held for the whole job, extras included;
    ``lock_held``: the caller holds it already, for longer (the command: until results.json
    and the report are written).
    """
    from contextlib import nullcontext

    with validate_lock(out) if out is not None and not lock_held else nullcontext():
        return _validation_job(desc, out, settings=settings, tol=tol, harmonics=harmonics, workers=workers,
                               speeds=speeds, resume=resume, progress=progress, extras=extras, full_map=full_map,
                               scheduler=scheduler)


def _validation_job(desc: Description, out: Path | None, *, settings: SimulationSettings, tol: Tolerances,
                    harmonics: int | None = None, workers: int = 2, speeds=None, resume: bool = False, progress=None,
                    extras: bool = True, full_map: bool = True, scheduler: str | None = None) -> ValidateResults:
    """The whole validation job; returns its results (points written to ``out`` as they finish).

    Steps: the linear band map at the description's own damping (which places the sweep
    speeds), the multibody sweep, then (``extras``) the paper-grid map, Campbell diagram,
    multipliers at the paper's speeds, time history, step study, mutations and findings.
    The long extras run as side jobs on the sweep's pool (:func:`_side_jobs`), the step
    study reuses the sweep's own runs at the shown speed. ``scheduler`` picks the executor
    (:func:`comparisons.harness.executor.open_executor`; None: local processes).
    """
    t_start = time.perf_counter()
    timings: dict[str, float] = {}
    own = band_map(desc, [desc.damping.modal_damping_ratio], [1.0], harmonics)
    bands = [list(b) for b in own.map.unstable_bands_rpm[0][0]]
    sp = np.asarray(speeds, dtype=float) if speeds is not None else validation_speeds(bands)
    timings["linear_band_map_s"] = time.perf_counter() - t_start
    show = _show_speed(bands)
    basis = None if own.builder is None else own.builder.basis
    side = _side_jobs(desc, [float(x) for x in sp], show, settings, harmonics, full_map, basis) if extras else {}
    t0 = time.perf_counter()
    sweep = run_sweep(desc, _submission_order(sp, bands), out, settings=settings, tolerances=tol,
                      harmonics=harmonics, workers=workers, resume=resume, progress=progress, side_jobs=side,
                      scheduler=scheduler)
    timings["sweep_and_side_jobs_s"] = time.perf_counter() - t0
    timings.update({f"side_{k}_cpu_s": v.wall_time_s for k, v in sweep.side.items()})
    results = _sweep_results(desc, sweep, settings, tol, harmonics, workers, bands)
    if extras:
        results = dataclasses.replace(results, **_extras(results, desc, own, sweep.side, show, settings, tol,
                                                         harmonics, timings))
    return dataclasses.replace(results, timings_s=timings, wall_time_s=time.perf_counter() - t_start)


def _submission_order(speeds, bands: list) -> list[float]:
    """The sweep speeds, nearest a predicted band edge first.

    Points near a stability boundary are refined to (n1, n2) (:func:`comparisons.harness.validation.
    predicted_near_boundary`): twice the steps of a screened point. Submitted after the side
    jobs and before the short points, they cannot be the last tasks that keep one of the
    workers busy while the other idles (the points come back sorted by speed).
    """
    edges = [float(e) for b in bands for e in b]
    sp = [float(s) for s in speeds]
    return sorted(sp, key=lambda s: min(abs(s - e) for e in edges)) if edges else sp


def _show_speed(bands: list) -> float:
    """Where the time history and step study are shown: the first band's centre, else the paper's speed."""
    return 0.5 * (bands[0][0] + bands[0][1]) if bands else FALLBACK_SHOW_SPEED_RPM


@dataclasses.dataclass(frozen=True)
class BandMap:
    """A band map and the system builder it was solved with (band origins need the same system).

    ``builder`` is the fine-mesh policy's :class:`~linear_models.mesh_policy.ModalBuilder`
    on a fine mesh, None on the full mesh.
    """

    map: object
    builder: object = None


def band_map(desc: Description, damping_ratios: list, asymmetry_factors: list, harmonics: int | None) -> BandMap:
    """The Hill band map over the default map speeds; on a fine mesh the fine-mesh policy's reduced map.

    The full map of a fine mesh costs minutes (8 per span) and ~1.9 GB (the 64-DOF mast).
    """
    from linear_models.mesh_policy import converged_map, is_fine
    from linear_models.stability_map import stability_map

    args = (desc, damping_ratios, asymmetry_factors, defaults.map_speeds_rpm())
    if is_fine(desc):
        reduced = converged_map(*args, method="hill", harmonics=harmonics)
        return BandMap(reduced.map, reduced.builder)
    return BandMap(stability_map(*args, method="hill", harmonics=harmonics))


def _paper_grid_map(desc: Description, harmonics: int | None) -> BandMap:
    """The paper's Figure 6 grid (a side job: one process, the pool is already busy)."""
    return band_map(desc, list(defaults.PAPER_DAMPING_RATIOS), list(defaults.PAPER_ASYMMETRY_FACTORS), harmonics)


def _study_settings(st: SimulationSettings) -> SimulationSettings:
    """The step study's settings: the sweep's, at most STEP_STUDY_MAX_PERIODS long."""
    if st.periods <= STEP_STUDY_MAX_PERIODS:
        return st
    return dataclasses.replace(st, periods=STEP_STUDY_MAX_PERIODS, trajectories=None)


def _reused_steps(show: float, speeds: list[float], st: SimulationSettings, near_boundary: bool) -> set[int]:
    """Step counts of the step study that the sweep's point at ``show`` computes anyway.

    A point predicted near a stability boundary runs (n1, n2) without the screen
    (:func:`comparisons.harness.validation.identify_mbs` ``refine``), any other the screen pair.
    """
    if not any(abs(s - show) < SAME_SPEED_RPM for s in speeds):
        return set()
    return set(st.steps_per_period if near_boundary or st.screen_pair is None else st.screen_pair)


def _side_jobs(desc: Description, speeds: list[float], show: float, st: SimulationSettings, harmonics: int | None,
               full_map: bool, map_basis: np.ndarray | None = None) -> dict[str, SideJob]:
    """The extras that run on the sweep's pool, longest first (paper map, fine steps, time history, mutations).

    ``map_basis``: the basis of validate's own reduced band map on a fine mesh (the mutated
    models' band maps are solved on it), None on the full mesh."""
    from comparisons.harness.mutations import MUTATIONS

    pred = predict(desc, show, harmonics=harmonics)
    near = predicted_near_boundary(pred, st)
    channels = _show_channels(desc, pred)  # once here, not in every run's process
    reused = _reused_steps(show, speeds, st, near) if _study_settings(st) is st else set()
    jobs: dict[str, SideJob] = {}
    if full_map:
        jobs["paper_grid_map"] = SideJob(_paper_grid_map, (desc, harmonics))
    for n in sorted(set(CONVERGENCE_STEPS) - reused, reverse=True):
        jobs[f"step_study_{n}"] = SideJob(_step_study_run, (desc, show, _study_settings(st), n, channels))
    jobs["time_history"] = SideJob(_time_history_run, (desc, show, st, channels))
    grid = defaults.map_speeds_rpm()
    for name in MUTATIONS:
        jobs[f"mutation_{name}"] = SideJob(_mutation_predictions, (desc, name, speeds, harmonics, grid, map_basis))
    return jobs


#: How the multibody side is integrated and identified (written into the results' settings).
INTEGRATOR_TEXT = ("Exudyn generalized-alpha in Newmark mode (trapezoidal, no numerical damping), "
                   "index-2 constraints, modified Newton")
IDENTIFICATION_TEXT = ("full-state DMD on stroboscopic samples x(k T_P), Richardson h^2 extrapolation "
                       "from (n1/2, n1) steps per T_P, from (n1, n2) where the predicted or the "
                       "screened leading |Re rho| < screen_margin_1_s; the pair raised (same ratio) to "
                       f"{STEPS_PER_MODE_CYCLE} steps per cycle of the fastest mode with Re rho above the judged "
                       f"window less {RESOLVE_MARGIN_1_S:g} 1/s, and checked by a third step (twice the finer) "
                       f"where an error estimate reaches {CHECK_FRACTION:g} of its tolerance (each point's "
                       "identified.steps_per_period and settings)")


def _sweep_results(desc: Description, sweep, settings: SimulationSettings, tol: Tolerances, harmonics: int | None,
                   workers: int, bands: list) -> ValidateResults:
    """The results of the sweep alone: inputs, settings, the per-speed points and the summary verdict.

    The points come back from the workers as the JSON entries they wrote; reading them into
    :class:`SpeedPoint` checks every one (a malformed entry is a ``SchemaError`` naming it).
    """
    points = tuple(SpeedPoint.from_dict(p, ("speeds", i)) for i, p in enumerate(sweep.points))
    return ValidateResults(
        created_utc=datetime.now(timezone.utc).isoformat(timespec="seconds"),
        software=_versions(),
        config=desc.to_dict(),
        settings=ValidateSettings.from_dict({**settings.to_dict(), "harmonics": harmonics, "workers": workers,
                                             "integrator": INTEGRATOR_TEXT, "identification": IDENTIFICATION_TEXT,
                                             "reused_points": sweep.reused}, ("settings",)),
        tolerances=ValidateTolerances.from_dict(tol.to_dict(), ("tolerances",)),
        summary=ValidateSummary.from_points(points),
        speeds=points,
        unstable_bands_rpm=bands,
    )


def _extras(results: ValidateResults, desc: Description, own: BandMap, side: dict[str, SideResult], show: float,
            settings: SimulationSettings, tol: Tolerances, harmonics: int | None, timings: dict) -> dict:
    """The extras' fields of :class:`ValidateResults` (map to findings), for ``dataclasses.replace``.

    ``timings`` gets the extras' wall times (s).
    """
    from linear_models.campbell import campbell
    from linear_models.mesh_policy import converged_campbell, is_fine

    from comparisons.harness.mutations import MUTATIONS

    mp = side["paper_grid_map"].get() if "paper_grid_map" in side else own
    t0 = time.perf_counter()
    camp_speeds = np.linspace(0.0, defaults.OPERATING_RANGE_RPM[1], 251)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        # a fine mesh's diagram on the modal basis its modes agree on (the `campbell` command's rule)
        camp = (converged_campbell(desc, camp_speeds).campbell if is_fine(desc) else campbell(desc, camp_speeds)).to_dict()
    notes = [str(w.message) for w in caught]
    s1125, s2500 = (_stab_payload(desc, s) for s in defaults.PAPER_SPEEDS_RPM)
    timings["campbell_and_multipliers_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    shown = _time_history_and_steps(results.speeds, desc, side, show, settings, harmonics)
    timings["time_history_and_step_study_tail_s"] = time.perf_counter() - t0
    if isinstance(shown, str):
        notes.append(shown)
        shown = {}
    computed = {name: side[f"mutation_{name}"].get() for name in MUTATIONS}
    mutations = judge_mutations(results.speeds, tol, computed)
    return {"campbell": CampbellRecord.from_dict(camp, ("campbell",)), "warnings": tuple(notes),
            "multipliers": {f"{s:g}": p for s, p in zip(defaults.PAPER_SPEEDS_RPM, (s1125, s2500))},
            **shown, "mutations": mutations,
            **_findings(results, desc, own, mp, s1125, s2500, mutations, harmonics)}


def _findings(results: ValidateResults, desc: Description, own: BandMap, mp: BandMap, s1125: MultiplierSet, s2500: MultiplierSet,
              mutations: tuple[Mutation, ...], harmonics: int | None) -> dict:
    """The map with its band origins, the band origins of the described rotor, and the findings built from them."""
    from linear_models.band_origin import band_origin, map_band_origins

    from comparisons.harness.findings import build_findings, mutation_origins

    bands = results.unstable_bands_rpm
    # each origin on the system its band was found on: a fine mesh's reduced map and basis (the
    # full 46-DOF origin alone costs ~35 s, the reduced one 0.1 s)
    origins = [band_origin(desc, b, harmonics=harmonics, system_builder=own.builder) for b in bands]
    # the map's origins on the map's own system: a reduced map's seeds live on its modal basis
    map_data = {**mp.map.to_dict(),
                "band_origins": map_band_origins(desc, mp.map, system_builder=mp.builder).to_dict()["band_origins"]}
    muts = [m.to_dict() for m in mutations]
    found = build_findings(desc, bands, s1125.to_dict(), s2500.to_dict(), [p.to_dict() for p in results.speeds],
                           muts, origins=origins,
                           mutation_band_origins=mutation_origins(desc, muts, bands, basis_builder=own.builder))
    return {"map": MapRecord.from_dict(map_data, ("map",)), "band_origins": [o.to_dict() for o in origins],
            "findings": tuple(f.text for f in found), "findings_evidence": [f.to_dict() for f in found]}


def _time_history_and_steps(points: tuple[SpeedPoint, ...], desc: Description, side: dict[str, SideResult],
                            show: float, settings: SimulationSettings, harmonics: int | None) -> dict | str:
    """Time history and step study at the band centre (or the paper's speed when there is no band).

    The runs were side jobs of the sweep; step counts the sweep's point at ``show`` computed
    are taken from it (the same runs: same speed, settings and seeds), any still missing
    are run here. Returns the ``time_history`` and ``step_convergence`` fields, or the
    warning that says why they are missing.
    """
    from mbs_models.exudyn_model import SimulationError
    from mbs_models.identification import IdentificationError

    ok = [p for p in points if p.ok]
    ref = predict(desc, show, harmonics=harmonics)
    near = min(ok, key=lambda p: abs(p.speed_rpm - show)) if ok else None
    here = near if near is not None and abs(near.speed_rpm - show) < SAME_SPEED_RPM else None
    try:
        # the envelope uses the exponent identified from the multibody response at (or
        # nearest to) the shown speed, not the prediction
        if here is not None:
            sigma = float(here.identified.max_real_exponent)
        else:
            sigma = identify_mbs(desc, show, settings).max_real_exponent
        history = _time_history(show, *side["time_history"].get(), sigma)
        by_steps = {int(k.rsplit("_", 1)[1]): v.get() for k, v in side.items() if k.startswith("step_study_")}
        tp = float(parameter_period_s(show))
        study = _study_settings(settings)
        reusable = here if study is settings else None  # sweep runs of the same length only
        stored = reusable.identified.leading_by_steps_1_s if reusable is not None else None
        for n, lead in (stored or {}).items():
            by_steps[int(n)] = (tp / int(n), float(lead))
        for n in set(CONVERGENCE_STEPS) - set(by_steps):
            by_steps[n] = _step_study_run(desc, show, study, n, _show_channels(desc, ref))
        return {"time_history": history,
                "step_convergence": _step_convergence(show, by_steps, ref.floquet_max_real_exponent)}
    except (SimulationError, IdentificationError) as exc:  # a diverging run at the shown speed must not lose the sweep
        return f"time history / step study at {show:g} rpm failed: {exc}"


#: Files a later command writes into the results directory (``rotorstab beam-check``,
#: ``rotorstab forced --mbs --out DIR``), attached to the results when present: (file name,
#: field of :class:`ValidateResults`, its type, what reading adds to a file of an older
#: version before the type reads it).
ATTACHED_FILES = (("beam_check.json", "beam_check", BeamCheckRecord, with_current_names),
                  ("forced.json", "forced_response", ForcedRecord, with_forced_verdicts))


def attach_stored_files(results: ValidateResults, directory: Path) -> ValidateResults:
    """``results`` with ``DIR/beam_check.json`` and ``DIR/forced.json`` attached, where present.

    A file that cannot be read or does not follow its payload type is left out with a
    warning (shown by the command, and kept in the results; the report is still written).
    A ``forced.json`` written before the harness stored its verdicts is judged on reading
    (:func:`comparisons.harness.verdicts.with_forced_verdicts`).
    """
    for name, field, kind, upgrade in ATTACHED_FILES:
        p = Path(directory) / name
        if not p.exists():
            continue
        try:
            payload = json.loads(p.read_text(encoding="utf-8"))
            record = kind.from_dict(upgrade(payload) if isinstance(payload, dict) else payload, (field,))
        except (OSError, json.JSONDecodeError, UnicodeDecodeError, SchemaError) as exc:
            note = f"{p} not readable: {exc}"
            warnings.warn(note, RuntimeWarning, stacklevel=2)
            results = results.with_warning(note)
            continue
        results = dataclasses.replace(results, **{field: record})
    return results


def write_outputs(results: ValidateResults, out: Path) -> Path:
    """results.json, figures (png + svg) and the self-contained report.html (returns its path)."""
    results = attach_stored_files(results, out)
    write_json(out / "results.json", results.to_dict())
    return _render(results, out)


def _render(results: ValidateResults, out: Path) -> Path:
    from comparisons.report.html import render_html, save_figures, write_report
    from comparisons.report.validate_page import build_validation_figures, build_validation_report

    figs = build_validation_figures(results)
    save_figures(figs, out / "figures")
    return write_report(out, render_html(build_validation_report(results, figs), "rotorstab validation report"))


def load_results(directory: str | Path) -> ValidateResults:
    """Read ``DIR/results.json`` written by :func:`write_outputs`; :class:`StoredResultsError` if it is not one."""
    d = Path(directory)
    p = d / "results.json"
    try:
        res = json.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise StoredResultsError(f"DIR = {str(d)!r}: cannot read {p.name} ({exc.strerror or exc})") from exc
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise StoredResultsError(f"{p}: not valid JSON ({exc})") from exc
    if not isinstance(res, dict) or res.get("schema") != SCHEMA or res.get("kind") != VALIDATE_KIND:
        got = (res.get("schema"), res.get("kind")) if isinstance(res, dict) else type(res).__name__
        raise StoredResultsError(f"{p}: (schema, kind) = {got!r}, expected ({SCHEMA!r}, {VALIDATE_KIND!r})")
    try:
        check(res, str(p))
        return ValidateResults.from_dict(res)
    except SchemaError as exc:
        raise StoredResultsError(f"{p}: {exc}" if str(p) not in str(exc) else str(exc)) from exc


def rebuild_report(directory: str | Path) -> Path:
    """Figures and ``report.html`` again from a stored ``DIR/results.json`` (nothing recomputed)."""
    d = Path(directory)
    return _render(attach_stored_files(load_results(d), d), d)
