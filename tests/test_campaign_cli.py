"""``rotorstab campaign`` / ``campaign-export`` end to end: JSON contract, exit codes, outputs, Ctrl-C."""

from __future__ import annotations

import csv
import json
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path


import comparisons.cli as cli
from comparisons.results.schema import check

ROOT = Path(__file__).resolve().parents[1]
#: Upper bound on waiting for the interrupted client's first stored result (s), generous
#: for a contended 2-core machine where the first task also pays the imports.
FIRST_RESULT_WAIT_S = 60.0
SUMMARY_KEYS = {"variants", "tasks", "done", "failed", "computed", "reused", "store"}
VARIANT_KEYS = {"id", "parameters", "unstable_bands_rpm", "max_real_exponent_peak", "mbs"}
MBS_KEYS = {"speed_rpm", "agree", "delta_leading_1_s"}

PLAN = """
[grid]
"damping.modal_damping_ratio" = [0.01, 0.02]
[run]
speeds_rpm = "1000:1600:13"
mbs_speeds = [1299.0]
[run.mbs]
periods = 11
trajectories = 4
steps_per_period = [100, 200]
"""
#: Ten variants with no multibody checks: long enough to interrupt between two of them.
# Ten ~0.2 s map tasks in one process: after the first is stored the test has ~2 s to send
# SIGINT before the run completes (six tasks, ~1 s, lost that race once on a loaded machine).
SLOW_PLAN_TASKS = 10
SLOW_PLAN = """
[grid]
"damping.modal_damping_ratio" = [0.010, 0.011, 0.012, 0.013, 0.014, 0.015, 0.016, 0.017, 0.018, 0.019]
[run]
speeds_rpm = "1000:1600:13"
mbs_speeds = "none"
"""
# Runs the CLI in a subprocess (as a user would, so a real SIGINT / SIGKILL can reach it).
# SIGINT is reset to Python's handler first: a process started in the background by a
# non-interactive shell (as a CI job may be) inherits SIGINT ignored, and Python then installs
# no KeyboardInterrupt handler, so the Ctrl-C test's signal would be lost and the run complete.
LAUNCHER = """
import signal
import sys
signal.signal(signal.SIGINT, signal.default_int_handler)
import comparisons.cli as cli
sys.exit(cli.main(sys.argv[1:]))
"""


def _done(db: Path) -> int:
    """Done tasks in a store another process is writing (0 before its tables exist)."""
    if not db.exists():
        return 0
    try:
        with sqlite3.connect(db) as c:
            return c.execute("SELECT count(*) FROM tasks WHERE status = 'done'").fetchone()[0]
    except sqlite3.OperationalError:  # schema not created yet, or locked for a moment
        return 0


def test_campaign_json_contract_outputs_export_and_rerun(tmp_path, capsys, monkeypatch):
    plan = tmp_path / "plan.toml"
    plan.write_text(PLAN, encoding="utf-8")
    out = tmp_path / "out"
    assert cli.main(["campaign", str(plan), "--out", str(out), "--json", "--workers", "1"]) == 0
    summary = json.loads(capsys.readouterr().out)
    check(summary, "campaign --json")
    assert set(summary) == SUMMARY_KEYS | {"schema", "kind"} and summary["kind"] == "campaign"
    assert (summary["variants"], summary["tasks"], summary["done"], summary["failed"]) == (2, 4, 4, 0)
    assert summary["store"] == str(out / "campaign.sqlite")
    res = json.loads((out / "results.json").read_text())
    check(res, "campaign results.json")
    assert res["kind"] == "campaign-results"
    assert all(set(v) >= VARIANT_KEYS for v in res["variants"])
    assert all(set(m) >= MBS_KEYS and m["speed_rpm"] == 1299.0 for v in res["variants"] for m in v["mbs"])
    assert (out / "report.html").read_text().count("<img") >= 2
    assert (out / "figures" / "campaign_parameters.png").exists()
    # a second run computes nothing; the progress bar (forced on: stderr is no terminal here) says so
    monkeypatch.setenv("ROTORSTAB_PROGRESS", "1")
    assert cli.main(["campaign", str(plan), "--out", str(out), "--json", "--resume"]) == 0
    cap = capsys.readouterr()
    again = json.loads(cap.out)
    assert "4/4 done, 0 failed, 0 running" in cap.err, cap.err
    assert (again["computed"], again["reused"]) == (0, 4)
    assert cli.main(["campaign-export", str(out), "--csv", str(tmp_path / "flat.csv")]) == 0
    with (tmp_path / "flat.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4 and {r["kind"] for r in rows} == {"map", "mbs"}
    try:
        import pyarrow.parquet as pq
    except ImportError:  # without pyarrow, --parquet is a one-line input error naming the option
        assert cli.main(["campaign-export", str(out), "--parquet", str(tmp_path / "flat.parquet")]) == 2
        assert "--parquet" in capsys.readouterr().err
    else:  # the same flat table as the CSV, read back by pyarrow itself
        assert cli.main(["campaign-export", str(out), "--parquet", str(tmp_path / "flat.parquet")]) == 0
        table = pq.read_table(tmp_path / "flat.parquet").to_pylist()
        assert len(table) == len(rows) and {r["kind"] for r in table} == {"map", "mbs"}
    assert {r["damping.modal_damping_ratio"] for r in rows} == {"0.01", "0.02"}


def test_bad_plan_exits_2_naming_variant_and_key_and_runs_nothing(tmp_path, capsys):
    plan = tmp_path / "plan.toml"
    plan.write_text('[grid]\n"rotor.inertia_asymmetry_kg_m2" = [0.066, 0.5]\n', encoding="utf-8")
    out = tmp_path / "out"
    assert cli.main(["campaign", str(plan), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "variant 1" in err and "rotor.inertia_asymmetry_kg_m2" in err, err
    assert not (out / "campaign.sqlite").exists()
    plan.write_text(PLAN, encoding="utf-8")
    assert cli.main(["campaign", str(plan), "--out", str(out), "--scheduler", "tcp//x"]) == 2
    assert "--scheduler = 'tcp//x'" in capsys.readouterr().err


def test_template_writes_a_plan_and_never_overwrites(tmp_path, capsys):
    p = tmp_path / "plan.toml"
    assert cli.main(["campaign", str(p), "--template"]) == 0
    assert '"damping.modal_damping_ratio"' in p.read_text()
    assert cli.main(["campaign", str(p), "--template"]) == 2
    assert "does not overwrite" in capsys.readouterr().err


def test_template_json_is_one_object(tmp_path, capsys):
    """--json always prints one JSON object: the template's text and where it was written (null: nowhere)."""
    assert cli.main(["campaign", "--template", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["written"] is None and '"damping.modal_damping_ratio"' in obj["template"]
    p = tmp_path / "plan.toml"
    assert cli.main(["campaign", str(p), "--template", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["written"] == str(p) and obj["template"] == p.read_text()


def test_binary_plan_is_refused_naming_the_file(capsys):
    assert cli.main(["campaign", sys.executable, "--out", "/nonexistent-unused"]) == 2
    err = capsys.readouterr().err
    assert sys.executable in err and len(err.strip().splitlines()) == 1, err


def test_ctrl_c_keeps_what_is_done_says_how_to_resume_and_the_rerun_finishes(tmp_path):
    plan = tmp_path / "plan.toml"
    plan.write_text(SLOW_PLAN, encoding="utf-8")
    out = tmp_path / "out"
    cmd = [sys.executable, "-c", LAUNCHER, "campaign", str(plan), "--out", str(out), "--workers", "1"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stderr=subprocess.PIPE, text=True)
    db = out / "campaign.sqlite"
    t0 = time.monotonic()
    try:
        while time.monotonic() - t0 < FIRST_RESULT_WAIT_S and proc.poll() is None:
            time.sleep(0.05)
            if _done(db) >= 1:
                break
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=FIRST_RESULT_WAIT_S)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert "run the same command again" in err, err
    kept = _done(db)
    assert 1 <= kept < SLOW_PLAN_TASKS
    done = subprocess.run([*cmd, "--json"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    s = json.loads(done.stdout)
    assert (s["reused"], s["computed"], s["done"]) == (kept, SLOW_PLAN_TASKS - kept, SLOW_PLAN_TASKS)
