"""What a Python callback in Exudyn's solver loop would cost (measured, then not used).

Run:  python benchmarks/bench_callback.py

The rotor spin is driven by a built-in velocity-level ``ObjectConnectorCoordinate``
(offset = omega, no Python). This compares the same simulation (GenericODE2 tube,
1125 rpm, h = T_P/400, 20 periods) with
  (b) a no-op ``preStepUserFunction`` (the minimum cost of any Python hook per step), and
  (c) the drive's constant offset replaced by a Python ``offsetUserFunction_t`` (the velocity-level offset)
      returning omega (the callback a naive model would use to prescribe the speed), and
  (d) the ramp drive's symbolic ``offsetUserFunction_t`` (exudyn.symbolic, evaluated in C++)
      with omega_0 = omega_1 = omega, i.e. the same motion through the symbolic path.
Prints wall time, steps/s and the ratio to the built-in variant.
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_v] = "1"

import math  # noqa: E402
import time  # noqa: E402

from mbs_models import exudyn_model as em  # noqa: E402
from physical_description import default_description  # noqa: E402

RPM, STEPS_PER_PERIOD, PERIODS = 1125.0, 400, 20


CALLS = {"n": 0}


def _count(value):
    CALLS["n"] += 1
    return value


def run(variant: str) -> tuple[float, int]:
    d = default_description()
    omega = RPM * math.pi / 30.0
    if variant == "symbolic":
        drive = em.Drive(em.DRIVE_SPEED_RAMP, omega, 0.0, final_speed_rad_s=omega, ramp_s=1.0)
        (h,) = em.build_copies(d, drive, [em.default_perturbation(d)], tip_sensors=True)
    else:
        h = em.build_model(d, RPM, initial_state=em.default_perturbation(d))
    mbs = h.mbs
    if variant == "prestep":
        mbs.SetPreStepUserFunction(lambda mbs_, t: _count(True))
    elif variant == "offset_uf":
        for i in range(mbs.systemData.NumberOfObjects()):
            o = mbs.GetObject(i)
            if o.get("objectType") == "ConnectorCoordinate" and o.get("velocityLevel"):
                mbs.SetObjectParameter(i, "offsetUserFunction_t", lambda mbs_, t, itemNumber, lOffset: _count(omega))
        mbs.Assemble()
    ss = em.quiet_settings(em.SolverSettings())
    n = STEPS_PER_PERIOD * PERIODS
    tp = math.pi / omega
    ss.timeIntegration.numberOfSteps = n
    ss.timeIntegration.endTime = PERIODS * tp
    t0 = time.perf_counter()
    with em.quiet_exudyn():
        ok = mbs.SolveDynamic(ss)
    if not ok:
        raise RuntimeError(f"{variant}: solver failed")
    return time.perf_counter() - t0, n


def main() -> None:
    rows = []
    calls = {}
    for v in ("builtin", "prestep", "offset_uf", "symbolic"):
        CALLS["n"] = 0
        best = min(run(v)[0] for _ in range(3))
        calls[v] = CALLS["n"] // 3
        rows.append((v, best))
    n = STEPS_PER_PERIOD * PERIODS
    base = rows[0][1]
    print(f"{'variant':40s} {'wall [s]':>9s} {'steps/s':>9s} {'cost vs built-in':>17s} {'Python calls/run':>17s}")
    names = {"builtin": "built-in velocity constraint (used)", "prestep": "+ no-op preStepUserFunction",
             "offset_uf": "Python offsetUserFunction drive", "symbolic": "symbolic ramp drive (exudyn.symbolic)"}
    for v, w in rows:
        print(f"{names[v]:40s} {w:9.3f} {n / w:9.0f} {w / base:16.2f}x {calls[v]:17d}")


if __name__ == "__main__":
    main()
