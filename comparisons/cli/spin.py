"""Commands of the spin test: ``identify`` (a recorded spin test) and ``spintest`` (simulated on the multibody model).

The work is done by :mod:`comparisons.harness.spin_test`; this layer parses options, writes
the files and prints. ``docs/spintest.md`` describes the test and the record contract.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from comparisons.cli.options import (
    MAX_SPEED_RPM,
    MIN_PERIODIC_SPEED_RPM,
    SPEED_REASON,
    UsageError,
    add_common,
    add_executor_options,
    count,
    emit,
    load,
    parse_speeds,
    positive_float,
    positive_speeds,
    progress,
    writable_dir,
)
from comparisons.results.jsonio import write_json
from comparisons.results.schema import stamp

__all__ = ["register", "cmd_identify", "cmd_spintest", "MAX_SPIN_HITS", "MAX_RECORD_S", "MAX_SPIN_SPEEDS"]

#: Most hits of one simulated spin test (each is a multibody run of --record-s; 100 x 3 s is
#: ~7 min on one core).
MAX_SPIN_HITS = 100
#: Longest record per hit, s: the run keeps every step of every sensor in memory (~5 MB per
#: simulated second, as runup's records), so 120 s per hit stays below 1 GB.
MAX_RECORD_S = 120.0
#: Most speeds of one spin-test sweep (each ~25 s of CPU at the defaults).
MAX_SPIN_SPEEDS = 200


def _lines(p: dict) -> list[str]:
    lead = p["leading"]
    from comparisons.testlab.periodic_id import METHOD_AMBIENT

    what = "one ambient record" if p["method"] == METHOD_AMBIENT else f"{p['hits']} hits"
    out = [f"spin test at {p['speed_rpm']:.2f} rpm, {what} ({p['method']}):",
           f"  leading exponent {lead['real_1_s']:+.5f} +- {lead['std_1_s']:.5f} 1/s "
           f"(Im {lead['imag_1_s']:.3f} rad/s): {p['verdict']}"]
    for m in p["models"]:
        out.append(f"  {m['name']:<22} predicts {m['predicted_leading_1_s']:+.5f} 1/s: "
                   f"{'agrees' if m['agree'] else 'disagrees'}")
    return out


def _identify_figures(result) -> dict:
    from comparisons.report.figures.spin_plots import plot_lifted_decay, plot_models, plot_stabilisation

    ident = result.identification.to_dict()
    return {"stabilisation": plot_stabilisation(ident), "lifted_decay": plot_lifted_decay(ident),
            "models": plot_models(result.to_dict())}


# -- identify ---------------------------------------------------------------------------
def cmd_identify(args: argparse.Namespace) -> int:
    from comparisons.harness.spin_test import identify_file
    from comparisons.report.html import save_figures

    d = load(args)
    out = writable_dir(args.out) if args.out else None
    res = identify_file(d, args.file, args.speed_rpm)
    payload = res.to_dict()
    lines = _lines(payload)
    if out is not None:
        write_json(out / "results.json", stamp(payload, "identify"))
        save_figures(_identify_figures(res), out)
        lines.append(f"wrote {out}/results.json, stabilisation.png|svg, lifted_decay.png|svg, models.png|svg")
    emit(args, payload, "\n".join(lines))
    return 0 if res.configured_agrees else 1


# -- spintest ---------------------------------------------------------------------------
def cmd_spintest(args: argparse.Namespace) -> int:
    from comparisons.harness.spin_test import plan_rows, point_file_name, run_spin_sweep
    from comparisons.report.html import render_html, save_figures, write_report
    from comparisons.report.spin_page import build_spin_figures, build_spin_report

    if (args.speed_rpm is None) == (args.speeds_rpm is None):
        raise UsageError("--speed-rpm / --speeds-rpm: give exactly one of them")
    if args.speed_rpm is not None:
        speeds = [float(args.speed_rpm)]
    else:
        sp = positive_speeds(parse_speeds(args.speeds_rpm), "--speeds-rpm", MIN_PERIODIC_SPEED_RPM)
        if sp.size > MAX_SPIN_SPEEDS:
            raise UsageError(f"--speeds-rpm: {sp.size} speeds, more than the limit {MAX_SPIN_SPEEDS}")
        speeds = [float(s) for s in sp]
    if args.hits < 2 and args.excitation == "hammer":
        raise UsageError(f"--hits = {args.hits}: the std from the data needs >= 2 hits")
    d = load(args)
    out = writable_dir(args.out)
    cb = progress("spintest", args)
    if len(speeds) == 1 or args.workers == 1:
        points = run_spin_sweep(d, speeds, out, hits=args.hits, record_s=args.record_s, noise_ratio=args.noise_ratio,
                                seed=args.seed, excitation=args.excitation, resume=args.resume, progress=cb)
    else:
        from comparisons.harness.executor import open_executor

        with open_executor(args.scheduler, args.workers) as ex:
            points = run_spin_sweep(d, speeds, out, hits=args.hits, record_s=args.record_s,
                                    noise_ratio=args.noise_ratio, seed=args.seed, excitation=args.excitation,
                                    executor=ex, resume=args.resume, progress=cb)
    if len(speeds) == 1:  # one speed: its file is DIR/spintest.uff (already there when resumed)
        src, dst = Path(points[0]["uff"]), out / "spintest.uff"
        if src.is_file():
            src.replace(dst)
        points[0]["uff"] = str(dst)
        write_json(out / "points" / point_file_name(speeds[0]), points[0])  # its point names the moved file
    nr = d.rig.noise_ratio if args.noise_ratio is None else args.noise_ratio
    hits = 1 if args.excitation == "ambient" else args.hits  # ambient: one record per speed
    payload = {"excitation": args.excitation, "hits": hits, "record_s": args.record_s, "noise_ratio": nr,
               "seed": args.seed, "points": points,
               "planning": plan_rows(points, hits=hits, record_s=args.record_s, excitation=args.excitation)}
    write_json(out / "results.json", stamp(payload, "spintest"))
    figs = build_spin_figures(payload)
    save_figures(figs, out / "figures")
    write_report(out, render_html(build_spin_report(payload, figs), title="rotorstab spin test"))
    lines = []
    for p in points:
        lines += _lines(p)
    lines.append(f"wrote {out}/results.json, report.html, figures/, "
                 + ("spintest.uff" if len(speeds) == 1 else "uff/*.uff, points/*.json"))
    emit(args, payload, "\n".join(lines))
    return 0 if all(next(m["agree"] for m in p["models"] if m["name"] == "configured") for p in points) else 1


def register(sub) -> None:
    s = sub.add_parser("identify", help="Floquet exponents of a recorded spin test (UFF 58), vs the models",
                       description="Identify the leading Floquet exponent from the accelerometer, hammer-force "
                                   "and rotor-angle records of a constant-speed spin test (UFF dataset 58, the "
                                   "record contract of docs/spintest.md); compare it with the configured "
                                   "description and with validate's mutations. Exit 0 when the configured "
                                   "model agrees, 1 when it does not.")
    s.add_argument("file", metavar="FILE", help="UFF file (dataset 58 time records, ASCII or binary)")
    add_common(s, out="results.json, stabilisation.png|svg, lifted_decay.png|svg, models.png|svg")
    s.add_argument("--speed-rpm", default=None, help="rotor speed, rpm (default: from the rotor angle record)",
                   type=positive_float("--speed-rpm", minimum=MIN_PERIODIC_SPEED_RPM, reason=SPEED_REASON,
                                       maximum=MAX_SPEED_RPM))
    s.set_defaults(func=cmd_identify)

    s = sub.add_parser("spintest", help="simulated spin test: hammer hits at constant speed, identified",
                       description="Hammer hits on the multibody model at constant speed (random rotor angles, "
                                   "alternately y and z, at the rotor end); the [rig] accelerometers, force and "
                                   "rotor angle with noise are written as UFF (the record contract) and "
                                   "identified by the code of 'identify'. Several speeds run in parallel, "
                                   "resume, and give report.html with the planning of the rig test.")
    add_common(s, out="results.json, report.html, figures/, spintest.uff (one speed) or uff/, points/",
               out_default="rotorstab-spintest")
    s.add_argument("--speed-rpm", default=None, help="one rotor speed, rpm",
                   type=positive_float("--speed-rpm", minimum=MIN_PERIODIC_SPEED_RPM, reason=SPEED_REASON,
                                       maximum=MAX_SPEED_RPM))
    s.add_argument("--speeds-rpm", default=None, help="several speeds: LO:HI:N or a comma list, rpm")
    s.add_argument("--hits", type=count("--hits", 1, MAX_SPIN_HITS), default=6, help="hammer hits per speed")
    s.add_argument("--record-s", type=positive_float("--record-s", maximum=MAX_RECORD_S), default=3.0,
                   help="record length after each blow, s (ambient: of the one record per speed, e.g. 60)")
    s.add_argument("--excitation", choices=("hammer", "ambient"), default="hammer",
                   help="hammer hits, or a band-limited random force at the rotor end in y and z for --record-s "
                        "(output-only identification; --hits is then unused)")
    s.add_argument("--noise-ratio", type=positive_float("--noise-ratio", allow_zero=True), default=None,
                   help="measurement noise std / channel RMS (default rig.noise_ratio)")
    s.add_argument("--seed", type=count("--seed", 0, 2**32 - 1), default=0, help="seed of rotor angles and noise")
    s.add_argument("--resume", action="store_true", help="keep the speeds already in DIR/points")
    add_executor_options(s)
    s.set_defaults(func=cmd_spintest)
