"""Wall time and accuracy of the main job, ``rotorstab validate``: a baseline commit vs this tree.

Run:  python benchmarks/bench_validate.py [--baseline REF] [--workers 2] [--serial]

The baseline is the tree of git commit REF (default ``main``), exported with ``git archive``
to a temporary directory (the repository is not touched) and run exactly like this tree:
``python -m comparisons validate --out DIR --workers W`` with one BLAS thread per process.
Both run in the same invocation, one after the other, so the ratio compares like with like
on a shared machine. ``--serial`` adds this tree with one worker. Printed: wall time, the
ratio against the baseline, verdict, max |leading delta| and max window delta over the
speeds (accuracy must not be bought with speed), and the stage timings of ``timings_s``.
"""

import argparse
import json
import os
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _export(ref: str, into: Path) -> Path:
    """The tree of ``ref`` under ``into`` (``git archive``; the repository is not modified)."""
    blob = subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", ref], check=True,
                          capture_output=True).stdout
    tar = into / "tree.tar"
    tar.write_bytes(blob)
    with tarfile.open(tar) as t:
        t.extractall(into / "tree", filter="data")
    return into / "tree"


def run(tree: Path, workers: int) -> tuple[float, dict]:
    env = {**os.environ, "PYTHONPATH": str(tree), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "MKL_NUM_THREADS": "1"}
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        p = subprocess.run([sys.executable, "-m", "comparisons", "validate", "--out", d, "--workers", str(workers)],
                           check=False, capture_output=True, cwd=tree, env=env, text=True)
        wall = time.perf_counter() - t
        if not (Path(d) / "results.json").exists():
            raise SystemExit(f"validate failed in {tree}: {p.stderr[-2000:]}")
        res = json.loads((Path(d) / "results.json").read_text())
    return wall, res


def _row(label: str, wall: float, base: float, res: dict) -> str:
    ok = [p for p in res["speeds"] if p.get("status") == "ok"]
    win = max((abs(p["max_window_delta_re_1_s"]) for p in ok), default=float("nan"))
    lead = res["summary"]["max_leading_delta_1_s"]
    st = ", ".join(f"{k[:-2] if k.endswith('_s') else k} {v:.1f}" for k, v in res["timings_s"].items()
                   if not k.startswith("side_"))
    return (f"{label:>22s} {res['summary']['n_speeds']:6d} {res['summary']['verdict']:>13s} {lead:10.2e} {win:10.2e} "
            f"{wall:9.1f} {base / wall:9.2f}x  {st}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--baseline", default="main", help="git commit of the baseline (default: main)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--serial", action="store_true", help="also run this tree with one worker")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        base_tree = _export(args.baseline, Path(tmp))
        rows = [(f"{args.baseline} ({args.workers} w)", *run(base_tree, args.workers))]
        rows.append((f"this tree ({args.workers} w)", *run(ROOT, args.workers)))
        if args.serial:
            rows.append(("this tree (1 w)", *run(ROOT, 1)))
    base = rows[0][1]
    print(f"{'run':>22s} {'speeds':>6s} {'verdict':>13s} {'max|lead|':>10s} {'max|win|':>10s} {'wall [s]':>9s} "
          f"{'vs base':>10s}  stages [s]")
    for label, wall, res in rows:
        print(_row(label, wall, base, res))


if __name__ == "__main__":
    main()
