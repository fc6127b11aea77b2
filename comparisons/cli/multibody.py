"""Commands of the multibody side: ``simulate``, ``validate``, ``beam-check``, ``report``, ``regress``."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from comparisons.harness import baseline as bl
from comparisons.results.jsonio import cplx, write_json
from comparisons.results.schema import stamp
from comparisons.results.verdict_words import AGREE
from comparisons.cli.options import (
    LIMITS,
    MIN_PERIODIC_SPEED_RPM,
    UsageError,
    add_common,
    add_executor_options,
    add_speed_option,
    count,
    emit,
    load,
    parse_speeds,
    positive_float,
    positive_speeds,
    progress,
    writable_dir,
)

#: Beam elements the beam-element check may be asked for (24 take ~3 min; 400 would take hours).
MAX_BEAM_ELEMENTS = 400


def _settings(args: argparse.Namespace):
    from comparisons.harness.validation import SimulationSettings

    parts = args.steps_per_period.split(",")
    if len(parts) != 2:
        raise UsageError(f"--steps-per-period = {args.steps_per_period!r}: expected two integers 'N1,N2'")
    a, b = (count("--steps-per-period", 2, LIMITS["steps_per_period"])(x.strip()) for x in parts)
    try:
        return SimulationSettings(periods=args.periods, steps_per_period=(a, b), trajectories=args.trajectories,
                                  amplitude_m=args.amplitude_m)
    except ValueError as exc:  # SimulationSettings names the field and value
        raise UsageError(str(exc)) from exc


# -- simulate ---------------------------------------------------------------------------
def cmd_simulate(args: argparse.Namespace) -> int:
    from comparisons.harness.validation import identify_mbs, n_trajectories

    d = load(args)
    st = _settings(args)
    ident = identify_mbs(d, args.speed_rpm, st)
    payload = {
        "speed_rpm": float(args.speed_rpm),
        "exponents_1_s": cplx(ident.exponents),
        "max_real_exponent": ident.max_real_exponent,
        "error_estimate_1_s": float(ident.error_estimate[int(np.argmax(ident.exponents.real))]),
        "error_estimates_1_s": [float(x) for x in ident.error_estimate],
        "model_order": ident.model_order,
        "settings": {**st.to_dict(), "trajectories": n_trajectories(d, st),
                     "step_s": list(ident.step_s), "duration_s": st.periods * ident.period_s,
                     "extrapolation": "Richardson h^2 from the two step sizes", "wall_time_s": ident.wall_time_s,
                     "max_amplitude_m": ident.max_amplitude_m},
    }
    text = (f"multibody at {args.speed_rpm:g} rpm: max Re rho = {ident.max_real_exponent:.6g} 1/s "
            f"(+- {payload['error_estimate_1_s']:.1e}), {ident.model_order} exponents identified")
    emit(args, payload, text)
    return 0


# -- validate ---------------------------------------------------------------------------
def cmd_validate(args: argparse.Namespace) -> int:
    from comparisons.harness.validate import run_validation, validate_lock, write_outputs
    from comparisons.harness.validation import Tolerances

    d = load(args)
    st = _settings(args)
    speeds = (positive_speeds(parse_speeds(args.speeds_rpm), "--speeds-rpm", MIN_PERIODIC_SPEED_RPM)
              if args.speeds_rpm else None)
    out = writable_dir(args.out)
    with validate_lock(out):  # one client writes DIR, from its first point to its report
        res = run_validation(d, out, settings=st, tol=Tolerances(), harmonics=args.harmonics, workers=args.workers,
                             speeds=speeds, resume=args.resume, progress=progress("validate", args),
                             scheduler=args.scheduler, extras=not args.sweep_only,
                             full_map=not args.quick, lock_held=True)
        page = write_outputs(res, out)
    s = res.summary.to_dict()
    lines = [f"validation {s['verdict'].upper()}: {s['n_agree']}/{s['n_speeds']} speeds agree, "
             f"{s.get('n_not_resolved', 0)} not resolved, "
             f"{s['n_failed']} failed, max |leading delta| = {s['max_leading_delta_1_s']} 1/s",
             f"unstable bands (linear): {res.unstable_bands_rpm}", f"report: {page}"]
    for p in res.speeds:
        if p.verdict != AGREE:
            lines.append(f"  {p.speed_rpm:.2f} rpm: {p.verdict or None}: {p.message or '; '.join(p.reasons or [])}")
    emit(args, {"summary": s, "report": str(page), "results": str(out / "results.json")}, "\n".join(lines),
         kind="validate-summary")
    return 0 if s["verdict"] == "confirmed" else 1


# -- beam-check -------------------------------------------------------------------------
def cmd_beam_check(args: argparse.Namespace) -> int:
    """Second tube of Exudyn beam elements vs the same-mesh linear model (minutes)."""
    from comparisons.harness.beam_check import beam_element_check

    d = load(args)
    speeds = (positive_speeds(parse_speeds(args.speeds_rpm), "--speeds-rpm", MIN_PERIODIC_SPEED_RPM).tolist()
              if args.speeds_rpm else None)
    out = writable_dir(args.out)
    r = beam_element_check(d, speeds, n_elements=args.n_elements, progress=progress("beam-check", args)).to_dict()
    write_json(out / "beam_check.json", stamp(r, "beam-check"))
    lines = [f"beam-element tube ({r['n_elements']} elements): {'AGREES' if r['all_agree'] else 'DISAGREES'}; "
             f"max |leading difference| = {r['max_abs_leading_difference_1_s']:.2e} 1/s"]
    for p in r["speeds"]:
        lines.append(f"  {p['speed_rpm']:.2f} rpm ({p['role']}): same-mesh Floquet {p['predicted_leading_1_s']:.6f}, "
                     f"identified {p['identified_leading_1_s']:.6f} 1/s")
    lines.append(f"written: {out / 'beam_check.json'} (included in the next 'rotorstab report {out}')")
    emit(args, r, "\n".join(lines))
    return 0 if r["all_agree"] else 1


# -- report -----------------------------------------------------------------------------
def cmd_report(args: argparse.Namespace) -> int:
    from comparisons.harness.validate import rebuild_report

    page = rebuild_report(args.dir)
    emit(args, {"report": str(page)}, f"report: {page}")
    return 0


# -- regress ----------------------------------------------------------------------------
def cmd_regress(args: argparse.Namespace) -> int:
    d = load(args)
    path = Path(args.baseline) if args.baseline else bl.default_baseline_path()
    if args.update and not args.baseline and getattr(args, "config", None):
        shipped = bl.load_baseline(path)
        if shipped.get("config") != d.to_dict():
            raise UsageError(
                f"--update with --config {args.config!r} would overwrite the shipped glider baseline with another "
                "model; give --baseline PATH")
    if args.update and args.linear_only:
        raise UsageError("--update rewrites the whole baseline; it cannot be combined with --linear-only")
    current = bl.compute_baseline(d, include_mbs=not args.linear_only, progress=progress("regress", args))
    if args.update:
        old = bl.load_baseline(path) if path.exists() else None
        bl.write_baseline(path, current)
        diff = bl.compare_baseline(old, current) if old else None
        text = f"baseline written: {path}" + (("\n" + diff.to_text(changed_only=True)) if diff else "")
        emit(args, {"written": str(path), "changes": diff.to_dict() if diff else None}, text, kind="regress-update")
        return 0
    base = bl.load_baseline(path)
    diff = bl.compare_baseline(base, current)
    emit(args, diff.to_dict(), diff.to_text())
    return 0 if diff.ok else 1


# -- parser -----------------------------------------------------------------------------
def _simulation_options(s: argparse.ArgumentParser) -> None:
    from comparisons.harness.validation import SimulationSettings

    dflt = SimulationSettings()  # the defaults are the settings' own, defined once there
    s.add_argument("--periods", type=count("--periods", 2, LIMITS["periods"]), default=dflt.periods,
                   help="parameter periods T_P per trajectory")
    s.add_argument("--steps-per-period", default=",".join(str(n) for n in dflt.steps_per_period),
                   help="two step counts per T_P for Richardson extrapolation")
    s.add_argument("--trajectories", type=count("--trajectories", 1, LIMITS["trajectories"]), default=None,
                   help="random initial states per step size (default: one per 4 states, >= 2)")
    s.add_argument("--amplitude-m", type=positive_float("--amplitude-m"), default=dflt.amplitude_m,
                   help="initial perturbation size, m")


def register(sub) -> None:
    """Add the multibody commands to the ``rotorstab`` sub-parsers."""
    s = sub.add_parser("simulate", help="one multibody run: exponents identified from the response",
                       description="One multibody run at constant speed; exponents identified from the response.")
    add_common(s, out=None)
    add_speed_option(s)
    _simulation_options(s)
    s.set_defaults(func=cmd_simulate)

    s = sub.add_parser("validate", help="MBS vs linear over a speed sweep; report in --out DIR",
                       description="Multibody vs linear model over a speed sweep; report.html, results.json and "
                                   "figures in --out DIR.")
    add_common(s, out="report.html, results.json, figures/ and points/", out_default="rotorstab-out")
    s.add_argument("--speeds-rpm", default=None,
                   help="override the sweep speeds (LO:HI:N or list; default: uniform + dense in every band)")
    add_executor_options(s)
    s.add_argument("--harmonics", type=count("--harmonics", 1, LIMITS["harmonics"]), default=None,
                   help="Hill truncation L (default: chosen per point by the edge-weight criterion)")
    s.add_argument("--resume", action="store_true", help="reuse finished points of an interrupted run in DIR")
    scope = s.add_mutually_exclusive_group()
    scope.add_argument("--quick", action="store_true", help="skip the full paper-grid map (own damping only)")
    scope.add_argument("--sweep-only", action="store_true",
                   help="the sweep and its verdict only: no paper-grid map, Campbell diagram, time history, step "
                        "study or mutations (a quick re-check after a change to the description)")
    _simulation_options(s)
    s.set_defaults(func=cmd_validate)

    s = sub.add_parser("beam-check", help="second tube of Exudyn beam elements vs its same-mesh linear model",
                       description="A second tube of Exudyn beam elements against its same-mesh linear model.")
    add_common(s, out="beam_check.json", out_default="rotorstab-out")
    s.add_argument("--n-elements", type=count("--n-elements", 2, MAX_BEAM_ELEMENTS), default=24,
                   help="beam elements along the tube")
    s.add_argument("--speeds-rpm", default=None, help="comma list (default: 1125 rpm and the band centre)")
    s.set_defaults(func=cmd_beam_check)

    s = sub.add_parser("report", help="rebuild report.html and figures from DIR/results.json",
                       description="Rebuild report.html and the figures from DIR/results.json (no recomputation).")
    s.add_argument("dir", metavar="DIR", help="directory written by 'rotorstab validate'")
    add_common(s, config=False, out=None)
    s.set_defaults(func=cmd_report)

    s = sub.add_parser("regress", help="recompute key numbers and compare with a stored baseline",
                       description="Recompute the key numbers and compare them with a stored baseline.")
    add_common(s, out=None)
    s.add_argument("--baseline", metavar="PATH", default=None,
                   help="baseline JSON (default: the shipped glider baseline)")
    s.add_argument("--update", action="store_true", help="rewrite the baseline and print what changed")
    s.add_argument("--linear-only", action="store_true", help="skip the multibody quantities")
    s.set_defaults(func=cmd_regress)
