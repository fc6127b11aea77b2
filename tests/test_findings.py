"""Report findings built from computed facts; nothing about the paper for another tube.

References: crossing speeds from :func:`linear_models.campbell.critical_speeds`, the
Floquet payload at 1125/2500 rpm, and hand-made sweep points (their verdicts decide the
wording). The band origins themselves are tested in ``tests/test_band_origin.py``.
"""

import json
import re
import warnings

import numpy as np
import pytest

from comparisons.harness.findings import PAPER_BAND_RPM, build_findings, is_paper_glider
from comparisons.harness.mutations import flipped_gyroscopic
from linear_models.band_origin import band_origin
from linear_models.campbell import critical_speeds
from linear_models.floquet import floquet
from linear_models.rotor import glider_system
from linear_models.stability_map import stability_map
from physical_description import default_description, dumps_description, load_description

# Numbers in the sentences are printed to 0.1 rpm; the evidence carries them unrounded and
# must equal the independent crossing search to its brentq tolerance (two 1e-5 rpm searches).
CROSSING_AGREE_RPM = 1e-3
# Words and numbers that only a statement about the paper contains.
PAPER_MARKERS = re.compile(r"paper|Fig\.|1100|1125|1250|Bienert|Regnet", re.IGNORECASE)

GLIDER = default_description()
OTHER = GLIDER.with_tube(sleeve_positions_m=(0.0, 2.0, 3.0))  # band near 1455 rpm, not the paper's tube


def _stab_payload(desc, speed_rpm):
    """The Floquet facts validate passes at the paper's speeds (results["multipliers"])."""
    r = floquet(glider_system(desc, speed_rpm))
    return {"speed_rpm": speed_rpm, "max_multiplier_modulus": float(np.max(np.abs(r.multipliers))),
            "max_real_exponent": float(r.max_real_exponent)}


def _band(desc, lo, hi, builder=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        m = stability_map(desc, [desc.damping.modal_damping_ratio], [1.0], np.linspace(lo, hi, 17),
                          system_builder=builder)
    (band,) = m.unstable_bands_rpm[0][0]
    return [float(band[0]), float(band[1])]


def _points(bands, verdicts):
    """Sweep entries: for each band its centre and two inner points, plus two outside speeds."""
    speeds = [s for a, b in bands for s in (a + 0.1 * (b - a), 0.5 * (a + b), b - 0.1 * (b - a))] + [500.0, 2400.0]
    return [{"status": "ok", "verdict": v, "speed_rpm": s, "leading_delta_re_1_s": 2e-5}
            for s, v in zip(speeds, verdicts)]


def _inputs(desc, lo, hi, mlo, mhi):
    band = _band(desc, lo, hi)
    mband = _band(desc, mlo, mhi, builder=flipped_gyroscopic)
    muts = [{"name": "flipped_gyroscopic", "band_rpm": [mband], "n_speeds_flagged": 5},
            {"name": "no_delta_g", "band_rpm": [band], "n_speeds_flagged": 5}]
    return [band], muts


@pytest.fixture(scope="module")
def glider_case():
    bands, muts = _inputs(GLIDER, 1250.0, 1350.0, 1050.0, 1130.0)
    stab = (_stab_payload(GLIDER, 1125.0), _stab_payload(GLIDER, 2500.0))
    return bands, muts, stab


def test_glider_findings_rest_on_computed_numbers(glider_case):
    bands, muts, (s1125, s2500) = glider_case
    found = build_findings(GLIDER, bands, s1125, s2500, _points(bands, ["agree"] * 5), muts)
    by_topic = {t: [f for f in found if f.topic == t] for t in ("band", "confirmation", "mutation", "paper")}
    (band,) = by_topic["band"]
    ev = dict(band.evidence)
    fwd = critical_speeds(GLIDER, 1).first("forward", 0)
    assert ev["kind"] == "forward-critical" and ev["modes"] == [1] and ev["order"] == 1
    np.testing.assert_allclose(ev["crossing_rpm"], fwd, atol=CROSSING_AGREE_RPM,
                               err_msg="the band finding's crossing vs the Hermitian crossing pencil")
    assert f"{fwd:.1f} rpm" in band.text and "forward whirl of mode 1" in band.text
    assert "sum to twice" not in " ".join(f.text for f in found)  # the old, wrong hand-written claim
    (conf,) = by_topic["confirmation"]
    assert conf.text.startswith("The multibody model confirms") and "3 of 3 speeds inside" in conf.text
    # only the moved band is a mutation finding; it names the correct model's backward 1x speed
    (mut,) = by_topic["mutation"]
    bwd = critical_speeds(GLIDER, 1).first("backward", 0)
    assert "flipped_gyroscopic" in mut.text and f"backward 1x critical speed of mode 1 ({bwd:.1f} rpm)" in mut.text
    paper = " ".join(f.text for f in by_topic["paper"])
    assert f"{PAPER_BAND_RPM[0]:.0f}-{PAPER_BAND_RPM[1]:.0f} rpm" in paper
    assert f"{s1125['max_multiplier_modulus']:.6f}" in paper and "this model disagrees" in paper
    assert "hypothesis" in paper and "flipped_gyroscopic" in paper
    json.dumps([f.to_dict() for f in found])


def test_confirmation_wording_follows_the_verdicts(glider_case):
    bands, muts, (s1125, s2500) = glider_case
    o = band_origin(GLIDER, bands[0])
    pts = _points(bands, ["agree", "disagree", "agree", "agree", "agree"])
    found = build_findings(GLIDER, bands, s1125, s2500, pts, muts, origins=[o], mutation_band_origins={})
    (conf,) = [f for f in found if f.topic == "confirmation"]
    assert "does NOT confirm" in conf.text and f"{pts[1]['speed_rpm']:.1f}" in conf.text
    outside = [p for p in pts if not bands[0][0] <= p["speed_rpm"] <= bands[0][1]]
    found = build_findings(GLIDER, bands, s1125, s2500, outside, muts, origins=[o], mutation_band_origins={})
    (conf,) = [f for f in found if f.topic == "confirmation"]
    assert "cannot confirm" in conf.text


def test_nothing_about_the_paper_for_another_tube():
    assert not is_paper_glider(OTHER)
    bands, muts = _inputs(OTHER, 1400.0, 1500.0, 1150.0, 1250.0)
    stab = (_stab_payload(OTHER, 1125.0), _stab_payload(OTHER, 2500.0))
    found = build_findings(OTHER, bands, *stab, _points(bands, ["agree"] * 5), muts)
    assert {f.topic for f in found} == {"band", "confirmation", "mutation"}
    for f in found:
        assert not PAPER_MARKERS.search(f.text), f.text
        assert not any(k.startswith("paper") for k, _ in f.evidence)
    (band,) = [f for f in found if f.topic == "band"]
    assert f"{critical_speeds(OTHER, 1).first('forward', 0):.1f} rpm" in band.text


def test_paper_glider_is_recognised_by_value(tmp_path):
    p = tmp_path / "glider.toml"
    p.write_text(dumps_description(GLIDER), encoding="utf-8")
    assert is_paper_glider(GLIDER) and is_paper_glider(load_description(p))
    assert not is_paper_glider(GLIDER.with_damping_ratio(0.005))
    assert not is_paper_glider(GLIDER.with_asymmetry_factor(2.0))
