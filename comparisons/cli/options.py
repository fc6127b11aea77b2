"""What every command shares: option parsing, input limits, loading, output.

Bad input never reaches the numerics unchecked: each value a user types is parsed here
into a number of the right kind inside stated limits, or a :class:`UsageError` naming the
option and the value is raised (the CLI prints it as one line, exit status 2). The limits
refuse work that would exhaust the machine's memory or run for hours, up front, with the
limit named, instead of starting it.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
from pathlib import Path
from typing import Any, Callable

import numpy as np

from physical_description import Description, default_description, load_description

from ..jsonio import finite_json, json_default
from ..schema import stamp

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


class UsageError(argparse.ArgumentTypeError, ValueError):
    """Bad command-line value (the message names the option and the value).

    An ``argparse.ArgumentTypeError`` too, so that argparse shows the message (with the reason
    and the limit) when an option's ``type=`` parser raises it, instead of "invalid value".
    """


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


#: Work and memory limits on what one command may be asked to do. Each is far above what
#: the glider needs and far below what exhausts a 24 GiB / 2-core machine.
LIMITS = {
    # speeds in one map or Campbell sweep (the default has 400; 1e5 is ~2 min of Hill)
    "speeds": 100_000,
    # points of a map (damping x factor x speed)
    "map_points": 200_000,
    # entries of the damping / asymmetry lists
    "list_entries": 1_000,
    # Hill truncation L: the glider converges at L = 2; the edge-weight test asks L <= 6
    "harmonics": 16,
    # dense Hill hyper-matrix, bytes (complex, plus LAPACK workspace ~3x)
    "hill_bytes": 4 * 2**30,
    # Floquet: DOF of the full model (4 elements/span = 46 DOF took 8.6 s per point;
    # the step count grows with the highest natural frequency, ~n^3 cost per step)
    "floquet_dof": 46,
    # multibody runs
    "periods": 2_000,
    "steps_per_period": 20_000,
    "trajectories": 256,
    "workers": 256,
    "modes": 10_000,
}


#: Highest speed any command accepts, rpm: 40x the paper's operating range. Far above it the
#: model (rigid rotor, no centrifugal stiffening, a T_P of 0.3 ms) describes nothing real.
MAX_SPEED_RPM = 100_000.0
#: The periodic model needs omega > 0; below 1 rpm its period exceeds half a minute and the
#: cost of one period's integration is unbounded (``linear_models.rotor`` refuses it too).
MIN_PERIODIC_SPEED_RPM = 1.0
SPEED_REASON = " rpm (the periodic model needs a rotating rotor; T_P = 30/rpm s)"


def _finite(text: str, option: str) -> float:
    try:
        v = float(text)
    except (TypeError, ValueError) as exc:
        raise UsageError(f"{option} = {text!r}: expected a number") from exc
    if not math.isfinite(v):
        raise UsageError(f"{option} = {text!r}: expected a finite number")
    return v


def finite_float(option: str) -> Callable[[str], float]:
    """argparse ``type=``: a finite float."""
    return lambda text: _finite(text, option)


def positive_float(option: str, *, allow_zero: bool = False, minimum: float | None = None,
                   reason: str = "", maximum: float | None = None) -> Callable[[str], float]:
    """argparse ``type=``: a finite float > 0 (or >= 0, or >= ``minimum`` with the ``reason``)."""

    def parse(text: str) -> float:
        v = _finite(text, option)
        if minimum is not None and v < minimum:
            raise UsageError(f"{option} = {text!r}: must be >= {minimum:g}{reason}")
        if maximum is not None and v > maximum:
            raise UsageError(f"{option} = {text!r}: must be <= {maximum:g}")
        if v < 0 or (v == 0 and not allow_zero):
            raise UsageError(f"{option} = {text!r}: must be {'>= 0' if allow_zero else '> 0'}")
        return v

    return parse


def count(option: str, low: int, high: int) -> Callable[[str], int]:
    """argparse ``type=``: a whole number in ``[low, high]`` (``high`` is a named limit)."""

    def parse(text: str) -> int:
        try:
            v = int(text, 10)
        except (TypeError, ValueError) as exc:
            raise UsageError(f"{option} = {text!r}: expected a whole number") from exc
        if not low <= v <= high:
            raise UsageError(f"{option} = {text!r}: must be in {low}..{high}")
        return v

    return parse


def parse_floats(text: str, option: str) -> list[float]:
    """Comma-separated finite numbers (at most ``LIMITS['list_entries']``)."""
    parts = [x for x in str(text).split(",") if x.strip()]
    if len(parts) > LIMITS["list_entries"]:
        raise UsageError(f"{option}: {len(parts)} entries, more than the limit {LIMITS['list_entries']}")
    vals = [_finite(x.strip(), option) for x in parts]
    if not vals:
        raise UsageError(f"{option} = {text!r}: expected comma-separated numbers")
    return vals


def parse_speeds(text: str, option: str = "--speeds-rpm") -> np.ndarray:
    """``LO:HI:N`` (N equally spaced, ends included) or a comma list, rpm."""
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise UsageError(f"{option} = {text!r}: expected LO:HI:N")
        lo, hi = _finite(parts[0], option), _finite(parts[1], option)
        n = count(option, 1, LIMITS["speeds"])(parts[2].strip())
        if hi < lo or (n == 1) != (hi == lo):
            raise UsageError(f"{option} = {text!r}: need LO < HI with N >= 2, or LO = HI with N = 1")
        sp = np.linspace(lo, hi, n)
    else:
        sp = np.array(parse_floats(text, option))
    if np.any(np.abs(sp) > MAX_SPEED_RPM):
        raise UsageError(f"{option} = {text!r}: speeds must be <= {MAX_SPEED_RPM:g} rpm")
    return sp


def positive_speeds(sp: np.ndarray, option: str, minimum_rpm: float = 0.0) -> np.ndarray:
    """Reject speeds <= ``minimum_rpm`` (the periodic model needs omega > 0)."""
    bad = sp[sp <= minimum_rpm] if minimum_rpm > 0 else sp[sp <= 0]
    if bad.size:
        need = f">= {minimum_rpm:g}" if minimum_rpm > 0 else "> 0"
        raise UsageError(f"{option}: speed {float(bad[0])!r} rpm must be {need}")
    return sp


def ascending_speeds(sp: np.ndarray, option: str) -> np.ndarray:
    """Reject a speed list that is not strictly increasing (a map and its bands need an ordered axis)."""
    bad = np.nonzero(np.diff(sp) <= 0)[0]
    if bad.size:
        i = int(bad[0])
        raise UsageError(f"{option}: speeds must be strictly increasing, got {float(sp[i])!r} then "
                         f"{float(sp[i + 1])!r} rpm")
    return sp


def check_hill_size(desc: Description, harmonics: int | None, option: str = "--harmonics") -> None:
    """Refuse a dense Hill problem that would not fit in ``LIMITS['hill_bytes']``.

    ``harmonics=None`` (chosen per point) is checked at the largest L the criterion may pick.
    """
    from linear_models.fem import build_dof_map
    from linear_models.hill import HARMONICS_LADDER

    if harmonics is None:
        harmonics = max(HARMONICS_LADDER)
    n = build_dof_map(desc).n_dof
    size = (2 * harmonics + 1) * 2 * n
    need = 3 * 16 * size * size
    if need > LIMITS["hill_bytes"]:
        raise UsageError(
            f"{option} = {harmonics} with tube.elements_per_span = {desc.tube.elements_per_span} ({n} DOF): "
            f"the Hill hyper-matrix of size {size} needs ~{need / 2**30:.1f} GiB, above the limit "
            f"{LIMITS['hill_bytes'] / 2**30:.0f} GiB; use fewer elements or a smaller L")


def check_floquet_size(desc: Description) -> None:
    """Refuse a full-model Floquet run on meshes where it would take hours."""
    from linear_models.fem import build_dof_map

    n = build_dof_map(desc).n_dof
    if n > LIMITS["floquet_dof"]:
        raise UsageError(
            f"--method floquet with tube.elements_per_span = {desc.tube.elements_per_span} ({n} DOF): above "
            f"the limit of {LIMITS['floquet_dof']} DOF for the full model (the step count grows with the highest "
            "natural frequency); use --method hill or --modes-per-plane")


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
    """``--workers`` and ``--scheduler`` (see :func:`comparisons.executor.open_executor`)."""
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
    from ..report import save_figures as _save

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
