"""Wall time and accuracy of the main job, ``rotorstab validate``: a baseline commit vs this tree.

Run:  python benchmarks/bench_validate.py [--baseline REF] [--workers 2] [--serial] [--tree-args "--periods 9"]

The baseline is the tree of git commit REF (default ``main``), exported with ``git archive``
to a temporary directory (the repository is not touched) and run exactly like this tree:
``python -m comparisons validate --out DIR --workers W`` with one BLAS thread per process.
Both run in the same invocation, one after the other, so the ratio compares like with like
on a shared machine. ``--serial`` adds this tree with one worker. Printed: wall time, the
ratio against the baseline, the CPU time of the job and all its workers (user + system,
the fairer number on a shared machine), verdict, max |leading delta| and max window delta
over the speeds (accuracy must not be bought with speed), and the stage timings of
``timings_s``. ``--tree-args`` adds a row of this tree run with extra ``validate`` options.
"""

import argparse
import json
import os
import resource
import shlex
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def export_tree(ref: str, into: Path) -> Path:
    """The tree of ``ref`` under ``into`` (``git archive``; the repository is not modified)."""
    blob = subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", ref], check=True,
                          capture_output=True).stdout
    tar = into / "tree.tar"
    tar.write_bytes(blob)
    with tarfile.open(tar) as t:
        t.extractall(into / "tree", filter="data")
    return into / "tree"


def _children_cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run(tree: Path, workers: int, extra: tuple[str, ...] = ()) -> tuple[float, float, dict]:
    """(wall s, CPU s of the job and its workers, results) of one ``validate`` run."""
    env = {**os.environ, "PYTHONPATH": str(tree), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "MKL_NUM_THREADS": "1"}
    with tempfile.TemporaryDirectory() as d:
        c = _children_cpu_s()
        t = time.perf_counter()
        p = subprocess.run([sys.executable, "-m", "comparisons", "validate", "--out", d, "--workers", str(workers),
                            *extra], check=False, capture_output=True, cwd=tree, env=env, text=True)
        wall = time.perf_counter() - t
        cpu = _children_cpu_s() - c
        if not (Path(d) / "results.json").exists():
            raise SystemExit(f"validate failed in {tree}: {p.stderr[-2000:]}")
        res = json.loads((Path(d) / "results.json").read_text())
    return wall, cpu, res


def _row(label: str, wall: float, cpu: float, base: float, res: dict) -> str:
    ok = [p for p in res["speeds"] if p.get("status") == "ok"]
    win = max((abs(p["max_window_delta_re_1_s"]) for p in ok), default=float("nan"))
    lead = res["summary"]["max_leading_delta_1_s"]
    st = ", ".join(f"{k[:-2] if k.endswith('_s') else k} {v:.1f}" for k, v in res["timings_s"].items()
                   if not k.startswith("side_"))
    return (f"{label:>30s} {res['summary']['n_speeds']:6d} {res['summary']['verdict']:>13s} {lead:10.2e} {win:10.2e} "
            f"{wall:9.1f} {base / wall:9.2f}x {cpu:8.1f}  {st}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--baseline", default="main", help="git commit of the baseline (default: main)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--serial", action="store_true", help="also run this tree with one worker")
    ap.add_argument("--tree-args", default="", help="also run this tree with these extra validate options, "
                    "e.g. '--periods 9'")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        base_tree = export_tree(args.baseline, Path(tmp))
        rows = [(f"{args.baseline} ({args.workers} w)", *run(base_tree, args.workers))]
        rows.append((f"this tree ({args.workers} w)", *run(ROOT, args.workers)))
        if args.tree_args:
            extra = tuple(shlex.split(args.tree_args))
            rows.append((f"this tree {args.tree_args} ({args.workers} w)", *run(ROOT, args.workers, extra)))
        if args.serial:
            rows.append(("this tree (1 w)", *run(ROOT, 1)))
    base = rows[0][1]
    print(f"{'run':>30s} {'speeds':>6s} {'verdict':>13s} {'max|lead|':>10s} {'max|win|':>10s} {'wall [s]':>9s} "
          f"{'vs base':>10s} {'CPU [s]':>8s}  stages [s]")
    for label, wall, cpu, res in rows:
        print(_row(label, wall, cpu, base, res))


if __name__ == "__main__":
    main()
