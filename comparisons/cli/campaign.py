"""Campaign commands: ``campaign`` (run or resume a plan) and ``campaign-export`` (flatten the store)."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from comparisons.cli.options import LIMITS, UsageError, add_common, count, emit, writable_dir

#: Width of the terminal progress bar (characters).
BAR_WIDTH = 30


def _progress_bar(args: argparse.Namespace):
    """``cb(CampaignProgress)`` drawing done / failed / running and an ETA on a terminal, else None."""
    if getattr(args, "quiet", False):
        return None
    if not sys.stderr.isatty() and os.environ.get("ROTORSTAB_PROGRESS") != "1":
        return None

    def cb(p) -> None:
        finished = p.done + p.failed
        k = int(BAR_WIDTH * finished / max(p.total, 1))
        ran = finished - p.reused
        eta = p.elapsed_s / ran * (p.total - finished) if ran > 0 else None
        sys.stderr.write(f"\rcampaign [{'#' * k}{'.' * (BAR_WIDTH - k)}] {p.done}/{p.total} done, {p.failed} failed, "
                         f"{p.running} running" + (f", ETA {eta:.0f} s " if eta is not None else " "))
        sys.stderr.flush()

    return cb


def _write_template(args: argparse.Namespace) -> int:
    from comparisons.campaign.plan import TEMPLATE

    if args.plan is None:
        # --json: one object like every command (the text goes into it), not raw TOML on stdout
        emit(args, {"template": TEMPLATE, "written": None}, TEMPLATE)
        return 0
    p = Path(args.plan)
    if p.exists():
        raise UsageError(f"PLAN = {str(p)!r}: exists; --template does not overwrite (remove it or pick another name)")
    p.write_text(TEMPLATE, encoding="utf-8")
    emit(args, {"template": TEMPLATE, "written": str(p)}, f"wrote {p}")
    return 0


def _summary_text(summary: dict, page: Path) -> str:
    lines = [f"campaign: {summary['variants']} variants, {summary['tasks']} tasks: {summary['done']} done, "
             f"{summary['failed']} failed ({summary['computed']} computed, {summary['reused']} reused)",
             f"store: {summary['store']}", f"report: {page}"]
    if summary["failed"]:
        lines.append("failed tasks are listed in the report; re-run the same command to retry them")
    return "\n".join(lines)


def cmd_campaign(args: argparse.Namespace) -> int:
    """Run or resume a plan; exit 0 every task done, 1 some failed, 130 interrupted."""
    if args.template:
        return _write_template(args)
    if args.plan is None:
        raise UsageError("PLAN: give a plan TOML file (rotorstab campaign --template writes an example)")
    from comparisons.campaign.plan import load_plan
    from comparisons.campaign.summary import campaign_results
    from comparisons.campaign.runner import CampaignInterrupted, run_campaign
    from comparisons.campaign.store import STORE_NAME, CampaignStore
    from comparisons.campaign.page import write_campaign_outputs
    from comparisons.harness.executor import open_executor

    plan = load_plan(args.plan)  # every variant is validated before anything runs
    out = writable_dir(args.out)
    if args.resume and not (out / STORE_NAME).exists():
        raise UsageError(f"--resume with --out = {str(out)!r}: no {STORE_NAME} there, nothing to resume")
    bar = _progress_bar(args)
    with CampaignStore(out) as store:
        try:
            with open_executor(args.scheduler, args.workers) as ex:
                outcome = run_campaign(plan, store, ex, scheduler=args.scheduler or "processes", progress=bar)
        except CampaignInterrupted as exc:
            o = exc.outcome
            sys.stderr.write(f"\nrotorstab campaign: interrupted; {o.done} of {o.tasks} tasks are stored in "
                             f"{o.store}; run the same command again (or add --resume) to continue\n")
            return 130
        finally:
            if bar is not None:
                sys.stderr.write("\n")
        results = campaign_results(plan, store, outcome)
    page = write_campaign_outputs(results, out)
    summary = outcome.to_dict()
    emit(args, summary, _summary_text(summary, page))
    return 0 if outcome.failed == 0 else 1


def cmd_campaign_export(args: argparse.Namespace) -> int:
    """Flatten DIR/campaign.sqlite into one CSV or Parquet table."""
    from comparisons.campaign.export import export_table
    from comparisons.campaign.store import STORE_NAME, CampaignStore

    d = Path(args.dir)
    if not (d / STORE_NAME).exists():
        raise UsageError(f"DIR = {str(d)!r}: no {STORE_NAME} there (run 'rotorstab campaign PLAN --out DIR' first)")
    target, fmt = (args.parquet, "parquet") if args.parquet else (args.csv, "csv")
    with CampaignStore(d) as store:
        n = export_table(store, target, fmt=fmt)
    emit(args, {"rows": n, "file": str(target), "format": fmt}, f"wrote {n} rows to {target}")
    return 0


def register(sub) -> None:
    """Add ``campaign`` and ``campaign-export`` to the ``rotorstab`` sub-parsers."""
    s = sub.add_parser("campaign", help="validate many design variants (grid or samples) on processes or Dask",
                       description="Run a campaign plan: every variant's linear stability map and its multibody "
                                   "checks, results in DIR/campaign.sqlite (re-running resumes), report.html, "
                                   "results.json and figures in DIR.")
    s.add_argument("plan", metavar="PLAN", nargs="?", default=None, help="campaign plan TOML (see --template)")
    add_common(s, config=False, out="campaign.sqlite, report.html, results.json and figures/",
               out_default="campaign-out")
    s.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="'processes' (default: local processes), 'local' (a Dask LocalCluster for this run) or "
                        "a Dask scheduler address tcp://HOST:8786")
    s.add_argument("--workers", type=count("--workers", 1, LIMITS["workers"]), default=2,
                   help="worker processes for 'processes' and 'local' (1: in this process)")
    s.add_argument("--resume", action="store_true",
                   help="continue the campaign stored in DIR (re-running does the same; this insists it exists)")
    s.add_argument("--template", action="store_true",
                   help="write a commented example plan to PLAN (or stdout) and exit")
    s.set_defaults(func=cmd_campaign)

    s = sub.add_parser("campaign-export", help="flatten DIR/campaign.sqlite into one CSV (or Parquet) table",
                       description="One row per task of the newest plan in DIR/campaign.sqlite: variant "
                                   "parameters, status, timings and the key numbers.")
    s.add_argument("dir", metavar="DIR", help="directory written by 'rotorstab campaign'")
    g = s.add_mutually_exclusive_group(required=True)
    g.add_argument("--csv", metavar="FILE", help="write CSV")
    g.add_argument("--parquet", metavar="FILE", help="write Parquet (needs pyarrow)")
    add_common(s, config=False, out=None)
    s.set_defaults(func=cmd_campaign_export)
