"""``rotorstab spintest`` and the spin test's accuracy (the issue's "Done when" numbers).

Two sources of data:

* the project's own ``spintest`` (multibody model, hammer hits at random rotor angles,
  1 % noise), its ``spintest.uff`` read back by ``identify``;
* a different tool writing the record contract: the linear periodic model (configured or
  mutated) integrated by scipy's ``solve_ivp`` from an ideal hammer impulse (the
  fundamental matrix over one period, the monodromy's powers beyond it), the tip
  accelerations written as ASCII dataset 58 with an even abscissa by pyuff directly. The
  exponents it must reproduce are the Floquet prediction of the same model; the code under
  test (lifting, ERA/Kung, jackknife) never sees the model.

The accuracy checks at 6 hits x 3 s are slow (marked); one short ``spintest`` runs by default.

Ambient (output-only) tests, slow: a 60 s ``spintest --excitation ambient`` at 1125 rpm and at
the band peak, and the same record length made by the linear model under white random
kicks at the tip (exact transition matrices between 64 steps per period), written by pyuff
without a force record. The truth is the Floquet prediction; the std's theory for a
stationary response is sqrt(|Re rho| / 2T) (relative 1 / sqrt(2 zeta omega T)).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from comparisons.cli import main
from comparisons.harness.spin_test import plan_rows
from comparisons.results.schema import check
from comparisons.testlab.periodic_id import ambient_min_periods
from other_tool_uff import time_record_set

#: The issue's accuracy: leading exponent within this of the linear prediction, 1/s ...
LEAD_TOL_1_S = 0.01
#: ... with |error| <= 3 std + this, 1/s ...
SIGMA_FLOOR_1_S = 0.003
#: ... and a std no larger than this, 1/s.
MAX_STD_1_S = 0.02
#: The band peak of the configured model and the flipped-gyroscope model's own, rpm.
BAND_PEAK_RPM = 1299.2855
FLIPPED_PEAK_RPM = 1090.63
#: The short default run (2 hits x 0.5 s): its leading exponent within this of the
#: prediction, 1/s (measured 0.005; its std is ~0.8 with two hits, so only a loose check).
SHORT_TOL_1_S = 0.1
#: A page with an embedded figure, and a figure PNG, are at least this large, bytes (an
#: empty page is ~3 kB, an empty PNG ~1 kB).
MIN_PAGE_BYTES, MIN_FIGURE_BYTES = 10_000, 1_000
#: Integration tolerance of the different tool (far below the 1 % measurement noise).
RTOL = 1e-10
FS, PRE_S = 2048.0, 1.0 / 32.0
#: Ambient record of the accuracy checks, s (the issue's 60 s).
AMBIENT_S = 60.0
#: The ambient std against the output-only theory sqrt(|Re rho| / 2T) at a stable speed:
#: measured 1.4 x on average (jackknife over 8 segments; the spread of estimates over 10
#: seeds of the linear model at 1125 rpm equals the theory, 0.149 vs 0.137 1/s); more than
#: 3 x would be an estimator far from the theory's efficiency.
AMBIENT_STD_OVER_THEORY = 3.0
#: Steps per period of the linear model's ambient run.
AMBIENT_STEPS = 64


def _ascii_set(name, node, direction, ordinate_type, t0, data, load_case):
    return time_record_set(name, node, direction, ordinate_type, t0 + np.arange(len(data)) / FS, 1.0 / FS, data,
                           load_case)


def _linear_tool_file(path, builder, speed_rpm, *, hits=6, record_s=3.0, noise=0.01, seed=0):
    """Tip accelerations (sensor 1 = rotor end, y and z) of ideal hammer impulses on ``builder``'s model."""
    import pyuff

    from linear_models.fem import build_dof_map
    from physical_description import default_description

    desc = default_description()
    sysm = builder(desc, speed_rpm)
    n, tp = sysm.n_dof, sysm.period_s
    omega = speed_rpm * math.pi / 30.0
    tip = build_dof_map(desc).tip_displacements
    rng = np.random.default_rng(seed)
    t_rel = np.arange(int(round((record_s + PRE_S) * FS))) / FS - PRE_S
    hit_times = rng.uniform(0.0, 2 * tp, hits)  # psi = omega t: random rotor angles
    taus = np.concatenate([np.mod(th + t_rel[t_rel >= 0], tp) for th in hit_times] + [np.mod(hit_times, tp)])
    grid, inverse = np.unique(np.concatenate([taus, [tp]]), return_inverse=True)
    sol = solve_ivp(lambda t, x: (sysm.state_matrix_at(t) @ x.reshape(2 * n, 2 * n)).ravel(), (0.0, tp),
                    np.eye(2 * n).ravel(), t_eval=grid, rtol=RTOL, atol=1e-13, method="DOP853")
    every = sol.y.T.reshape(-1, 2 * n, 2 * n)
    fund = every[inverse[:-1]]
    mono = every[-1]
    sets, at, n_after = [], 0, int(np.sum(t_rel >= 0))
    for j, th in enumerate(hit_times):
        plane = j % 2
        x0 = np.zeros(2 * n)
        x0[n:] = np.linalg.solve(sysm.mass_at(th), np.eye(n)[tip[plane]] * 0.1)  # impulse 0.1 N s at the tip
        k_h = int(th // tp)
        z = np.linalg.solve(fund[taus.size - hits + j] @ np.linalg.matrix_power(mono, k_h), x0)
        t_abs = th + t_rel[t_rel >= 0]
        ks = (t_abs // tp).astype(int)
        acc = np.zeros((2, t_rel.size))
        powers = {k: np.linalg.matrix_power(mono, k) @ z for k in np.unique(ks)}
        for i, (ta, k) in enumerate(zip(t_abs, ks)):
            x = fund[at + i] @ powers[k]
            acc[:, t_rel.size - n_after + i] = (sysm.state_matrix_at(ta) @ x)[n:][list(tip)]
        at += n_after
        acc += noise * np.sqrt(np.mean(acc**2, axis=1, keepdims=True)) * rng.normal(size=acc.shape)
        force = np.where((t_rel >= 0) & (t_rel < 1e-3), 0.1 * math.pi / 2e-3 * np.sin(math.pi * t_rel / 1e-3), 0.0)
        lc = j + 1
        t0 = float(t_rel[0])
        sets.append(_ascii_set("tacho psi", 0, 1, 0, t0, omega * (th + t_rel), lc))
        sets.append(_ascii_set("force", 3, 2 + plane, 13, t0, force, lc))
        for d in range(2):
            sets.append(_ascii_set(f"acc rotor_end {d}", 1, 2 + d, 12, t0, acc[d], lc))
    pyuff.UFF(str(path)).write_sets(sets, mode="add", force_double=True)
    return path


def _identify(capsys, path, *extra):
    code = main(["identify", str(path), "--json", *extra])
    out = capsys.readouterr()
    return code, json.loads(out.out), out.err


def _models(payload):
    return {m["name"]: m for m in payload["models"]}


def _assert_accuracy(payload, predicted):
    lead = payload["leading"]
    err = abs(lead["real_1_s"] - predicted)
    assert err <= LEAD_TOL_1_S, (lead, predicted)
    assert err <= 3 * lead["std_1_s"] + SIGMA_FLOOR_1_S, (lead, predicted)
    assert lead["std_1_s"] <= MAX_STD_1_S, lead


def _assert_pyuff_reads_like_ours(path):
    """pyuff's own reader sees the same records (contract fields, abscissa, ordinate) as ours."""
    import pyuff

    from comparisons.testlab.uff import read_uff58

    theirs = pyuff.UFF(str(path)).read_sets()
    theirs = [theirs] if isinstance(theirs, dict) else theirs
    ours = read_uff58(path)
    assert len(ours) == len(theirs) > 0
    kinds = set()
    for r, t in zip(ours, theirs):
        assert int(t["func_type"]) == 1, t["id1"]  # time responses, as the contract says
        assert (r["response_node"], r["response_dir"], r["load_case_id"], r["ordinate_type"]) == (
            int(t["rsp_node"]), int(t["rsp_dir"]), int(t["load_case_id"]), int(t["ordinate_spec_data_type"])), t["id1"]
        kinds.add(int(t["ordinate_spec_data_type"]))
        np.testing.assert_array_equal(r["x"], np.asarray(t["x"], dtype=float), err_msg=f"{t['id1']}: abscissa")
        np.testing.assert_array_equal(r["data"], np.asarray(t["data"]).real.astype(float), err_msg=f"{t['id1']}: ordinate")
    # acceleration (12), force (13) and the rotor angle (0) are all in the file
    assert {0, 12, 13} <= kinds, kinds


def test_short_spintest_writes_the_contract_and_identify_reads_it_back(tmp_path, capsys):
    """spintest's spintest.uff is read back by identify, which repeats spintest's own identification."""
    out = tmp_path / "spin"
    code = main(["spintest", "--speed-rpm", "1125", "--hits", "2", "--record-s", "0.5", "--out", str(out), "--json"])
    res = json.loads(capsys.readouterr().out)
    check(res, "spintest --json")
    assert code in (0, 1) and len(res["points"]) == 1
    assert (out / "report.html").stat().st_size > MIN_PAGE_BYTES and (out / "results.json").is_file()
    stored = json.loads((out / "results.json").read_text())
    assert stored["points"] == res["points"]
    # the speed's point names the file where it is now (moved from uff/ to DIR/spintest.uff)
    kept = json.loads(next((out / "points").glob("*.json")).read_text())
    assert kept["uff"] == str(out / "spintest.uff") and (out / "spintest.uff").is_file(), kept["uff"]
    _assert_pyuff_reads_like_ours(out / "spintest.uff")
    code2, again, err = _identify(capsys, out / "spintest.uff")
    assert code2 == code, err
    point = {k: v for k, v in res["points"][0].items() if k != "uff"}
    assert {k: v for k, v in again.items() if k not in ("schema", "kind")} == point
    assert again["speed_rpm"] == pytest.approx(1125.0, rel=1e-9)
    # the short record's leading exponent is already near the linear prediction (-2.263 1/s)
    assert abs(again["leading"]["real_1_s"] - _models(again)["configured"]["predicted_leading_1_s"]) < SHORT_TOL_1_S
    # --resume reads the stored point back (DIR/points) instead of simulating again
    code3 = main(["spintest", "--speed-rpm", "1125", "--hits", "2", "--record-s", "0.5", "--out", str(out), "--json",
                  "--resume"])
    resumed = json.loads(capsys.readouterr().out)
    assert code3 == code and resumed["points"] == res["points"], resumed["points"]


@pytest.mark.slow
@pytest.mark.parametrize("speed_rpm, verdict", [(1125.0, "stable"), (BAND_PEAK_RPM, "unstable")])
def test_own_spintest_meets_the_accuracy(tmp_path, capsys, speed_rpm, verdict):
    out = tmp_path / "spin"
    code = main(["spintest", "--speed-rpm", str(speed_rpm), "--out", str(out), "--json"])
    res = json.loads(capsys.readouterr().out)
    p = res["points"][0]
    _assert_accuracy(p, _models(p)["configured"]["predicted_leading_1_s"])
    assert p["verdict"] == verdict and code == 0


@pytest.mark.slow
@pytest.mark.parametrize("speed_rpm, verdict", [(1125.0, "stable"), (BAND_PEAK_RPM, "unstable")])
def test_another_tools_file_meets_the_accuracy(tmp_path, capsys, speed_rpm, verdict):
    from linear_models.rotor import glider_system

    f = _linear_tool_file(tmp_path / "linear.uff", glider_system, speed_rpm)
    code, p, err = _identify(capsys, f)
    _assert_accuracy(p, _models(p)["configured"]["predicted_leading_1_s"])
    assert p["verdict"] == verdict and code == 0, err


@pytest.mark.slow
def test_flipped_gyroscope_data_rejects_the_configured_model(tmp_path, capsys):
    """Data of the flipped-gyroscope model at its own band peak (+0.030 1/s): the configured
    model (-2.27 1/s there) disagrees, flipped_gyroscopic agrees, exit 1."""
    from comparisons.harness.mutations import MUTATIONS

    f = _linear_tool_file(tmp_path / "flipped.uff", MUTATIONS["flipped_gyroscopic"], FLIPPED_PEAK_RPM)
    code, p, err = _identify(capsys, f, "--out", str(tmp_path / "id"))
    assert json.loads((tmp_path / "id" / "results.json").read_text()) == p, "results.json is the printed payload"
    for name in ("stabilisation", "lifted_decay", "models"):
        assert (tmp_path / "id" / f"{name}.png").stat().st_size > MIN_FIGURE_BYTES
    m = _models(p)
    _assert_accuracy(p, m["flipped_gyroscopic"]["predicted_leading_1_s"])
    assert m["flipped_gyroscopic"]["agree"] and not m["configured"]["agree"], m
    assert code == 1, err


def _ambient_linear_file(path, speed_rpm, record_s, *, noise=0.01, seed=0):
    """Tip accelerations of the linear model under white random kicks at the tip (y, z), no force record."""
    import pyuff

    from linear_models.fem import build_dof_map
    from linear_models.rotor import glider_system
    from physical_description import default_description

    desc = default_description()
    sysm = glider_system(desc, speed_rpm)
    n, tp = sysm.n_dof, sysm.period_s
    tip = list(build_dof_map(desc).tip_displacements)
    grid = np.arange(AMBIENT_STEPS + 1) * tp / AMBIENT_STEPS
    fund = solve_ivp(lambda t, x: (sysm.state_matrix_at(t) @ x.reshape(2 * n, 2 * n)).ravel(), (0.0, tp),
                     np.eye(2 * n).ravel(), t_eval=grid, rtol=RTOL, atol=1e-13, method="DOP853").y.T
    fund = fund.reshape(-1, 2 * n, 2 * n)
    steps = [fund[j + 1] @ np.linalg.inv(fund[j]) for j in range(AMBIENT_STEPS)]
    kick = [np.vstack([np.zeros((n, 2)), np.linalg.solve(sysm.mass_at(grid[j]), np.eye(n)[:, tip])])
            for j in range(AMBIENT_STEPS)]
    out = [sysm.state_matrix_at(grid[j])[n:][tip] for j in range(AMBIENT_STEPS)]
    rng = np.random.default_rng(seed)
    settle = int(round(2.0 / tp)) * AMBIENT_STEPS  # 2 s from rest dropped (the stable modes settle)
    total = settle + int(record_s / tp) * AMBIENT_STEPS
    f = rng.standard_normal((total, 2))
    x, acc = np.zeros(2 * n), np.empty((total, 2))
    for k in range(total):
        j = k % AMBIENT_STEPS
        acc[k] = out[j] @ x
        x = steps[j] @ (x + kick[j] @ f[k])
    acc = acc[settle:].T
    acc += noise * np.sqrt(np.mean(acc**2, axis=1, keepdims=True)) * rng.normal(size=acc.shape)
    t = (settle + np.arange(acc.shape[1])) * tp / AMBIENT_STEPS
    omega = speed_rpm * math.pi / 30.0
    def rec(name, node, direction, ordinate_type, data):  # binary dataset 58, even abscissa
        return time_record_set(name, node, direction, ordinate_type, t, tp / AMBIENT_STEPS, data, 1, binary=True)

    sets = [rec("tacho psi", 0, 1, 0, omega * t)] + [rec(f"acc rotor_end {d}", 1, 2 + d, 12, acc[d]) for d in range(2)]
    pyuff.UFF(str(path)).write_sets(sets, mode="add", force_double=True)
    return path


def _assert_ambient(p, verdict):
    truth = _models(p)["configured"]["predicted_leading_1_s"]
    lead = p["leading"]
    assert abs(lead["real_1_s"] - truth) <= 3 * lead["std_1_s"], (lead, truth)
    if truth < 0:  # the theory is a stationary response's
        assert lead["std_1_s"] <= AMBIENT_STD_OVER_THEORY * math.sqrt(abs(truth) / (2 * AMBIENT_S)), lead
    assert p["verdict"] == verdict and p["hits"] == 1 and p["method"].startswith("covariance-driven SSI"), p


def test_ambient_planner_scales_the_record_as_one_over_sqrt_length():
    """std 0.2 1/s from 60 s: +-0.05 1/s at 3 std needs 60 (3 x 0.2 / 0.05)^2 = 8640 s; a verdict on
    -2.3 1/s needs less than the shortest record identify accepts, which is then the answer."""
    point = {"speed_rpm": 1125.0, "leading": {"real_1_s": -2.3, "imag_1_s": 113.6, "std_1_s": 0.2},
             "models": [{"name": "configured", "predicted_leading_1_s": -2.26, "agree": True},
                        {"name": "flipped_gyroscopic", "predicted_leading_1_s": -2.0, "agree": False}]}
    (row,) = plan_rows([point], hits=1, record_s=60.0, excitation="ambient")
    assert row["record_s_for_target"] == pytest.approx(8640.0)
    assert row["record_s_for_verdict"] == pytest.approx(ambient_min_periods() * 30.0 / 1125.0)
    assert row["record_s_to_reject_flipped"] == pytest.approx(60.0 * (0.6 / (0.3 - 0.003)) ** 2)
    assert row["hits_for_verdict"] is None and row["growth_per_record"] == 1.0


@pytest.mark.slow
@pytest.mark.parametrize("speed_rpm, verdict", [(1125.0, "stable"), (BAND_PEAK_RPM, "unstable")])
def test_own_ambient_spintest_meets_the_accuracy(tmp_path, capsys, speed_rpm, verdict):
    """60 s of band-limited random force, 1 % noise: the truth within 3 std, the planner's record length."""
    out = tmp_path / "amb"
    code = main(["spintest", "--speed-rpm", str(speed_rpm), "--excitation", "ambient", "--record-s", str(AMBIENT_S),
                 "--out", str(out), "--json"])
    res = json.loads(capsys.readouterr().out)
    check(res, "spintest --json")
    p = res["points"][0]
    _assert_ambient(p, verdict)
    assert code == 0 and res["excitation"] == "ambient"
    (row,) = res["planning"]
    # the record for +-0.05 1/s at 3 std, from the 1/sqrt(T) law and this record's std (never
    # below the shortest record the identification accepts)
    law = AMBIENT_S * (3 * p["leading"]["std_1_s"] / 0.05) ** 2
    assert row["record_s_for_target"] == pytest.approx(max(law, ambient_min_periods() * 30.0 / speed_rpm))
    code2, again, err = _identify(capsys, out / "spintest.uff")
    assert code2 == code and again["leading"] == p["leading"], err


@pytest.mark.slow
@pytest.mark.parametrize("speed_rpm, verdict", [(1125.0, "stable"), (BAND_PEAK_RPM, "unstable")])
def test_another_tools_ambient_file_meets_the_accuracy(tmp_path, capsys, speed_rpm, verdict):
    f = _ambient_linear_file(tmp_path / "ambient.uff", speed_rpm, AMBIENT_S)
    code, p, err = _identify(capsys, f)
    _assert_ambient(p, verdict)
    assert code == 0, err
