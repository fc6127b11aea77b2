"""Wall time of the main job, ``rotorstab validate``, with 2 worker processes and with 1.

Run:  python benchmarks/bench_validate.py [--skip-serial]

Each run writes to a fresh temporary directory; the stage timings come from the
``timings_s`` block of its results.json. The serial run is the baseline of the ratio.
"""

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def run(workers: int) -> tuple[float, dict]:
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "comparisons", "validate", "--out", d, "--workers", str(workers)],
                       check=False, capture_output=True)
        wall = time.perf_counter() - t
        res = json.loads((Path(d) / "results.json").read_text())
    return wall, res


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--skip-serial", action="store_true")
    args = ap.parse_args()
    runs = {2: run(2)}
    if not args.skip_serial:
        runs[1] = run(1)
    base = runs.get(1, runs[2])[0]
    print(f"{'workers':>7s} {'speeds':>6s} {'verdict':>13s} {'wall [s]':>9s} {'vs 1 worker':>12s}  stages [s]")
    for w, (wall, res) in sorted(runs.items(), reverse=True):
        st = ", ".join(f"{k[:-2] if k.endswith('_s') else k} {v:.1f}" for k, v in res["timings_s"].items())
        print(f"{w:7d} {res['summary']['n_speeds']:6d} {res['summary']['verdict']:>13s} {wall:9.1f} "
              f"{base / wall:11.2f}x  {st}")


if __name__ == "__main__":
    main()
