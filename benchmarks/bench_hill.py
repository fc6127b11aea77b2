"""Benchmark of Hill's method: paper map, per-point loop, growth with L and with DOF.

Run: ``python benchmarks/bench_hill.py [--workers 2] [--quick]``. Prints tables; both
wall time and CPU time of this process are given (wall time is unreliable on a
shared machine; with workers > 1 the CPU column covers the parent only).
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import importlib  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from linear_models.fem import structure_matrices  # noqa: E402
from linear_models.rotor import glider_system  # noqa: E402
from physical_description import default_description  # noqa: E402

H = importlib.import_module("linear_models.hill")

ZETAS = (0.005, 0.02, 0.05)
FACTORS = (0.1, 0.5, 1.0, 2.0)


def grid(desc, speeds):
    out = []
    for z in ZETAS:
        for f in FACTORS:
            d = desc.with_damping_ratio(z).with_asymmetry_factor(f)
            st = structure_matrices(d)
            out += [glider_system(d, v, structure=st) for v in speeds]
    return out


def timed(fn, *a, **k):
    t, c = time.perf_counter(), time.process_time()
    r = fn(*a, **k)
    return r, time.perf_counter() - t, time.process_time() - c


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--quick", action="store_true", help="100 speeds instead of 400")
    args = p.parse_args(argv)
    warnings.simplefilter("ignore", RuntimeWarning)
    desc = default_description()
    speeds = np.linspace(300.0, 2500.0, 100 if args.quick else 400)
    systems = grid(desc, speeds)
    npts = len(systems)

    print(f"\n== paper map: {npts} glider points, L = 2, n = 10 (hyper-matrix 100 x 100) ==")
    print(f"{'method':48s} {'wall s':>8s} {'cpu s':>8s} {'ms/pt':>7s} {'ratio':>6s}")
    rows = []
    loop_pts = systems[:: max(1, npts // 240)]
    _, tw, tc = timed(lambda: [H.hill(s, fast_path=False) for s in loop_pts])
    base = tw / len(loop_pts)
    rows.append((f"per-point loop hill() (no fast path, {len(loop_pts)} pts)", tw, tc, base))
    _, tw, tc = timed(lambda: [H.hill(s) for s in loop_pts])
    rows.append((f"per-point loop hill() (default, {len(loop_pts)} pts)", tw, tc, tw / len(loop_pts)))
    _, tw, tc = timed(H.hill_many, systems, fast_path=False)
    rows.append(("hill_many, full L=2 solve, 1 process", tw, tc, tw / npts))
    res, tw, tc = timed(H.hill_many, systems)
    rows.append(("hill_many, default (certified fast path), 1 proc", tw, tc, tw / npts))
    if args.workers > 1:
        res, tw, tc = timed(H.hill_many, systems, workers=args.workers)
        rows.append((f"hill_many, default, {args.workers} processes", tw, tc, tw / npts))
        _, tw, tc = timed(H.hill_many, systems, workers=args.workers, fast_path=False)
        rows.append((f"hill_many, full L=2 solve, {args.workers} processes", tw, tc, tw / npts))
    for name, tw, tc, per in rows:
        print(f"{name:48s} {tw:8.2f} {tc:8.2f} {per * 1e3:7.2f} {base / per:6.2f}")
    ncert = sum(r.certified_exact for r in res)
    print(f"certified exact (solved with L = 1): {ncert}/{npts}")

    # raw dense eig cost of the stacked hyper-matrices
    print("\n== dense eigensolver on 240 stacked glider hyper-matrices (L = 2, 100 x 100) ==")
    hs = H._companion(loop_pts, 2)
    r = hs.real + hs.imag[:, :, H._flip_perm(10, 2)]
    for name, fn, x in [("np.linalg.eig complex", np.linalg.eig, hs), ("np.linalg.eigvals complex", np.linalg.eigvals, hs),
                        ("np.linalg.eig real form", np.linalg.eig, r), ("np.linalg.eigvals real form", np.linalg.eigvals, r)]:
        _, tw, tc = timed(fn, x)
        print(f"{name:32s} {tw / len(x) * 1e3:7.2f} ms/matrix (cpu {tc / len(x) * 1e3:6.2f})")

    s1 = glider_system(desc.with_tube(stiffness_factor_z=1.3), 1500.0)  # anisotropic: no fast path
    print("\n== growth with L (one anisotropic glider point, n = 10, full solve) ==")
    print(f"{'L':>3s} {'size':>5s} {'ms':>8s} {'max edge w':>11s} {'max Re rho':>12s}")
    for L in range(0, 7):
        reps = 5
        _, tw, _ = timed(lambda: [H.hill(s1, harmonics=L, fast_path=False) for _ in range(reps)])
        rr = H.hill(s1, harmonics=L, fast_path=False)
        print(f"{L:3d} {(2 * L + 1) * 20:5d} {tw / reps * 1e3:8.2f} {np.max(rr.edge_weight):11.3e} {rr.max_real_exponent:12.6f}")

    print("\n== growth with DOF (1300 rpm, L = 2, full solve) ==")
    print(f"{'el/span':>7s} {'n_dof':>5s} {'size':>5s} {'ms':>9s}")
    for e in (1, 2, 4, 8, 16, 32):
        s = glider_system(desc.with_tube(elements_per_span=e), 1300.0)
        reps = 3 if e <= 8 else 1
        _, tw, _ = timed(lambda: [H.hill(s, fast_path=False) for _ in range(reps)])
        print(f"{e:7d} {s.n_dof:5d} {10 * s.n_dof:5d} {tw / reps * 1e3:9.1f}")
    print("\nDense eig is O(((2L+1) 2n)^3). Beyond a hyper-matrix of ~2000 (n ~ 200 at L = 2, i.e."
          " elements_per_span >~ 16) a point costs seconds; then use a sparse shift-invert solve"
          " (scipy.sparse.linalg.eigs(H, k, sigma=i*omega_target)) for the few exponents near the"
          " imaginary axis in one strip |Im rho| <= Omega/2, or reduce the model modally first.")


if __name__ == "__main__":
    main()
