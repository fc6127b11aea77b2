"""`rotorstab model`'s mesh-convergence table (meshes 1, 2, 4, 8, 16): this tree vs a baseline commit.

Run:  python benchmarks/bench_model.py [--baseline REF] [--scaling]

End to end, as the user runs it: ``python -m comparisons model [--config aniso.toml] --json``
in a fresh interpreter with one BLAS thread, for the isotropic default tube and the
anisotropic one (``stiffness_factor_z = 0.95``), first in the tree of git commit REF
(default ``main``, exported with ``git archive`` to a temporary directory; the repository
is not touched), then in this tree, one after the other in the same invocation. Printed per
run: wall time, CPU time (user + sys of the child, the number to compare on a shared
machine), peak resident memory, the CPU ratio against the baseline, and the largest
differences of the table's content against the baseline: band edges (rpm), critical speeds
(rpm) and frequencies (Hz).

``--scaling`` adds, in this process, the CPU time per mesh (1 ... 32 elements per span) of
the two parts of the table that depend on the mesh: the 1x critical speeds and the band-edge
refinement (meshes after the first; the first mesh's cost is its band search).
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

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
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_validate import export_tree  # noqa: E402  (same baseline export as the validate benchmark)
from physical_description import default_description, dumps_description  # noqa: E402

ANISO = 0.95
SCALING_MESHES = (1, 2, 4, 8, 16, 32)


def run(tree: Path, config: Path | None) -> tuple[float, float, float, dict]:
    """(wall s, child CPU s, peak RSS MB, JSON payload) of one ``model --json`` run in ``tree``."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    cmd = [sys.executable, "-m", "comparisons", "model", "--json"] + (["--config", str(config)] if config else [])
    with tempfile.TemporaryFile() as out:
        t = time.perf_counter()
        p = subprocess.Popen(cmd, cwd=tree, env=env, stdout=out, stderr=subprocess.DEVNULL)
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t
        p.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        text = out.read().decode()
    if p.returncode != 0:
        raise SystemExit(f"model failed in {tree} (exit {p.returncode})")
    return wall, ru.ru_utime + ru.ru_stime, ru.ru_maxrss / 1024.0, json.loads(text)


def _max_diff(a, b) -> float:
    x, y = np.array(a, dtype=float), np.array(b, dtype=float)
    if x.shape != y.shape:
        return float("inf")
    d = np.abs(x - y)
    return float(np.nanmax(d)) if np.any(np.isfinite(d)) else 0.0


def differences(new: dict, old: dict) -> tuple[float, float, float]:
    """Largest |new - old| of the band edges (rpm), critical speeds (rpm), frequencies (Hz)."""
    cn, co = new["convergence"], old["convergence"]
    bands = _max_diff(cn["band_edges"], co["band_edges"])
    crit = max(_max_diff(cn[k], co[k]) for k in ("forward_1x_rpm", "backward_1x_rpm"))
    freq = _max_diff(cn["frequencies_hz"], co["frequencies_hz"])
    return bands, crit, freq


def scaling() -> None:
    """CPU time per mesh of the 1x critical speeds and of the band-edge refinement, this process."""
    from linear_models.campbell import critical_speeds
    from linear_models.convergence import band_edge_hook
    from linear_models.reduction import plane_modes

    print(f"\n{'tube':>12s} {'el/span':>7s} {'DOF':>4s} {'critical speeds cpu s':>22s} {'band edges cpu s':>17s}")
    for z in (1.0, ANISO):
        d = default_description().with_tube(stiffness_factor_z=z)
        hook = band_edge_hook(d)
        for e in SCALING_MESHES:
            de = d.with_tube(elements_per_span=e)
            c = time.process_time()
            critical_speeds(de, order=1, n_modes=2)
            tc = time.process_time() - c
            c = time.process_time()
            hook(de)
            te = time.process_time() - c
            n = sum(sh.shape[1] for sh in plane_modes(de).shapes)
            label = "isotropic" if z == 1.0 else f"aniso {z}"
            print(f"{label:>12s} {e:7d} {n:4d} {tc:22.3f} {te:17.3f}" + ("   (band search)" if e == 1 else ""))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--baseline", default="main", help="git commit of the baseline (default: main)")
    ap.add_argument("--scaling", action="store_true", help="also the CPU time per mesh in this process")
    args = ap.parse_args()
    print(f"{'tube':>12s} {'run':>14s} {'wall s':>7s} {'cpu s':>6s} {'peak MB':>8s} {'cpu ratio':>9s} "
          f"{'max |d edge| rpm':>16s} {'max |d crit| rpm':>16s} {'max |d f| Hz':>12s}")
    with tempfile.TemporaryDirectory() as tmp:
        base_tree = export_tree(args.baseline, Path(tmp))
        aniso = Path(tmp) / "aniso.toml"
        aniso.write_text(dumps_description(default_description().with_tube(stiffness_factor_z=ANISO),
                                           header="bench_model: anisotropic tube"))
        for label, cfg in (("isotropic", None), (f"aniso {ANISO}", aniso)):
            wb, cb, mb, old = run(base_tree, cfg)
            wn, cn, mn, new = run(ROOT, cfg)
            db, dc, df = differences(new, old)
            print(f"{label:>12s} {args.baseline[:14]:>14s} {wb:7.2f} {cb:6.2f} {mb:8.0f} {1.0:9.2f}")
            print(f"{label:>12s} {'this tree':>14s} {wn:7.2f} {cn:6.2f} {mn:8.0f} {cb / cn:9.2f} "
                  f"{db:16.2e} {dc:16.2e} {df:12.1e}")
    if args.scaling:
        scaling()


if __name__ == "__main__":
    main()
