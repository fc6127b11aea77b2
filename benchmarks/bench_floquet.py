"""Benchmark: batched Magnus Floquet vs a per-point scipy solve_ivp monodromy loop.

    python benchmarks/bench_floquet.py [--tol 1e-11] [--workers 1] [--speeds 400] [--ivp-points 5]

Prints (1) the full default stability-map grid (zeta x f_dJ x speeds) with the batched
Floquet, (2) a per-point solve_ivp DOP853 (rtol=1e-10) monodromy loop on a subsample,
scaled to the grid size, the speed-up and max |mu_batched - mu_ivp|, (3) growth with the
number of DOF (elements_per_span) for one point, and (4) max Re(exponent) vs speed for
zeta = 0.02, f_dJ = 1 with the unstable band edges.
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402
from scipy.optimize import linear_sum_assignment  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from linear_models.fem import structure_matrices  # noqa: E402
from linear_models.floquet import floquet, floquet_many  # noqa: E402
from linear_models.rotor import glider_system  # noqa: E402
from physical_description import default_description  # noqa: E402

ZETAS = (0.005, 0.02, 0.05)
FACTORS = (0.1, 0.5, 1.0, 2.0)


def grid_systems(n_speeds: int):
    d0 = default_description()
    speeds = np.linspace(300.0, 2500.0, n_speeds)
    out, labels = [], []
    for z in ZETAS:
        for f in FACTORS:
            d = d0.with_damping_ratio(z).with_asymmetry_factor(f)
            st = structure_matrices(d)
            for v in speeds:
                out.append(glider_system(d, float(v), structure=st))
                labels.append((z, f, float(v)))
    return out, labels


def _chunk_job(args):
    n_speeds, lo, hi, tol = args
    systems, _ = grid_systems(n_speeds)
    return [(r.max_real_exponent, r.error_estimate, r.steps) for r in floquet_many(systems[lo:hi], tol=tol)]


def run_map(n_speeds: int, tol: float, workers: int):
    systems, labels = grid_systems(n_speeds)
    t0 = time.perf_counter()
    if workers <= 1:
        res = [(r.max_real_exponent, r.error_estimate, r.steps) for r in floquet_many(systems, tol=tol)]
    else:
        # interleave speeds across workers so both get the same mix of step counts
        n = len(systems)
        bounds = np.linspace(0, n, 4 * workers + 1).astype(int)
        jobs = [(n_speeds, int(a), int(b), tol) for a, b in zip(bounds[:-1], bounds[1:])]
        with ProcessPoolExecutor(workers) as ex:
            parts = list(ex.map(_chunk_job, jobs))
        res = [x for p in parts for x in p]
    wall = time.perf_counter() - t0
    return systems, labels, res, wall


def ivp_monodromy(system, rtol=1e-10, atol=1e-12):
    n2 = 2 * system.n_dof

    def rhs(t, x):
        return (system.state_matrix_at(t) @ x.reshape(n2, n2)).ravel()

    sol = solve_ivp(rhs, (0.0, system.period_s), np.eye(n2).ravel(), method="DOP853", rtol=rtol, atol=atol)
    return sol.y[:, -1].reshape(n2, n2)


def match_err(mu, nu):
    d = np.abs(mu[:, None] - nu[None, :])
    r, c = linear_sum_assignment(d)
    return float(d[r, c].max())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tol", type=float, default=1e-11)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--speeds", type=int, default=400)
    ap.add_argument("--ivp-points", type=int, default=5)
    ap.add_argument("--dof-max-eps", type=int, default=32, help="largest elements_per_span to run")
    ap.add_argument("--dof-time-limit", type=float, default=120.0,
                    help="skip a DOF row whose predicted time exceeds this (s)")
    args = ap.parse_args(argv)

    # ---- (1) map --------------------------------------------------------------------
    systems, labels, res, wall = run_map(args.speeds, args.tol, args.workers)
    n = len(systems)
    est = np.array([r[1] for r in res])
    steps = np.array([r[2] for r in res])
    print(f"\n(1) batched Floquet over the map grid: {n} points, tol = {args.tol:g}, workers = {args.workers}")
    print(f"    wall {wall:.2f} s  ({1e3 * wall / n:.2f} ms/point), max error estimate {est.max():.2e}, "
          f"finest steps/period {steps.min()}..{steps.max()}")

    # ---- (2) solve_ivp subsample -------------------------------------------------------
    rng = np.random.default_rng(0)
    pick = np.sort(rng.choice(n, size=min(args.ivp_points, n), replace=False))
    t_ivp, errs = 0.0, []
    t_fl = 0.0
    for i in pick:
        t0 = time.perf_counter()
        phi = ivp_monodromy(systems[i])
        t_ivp += time.perf_counter() - t0
        t0 = time.perf_counter()
        r = floquet(systems[i], tol=args.tol)
        t_fl += time.perf_counter() - t0
        errs.append(match_err(r.multipliers, np.linalg.eigvals(phi)))
    scaled = t_ivp / len(pick) * n
    print(f"\n(2) per-point solve_ivp DOP853 rtol=1e-10 on {len(pick)} points, scaled to {n}")
    print(f"    {'method':<38}{'wall [s]':>12}{'ms/point':>12}{'speed-up':>10}")
    print(f"    {'solve_ivp loop (scaled)':<38}{scaled:>12.1f}{1e3 * t_ivp / len(pick):>12.1f}{1.0:>10.1f}")
    print(f"    {'floquet single calls (same points)':<38}{t_fl / len(pick) * n:>12.1f}"
          f"{1e3 * t_fl / len(pick):>12.1f}{t_ivp / t_fl:>10.1f}")
    print(f"    {'floquet_many (full grid, measured)':<38}{wall:>12.1f}{1e3 * wall / n:>12.2f}{scaled / wall:>10.1f}")
    print(f"    max |mu_batched - mu_ivp| on the subsample: {max(errs):.2e} "
          f"(points {[labels[i] for i in pick]})")

    # ---- (3) DOF scaling ----------------------------------------------------------------
    print("\n(3) growth with DOF, one point (zeta = 0.02, f_dJ = 1, 1125 rpm)")
    print(f"    {'el/span':>8}{'n_dof':>7}{'f_max [Hz]':>12}{'steps':>8}{'wall [s]':>10}{'est':>10}")
    d0 = default_description()
    per_step = None
    for e in (1, 2, 4, 8, 16, 32):
        if e > args.dof_max_eps:
            break
        s = glider_system(d0.with_tube(elements_per_span=e), 1125.0)
        a0 = s.state_matrix_at(0.0)
        fmax = float(np.max(np.abs(np.linalg.eigvals(a0)))) / (2 * np.pi)
        kappa = 2 * np.pi * fmax * s.period_s
        pred_steps = 7 * kappa / 2.5  # three levels N, 2N, 4N with N ~ kappa / 2.5
        if per_step is not None:
            pred = per_step * pred_steps * (2 * s.n_dof / 20.0) ** 3
            if pred > args.dof_time_limit:
                print(f"    {e:>8}{s.n_dof:>7}{fmax:>12.0f}{'~' + str(int(4 * kappa / 2.5)):>8}"
                      f"{'~%.0f' % pred:>10}{'skipped (predicted > limit)':>30}")
                continue
        t0 = time.perf_counter()
        r = floquet(s, tol=args.tol)
        dt = time.perf_counter() - t0
        per_step = dt / pred_steps / (2 * s.n_dof / 20.0) ** 3
        print(f"    {e:>8}{s.n_dof:>7}{fmax:>12.0f}{r.steps:>8}{dt:>10.2f}{r.error_estimate:>10.1e}")

    # ---- (4) stability vs speed ---------------------------------------------------------
    print("\n(4) max Re(exponent) vs speed, zeta = 0.02, f_dJ = 1 (1/s)")
    sel = [i for i, (z, f, v) in enumerate(labels) if z == 0.02 and f == 1.0]
    v = np.array([labels[i][2] for i in sel])
    mre = np.array([res[i][0] for i in sel])
    for k in range(0, len(sel), max(1, len(sel) // 40)):
        print(f"    {v[k]:8.1f} rpm  {mre[k]:+.5f}")
    unstable = mre > 0
    if unstable.any():
        edges = np.flatnonzero(np.diff(unstable.astype(int)))
        print("    unstable bands (grid resolution %.1f rpm):" % (v[1] - v[0]))
        starts = [0] if unstable[0] else []
        starts += [j + 1 for j in edges if not unstable[j]]
        for s0 in starts:
            s1 = s0
            while s1 + 1 < len(v) and unstable[s1 + 1]:
                s1 += 1
            lo = 0.5 * (v[s0 - 1] + v[s0]) if s0 > 0 else v[s0]
            hi = 0.5 * (v[s1] + v[s1 + 1]) if s1 + 1 < len(v) else v[s1]
            print(f"      {lo:.1f} .. {hi:.1f} rpm, peak Re = {mre[s0:s1 + 1].max():+.4f} 1/s "
                  f"at {v[s0 + int(np.argmax(mre[s0:s1 + 1]))]:.1f} rpm")
    else:
        print(f"    no unstable speed; max over speeds {mre.max():+.4f} 1/s at {v[int(np.argmax(mre))]:.1f} rpm")
    for (z, f) in [(z, f) for z in ZETAS for f in FACTORS]:
        ii = [i for i, lab in enumerate(labels) if lab[0] == z and lab[1] == f]
        m = np.array([res[i][0] for i in ii])
        print(f"    zeta={z:<6} f_dJ={f:<4}: unstable points {int((m > 0).sum()):4d}/{len(ii)}, "
              f"max Re {m.max():+.4f} 1/s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
