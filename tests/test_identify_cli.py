"""``rotorstab identify FILE``: the record contract, the JSON keys, exit status, bad input.

The files are written by another tool than rotorstab's writer: pyuff directly, ASCII
dataset 58 with an even abscissa (rotorstab writes binary, uneven). The signals are closed
forms of a periodic system's free response in Floquet normal form,
``y(t) = sum_i Re[a_i p_i(psi) exp(rho_i t)]`` with ``p_i`` periodic in the rotor angle
(period pi) -- so the exponents rho_i are known exactly, independent of the code under test.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from comparisons.cli import main
from comparisons.results.schema import check
from other_tool_uff import time_record_set

#: Rotor speed of the synthetic records, rpm.
SPEED_RPM = 1125.0
#: Exponents of the synthetic system, 1/s (the leading one first).
RHO = (-1.2 + 2 * math.pi * 20.0j, -3.5 + 2 * math.pi * 27.0j)
#: Rig rate, Hz, and record length per hit, s.
FS, RECORD_S = 2048.0, 2.0
#: Identification accuracy asked of clean-form data with 1 % noise: 3 std plus this, 1/s.
FLOOR_1_S = 3e-3
#: Largest std accepted from 4 hits of 2 s at 1 % noise, 1/s (measured ~2e-3).
MAX_STD_1_S = 0.05
#: Keys of the identify JSON, exactly (the issue's contract).
KEYS = {"schema", "kind", "speed_rpm", "hits", "method", "exponents_1_s", "leading", "verdict", "models"}

def _set(name, node, direction, ordinate_type, t0, data, load_case, dt=1.0 / FS):
    return time_record_set(name, node, direction, ordinate_type, t0 + dt * np.arange(len(data)), dt, data,
                           load_case)


def _floquet_records(hits=4, seed=0, noise=0.01, speed_rpm=SPEED_RPM, record_s=RECORD_S, tamper=None):
    """pyuff sets of ``hits`` hits: tacho, force, 2 sensors x (y, z) in Floquet normal form."""
    rng = np.random.default_rng(seed)
    omega = speed_rpm * math.pi / 30.0
    harm = rng.normal(size=(len(RHO), 4, 3)) + 1j * rng.normal(size=(len(RHO), 4, 3))  # p_i per channel
    sets = []
    for lc in range(1, hits + 1):
        pre = 64
        t = (np.arange(int(record_s * FS)) - pre) / FS
        psi = rng.uniform(0, 2 * math.pi) + omega * t
        amp = rng.normal(size=len(RHO)) + 1j * rng.normal(size=len(RHO))
        y = np.zeros((4, t.size))
        for i, rho in enumerate(RHO):
            p = sum(harm[i, :, k, None] * np.exp(2j * k * psi) for k in range(3))  # period pi in psi
            y += np.real(amp[i] * p * np.exp(rho * np.maximum(t, 0.0))) * (t >= 0)
        y += noise * np.sqrt(np.mean(y**2, axis=1, keepdims=True)) * rng.normal(size=y.shape)
        force = np.where((t >= 0) & (t < 1e-3), 100 * np.sin(math.pi * np.clip(t, 0, 1e-3) / 1e-3), 0.0)
        sets.append(_set("tacho psi", 0, 1, 0, t[0], psi, lc))
        sets.append(_set("force", 3, 2 + lc % 2, 13, t[0], force, lc))
        for ch in range(4):
            sets.append(_set(f"acc {ch}", 1 + ch // 2, 2 + ch % 2, 12, t[0], y[ch], lc))
    if tamper is not None:
        tamper(sets)
    return sets


def _write(path: Path, sets) -> Path:
    import pyuff

    pyuff.UFF(str(path)).write_sets(sets, mode="add", force_double=True)
    return path


def _run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_identify_reads_another_tools_ascii_file_and_reports_the_contract_keys(tmp_path, capsys):
    f = _write(tmp_path / "rig.uff", _floquet_records())
    code, out, err = _run(capsys, "identify", str(f), "--json")
    payload = json.loads(out)
    assert set(payload) == KEYS, set(payload) ^ KEYS
    check(payload, "identify --json")
    np.testing.assert_allclose(payload["speed_rpm"], SPEED_RPM, rtol=1e-5, err_msg="speed from the rotor angle")
    lead = payload["leading"]
    assert abs(lead["real_1_s"] - RHO[0].real) <= 3 * lead["std_1_s"] + FLOOR_1_S, lead
    assert 0 < lead["std_1_s"] < MAX_STD_1_S, lead
    assert payload["verdict"] == "stable" and payload["hits"] == 4
    # the glider's configured model predicts -2.26 1/s at 1125 rpm, not -1.2: it disagrees -> exit 1
    models = {m["name"]: m for m in payload["models"]}
    assert set(models) == {"configured", "flipped_gyroscopic", "no_delta_g", "doubled_delta_j",
                           "damping_from_omega1"}
    assert not models["configured"]["agree"] and code == 1, (code, err)


def _drop(kind):
    def tamper(sets):
        sets[:] = [s for s in sets if not kind(s)]
    return tamper


def _sensor_9(sets):
    sets[2]["rsp_node"] = 9


def _shift_axis(sets):
    old = sets[2]
    sets[2] = _set(old["id1"], old["rsp_node"], old["rsp_dir"], 12, old["abscissa_min"] + 0.5, old["data"],
                   old["load_case_id"])


def _drift(sets):  # the speed rises by 2 % during the first hit
    psi = sets[0]["data"]
    t = np.arange(psi.size) / FS
    sets[0]["data"] = psi + 0.02 * SPEED_RPM * math.pi / 30 * t**2 / (2 * t[-1])


@pytest.mark.parametrize("tamper, extra, message", [
    (_drop(lambda s: s["ordinate_spec_data_type"] == 12), (), "no acceleration record"),
    (_drop(lambda s: s["id1"] == "tacho psi"), (), "no rotor angle record"),
    (_sensor_9, (), "response_node = 9 is not a [rig] sensor"),
    (_shift_axis, (), "time axis differs"),
    (_drift, (), "speed drifts"),
    (None, ("--speed-rpm", "1140"), "--speed-rpm = 1140: differs"),
], ids=["no-acc", "no-tacho", "sensor", "time-axes", "drift", "speed-mismatch"])
def test_bad_records_exit_2_with_one_line_naming_file_and_record(tmp_path, capsys, tamper, extra, message):
    f = _write(tmp_path / "bad.uff", _floquet_records(hits=2, record_s=0.3, tamper=tamper))
    code, out, err = _run(capsys, "identify", str(f), *extra)
    assert code == 2, (code, out, err)
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert message in err, err
    if message != "--speed-rpm = 1140: differs":
        assert str(f) in err, err


def test_nan_samples_exit_2(tmp_path, capsys):
    """pyuff writes NaN as 0, so the NaN is put into the ASCII file's text (a sample of 'acc 1')."""
    f = _write(tmp_path / "nan.uff", _floquet_records(hits=2, record_s=0.5))
    lines = f.read_text().splitlines()
    first = lines.index(next(x for x in lines if x.startswith("acc 1")))
    lines[first + 12] = f"{'nan':>20}" + lines[first + 12][20:]  # id1 + 4 ids + 6 header records, then data
    f.write_text("\n".join(lines) + "\n")
    code, _, err = _run(capsys, "identify", str(f))
    assert code == 2 and "NaN" in err and str(f) in err and "acc 1" in err, err


def test_too_short_a_record_for_the_period_exits_2(tmp_path, capsys):
    f = _write(tmp_path / "short.uff", _floquet_records(hits=2, record_s=0.1))
    code, _, err = _run(capsys, "identify", str(f))
    assert code == 2 and "periods of free decay" in err and "load case 1" in err, err
