"""`rotorstab model`'s mesh-convergence table (meshes 1, 2, 4, 8, 16): new band edges vs the previous ones.

Run:  python benchmarks/bench_model.py [--baseline-meshes 1,2,4]

The table needs per mesh the frequencies at rest, the 1x critical speeds and the unstable
band (zeta 2 %, f_dJ 1). Measured in this process, with peak traced memory:

* now: ``mesh_convergence(..., band_edges=band_edge_hook(desc))`` + ``converged_modes``
  (coarsest mesh searched by the tracked map, finer meshes root-found next to the
  previous edges);
* previous, isotropic: the exact rotor-frame scan (2 rpm over the whole range on the
  coarsest mesh, 1 rpm in +-25 rpm windows on the finer ones);
* previous, anisotropic: a 400-speed dense Hill map per mesh (L = 2). It was killed after
  7 min at 5.8 GB with 16 elements per span, so only ``--baseline-meshes`` are run.
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import tracemalloc  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from linear_models.convergence import band_edge_hook, converged_modes, mesh_convergence  # noqa: E402
from linear_models.fem import structure_matrices  # noqa: E402
from linear_models.hill import hill_many  # noqa: E402
from linear_models.rotating_frame import exact_unstable_bands  # noqa: E402
from linear_models.rotor import glider_system  # noqa: E402
from linear_models.stability_map import _bands, max_real_exponent_at  # noqa: E402
from physical_description import default_description  # noqa: E402

MESHES = (1, 2, 4, 8, 16)
ANISO = 0.95


def measured(fn, *a):
    tracemalloc.start()
    t, c = time.perf_counter(), time.process_time()
    r = fn(*a)
    tw, tc = time.perf_counter() - t, time.process_time() - c
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    return r, tw, tc, peak


def now(d, meshes):
    conv = mesh_convergence(d, meshes, critical_modes=2, band_edges=band_edge_hook(d))
    converged_modes(d)
    return conv.band_edges


def previous_isotropic(d, meshes):
    out, prev = [], None
    for e in meshes:
        de = d.with_tube(elements_per_span=e)
        if prev is None:
            prev = exact_unstable_bands(de)
        else:
            prev = [b for lo, hi in prev for b in exact_unstable_bands(de, lo - 25.0, hi + 25.0, step_rpm=1.0)]
        out.append(prev)
    mesh_convergence(d, meshes, critical_modes=2)
    converged_modes(d)
    return out


def previous_anisotropic(d, meshes):
    out = []
    sp = np.linspace(300.0, 2500.0, 400)
    for e in meshes:
        de = d.with_tube(elements_per_span=e)
        st = structure_matrices(de)
        v = np.array([r.max_real_exponent for r in hill_many([glider_system(de, s, structure=st) for s in sp],
                                                             harmonics=2, diagnostics=False)])
        out.append(_bands(sp, v, lambda rpm, de=de: max_real_exponent_at(de, rpm, "hill", 2), 0.05))
    mesh_convergence(d, meshes, critical_modes=2)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--baseline-meshes", default="1,2,4", help="meshes of the anisotropic baseline")
    args = ap.parse_args()
    base_meshes = tuple(int(x) for x in args.baseline_meshes.split(","))
    print(f"{'case':64s} {'wall s':>8s} {'cpu s':>8s} {'peak MB':>8s} {'ratio (cpu)':>11s}")
    for z in (1.0, ANISO):
        d = default_description().with_tube(stiffness_factor_z=z)
        b_now, tw, tc, pk = measured(now, d, MESHES)
        if z == 1.0:
            b_old, tw0, tc0, pk0 = measured(previous_isotropic, d, MESHES)
            label0 = f"previous, exact rotor-frame scans, meshes {MESHES}"
        else:
            b_old, tw0, tc0, pk0 = measured(previous_anisotropic, d, base_meshes)
            label0 = f"previous, 400-speed dense map per mesh, meshes {base_meshes} only"
        print(f"{'EI_z/EI_y = ' + str(z) + ': now, meshes ' + str(MESHES):64s} {tw:8.2f} {tc:8.2f} {pk:8.1f} {tc0 / tc:11.1f}")
        print(f"{'EI_z/EI_y = ' + str(z) + ': ' + label0:64s} {tw0:8.2f} {tc0:8.2f} {pk0:8.1f} {1.0:11.1f}")
        for e, bn, bo in zip(MESHES, b_now, b_old):
            print(f"   {e:2d} el/span: now {[(round(a, 2), round(b, 2)) for a, b in bn]}  "
                  f"previous {[(round(a, 2), round(b, 2)) for a, b in bo]}")


if __name__ == "__main__":
    main()
