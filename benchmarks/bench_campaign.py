"""Campaign throughput: the same plan on local processes and on a 2-worker Dask cluster.

    python benchmarks/bench_campaign.py            # 8 variants, linear map + multibody at the band edges
    python benchmarks/bench_campaign.py --quick    # coarse map, cheap multibody settings (a smoke run)

Measured in the same run, so the ratios are meaningful on a loaded machine:

1. the campaign end to end (fresh store each) on ``--scheduler processes`` and on a Dask
   ``LocalCluster`` (2 single-threaded worker processes); wall time, tasks, wall per task,
   and whether the payloads agree bit for bit;
2. the executor's own overhead per task: 400 no-op tasks through each backend;
3. the client's cost of recording one result (one SQLite transaction, WAL, fsync);
4. on paper: a 1,000-variant study on 64 workers, from the measured per-task costs
   (``seconds`` of every stored task), the Dask overhead per task and the recording cost.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from comparisons.campaign.plan import plan_from_dict  # noqa: E402
from comparisons.campaign.runner import run_campaign  # noqa: E402
from comparisons.campaign.store import CampaignStore  # noqa: E402
from comparisons.campaign.tasks import MAP, MBS  # noqa: E402
from comparisons.harness.executor import open_executor  # noqa: E402

#: No-op tasks used to measure the executor's per-task overhead.
N_NOOP = 400
#: Results recorded to measure the client's per-result transaction cost.
N_RECORDS = 200
#: The projected study.
PROJECTED_VARIANTS, PROJECTED_WORKERS = 1000, 64


def _noop(x: int) -> int:
    return x


def plan(quick: bool):
    run = {"speeds_rpm": "1000:1600:25" if quick else "300:2500:400", "mbs_speeds": "band-edges"}
    if quick:
        run["mbs"] = {"periods": 11, "trajectories": 4, "steps_per_period": [100, 200]}
    return plan_from_dict({"grid": {"damping.modal_damping_ratio": [0.01, 0.02],
                                    "rotor.inertia_asymmetry_kg_m2": [0.033, 0.066, 0.099, 0.132]}, "run": run})


def campaign(p, scheduler: str, directory: Path) -> dict:
    shutil.rmtree(directory, ignore_errors=True)
    t0 = time.perf_counter()
    with CampaignStore(directory) as st, open_executor(scheduler, workers=2) as ex:
        t_open = time.perf_counter() - t0
        out = run_campaign(p, st, ex, scheduler=scheduler)
        wall = time.perf_counter() - t0
        tasks = list(st.tasks())
        texts = st.payload_texts()
    return {"wall_s": wall, "startup_s": t_open, "outcome": out, "texts": texts,
            "map_s": [t.seconds for t in tasks if t.kind == MAP and t.seconds],
            "mbs_s": [t.seconds for t in tasks if t.kind == MBS and t.seconds]}


def overhead(scheduler: str) -> float:
    """Seconds per no-op task, pool already started (submit all, wait all)."""
    with open_executor(scheduler, workers=2) as ex:
        [f.result() for f in [ex.submit(_noop, i) for i in range(20)]]  # warm up
        t0 = time.perf_counter()
        [f.result() for f in [ex.submit(_noop, i) for i in range(N_NOOP)]]
        return (time.perf_counter() - t0) / N_NOOP


def record_cost(p) -> float:
    from comparisons.campaign.tasks import map_task, software_versions

    d = Path(tempfile.mkdtemp(prefix="bench-store-"))
    try:
        with CampaignStore(d) as st:
            st.add_plan(p)
            v = p.variants[0]
            specs = [map_task(v, p.run, {**software_versions(), "bench": str(i)}) for i in range(N_RECORDS)]
            payload = {"max_real_exponent": [0.1] * 400, "status": "ok"}
            t0 = time.perf_counter()
            for s in specs:
                st.record(s, "done", payload=payload, seconds=1.0, worker="bench")
            return (time.perf_counter() - t0) / N_RECORDS
    finally:
        shutil.rmtree(d, ignore_errors=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    p = plan(args.quick)
    root = Path(tempfile.mkdtemp(prefix="bench-campaign-"))
    try:
        local = campaign(p, "processes", root / "processes")
        dask = campaign(p, "local", root / "dask")
    finally:
        shutil.rmtree(root, ignore_errors=True)
    ov = {"processes": overhead("processes"), "local": overhead("local")}
    rec = record_cost(p)
    n = local["outcome"].tasks
    print(f"campaign: {len(p.variants)} variants, {n} tasks ({len(local['map_s'])} maps, {len(local['mbs_s'])} "
          f"multibody checks), 2 workers{' (--quick settings)' if args.quick else ''}\n")
    print("| backend | wall [s] | start-up [s] | wall/task [s] | vs processes | failed |")
    print("|---|---|---|---|---|---|")
    for name, r in (("local processes (spawn)", local), ("Dask LocalCluster, 2 workers", dask)):
        o = r["outcome"]
        print(f"| {name} | {r['wall_s']:.1f} | {r['startup_s']:.1f} | {r['wall_s'] / max(o.tasks, 1):.2f} | "
              f"{r['wall_s'] / local['wall_s']:.2f}x | {o.failed} |")
    same = local["texts"] == dask["texts"]
    print(f"\npayloads identical bit for bit on both backends: {same} ({len(local['texts'])} tasks)\n")
    t_map = statistics.mean(local["map_s"] + dask["map_s"])
    t_mbs = statistics.mean(local["mbs_s"] + dask["mbs_s"]) if local["mbs_s"] else 0.0
    m = len(local["mbs_s"]) / len(p.variants)
    print("| per-task cost | value |")
    print("|---|---|")
    print(f"| linear map per variant (mean task seconds) | {t_map:.2f} s |")
    print(f"| multibody check per speed (mean task seconds) | {t_mbs:.2f} s |")
    print(f"| multibody checks per variant | {m:.2f} |")
    print(f"| executor overhead per task, local processes | {1e3 * ov['processes']:.2f} ms |")
    print(f"| executor overhead per task, Dask (2 workers) | {1e3 * ov['local']:.2f} ms |")
    print(f"| client: record one result (SQLite WAL, fsync) | {1e3 * rec:.2f} ms |")
    tasks = PROJECTED_VARIANTS * (1 + m)
    cpu = PROJECTED_VARIANTS * (t_map + m * t_mbs)
    serial = tasks * (ov["local"] + rec)  # scheduler and client handle results one at a time
    critical = t_map + t_mbs  # a variant's checks wait for its map
    wall = max(cpu / PROJECTED_WORKERS, serial) + critical
    print(f"\nprojected: {PROJECTED_VARIANTS} variants = {tasks:.0f} tasks, {cpu / 3600:.2f} CPU-hours; "
          f"on {PROJECTED_WORKERS} workers ~ {wall / 60:.1f} min wall (compute {cpu / PROJECTED_WORKERS / 60:.1f} "
          f"min, scheduler + recording {serial:.1f} s in total, critical path {critical:.1f} s); on 2 workers "
          f"~ {cpu / 2 / 3600:.1f} h")


if __name__ == "__main__":
    main()
