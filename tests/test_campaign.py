"""Campaigns: plans, the results database, and faults on local processes and a real Dask cluster.

References: unstable bands from the exact rotor-frame solution (independent of the Hill
map the campaign runs), the Dask-free local run for bit-for-bit payloads, and counts of
what was stored before a fault.
"""

from __future__ import annotations

import functools
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from comparisons.campaign.plan import PlanError, TEMPLATE, load_plan, plan_from_dict
from comparisons.campaign.summary import campaign_results, export_rows
from comparisons.campaign.runner import CampaignInterrupted, run_campaign
from comparisons.campaign.store import CampaignStore
from comparisons.campaign.tasks import MAP, MBS, execute_task
from comparisons.harness.executor import open_executor

ROOT = Path(__file__).resolve().parents[1]
#: The map refines band edges to 0.05 rpm (its DEFAULT_EDGE_TOL_RPM) and the exact
#: reference to 0.01 rpm; both brackets together stay below this (rpm).
EDGE_AGREEMENT_RPM = 0.1
#: Seconds a deliberately slow task sleeps, so that a client can be killed between tasks: the
#: three tasks after the first stored one give the test ~2.4 s to kill it (0.4 s, ~1.2 s,
#: was once missed under the suite's load; only the killed run sleeps, the rerun does not).
SLOW_TASK_S = 0.8
#: Upper bound on waiting for the first stored result of the killed client (s): generous
#: for a contended 2-core machine, where the first task also pays the imports.
FIRST_RESULT_WAIT_S = 60.0

# A coarse grid: the bands of the glider (1250-1360 rpm) lie inside, found by Brent from it.
COARSE_SPEEDS = "1000:1600:13"
GRID = {"damping.modal_damping_ratio": [0.01, 0.02], "rotor.inertia_asymmetry_kg_m2": [0.066, 0.132]}
#: Cheap multibody settings: 4 runs of 11 periods give the 40 snapshot pairs a 20-state fit needs.
CHEAP_MBS = {"periods": 11, "trajectories": 4, "steps_per_period": [100, 200]}


def _plan(grid=GRID, mbs_speeds="none", **run):
    return plan_from_dict({"grid": grid, "run": {"speeds_rpm": COARSE_SPEEDS, "mbs_speeds": mbs_speeds, **run}})


@pytest.fixture(scope="module")
def dask_address():
    """One real Dask cluster (2 worker processes behind nannies) for the module's tests."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        yield cluster.scheduler_address


# -- worker functions used to inject faults (top level: they travel by reference) --------
def kill_worker_once(spec: dict, marker: str) -> dict:
    """Kill the worker process the first time a map of a 2 % damped variant runs, then behave."""
    marker = Path(marker)
    if spec["kind"] == MAP and spec["description"]["damping"]["modal_damping_ratio"] == 0.02 and not marker.exists():
        marker.write_text(str(os.getpid()))
        os.kill(os.getpid(), signal.SIGKILL)
    return execute_task(spec)


def fail_one_variant(spec: dict) -> dict:
    if spec["description"]["rotor"]["inertia_asymmetry_kg_m2"] == 0.132 and spec["description"]["damping"][
            "modal_damping_ratio"] == 0.01:
        raise FloatingPointError("injected failure in variant (0.01, 0.132)")
    return execute_task(spec)


def slow_task(spec: dict) -> dict:
    time.sleep(SLOW_TASK_S)
    return execute_task(spec)


# -- plans ---------------------------------------------------------------------------------
def test_bad_key_or_value_names_variant_and_key_before_anything_runs(tmp_path):
    with pytest.raises(PlanError, match=r"variant 1.*damping\.modal_damping_ratio = 2\.0"):
        plan_from_dict({"grid": {"damping.modal_damping_ratio": [0.01, 2.0]}})
    with pytest.raises(PlanError, match=r"variant 0.*'tube\.stifness_factor_z'"):
        plan_from_dict({"grid": {"tube.stifness_factor_z": [1.0]}})
    with pytest.raises(PlanError, match=r"mbs_speeds = 'edges'"):
        plan_from_dict({"grid": GRID, "run": {"mbs_speeds": "edges"}})
    with pytest.raises(PlanError, match=r"exactly one of \[grid\] or \[samples\]"):
        plan_from_dict({"run": {}})
    assert not (tmp_path / "campaign.sqlite").exists()


def test_template_is_a_valid_grid_plan_and_samples_repeat_with_their_seed(tmp_path):
    p = tmp_path / "plan.toml"
    p.write_text(TEMPLATE, encoding="utf-8")
    plan = load_plan(p)
    assert plan.kind == "grid" and len(plan.variants) == 4
    assert {tuple(v.parameters.values()) for v in plan.variants} == {(z, j) for z in (0.01, 0.02) for j in (0.066, 0.132)}
    spec = {"n": 8, "seed": 3, "tube.stiffness_factor_z": {"low": 0.9, "high": 1.1},
            "tube.elements_per_span": {"low": 1, "high": 3}}
    a, b = (plan_from_dict({"samples": spec, "run": {}}) for _ in range(2))
    c = plan_from_dict({"samples": {**spec, "seed": 4}, "run": {}})
    assert [v.parameters for v in a.variants] == [v.parameters for v in b.variants]
    assert [v.parameters for v in a.variants] != [v.parameters for v in c.variants]
    assert all(0.9 <= v.parameters["tube.stiffness_factor_z"] <= 1.1 for v in a.variants)
    assert all(isinstance(v.parameters["tube.elements_per_span"], int) for v in a.variants)


# -- runs and faults -------------------------------------------------------------------------
def test_grid_bands_match_the_exact_solution_and_a_rerun_reuses_everything(tmp_path):
    from linear_models.rotating_frame import exact_unstable_bands

    plan = _plan()
    with CampaignStore(tmp_path) as st:
        with open_executor(None, workers=2) as ex:
            first = run_campaign(plan, st, ex)
        with open_executor(None, workers=1) as ex:
            again = run_campaign(plan, st, ex)
        res = campaign_results(plan, st, again)
        rows = export_rows(st)
    assert (first.done, first.computed, first.failed) == (4, 4, 0)
    assert (again.done, again.computed, again.reused) == (4, 0, 4)
    for v, entry in zip(plan.variants, res["variants"]):
        exact = exact_unstable_bands(v.description, 1000.0, 1600.0, step_rpm=2.0)
        assert len(entry["unstable_bands_rpm"]) == len(exact) == 1, (entry["parameters"], exact)
        for got, ref in zip(entry["unstable_bands_rpm"][0], exact[0]):
            assert abs(got - ref) < EDGE_AGREEMENT_RPM, (entry["parameters"], got, ref)
        assert set(entry) >= {"id", "parameters", "unstable_bands_rpm", "max_real_exponent_peak", "mbs"}
    assert len(rows) == 4 and {r["kind"] for r in rows} == {MAP}
    assert all(r["damping.modal_damping_ratio"] in (0.01, 0.02) for r in rows)


def test_a_changed_plan_computes_only_the_new_tasks(tmp_path):
    small = _plan(grid={"damping.modal_damping_ratio": [0.01, 0.02]})
    grown = _plan(grid={"damping.modal_damping_ratio": [0.02, 0.03, 0.01]})
    regridded = plan_from_dict({"grid": {"damping.modal_damping_ratio": [0.02]},
                                "run": {"speeds_rpm": "1000:1600:7", "mbs_speeds": "none"}})
    with CampaignStore(tmp_path) as st, open_executor(None, workers=1) as ex:
        run_campaign(small, st, ex)
        out = run_campaign(grown, st, ex)
        again = run_campaign(regridded, st, ex)  # another map grid: a different task
        rows = export_rows(st)
    assert (out.variants, out.reused, out.computed) == (3, 2, 1)
    assert (again.reused, again.computed) == (0, 1)
    assert len(rows) == 1  # the export follows the newest plan


def test_same_plan_gives_identical_payloads_on_local_processes_and_on_dask(tmp_path, dask_address):
    # one variant, a map and one multibody check inside its band (1299 rpm)
    plan = _plan(grid={"damping.modal_damping_ratio": [0.02]}, mbs_speeds=[1299.0], mbs=CHEAP_MBS)
    with CampaignStore(tmp_path / "local") as a, open_executor(None, workers=2) as ex:
        ra = run_campaign(plan, a, ex)
        texts_a = a.payload_texts()
        mbs = [t for t in a.tasks() if t.kind == MBS]
    with CampaignStore(tmp_path / "dask") as b, open_executor(dask_address) as ex:
        rb = run_campaign(plan, b, ex)
        texts_b = b.payload_texts()
    assert ra.done == rb.done == 2 and ra.failed == rb.failed == 0
    assert texts_a == texts_b
    assert len(mbs) == 1 and mbs[0].payload["verdict"] == "agree", mbs[0].payload.get("reasons")


def test_a_worker_killed_mid_task_is_rerun_by_dask_and_recorded_once(tmp_path, dask_address):
    marker = tmp_path / "killed"
    plan = _plan()
    with CampaignStore(tmp_path / "dask") as st, open_executor(dask_address) as ex:
        out = run_campaign(plan, st, ex, task_function=functools.partial(kill_worker_once, marker=str(marker)))
        tasks = list(st.tasks())
    assert marker.exists(), "no worker was killed: the fault was not injected"
    assert (out.done, out.failed, out.computed) == (4, 0, 4)
    assert len(tasks) == 4 and all(t.status == "done" and t.attempts == 1 for t in tasks)


def test_a_worker_killed_in_a_local_pool_fails_its_tasks_and_the_next_run_retries_them(tmp_path):
    plan = _plan()
    kill = functools.partial(kill_worker_once, marker=str(tmp_path / "killed"))
    with CampaignStore(tmp_path / "out") as st:
        with open_executor(None, workers=2) as ex:
            first = run_campaign(plan, st, ex, task_function=kill)
        assert first.failed >= 1 and first.done + first.failed == 4
        assert all("BrokenProcessPool" in t.error for t in st.tasks() if t.status == "failed")
        with open_executor(None, workers=1) as ex:
            again = run_campaign(plan, st, ex, task_function=kill)
        tasks = list(st.tasks())
    assert (again.reused, again.computed, again.done) == (first.done, first.failed, 4)
    assert all(t.status == "done" for t in tasks) and len(tasks) == 4


def test_a_failing_task_is_recorded_with_its_message_and_the_rest_completes(tmp_path, dask_address):
    plan = _plan()
    with CampaignStore(tmp_path) as st, open_executor(dask_address) as ex:
        out = run_campaign(plan, st, ex, task_function=fail_one_variant)
        failed = [t for t in st.tasks() if t.status == "failed"]
        res = campaign_results(plan, st, out)
    assert (out.done, out.failed) == (3, 1)
    assert len(failed) == 1 and failed[0].error.startswith("FloatingPointError: injected failure")
    assert sum(1 for v in res["variants"] if v["map_status"] == "done") == 3


def test_a_client_killed_mid_run_resumes_and_computes_only_the_rest(tmp_path):
    script = tmp_path / "client.py"
    script.write_text(textwrap.dedent(f"""
        import sys
        sys.path[:0] = [{str(ROOT)!r}, {str(Path(__file__).parent)!r}]
        from test_campaign import _plan, slow_task
        from comparisons.campaign.runner import run_campaign
        from comparisons.campaign.store import CampaignStore
        from comparisons.harness.executor import open_executor
        with CampaignStore({str(tmp_path / 'out')!r}) as st, open_executor(None, workers=1) as ex:
            run_campaign(_plan(), st, ex, task_function=slow_task)
    """), encoding="utf-8")
    proc = subprocess.Popen([sys.executable, str(script)], cwd=ROOT)
    db = tmp_path / "out" / "campaign.sqlite"
    t0 = time.monotonic()
    done_before = 0
    try:
        while done_before < 1 and time.monotonic() - t0 < FIRST_RESULT_WAIT_S and proc.poll() is None:
            time.sleep(0.05)
            if db.exists():
                with CampaignStore(tmp_path / "out") as st:
                    done_before = sum(1 for t in st.tasks() if t.status == "done")
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the client finished before it could be killed"
    with CampaignStore(tmp_path / "out") as st:
        done_before = sum(1 for t in st.tasks() if t.status == "done")
        assert 1 <= done_before < 4
        with open_executor(None, workers=1) as ex:
            out = run_campaign(_plan(), st, ex)
        tasks = list(st.tasks())
        runs = st.runs()
    assert (out.reused, out.computed, out.done) == (done_before, 4 - done_before, 4)
    assert len(tasks) == 4 and all(t.status == "done" and t.attempts == 1 for t in tasks)
    assert [r["status"] for r in runs] == ["running", "complete"]  # the killed run never closed


def test_ctrl_c_stops_submitting_keeps_what_is_done_and_a_rerun_finishes(tmp_path):
    plan = _plan()

    def interrupt_after_first(p):
        if p.done >= 1:
            raise KeyboardInterrupt

    with CampaignStore(tmp_path) as st:
        with open_executor(None, workers=1) as ex:
            with pytest.raises(CampaignInterrupted) as info:
                run_campaign(plan, st, ex, progress=interrupt_after_first)
        kept = info.value.outcome.done
        assert kept >= 1 and sum(1 for t in st.tasks() if t.status == "done") == kept
        assert st.runs()[-1]["status"] == "interrupted"
        with open_executor(None, workers=1) as ex:
            out = run_campaign(plan, st, ex)
    assert (out.reused, out.computed, out.done) == (kept, 4 - kept, 4)
    assert json.dumps(out.to_dict())  # the --json summary is JSON-able


# -- analysis --------------------------------------------------------------------------------
#: Closed-form Wilson bounds are evaluated to round-off; scipy's differ only in the last bits.
WILSON_RTOL = 1e-12


#: A perfect rank correlation is +-1 up to the round-off of scipy's Pearson-on-ranks.
RANK_CORRELATION_ATOL = 1e-12


def _synthetic(n_unstable: int, n: int) -> list[dict]:
    return [{"map_status": "done", "speeds_rpm": [1000.0, 1600.0], "parameters": {"x": float(i)},
             "unstable_bands_rpm": [[1290.0 - i, 1310.0 + i]] if i < n_unstable else [],
             "max_real_exponent_peak": -float(i)} for i in range(n)]


def _wilson(k: int, n: int, z: float) -> tuple[float, float]:
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def test_instability_probability_is_the_unstable_fraction_with_the_wilson_interval():
    from scipy.stats import norm

    from comparisons.campaign.summary import CONFIDENCE_LEVEL, instability_probability

    p = instability_probability(_synthetic(3, 8))
    z = float(norm.ppf(0.5 + CONFIDENCE_LEVEL / 2))
    sp = np.asarray(p["speeds_rpm"])
    for speed, k in ((1300.0, 3), (1289.5, 2), (1000.0, 0)):
        j = int(np.argmin(abs(sp - speed)))
        assert abs(sp[j] - speed) < 1.0
        assert p["probability"][j] == k / 8, (speed, p["probability"][j])
        np.testing.assert_allclose([p["low"][j], p["high"][j]], _wilson(k, 8, z), rtol=WILSON_RTOL, atol=1e-15,
                                   err_msg=f"Wilson interval at {speed} rpm, {k} of 8 unstable")


def test_sensitivity_of_monotone_trends_is_plus_or_minus_one():
    from comparisons.campaign.summary import sensitivities

    (row,) = sensitivities(_synthetic(5, 6), ["x"])
    # lower edge falls, upper edge rises, peak falls with x: rank correlations -1, +1, -1
    got = [row["band_lower_edge_rpm"], row["band_upper_edge_rpm"], row["max_real_exponent_peak"]]
    np.testing.assert_allclose(got, [-1.0, 1.0, -1.0], rtol=0, atol=RANK_CORRELATION_ATOL,
                               err_msg="rank correlations of monotone trends")
    (few,) = sensitivities(_synthetic(2, 6), ["x"])
    assert few["band_lower_edge_rpm"] is None  # two variants with a band: no correlation reported
