"""The validate report's forced-response section : built from a ``forced --mbs`` payload.

The payload is written by hand here (values chosen so the verdict is known: 0.5 % / 0.2 deg
agrees, 2 % disagrees, an unstable speed has no steady state), so the test checks the section
against the stated bounds, not against numbers the code produced.
"""

from __future__ import annotations

import json

from comparisons.report.html import render_html
from comparisons.report.validate_page import build_validation_report
from comparisons.harness.validate import _attach_forced


def _payload():
    lin = [[[1e-5, None, 2e-5]] * 2] * 1
    return {"schema": "rotorstab/2", "kind": "forced", "speeds_rpm": [600.0, 1299.0, 2200.0],
            "sensors": [{"name": "rotor_end", "x_m": 3.8}], "directions": ["horizontal", "vertical"],
            "unbalance_kg_m": 6.7e-5, "unstable": [False, True, False],
            "amplitude_m": lin, "phase_deg": [[[10.0, None, -170.0]] * 2],
            "mbs_amplitude_m": [[[1.005e-5, None, 2.04e-5]] * 2], "mbs_phase_deg": [[[10.2, None, -170.1]] * 2]}


def test_forced_section_marks_agreement_by_the_issue_bounds(tmp_path):
    (tmp_path / "forced.json").write_text(json.dumps(_payload()))
    results: dict = {}
    _attach_forced(results, tmp_path)
    sections = build_validation_report(results, {})
    (sec,) = [s for s in sections if s.title.startswith("Forced response")]
    (table,) = sec.tables
    verdicts = [r[-1] for r in table.rows]
    assert verdicts == ["agree", "agree", "unstable: no steady state", "unstable: no steady state",
                        "disagree", "disagree"], verdicts
    assert "Forced response" in render_html(sections)
