"""Benchmark of the Exudyn multibody model: speed, numerical damping, step-size error.

Run ``python benchmarks/bench_mbs.py`` (about a minute). Prints tables; asserts nothing.

1. wall time and steps/s for both tube variants at h = T_P/200 and T_P/400 (1125 rpm,
   20 parameter periods, default perturbation);
2. numerical damping: energy drift per period of an undamped, dJ = 0 run at speed;
3. step-size error: decay rate of mode 1 at ~zero speed (zeta = 2 %) against the exact
   -zeta omega_1 of modal damping, at three steps, with Richardson extrapolation;
4. leading Floquet exponent of the parametric system (dJ != 0) from a least-squares
   stroboscopic map (a crude stand-in for mbs_models.identification) at two steps;
5. k trajectories: k separate systems vs k copies in ONE system (``build_copies``, one
   solver loop), the same steps (a way to speed up ``validate``);
6. step screening of ``comparisons.harness.validation.identify_mbs``: the fixed (T_P/200, T_P/400)
   pair (baseline) vs the screened default ((T_P/100, T_P/200), T_P/400 added only near a
   stability boundary), wall time and |Re rho_lead - Floquet| at a speed far from the band
   and one inside it (``python benchmarks/bench_mbs.py screen``).
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
from scipy import linalg  # noqa: E402

from physical_description import default_description  # noqa: E402
from linear_models.fem import structure_matrices  # noqa: E402
from mbs_models import exudyn_model as em  # noqa: E402

RPM = 1125.0


def _table(title: str, header: list[str], rows: list[list[str]]) -> None:
    w = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
    print(f"\n{title}")
    print("  ".join(h.rjust(wi) for h, wi in zip(header, w)))
    for r in rows:
        print("  ".join(c.rjust(wi) for c, wi in zip(r, w)))


def bench_speed() -> None:
    desc = default_description()
    tp = math.pi / em.speed_rad_s(RPM)
    rows = []
    base = None
    for tube, n_el in (("generic_ode2", None), ("beam_elements", 24)):
        for n in (200, 400):
            kw = {"n_elements": n_el} if n_el else {}
            r = em.simulate(desc, RPM, em.TimeGrid(duration_s=20 * tp, steps_per_period=n),
                            em.ModelOptions(tube=tube, **kw))
            base = base or r.wall_time_s
            rows.append([tube + (f"({n_el})" if n_el else ""), f"T_P/{n}", f"{r.step_s:.3e}", str(r.n_steps),
                         f"{r.wall_time_s:.3f}", f"{r.steps_per_second:.0f}", f"{r.wall_time_s / base:.2f}"])
    _table(f"1. speed at {RPM:g} rpm, 20 periods", ["tube", "h", "h [s]", "steps", "wall [s]", "steps/s",
                                                    "wall ratio"], rows)


def bench_energy() -> None:
    desc = default_description().with_damping_ratio(0.0).with_asymmetry_factor(0.0)
    s = structure_matrices(desc)
    tp = math.pi / em.speed_rad_s(RPM)
    rows = []
    for n in (100, 200, 400):
        r = em.simulate(desc, RPM, em.TimeGrid(duration_s=200 * tp, steps_per_period=n))
        y, v = r.displacements, r.velocities
        e = 0.5 * np.einsum("ij,jk,ik->i", v, s.mass, v) + 0.5 * np.einsum("ij,jk,ik->i", y, s.stiffness, y)
        drift = np.polyfit(np.arange(e.size), np.log(e), 1)[0]
        rows.append([f"T_P/{n}", f"{drift:+.2e}", f"{drift / (2 * tp):+.2e}", f"{np.max(np.abs(e / e[0] - 1)):.2e}",
                     f"{(e[-1] / e[0] - 1):+.2e}"])
    _table(f"2. numerical damping: zeta = 0, dJ = 0, {RPM:g} rpm, 200 periods",
           ["h", "dlnE/period", "amp. rate [1/s]", "max |E/E0-1|", "E_end/E0-1"], rows)


def _decay_rate(desc, n_per_t1: int) -> tuple[float, float, float]:
    s = structure_matrices(desc)
    lam, phi = linalg.eigh(s.stiffness, s.mass)
    w1 = math.sqrt(lam[0])
    mode = phi[:, 0] / np.max(np.abs(phi[:, 0])) * 1e-6
    h = 2 * math.pi / w1 / n_per_t1
    r = em.simulate(desc, 0.01, em.TimeGrid(duration_s=10 * 2 * math.pi / w1, step_s=h, sample="every_step"),
                    initial_beam_state=(mode, 0 * mode))
    q = r.displacements @ s.mass @ phi[:, 0]
    qd = r.velocities @ s.mass @ phi[:, 0]
    z = np.vstack([q, qd])
    a = z[:, 1:] @ np.linalg.pinv(z[:, :-1])
    mu = np.linalg.eigvals(a)
    sigma = float(np.max(np.log(np.abs(mu)))) / r.step_s
    return sigma, -desc.damping.modal_damping_ratio * w1, r.step_s


def bench_step_error() -> None:
    desc = default_description().with_asymmetry_factor(0.0)
    rows = []
    res = []
    for n in (100, 200, 400):
        sig, exact, h = _decay_rate(desc, n)
        res.append((h, sig))
        rows.append([f"T1/{n}", f"{h:.3e}", f"{sig:.6f}", f"{sig - exact:+.2e}"])
    for (h1, s1), (h2, s2) in zip(res[:-1], res[1:]):
        rich = (4 * s2 - s1) / 3
        rows.append([f"Rich. {h1:.1e}/{h2:.1e}", "", f"{rich:.6f}", f"{rich - exact:+.2e}"])
    e = [s - exact for _, s in res]
    _table(f"3. step-size error: mode-1 decay at ~0 rpm, exact -zeta*w1 = {exact:.6f} 1/s "
           f"(error ratios {e[0] / e[1]:.2f}, {e[1] / e[2]:.2f}; 4 = h^2)",
           ["h", "h [s]", "sigma [1/s]", "error [1/s]"], rows)


def _leading_exponent(r: em.SimulationResult) -> float:
    x = r.states.T  # (20, K)
    x0, x1 = x[:, :-1], x[:, 1:]
    u, sv, vt = np.linalg.svd(x0, full_matrices=False)
    k = int(np.sum(sv > 1e-9 * sv[0]))
    a = (u[:, :k].T @ x1 @ vt[:k].T) / sv[:k]
    mu = np.linalg.eigvals(a)
    return float(np.max(np.log(np.abs(mu)))) / r.parameter_period_s


def bench_floquet() -> None:
    desc = default_description()
    tp = math.pi / em.speed_rad_s(RPM)
    rows = []
    res = []
    for n in (200, 400):
        r = em.simulate(desc, RPM, em.TimeGrid(duration_s=80 * tp, steps_per_period=n))
        rho = _leading_exponent(r)
        res.append(rho)
        rows.append([f"T_P/{n}", f"{rho:+.6f}", f"{r.wall_time_s:.2f}"])
    rows.append(["Richardson", f"{(4 * res[1] - res[0]) / 3:+.6f}", ""])
    _table(f"4. leading exponent (crude stroboscopic LSQ map) at {RPM:g} rpm, dJ as described, 80 periods",
           ["h", "Re rho [1/s]", "wall [s]"], rows)


def _run_copies(desc, k: int, together: bool, n_steps: int, h: float, sparse: bool) -> float:
    drive = em.Drive(em.DRIVE_CONSTANT_SPEED, em.speed_rad_s(RPM), 0.0)
    states = [em.default_perturbation(desc, seed=j) for j in range(k)]
    groups = [states] if together else [[s0] for s0 in states]
    wall = 0.0
    for g in groups:
        handles = em.build_copies(desc, drive, g)
        run = em.solve(handles[0], em.SolverSettings(sparse_solver=sparse), n_steps, h)
        if not run.ok:
            raise RuntimeError(run.message)
        wall += run.wall_time_s
    return wall


def bench_copies() -> None:
    desc = default_description()
    h = math.pi / em.speed_rad_s(RPM) / 400
    n_steps = 15 * 400
    rows = []
    for k in (1, 5, 10):
        sep = _run_copies(desc, k, False, n_steps, h, False)
        dense = _run_copies(desc, k, True, n_steps, h, False)
        sparse = _run_copies(desc, k, True, n_steps, h, True)
        rows.append([str(k), f"{sep:.3f}", f"{dense:.3f}", f"{sparse:.3f}", f"{dense / sep:.2f}", f"{sparse / sep:.2f}"])
    _table(f"5. k trajectories at {RPM:g} rpm, 15 periods, T_P/400 (solver wall time; baseline: k dense systems)",
           ["k", "k systems [s]", "one, dense [s]", "one, sparse [s]", "dense ratio", "sparse ratio"], rows)


def bench_screen() -> None:
    from comparisons.harness.validation import SimulationSettings, identify_mbs, predict

    desc = default_description()
    rows = []
    for rpm in (1125.0, 1299.0, 2500.0):
        ref = predict(desc, rpm).floquet_max_real_exponent
        out = {}
        for label, st in (("fixed", SimulationSettings(screen_margin_1_s=None)), ("screened", SimulationSettings())):
            idn = identify_mbs(desc, rpm, st)
            out[label] = (idn.wall_time_s, abs(idn.max_real_exponent - ref), idn.steps_per_period)
        (wf, ef, _), (ws, es, ps) = out["fixed"], out["screened"]
        rows.append([f"{rpm:g}", f"{ref:+.5f}", f"{wf:.2f}", f"{ef:.1e}", f"{ws:.2f}", f"{es:.1e}", f"{ps[0]}/{ps[1]}",
                     f"{wf / ws:.2f}"])
    _table("6. step screening of identify_mbs (5 runs x 15 periods; baseline: fixed T_P/200, T_P/400)",
           ["rpm", "Floquet lead", "fixed [s]", "fixed err", "screened [s]", "screened err", "pair used",
            "speed-up"], rows)


if __name__ == "__main__":
    if sys.argv[1:] == ["copies"]:
        bench_copies()
        sys.exit(0)
    if sys.argv[1:] == ["screen"]:
        bench_screen()
        sys.exit(0)
    bench_speed()
    bench_energy()
    bench_step_error()
    bench_floquet()
    bench_copies()
    bench_screen()
