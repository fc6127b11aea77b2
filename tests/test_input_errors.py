"""The command line's registry of bad-input errors: complete, made of real classes, exit 2.

``comparisons.cli.input_errors.INPUT_ERRORS`` holds the classes themselves (importing this file
imports them: a renamed class fails here). Every typed error the packages define is either in
it or in ``NOT_INPUT_ERRORS`` with its reason (found by reading the sources, so a new error
class must be sorted before it is used). Each registered class raised by a command gives exit
2 and one line; a typed error a command raises on a user's bad input, made by that input
through the command, is one of them; an error that is not the user's gives exit 3.
"""

from __future__ import annotations

import ast
import importlib
import json
from pathlib import Path

import pytest

import comparisons.cli as cli
from comparisons.cli.input_errors import INPUT_ERRORS, NOT_INPUT_ERRORS

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("physical_description", "linear_models", "mbs_models", "comparisons")


def _defined_error_classes() -> dict[str, type]:
    """Every module-level ``class ...Error`` of the packages, imported from its module."""
    found: dict[str, type] = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            tree = ast.parse(path.read_text(encoding="utf-8"))
            names = [n.name for n in tree.body if isinstance(n, ast.ClassDef) and n.name.endswith("Error")]
            if not names:
                continue
            rel = path.relative_to(ROOT).with_suffix("")
            module = ".".join(rel.parts[:-1] if rel.name == "__init__" else rel.parts)
            mod = importlib.import_module(module)
            for name in names:
                assert name not in found, f"two classes named {name}: {found[name].__module__} and {module}"
                found[name] = getattr(mod, name)
    return found


DEFINED = _defined_error_classes()


def test_every_typed_error_is_sorted_into_input_or_not():
    registered = {c.__name__ for c in INPUT_ERRORS}
    assert not registered & set(NOT_INPUT_ERRORS), "an error cannot be both the user's and not"
    unsorted = set(DEFINED) - registered - set(NOT_INPUT_ERRORS)
    assert not unsorted, f"typed errors in neither INPUT_ERRORS nor NOT_INPUT_ERRORS: {sorted(unsorted)}"
    stale = set(NOT_INPUT_ERRORS) - set(DEFINED)
    assert not stale, f"NOT_INPUT_ERRORS names classes no module defines: {sorted(stale)}"
    for cls in INPUT_ERRORS:  # the registry holds the defining module's class, not a copy or alias
        assert DEFINED[cls.__name__] is cls, cls
        assert issubclass(cls, Exception), cls


def _raising(exc: BaseException):
    def cmd(args):
        raise exc
    return cmd


@pytest.mark.parametrize("cls", INPUT_ERRORS, ids=lambda c: c.__name__)
def test_each_registered_error_from_a_command_is_exit_2_one_line(cls, monkeypatch, capsys):
    message = f"--option = 'value': planted {cls.__name__}"
    monkeypatch.setattr("comparisons.cli.linear.cmd_model", _raising(cls(message)))
    assert cli.main(["model"]) == 2
    err = capsys.readouterr().err
    assert err == f"rotorstab model: error: {message}\n", err


@pytest.mark.parametrize("exc", [TypeError("planted bug"), *(DEFINED[n]("planted") for n in sorted(NOT_INPUT_ERRORS))],
                         ids=lambda e: type(e).__name__)
def test_an_error_that_is_not_the_users_is_exit_3_with_a_log(exc, monkeypatch, capsys, tmp_path):
    monkeypatch.setenv("ROTORSTAB_LOG_DIR", str(tmp_path))
    monkeypatch.setattr("comparisons.cli.linear.cmd_model", _raising(exc))
    assert cli.main(["model"]) == cli.EXIT_INTERNAL_ERROR
    err = capsys.readouterr().err
    assert "internal error" in err and type(exc).__name__ in err
    (log,) = tmp_path.glob("rotorstab-model-*.log")
    assert "Traceback" in log.read_text(encoding="utf-8")


def _bad_inputs(tmp: Path) -> list[tuple[list[str], str]]:
    """(argv, the option or file the message must name) of real bad input, each a typed error."""
    bad_toml = tmp / "bad.toml"
    bad_toml.write_text("[tube]\nlength_m = -1\n", encoding="utf-8")
    plan = tmp / "plan.toml"
    plan.write_text('[grid]\n"tube.no_such_key" = [1.0]\n[run]\nspeeds_rpm = "300:2500:5"\n', encoding="utf-8")
    not_uff = tmp / "not.uff"
    not_uff.write_text("this is not a universal file\n", encoding="utf-8")
    results = tmp / "res"
    results.mkdir()
    (results / "results.json").write_text(json.dumps({"schema": "rotorstab/2", "kind": "validate"}), encoding="utf-8")
    return [
        (["model", "--config", str(bad_toml)], "bad.toml"),
        (["campaign", str(plan), "--out", str(tmp / "camp")], "tube.no_such_key"),
        (["taptest", "--measured", str(not_uff)], "not.uff"),
        (["report", str(results)], "results.json"),
        (["calibrate", "--parameter", "stiffness_factor_z", "--target-hz", "1e4", "-o", str(tmp / "c.toml")],
         "target"),
        (["campaign-export", str(tmp / "nothing_here"), "--csv", str(tmp / "x.csv")], "nothing_here"),
    ]


def test_typed_errors_made_by_real_bad_input_are_registered_and_exit_2(tmp_path, monkeypatch, capsys):
    seen: list[type] = []
    original = cli._is_input_error

    def recording(exc):
        seen.append(type(exc))
        return original(exc)

    monkeypatch.setattr(cli, "_is_input_error", recording)
    for argv, needle in _bad_inputs(tmp_path):
        seen.clear()
        rc = cli.main(argv)
        err = capsys.readouterr().err
        assert rc == 2, (argv, err)
        assert len(err.strip().splitlines()) == 1 and needle in err and "Traceback" not in err, (argv, err)
        assert seen and (issubclass(seen[0], INPUT_ERRORS) or issubclass(seen[0], OSError)), (argv, seen)
