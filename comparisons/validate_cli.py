"""Multibody commands of the CLI: ``simulate``, ``validate``, ``report``, ``regress``."""

from __future__ import annotations

import argparse
import json
import math
import platform
import time
import warnings
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from physical_description import Description

from . import baseline as bl
from .jsonio import write_json
from .sweep import run_sweep, validation_speeds
from .jsonio import cplx
from .validation import SimulationSettings, Tolerances, compare, identify_mbs, n_trajectories, predict

# Speed at which the step-size convergence study and the time history are shown when the
# linear model predicts no band (the paper's "critical" speed).
FALLBACK_SHOW_SPEED_RPM = 1125.0
#: Duration (s) and steps per T_P of the time-history figure.
TIME_HISTORY_S, TIME_HISTORY_STEPS = 8.0, 100
#: Step counts per T_P of the convergence study (each doubling quarters an O(h^2) error).
CONVERGENCE_STEPS = (50, 100, 200, 400, 800)
#: The paper's statements this run is checked against (section 5 and 6 of the paper).
PAPER_BAND_RPM = (1100.0, 1125.0)


class ValidationInputError(ValueError):
    """Bad validate/simulate arguments."""


def _settings(args: argparse.Namespace) -> SimulationSettings:
    try:
        a, b = (int(x) for x in args.steps_per_period.split(","))
    except ValueError as exc:
        raise ValidationInputError(f"--steps-per-period = {args.steps_per_period!r}: expected two integers 'N1,N2'") from exc
    try:
        return SimulationSettings(periods=args.periods, steps_per_period=(a, b), trajectories=args.trajectories,
                                  amplitude_m=args.amplitude_m)
    except ValueError as exc:
        raise ValidationInputError(str(exc)) from exc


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


# -- simulate -------------------------------------------------------------------------
def cmd_simulate(args: argparse.Namespace) -> int:
    from .cli import _emit, _load

    if not (math.isfinite(args.speed_rpm) and args.speed_rpm > 0):
        raise ValidationInputError(f"--speed-rpm = {args.speed_rpm!r}: must be > 0")
    d = _load(args)
    st = _settings(args)
    ident = identify_mbs(d, args.speed_rpm, st)
    payload = {
        "speed_rpm": float(args.speed_rpm),
        "identified_exponents": cplx(ident.exponents),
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
    _emit(args, payload, text)
    return 0


# -- validate -------------------------------------------------------------------------
def _stab_payload(desc: Description, speed_rpm: float) -> dict:
    from linear_models.floquet import floquet
    from linear_models.rotor import glider_system

    r = floquet(glider_system(desc, speed_rpm))
    mu = np.asarray(r.multipliers)
    return {"speed_rpm": speed_rpm, "method": "floquet", "multipliers": cplx(mu), "exponents": cplx(r.exponents),
            "max_real_exponent": float(r.max_real_exponent), "max_multiplier_modulus": float(np.max(np.abs(mu))),
            "stable": bool(r.max_real_exponent <= 0)}


def _time_history(desc: Description, speed: float, st: SimulationSettings, sigma: float) -> dict:
    from mbs_models.exudyn_model import default_perturbation, simulate

    # Long enough for the damped modes (Re rho ~ -2 1/s) to die out so that the leading
    # mode's envelope is visible; the figure needs no Richardson accuracy, so a coarser step.
    r = simulate(desc, speed, duration_s=TIME_HISTORY_S, steps_per_period=TIME_HISTORY_STEPS,
                 initial_beam_state=default_perturbation(desc, st.amplitude_m, seed=st.seed),
                 sample="every_step", tip_sensors=True)
    t = r.tip_times_s
    sig = r.tip_displacement_m[:, 0]
    # envelope a exp(sigma t) anchored on the last third of the record (leading mode dominant)
    k0 = 2 * len(t) // 3
    a = float(np.max(np.abs(sig[k0:]) * np.exp(-sigma * t[k0:]))) if len(t) else 0.0
    stride = max(1, len(t) // 4000)
    return {"speed_rpm": speed, "t_s": t[::stride].tolist(), "signal": sig[::stride].tolist(),
            "signal_label": "tip displacement v (horizontal) [m]", "envelope_t_s": t[::stride].tolist(),
            "envelope": (a * np.exp(sigma * t[::stride])).tolist(), "identified_exponent_1_s": sigma}


def _step_convergence(desc: Description, speed: float, st: SimulationSettings, reference: float) -> dict:
    from mbs_models.exudyn_model import default_perturbation, simulate
    from mbs_models.identification import identify_from_states, richardson

    tp = 30.0 / speed
    h, lead = [], []
    for n in CONVERGENCE_STEPS:
        runs = [simulate(desc, speed, duration_s=st.periods * tp, steps_per_period=n,
                         initial_beam_state=default_perturbation(desc, st.amplitude_m, seed=st.seed + k),
                         tip_sensors=False) for k in range(n_trajectories(desc, st))]
        idn = identify_from_states([r.states for r in runs], runs[0].parameter_period_s)
        h.append(runs[0].step_s)
        lead.append(float(idn.max_real_exponent))
    ext = float(richardson(lead[-2], lead[-1], h[-2], h[-1], order=2))
    return {"speed_rpm": speed, "step_s": h, "steps_per_period": list(CONVERGENCE_STEPS),
            "leading_real_exponent_1_s": lead, "extrapolated_1_s": ext, "reference_1_s": reference}


def _mutations(desc: Description, points: list[dict], tol: Tolerances, harmonics: int, speeds_grid) -> list[dict]:
    from linear_models.stability_map import stability_map

    from .mutations import MUTATIONS

    out = []
    ok = [p for p in points if p.get("status") == "ok"]
    for name, builder in MUTATIONS.items():
        flagged_at = []
        for p in ok:
            pred = predict(desc, p["speed_rpm"], harmonics=harmonics, system_builder=builder)
            ident = np.array([complex(*z) for z in p["identified"]["exponents"]])
            modes = p["identified"].get("modes")
            modes = np.array([[complex(*z) for z in col] for col in modes]).T if modes else None
            c = compare(pred, ident, tol, modes)
            if c.verdict != "agree":
                flagged_at.append(p["speed_rpm"])
        m = stability_map(desc, [desc.damping.modal_damping_ratio], [1.0], speeds_grid, method="hill",
                          harmonics=harmonics, system_builder=builder)
        band = [list(b) for b in m.unstable_bands_rpm[0][0]]
        out.append({"name": name, "flagged": bool(flagged_at), "n_speeds_flagged": len(flagged_at),
                    "band_rpm": band, "note": f"flagged at {len(flagged_at)} of {len(ok)} speeds; predicted "
                    f"band {', '.join(f'{a:.1f}-{b:.1f}' for a, b in band) or 'none'} rpm"})
    return out


def _findings(bands: list, stab1125: dict, stab2500: dict, points: list[dict], mutations: list[dict]) -> list[str]:
    f = []
    lo_p, hi_p = PAPER_BAND_RPM
    if bands:
        bs = ", ".join(f"{a:.1f}-{b:.1f} rpm" for a, b in bands)
        inside = [p for p in points if p.get("status") == "ok" and any(a <= p["speed_rpm"] <= b for a, b in bands)]
        confirmed = bool(inside) and all(p.get("verdict") == "agree" for p in inside)
        f.append(
            f"Unstable band: the verified model puts it at {bs}; the paper reports the risk around "
            f"{lo_p:.0f}-{hi_p:.0f} rpm. The multibody simulation "
            f"{'confirms' if confirmed else 'does NOT confirm'} the band's position (see the per-speed table). "
            "The paper gives no geometry, so its band speed cannot be reproduced; the band sits where the "
            "forward and backward whirl frequencies of mode 1 sum to twice the running speed."
        )
    else:
        f.append(f"No unstable band is predicted at the configured damping; the paper reports one around "
                 f"{lo_p:.0f}-{hi_p:.0f} rpm.")
    m1125 = stab1125["max_multiplier_modulus"]
    f.append(
        f"At 1125 rpm the largest Floquet multiplier modulus is {m1125:.6f} "
        f"({'outside' if m1125 > 1 else 'inside'} the unit circle; max Re rho = {stab1125['max_real_exponent']:.4f} 1/s). "
        "The paper (Fig. 7) shows one multiplier minimally above 1."
        + (" This model disagrees: 1125 rpm is stable here." if m1125 <= 1 else "")
    )
    flip = next((m for m in mutations if m["name"] == "flipped_gyroscopic"), None)
    if flip is not None and flip["band_rpm"]:
        fb = ", ".join(f"{a:.1f}-{b:.1f} rpm" for a, b in flip["band_rpm"])
        f.append(
            f"Evidence on the paper's band: with the gyroscopic sign flipped (G -> -G, a sign the printed "
            f"equations lost) this model's band moves to {fb}, next to the paper's ~{lo_p:.0f}-{hi_p:.0f} rpm and to "
            "the backward 1x critical speed of mode 1. The multibody model, whose gyroscopics come from "
            f"Exudyn's rigid-body kinematics alone, rejects that sign at {flip['n_speeds_flagged']} of "
            f"{sum(1 for p in points if p.get('status') == 'ok')} speeds. A sign slip of this kind in the "
            "paper's model would explain the different band speed; the paper's geometry is unknown, so this "
            "is a hypothesis, not a proof."
        )
    m2500 = stab2500["max_multiplier_modulus"]
    if m2500 < 1:
        f.append(f"At 2500 rpm all multipliers are inside the unit circle (max |mu| = {m2500:.6f}), as in the "
                 "paper's Fig. 8.")
    else:
        f.append(f"At 2500 rpm a multiplier lies outside the unit circle (max |mu| = {m2500:.6f}), unlike the "
                 "paper's Fig. 8.")
    return f


def run_validation(desc: Description, out: Path | None, *, settings: SimulationSettings, tol: Tolerances,
                   harmonics: int = 2, workers: int = 2, speeds=None, resume: bool = False, progress=None,
                   extras: bool = True, full_map: bool = True) -> dict:
    """The whole validation job; returns the results dict (written to ``out`` as it goes)."""
    from linear_models.campbell import campbell
    from linear_models.stability_map import stability_map

    t_start = time.perf_counter()
    timings: dict[str, float] = {}
    grid = np.linspace(300.0, 2500.0, 400)
    own = stability_map(desc, [desc.damping.modal_damping_ratio], [1.0], grid, method="hill", harmonics=harmonics)
    bands = [list(b) for b in own.unstable_bands_rpm[0][0]]
    sp = np.asarray(speeds, dtype=float) if speeds is not None else validation_speeds(bands)
    timings["linear_band_map_s"] = time.perf_counter() - t_start
    t0 = time.perf_counter()
    sweep = run_sweep(desc, sp, out, settings=settings, tolerances=tol, harmonics=harmonics,
                      workers=workers, resume=resume, progress=progress)
    timings["sweep_s"] = time.perf_counter() - t0
    points = list(sweep.points)
    ok = [p for p in points if p.get("status") == "ok"]
    n_agree = sum(1 for p in ok if p.get("verdict") == "agree")
    lead = [abs(p["leading_delta_re_1_s"]) for p in ok]
    results: dict[str, Any] = {
        "schema": "rotorstab.validate/1",
        "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "software": _versions(),
        "config": desc.to_dict(),
        "settings": {**settings.to_dict(), "harmonics": harmonics, "workers": workers,
                     "integrator": "Exudyn generalized-alpha in Newmark mode (trapezoidal, no numerical damping), "
                                   "index-2 constraints, modified Newton",
                     "identification": "full-state DMD on stroboscopic samples x(k T_P), Richardson h^2 extrapolation",
                     "reused_points": sweep.reused},
        "tolerances": tol.to_dict(),
        "summary": {
            "verdict": "confirmed" if (ok and n_agree == len(points)) else "not confirmed",
            "n_speeds": len(points), "n_failed": len(points) - len(ok), "n_agree": n_agree,
            "max_leading_delta_1_s": max(lead) if lead else None,
        },
        "speeds": points,
        "unstable_bands_rpm": bands,
    }
    if extras:
        t0 = time.perf_counter()
        mp = stability_map(desc, [0.005, 0.02, 0.05], [0.1, 0.5, 1.0, 2.0], grid, method="hill",
                           harmonics=harmonics, workers=workers) if full_map else own
        timings["paper_grid_map_s"] = time.perf_counter() - t0
        results["map"] = mp.to_dict()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            results["campbell"] = campbell(desc, np.linspace(0.0, 2500.0, 251)).to_dict()
        results.setdefault("warnings", []).extend(str(w.message) for w in caught)
        s1125, s2500 = _stab_payload(desc, 1125.0), _stab_payload(desc, 2500.0)
        results["multipliers"] = {"1125": s1125, "2500": s2500}
        show = 0.5 * (bands[0][0] + bands[0][1]) if bands else FALLBACK_SHOW_SPEED_RPM
        ref = predict(desc, show, harmonics=harmonics)
        t0 = time.perf_counter()
        try:
            # the envelope uses the exponent identified from the multibody response at (or
            # nearest to) the shown speed, not the prediction
            near = min(ok, key=lambda p: abs(p["speed_rpm"] - show)) if ok else None
            if near is not None and abs(near["speed_rpm"] - show) < 0.01:
                sigma = float(near["identified"]["max_real_exponent"])
            else:
                sigma = identify_mbs(desc, show, settings).max_real_exponent
            results["time_history"] = _time_history(desc, show, settings, sigma)
            results["step_convergence"] = _step_convergence(desc, show, settings, ref.floquet_max_real_exponent)
        except Exception as exc:  # noqa: BLE001 - extras must not lose the sweep
            results.setdefault("warnings", []).append(f"time history / step study at {show:g} rpm failed: {exc}")
        timings["time_history_and_step_study_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        results["mutations"] = _mutations(desc, points, tol, harmonics, grid)
        timings["mutations_s"] = time.perf_counter() - t0
        results["findings"] = _findings(bands, s1125, s2500, points, results["mutations"])
    results["timings_s"] = timings
    results["wall_time_s"] = time.perf_counter() - t_start
    return results


def _attach_beam_check(results: dict, out: Path) -> None:
    """Add DIR/beam_check.json (written by ``rotorstab beam-check``) to the results, if present."""
    p = out / "beam_check.json"
    if p.exists():
        try:
            results["beam_check"] = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            results.setdefault("warnings", []).append(f"{p} not readable: {exc}")


def write_outputs(results: dict, out: Path) -> Path:
    """results.json, figures (png + svg) and the self-contained report.html."""
    from .report import build_validation_figures, build_validation_report, render_html, save_figures, write_report

    _attach_beam_check(results, out)
    write_json(out / "results.json", results)
    figs = build_validation_figures(results)
    save_figures(figs, out / "figures")
    html = render_html(build_validation_report(results, figs), "rotorstab validation report")
    return write_report(out, html)


def cmd_validate(args: argparse.Namespace) -> int:
    from .cli import _emit, _load, _positive_speeds, _progress, parse_speeds

    d = _load(args)
    st = _settings(args)
    if args.workers < 1:
        raise ValidationInputError(f"--workers = {args.workers!r}: must be >= 1")
    speeds = _positive_speeds(parse_speeds(args.speeds_rpm), "--speeds-rpm") if args.speeds_rpm else None
    out = Path(args.out)
    res = run_validation(d, out, settings=st, tol=Tolerances(), harmonics=args.harmonics, workers=args.workers,
                         speeds=speeds, resume=args.resume, progress=_progress("validate"),
                         full_map=not args.quick)
    page = write_outputs(res, out)
    s = res["summary"]
    lines = [f"validation {s['verdict'].upper()}: {s['n_agree']}/{s['n_speeds']} speeds agree, "
             f"{s['n_failed']} failed, max |leading delta| = {s['max_leading_delta_1_s']} 1/s",
             f"unstable bands (linear): {res['unstable_bands_rpm']}", f"report: {page}"]
    for p in res["speeds"]:
        if p.get("verdict") != "agree":
            lines.append(f"  {p['speed_rpm']:.2f} rpm: {p.get('verdict')}: {p.get('message') or '; '.join(p.get('reasons', []))}")
    _emit(args, {"summary": s, "report": str(page), "results": str(out / "results.json")}, "\n".join(lines))
    return 0 if s["verdict"] == "confirmed" else 1


def cmd_beam_check(args: argparse.Namespace) -> int:
    """Second tube of Exudyn beam elements vs the same-mesh linear model (minutes)."""
    from .beam_check import beam_element_check
    from .cli import _emit, _load

    d = _load(args)
    if args.n_elements < 2:
        raise ValidationInputError(f"--n-elements = {args.n_elements!r}: must be >= 2")
    from .cli import _positive_speeds, parse_speeds

    speeds = _positive_speeds(parse_speeds(args.speeds_rpm), "--speeds-rpm").tolist() if args.speeds_rpm else None
    r = beam_element_check(d, speeds, n_elements=args.n_elements).to_dict()
    out = Path(args.out)
    write_json(out / "beam_check.json", r)
    lines = [f"beam-element tube ({r['n_elements']} elements): {'AGREES' if r['all_agree'] else 'DISAGREES'}; "
             f"max |leading difference| = {r['max_abs_leading_difference_1_s']:.2e} 1/s"]
    for p in r["speeds"]:
        lines.append(f"  {p['speed_rpm']:.2f} rpm ({p['role']}): same-mesh Floquet {p['predicted_leading_1_s']:.6f}, "
                     f"identified {p['identified_leading_1_s']:.6f} 1/s")
    lines.append(f"written: {out / 'beam_check.json'} (included in the next 'rotorstab report {out}')")
    _emit(args, r, "\n".join(lines))
    return 0 if r["all_agree"] else 1


def cmd_report(args: argparse.Namespace) -> int:
    from .cli import _emit

    d = Path(args.dir)
    p = d / "results.json"
    try:
        res = json.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ValidationInputError(f"DIR = {str(d)!r}: cannot read {p.name} ({exc.strerror})") from exc
    except json.JSONDecodeError as exc:
        raise ValidationInputError(f"{p}: not valid JSON ({exc})") from exc
    if not isinstance(res, dict) or res.get("schema") != "rotorstab.validate/1":
        got = res.get("schema") if isinstance(res, dict) else type(res).__name__
        raise ValidationInputError(f"{p}: schema = {got!r}, expected 'rotorstab.validate/1'")
    from .report import build_validation_figures, build_validation_report, render_html, save_figures, write_report

    _attach_beam_check(res, d)
    figs = build_validation_figures(res)
    save_figures(figs, d / "figures")
    page = write_report(d, render_html(build_validation_report(res, figs), "rotorstab validation report"))
    _emit(args, {"report": str(page)}, f"report: {page}")
    return 0


def cmd_regress(args: argparse.Namespace) -> int:
    from .cli import _emit, _load

    d = _load(args)
    path = Path(args.baseline) if args.baseline else bl.default_baseline_path()
    if args.update and not args.baseline and getattr(args, "config", None):
        shipped = bl.load_baseline(path)
        if shipped.get("config") != d.to_dict():
            raise ValidationInputError(
                f"--update with --config {args.config!r} would overwrite the shipped glider baseline with another "
                "model; give --baseline PATH")
    if args.update and args.linear_only:
        raise ValidationInputError("--update rewrites the whole baseline; it cannot be combined with --linear-only")
    current = bl.compute_baseline(d, include_mbs=not args.linear_only)
    if args.update:
        old = bl.load_baseline(path) if path.exists() else None
        bl.write_baseline(path, current)
        diff = bl.compare_baseline(old, current) if old else None
        text = f"baseline written: {path}" + (("\n" + diff.to_text(changed_only=True)) if diff else "")
        _emit(args, {"written": str(path), "changes": diff.to_dict() if diff else None}, text)
        return 0
    base = bl.load_baseline(path)
    diff = bl.compare_baseline(base, current)
    _emit(args, diff.to_dict(), diff.to_text())
    return 0 if diff.ok else 1


def add_validation_commands(sub, common) -> None:
    def sim_opts(s):
        s.add_argument("--periods", type=int, default=15, help="parameter periods T_P per trajectory")
        s.add_argument("--steps-per-period", default="200,400",
                       help="two step counts per T_P for Richardson extrapolation")
        s.add_argument("--trajectories", type=int, default=None,
                       help="random initial states per step size (default: one per 4 states, >= 2)")
        s.add_argument("--amplitude-m", type=float, default=1e-6, help="initial perturbation size, m")

    s = sub.add_parser("simulate", help="one multibody run: exponents identified from the response")
    common(s, out=False)
    s.add_argument("--speed-rpm", type=float, required=True)
    sim_opts(s)
    s.set_defaults(func=cmd_simulate)

    s = sub.add_parser("validate", help="MBS vs linear over a speed sweep; report in --out DIR")
    common(s, out_default="rotorstab-out", out_help="output directory (default rotorstab-out)")
    s.add_argument("--speeds-rpm", default=None, help="override the sweep speeds (LO:HI:N or list)")
    s.add_argument("--workers", type=int, default=2, help="parallel worker processes")
    s.add_argument("--harmonics", type=int, default=2, help="Hill truncation L")
    s.add_argument("--resume", action="store_true", help="reuse finished points of an interrupted run in DIR")
    s.add_argument("--quick", action="store_true", help="skip the full paper-grid map (own damping only)")
    sim_opts(s)
    s.set_defaults(func=cmd_validate)

    s = sub.add_parser("beam-check", help="second tube of Exudyn beam elements vs its same-mesh linear model")
    common(s, out_default="rotorstab-out", out_help="writes DIR/beam_check.json (default rotorstab-out)")
    s.add_argument("--n-elements", type=int, default=24, help="beam elements along the tube")
    s.add_argument("--speeds-rpm", default=None, help="comma list (default: 1125 rpm and the band centre)")
    s.set_defaults(func=cmd_beam_check)

    s = sub.add_parser("report", help="rebuild report.html and figures from DIR/results.json")
    s.add_argument("dir", metavar="DIR")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_report)

    s = sub.add_parser("regress", help="recompute key numbers and compare with a stored baseline")
    common(s, out=False)
    s.add_argument("--baseline", metavar="PATH", help="baseline JSON (default: the shipped glider baseline)")
    s.add_argument("--update", action="store_true", help="rewrite the baseline and print what changed")
    s.add_argument("--linear-only", action="store_true", help="skip the multibody quantities")
    s.set_defaults(func=cmd_regress)
