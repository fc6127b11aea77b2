"""Benchmark of Hill's method: paper map, per-point loop, growth with L and with DOF.

Run: ``python benchmarks/bench_hill.py [--workers 2] [--quick] [--skip-dense-32]``. Prints
tables; both wall time and CPU time of this process are given (wall time is unreliable on
a shared machine; with workers > 1 the CPU column covers the parent only).

Besides the dense solve it measures the two fast paths and how each scales:
the tracked sweep (:mod:`linear_models.hill_tracking`, cost per point versus L and versus
DOF) and the modal reduction for fine meshes (:mod:`linear_models.fine_mesh`, the
``stability --method hill`` row at 32 elements per span, 382 DOF, against the dense solve
in the same run).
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
    p.add_argument("--skip-dense-32", action="store_true", help="skip the ~1 min dense baseline at 382 DOF")
    p.add_argument("--fine-only", action="store_true", help="only the fine-mesh rows")
    args = p.parse_args(argv)
    warnings.simplefilter("ignore", RuntimeWarning)
    desc = default_description()
    if args.fine_only:
        fine_mesh_rows(desc, not args.skip_dense_32)
        return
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
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(args.workers, mp_context=multiprocessing.get_context("spawn")) as ex:
            H.hill_many(systems[:1], executor=ex)  # start the workers outside the timing
            res, tw, tc = timed(H.hill_many, systems, executor=ex)
            rows.append((f"hill_many, default, {args.workers} processes", tw, tc, tw / npts))
            _, tw, tc = timed(H.hill_many, systems, executor=ex, fast_path=False)
            rows.append((f"hill_many, full L=2 solve, {args.workers} processes", tw, tc, tw / npts))
    for name, tw, tc, per in rows:
        print(f"{name:48s} {tw:8.2f} {tc:8.2f} {per * 1e3:7.2f} {base / per:6.2f}")
    ncert = sum(r.certified_exact for r in res)
    print(f"certified exact (solved with L = 1): {ncert}/{npts}")

    # raw dense eig cost of the stacked hyper-matrices
    print("\n== dense eigensolver on 240 stacked glider hyper-matrices (L = 2, 100 x 100) ==")
    hs = H.companion_matrices(loop_pts, 2)
    r = hs.real + hs.imag[:, :, H.flip_permutation(10, 2)]
    for name, fn, x in [("np.linalg.eig complex", np.linalg.eig, hs), ("np.linalg.eigvals complex", np.linalg.eigvals, hs),
                        ("np.linalg.eig real form", np.linalg.eig, r), ("np.linalg.eigvals real form", np.linalg.eigvals, r)]:
        _, tw, tc = timed(fn, x)
        print(f"{name:32s} {tw / len(x) * 1e3:7.2f} ms/matrix (cpu {tc / len(x) * 1e3:6.2f})")

    s1 = glider_system(desc.with_tube(stiffness_factor_z=1.3), 1500.0)  # anisotropic: no fast path
    print("\n== growth with L (one anisotropic glider point, n = 10, full solve) ==")
    print(f"{'L':>3s} {'size':>5s} {'ms':>8s} {'max edge w':>11s} {'max Re rho':>12s}")
    for L in range(1, 7):  # robust Hill needs L >= 1 for a periodic system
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
    tracked_scaling(desc)
    fine_mesh_rows(desc, not args.skip_dense_32)
    print("\nDense eig is O(((2L+1) 2n)^3). Beyond a hyper-matrix of ~2000 (n ~ 200 at L = 2, i.e."
          " elements_per_span >~ 16) a point costs seconds; then use a sparse shift-invert solve"
          " (scipy.sparse.linalg.eigs(H, k, sigma=i*omega_target)) for the few exponents near the"
          " imaginary axis in one strip |Im rho| <= Omega/2, or reduce the model modally first.")


def tracked_scaling(desc):
    """Tracked sweep: ms per point versus L (fixed) and versus DOF, one 400-speed row."""
    T = importlib.import_module("linear_models.hill_tracking")
    sp = np.linspace(300.0, 2500.0, 400)

    def fam(d):
        st = structure_matrices(d)
        return T.CoefficientFamily.from_systems([glider_system(d, v, structure=st) for v in sp])

    aniso = desc.with_tube(stiffness_factor_z=0.95)
    print("\n== tracked sweep (anisotropic row, zeta 2 %, f_dJ 1, 400 speeds): cost per point vs L ==")
    print(f"{'L':>3s} {'ms/pt':>8s} {'tracked':>8s}   (dense robust Hill per point at the same L)")
    f0 = fam(aniso)
    for L in (2, 3, 4, 6, 8):
        (row,), tw, _ = timed(T.hill_sweep, [f0], L)
        _, td, _ = timed(lambda: [H.hill(f0.system(i), harmonics=L, fast_path=False) for i in range(0, 400, 40)])
        print(f"{L:3d} {tw / 400 * 1e3:8.2f} {row.tracked.mean():8.2f}   {td / 10 * 1e3:8.2f}")
    # beyond the paper's mesh the certificate fails more often (measured 62 % tracked at 46
    # DOF, 587 ms per point under load) and the dense fallbacks dominate: fine meshes go
    # through linear_models.fine_mesh instead
    print("\n== tracked sweep: cost per point vs DOF (same row, L chosen per point) ==")
    print(f"{'el/span':>7s} {'n_dof':>5s} {'ms/pt':>8s} {'tracked':>8s}")
    for e in (1, 2, 4):
        fe = fam(aniso.with_tube(elements_per_span=e))
        (row,), tw, _ = timed(T.hill_sweep, [fe])
        print(f"{e:7d} {fe.n_dof:5d} {tw / 400 * 1e3:8.2f} {row.tracked.mean():8.2f}")


def fine_mesh_rows(desc, dense_32: bool):
    """`stability --method hill` on fine meshes: modal reduction vs the dense solve."""
    F = importlib.import_module("linear_models.fine_mesh")
    print("\n== one speed (1299 rpm) on fine meshes: reduced (a-posteriori checked) vs dense ==")
    print(f"{'tube':>10s} {'el/span':>7s} {'n_dof':>5s} {'method':>28s} {'s':>8s} {'max Re rho':>14s} {'est. err':>9s}")
    for z in (1.0, 0.95):
        for e in (4, 8, 16, 32):
            d = desc.with_tube(stiffness_factor_z=z, elements_per_span=e)
            r, tw, _ = timed(F.leading_exponent, d, 1299.0)
            print(f"{z:10.2f} {e:7d} {r.full_n_dof:5d} {'reduced m=' + str(r.modes_per_plane) + ' L=' + str(r.hill.harmonics):>28s}"
                  f" {tw:8.2f} {r.max_real_exponent:14.9f} {r.error_estimate_per_s:9.1e}")
            if e <= 4 or (e == 32 and dense_32 and z == 1.0):
                s = glider_system(d, 1299.0)
                rd, tw, _ = timed(H.hill, s, 2)
                print(f"{z:10.2f} {e:7d} {s.n_dof:5d} {'dense L=2 (previous)':>28s} {tw:8.2f} {rd.max_real_exponent:14.9f}")


if __name__ == "__main__":
    main()
