"""What every command shares: option parsing, loading, output.

The input limits and value checks live in :mod:`comparisons.results.limits` (campaign plans
use them too) and are re-exported here for the command modules.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
from pathlib import Path
from typing import Any


from physical_description import Description, default_description, load_description

from comparisons.results.jsonio import finite_json, json_default
from comparisons.results.limits import (
    LIMITS,
    MAX_SPEED_RPM,
    MIN_PERIODIC_SPEED_RPM,
    SPEED_REASON,
    UsageError,
    ascending_speeds,
    check_floquet_size,
    check_hill_size,
    count,
    finite_float,
    parse_floats,
    parse_speeds,
    positive_float,
    positive_speeds,
)
from comparisons.results.schema import stamp

__all__ = [
    "UsageError",
    "Parser",
    "LIMITS",
    "MIN_PERIODIC_SPEED_RPM",
    "SPEED_REASON",
    "add_common",
    "add_speed_option",
    "add_executor_options",
    "MAX_SPEED_RPM",
    "count",
    "finite_float",
    "positive_float",
    "parse_floats",
    "parse_speeds",
    "positive_speeds",
    "ascending_speeds",
    "load",
    "emit",
    "save_figures",
    "progress",
    "writable_dir",
    "check_hill_size",
    "check_floquet_size",
]


class HelpFormatter(argparse.HelpFormatter):
    """Shows each option's default (when it has a meaningful one) after its help text."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if (action.default not in (None, False, argparse.SUPPRESS) and "%(default)" not in text
                and action.option_strings and action.nargs != 0):
            text += " (default: %(default)s)"
        return text


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (no usage dump), exit status 2."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str):  # noqa: D401 - argparse's hook
        # "argument --x: --x = 'v': reason" (our parsers name the option themselves) -> "--x = 'v': reason"
        m = re.match(r"argument ([^:]+): (.*)$", message, re.S)
        if m and any(m.group(2).startswith(o) for o in m.group(1).split("/")):
            message = m.group(2)
        sys.stderr.write(f"{self.prog}: error: {message} (see '{self.prog} --help')\n")
        raise SystemExit(2)


def add_common(sp: argparse.ArgumentParser, *, config: bool = True, out: str | None = "figures",
               out_default: str | None = None) -> None:
    """``--config``, ``--json`` and (if ``out``) ``--out DIR`` with a help text saying what is written."""
    if config:
        sp.add_argument("--config", metavar="PATH", default=None,
                        help="TOML description (default: the embedded glider)")
    sp.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    if out:
        sp.add_argument("--out", metavar="DIR", default=out_default, help=f"write {out} to DIR")


def add_executor_options(sp: argparse.ArgumentParser) -> None:
    """``--workers`` and ``--scheduler`` (see :func:`comparisons.harness.executor.open_executor`)."""
    sp.add_argument("--workers", type=count("--workers", 1, LIMITS["workers"]), default=2,
                    help="worker processes (1: in this process)")
    sp.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="run on Dask: 'local' (a LocalCluster started for the run) or tcp://HOST:8786 "
                         "(an existing cluster); default: local processes")


def add_speed_option(sp: argparse.ArgumentParser) -> None:
    """``--speed-rpm`` (required), at least ``MIN_PERIODIC_SPEED_RPM``."""
    sp.add_argument("--speed-rpm", type=positive_float("--speed-rpm", minimum=MIN_PERIODIC_SPEED_RPM,
                                                       reason=SPEED_REASON, maximum=MAX_SPEED_RPM),
                    required=True, help="rotor speed, rpm")


def load(args: argparse.Namespace) -> Description:
    """The description named by ``--config`` (default: the embedded glider)."""
    path = getattr(args, "config", None)
    return load_description(path) if path else default_description()


def writable_dir(path: str | Path, option: str = "--out") -> Path:
    """Create ``path`` if needed and prove it writable now, before any long computation."""
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
        probe = p / f".rotorstab-write-test-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise UsageError(f"{option} = {str(p)!r}: cannot write there ({exc.strerror or exc})") from exc
    return p


def emit(args: argparse.Namespace, payload: dict, text: str, kind: str | None = None) -> None:
    """One JSON object (``--json``, stamped with the results schema and ``kind``, default the
    command's name) or the text, on stdout."""
    if getattr(args, "json", False):
        obj = stamp(payload, kind or args.command)
        sys.stdout.write(json.dumps(finite_json(obj), allow_nan=False, default=json_default) + "\n")
    elif not getattr(args, "quiet", False) or not text:
        sys.stdout.write(text.rstrip("\n") + "\n")
    else:
        sys.stdout.write(text.splitlines()[0] + "\n")


def save_figures(args: argparse.Namespace, figures: dict) -> list[Path]:
    """Save figures under ``--out DIR/figures`` (nothing without ``--out``)."""
    if not getattr(args, "out", None):
        return []
    from comparisons.report.html import save_figures as _save

    return _save(figures, writable_dir(args.out) / "figures")


def progress(label: str, args: argparse.Namespace | None = None):
    """A progress callback ``cb(done, total)`` on a terminal (or ``ROTORSTAB_PROGRESS=1``), else None.

    ``--quiet`` silences it.
    """
    if args is not None and getattr(args, "quiet", False):
        return None
    if not sys.stderr.isatty() and os.environ.get("ROTORSTAB_PROGRESS") != "1":
        return None

    def cb(done: int, total: int) -> None:
        width = 30
        k = int(width * done / max(total, 1))
        sys.stderr.write(f"\r{label} [{'#' * k}{'.' * (width - k)}] {done}/{total}")
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return cb
