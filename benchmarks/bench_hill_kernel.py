"""The compiled Hill kernels (``_rotorstab_hill``) against the numpy recursion they replace, in one run.

Run:  python benchmarks/bench_hill_kernel.py [--repeat 20]

Per call of the tracked solve's two per-root evaluations, at the batch sizes the map's
lock-step sweep uses (10 roots: one speed; 100: a block of rows; 1000: every row of a
block of speeds) and the truncations it picks (L = 2, 4, 6), on the anisotropic tube
(EI_z/EI_y = 0.95, zeta = 0.005): the log-derivative of the pole-free det S (one Newton
step) and the hyper-vectors with their spill (the certificate's input), each by
``linear_models.hill_tracking``'s numpy block recursion and by the compiled kernel. Printed:
microseconds per call (best of ``--repeat``), per root, the ratio numpy / compiled, and the
largest difference of the two results (relative for the log-derivative, absolute for the
unit vectors after aligning their phase). Then the whole map (``stability_map``, 3 x 4 x 400,
in this process) with the kernel and with it switched off, alternately, CPU seconds.
Exit status 1 if the kernel is not built or a result differs beyond 1e-8.
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import linear_models.hill_tracking as ht  # noqa: E402
from linear_models.fem import structure_matrices  # noqa: E402
from linear_models.rotor import glider_system  # noqa: E402
from linear_models.stability_map import stability_map  # noqa: E402
from physical_description import default_description  # noqa: E402

SPEEDS = np.linspace(300.0, 2500.0, 100)
BATCHES = (10, 100, 1000)
LS = (2, 4, 6)
AGREE = 1e-8


def best(fn, repeat):
    out = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        out = min(out, time.perf_counter() - t)
    return out


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--map-repeat", type=int, default=3)
    args = ap.parse_args()
    kernel = ht.compiled_kernel()
    if kernel is None:
        print("the compiled kernel _rotorstab_hill is not importable: pip install . (needs a C compiler)")
        return 1
    d = default_description().with_tube(stiffness_factor_z=0.95).with_damping_ratio(0.005)
    st = structure_matrices(d)
    fam = ht.CoefficientFamily.from_systems([glider_system(d, v, structure=st) for v in SPEEDS])
    lam, a, b, ab, vy, _ = ht.modal_factors(fam)
    n2 = lam.shape[1]
    worst = 0.0
    print(f"{'evaluation':14s} {'L':>2s} {'roots':>5s} {'numpy us':>10s} {'C us':>9s} {'C us/root':>9s} "
          f"{'numpy/C':>8s} {'max diff':>9s}")
    for L in LS:
        for nr in BATCHES:
            where = np.repeat(np.arange(SPEEDS.size), n2)[:nr]
            rho = lam[where, np.arange(nr) % n2] + 0.3
            args_r = (lam[where], ab[where])
            kin = ht.kernel_inputs(fam, where, *args_r)
            idx = np.arange(nr, dtype=np.int64)

            def c_logd():
                return ht.compiled_log_derivative(kin, idx, rho, L)

            def np_logd():
                return ht.tridiagonal_log_derivative(fam, where, *args_r, rho, L)

            t_np, t_c = best(np_logd, args.repeat), best(c_logd, args.repeat)
            ref = np_logd()[0]
            out = c_logd()
            diff = float(np.max(np.abs(out - ref) / np.abs(ref)))
            worst = max(worst, diff)
            print(f"{'log-derivative':14s} {L:2d} {nr:5d} {t_np * 1e6:10.1f} {t_c * 1e6:9.1f} {t_c * 1e6 / nr:9.2f} "
                  f"{t_np / t_c:8.2f} {diff:9.1e}")
            hv_args = (fam, where, lam[where], b[where], ab[where], vy[where], rho, L)

            def c_hv():
                return ht.hyper_vectors(*hv_args)

            def np_hv():
                with ht.use_kernel(None):
                    return ht.hyper_vectors(*hv_args)

            t_np, t_c = best(np_hv, args.repeat), best(c_hv, args.repeat)
            (u_n, s_n), (u_c, s_c) = np_hv(), c_hv()
            ph = np.sum(np.conj(u_n) * u_c, axis=(1, 2))
            diff = float(max(np.max(np.abs(u_c - u_n * (ph / np.abs(ph))[:, None, None])), np.max(np.abs(s_c - s_n))))
            worst = max(worst, diff)
            print(f"{'hyper-vectors':14s} {L:2d} {nr:5d} {t_np * 1e6:10.1f} {t_c * 1e6:9.1f} {t_c * 1e6 / nr:9.2f} "
                  f"{t_np / t_c:8.2f} {diff:9.1e}")
    full = default_description().with_tube(stiffness_factor_z=0.95)
    grid = ((0.005, 0.02, 0.05), (0.1, 0.5, 1.0, 2.0), np.linspace(300.0, 2500.0, 400))
    times = {"compiled": [], "numpy": []}
    for _ in range(args.map_repeat):
        for name, k in (("numpy", None), ("compiled", kernel)):
            with ht.use_kernel(k):
                t = time.process_time()
                stability_map(full, *grid)
                times[name].append(time.process_time() - t)
    print("\nstability_map 3 x 4 x 400, anisotropic 0.95, one process, CPU s (alternating runs):")
    for name, ts in times.items():
        print(f"  {name:9s} " + "  ".join(f"{t:.2f}" for t in ts))
    print(f"  numpy / compiled (median of pairs): "
          f"{np.median(np.array(times['numpy']) / np.array(times['compiled'])):.2f}")
    if worst > AGREE:
        print(f"results differ by {worst:.1e} > {AGREE:g}")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
