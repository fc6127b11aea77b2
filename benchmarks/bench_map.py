"""Full default stability map: Hill (default) and Floquet vs a per-point solve_ivp loop.

Run:  python benchmarks/bench_map.py [--ivp-points 4] [--workers 2]

Prints a table of wall times and speed-up ratios measured side by side in this run,
the Hill-vs-Floquet and Floquet-vs-exact (rotating-frame) agreement over the whole grid,
and the wall time of the ``rotorstab map`` command itself.
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

from linear_models.rotating_frame import rotating_frame_exponents  # noqa: E402
from linear_models.rotor import glider_system  # noqa: E402
from linear_models.stability_map import stability_map  # noqa: E402
from physical_description import default_description  # noqa: E402

ZETAS = (0.005, 0.02, 0.05)
FACTORS = (0.1, 0.5, 1.0, 2.0)
SPEEDS = np.linspace(300.0, 2500.0, 400)


def ivp_max_real(desc, rpm):
    s = glider_system(desc, rpm)
    n2 = 2 * s.n_dof

    def rhs(t, x):
        return (s.state_matrix_at(t) @ x.reshape(n2, n2)).ravel()

    sol = solve_ivp(rhs, (0.0, s.period_s), np.eye(n2).ravel(), method="DOP853", rtol=1e-10, atol=1e-12)
    mu = np.linalg.eigvals(sol.y[:, -1].reshape(n2, n2))
    return float(np.max(np.log(np.abs(mu))) / s.period_s)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--ivp-points", type=int, default=12)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    d = default_description()
    n = len(ZETAS) * len(FACTORS) * len(SPEEDS)
    rows = []

    t = time.perf_counter()
    hill_map = stability_map(d, ZETAS, FACTORS, SPEEDS, method="hill", workers=args.workers)
    rows.append(("Hill L=2 robust (default), edges refined", n, time.perf_counter() - t))

    t = time.perf_counter()
    flo_map = stability_map(d, ZETAS, FACTORS, SPEEDS, method="floquet", workers=args.workers)
    rows.append(("Floquet (batched Magnus-6), edges refined", n, time.perf_counter() - t))

    # stratified over the speed range (the cost of an explicit integration over T_P = pi/omega
    # grows as the speed falls), cycling through the damping / asymmetry values
    idx = np.linspace(0, len(SPEEDS) - 1, args.ivp_points).round().astype(int)
    pick = [(ZETAS[k % len(ZETAS)], FACTORS[k % len(FACTORS)], SPEEDS[i]) for k, i in enumerate(idx)]
    t = time.perf_counter()
    ivp_vals = [ivp_max_real(d.with_damping_ratio(z).with_asymmetry_factor(f), s) for z, f, s in pick]
    t_ivp = (time.perf_counter() - t) / len(pick) * n
    rows.append((f"solve_ivp DOP853 rtol 1e-10 per point ({len(pick)} pts, scaled)", n, t_ivp))

    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "comparisons", "map", "--json"], check=True, capture_output=True)
    rows.append(("`rotorstab map` command end to end", n, time.perf_counter() - t))

    print(f"{'method':58s} {'points':>6s} {'wall [s]':>10s} {'ms/point':>9s} {'speed-up vs ivp':>16s}")
    for name, pts, w in rows:
        print(f"{name:58s} {pts:6d} {w:10.2f} {1e3 * w / pts:9.3f} {t_ivp / w:16.1f}")

    dh = np.nanmax(np.abs(hill_map.max_real_exponent - flo_map.max_real_exponent))
    exact = np.array([[[rotating_frame_exponents(d.with_damping_ratio(z).with_asymmetry_factor(f), s).max_real_exponent
                        for s in SPEEDS] for f in FACTORS] for z in ZETAS])
    de = np.nanmax(np.abs(flo_map.max_real_exponent - exact))
    di = max(abs(v - flo_map.max_real_exponent[ZETAS.index(z), FACTORS.index(f), list(SPEEDS).index(s)])
             for v, (z, f, s) in zip(ivp_vals, pick))
    hs = (hill_map.max_real_exponent > 0) & ~(flo_map.max_real_exponent > 0)
    print()
    print(f"max |Re rho_Hill - Re rho_Floquet| over the grid      : {dh:.2e} 1/s")
    print(f"max |Re rho_Floquet - Re rho_exact(rotating frame)|   : {de:.2e} 1/s")
    print(f"max |Re rho_Floquet - Re rho_solve_ivp| (subsample)    : {di:.2e} 1/s")
    print(f"Hill stable where Floquet unstable                      : {int(np.sum(~(hill_map.max_real_exponent > 0) & (flo_map.max_real_exponent > 0)))} points")
    print(f"Hill unstable where Floquet stable                      : {int(np.sum(hs))} points")
    diffs = [abs(a - b) for rh, rf in zip(hill_map.unstable_bands_rpm, flo_map.unstable_bands_rpm)
             for bh, bf in zip(rh, rf) if len(bh) == len(bf) for x, y in zip(bh, bf) for a, b in zip(x, y)]
    counts = [len(bh) == len(bf) for rh, rf in zip(hill_map.unstable_bands_rpm, flo_map.unstable_bands_rpm)
              for bh, bf in zip(rh, rf)]
    print(f"same number of bands in every panel row                : {all(counts)}")
    print(f"max band-edge difference Hill vs Floquet               : {max(diffs, default=0.0):.3f} rpm")


if __name__ == "__main__":
    main()
