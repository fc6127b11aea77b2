"""How the command line treats bugs, warnings, help and version (not what the commands compute)."""

from __future__ import annotations

import warnings

import pytest

import comparisons.cli.linear as linear_cli
from comparisons.cli import EXIT_INTERNAL_ERROR, build_parser, main


def test_a_bug_is_not_reported_as_bad_input(monkeypatch, tmp_path, capsys):
    """A plain ValueError from inside the code is a bug: exit 3, one line saying so, traceback in a log."""

    def broken(args):
        raise ValueError("some internal inconsistency")

    monkeypatch.setenv("ROTORSTAB_LOG_DIR", str(tmp_path))
    monkeypatch.setattr(linear_cli, "cmd_model", broken)
    # the parser binds the function at build time, so rebuild through main()
    rc = main(["model", "--no-convergence"])
    _, err = capsys.readouterr()
    assert rc == EXIT_INTERNAL_ERROR, err
    assert "internal error" in err and "please report" in err and len(err.strip().splitlines()) == 1, err
    (log,) = tmp_path.glob("rotorstab-model-*.log")
    text = log.read_text()
    assert "Traceback" in text and "some internal inconsistency" in text and "broken" in text


def test_typed_input_error_from_the_numerics_is_exit_2(capsys):
    rc = main(["campbell", "--speeds-rpm", "0:2500:11", "--n-modes", "999"])
    _, err = capsys.readouterr()
    assert rc == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err


def test_warnings_one_line_per_kind_with_count(monkeypatch, capsys):
    def noisy(args):
        for w in (0.11, 0.12, 0.13):
            warnings.warn(f"edge weight {w} at 1300.5 rpm: increase harmonics", RuntimeWarning)
        warnings.warn("mode 4 not converged", UserWarning)
        return 0

    monkeypatch.setattr(linear_cli, "cmd_model", noisy)
    assert main(["model"]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2, err
    assert "3 times" in err[0] and "increase harmonics" in err[0], err
    assert main(["model", "--quiet"]) == 0
    assert capsys.readouterr().err == ""
    assert main(["model", "-v"]) == 0
    assert len(capsys.readouterr().err.strip().splitlines()) == 4


def test_version_and_help(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.startswith("rotorstab ")
    assert main(["map", "--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())  # help text is wrapped to the terminal
    assert "(default: 300:2500:400)" in out and "(default: hill)" in out


def test_every_option_has_help():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.choices and isinstance(a.choices, dict))
    missing = [f"{name} {opt.option_strings or opt.dest}" for name, sp in sub.choices.items()
               for opt in sp._actions if not opt.help]
    assert not missing, missing


@pytest.mark.parametrize("argv", [["map", "--nonsense"], ["nosuchcommand"], ["stability"]])
def test_syntax_errors_are_one_line(capsys, argv):
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize("speeds, named", [("500,400", "500.0 then 400.0"), ("2:2:2", "'2:2:2'"),
                                           ("600,600", "600.0 then 600.0")])
def test_map_speeds_that_are_not_increasing_are_bad_input(capsys, speeds, named):
    """Found by the fuzz test: a repeated or descending speed list reached the map as an internal error."""
    rc = main(["map", "--speeds-rpm", speeds, "--damping-ratios", "0.02", "--asymmetry-factors", "1",
               "--workers", "1"])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1, err
    assert "--speeds-rpm" in err and named in err, err
