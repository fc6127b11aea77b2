"""One writer per output directory: a second campaign or validate on it is refused, the first keeps all.

The first client is real: a campaign store that has recorded its plan (it holds the lock
from its first write), a validate lock held by another process. The
second client is the command a user would start, through ``main``. "Nothing lost" is checked
on the directory's contents, byte for byte (the store's rows, the points' files), before and
after the refusal, and by the first client writing on afterwards.
"""

from __future__ import annotations

import json
import lzma
import sqlite3
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from comparisons.campaign.plan import plan_from_dict
from comparisons.campaign.store import STORE_NAME, CampaignStore
from comparisons.cli import main
from comparisons.results.dir_lock import DirectoryLock, DirectoryLockedError, lock_path

PLAN = """
[grid]
"damping.modal_damping_ratio" = [0.01, 0.02]
[run]
speeds_rpm = "1000:1600:5"
mbs_speeds = "none"
"""
#: A process that holds a validate lock until its stdin closes (a second client, as a user has one).
HOLDER = """
import sys
from comparisons.results.dir_lock import DirectoryLock
lock = DirectoryLock(sys.argv[1], "validate", guards="points/")
print("held", flush=True)
sys.stdin.read()
"""
#: How long the holder may take to import and lock on a loaded 2-core machine, s.
HOLDER_START_S = 60.0
DATA = Path(__file__).parent / "data"


def _rows(db: Path) -> dict[str, list[tuple]]:
    with sqlite3.connect(db) as c:
        return {t: sorted(c.execute(f"SELECT * FROM {t}").fetchall(), key=repr)
                for t in ("plans", "variants", "plan_variants", "tasks", "plan_tasks", "runs", "software")}


def test_second_campaign_client_is_refused_naming_the_lock_and_the_first_loses_nothing(tmp_path, capsys):
    plan_file = tmp_path / "plan.toml"
    plan_file.write_text(PLAN, encoding="utf-8")
    out = tmp_path / "camp"
    plan = plan_from_dict(tomllib.loads(PLAN))
    with CampaignStore(out) as first:  # the first client, its plan recorded
        pid = first.add_plan(plan)
        before = _rows(out / STORE_NAME)
        assert lock_path(out, "campaign").exists()
        assert main(["campaign", str(plan_file), "--out", str(out), "--workers", "1"]) == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1, err
        assert str(lock_path(out, "campaign")) in err and STORE_NAME in err and "--out" in err, err
        assert _rows(out / STORE_NAME) == before, "the refused client changed the store"
        first.begin_run(pid, "processes", {"rotorstab": "test"})  # the first writes on
    runs = _rows(out / STORE_NAME)["runs"]
    assert len(runs) == 1, runs
    with CampaignStore(out) as next_client:  # the lock went with the first client
        next_client.begin_run(pid, "processes", {"rotorstab": "test"})
    assert len(_rows(out / STORE_NAME)["runs"]) == 2


def test_readers_take_no_lock(tmp_path):
    out = tmp_path / "camp"
    with CampaignStore(out) as first:
        pid = first.add_plan(plan_from_dict(tomllib.loads(PLAN)))
        with CampaignStore(out) as reader:  # campaign-export and the report only read
            assert [v for v, _ in reader.plan_variants(pid)] == [v for v, _ in first.plan_variants(pid)]


def test_second_validate_is_refused_before_any_work_and_the_points_stay(tmp_path, capsys):
    out = tmp_path / "val"
    points = out / "points"
    points.mkdir(parents=True)
    kept = points / "1125.0.json"
    kept.write_text('{"speed_rpm": 1125.0, "from": "the first client"}\n', encoding="utf-8")
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(out)], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        rc = main(["validate", "--speeds-rpm", "1125", "--sweep-only", "--workers", "1", "--resume",
                   "--out", str(out)])
        err = capsys.readouterr().err
        assert rc == 2, err
        assert len(err.strip().splitlines()) == 1 and "points/" in err and str(lock_path(out, "validate")) in err
        assert f"pid {holder.pid}" in err, "the message names the holder"
        assert kept.read_text(encoding="utf-8") == '{"speed_rpm": 1125.0, "from": "the first client"}\n'
        assert sorted(p.name for p in points.iterdir()) == ["1125.0.json"]
        assert not (out / "results.json").exists()
    finally:
        holder.stdin.close()
        holder.wait(timeout=HOLDER_START_S)
    # the holder exited: the operating system released its lock, no stale file to remove
    with DirectoryLock(out, "validate", guards="points/") as lock:
        assert lock.held


def test_a_lock_is_one_holder_even_in_one_process(tmp_path):
    with DirectoryLock(tmp_path, "validate", guards="points/"):
        with pytest.raises(DirectoryLockedError, match="points/"):
            DirectoryLock(tmp_path, "validate", guards="points/")
    DirectoryLock(tmp_path, "validate", guards="points/").release()  # free again after the block


def test_validate_holds_its_lock_through_the_extras_and_the_written_report(tmp_path, monkeypatch, capsys):
    """The first validate is past its sweep (computing the extras, then writing results.json and the
    report): a second client on its --out is refused at both moments. The first client's job is the
    stored results of a real run (tests/data), so only the command's own locking runs."""
    from comparisons.harness import validate
    from comparisons.results.validate_results import ValidateResults

    stored = ValidateResults.from_dict(json.loads(lzma.open(DATA / "validate_quick_1125_1299rpm.results.json.xz")
                                                  .read()))
    out, jobs, refused = tmp_path / "val", [], []
    argv = ["validate", "--speeds-rpm", "1125", "--sweep-only", "--workers", "1", "--out", str(out)]

    def second_client(when: str) -> None:
        rc = main(argv)
        refused.append((when, rc, capsys.readouterr().err))

    def job_in_its_extras(desc, directory, **kw):
        jobs.append(directory)
        if len(jobs) == 1:  # the first client's job (a second client that got through lands here too)
            second_client("extras")
        return stored

    def writing(results, directory):
        if len(refused) == 1:  # the first client's write
            second_client("writing")
        return directory / "report.html"

    monkeypatch.setattr(validate, "run_validation", job_in_its_extras)
    monkeypatch.setattr(validate, "write_outputs", writing)
    assert main(argv) in (0, 1)
    capsys.readouterr()
    assert [(when, rc) for when, rc, _ in refused] == [("extras", 2), ("writing", 2)], refused
    assert len(jobs) == 1, "the second client's job ran"
    for _, _, err in refused:
        assert len(err.strip().splitlines()) == 1 and str(lock_path(out, "validate")) in err, err
    with DirectoryLock(out, "validate", guards="points/") as lock:  # released when the first finished
        assert lock.held
