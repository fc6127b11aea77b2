"""The ``rotorstab`` command line.

``main(argv) -> int``. Exit status: 0 ok; 1 a check failed where asked (``--fail-on-unstable``,
``validate`` not confirmed, ``regress`` found a regression); 2 bad input (one line on stderr
naming the option or key and the value, no traceback); 3 an internal error — a bug, shown
as one line that says so, with the traceback written to a log file it names; 130
interrupted. ``--json`` prints exactly one JSON object on stdout; figures go to ``--out DIR``.

Each command group is a module of this package with a ``register(subparsers)`` function;
:data:`COMMAND_MODULES` lists them in the order ``--help`` shows them.
"""

from __future__ import annotations

import os

# One BLAS thread per process: the matrices are small and 2-core machines oversubscribe
# badly (measured up to 100x slower). Must be set before numpy is imported.
for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")
os.environ.setdefault("MPLBACKEND", "Agg")

import importlib  # noqa: E402
import re  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import traceback  # noqa: E402
import warnings  # noqa: E402
from typing import Sequence  # noqa: E402

from comparisons.cli.options import Parser, UsageError, parse_speeds  # noqa: E402
from physical_description import DescriptionError  # noqa: E402

__all__ = ["main", "build_parser", "UsageError", "parse_speeds", "COMMAND_MODULES", "EXIT_INTERNAL_ERROR",
           "INPUT_ERRORS"]

#: Command-group modules (``comparisons.cli.<name>``), each with ``register(subparsers)``.
COMMAND_MODULES = ("linear", "multibody", "campaign", "rig", "spin")

#: Exit status of an internal error (a bug in rotorstab, not the user's input).
EXIT_INTERNAL_ERROR = 3

def __getattr__(name: str):
    """``INPUT_ERRORS``: the classes of bad input, from :mod:`comparisons.cli.input_errors`.

    Imported on first use (its modules import scipy, matplotlib and exudyn), not with the CLI.
    """
    if name == "INPUT_ERRORS":
        from comparisons.cli.input_errors import INPUT_ERRORS

        return INPUT_ERRORS
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("rotorstab")
    except PackageNotFoundError:
        return "uninstalled (source tree)"


def build_parser() -> Parser:
    """The argument parser with every command group registered."""
    p = Parser(
        prog="rotorstab",
        description="Parametric stability of a tube with a two-blade rotor: linear periodic "
        "model (Floquet, Hill) validated against an Exudyn multibody model.",
    )
    p.add_argument("--version", action="version", version=f"rotorstab {_version()}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=Parser)
    for name in COMMAND_MODULES:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    for sp in sub.choices.values():
        g = sp.add_mutually_exclusive_group()
        g.add_argument("-q", "--quiet", action="store_true", help="no progress, no warnings, first output line only")
        g.add_argument("-v", "--verbose", action="store_true", help="every warning in full, with its source")
    return p


def _is_input_error(exc: BaseException) -> bool:
    """True for the typed bad-input errors and for file-system refusals (the message names the path)."""
    if isinstance(exc, (OSError, UsageError, DescriptionError)):  # the common ones, without the registry's imports
        return True
    from comparisons.cli.input_errors import INPUT_ERRORS

    return isinstance(exc, INPUT_ERRORS)


def _internal_error(command: str, exc: BaseException) -> int:
    """One line that says it is a bug, the traceback in a log file it names."""
    text = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    log = None
    try:
        fd, log = tempfile.mkstemp(prefix=f"rotorstab-{command}-", suffix=".log",
                                   dir=os.environ.get("ROTORSTAB_LOG_DIR") or None)
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(f"rotorstab {_version()} {command} {time.strftime('%Y-%m-%dT%H:%M:%S')}\n{text}")
    except OSError:
        log = None
    where = f"traceback in {log}" if log else "traceback follows"
    sys.stderr.write(f"rotorstab {command}: internal error (a bug in rotorstab, please report it): "
                     f"{type(exc).__name__}: {exc}; {where}\n")
    if log is None:
        sys.stderr.write(text)
    return EXIT_INTERNAL_ERROR


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; returns the exit status (never raises for bad input)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version (0) and one-line syntax errors (2)
        return int(exc.code or 0)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            rc = int(args.func(args))
        _summarise_warnings(args, caught)
        return rc
    except KeyboardInterrupt:
        out = getattr(args, "out", None)
        hint = {"validate": f"; finished speeds are kept in {out}/points, continue with --resume",
                "runup": f"; finished chunks are kept in {out}/runup_chunks, continue with --resume"}.get(
                    args.command, "") if out else ""
        sys.stderr.write(f"rotorstab {args.command}: interrupted{hint}\n")
        return 130
    except Exception as exc:  # noqa: BLE001 - sorted into bad input (exit 2) or a visible bug (exit 3)
        if _is_input_error(exc):
            sys.stderr.write(f"rotorstab {args.command}: error: {exc}\n")
            return 2
        return _internal_error(args.command, exc)


def _kind(w: warnings.WarningMessage) -> str:
    """Warnings of one kind differ only in their numbers (speeds, weights): fold those."""
    return f"{w.category.__name__}: " + re.sub(r"[-+]?\d[\d.eE+-]*", "#", str(w.message))


def _summarise_warnings(args, caught) -> None:
    """One stderr line per kind of warning with its count (``-v``: every one with its source)."""
    if getattr(args, "quiet", False) or not caught:
        return
    if getattr(args, "verbose", False):
        for w in caught:
            sys.stderr.write(f"rotorstab {args.command}: warning: {w.category.__name__}: {w.message} "
                             f"({w.filename}:{w.lineno})\n")
        return
    kinds: dict[str, list] = {}
    for w in caught:
        kinds.setdefault(_kind(w), []).append(w)
    for ws in kinds.values():
        n = len(ws)
        more = f" ({n} times; -v shows each)" if n > 1 else ""
        sys.stderr.write(f"rotorstab {args.command}: warning: {ws[0].message}{more}\n")
