"""Cost and answers of the linear commands against the mesh: fine meshes at the paper mesh's cost.

Run:  python benchmarks/bench_mesh.py [--meshes 1,2,4,8,16,32] [--figure PATH] [--skip-table | --table-only]
      python benchmarks/bench_mesh.py --validate [--validate-meshes 1,4,8] [--validate-speeds RPMS]

Every row runs the command a user runs (``python -m comparisons ... --json`` in a fresh
interpreter, one BLAS thread, ``--workers 1``) on the default glider with
``tube.elements_per_span`` set, and reports wall time and the child's CPU time (user + sys,
the number to compare on a shared machine). The baseline of every ratio is the 1-element
(paper) mesh, measured in the same invocation:

1. the paper grid (3 x 4 x 400, robust Hill, band origins; ``rotorstab map``) on 1, 8 and
   32 elements per span: CPU ratio against 1 element, exit status, warnings on stderr, and
   the zeta 2 %, f_dJ 1 band on 8 and 32 elements per span (must agree within 0.05 rpm);
2. at that band's peak on 8 elements per span (from the map's band origins), the map's
   max Re rho against the exact exponent of the full, unreduced 94-DOF model
   (``linear_models.rotating_frame``: the isotropic tube is time-invariant in the rotor
   frame, so its exponents are eigenvalues, no truncation, no reduction) and against a full
   Floquet solve of that model (``linear_models.floquet`` in a fresh interpreter, its CPU
   time and peak memory; ``--skip-full-floquet`` leaves it out: ~2.3 min CPU, 1.8 GB);
3. ``rotorstab stability --method hill`` on 32 elements per span at 1299.2855 rpm and at
   10 speeds across 300-2500 rpm, each against the exact exponent;
4. ``rotorstab campbell`` (default speeds) on 32 elements per span against 1 element;
5. the cost-versus-mesh table (map of one damping ratio and asymmetry at 200 speeds, as
   the issue measured it; stability at 1299.2855 rpm; model with the meshes up to that
   one), stored as ``FIGURE.json``, and its figure (``--figure``, default
   docs/figures/mesh_cost.png), drawn from the stored tables: ``FIGURE.json`` and, where
   ``--validate`` wrote it, ``FIGURE_validate.json`` (validate's CPU per mesh, a second panel).

``--validate`` (minutes: only this section runs) measures the multibody side instead:
``rotorstab validate --sweep-only --workers 2`` (the 42 default speeds, or
``--validate-speeds``) on each of ``--validate-meshes`` against 1 element per span in the
same invocation: wall, CPU (the child and its pool), agreeing speeds, max |leading delta|,
and per point the runs, the step pair, the DOF, the modal basis observed and the multibody
tube (``full``, or the Craig-Bampton tube's fixed-interface modes); then one speed
(1125 rpm) of the 4-element full tube identified from every state (the full-state DMD that
fine meshes no longer use), for the cost the basis saves.
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"
os.environ.setdefault("MPLBACKEND", "Agg")

import argparse  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from linear_models.fem import build_dof_map  # noqa: E402
from physical_description import default_description, dumps_description  # noqa: E402

PAPER_MESHES = (8, 32)
BAND_AGREE_RPM = 0.05  # the issue's demand on the zeta 2 %, f_dJ 1 band between 8 and 32 el/span
PEAK_AGREE_PER_S = 1e-4  # map value at the band peak vs the full model
PEAK_STAB_RPM = 1299.2855
LEADING_EXPECTED, LEADING_TOL = 0.0975, 0.01  # the issue's converged leading exponent at the peak, 1/s
STABILITY_SPEEDS = np.linspace(300.0, 2500.0, 10)


def run(args: list[str]) -> tuple[float, float, int, dict | None, str]:
    """(wall s, child CPU s, exit status, JSON payload or None, stderr) of one command."""
    cmd = [sys.executable, "-m", "comparisons", *args]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        t = time.perf_counter()
        p = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=out, stderr=err)
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t
        rc = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        text, etext = out.read().decode(), err.read().decode()
    try:
        payload = json.loads(text) if text.strip() else None
    except json.JSONDecodeError:
        payload = None
    return wall, ru.ru_utime + ru.ru_stime, rc, payload, etext.strip()


def config(tmp: Path, eps: int) -> Path:
    p = tmp / f"glider_{eps}.toml"
    if not p.exists():
        p.write_text(dumps_description(default_description().with_tube(elements_per_span=eps)), encoding="utf-8")
    return p


def band(payload: dict, zeta: float = 0.02, f_dj: float = 1.0):
    iz = payload["damping_ratios"].index(zeta)
    ia = payload["asymmetry_factors"].index(f_dj)
    return payload["unstable_bands_rpm"][iz][ia], payload["band_origins"][iz][ia]


def exact_leading(eps: int, rpm: float) -> float:
    from linear_models.rotating_frame import rotating_frame_exponents

    d = default_description().with_tube(elements_per_span=eps)
    return float(rotating_frame_exponents(d, rpm).max_real_exponent)


FULL_FLOQUET = """
import numpy as np
from linear_models.floquet import floquet
from linear_models.rotor import glider_system
from physical_description import default_description
print(float(np.max(floquet(glider_system(default_description().with_tube(elements_per_span={eps}), {rpm!r})).exponents.real)))
"""


def run_snippet(code: str, what: str, *python_flags: str) -> tuple[str, float, float, float]:
    """(stdout, wall s, CPU s, peak RSS MB) of ``code`` run in a fresh interpreter on this tree.

    Raises SystemExit naming ``what`` with the snippet's stderr if it fails.
    """
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        t = time.perf_counter()
        p = subprocess.Popen([sys.executable, *python_flags, "-c", code], cwd=ROOT, env=env, stdout=out, stderr=err)
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t
        out.seek(0)
        err.seek(0)
        if os.waitstatus_to_exitcode(status) != 0:
            raise SystemExit(f"{what}: {err.read().decode().strip()}")
        return out.read().decode(), wall, ru.ru_utime + ru.ru_stime, ru.ru_maxrss / 1024.0


def full_floquet(eps: int, rpm: float) -> tuple[float, float, float, float]:
    """(max Re rho, wall s, CPU s, peak RSS MB) of the full, unreduced Floquet solve in a fresh interpreter."""
    text, wall, cpu, rss = run_snippet(FULL_FLOQUET.format(eps=eps, rpm=rpm), f"full Floquet on {eps} el/span",
                                       "-W", "error::RuntimeWarning")
    return float(text), wall, cpu, rss


def paper_grid(tmp: Path, with_full_floquet: bool = True) -> None:
    print("== paper grid (3 x 4 x 400, robust Hill, band origins), rotorstab map --workers 1 ==")
    print(f"{'el/span':>7s} {'wall s':>7s} {'CPU s':>7s} {'CPU/1 el':>8s} {'exit':>4s}  zeta 2 %, f_dJ 1 band [rpm]"
          f"  max edge shift [rpm]  stderr")
    bands, base = {}, None
    for eps in (1, *PAPER_MESHES):
        wall, cpu, rc, pl, err = run(["map", "--config", str(config(tmp, eps)), "--workers", "1", "--json"])
        base = cpu if eps == 1 else base
        b, origins = band(pl)
        bands[eps] = (b, origins)
        red = (pl.get("fine_mesh_reduction") or {}).get("max_band_edge_error_rpm")
        print(f"{eps:7d} {wall:7.2f} {cpu:7.2f} {cpu / base:8.2f} {rc:4d}  "
              + ", ".join(f"{lo:.3f}-{hi:.3f}" for lo, hi in b)
              + f"  {'-' if red is None else f'{red:.4f}':>20s}  {err.splitlines()[-1] if err else '(none)'}")
    (b8, o8), (b32, _) = bands[8], bands[32]
    diff = max(abs(x - y) for p, q in zip(b8, b32) for x, y in zip(p, q))
    print(f"band 8 vs 32 el/span: max edge difference {diff:.4f} rpm (demand <= {BAND_AGREE_RPM})")
    pk = o8[0]
    exact = exact_leading(8, pk["peak_rpm"])
    print(f"peak on 8 el/span at {pk['peak_rpm']:.3f} rpm: map {pk['peak_real_exponent_1_s']:.7f} 1/s, full "
          f"94-DOF model (exact, rotating frame) {exact:.7f} 1/s, difference "
          f"{abs(pk['peak_real_exponent_1_s'] - exact):.2e} (demand <= {PEAK_AGREE_PER_S:g})")
    if with_full_floquet:
        fq, wall, cpu, rss = full_floquet(8, pk["peak_rpm"])
        print(f"  full 94-DOF Floquet: {fq:.7f} 1/s, map - Floquet {abs(pk['peak_real_exponent_1_s'] - fq):.2e}, "
              f"Floquet - exact {abs(fq - exact):.2e}; {wall:.1f} s wall, {cpu:.1f} s CPU, {rss:.0f} MB")


def stability_rows(tmp: Path) -> None:
    print("\n== rotorstab stability --method hill on 32 el/span (382 DOF) ==")
    print(f"{'rpm':>10s} {'wall s':>7s} {'CPU s':>7s} {'max Re rho':>12s} {'exact':>12s} {'est. err':>9s}")
    for rpm in (PEAK_STAB_RPM, *STABILITY_SPEEDS):
        wall, cpu, rc, pl, err = run(["stability", "--config", str(config(tmp, 32)), "--speed-rpm", f"{rpm:.4f}",
                                      "--method", "hill", "--json"])
        if rc != 0:
            raise SystemExit(f"stability at {rpm} rpm: exit {rc}: {err}")
        est = pl["fine_mesh_reduction"]["error_estimate_1_s"]
        print(f"{rpm:10.4f} {wall:7.2f} {cpu:7.2f} {pl['max_real_exponent']:+12.6f} {exact_leading(32, rpm):+12.6f}"
              f" {est:9.1e}")
    print(f"(demand at {PEAK_STAB_RPM} rpm: <= 5 s and {LEADING_EXPECTED:+.4f} +- {LEADING_TOL} 1/s)")


def campbell_rows(tmp: Path) -> None:
    print("\n== rotorstab campbell (default speeds) ==")
    print(f"{'el/span':>7s} {'wall s':>7s} {'CPU s':>7s} {'CPU/1 el':>8s} {'modes':>5s}  fwd 1x mode 1 [rpm]")
    base = None
    for eps in (1, 32):
        wall, cpu, rc, pl, err = run(["campbell", "--config", str(config(tmp, eps)), "--json"])
        if rc != 0:
            raise SystemExit(f"campbell on {eps} el/span: exit {rc}: {err}")
        base = cpu if eps == 1 else base
        print(f"{eps:7d} {wall:7.2f} {cpu:7.2f} {cpu / base:8.2f} {len(pl['forward_hz']):5d}  "
              f"{pl['critical_speeds_rpm'][0]['forward_1x']}")


def cost_table(tmp: Path, meshes: tuple[int, ...], figure: Path | None) -> None:
    print("\n== cost against the mesh (CPU s of the command; map: zeta 2 %, f_dJ 1, 300:2500:200) ==")
    print(f"{'el/span':>7s} {'DOF':>5s} {'map':>7s} {'stability':>9s} {'model':>7s}  model --meshes")
    rows = {"map": [], "stability": [], "model": []}
    for eps in meshes:
        cfg = str(config(tmp, eps))
        cm = run(["map", "--config", cfg, "--damping-ratios", "0.02", "--asymmetry-factors", "1",
                  "--speeds-rpm", "300:2500:200", "--workers", "1", "--json"])
        cs = run(["stability", "--config", cfg, "--speed-rpm", str(PEAK_STAB_RPM), "--method", "hill", "--json"])
        upto = ",".join(str(m) for m in meshes if m <= eps)
        cmod = run(["model", "--meshes", upto, "--json"])
        for name, r in (("map", cm), ("stability", cs), ("model", cmod)):
            if r[2] != 0:
                raise SystemExit(f"{name} on {eps} el/span: exit {r[2]}: {r[4]}")
            rows[name].append(r[1])
        print(f"{eps:7d} {build_dof_map(default_description().with_tube(elements_per_span=eps)).n_dof:5d} "
              f"{cm[1]:7.2f} {cs[1]:9.2f} {cmod[1]:7.2f}  {upto}")
    print(f"model --meshes {','.join(str(m) for m in meshes)} CPU {rows['model'][-1]:.2f} s (demand <= 10 s)")
    if figure is not None:
        record = figure.with_suffix(".json")
        record.parent.mkdir(parents=True, exist_ok=True)
        record.write_text(json.dumps({"elements_per_span": list(meshes), "cpu_s": rows}, indent=1) + "\n",
                          encoding="utf-8")
        print(f"table: {record}")
        draw_cost_figure(figure)


def draw_cost_figure(figure: Path) -> None:
    """The cost figure from the stored tables: ``FIGURE.json`` (the linear commands) and, where
    it exists, ``FIGURE_validate.json`` (``--validate``'s CPU per mesh)."""
    from comparisons.report.figures.linear_plots import plot_mesh_cost

    data = json.loads(figure.with_suffix(".json").read_text(encoding="utf-8"))
    mb = figure.with_name(figure.stem + "_validate.json")
    if mb.exists():
        data["multibody"] = json.loads(mb.read_text(encoding="utf-8"))
    plot_mesh_cost(data).savefig(figure, dpi=110)
    print(f"figure: {figure}")


FULL_STATE_POINT = """
import time
from comparisons.harness.validation import identify_mbs, n_trajectories, predict, step_plan, SimulationSettings
from physical_description import default_description
d = default_description().with_tube(elements_per_span={eps})
p = predict(d, {rpm!r})
i = identify_mbs(d, {rpm!r}, refine=False, plan=step_plan(p))
print(n_trajectories(d, SimulationSettings()), i.steps_per_period[0], i.steps_per_period[1],
      i.max_real_exponent - p.floquet_max_real_exponent)
"""
FULL_STATE_RPM = 1125.0


def validate_rows(tmp: Path, meshes: tuple[int, ...], speeds: str | None, keep: Path | None = None,
                  record: Path | None = None) -> None:
    print("\n== rotorstab validate --sweep-only --workers 2 (multibody runs + identification per speed) ==")
    print(f"{'el/span':>7s} {'DOF':>4s} {'wall s':>7s} {'CPU s':>8s} {'CPU/1 el':>8s} {'agree':>6s} {'max|lead d|':>11s}"
          f" {'runs':>6s} {'steps/T_P':>10s} {'basis m':>7s} {'top rad/s':>9s} {'skip T_P':>8s} {'tube m':>6s} {'wall s/pt':>9s}")
    base = None
    cpus = []
    for eps in meshes:
        out = (keep or tmp) / f"validate_{eps}"
        extra = ["--speeds-rpm", speeds] if speeds else []
        wall, cpu, rc, _, err = run(["validate", "--config", str(config(tmp, eps)), "--sweep-only", "--workers", "2",
                                     "--out", str(out), "-q", *extra])
        if rc not in (0, 1):
            raise SystemExit(f"validate on {eps} el/span: exit {rc}: {err}")
        res = json.loads((out / "results.json").read_text(encoding="utf-8"))
        pts = [p for p in res["speeds"] if p["status"] == "ok"]
        st = [p["settings"] for p in pts]
        base = cpu if eps == 1 else base
        cpus.append(cpu)
        runs = sorted({s["trajectories"] for s in st})
        steps = sorted({tuple(s["steps_per_period"]) for s in st})
        ms = sorted({s.get("observed_modes_per_plane", "-") for s in st}, key=str)
        tops = [s["observed_top_rad_s"] for s in st if "observed_top_rad_s" in s]
        skips = [s["transient_periods"] for s in st if "transient_periods" in s]
        tube_m = sorted({s["mbs_tube_modes"] for s in st if "mbs_tube_modes" in s})
        sm = res["summary"]
        print(f"{eps:7d} {build_dof_map(default_description().with_tube(elements_per_span=eps)).n_dof:4d} {wall:7.1f} "
              f"{cpu:8.1f} {cpu / base if base else float('nan'):8.2f} {sm['n_agree']:3d}/{sm['n_speeds']:<2d} "
              f"{sm['max_leading_delta_1_s']:11.2e} {','.join(map(str, runs)):>6s} "
              f"{' '.join(f'{a}/{b}' for a, b in steps):>10s} {','.join(map(str, ms)):>7s} "
              f"{(f'{max(tops):.0f}' if tops else '-'):>9s} "
              f"{(f'{min(skips)}-{max(skips)}' if skips else '-'):>8s} "
              f"{(','.join(map(str, tube_m)) if tube_m else 'full'):>6s} "
              f"{sum(s['wall_time_s'] for s in st) / max(len(st), 1):9.1f}")
        if sm["n_agree"] != sm["n_speeds"]:
            for p in res["speeds"]:
                if p.get("verdict") != "agree":
                    print(f"    {p['speed_rpm']:.3f} rpm: {p.get('verdict', p['status'])}: {p.get('reasons') or p['message']}")
    if record is not None and speeds is None:  # the figure's multibody panel: the 42 default speeds only
        record.write_text(json.dumps({"elements_per_span": list(meshes), "cpu_s": {"validate --sweep-only": cpus}},
                                     indent=1) + "\n", encoding="utf-8")
        print(f"table: {record}")
    eps = 4
    text, wall, cpu, _ = run_snippet(FULL_STATE_POINT.format(eps=eps, rpm=FULL_STATE_RPM), "full-state point")
    n_runs, n1, n2, delta = text.split()
    print(f"every state observed (full-state DMD), {eps} el/span at {FULL_STATE_RPM:g} rpm, one point: {n_runs} runs, "
          f"steps {n1}/{n2} per T_P, leading delta {float(delta):.1e} 1/s, {wall:.1f} s wall, "
          f"{cpu:.1f} s CPU")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--meshes", default="1,2,4,8,16,32", help="elements per span of the cost table")
    ap.add_argument("--figure", default=str(ROOT / "docs" / "figures" / "mesh_cost.png"),
                    help="cost-versus-mesh figure to write ('' for none)")
    ap.add_argument("--skip-table", action="store_true", help="only the paper grid and stability rows")
    ap.add_argument("--skip-full-floquet", action="store_true",
                    help="leave out the full 94-DOF Floquet solve at the band peak (~2.3 min CPU, 1.8 GB)")
    ap.add_argument("--validate", action="store_true",
                    help="only the validate rows (minutes): 42 speeds per mesh of --validate-meshes")
    ap.add_argument("--validate-meshes", default="1,4,8", help="elements per span of the validate rows (1 first)")
    ap.add_argument("--validate-speeds", default=None, help="speeds of the validate rows (default: validate's own)")
    ap.add_argument("--validate-keep", default=None, help="keep each mesh's validate output in DIR/validate_N")
    ap.add_argument("--table-only", action="store_true", help="only the cost table and its figure")
    args = ap.parse_args()
    figure = Path(args.figure) if args.figure else None
    if args.validate:
        with tempfile.TemporaryDirectory() as tmp:
            validate_rows(Path(tmp), tuple(int(x) for x in args.validate_meshes.split(",")), args.validate_speeds,
                          Path(args.validate_keep) if args.validate_keep else None,
                          None if figure is None else figure.with_name(figure.stem + "_validate.json"))
        if figure is not None and figure.with_suffix(".json").exists():
            draw_cost_figure(figure)
        return
    if args.table_only:
        with tempfile.TemporaryDirectory() as tmp:
            cost_table(Path(tmp), tuple(int(x) for x in args.meshes.split(",")), figure)
        return
    with tempfile.TemporaryDirectory() as tmp:
        paper_grid(Path(tmp), with_full_floquet=not args.skip_full_floquet)
        stability_rows(Path(tmp))
        campbell_rows(Path(tmp))
        if not args.skip_table:
            cost_table(Path(tmp), tuple(int(x) for x in args.meshes.split(",")),
                       Path(args.figure) if args.figure else None)


if __name__ == "__main__":
    main()
