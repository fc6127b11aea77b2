"""A run-up is integrated in chunks; an interrupted one keeps its chunks and ``--resume`` finishes it exactly.

The reference is the same ramp run once without interruption: the interrupted and resumed
run must give the same records bit for bit (each chunk starts from the stored end state of
the one before, and nothing else carries over), so the comparisons are exact. The chunked
ramp itself against one solve of the whole ramp (the integration before chunking) is held to
the bound the restarts are allowed (a displacement change far below the rig's noise).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from comparisons.cli import main
from comparisons.harness import rig_tests
from comparisons.harness.rig_tests import RUNUP_CHUNK_DIR, RampChunkStore
from mbs_models.experiments import simulate_ramp
from physical_description import default_description

DESC = default_description()
#: A short ramp (0.4 s, 1638 steps) through 1000-1100 rpm in 6 chunks: cheap, and the
#: chunk boundaries fall while the unbalance response builds up (where a restart shows most).
RAMP = (DESC, 1000.0, 1100.0, 0.4)
CHUNKS = 6
#: The chunked ramp vs one solve of the whole ramp, relative to each channel's peak. A chunk
#: starts from the previous one's positions, velocities and accelerations; what a restart
#: still changes is generalized alpha's algorithmic acceleration, which Exudyn starts equal to
#: the acceleration: measured 9.7e-7 (displacement) and 1.2e-4 (acceleration) on this ramp.
#: Ten and eight times that: restarting from the beam coordinates with computed accelerations
#: gave 1.0e-5 and 1.8e-2 here (4.4e-4 and 2.1e-2 on 0.6 s of it). The rig's noise is 1e-2 of the RMS.
RESTART_DISPLACEMENT_RTOL = 1e-5
RESTART_ACCELERATION_RTOL = 1e-3
RECORDS = ("times_s", "displacement_m", "acceleration_m_s2", "tacho_rad")


class _Stop(KeyboardInterrupt):
    """Ctrl-C after a chosen chunk."""


@pytest.fixture(scope="module")
def uninterrupted_chunks():
    """(the record of one uninterrupted chunked run, its chunks)."""
    chunks = []
    return simulate_ramp(*RAMP, n_chunks=CHUNKS, on_chunk=chunks.append), chunks


@pytest.fixture(scope="module")
def uninterrupted(uninterrupted_chunks):
    return uninterrupted_chunks[0]


def test_interrupted_ramp_resumed_from_disk_is_bit_identical(uninterrupted, tmp_path):
    store = RampChunkStore(tmp_path / "chunks", {"ramp": list(RAMP[1:]), "n_chunks": CHUNKS})
    saved = []

    def keep_then_stop(chunk):
        store.save(chunk)
        saved.append(chunk.index)
        if len(saved) == CHUNKS // 2:  # Ctrl-C at 50 %
            raise _Stop

    with pytest.raises(_Stop):
        simulate_ramp(*RAMP, n_chunks=CHUNKS, on_chunk=keep_then_stop)
    done = store.load()  # read back from the files, as --resume does
    assert [c.index for c in done] == list(range(CHUNKS // 2))
    resumed = simulate_ramp(*RAMP, n_chunks=CHUNKS, done=done)
    for name in RECORDS:
        np.testing.assert_array_equal(getattr(resumed, name), getattr(uninterrupted, name),
                                      err_msg=f"{name}: interrupted + resumed vs one run")


def test_chunks_of_other_settings_are_refused_naming_the_setting(tmp_path, uninterrupted_chunks):
    RampChunkStore(tmp_path, {"duration_s": 0.4}).save(uninterrupted_chunks[1][0])
    assert len(RampChunkStore(tmp_path, {"duration_s": 0.4}).load()) == 1
    with pytest.raises(rig_tests.ExperimentError, match="duration_s = 0.4 there, 0.7 now"):
        RampChunkStore(tmp_path, {"duration_s": 0.7}).load()


def test_chunked_ramp_matches_one_solve_of_the_whole_ramp(uninterrupted):
    whole = simulate_ramp(*RAMP, n_chunks=1)
    np.testing.assert_allclose(uninterrupted.times_s, whole.times_s, rtol=1e-12, atol=0, err_msg="sample times")
    for name, bound in (("displacement_m", RESTART_DISPLACEMENT_RTOL),
                        ("acceleration_m_s2", RESTART_ACCELERATION_RTOL)):
        peak = np.abs(getattr(whole, name)).max(axis=-1, keepdims=True)
        np.testing.assert_allclose(getattr(uninterrupted, name) / peak, getattr(whole, name) / peak, rtol=0,
                                   atol=bound, err_msg=f"{name}, chunked vs one solve")


# -- the command: Ctrl-C at 50 %, --resume, the same results.json ------------------------------------------
def _numbers(path):
    """results.json without what differs between any two runs (solver wall times)."""
    payload = json.loads(path.read_text(encoding="utf-8"))
    for key in ("wall_time_s", "steps_per_second"):
        payload["simulation"].pop(key)
    return payload


@pytest.mark.slow
def test_runup_interrupted_at_half_and_resumed_writes_the_same_results(tmp_path, monkeypatch, capsys):
    argv = ["runup", "--from-rpm", "1000", "--to-rpm", "1300", "--duration-s", "2"]
    assert main([*argv, "--out", str(tmp_path / "one")]) == 0
    assert "runup [" not in capsys.readouterr().err, "no progress bar when stderr is not a terminal"
    original, calls = RampChunkStore.save, []

    def save_then_ctrl_c(self, chunk):
        original(self, chunk)
        calls.append(chunk.index)
        if len(calls) == chunk.n_chunks // 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(RampChunkStore, "save", save_then_ctrl_c)
    out = tmp_path / "two"
    assert main([*argv, "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert f"{out}/{RUNUP_CHUNK_DIR}" in err and "--resume" in err, err
    kept = sorted(p.name for p in (out / RUNUP_CHUNK_DIR).glob("chunk_*.npz"))
    assert len(kept) == len(calls) and not (out / "results.json").exists()
    monkeypatch.setattr(RampChunkStore, "save", original)
    monkeypatch.setenv("ROTORSTAB_PROGRESS", "1")  # the bar a terminal shows (stderr is none here)
    assert main([*argv, "--out", str(out), "--resume"]) == 0
    bar, total = capsys.readouterr().err.split("\r"), 2 * len(calls)
    assert any(f"{len(calls)}/{total}" in b for b in bar), bar  # the kept chunks count as done at once
    assert f"{total}/{total}" in bar[-1], bar
    assert _numbers(out / "results.json") == _numbers(tmp_path / "one" / "results.json")
    assert (out / "timeseries.uff").read_bytes() == (tmp_path / "one" / "timeseries.uff").read_bytes()
    assert not (out / RUNUP_CHUNK_DIR).exists(), "a complete run leaves no chunks behind"
