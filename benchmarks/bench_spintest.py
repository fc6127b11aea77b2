"""Cost of the spin test: ``identify`` on a 6 hits x 3 s x 4 channels file, and ``spintest`` per simulated second.

Run:  PYTHONPATH=. python benchmarks/bench_spintest.py [--speed-rpm 1125] [--hits 6] [--record-s 3]

All rows in one run:
  (a) the baseline of the file rows: reading the UFF file (pyuff, binary dataset 58);
  (b) :func:`comparisons.harness.spin_test.identify_file`: read, group, lift, ERA/Kung over
      the orders, jackknife, Floquet of the configured model and the 4 mutations
      (the issue asks <= 2 s for this file);
  (c) the baseline of the simulation rows: one constant-speed run of the multibody model
      without a hammer, ``record_s`` at the spin test's step (the model's own cost);
  (d) one hit of :func:`mbs_models.spin_hits.simulate_spin_hits` (the same run with the
      symbolic hammer load -- no Python callback in the solver loop -- and the decimation).
Prints the wall time of each row, its ratio to its baseline, and the spin test's cost per
simulated second (row d / record_s). Row (d)'s ~5x is the load's, not the symbolic
function's: a constant ``LoadCoordinate`` costs the same (measured separately). Timings on a shared machine vary by 2x; compare the
ratios within one run.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import numpy as np  # noqa: E402

from comparisons.harness.spin_test import identify_file, run_spintest  # noqa: E402
from comparisons.testlab.uff import read_uff58, write_uff58  # noqa: E402
from mbs_models import exudyn_model as em  # noqa: E402
from mbs_models.experiments import OPERATION_SOLVER  # noqa: E402
from mbs_models.spin_hits import SPIN_OVERSAMPLING, simulate_spin_hits  # noqa: E402
from physical_description import default_description  # noqa: E402

#: Repeats of the file rows (minimum taken).
REPEATS = 3


def _best(fn, repeats: int = REPEATS) -> float:
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return min(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speed-rpm", type=float, default=1125.0)
    ap.add_argument("--hits", type=int, default=6)
    ap.add_argument("--record-s", type=float, default=3.0)
    a = ap.parse_args()
    desc = default_description()
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "spintest.uff"
        write_uff58(f, run_spintest(desc, a.speed_rpm, hits=a.hits, record_s=a.record_s))
        identify_file(desc, f)  # warm the imports and caches once
        t_read = _best(lambda: read_uff58(f))
        t_ident = _best(lambda: identify_file(desc, f))
    fs = desc.rig.sample_rate_hz
    h = 1.0 / (fs * SPIN_OVERSAMPLING)
    n = int(round(a.record_s / h))
    (handle,) = em.build_copies(desc, em.Drive(em.DRIVE_CONSTANT_SPEED, em.speed_rad_s(a.speed_rpm), 0.0), [None],
                                accelerations=True)
    t0 = time.perf_counter()
    em.solve(handle, OPERATION_SOLVER, n, h)
    t_plain = time.perf_counter() - t0
    t0 = time.perf_counter()
    simulate_spin_hits(desc, a.speed_rpm, [0.3], [0], record_s=a.record_s)
    t_hit = time.perf_counter() - t0
    rows = [("(a) read the UFF file", t_read, 1.0),
            (f"(b) identify {a.hits} hits x {a.record_s:g} s x 4 ch", t_ident, t_ident / t_read),
            (f"(c) constant-speed run, {a.record_s:g} s, no hammer", t_plain, 1.0),
            ("(d) one spin-test hit (symbolic hammer, decimation)", t_hit, t_hit / t_plain)]
    print(f"spin test at {a.speed_rpm:g} rpm, {fs:g} Hz, step {h:.3g} s ({n} steps per hit)")
    print(f"{'row':<52} {'wall s':>8} {'ratio':>7}")
    for name, t, r in rows:
        print(f"{name:<52} {t:8.3f} {r:7.2f}")
    print(f"spintest cost per simulated second: {t_hit / a.record_s:.3f} s "
          f"({np.round(t_hit / a.record_s * a.hits * a.record_s, 1)} s for {a.hits} hits x {a.record_s:g} s)")


if __name__ == "__main__":
    main()
