"""Commands of the linear model: ``init``, ``model``, ``calibrate``, ``stability``, ``map``, ``campbell``."""

from __future__ import annotations

import argparse
import importlib
import threading
from pathlib import Path
from typing import Any

import numpy as np

from physical_description import default_toml_text, dumps_description

from linear_models.methods import METHODS, get_method

from comparisons.results import defaults
from comparisons.harness.executor import open_executor, warm_up
from comparisons.results.jsonio import cplx, write_json
from comparisons.results.schema import stamp
from comparisons.cli.options import (
    LIMITS,
    MIN_PERIODIC_SPEED_RPM,
    UsageError,
    add_common,
    add_executor_options,
    add_speed_option,
    ascending_speeds,
    check_floquet_size,
    check_hill_size,
    count,
    emit,
    finite_float,
    load,
    parse_floats,
    parse_speeds,
    positive_float,
    positive_speeds,
    progress,
    save_figures,
    writable_dir,
)



# -- init -------------------------------------------------------------------------------
def cmd_init(args: argparse.Namespace) -> int:
    from physical_description import EXAMPLES, example_toml_text

    if args.list:
        if args.path is not None:
            raise UsageError(f"PATH = {args.path!r}: --list writes nothing (give one of them)")
        emit(args, {"examples": [{"name": k, "description": v} for k, v in EXAMPLES.items()]},
             "\n".join(f"{k:10s} {v}" for k, v in EXAMPLES.items()))
        return 0
    if args.path is None:
        raise UsageError("PATH: give the TOML file to write (or --list to name the examples)")
    name = args.example
    if name not in EXAMPLES:
        raise UsageError(f"--example = {name!r}: unknown; known: {', '.join(EXAMPLES)} (rotorstab init --list)")
    p = Path(args.path)
    if p.exists() and not args.force:
        raise UsageError(f"PATH = {str(p)!r}: exists (use --force to overwrite)")
    text = default_toml_text() if name == "glider" else example_toml_text(name)
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise UsageError(f"PATH = {str(p)!r}: cannot write ({exc.strerror or exc})") from exc
    emit(args, {"written": str(p)}, f"wrote {p}")
    return 0


# -- model ------------------------------------------------------------------------------
def cmd_model(args: argparse.Namespace) -> int:
    from linear_models.fem import modes_at_rest

    d = load(args)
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
        from linear_models.convergence import band_edge_hook, converged_modes, mesh_convergence

        meshes = _meshes(args.meshes)
        conv = mesh_convergence(d, meshes, critical_modes=2, band_edges=band_edge_hook(d))
        payload["convergence"] = conv.to_dict()
        payload["converged_modes"] = converged_modes(d)
        lines += ["", *format_convergence(conv.to_dict())]
        k = payload["converged_modes"]
        if k < len(m.natural_frequencies_hz) // 2:
            lines.append(f"warning: only the first {k} mode(s) per plane of this mesh are within 1e-3 of the "
                         "converged value; raise tube.elements_per_span for results that use higher modes")
    emit(args, payload, "\n".join(lines))
    return 0


#: Finest mesh the convergence table may be asked for (190 DOF at 16; 64 is 766 DOF).
MAX_CONVERGENCE_ELEMENTS_PER_SPAN = 64


def _meshes(text: str) -> list[int]:
    vals = parse_floats(text, "--meshes")
    if any(v != int(v) for v in vals):
        raise UsageError(f"--meshes = {text!r}: elements per span must be whole numbers")
    meshes = [int(v) for v in vals]
    if any(not 1 <= v <= MAX_CONVERGENCE_ELEMENTS_PER_SPAN for v in meshes):
        raise UsageError(f"--meshes = {text!r}: elements per span must be in 1..{MAX_CONVERGENCE_ELEMENTS_PER_SPAN}")
    return meshes


def _edge_error_text(pair) -> str:
    """`` (+-x rpm)``: a band's largest stated edge error (the reduced model's), or "" if none."""
    vals = [x for x in (pair or []) if x is not None]
    return f" (+-{max(vals):.1e})" if vals and max(vals) > 0 else ""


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
        errs = c["band_edge_error_rpm"][k] if c.get("band_edge_error_rpm") else [None] * len(bands)
        bs = ", ".join(f"{a:.2f}-{b:.2f}" + _edge_error_text(e) for (a, b), e in zip(bands, errs)) or "none"
        lines.append(f"{e:6d} {c['n_dof'][k]:4d} {fs} {fw if fw is not None else float('nan'):9.2f} "
                     f"{bw if bw is not None else float('nan'):9.2f}  {bs}")
    rel = np.array(c["relative_error"], dtype=float)[0, 0, :]
    lines.append("relative error of the first mesh vs the finest: "
                 + ", ".join(f"f{i + 1} {x:+.1e}" for i, x in enumerate(rel) if np.isfinite(x)))
    return lines


# -- calibrate --------------------------------------------------------------------------
def _calibrate_from_taptest(args: argparse.Namespace, d):
    """calibrate_from_taptest on the ``modes`` and ``blade_angle_deg`` of a ``rotorstab taptest`` results.json."""
    from linear_models.calibration import calibrate_from_taptest

    from comparisons.cli.rig import read_taptest_results

    res = read_taptest_results(args.from_taptest)
    r = calibrate_from_taptest(d, res["modes"], blade_angle_deg=res["blade_angle_deg"])
    header = (f"rotorstab calibrate --from-taptest {args.from_taptest}: EI per plane fitted to the identified first "
              f"modes at blade angle {r.blade_angle_deg:g} deg (horizontal x{r.horizontal_factor:.6g}, vertical "
              f"x{r.stiffness_factor_y:.6g}; stiffness_factor_z = {r.stiffness_factor_z:.6g})")
    return r, header


def cmd_calibrate(args: argparse.Namespace) -> int:
    from linear_models.calibration import calibrate

    d = load(args)
    out = Path(args.out)
    if getattr(args, "from_taptest", None):
        r, header = _calibrate_from_taptest(args, d)
    else:
        r = calibrate(d, args.parameter, args.target_hz, mode=args.mode - 1)
        header = (
            f"rotorstab calibrate: {args.parameter} chosen so that mode {args.mode} is at "
            f"{args.target_hz} Hz (achieved {r.achieved_frequency_hz:.9g} Hz)"
        )
    writable_dir(out.parent if str(out.parent) else ".", "--out")
    out.write_text(dumps_description(r.description, header=header), encoding="utf-8")
    payload = r.to_dict()
    payload["written"] = str(out)
    emit(args, payload, f"{header}\nwrote {out}")
    return 0


# -- stability --------------------------------------------------------------------------
def _at_one_speed(args: argparse.Namespace):
    d = load(args)
    if args.damping_ratio is not None:
        d = d.with_damping_ratio(args.damping_ratio)
    if args.asymmetry_factor is not None:
        d = d.with_asymmetry_factor(args.asymmetry_factor)
    return d


def cmd_stability(args: argparse.Namespace) -> int:
    from linear_models.rotor import glider_system
    from linear_models.stability import classify

    d = _at_one_speed(args)
    method = get_method(args.method)
    if method.takes_harmonics:  # Hill: the truncation's size check, a fine mesh through its modal reduction
        r, reduced = _hill_at(d, args, method)
    else:
        check_floquet_size(d)
        r = method.solve(glider_system(d, args.speed_rpm))
    mult = np.asarray(r.multipliers)
    exps = np.asarray(r.exponents)
    order = np.argsort(-exps.real)
    verdict = classify(float(r.max_real_exponent), r.period_s)
    payload = {
        "speed_rpm": float(args.speed_rpm),
        "method": args.method,
        "harmonics": args.harmonics if method.takes_harmonics else None,
        "damping_ratio": d.damping.modal_damping_ratio,
        "asymmetry_kg_m2": d.rotor.inertia_asymmetry_kg_m2,
        "exponents_1_s": cplx(exps[order]),
        "multipliers": cplx(mult[np.argsort(-np.abs(mult))]),
        "max_real_exponent": float(r.max_real_exponent),
        "max_multiplier_modulus": float(np.max(np.abs(mult))),
        "stable": not verdict.is_unstable,  # marginal counts as not unstable
        "stability": verdict.value,  # the one rule of linear_models.stability
    }
    if method.takes_harmonics:  # the truncation's own diagnostics
        payload["harmonics"] = int(r.harmonics)
        payload["harmonics_chosen"] = args.harmonics is None
        if reduced is not None:
            payload["fine_mesh_reduction"] = {"modes_per_plane": reduced.modes_per_plane,
                                              "error_estimate_1_s": reduced.error_estimate_per_s,
                                              "full_n_dof": reduced.full_n_dof,
                                              "reduced_n_dof": int(r.exponents.size // 2),
                                              "converged": reduced.converged}
        payload["max_edge_weight"] = float(np.max(r.edge_weight)) if np.size(r.edge_weight) else 0.0
        payload["residual_eq35"] = r.residual_eq35.to_dict() if r.residual_eq35 is not None else None
        payload["certified_exact"] = bool(r.certified_exact)
    text = [
        f"{args.method} at {args.speed_rpm:g} rpm: max Re rho = {payload['max_real_exponent']:.6g} 1/s, "
        f"max |mu| = {payload['max_multiplier_modulus']:.9f} -> {verdict.value.upper()}"
    ]
    if args.modes_per_plane is not None:
        text.append(_reduction(d, args, payload))
    payload["origin"] = None  # filled with the computed band origin when unstable
    if not payload["stable"]:
        text.append(_origin_line(d, args, payload))
    if method.takes_harmonics and reduced is not None:
        text.append(f"fine mesh ({reduced.full_n_dof} DOF): solved on {reduced.modes_per_plane} modes per plane + tip "
                    f"slopes ({payload['fine_mesh_reduction']['reduced_n_dof']} DOF), max Re rho within "
                    f"{reduced.error_estimate_per_s:.1e} 1/s of the next smaller basis"
                    + ("" if reduced.converged else " (NOT converged: the basis reached its limit)"))
    if method.takes_harmonics:
        res35 = payload["residual_eq35"] or {}
        text.append(f"truncation L = {r.harmonics}{' (chosen by the edge-weight criterion)' if args.harmonics is None else ''}: max edge-block weight {payload['max_edge_weight']:.2e}; "
                    f"Eq. (35) off-diagonal ratio {res35.get('offdiag_ratio', float('nan')):.2e}")
    if args.out:
        from comparisons.report.figures import plot_multipliers

        save_figures(args, {f"multipliers_{args.speed_rpm:g}rpm": plot_multipliers(payload)})
    emit(args, payload, "\n".join(text))
    return 1 if (args.fail_on_unstable and not payload["stable"]) else 0


def _origin_line(d, args: argparse.Namespace, payload: dict) -> str:
    """The computed origin of the unstable leading exponent (``linear_models.band_origin``), into ``payload["origin"]``."""
    from linear_models.band_origin import exponent_origin

    from comparisons.harness.findings import origin_clause

    reduced = payload.get("fine_mesh_reduction")
    builder = None
    if reduced is not None:  # the band and its whirls on the fine mesh's first basis (its edges within ~0.01 rpm)
        from linear_models.mesh_policy import START_MODES_PER_PLANE, modal_builder

        builder = modal_builder(d, min(reduced["modes_per_plane"], START_MODES_PER_PLANE))
    o = exponent_origin(d, args.speed_rpm, method=args.method, harmonics=args.harmonics, system_builder=builder)
    payload["origin"] = o.to_dict() if o is not None else None
    if o is None:
        return "origin: the leading exponent is within the band search's stability threshold"
    return f"origin (band {o.band_rpm[0]:.2f}-{o.band_rpm[1]:.2f} rpm, {o.kind}): {origin_clause(o)}"


def _hill_at(d, args: argparse.Namespace, method):
    """(Hill result, fine-mesh reduction or None) at ``--speed-rpm`` (``method``: the registry's Hill).

    A mesh above ``linear_models.mesh_policy.FINE_MESH_DOF`` is solved on its modal basis
    (``linear_models.fine_mesh``), with the error estimate of the last basis step.
    """
    from linear_models.mesh_policy import is_fine
    from linear_models.rotor import glider_system

    if is_fine(d):
        from linear_models.fine_mesh import leading_exponent

        _check_reduced_hill_size(args.harmonics)
        red = leading_exponent(d, args.speed_rpm, harmonics=args.harmonics)
        return red.hill, red
    check_hill_size(d, args.harmonics)
    sys_ = glider_system(d, args.speed_rpm)
    return method.solve(sys_, harmonics=args.harmonics), None


def _check_reduced_hill_size(harmonics: int | None) -> None:
    """Refuse a user's ``--harmonics`` whose Hill problem on the largest modal basis would not fit in memory."""
    from linear_models.hill import HARMONICS_LADDER
    from linear_models.mesh_policy import MAX_MODES_PER_PLANE

    L = max(HARMONICS_LADDER) if harmonics is None else int(harmonics)
    n = 2 * (MAX_MODES_PER_PLANE + 1)  # interior modes plus the tip slope, two planes
    size = (2 * L + 1) * 2 * n
    need = 3 * 16 * size * size
    if need > LIMITS["hill_bytes"]:
        raise UsageError(f"--harmonics = {L}: the Hill hyper-matrix on the fine mesh's largest modal basis "
                         f"({n} DOF) has size {size} and needs ~{need / 2**30:.1f} GiB, above the limit "
                         f"{LIMITS['hill_bytes'] / 2**30:.0f} GiB; use a smaller --harmonics")


def _reduction(d, args: argparse.Namespace, payload: dict) -> str:
    from linear_models.reduction import reduction_effect

    red = reduction_effect(d, args.speed_rpm, args.modes_per_plane)
    payload["reduction"] = red.to_dict()
    return (f"modal reduction to {args.modes_per_plane} bending mode(s) per plane (Floquet): "
            f"max Re rho {red.reduced_max_real_exponent:.6g} 1/s, change "
            f"{red.delta_max_real_per_s:+.3e} 1/s against the full model")


# -- map --------------------------------------------------------------------------------
def cmd_map(args: argparse.Namespace) -> int:
    if args.scheduler in (None, "processes"):
        # local processes: the pool's workers start (and import the map) while this process
        # reads and checks its input
        with open_executor(args.scheduler, args.workers) as ex:
            warm_up(ex, ("linear_models.stability_map",), args.workers)
            return _run_map(args, _map_inputs(args), ex)
    inputs = _map_inputs(args)  # a Dask cluster is contacted (or started) for valid input only
    with open_executor(args.scheduler, args.workers) as ex:
        return _run_map(args, inputs, ex)


def _map_inputs(args: argparse.Namespace):
    """The map's description, grid and output directory, checked (UsageError names the option)."""
    d = load(args)
    zs = parse_floats(args.damping_ratios, "--damping-ratios")
    fs = parse_floats(args.asymmetry_factors, "--asymmetry-factors")
    sp = ascending_speeds(positive_speeds(parse_speeds(args.speeds_rpm), "--speeds-rpm", MIN_PERIODIC_SPEED_RPM),
                          "--speeds-rpm")
    points = len(zs) * len(fs) * len(sp)
    if points > LIMITS["map_points"]:
        raise UsageError(f"--damping-ratios x --asymmetry-factors x --speeds-rpm = {points} points, more than the "
                         f"limit {LIMITS['map_points']}")
    from linear_models.mesh_policy import is_fine

    fine = is_fine(d)
    if get_method(args.method).takes_harmonics:
        if fine:  # solved on the modal basis (linear_models.mesh_policy): its size is what counts
            _check_reduced_hill_size(args.harmonics)
        else:
            check_hill_size(d, args.harmonics)
    else:
        check_floquet_size(d)
    return d, zs, fs, sp, writable_dir(args.out) if args.out else None


def _prefetch(module: str) -> None:
    """Import ``module`` (in a helper thread); a failure is left to the caller's own import, which raises it."""
    try:
        importlib.import_module(module)
    except Exception:  # noqa: BLE001 -- not silenced: the main thread imports the module again and fails visibly
        pass


def _run_map(args: argparse.Namespace, inputs, ex) -> int:
    from linear_models.stability_map import stability_map

    from comparisons.harness.executor import InlineExecutor

    d, zs, fs, sp, out = inputs
    inline = isinstance(ex, InlineExecutor)
    if not inline:  # band origins need scipy (~0.3 s to import): import it while this process waits for the workers
        threading.Thread(target=_prefetch, args=("linear_models.band_origin",), daemon=True).start()
    from linear_models.mesh_policy import converged_map, is_fine

    # one process: no executor, so that all rows are swept as one task (stability_map.HILL_ROWS_PER_TASK)
    reduced = None
    if is_fine(d):  # on the modal basis, every band edge checked on the next one
        reduced = converged_map(d, zs, fs, sp, method=args.method, harmonics=args.harmonics,
                                progress=progress("map", args), executor=None if inline else ex)
        m = reduced.map
    else:
        m = stability_map(d, zs, fs, sp, method=args.method, harmonics=args.harmonics,
                          progress=progress("map", args), executor=None if inline else ex)
    from linear_models.band_origin import map_band_origins

    from comparisons.harness.findings import origin_clause

    origins = map_band_origins(d, m, system_builder=None if reduced is None else reduced.builder)
    payload = m.to_dict()
    if reduced is not None:
        payload["fine_mesh_reduction"] = reduced.to_dict()
    payload["band_origins"] = origins.to_dict()["band_origins"]
    lines = [f"stability map ({args.method}), {len(zs)} x {len(fs)} x {len(sp)} points"
             + (f", L per point {sorted(set(np.ravel(payload['harmonics_used']).tolist()))} (edge-weight criterion)"
                if payload.get("harmonics_used") is not None else "")
             + (f", {payload['tracked_points']} tracked" if payload.get("tracked_points") is not None else "")]
    if reduced is not None:
        lines.append(f"  fine mesh ({reduced.full_n_dof} DOF): solved on {reduced.modes_per_plane} modes per plane + tip "
                     f"slopes ({reduced.reduced_n_dof} DOF); every band edge checked on {reduced.check_modes_per_plane} "
                     f"modes per plane: moved by at most {reduced.max_band_edge_error_rpm:.3f} rpm"
                     + ("" if reduced.converged else f" (NOT within {reduced.edge_agree_rpm:g} rpm: the basis reached "
                                                    "its limit)"))
    any_unstable = False
    for iz, z in enumerate(zs):
        for ia, f in enumerate(fs):
            b = m.unstable_bands_rpm[iz][ia]
            any_unstable |= bool(b)
            if reduced is not None:  # each edge with its shift on the next basis
                errs = reduced.band_edge_error_rpm[iz][ia]
                bs = ", ".join(f"{lo:.2f}-{hi:.2f} (edges +-{_err_text(elo)}/{_err_text(ehi)} rpm)"
                               for (lo, hi), (elo, ehi) in zip(b, errs)) or "none"
            else:
                bs = ", ".join(f"{lo:.2f}-{hi:.2f}" for lo, hi in b) or "none"
            lines.append(f"  zeta = {z:.3g}, f_dJ = {f:g}: unstable bands [rpm]: {bs}")
            lines += [f"    {lo:.2f}-{hi:.2f}: {o.kind}: {origin_clause(o)}"
                      for (lo, hi), o in zip(b, origins.origins[iz][ia])]
    for fl in m.failures:
        lines.append(f"  failed point zeta={fl.damping_ratio}, f_dJ={fl.asymmetry_factor}, "
                     f"{fl.speed_rpm} rpm: {fl.message}")
    if out is not None:
        from comparisons.report.figures import plot_stability_map

        save_figures(args, {"stability_map": plot_stability_map(payload)})
        write_json(out / "map.json", stamp(payload, "map"))
    emit(args, payload, "\n".join(lines))
    return 1 if (args.fail_on_unstable and any_unstable) else 0


def _err_text(e: float) -> str:
    """A band edge's error estimate, a dash for an edge at the grid's end (not checked)."""
    return "-" if not np.isfinite(e) else f"{e:.3f}"


# -- campbell ---------------------------------------------------------------------------
def cmd_campbell(args: argparse.Namespace) -> int:
    import warnings

    from linear_models.campbell import campbell

    d = load(args)
    sp = parse_speeds(args.speeds_rpm)
    if np.any(sp < 0):
        raise UsageError(f"--speeds-rpm: speed {float(sp[sp < 0][0])!r} rpm must be >= 0")
    from linear_models.mesh_policy import converged_campbell, is_fine

    fine = is_fine(d)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if fine:  # on the modal basis, the modes two bases agree on (linear_models.mesh_policy)
            reduced = converged_campbell(d, sp, args.n_modes)
            c = reduced.campbell
        else:
            c = campbell(d, sp, n_modes=args.n_modes)
    payload = c.to_dict()
    payload["warnings"] = [str(w.message) for w in caught]
    lines = ["critical speeds [rpm] (crossings with 1x and 2x running speed):"]
    if fine:
        payload["fine_mesh_reduction"] = reduced.to_dict()
        lines.insert(0, f"fine mesh ({reduced.full_n_dof} DOF): whirl modes on {reduced.modes_per_plane} modes per plane "
                        f"+ tip slopes ({reduced.reduced_n_dof} DOF), {c.n_modes} mode(s) within "
                        f"{max(reduced.frequency_rel_error):.1e} (relative) of the next basis"
                        + ("" if reduced.converged else f" (NOT all within {reduced.rtol:g}: the basis reached its limit)"))
    for i, cs in enumerate(payload["critical_speeds_rpm"]):
        parts = [f"{k}: " + (", ".join(f"{x:.2f}" for x in v) or "-") for k, v in cs.items()]
        lines.append(f"  mode {i + 1}: " + "; ".join(parts))
    lines += [f"warning: {w}" for w in payload["warnings"]]
    if args.bands:
        from linear_models.band_origin import band_origin
        from linear_models.stability_map import stability_map

        if fine:
            from linear_models.mesh_policy import converged_map

            red_map = converged_map(d, [d.damping.modal_damping_ratio], [1.0], sp[sp > 0])
            own, builder = red_map.map, red_map.builder
        else:
            own, builder = stability_map(d, [d.damping.modal_damping_ratio], [1.0], sp[sp > 0]), None
        payload["band_origins"] = [band_origin(d, b, system_builder=builder).to_dict()
                                   for b in own.unstable_bands_rpm[0][0]]
    if args.out:
        from comparisons.report.figures import plot_campbell

        save_figures(args, {"campbell": plot_campbell(payload, full_range=args.full_range)})
    emit(args, payload, "\n".join(lines))
    return 0


# -- parser -----------------------------------------------------------------------------
def register(sub) -> None:
    """Add the linear-model commands to the ``rotorstab`` sub-parsers."""
    s = sub.add_parser("init", help="write the default description (or an example) as a commented TOML file",
                       description="Write the embedded glider description, or another example, as a commented "
                                   "TOML file; --list names the examples.")
    s.add_argument("path", metavar="PATH", nargs="?", default=None, help="TOML file to write")
    s.add_argument("--force", action="store_true", help="overwrite an existing file")
    s.add_argument("--example", metavar="NAME", default="glider",
                   help="which description: glider (the default), mast, stepped (see --list)")
    s.add_argument("--list", action="store_true", help="name the examples and what each is, write nothing")
    add_common(s, config=False, out=None)
    s.set_defaults(func=cmd_init)

    s = sub.add_parser("model", help="DOF count, natural frequencies at rest, mesh convergence",
                       description="DOF count, natural frequencies at rest and the mesh-convergence table.")
    add_common(s, out=None)
    s.add_argument("--no-convergence", action="store_true", help="skip the mesh-convergence table")
    s.add_argument("--meshes", default="1,2,4,8,16", help="elements per span for the convergence table")
    s.set_defaults(func=cmd_model)

    s = sub.add_parser("calibrate", help="solve for a parameter so a target frequency is met",
                       description="Solve for one description parameter so that a natural frequency is met.")
    add_common(s, out=None)
    s.add_argument("--parameter", default="wall_thickness_m",
                   choices=["wall_thickness_m", "stiffness_factor_z", "stiffness_factor_y"],
                   help="description parameter to solve for")
    s.add_argument("--target-hz", type=positive_float("--target-hz"), default=19.75,
                   help="target natural frequency, Hz (the paper's f0)")
    s.add_argument("--mode", type=count("--mode", 1, LIMITS["modes"]), default=1,
                   help="mode number to match (1 = first)")
    s.add_argument("--out", "-o", required=True, metavar="PATH", help="calibrated TOML description to write")
    s.add_argument("--from-taptest", metavar="DIR/results.json", default=None,
                   help="calibrate EI per plane to a 'rotorstab taptest' result, modelling its blade angle at rest "
                        "(--parameter/--target-hz/--mode are then not used)")
    s.set_defaults(func=cmd_calibrate)

    s = sub.add_parser("stability", help="Floquet multipliers / Hill exponents at one speed",
                       description="Floquet multipliers or Hill exponents of the periodic model at one speed.")
    add_common(s, out="the multiplier figure")
    add_speed_option(s)
    s.add_argument("--damping-ratio", type=finite_float("--damping-ratio"),
                   help="override the modal damping ratio (fraction; default: the description's)")
    s.add_argument("--asymmetry-factor", type=finite_float("--asymmetry-factor"),
                   help="scale the inertia asymmetry dJ by this factor f_dJ (default: 1)")
    s.add_argument("--method", choices=sorted(METHODS), default="floquet", help="stability method")
    s.add_argument("--harmonics", type=count("--harmonics", 1, LIMITS["harmonics"]), default=None,
                   help="Hill truncation L (harmonics -L..L; default: chosen by the edge-weight criterion)")
    s.add_argument("--fail-on-unstable", action="store_true", help="exit 1 if unstable")
    s.add_argument("--modes-per-plane", type=count("--modes-per-plane", 1, LIMITS["modes"]), default=None,
                   help="also report a modal reduction to N bending modes per plane (paper App. B)")
    s.set_defaults(func=cmd_stability)

    s = sub.add_parser("map", help="stability map over damping x asymmetry x speed (Fig. 6)",
                       description="Stability map over damping ratio x asymmetry factor x speed (paper Fig. 6).")
    add_common(s, out="figures/stability_map.png|svg and map.json")
    s.add_argument("--damping-ratios", default=",".join(f"{z:g}" for z in defaults.PAPER_DAMPING_RATIOS),
                   help="modal damping ratios (fractions), comma-separated")
    s.add_argument("--asymmetry-factors", default=",".join(f"{f:g}" for f in defaults.PAPER_ASYMMETRY_FACTORS),
                   help="factors f_dJ on the inertia asymmetry, comma-separated")
    s.add_argument("--speeds-rpm", default=defaults.MAP_SPEEDS_SPEC, help="speeds, LO:HI:N or a comma list, rpm")
    s.add_argument("--method", choices=sorted(METHODS), default="hill", help="stability method")
    s.add_argument("--harmonics", type=count("--harmonics", 1, LIMITS["harmonics"]), default=None,
                   help="Hill truncation L (default: chosen per point by the edge-weight criterion)")
    s.add_argument("--fail-on-unstable", action="store_true", help="exit 1 if any point is unstable")
    add_executor_options(s)
    s.set_defaults(func=cmd_map)

    s = sub.add_parser("campbell", help="whirl frequencies over speed and critical speeds",
                       description="Whirl frequencies of the averaged model over speed, and critical speeds.")
    add_common(s, out="figures/campbell.png|svg")
    s.add_argument("--speeds-rpm", default=defaults.CAMPBELL_SPEEDS_SPEC, help="speeds, LO:HI:N or a list, rpm")
    s.add_argument("--n-modes", type=count("--n-modes", 1, LIMITS["modes"]), default=None,
                   help="number of bending modes to follow (default: all)")
    s.add_argument("--full-range", action="store_true",
                   help="figure up to the highest mode (default: up to the crossings with the 1x/2x lines)")
    s.add_argument("--bands", action="store_true",
                   help="also compute the unstable bands at the description's damping and their origins "
                        "(band_origins), shaded in the figure")
    s.set_defaults(func=cmd_campbell)
