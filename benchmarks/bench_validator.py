"""The validator validated: false alarms and missed mutations of ``validate``'s verdict over a campaign.

Run:  python benchmarks/bench_validator.py [--plan docs/validator_plan.toml] [--out DIR] [--workers 2]

Runs ``rotorstab campaign PLAN --out DIR`` (this tree, one BLAS thread per process; an existing
DIR is resumed, so a second invocation only re-reads it), then judges from the campaign's store:

* **false alarms** -- every variant is a consistent pair of models (the multibody model of
  the same description), so every multibody check must have the verdict ``agree``; any
  ``disagree`` or ``not resolved`` is a false alarm (a ``failed`` check is counted apart);
* **mutations** -- each mutated linear model of ``comparisons.harness.mutations`` is judged
  against the identified exponents of every check of the variant, exactly as ``validate``
  judges its mutations (:func:`comparisons.harness.validation.compare` with the stored mode
  shapes and error estimates); where its unstable bands differ from the variant's own on the
  map grid (an edge moved by more than ``comparisons.harness.findings.MOVED_BAND_RPM``, or a
  band more or less), it must be rejected (``disagree``) at one speed at least; a miss is
  counted. Mutations whose bands do not differ are reported too (rejected or not). A mutated
  model whose Floquet monodromy overflows (a wildly unstable mutation of a lightly damped
  design: :class:`~comparisons.harness.validation.PredictionError`) is rejected at that speed.

Printed: the counts, the variants with a false alarm or a miss, and the cost (wall and CPU
of the campaign, per variant and per multibody check).
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

DEFAULT_PLAN = ROOT / "docs" / "validator_plan.toml"


def _children_cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_campaign(plan: Path, out: Path, workers: int) -> tuple[float, float, int]:
    """(wall s, CPU s, exit status) of ``rotorstab campaign PLAN --out OUT``."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "MKL_NUM_THREADS": "1"}
    c, t = _children_cpu_s(), time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "comparisons", "campaign", str(plan), "--out", str(out),
                        "--workers", str(workers), "-q"], cwd=ROOT, env=env, check=False)
    return time.perf_counter() - t, _children_cpu_s() - c, p.returncode


def _bands_differ(a: list, b: list, moved_rpm: float) -> bool:
    if len(a) != len(b):
        return True
    return any(abs(x[0] - y[0]) > moved_rpm or abs(x[1] - y[1]) > moved_rpm for x, y in zip(sorted(a), sorted(b)))


def judge_variant(desc_dict: dict, map_speeds: list, own_bands: list, checks: list, harmonics) -> dict:
    """Mutations of one variant: per mutation, whether its bands differ and whether it was rejected.

    ``checks`` : the stored multibody payloads (``validate_speed`` entries) with status ok.
    """
    import numpy as np

    from physical_description import description_from_dict
    from linear_models.stability_map import stability_map

    from comparisons.harness.findings import MOVED_BAND_RPM
    from comparisons.harness.mutations import MUTATIONS
    from comparisons.harness.validation import PredictionError, Tolerances, compare, predict
    from comparisons.results.verdict_words import DISAGREE

    desc = description_from_dict(desc_dict, source="validator variant")
    tol = Tolerances()
    out = {}
    for name, builder in MUTATIONS.items():
        m = stability_map(desc, [desc.damping.modal_damping_ratio], [1.0], map_speeds, method="hill",
                          harmonics=harmonics, system_builder=builder)
        bands = [list(map(float, b)) for b in m.unstable_bands_rpm[0][0]]
        rejected_at = []
        for e in checks:
            try:
                pred = predict(desc, e["speed_rpm"], harmonics=harmonics, system_builder=builder)
            except PredictionError:  # the mutated model's monodromy is not finite: it is rejected there
                rejected_at.append(e["speed_rpm"])
                continue
            ident = np.array([complex(*z) for z in e["identified"]["exponents_1_s"]])
            modes = e["identified"]["modes"]
            modes = np.array([[complex(*z) for z in col] for col in modes]).T if modes else None
            est = np.array([np.inf if x is None else x for x in e["identified"]["error_estimates"]], dtype=float)
            mest = e["identified"].get("mode_error_estimates")
            mest = None if mest is None else np.array([np.inf if x is None else x for x in mest], dtype=float)
            if compare(pred, ident, tol, modes, est, mest).verdict == DISAGREE:
                rejected_at.append(e["speed_rpm"])
        out[name] = {"band_differs": _bands_differ(bands, own_bands, MOVED_BAND_RPM), "bands_rpm": bands,
                     "rejected_at_rpm": rejected_at}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plan", type=Path, default=DEFAULT_PLAN)
    ap.add_argument("--out", type=Path, default=Path("validator-out"))
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)

    from comparisons.campaign.plan import load_plan
    from comparisons.campaign.store import CampaignStore
    from comparisons.campaign.tasks import MAP, MBS
    from comparisons.results.verdict_words import AGREE

    wall, cpu, rc = run_campaign(args.plan, args.out, args.workers)
    plan = load_plan(args.plan)
    with CampaignStore(args.out) as store:
        by_variant = {v.id: list(store.tasks(v.id)) for v in plan.variants}
    n_checks = n_failed = 0
    alarms, jobs = [], []
    for v in plan.variants:
        tasks = by_variant[v.id]
        maps = [t for t in tasks if t.kind == MAP and t.status == "done"]
        checks = [t for t in tasks if t.kind == MBS]
        n_checks += len(checks)
        n_failed += sum(1 for t in checks if t.status != "done" or (t.payload or {}).get("status") != "ok")
        ok = [t.payload for t in checks if t.status == "done" and (t.payload or {}).get("status") == "ok"]
        alarms += [(v.index, dict(v.parameters), e["speed_rpm"], e["verdict"], e.get("reasons"))
                   for e in ok if e["verdict"] != AGREE]
        if maps:
            jobs.append((v, maps[0].payload["speeds_rpm"], maps[0].payload["unstable_bands_rpm"], ok))
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as ex:
        futs = [ex.submit(judge_variant, v.description.to_dict(), sp, bands, ok, plan.run.harmonics)
                for v, sp, bands, ok in jobs]
        judged = [(v, f.result()) for (v, *_), f in zip(jobs, futs)]
    judge_wall = time.perf_counter() - t0
    should = rejected = missed = extra = 0
    misses = []
    for v, res in judged:
        for name, r in res.items():
            if r["band_differs"]:
                should += 1
                if r["rejected_at_rpm"]:
                    rejected += 1
                else:
                    missed += 1
                    misses.append((v.index, name, dict(v.parameters), r["bands_rpm"]))
            elif r["rejected_at_rpm"]:
                extra += 1
    n_var = len(plan.variants)
    print(f"plan {args.plan} -> {args.out} (campaign exit {rc})")
    print(f"{'quantity':44s} {'value':>12s}")
    for label, val in (("variants", n_var), ("multibody checks", n_checks), ("checks failed (not judged)", n_failed),
                       ("false alarms (disagree / not resolved)", len(alarms)),
                       ("mutations whose band differs", should), ("  rejected", rejected), ("  missed", missed),
                       ("mutations with the same band, rejected anyway", extra),
                       ("campaign wall [s]", f"{wall:.1f}"), ("campaign CPU [s]", f"{cpu:.1f}"),
                       ("campaign CPU per variant [s]", f"{cpu / max(n_var, 1):.2f}"),
                       ("campaign CPU per multibody check [s]", f"{cpu / max(n_checks, 1):.2f}"),
                       ("mutation judging wall [s]", f"{judge_wall:.1f}")):
        print(f"{label:44s} {val!s:>12s}")
    for a in alarms:
        print("false alarm:", a)
    for m in misses:
        print("missed mutation:", m)
    return 0 if not alarms and not missed and not n_failed else 1


if __name__ == "__main__":
    raise SystemExit(main())
