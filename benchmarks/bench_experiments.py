"""Cost of the simulated experiments: the ramp drive (symbolic vs Python callback) vs constant speed.

Run:  PYTHONPATH=. python benchmarks/bench_experiments.py [--duration-s 60]

All rows in one run, same model, sensors, integrator (generalized alpha, index 3,
:data:`mbs_models.experiments.OPERATION_SOLVER`) and step h = 1/4096 s:
  (a) constant speed at the ramp's mean speed, unbalance (the baseline: built-in velocity constraint);
  (b) the ramp 300 -> 2500 rpm in ``duration`` s, drive = symbolic ``offsetUserFunction_t``
      (what :func:`mbs_models.experiments.simulate_ramp` uses);
  (c) the same ramp, drive = a Python ``offsetUserFunction_t`` (a callback per evaluation);
  (d) (b) with the 2/rev tip force (two more symbolic load functions);
  (e) one tap-test direction (rotor locked, 4 s at 8192 Hz, trapezoidal), for scale.
Prints steps, Newton iterations (Exudyn's count), wall time, steps/s and each row's ratio of
wall time to (a). Timings on a shared machine vary by 2x; compare the ratios within one run.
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
#: The ramp of the paper's run-up (its Sec. 2.3), rpm.
FROM_RPM, TO_RPM = 300.0, 2500.0


def _drive_connector(mbs) -> int:
    """Object number of the velocity-level spin constraint (the drive)."""
    for i in range(mbs.systemData.NumberOfObjects()):
        o = mbs.GetObject(i)
        if o.get("objectType") == "ConnectorCoordinate" and o.get("velocityLevel"):
            return i
    raise RuntimeError("no velocity-level drive constraint in the model")


def _python_ramp(drive: em.Drive):
    w0, dw, tr = drive.speed_rad_s, drive.final_speed_rad_s - drive.speed_rad_s, drive.ramp_s

    def offset_t(mbs, t, item_number, l_offset):  # called by the solver at every evaluation
        return w0 + dw * min(t / tr, 1.0)

    return offset_t


def _run(desc, drive: em.Drive, duration_s: float, *, python_drive: bool = False, two_per_rev_n: float = 0.0):
    """(wall s, steps, Newton iterations) of one operating run."""
    (h,) = em.build_copies(desc, drive, [None], accelerations=True, unbalance_kg_m=desc.rig.unbalance_kg_m)
    keep = None
    if python_drive:
        keep = _python_ramp(drive)
        h.mbs.SetObjectParameter(_drive_connector(h.mbs), "offsetUserFunction_t", keep)
        h.mbs.Assemble()
    if two_per_rev_n:
        keep = em.add_two_per_rev_force(h.mbs, h.part, drive, two_per_rev_n)
        h.mbs.Assemble()
    n = int(round(duration_s / STEP_S))
    run = em.solve(h, ex.OPERATION_SOLVER, n, STEP_S)
    assert run.ok, run.message
    del keep
    newton = int(h.mbs.sys["dynamicSolver"].it.newtonStepsCount)
    return run.wall_time_s, n, newton


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration-s", type=float, default=60.0)
    args = ap.parse_args()
    d = default_description()
    dur = args.duration_s
    mean_rpm = 0.5 * (FROM_RPM + TO_RPM)
    ramp = em.Drive(em.DRIVE_SPEED_RAMP, em.speed_rad_s(FROM_RPM), 0.0, final_speed_rad_s=em.speed_rad_s(TO_RPM),
                    ramp_s=dur)
    rows = [
        (f"(a) constant {mean_rpm:g} rpm (mean of the ramp)",
         *_run(d, em.Drive(em.DRIVE_CONSTANT_SPEED, em.speed_rad_s(mean_rpm), 0.0), dur)),
        ("(b) ramp, symbolic drive", *_run(d, ramp, dur)),
        ("(c) ramp, Python offsetUserFunction_t drive", *_run(d, ramp, dur, python_drive=True)),
        ("(d) ramp, symbolic drive + 2/rev force", *_run(d, ramp, dur, two_per_rev_n=1.0)),
    ]
    r = ex.simulate_hit(d, 0)
    rows.append(("(e) tap test, one direction (locked)", r.wall_time_s, r.n_steps, None))
    base = rows[0][1]
    print(f"ramp {FROM_RPM:g} -> {TO_RPM:g} rpm in {dur:g} s, step {STEP_S:.3g} s (tap test: 4 s at 1/8192 s)")
    print(f"{'variant':<46} {'steps':>8} {'Newton':>8} {'wall s':>8} {'steps/s':>9} {'ratio':>6}")
    for name, wall, n, newton in rows:
        nt = "-" if newton is None else f"{newton:d}"
        print(f"{name:<46} {n:>8d} {nt:>8} {wall:>8.2f} {n / wall:>9.0f} {wall / base:>6.2f}")


if __name__ == "__main__":
    main()
