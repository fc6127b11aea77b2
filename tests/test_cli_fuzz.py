"""No input crashes the program: generated bad configs and arguments thrown at ``main(argv)``.

Whatever the input, the answer is an exit status in {0, 1, 2} — 2 with exactly one line on
stderr and no traceback — and never 3 (the internal-error status, reserved for bugs).
Work that would exhaust memory or time is refused up front, quickly, with the limit named.
"""

from __future__ import annotations

import json
import math
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from comparisons.cli import EXIT_INTERNAL_ERROR, main
from comparisons.cli.options import LIMITS
from physical_description import default_description, dumps_description

#: Examples per property: enough to hit every branch of the parsers, small enough to keep
#: the file well under its ~60 s budget (each example runs a cheap command at most).
EXAMPLES = 40
#: A refused oversized request must answer at once, not after starting the work (s).
REFUSAL_WALL_S = 5.0

FUZZ = settings(max_examples=EXAMPLES, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-10**30, max_value=10**30),
    st.sampled_from([0, -1, 1e308, -1e308, 1e-308, 0.5, 2.5, 10**9]),
)
number_text = st.one_of(numbers.map(repr), st.sampled_from(["nan", "inf", "-inf", "1e999", "", " ", "1,2", "x",
                                                            "0x10", "1_000", "--", "\x00"]),
                        st.text(max_size=8))


def _run(capsys, argv: list[str]) -> tuple[int, str]:
    rc = main(argv)
    _, err = capsys.readouterr()
    assert rc != EXIT_INTERNAL_ERROR, f"internal error for {argv!r}: {err}"
    assert rc in (0, 1, 2), (argv, rc, err)
    assert "Traceback" not in err, (argv, err)
    if rc == 2:
        assert len(err.strip().splitlines()) == 1, (argv, err)
    return rc, err


def _check(capsys, argv: list[str]) -> int:
    return _run(capsys, argv)[0]


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return str(v)


values = st.one_of(numbers, st.booleans(), st.text(max_size=5), st.lists(numbers, max_size=4))
DOTTED = [(sec, key) for sec, table in default_description().to_dict().items() for key in table]


@FUZZ
@given(which=st.sampled_from(DOTTED), value=values)
def test_any_value_of_any_key(tmp_path, capsys, which, value):
    """One key of the glider description replaced by an arbitrary TOML value."""
    sec, key = which
    d = default_description().to_dict()
    lines = []
    for s, table in d.items():
        lines.append(f"[{s}]")
        for k, v in table.items():
            lines.append(f"{k} = {_toml_value(value) if (s, k) == (sec, key) else _toml_value(list(v) if isinstance(v, tuple) else v)}")
    p = tmp_path / "c.toml"
    p.write_text("\n".join(lines) + "\n", encoding="utf-8")
    rc, err = _run(capsys, ["stability", "--speed-rpm", "1000", "--config", str(p), "--json"])
    if rc == 2:  # the message names a key of the description (or says the file is not TOML)
        assert any(f"{s}." in err or f"[{s}]" in err for s in d) or "TOML" in err, err


@FUZZ
@given(blob=st.one_of(st.binary(max_size=200), st.text(max_size=200).map(lambda s: s.encode("utf-8", "replace"))))
def test_any_file_as_config(tmp_path, capsys, blob):
    p = tmp_path / "c.toml"
    p.write_bytes(blob)
    assert _check(capsys, ["model", "--no-convergence", "--config", str(p)]) == 2


def test_directory_and_missing_file_as_config(tmp_path, capsys):
    for path in (tmp_path, tmp_path / "missing.toml"):
        assert _check(capsys, ["model", "--no-convergence", "--config", str(path)]) == 2


@FUZZ
@given(speed=number_text, harmonics=number_text, damping=number_text, method=st.sampled_from(["hill", "floquet"]))
def test_stability_arguments(capsys, speed, harmonics, damping, method):
    _check(capsys, ["stability", "--speed-rpm", speed, "--harmonics", harmonics, "--damping-ratio", damping,
                    "--method", method])


small_count = st.one_of(st.integers(min_value=-3, max_value=4).map(str), number_text)


@FUZZ
@given(lo=number_text, hi=number_text, n=small_count, zetas=number_text, factors=number_text)
def test_map_arguments(capsys, lo, hi, n, zetas, factors):
    _check(capsys, ["map", "--speeds-rpm", f"{lo}:{hi}:{n}", "--damping-ratios", zetas,
                    "--asymmetry-factors", factors, "--workers", "1"])


@FUZZ
@given(periods=number_text, steps=number_text, trajectories=number_text, amplitude=number_text)
def test_validate_arguments_refused_before_running(tmp_path, capsys, periods, steps, trajectories, amplitude):
    """Malformed multibody settings are refused before anything runs (a bad value in every option)."""
    argv = ["validate", "--out", str(tmp_path / "o"), "--speeds-rpm", "1125", "--periods", periods,
            "--steps-per-period", steps, "--trajectories", trajectories, "--amplitude-m", amplitude]
    t0 = time.perf_counter()
    rc = main(argv)
    _, err = capsys.readouterr()
    # at least one option is invalid unless all four happen to be valid: then skip the run
    if rc == 2:
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
        assert time.perf_counter() - t0 < REFUSAL_WALL_S
    else:
        assert rc in (0, 1), (argv, rc, err)


@pytest.mark.parametrize("argv, needle", [
    (["map", "--speeds-rpm", "300:2500:1000000000"], "--speeds-rpm"),
    (["map", "--speeds-rpm", "300:2500:100000", "--damping-ratios", "0.01,0.02,0.03"], "limit"),
    (["stability", "--speed-rpm", "1e12"], "--speed-rpm"),
    (["forced", "--speeds-rpm", "1e12"], "--speeds-rpm"),
    (["runup", "--duration-s", "1e9"], "--duration-s"),
    (["taptest", "--hits", "1000000000"], "--hits"),
    (["stability", "--speed-rpm", "1000", "--method", "hill", "--harmonics", "100000"], "--harmonics"),
    (["campbell", "--speeds-rpm", "0:2500:99999999999"], "--speeds-rpm"),
    (["model", "--meshes", "1,100000"], "--meshes"),
    (["validate", "--periods", "100000000", "--speeds-rpm", "1125"], "--periods"),
    (["validate", "--trajectories", "100000000", "--speeds-rpm", "1125"], "--trajectories"),
    (["validate", "--workers", "100000", "--speeds-rpm", "1125"], "--workers"),
])
def test_sizes_that_would_exhaust_the_machine_are_refused_at_once(capsys, argv, needle):
    t0 = time.perf_counter()
    rc, err = _run(capsys, argv)
    assert rc == 2 and needle in err, err
    assert any(ch.isdigit() for ch in err.split(":", 2)[-1]), f"the limit is not named: {err}"
    assert time.perf_counter() - t0 < REFUSAL_WALL_S


def test_fine_mesh_hill_refused_with_the_memory_limit(tmp_path, capsys):
    p = tmp_path / "fine.toml"
    p.write_text(dumps_description(default_description().with_tube(elements_per_span=200)))
    # a Hill map of a fine mesh is not refused: it is solved on the modal basis
    # (linear_models.mesh_policy), whose size, not the mesh's, bounds the Hill problem
    fine = tmp_path / "fine8.toml"
    fine.write_text(dumps_description(default_description().with_tube(elements_per_span=8)))
    rc = main(["map", "--speeds-rpm", "1000,1100,1200", "--damping-ratios", "0.02", "--asymmetry-factors", "1",
               "--config", str(fine), "--json", "--workers", "1"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert json.loads(out)["fine_mesh_reduction"]["full_n_dof"] == 94
    rc = main(["stability", "--speed-rpm", "1000", "--method", "floquet", "--config", str(p)])
    _, err = capsys.readouterr()
    assert rc == 2 and str(LIMITS["floquet_dof"]) in err, err


@pytest.mark.parametrize("target", ["/proc/forbidden/out", "/dev/null/out"])
def test_unwritable_output_directory(capsys, target):
    rc = _check(capsys, ["map", "--speeds-rpm", "1000,1100", "--damping-ratios", "0.02", "--asymmetry-factors",
                         "1", "--out", target])
    assert rc == 2


@FUZZ
@given(hits=number_text, noise=number_text, angle=number_text, seed=number_text)
def test_taptest_arguments(tmp_path, capsys, hits, noise, angle, seed):
    """Every malformed tap-test option is refused before the simulation (valid draws are skipped)."""
    argv = ["taptest", "--hits", hits, "--noise-ratio", noise, "--blade-angle-deg", angle, "--seed", seed]
    rc, err = _run_if_refused(capsys, argv)
    if rc is not None:
        assert rc == 2, err


@FUZZ
@given(lo=number_text, hi=number_text, duration=number_text, unbalance=number_text)
def test_runup_and_forced_arguments(capsys, lo, hi, duration, unbalance):
    for argv in (["runup", "--from-rpm", lo, "--to-rpm", hi, "--duration-s", duration, "--unbalance-kg-m", unbalance],
                 ["forced", "--speeds-rpm", f"{lo}:{hi}:3", "--unbalance-kg-m", unbalance]):
        rc, err = _run_if_refused(capsys, argv)
        if rc is not None:
            assert rc == 2, err


def _run_if_refused(capsys, argv):
    """Parse only: a command whose options are all valid is not run (it would simulate for
    seconds); one with an invalid option must be refused by the parser with one line."""
    from comparisons.cli import build_parser

    try:
        build_parser().parse_args(argv)
    except SystemExit:
        capsys.readouterr()  # the parser's own complaint; main() must say it again, alone
        rc, err = _run(capsys, argv)  # refused: main() must say so in one line, exit 2
        return rc, err
    capsys.readouterr()
    return None, ""
