"""Stability map (3 x 4 x 400, robust Hill, edges refined): tracked map vs its baselines, in one run.

Run:  python benchmarks/bench_map.py [--ivp-points 12] [--skip-floquet] [--skip-dense] [--scaling]

For the anisotropic tube (EI_z/EI_y = 0.95, the case that counts) and the isotropic default
it prints, measured side by side in this process:

* the map as ``stability_map`` computes it now (tracked along speed in adaptive blocks,
  conjugate halves, L per point, edges refined in lock-step), and its band origins
  (``map_band_origins``, what ``rotorstab map`` adds);
* the previous method: dense robust Hill at every point (``hill_many``, L = 2, the
  certified L = 1 shortcut where it holds) plus the same edge refinement (``--skip-dense``
  leaves it out);
* a per-point DOP853 monodromy loop (``--ivp-points`` stratified points, scaled to the grid);
* ``rotorstab map --json`` end to end in a fresh interpreter, once with one process
  (``--workers 1``) and once with the default two;

with the warnings each raised, and the agreement with Floquet over the whole grid (max
|dRe rho|, false stable / unstable). ``--scaling`` adds the cost of the tracked solve per
point versus L. Wall times on a shared machine are noisy: the CPU column and the ratios
(to the DOP853 loop of the same run) are the numbers to compare.
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from linear_models.fem import structure_matrices  # noqa: E402
from linear_models.hill import hill_many  # noqa: E402
from linear_models.rotor import glider_system  # noqa: E402
from linear_models.stability_map import bands_from_values, max_real_exponent_at, stability_map  # noqa: E402
from physical_description import default_description  # noqa: E402

ZETAS = (0.005, 0.02, 0.05)
FACTORS = (0.1, 0.5, 1.0, 2.0)
SPEEDS = np.linspace(300.0, 2500.0, 400)
ANISO = 0.95

ROOT = Path(__file__).resolve().parents[1]


def timed(fn, *a, **k):
    t, c = time.perf_counter(), time.process_time()
    r = fn(*a, **k)
    return r, time.perf_counter() - t, time.process_time() - c


def ivp_max_real(desc, rpm):
    s = glider_system(desc, rpm)
    n2 = 2 * s.n_dof

    def rhs(t, x):
        return (s.state_matrix_at(t) @ x.reshape(n2, n2)).ravel()

    sol = solve_ivp(rhs, (0.0, s.period_s), np.eye(n2).ravel(), method="DOP853", rtol=1e-10, atol=1e-12)
    mu = np.linalg.eigvals(sol.y[:, -1].reshape(n2, n2))
    return float(np.max(np.log(np.abs(mu))) / s.period_s)


def cli_map(z: float, workers: int, tmp: Path) -> tuple[float, float, int]:
    """``rotorstab map --json`` (the default 3 x 4 x 400 grid) in a fresh interpreter: wall s, CPU s, warnings."""
    cfg = tmp / f"tube_{z}.toml"
    if not cfg.exists():
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        subprocess.run([sys.executable, "-m", "comparisons", "init", str(cfg), "--force", "-q"], check=True, env=env,
                       cwd=ROOT, stdout=subprocess.DEVNULL)
        text = cfg.read_text()
        key = "stiffness_factor_z = "
        i = text.index(key)
        j = text.index("\n", i)
        cfg.write_text(text[:i] + f"{key}{z!r}" + text[j:])
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    t = time.perf_counter()
    before = os.times()
    out = subprocess.run([sys.executable, "-m", "comparisons", "map", "--config", str(cfg), "--json",
                          "--workers", str(workers)], check=True, env=env, cwd=ROOT, capture_output=True, text=True)
    after = os.times()
    wall = time.perf_counter() - t
    cpu = (after.children_user - before.children_user) + (after.children_system - before.children_system)
    return wall, cpu, sum(1 for line in out.stderr.splitlines() if "warning" in line.lower())


def dense_map(d):
    """The previous method: dense robust Hill (L = 2) at every grid point, edges refined likewise."""
    out = np.zeros((len(ZETAS), len(FACTORS), len(SPEEDS)))
    bands = []
    for iz, z in enumerate(ZETAS):
        for ia, f in enumerate(FACTORS):
            dd = d.with_damping_ratio(z).with_asymmetry_factor(f)
            st = structure_matrices(dd)
            res = hill_many([glider_system(dd, v, structure=st) for v in SPEEDS], harmonics=2, diagnostics=False)
            out[iz, ia] = [r.max_real_exponent for r in res]
            bands.append(bands_from_values(SPEEDS, out[iz, ia], lambda rpm, dd=dd: max_real_exponent_at(dd, rpm, "hill", 2),
                                0.05))
    return out, bands


def run(z: float, ivp_points: int, skip_floquet: bool, skip_dense: bool, tmp: Path) -> None:
    from linear_models.band_origin import map_band_origins

    d = default_description().with_tube(stiffness_factor_z=z)
    n = len(ZETAS) * len(FACTORS) * len(SPEEDS)
    rows = []
    with warnings.catch_warnings(record=True) as w_new:
        warnings.simplefilter("always")
        m, tw, tc = timed(stability_map, d, ZETAS, FACTORS, SPEEDS)
        rows.append(("tracked map (stability_map), L per point, 1 process", tw, tc, len(w_new)))
        n_map = len(w_new)
        _, tw, tc = timed(map_band_origins, d, m)
        rows.append(("  band origins (map_band_origins)", tw, tc, len(w_new) - n_map))
        rows.append(("  map + band origins, in-process", rows[0][1] + tw, rows[0][2] + tc, len(w_new)))
    if not skip_dense:
        with warnings.catch_warnings(record=True) as w_old:
            warnings.simplefilter("always")
            (old, _), tw, tc = timed(dense_map, d)
        rows.append(("previous: dense robust Hill L=2 per point, 1 process", tw, tc, len(w_old)))
    idx = np.linspace(0, len(SPEEDS) - 1, ivp_points).round().astype(int)
    pick = [(ZETAS[k % len(ZETAS)], FACTORS[k % len(FACTORS)], SPEEDS[i]) for k, i in enumerate(idx)]
    _, tw, tc = timed(lambda: [ivp_max_real(d.with_damping_ratio(a).with_asymmetry_factor(b), s) for a, b, s in pick])
    ivp = (f"DOP853 per-point loop ({len(pick)} pts, scaled)", tw / len(pick) * n, tc / len(pick) * n, 0)
    rows.append(ivp)
    for workers in (1, 2):
        tw, tc, nw = cli_map(z, workers, tmp)
        rows.append((f"rotorstab map --json, fresh interpreter, --workers {workers}", tw, tc, nw))
    base_w, base_c = ivp[1], ivp[2]
    print(f"\n== EI_z/EI_y = {z}: {n} points ==")
    print(f"{'method':56s} {'wall s':>8s} {'cpu s':>8s} {'x ivp (wall)':>12s} {'x ivp (cpu)':>11s} {'warnings':>8s}")
    for name, tw, tc, nw in rows:
        print(f"{name:56s} {tw:8.2f} {tc:8.2f} {base_w / tw:12.1f} {base_c / tc if tc > 0 else float('nan'):11.1f} "
              f"{nw:8d}")
    print(f"tracked points {int(m.tracked.sum())}/{n}; L used: "
          + ", ".join(f"L={L}: {c}" for L, c in enumerate(np.bincount(m.harmonics_used.ravel())) if c))
    if not skip_dense:
        print(f"tracked map vs previous method: max |dRe rho| = {np.nanmax(np.abs(m.max_real_exponent - old)):.2e} 1/s")
    if not skip_floquet:
        from linear_models.floquet import floquet_many

        systems = []
        for a in ZETAS:
            for b in FACTORS:
                dd = d.with_damping_ratio(a).with_asymmetry_factor(b)
                st = structure_matrices(dd)
                systems += [glider_system(dd, v, structure=st) for v in SPEEDS]
        mf = np.array([r.max_real_exponent for r in floquet_many(systems)]).reshape(m.max_real_exponent.shape)
        mh = m.max_real_exponent
        print(f"tracked map vs Floquet: max |dRe rho| = {np.nanmax(np.abs(mh - mf)):.2e} 1/s; "
              f"false stable {int(np.sum((mf > 1e-6) & ~(mh > 1e-9)))}, false unstable {int(np.sum((mf < -1e-6) & (mh > 1e-9)))}")


def scaling(z: float = ANISO, points: int = 100, repeats: int = 5) -> None:
    """CPU per point of the tracked solve (all 2n exponents, certified) versus L, from good seeds."""
    from linear_models.hill_tracking import CoefficientFamily, hill_sweep, modal_factors, predict_exponents, \
        take_modal_factors, tracked_exponents

    d = default_description().with_tube(stiffness_factor_z=z).with_damping_ratio(0.02)
    st = structure_matrices(d)
    fam = CoefficientFamily.from_systems([glider_system(d, v, structure=st) for v in SPEEDS])
    modal = modal_factors(fam)
    idx = np.linspace(2, len(SPEEDS) - 1, points).round().astype(int)
    print(f"\n== tracked solve vs L: EI_z/EI_y = {z}, {points} speeds per call, seeds extrapolated from the "
          "two previous speeds ==")
    print(f"{'L':>3s} {'ms / point (cpu)':>17s} {'certified':>10s}")
    for L in (1, 2, 3, 4, 6, 8):
        (row,) = hill_sweep([fam], L)
        om = fam.parameter_frequency
        seeds = np.array([predict_exponents(((row.exponents[i - 1], om[i - 1]), (row.exponents[i - 2], om[i - 2])),
                                            om[i]) for i in idx])
        sub, mod = fam.take(idx), take_modal_factors(modal, idx)
        best = np.inf
        for _ in range(repeats):
            c = time.process_time()
            tr = tracked_exponents(sub, L, seeds=seeds, modal=mod)
            best = min(best, time.process_time() - c)
        print(f"{L:3d} {best / points * 1e3:17.2f} {int(tr.certified.sum()):6d}/{points}")


def main() -> None:
    import tempfile

    ap = argparse.ArgumentParser()
    ap.add_argument("--ivp-points", type=int, default=12)
    ap.add_argument("--skip-floquet", action="store_true", help="skip the whole-grid Floquet agreement check")
    ap.add_argument("--skip-dense", action="store_true", help="skip the previous dense method")
    ap.add_argument("--scaling", action="store_true", help="also the tracked solve's cost per point vs L")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for z in (ANISO, 1.0):
            run(z, args.ivp_points, args.skip_floquet, args.skip_dense, Path(tmp))
    if args.scaling:
        scaling()


if __name__ == "__main__":
    main()
