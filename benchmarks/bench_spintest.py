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
  (e) the baseline of the ambient row: the same constant-speed model with the ambient run's
      two ``LoadCoordinate`` loads at the tip, constant, at the ambient step (2 x 2048 Hz);
  (f) :func:`mbs_models.spin_hits.simulate_ambient` over ``record_s``: the same loads set
      from the random-force table by a pre-step Python function (the one callback in a
      solver loop of the project: a symbolic user function cannot index a table), so
      (f) / (e) is the callback's cost.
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

import exudyn.itemInterface as eii  # noqa: E402
import numpy as np  # noqa: E402

from comparisons.harness.spin_test import identify_file, run_spintest  # noqa: E402
from comparisons.testlab.uff import read_uff58, write_uff58  # noqa: E402
from mbs_models import exudyn_model as em  # noqa: E402
from mbs_models.experiments import OPERATION_SOLVER  # noqa: E402
from mbs_models.spin_hits import SPIN_OVERSAMPLING, simulate_ambient, simulate_spin_hits  # noqa: E402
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
    h_amb = 1.0 / (fs * 2)
    n_amb = int(round(a.record_s / h_amb))
    (handle,) = em.build_copies(desc, em.Drive(em.DRIVE_CONSTANT_SPEED, em.speed_rad_s(a.speed_rpm), 0.0), [None],
                                accelerations=True)
    bmap = handle.part.layout.beam_map
    for i in bmap.tip_displacements:
        mk = handle.mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=handle.part.tube_nodes[bmap.tube_node_of_dof[i]],
                                                           coordinate=bmap.coordinate_of_dof[i]))
        handle.mbs.AddLoad(eii.LoadCoordinate(markerNumber=mk, load=0.01))
    handle.mbs.Assemble()
    t0 = time.perf_counter()
    em.solve(handle, OPERATION_SOLVER, n_amb, h_amb)
    t_loads = time.perf_counter() - t0
    t0 = time.perf_counter()
    simulate_ambient(desc, a.speed_rpm, record_s=a.record_s, rng=np.random.default_rng(0))
    t_amb = time.perf_counter() - t0
    rows = [("(a) read the UFF file", t_read, 1.0),
            (f"(b) identify {a.hits} hits x {a.record_s:g} s x 4 ch", t_ident, t_ident / t_read),
            (f"(c) constant-speed run, {a.record_s:g} s, no hammer", t_plain, 1.0),
            ("(d) one spin-test hit (symbolic hammer, decimation)", t_hit, t_hit / t_plain),
            (f"(e) constant loads at the tip, {a.record_s:g} s, ambient step", t_loads, 1.0),
            ("(f) ambient run (pre-step force table)", t_amb, t_amb / t_loads)]
    print(f"spin test at {a.speed_rpm:g} rpm, {fs:g} Hz, step {h:.3g} s ({n} steps per hit)")
    print(f"{'row':<52} {'wall s':>8} {'ratio':>7}")
    for name, t, r in rows:
        print(f"{name:<52} {t:8.3f} {r:7.2f}")
    print(f"spintest cost per simulated second: {t_hit / a.record_s:.3f} s "
          f"({np.round(t_hit / a.record_s * a.hits * a.record_s, 1)} s for {a.hits} hits x {a.record_s:g} s)")
    print(f"ambient spintest cost per simulated second: {t_amb / a.record_s:.3f} s "
          f"({t_amb / a.record_s * 60:.0f} s for a 60 s record)")


if __name__ == "__main__":
    main()
