"""The ``rotorstab`` command line.

``main(argv) -> int``; exit codes: 0 ok, 1 regression or instability found where asked
(``--fail-on-unstable``, ``validate``, ``regress``), 2 bad input (one line on stderr, no
traceback). ``--json`` prints exactly one JSON object on stdout; figures go to ``--out DIR``.
"""

from __future__ import annotations

import os

# One BLAS thread per process: the matrices are small and 2-core machines oversubscribe
# badly (measured up to 100x slower). Must be set before numpy is imported.
for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")
os.environ.setdefault("MPLBACKEND", "Agg")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any, Sequence  # noqa: E402

import numpy as np  # noqa: E402

from .jsonio import cplx, finite_json, json_default, write_json  # noqa: E402
from physical_description import (  # noqa: E402
    Description,
    DescriptionError,
    default_description,
    default_toml_text,
    dumps_description,
    load_description,
)

_OWN_PACKAGES = {"physical_description", "linear_models", "mbs_models", "comparisons"}


class UsageError(ValueError):
    """Bad command-line value (names the option and value)."""


# -- helpers --------------------------------------------------------------------------
def _floats(text: str, option: str) -> list[float]:
    try:
        vals = [float(x) for x in text.split(",") if x.strip()]
    except ValueError as exc:
        raise UsageError(f"{option} = {text!r}: expected comma-separated numbers") from exc
    if not vals or not all(math.isfinite(v) for v in vals):
        raise UsageError(f"{option} = {text!r}: expected finite comma-separated numbers")
    return vals


def parse_speeds(text: str, option: str = "--speeds-rpm") -> np.ndarray:
    """'lo:hi:n' (n equally spaced, ends included) or a comma list, rpm."""
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise UsageError(f"{option} = {text!r}: expected LO:HI:N")
        try:
            lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
        except ValueError as exc:
            raise UsageError(f"{option} = {text!r}: expected LO:HI:N with N an integer") from exc
        if n < 1 or not (math.isfinite(lo) and math.isfinite(hi)) or hi < lo or (n == 1 and hi != lo):
            raise UsageError(f"{option} = {text!r}: need N >= 1, LO <= HI, and N >= 2 unless LO = HI")
        sp = np.linspace(lo, hi, n)
    else:
        sp = np.array(_floats(text, option))
    return sp


def _positive_speeds(sp: np.ndarray, option: str) -> np.ndarray:
    if np.any(sp <= 0):
        raise UsageError(f"{option}: speed {float(sp[sp <= 0][0])!r} rpm must be > 0")
    return sp


def _load(args: argparse.Namespace) -> Description:
    return load_description(args.config) if getattr(args, "config", None) else default_description()


def _emit(args: argparse.Namespace, payload: dict, text: str) -> None:
    if getattr(args, "json", False):
        sys.stdout.write(json.dumps(finite_json(payload), allow_nan=False, default=json_default) + "\n")
    else:
        sys.stdout.write(text.rstrip("\n") + "\n")


def _save_figures(args: argparse.Namespace, figures: dict) -> list[Path]:
    if not getattr(args, "out", None):
        return []
    from .report import save_figures

    return save_figures(figures, Path(args.out) / "figures")


def _progress(label: str):
    if not sys.stderr.isatty() and os.environ.get("ROTORSTAB_PROGRESS") != "1":
        return None

    def cb(done: int, total: int) -> None:
        width = 30
        k = int(width * done / max(total, 1))
        sys.stderr.write(f"\r{label} [{'#' * k}{'.' * (width - k)}] {done}/{total}")
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return cb


# -- subcommands ----------------------------------------------------------------------
def cmd_init(args: argparse.Namespace) -> int:
    p = Path(args.path)
    if p.exists() and not args.force:
        raise UsageError(f"PATH = {str(p)!r}: exists (use --force to overwrite)")
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(default_toml_text(), encoding="utf-8")
    except OSError as exc:
        raise UsageError(f"PATH = {str(p)!r}: cannot write ({exc.strerror})") from exc
    _emit(args, {"written": str(p)}, f"wrote {p}")
    return 0


def cmd_model(args: argparse.Namespace) -> int:
    from linear_models.fem import modes_at_rest

    d = _load(args)
    m = modes_at_rest(d)
    payload: dict[str, Any] = {
        "dof": int(len(m.natural_frequencies_hz)),
        "natural_frequencies_hz": m.natural_frequencies_hz.tolist(),
        "planes": [("horizontal", "vertical")[p] for p in m.planes],
    }
    lines = [f"DOF: {payload['dof']}", "natural frequencies at rest (rotor locked, dJ = 0):"]
    for i, (f, pl) in enumerate(zip(m.natural_frequencies_hz, payload["planes"])):
        lines.append(f"  mode {i + 1:2d}: {f:10.4f} Hz  ({pl})")
    if not args.no_convergence:
        from linear_models.convergence import converged_modes, mesh_convergence

        meshes_f = _floats(args.meshes, "--meshes")
        if any(m != int(m) for m in meshes_f):
            raise UsageError(f"--meshes = {args.meshes!r}: elements per span must be whole numbers")
        meshes = [int(m) for m in meshes_f]
        if any(m < 1 for m in meshes):
            raise UsageError(f"--meshes = {args.meshes!r}: elements per span must be >= 1")
        conv = mesh_convergence(d, meshes, critical_modes=2, band_edges=_band_hook(d))
        payload["convergence"] = conv.to_dict()
        payload["converged_modes"] = converged_modes(d)
        lines += ["", *format_convergence(conv.to_dict())]
        k = payload["converged_modes"]
        if k < len(m.natural_frequencies_hz) // 2:
            lines.append(f"warning: only the first {k} mode(s) per plane of this mesh are within 1e-3 of the "
                         "converged value; raise tube.elements_per_span for results that use higher modes")
    _emit(args, payload, "\n".join(lines))
    return 0


def _band_hook(desc: Description):
    """Band edges per mesh: exact rotor-frame solution for an isotropic tube, else Hill."""
    from linear_models.rotating_frame import NotIsotropicError, exact_unstable_bands, rotating_frame_exponents
    from linear_models.stability_map import stability_map

    # The coarsest mesh is scanned over the whole range; finer meshes only within
    # WINDOW_RPM of the previous mesh's bands (band edges move < 1 rpm with refinement).
    window_rpm = 25.0
    previous: list = []

    def hook(d: Description):
        try:
            rotating_frame_exponents(d, 1000.0)
        except NotIsotropicError:
            m = stability_map(d, [d.damping.modal_damping_ratio], [1.0], np.linspace(300, 2500, 400))
            return list(m.unstable_bands_rpm[0][0])
        if not previous:
            bands = exact_unstable_bands(d)
        else:
            bands = [b for lo, hi in previous[-1]
                     for b in exact_unstable_bands(d, lo - window_rpm, hi + window_rpm, step_rpm=1.0)]
        previous.append(bands)
        return bands

    return hook


def format_convergence(c: dict) -> list[str]:
    """Mesh-convergence table as text lines (frequencies per plane 0, critical speeds, bands)."""
    f = np.array(c["frequencies_hz"], dtype=float)[:, 0, :]
    n_modes = f.shape[1]
    head = f"{'e/span':>6s} {'DOF':>4s} " + " ".join(f"{'f' + str(i + 1) + ' [Hz]':>10s}" for i in range(n_modes))
    head += f" {'fwd1x m1':>9s} {'bwd1x m1':>9s}  unstable band(s) [rpm]"
    lines = ["mesh convergence (horizontal plane; both planes equal for an isotropic tube):", head]
    for k, e in enumerate(c["elements_per_span"]):
        fs = " ".join(f"{x:10.3f}" if np.isfinite(x) else f"{'-':>10s}" for x in f[k])
        fw, bw = c["forward_1x_rpm"][k][0], c["backward_1x_rpm"][k][0]
        bands = c["band_edges"][k] if c.get("band_edges") else []
        bs = ", ".join(f"{a:.2f}-{b:.2f}" for a, b in bands) or "none"
        lines.append(f"{e:6d} {c['n_dof'][k]:4d} {fs} {fw if fw is not None else float('nan'):9.2f} "
                     f"{bw if bw is not None else float('nan'):9.2f}  {bs}")
    rel = np.array(c["relative_error"], dtype=float)[0, 0, :]
    lines.append("relative error of the first mesh vs the finest: "
                 + ", ".join(f"f{i + 1} {x:+.1e}" for i, x in enumerate(rel) if np.isfinite(x)))
    return lines


def cmd_calibrate(args: argparse.Namespace) -> int:
    from linear_models.calibration import calibrate

    d = _load(args)
    r = calibrate(d, args.parameter, args.target_hz, mode=args.mode)
    out = Path(args.output)
    header = (
        f"rotorstab calibrate: {args.parameter} chosen so that mode {args.mode + 1} is at "
        f"{args.target_hz} Hz (achieved {r.achieved_frequency_hz:.9g} Hz)"
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(dumps_description(r.description, header=header), encoding="utf-8")
    payload = r.to_dict()
    payload["written"] = str(out)
    _emit(args, payload, f"{header}\nwrote {out}")
    return 0


def cmd_stability(args: argparse.Namespace) -> int:
    from linear_models.rotor import glider_system

    if not (math.isfinite(args.speed_rpm) and args.speed_rpm > 0):
        raise UsageError(f"--speed-rpm = {args.speed_rpm!r}: must be > 0")
    d = _load(args)
    if args.damping_ratio is not None:
        d = d.with_damping_ratio(args.damping_ratio)
    if args.asymmetry_factor is not None:
        d = d.with_asymmetry_factor(args.asymmetry_factor)
    sys_ = glider_system(d, args.speed_rpm)
    if args.method == "floquet":
        from linear_models.floquet import floquet

        r = floquet(sys_)
        mult = np.asarray(r.multipliers)
    else:
        from linear_models.hill import hill

        r = hill(sys_, harmonics=args.harmonics)
        mult = np.exp(np.asarray(r.exponents) * sys_.period_s)
    exps = np.asarray(r.exponents)
    order = np.argsort(-exps.real)
    payload = {
        "speed_rpm": float(args.speed_rpm),
        "method": args.method,
        "harmonics": args.harmonics if args.method == "hill" else None,
        "damping_ratio": d.damping.modal_damping_ratio,
        "asymmetry_kg_m2": d.rotor.inertia_asymmetry_kg_m2,
        "exponents": cplx(exps[order]),
        "multipliers": cplx(mult[np.argsort(-np.abs(mult))]),
        "max_real_exponent": float(r.max_real_exponent),
        "max_multiplier_modulus": float(np.max(np.abs(mult))),
        "stable": str(r.stability) != "unstable",  # marginal counts as stable (method's tolerance)
        "stability": str(r.stability),  # stable / marginal / unstable with the method's stated tolerance
    }
    if args.method == "hill":
        payload["max_edge_weight"] = float(np.max(r.edge_weight)) if np.size(r.edge_weight) else 0.0
        payload["residual_eq35"] = r.residual_eq35.to_dict() if r.residual_eq35 is not None else None
        payload["certified_exact"] = bool(r.certified_exact)
    text = [
        f"{args.method} at {args.speed_rpm:g} rpm: max Re rho = {payload['max_real_exponent']:.6g} 1/s, "
        f"max |mu| = {payload['max_multiplier_modulus']:.9f} -> {'stable' if payload['stable'] else 'UNSTABLE'}"
    ]
    if args.modes_per_plane is not None:
        from linear_models.reduction import reduction_effect

        if args.modes_per_plane < 1:
            raise UsageError(f"--modes-per-plane = {args.modes_per_plane!r}: must be >= 1")
        red = reduction_effect(d, args.speed_rpm, args.modes_per_plane)
        payload["reduction"] = red.to_dict()
        text.append(f"modal reduction to {args.modes_per_plane} bending mode(s) per plane (Floquet): "
                    f"max Re rho {red.reduced_max_real_exponent:.6g} 1/s, change "
                    f"{red.delta_max_real_per_s:+.3e} 1/s against the full model")
    if args.method == "hill":
        res35 = payload["residual_eq35"] or {}
        text.append(f"truncation L = {args.harmonics}: max edge-block weight {payload['max_edge_weight']:.2e}; "
                    f"Eq. (35) off-diagonal ratio {res35.get('offdiag_ratio', float('nan')):.2e}")
    figs = {}
    if args.out:
        from .plotting import plot_multipliers

        figs[f"multipliers_{args.speed_rpm:g}rpm"] = plot_multipliers(payload)
        _save_figures(args, figs)
    _emit(args, payload, "\n".join(text))
    return 1 if (args.fail_on_unstable and not payload["stable"]) else 0


def cmd_map(args: argparse.Namespace) -> int:
    from linear_models.stability_map import stability_map

    d = _load(args)
    zs = _floats(args.damping_ratios, "--damping-ratios")
    fs = _floats(args.asymmetry_factors, "--asymmetry-factors")
    sp = _positive_speeds(parse_speeds(args.speeds_rpm), "--speeds-rpm")
    if args.workers < 1:
        raise UsageError(f"--workers = {args.workers!r}: must be >= 1")
    m = stability_map(d, zs, fs, sp, method=args.method, harmonics=args.harmonics,
                      progress=_progress("map"), workers=args.workers)
    payload = m.to_dict()
    lines = [f"stability map ({args.method}), {len(zs)} x {len(fs)} x {len(sp)} points"]
    any_unstable = False
    for iz, z in enumerate(zs):
        for ia, f in enumerate(fs):
            b = m.unstable_bands_rpm[iz][ia]
            any_unstable |= bool(b)
            bs = ", ".join(f"{lo:.2f}-{hi:.2f}" for lo, hi in b) or "none"
            lines.append(f"  zeta = {z:.3g}, f_dJ = {f:g}: unstable bands [rpm]: {bs}")
    for fl in m.failures:
        lines.append(f"  failed point zeta={fl.damping_ratio}, f_dJ={fl.asymmetry_factor}, "
                     f"{fl.speed_rpm} rpm: {fl.message}")
    if args.out:
        from .plotting import plot_stability_map

        _save_figures(args, {"stability_map": plot_stability_map(payload)})
        write_json(Path(args.out) / "map.json", payload)
    _emit(args, payload, "\n".join(lines))
    return 1 if (args.fail_on_unstable and any_unstable) else 0


def cmd_campbell(args: argparse.Namespace) -> int:
    from linear_models.campbell import campbell

    d = _load(args)
    sp = parse_speeds(args.speeds_rpm)
    if np.any(sp < 0):
        raise UsageError(f"--speeds-rpm: speed {float(sp[sp < 0][0])!r} rpm must be >= 0")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        c = campbell(d, sp, n_modes=args.modes)
    payload = c.to_dict()
    payload["warnings"] = [str(w.message) for w in caught]
    lines = ["critical speeds [rpm] (crossings with 1x and 2x running speed):"]
    for i, cs in enumerate(payload["critical_speeds_rpm"]):
        parts = [f"{k}: " + (", ".join(f"{x:.2f}" for x in v) or "-") for k, v in cs.items()]
        lines.append(f"  mode {i + 1}: " + "; ".join(parts))
    lines += [f"warning: {w}" for w in payload["warnings"]]
    if args.out:
        from .plotting import plot_campbell

        _save_figures(args, {"campbell": plot_campbell(payload)})
    _emit(args, payload, "\n".join(lines))
    return 0


# -- parser ---------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="rotorstab",
        description="Parametric stability of a tube with a two-blade rotor: linear periodic "
        "model (Floquet, Hill) validated against an Exudyn multibody model.",
    )
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def common(sp: argparse.ArgumentParser, out: bool = True, out_default: str | None = None,
               out_help: str = "write figures (and data) to DIR") -> None:
        sp.add_argument("--config", metavar="PATH", help="TOML description (default: embedded glider)")
        sp.add_argument("--json", action="store_true", help="print one JSON object on stdout")
        if out:
            sp.add_argument("--out", metavar="DIR", default=out_default, help=out_help)

    s = sub.add_parser("init", help="write the default description as a commented TOML file")
    s.add_argument("path", metavar="PATH")
    s.add_argument("--force", action="store_true", help="overwrite an existing file")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_init)

    s = sub.add_parser("model", help="DOF count, natural frequencies at rest, mesh convergence")
    common(s, out=False)
    s.add_argument("--no-convergence", action="store_true", help="skip the mesh-convergence table")
    s.add_argument("--meshes", default="1,2,4,8,16", help="elements per span for the convergence table")
    s.set_defaults(func=cmd_model)

    s = sub.add_parser("calibrate", help="solve for a parameter so a target frequency is met")
    common(s, out=False)
    s.add_argument("--parameter", default="wall_thickness_m",
                   choices=["wall_thickness_m", "stiffness_factor_z", "stiffness_factor_y"])
    s.add_argument("--target-hz", type=float, default=19.75, help="target natural frequency, Hz")
    s.add_argument("--mode", type=int, default=0, help="mode index (0 = first)")
    s.add_argument("--output", "-o", required=True, metavar="PATH", help="calibrated TOML to write")
    s.set_defaults(func=cmd_calibrate)

    s = sub.add_parser("stability", help="Floquet multipliers / Hill exponents at one speed")
    common(s)
    s.add_argument("--speed-rpm", type=float, required=True)
    s.add_argument("--damping-ratio", type=float, help="override modal damping ratio (fraction)")
    s.add_argument("--asymmetry-factor", type=float, help="scale dJ by this factor (f_dJ)")
    s.add_argument("--method", choices=["floquet", "hill"], default="floquet")
    s.add_argument("--harmonics", type=int, default=2, help="Hill truncation L")
    s.add_argument("--fail-on-unstable", action="store_true", help="exit 1 if unstable")
    s.add_argument("--modes-per-plane", type=int, default=None,
                   help="also report a modal reduction to N bending modes per plane (paper App. B)")
    s.set_defaults(func=cmd_stability)

    s = sub.add_parser("map", help="stability map over damping x asymmetry x speed (Fig. 6)")
    common(s)
    s.add_argument("--damping-ratios", default="0.005,0.02,0.05")
    s.add_argument("--asymmetry-factors", default="0.1,0.5,1,2")
    s.add_argument("--speeds-rpm", default="300:2500:400")
    s.add_argument("--method", choices=["hill", "floquet"], default="hill")
    s.add_argument("--harmonics", type=int, default=2)
    s.add_argument("--fail-on-unstable", action="store_true", help="exit 1 if any point is unstable")
    s.add_argument("--workers", type=int, default=2, help="processes over the (damping, asymmetry) rows")
    s.set_defaults(func=cmd_map)

    s = sub.add_parser("campbell", help="whirl frequencies over speed and critical speeds")
    common(s)
    s.add_argument("--speeds-rpm", default="0:2500:400")
    s.add_argument("--modes", type=int, default=None, help="number of modes (default: all)")
    s.set_defaults(func=cmd_campbell)

    try:
        from .validate_cli import add_validation_commands
    except ImportError:  # pragma: no cover - multibody commands not installed yet
        pass
    else:
        add_validation_commands(sub, common)
    return p


def _raised_in_own_code(exc: BaseException) -> bool:
    """True if the innermost frame of the traceback lies in one of this project's packages."""
    import traceback

    frames = traceback.extract_tb(exc.__traceback__)
    if not frames:
        return False
    parts = Path(frames[-1].filename).parts
    return any(p in _OWN_PACKAGES for p in parts)


def _is_input_error(exc: BaseException) -> bool:
    """Bad input: our typed errors, a ValueError our code raised on a checked value, a file error."""
    mod = type(exc).__module__.split(".")[0]
    if isinstance(exc, RuntimeError) and mod in _OWN_PACKAGES:
        return True  # e.g. mbs_models.SimulationError: a diverging simulation, named speed and time
    if isinstance(exc, OSError):
        return True  # unreadable / unwritable path: the message names it
    return isinstance(exc, ValueError) and (
        mod in _OWN_PACKAGES or isinstance(exc, (DescriptionError, UsageError)) or _raised_in_own_code(exc)
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)  # argparse itself exits 2 on bad syntax
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            rc = int(args.func(args))
        _summarise_warnings(args.command, caught)
        return rc
    except KeyboardInterrupt:
        out = getattr(args, "out", None)
        hint = f"; finished speeds are kept in {out}/points, continue with --resume" if args.command == "validate" else ""
        sys.stderr.write(f"rotorstab {args.command}: interrupted{hint}\n")
        return 130
    except Exception as exc:  # noqa: BLE001 - only our typed input errors are turned into exit 2
        if _is_input_error(exc):
            sys.stderr.write(f"rotorstab {args.command}: error: {exc}\n")
            return 2
        raise


#: Distinct warning texts shown in full; the rest are counted (a map can warn per point).
MAX_WARNINGS_SHOWN = 3


def _summarise_warnings(command: str, caught) -> None:
    """One stderr line per distinct warning (first few), and a count of the others."""
    seen: dict[str, int] = {}
    for w in caught:
        key = f"{w.category.__name__}: {w.message}"
        seen[key] = seen.get(key, 0) + 1
    for i, (k, n) in enumerate(seen.items()):
        if i == MAX_WARNINGS_SHOWN:
            sys.stderr.write(f"rotorstab {command}: ... and {len(seen) - MAX_WARNINGS_SHOWN} more distinct warnings\n")
            break
        sys.stderr.write(f"rotorstab {command}: warning: {k}" + (f" (x{n})" if n > 1 else "") + "\n")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
