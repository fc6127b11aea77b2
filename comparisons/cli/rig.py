"""Commands of the paper's experiments: ``taptest``, ``runup``, ``forced`` (paper Sec. 2.2-2.3).

The work is done by :mod:`comparisons.harness.rig_tests` (simulate, process, build the payload);
this layer parses options, writes the files and prints.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from comparisons.results.defaults import OPERATING_RANGE_RPM
from comparisons.results.jsonio import write_json
from comparisons.results.schema import stamp
from comparisons.cli.options import (
    MIN_PERIODIC_SPEED_RPM,
    SPEED_REASON,
    UsageError,
    add_common,
    count,
    emit,
    finite_float,
    load,
    parse_speeds,
    positive_float,
    positive_speeds,
    progress,
    writable_dir,
)

#: Hammer hits one tap test may average (each costs a noise draw; 1000 is far beyond practice).
MAX_HITS = 1000
#: Longest simulated ramp, s, set by memory: the run keeps every step of every station in
#: RAM (Exudyn's sensor storage, then the records), measured ~5 MB RSS per simulated second
#: at the default 2 steps per sample, so 600 s needs ~3 GB (3600 s would need ~19 GB).
MAX_RAMP_S = 600.0
#: Default speeds of ``forced``: the operating range, 12 points (each a multibody run with --mbs).
_FORCED_SPEEDS_SPEC = f"{OPERATING_RANGE_RPM[0]:g}:{OPERATING_RANGE_RPM[1]:g}:12"
#: Largest multibody steady runs of one ``forced --mbs`` (each ~4 s).
MAX_MBS_SPEEDS = 200


def _with_unbalance(desc, unbalance_kg_m: float | None):
    """``desc`` with ``--unbalance-kg-m`` as its ``rig.unbalance_kg_m``, validated by the description
    (its plausibility bound), so an implausible U is refused before any run."""
    if unbalance_kg_m is None:
        return desc
    from physical_description import DescriptionError
    from physical_description.variants import apply_overrides

    try:
        return apply_overrides(desc, {"rig.unbalance_kg_m": float(unbalance_kg_m)}, source="--unbalance-kg-m")
    except DescriptionError as exc:
        raise UsageError(str(exc)) from exc  # "--unbalance-kg-m: rig.unbalance_kg_m = <value>: <why>"


def _save(out: Path, figures: dict) -> list[Path]:
    from comparisons.report.html import save_figures

    return save_figures(figures, out)


def read_taptest_results(path: str) -> dict:
    """The stored payload of ``rotorstab taptest --out DIR`` (``DIR/results.json``), schema-checked."""
    import json

    from comparisons.results.schema import SchemaError, check

    p = Path(path)
    try:
        res = json.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise UsageError(f"--from-taptest = {path!r}: cannot read ({exc.strerror or exc})") from exc
    except UnicodeDecodeError as exc:
        raise UsageError(f"--from-taptest = {path!r}: not a text file (not UTF-8 at byte {exc.start})") from exc
    except json.JSONDecodeError as exc:
        raise UsageError(f"--from-taptest = {path!r}: not JSON ({exc})") from exc
    if not isinstance(res, dict) or res.get("kind") != "taptest":
        raise UsageError(f"--from-taptest = {path!r}: not a taptest results.json (kind "
                         f"{res.get('kind') if isinstance(res, dict) else None!r}, expected 'taptest')")
    try:
        check(res, str(p))
    except SchemaError as exc:
        raise UsageError(f"--from-taptest: {exc}") from exc
    from comparisons.harness.rig_tests import ExperimentError, check_planes_decoupled

    try:
        check_planes_decoupled(res, f"--from-taptest = {path!r}")
    except ExperimentError as exc:
        raise UsageError(str(exc)) from exc
    return res


# -- taptest ----------------------------------------------------------------------------
def cmd_taptest(args: argparse.Namespace) -> int:
    from comparisons.harness.rig_tests import run_taptest, taptest_from_uff
    from comparisons.report.figures.rig_plots import plot_taptest_frf
    from comparisons.testlab import write_uff58
    d = load(args)
    out = writable_dir(args.out) if args.out else None
    if args.measured:
        run = taptest_from_uff(d, args.measured, blade_angle_deg=args.blade_angle_deg)
    else:
        run = run_taptest(d, blade_angle_deg=args.blade_angle_deg, hits=args.hits, noise_ratio=args.noise_ratio,
                          seed=args.seed, progress=progress("taptest", args))
    payload = run.payload
    if out is not None:
        write_json(out / "results.json", stamp(payload, "taptest"))
        if run.uff_records:
            write_uff58(out / "frf.uff", run.uff_records)
        _save(out, {"frf": plot_taptest_frf(payload)})
    lines = [f"tap test at blade angle {payload['blade_angle_deg']:g} deg ({payload['source']}):"]
    model = {m["plane"]: m for m in payload["model_modes"]}
    for m in payload["modes"]:
        r = model[m["plane"]]
        lines.append(f"  {m['plane']:<10} f = {m['frequency_hz']:.4f} Hz (model {r['frequency_hz']:.4f}, "
                     f"{m['frequency_hz'] / r['frequency_hz'] - 1:+.2e}), zeta = {m['damping_ratio']:.4f} "
                     f"(model {r['damping_ratio']:.4f})")
    if out is not None:
        lines.append(f"wrote {out}/results.json, frf.png, frf.svg" + (", frf.uff" if run.uff_records else ""))
    emit(args, payload, "\n".join(lines))
    if payload.get("interrupted"):
        raise KeyboardInterrupt  # what was done is written and printed; exit 130
    return 0


# -- runup ------------------------------------------------------------------------------
def cmd_runup(args: argparse.Namespace) -> int:
    from comparisons.harness.rig_tests import RUNUP_CHUNK_DIR, RampChunkStore, run_runup
    from comparisons.report.figures.rig_plots import plot_order_cuts, plot_waterfall
    from comparisons.testlab import write_uff58
    if args.from_rpm == args.to_rpm:
        raise UsageError(f"--from-rpm = --to-rpm = {args.from_rpm:g}: a ramp needs two different speeds")
    d = _with_unbalance(load(args), args.unbalance_kg_m)
    if d.rig.unbalance_kg_m == 0 and args.two_per_rev_n == 0:
        raise UsageError("--unbalance-kg-m = 0 (or rig.unbalance_kg_m = 0) with --two-per-rev-n = 0: nothing "
                         "excites the ramp, every record would be zero; give a U > 0 or a 2/rev force")
    if args.resume and not args.out:
        raise UsageError("--resume needs --out DIR: the finished chunks of an interrupted run are kept there")
    out = writable_dir(args.out) if args.out else None
    chunks = out / RUNUP_CHUNK_DIR if out is not None else None
    run = run_runup(d, args.from_rpm, args.to_rpm, args.duration_s, two_per_rev_n=args.two_per_rev_n,
                    noise_ratio=args.noise_ratio, seed=args.seed, chunk_dir=chunks, resume=args.resume,
                    progress=progress("runup", args))
    payload = run.payload
    if out is not None:
        write_json(out / "results.json", stamp({**payload, "figure_data": run.figure_data}, "runup"))
        write_uff58(out / "timeseries.uff", run.uff_records)
        _save(out, {"waterfall": plot_waterfall(run.figure_data), "order_cuts": plot_order_cuts(run.figure_data)})
        RampChunkStore(chunks, {}).clear()  # the results hold everything the chunks did
    cs = payload["critical_speeds_rpm"]
    kind = "run-up" if args.to_rpm > args.from_rpm else "run-down"
    lines = [f"{kind} {args.from_rpm:g} -> {args.to_rpm:g} rpm in {args.duration_s:g} s "
             f"({payload['sweep_rate_rpm_s']:+.3g} rpm/s); linear 1x critical speeds: forward "
             f"{cs['forward_1x']:.1f} rpm, backward {cs['backward_1x']:.1f} rpm"]
    for p in payload["order1_peaks"]:
        lines.append(f"  1x peak {p['sensor']:<10} {p['direction']:<10} at {p['speed_rpm']:.1f} rpm, "
                     f"{p['amplitude_m']:.3e} m")
    for b, dw in zip(payload["band_amplification"], payload["dwell_s_for_10x"]):
        lines.append(f"  unstable band {b['band_rpm'][0]:.1f}-{b['band_rpm'][1]:.1f} rpm: linear amplification "
                     f"x{b['factor']:.4g} along this ramp; x10 needs a dwell of {dw:.3g} s at its peak")
    if out is not None:
        lines.append(f"wrote {out}/results.json, waterfall.png|svg, order_cuts.png|svg, timeseries.uff")
    emit(args, payload, "\n".join(lines))
    return 0


# -- forced -----------------------------------------------------------------------------
def cmd_forced(args: argparse.Namespace) -> int:
    from comparisons.harness.rig_tests import run_forced

    speeds = positive_speeds(parse_speeds(args.speeds_rpm), "--speeds-rpm", MIN_PERIODIC_SPEED_RPM)
    if args.mbs and speeds.size > MAX_MBS_SPEEDS:
        raise UsageError(f"--speeds-rpm: {speeds.size} speeds with --mbs, more than the limit {MAX_MBS_SPEEDS}")
    d = _with_unbalance(load(args), args.unbalance_kg_m)
    out = writable_dir(args.out) if args.out else None  # before the (long) runs
    payload = run_forced(d, speeds, mbs=args.mbs, progress=progress("forced --mbs", args) if args.mbs else None)
    if out is not None:
        # forced.json, not results.json: it may share a validate directory (the report attaches it)
        write_json(out / "forced.json", stamp(payload, "forced"))
    lines = [f"steady 1x unbalance response, U = {payload['unbalance_kg_m']:.3g} kg m "
             f"({len(payload['speeds_rpm'])} speeds, {sum(payload['unstable'])} inside unstable bands)"]
    amp = payload["amplitude_m"]
    for k, s in enumerate(payload["speeds_rpm"]):
        a = amp[0][0][k]
        row = f"  {s:8.1f} rpm: {payload['sensors'][0]['name']} horizontal " + (
            "unstable, no steady state" if a is None else f"{a:.3e} m, {payload['phase_deg'][0][0][k]:+.2f} deg")
        if args.mbs and a is not None and payload["mbs_amplitude_m"][0][0][k] is not None:
            row += (f"; multibody {payload['mbs_amplitude_m'][0][0][k]:.3e} m, "
                    f"{payload['mbs_phase_deg'][0][0][k]:+.2f} deg")
        lines.append(row)
    if args.mbs and payload.get("max_amplitude_rel_error") is not None:
        lines.append(f"multibody vs linear: max |amplitude error| {payload['max_amplitude_rel_error']:.2e}, "
                     f"max |phase error| {payload['max_phase_error_deg']:.3f} deg")
    emit(args, payload, "\n".join(lines))
    if payload.get("interrupted"):
        raise KeyboardInterrupt
    return 0


def _noise_options(s) -> None:
    s.add_argument("--noise-ratio", type=positive_float("--noise-ratio", allow_zero=True), default=None,
                   help="measurement noise std / channel RMS (default rig.noise_ratio)")
    s.add_argument("--seed", type=count("--seed", 0, 2**32 - 1), default=0, help="noise seed")


def _unbalance_option(s) -> None:
    s.add_argument("--unbalance-kg-m", type=positive_float("--unbalance-kg-m", allow_zero=True), default=None,
                   help="static unbalance U = m e, kg m (default rig.unbalance_kg_m)")


def register(sub) -> None:
    s = sub.add_parser("taptest", help="simulated (or measured) hammer test at rest: FRF, modes, vs the model",
                       description="Hammer test of the rotor-at-rest multibody model (paper Sec. 2.2, Fig. 3): "
                                   "H1 FRFs with coherence, LSCF/LSFD modes, next to the linear model's modes at "
                                   "rest with dM(psi0). --measured runs the identification on a UFF 58 file.")
    add_common(s, out="results.json, frf.png|svg, frf.uff")
    s.add_argument("--blade-angle-deg", type=finite_float("--blade-angle-deg"), default=None,
                   help="rotor blade angle at rest, deg (default rig.blade_angle_deg; 0 = blades along y)")
    s.add_argument("--hits", type=count("--hits", 1, MAX_HITS), default=5, help="hammer hits averaged")
    _noise_options(s)
    s.add_argument("--measured", metavar="FILE.uff", default=None, help="identify measured FRFs (UFF dataset 58)")
    s.set_defaults(func=cmd_taptest)

    s = sub.add_parser("runup", help="simulated run-up / run-down: waterfall, order cuts, 1x peaks",
                       description="Speed ramp of the multibody model with a static unbalance (paper Sec. 2.3, "
                                   "Fig. 4): waterfall and order cuts from the tachometer, 1x peaks next to the "
                                   "linear critical speeds, linear amplification through the unstable bands.")
    add_common(s, out="results.json, waterfall.png|svg, order_cuts.png|svg, timeseries.uff")
    for option, default, text in (("--from-rpm", OPERATING_RANGE_RPM[0], "start speed, rpm"),
                                  ("--to-rpm", OPERATING_RANGE_RPM[1], "end speed, rpm (below --from-rpm: a run-down)")):
        s.add_argument(option, default=default, help=text,
                       type=positive_float(option, minimum=MIN_PERIODIC_SPEED_RPM, reason=SPEED_REASON))
    s.add_argument("--duration-s", type=positive_float("--duration-s", maximum=MAX_RAMP_S), default=60.0, help="ramp duration, s")
    _unbalance_option(s)
    s.add_argument("--two-per-rev-n", type=positive_float("--two-per-rev-n", allow_zero=True), default=0.0,
                   help="amplitude of a 2/rev tip force rotating with 2 psi (blade passing), N")
    _noise_options(s)
    s.add_argument("--resume", action="store_true",
                   help="continue an interrupted run from the chunks kept in --out DIR/runup_chunks")
    s.set_defaults(func=cmd_runup)

    s = sub.add_parser("forced", help="steady 1x unbalance response vs speed (linear; --mbs: multibody beside)",
                       description="Steady unbalance response at the sensor stations versus speed from harmonic "
                                   "balance; null inside unstable bands. --mbs runs the multibody model at each "
                                   "stable speed to steady state and compares amplitude and phase.")
    add_common(s, out="forced.json (a validate DIR: its report gains a forced-response section)")
    s.add_argument("--speeds-rpm", default=_FORCED_SPEEDS_SPEC, help="LO:HI:N or a comma list, rpm")
    _unbalance_option(s)
    s.add_argument("--mbs", action="store_true", help="also run the multibody model to steady state at each speed")
    s.set_defaults(func=cmd_forced)


__all__ = ["register", "cmd_taptest", "cmd_runup", "cmd_forced"]
