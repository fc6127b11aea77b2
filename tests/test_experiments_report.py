"""The validate report's forced-response section: built from a ``forced --mbs`` payload.

The payload is written by hand here (values chosen so the verdict is known: 0.5 % / 0.2 deg
agrees, 2 % disagrees, an unstable speed has no steady state), so the test checks the section
against the stated bounds, not against numbers the code produced.
"""

from __future__ import annotations

import json

import numpy as np

from comparisons.harness.verdicts import judge_forced
from comparisons.results.jsonio import finite_json
from comparisons.report.html import render_html
from comparisons.report.validate_page import forced_section
from comparisons.results.validate_results import ForcedRecord

# The hand errors (5e-3, 2e-2, 0.2 deg, -0.1 deg) computed from decimal inputs carry the
# round-off of one division or subtraction of numbers ~1e-5 / ~170: ~1e-13 relative at most.
HAND_RTOL = 1e-9


def _payload():
    lin = [[[1e-5, None, 2e-5]] * 2] * 1
    p = {"schema": "rotorstab/2", "kind": "forced", "speeds_rpm": [600.0, 1299.0, 2200.0],
         "sensors": [{"name": "rotor_end", "x_m": 3.8}], "directions": ["horizontal", "vertical"],
         "unbalance_kg_m": 6.7e-5, "unstable": [False, True, False],
         "amplitude_m": lin, "phase_deg": [[[10.0, None, -170.0]] * 2],
         "mbs_amplitude_m": [[[1.005e-5, None, 2.04e-5]] * 2], "mbs_phase_deg": [[[10.2, None, -170.1]] * 2]}
    # the harness's comparison of these hand values, as run_forced writes it
    grid = {k: np.array(p[k], dtype=float) for k in ("amplitude_m", "phase_deg", "mbs_amplitude_m", "mbs_phase_deg")}
    judged = judge_forced(grid["amplitude_m"], grid["phase_deg"], grid["mbs_amplitude_m"], grid["mbs_phase_deg"])
    p.update({"amplitude_rel_error": finite_json(judged.relative_error),
              "phase_error_deg": finite_json(judged.phase_error_deg),
              "mbs_verdict": judged.verdict.tolist(), "tolerances": judged.tolerances()})
    return p


def test_hand_payload_carries_the_harness_verdicts_of_the_stated_bounds():
    """0.5 % / 0.2 deg agrees, 2 % (phase 0.1 deg) disagrees, the unstable speed has no steady state."""
    p = _payload()
    assert p["mbs_verdict"] == [[["agree", "no steady state", "disagree"]] * 2]
    assert p["tolerances"] == {"amplitude_rtol": 0.01, "phase_deg": 1.0}
    np.testing.assert_allclose(np.array(p["amplitude_rel_error"][0][0], dtype=float), [5e-3, np.nan, 2e-2],
                               rtol=HAND_RTOL, err_msg="relative amplitude errors of the hand values")
    np.testing.assert_allclose(np.array(p["phase_error_deg"][0][0], dtype=float), [0.2, np.nan, -0.1],
                               rtol=HAND_RTOL, err_msg="phase errors of the hand values, deg")


def test_forced_section_shows_the_harness_verdicts():
    sec = forced_section(ForcedRecord.from_dict(json.loads(json.dumps(_payload()))))  # as stored in forced.json
    (table,) = sec.tables
    verdicts = [r[-1] for r in table.rows]
    assert verdicts == ["agree", "agree", "no steady state", "no steady state", "disagree", "disagree"], verdicts
    assert "Forced response" in render_html([sec])


def test_a_forced_file_written_before_the_stored_verdicts_is_judged_and_shown(tmp_path):
    """``rotorstab report DIR`` on a ``forced.json`` without ``mbs_verdict`` / ``tolerances``
    (as ``forced --mbs`` wrote them before the harness stored its verdicts): the section is
    shown, with the harness's verdicts of the stated bounds, not left out."""
    import lzma
    from pathlib import Path

    from comparisons.cli import main
    from comparisons.harness.verdicts import with_forced_verdicts

    data = Path(__file__).parent / "data"
    current = json.loads((data / "forced_mbs_600_1299rpm.json").read_text(encoding="utf-8"))
    old = {k: v for k, v in current.items() if k not in ("mbs_verdict", "tolerances")}
    assert with_forced_verdicts(old)["mbs_verdict"] == current["mbs_verdict"]
    assert with_forced_verdicts(current) is current  # a file with its verdicts is read as written
    (tmp_path / "results.json").write_bytes(lzma.open(data / "validate_quick_1125_1299rpm.results.json.xz").read())
    (tmp_path / "forced.json").write_text(json.dumps(old), encoding="utf-8")
    assert main(["report", str(tmp_path), "-q"]) == 0
    page = (tmp_path / "report.html").read_text(encoding="utf-8")
    assert "Forced response: multibody vs harmonic balance" in page
    section = page.rsplit("Forced response: multibody vs harmonic balance", 1)[1].split("<h2", 1)[0]  # past the TOC
    stored = [v for per_sensor in current["mbs_verdict"] for per_dir in per_sensor for v in per_dir]
    for word in set(stored):
        assert section.count(f">{word}</td>") == stored.count(word), (word, stored)
