"""Cost of the simulated experiments: a 60 s run-up, the ramp drive vs constant speed, the tap test.

Run:  PYTHONPATH=. python benchmarks/bench_experiments.py [--duration-s 60]

Rows (same model, sensors and integrator -- generalized alpha, index 3,
:data:`mbs_models.experiments.OPERATION_SOLVER` -- and the same step h = 1/4096 s):
  (a) constant speed 1400 rpm, unbalance, ``duration`` s (the baseline: built-in velocity constraint);
  (b) the run-up 300 -> 2500 rpm in ``duration`` s: the drive's symbolic ``offsetUserFunction_t``;
  (c) (b) with the 2/rev tip force (two more symbolic load functions);
  (d) (a) on the default Newmark / index-2 settings (what the drift fix costs);
  (e) one tap-test direction (rotor locked, 4 s at 8192 Hz, Newmark).
Prints wall time, steps/s and each row's ratio of wall time to (a). The ramp's cost over
constant speed is (b)/(a). Timings on a shared machine vary by 2x; compare ratios in one run.
"""

from __future__ import annotations

import argparse
import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

from mbs_models import exudyn_model as em  # noqa: E402
from mbs_models import experiments as ex  # noqa: E402
from physical_description import default_description  # noqa: E402

#: Integration step of the operating runs (oversampling 2 at 2048 Hz).
STEP_S = 1.0 / 4096.0
CONSTANT_RPM = 1400.0


def _constant(desc, duration_s: float, solver) -> tuple[float, int]:
    drive = em.Drive(em.DRIVE_CONSTANT_SPEED, em.speed_rad_s(CONSTANT_RPM), 0.0)
    (h,) = em.build_copies(desc, drive, [None], accelerations=True, unbalance_kg_m=desc.rig.unbalance_kg_m)
    n = int(round(duration_s / STEP_S))
    run = em.solve(h, solver, n, STEP_S)
    assert run.ok, run.message
    return run.wall_time_s, n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration-s", type=float, default=60.0)
    args = ap.parse_args()
    d = default_description()
    dur = args.duration_s
    rows = []
    w, n = _constant(d, dur, ex.OPERATION_SOLVER)
    rows.append(("(a) constant speed, gen. alpha idx 3", w, n))
    r = ex.simulate_ramp(d, 300.0, 2500.0, dur)
    rows.append(("(b) ramp 300->2500 rpm (symbolic drive)", r.wall_time_s, r.n_steps))
    r = ex.simulate_ramp(d, 300.0, 2500.0, dur, two_per_rev_n=1.0)
    rows.append(("(c) ramp + 2/rev force (symbolic loads)", r.wall_time_s, r.n_steps))
    w, n = _constant(d, dur, em.SolverSettings())
    rows.append(("(d) constant speed, Newmark idx 2 (drifts)", w, n))
    r = ex.simulate_hit(d, 0)
    rows.append(("(e) tap test, one direction (locked)", r.wall_time_s, r.n_steps))
    base = rows[0][1]
    print(f"simulated duration {dur:g} s, step {STEP_S:.3g} s (tap test: 4 s at 1/8192 s)")
    print(f"{'variant':<44} {'steps':>8} {'wall s':>8} {'steps/s':>9} {'ratio':>6}")
    for name, wall, n in rows:
        print(f"{name:<44} {n:>8d} {wall:>8.2f} {n / wall:>9.0f} {wall / base:>6.2f}")


if __name__ == "__main__":
    main()
