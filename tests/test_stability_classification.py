"""The one stability rule (linear_models.stability): closed-form boundary cases, and Floquet
and Hill giving the same word on the paper's Figure 6 grid.

References are independent of the code under test: constructed multipliers whose growth
per period is known exactly, damped oscillators whose exponent is -c/2 in closed form, and
the agreement of two different methods (monodromy integration vs Hill's hyper-eigenvalues).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from linear_models.floquet import floquet, floquet_many
from linear_models.hill import hill, hill_many
from linear_models.periodic import PeriodicSystem
from linear_models.rotor import glider_system
from linear_models.stability import (
    MARGINAL_TOL,
    Stability,
    StabilityError,
    classify,
    growth_per_period,
    unstable_margin,
)
from physical_description import default_description

# Constructed points sit this fraction of MARGINAL_TOL inside / outside the band edge:
# far above the round-off of ln|mu| near |mu| = 1 (~eps absolute = 2e-10 MARGINAL_TOL),
# far below the band itself.
BOUNDARY_REL = 1e-6
# ln(exp(g)) for g ~ 1e-6 carries the absolute round-off of |mu| ~ 1: a few eps.
LOG_ROUNDOFF_ATOL = 1e-15
# Damped-oscillator points sit 10 % of MARGINAL_TOL from the edge: the Floquet multipliers
# carry ~1e-10 absolute error (tol 1e-11) = 1e-4 MARGINAL_TOL, Hill is exact here (constant system).
SYSTEM_BOUNDARY_REL = 0.1
# Periods covering the glider (T_P = 0.012 s at 2500 rpm, 0.1 s at 300 rpm) and Mathieu (pi).
PERIODS_S = (0.012, 0.1, math.pi)
# The paper's Figure 6 grid (Sec. 5): D = 0.5, 2, 5 %, f_dJ = 0.1, 0.5, 1, 2, 300..2500 rpm in
# 400 steps. Every 8th speed keeps the file well under 60 s (the full grid was checked once:
# 4800 points, min |g| = 4.8e-4, no disagreement, max |g_Floquet - g_Hill| = 5e-13).
PAPER_DAMPING_RATIOS = (0.005, 0.02, 0.05)
PAPER_ASYMMETRY_FACTORS = (0.1, 0.5, 1.0, 2.0)
PAPER_SPEEDS_RPM = np.linspace(300.0, 2500.0, 400)
SPEED_SUBSAMPLE = 8
# The map's Hill truncation (stability_map default, paper L = 2).
HILL_HARMONICS = 2


@pytest.mark.parametrize("period_s", PERIODS_S)
def test_rule_on_constructed_multipliers_at_the_band_edges(period_s):
    """|mu| = exp(g) for g just inside / outside +-MARGINAL_TOL: the words follow ln|mu| exactly."""
    cases = {
        (1.0 + BOUNDARY_REL) * MARGINAL_TOL: Stability.UNSTABLE,
        (1.0 - BOUNDARY_REL) * MARGINAL_TOL: Stability.MARGINAL,
        0.0: Stability.MARGINAL,
        -(1.0 - BOUNDARY_REL) * MARGINAL_TOL: Stability.MARGINAL,
        -(1.0 + BOUNDARY_REL) * MARGINAL_TOL: Stability.STABLE,
    }
    for g, word in cases.items():
        mu = np.exp(g) * np.exp(0.7j)  # a complex multiplier of modulus e^g
        max_re = float(np.log(mu).real) / period_s  # Floquet's exponent ln(mu) / T
        assert classify(max_re, period_s) is word, (g, period_s)
        assert (unstable_margin(max_re, period_s) > 0) == (word is Stability.UNSTABLE)
        assert math.isclose(growth_per_period(max_re, period_s), g, rel_tol=0.0, abs_tol=LOG_ROUNDOFF_ATOL)


def test_rule_is_on_growth_per_period_not_on_the_exponent():
    """The same Re lambda = 5e-5 1/s is marginal over 0.012 s (g = 6e-7) and unstable over 0.1 s (g = 5e-6)."""
    assert classify(5e-5, 0.012) is Stability.MARGINAL
    assert classify(5e-5, 0.1) is Stability.UNSTABLE


def _oscillator(c: float) -> PeriodicSystem:
    """y'' + c y' + y = 0 with period pi (Omega = 2): exponents -c/2 +- i sqrt(1 - c^2/4)."""
    return PeriodicSystem(2.0, {0: np.eye(1)}, {0: [[c]]}, {0: [[1.0]]})


@pytest.mark.parametrize(
    "g_over_tol, word",
    [
        (1.0 + SYSTEM_BOUNDARY_REL, Stability.UNSTABLE),
        (1.0 - SYSTEM_BOUNDARY_REL, Stability.MARGINAL),
        (-(1.0 - SYSTEM_BOUNDARY_REL), Stability.MARGINAL),
        (-(1.0 + SYSTEM_BOUNDARY_REL), Stability.STABLE),
    ],
)
def test_floquet_and_hill_on_damped_oscillators_at_the_edge(g_over_tol, word):
    """Closed form g = -c/2 * pi; both methods return the word of the closed form."""
    c = -2.0 * g_over_tol * MARGINAL_TOL / math.pi
    s = _oscillator(c)
    fl = floquet(s)
    hl = hill(s, harmonics=HILL_HARMONICS)
    assert fl.stability is word, (g_over_tol, fl.max_real_exponent * fl.period_s)
    assert classify(hl.max_real_exponent, hl.period_s) is word, (g_over_tol, hl.max_real_exponent)


def test_no_verdict_on_a_failed_computation():
    with pytest.raises(StabilityError, match="max_real_exponent = nan"):
        classify(float("nan"), 0.1)
    for bad in (0.0, -0.1, float("inf"), float("nan")):
        with pytest.raises(StabilityError, match="period_s"):
            classify(-1.0, bad)
    assert classify(float("inf"), 0.1) is Stability.UNSTABLE  # an overflowed solution grows
    assert classify(float("-inf"), 0.1) is Stability.STABLE  # a zero multiplier (dead-beat)


def test_vectorised_margin_is_the_rule_point_by_point():
    """unstable_margin on arrays (a map's values at their T_P) is > 0 exactly where classify says unstable."""
    periods = np.array(PERIODS_S)
    g = np.array([(1.0 + BOUNDARY_REL) * MARGINAL_TOL, (1.0 - BOUNDARY_REL) * MARGINAL_TOL,
                  -(1.0 + BOUNDARY_REL) * MARGINAL_TOL])
    max_re = g[:, None] / periods[None, :]
    margin = unstable_margin(max_re, periods)
    assert margin.shape == (3, len(PERIODS_S))
    words = [[classify(max_re[i, j], periods[j]) for j in range(len(PERIODS_S))] for i in range(3)]
    assert ((margin > 0) == np.array([[w is Stability.UNSTABLE for w in row] for row in words])).all()
    assert [row[0] for row in words] == [Stability.UNSTABLE, Stability.MARGINAL, Stability.STABLE]
    # element by element the same arithmetic as the scalar rule
    assert margin[1, 2] == unstable_margin(float(max_re[1, 2]), float(periods[2]))


def test_vectorised_margin_gives_no_verdict_on_a_failed_point():
    with pytest.raises(StabilityError, match="no verdict on NaN"):
        unstable_margin(np.array([-1.0, float("nan")]), 0.1)
    with pytest.raises(StabilityError, match="period_s"):
        unstable_margin(np.array([-1.0, -1.0]), np.array([0.1, 0.0]))
    with pytest.raises(StabilityError, match="vectorised"):
        classify(np.array([-1.0, 1.0]), 0.1)


def test_words_are_the_strings():
    assert [s.value for s in Stability] == ["stable", "marginal", "unstable"]
    assert Stability.MARGINAL == "marginal" and str(Stability.UNSTABLE) == "unstable"
    assert json.dumps({"stability": Stability.STABLE}) == '{"stability": "stable"}'
    assert Stability.UNSTABLE.is_unstable and not Stability.MARGINAL.is_unstable


def _words(systems):
    fl = floquet_many(systems)
    hl = hill_many(systems, harmonics=HILL_HARMONICS, diagnostics=False)
    return [r.stability for r in fl], [classify(r.max_real_exponent, r.period_s) for r in hl], fl


# The paper's lightest damping (0.5 %) holds the band and runs by default; the two heavier
# ratios are the same comparison further from the stability boundary (4.5 s each), kept slow.
@pytest.mark.parametrize("damping_ratio", [
    pytest.param(z, marks=() if z == min(PAPER_DAMPING_RATIOS) else pytest.mark.slow) for z in PAPER_DAMPING_RATIOS])
def test_floquet_and_hill_agree_on_the_paper_grid(damping_ratio):
    d0 = default_description().with_damping_ratio(damping_ratio)
    speeds = PAPER_SPEEDS_RPM[::SPEED_SUBSAMPLE]
    for f_dj in PAPER_ASYMMETRY_FACTORS:
        d = d0.with_asymmetry_factor(f_dj)
        wf, wh, fl = _words([glider_system(d, s) for s in speeds])
        bad = [(float(s), a.value, b.value) for s, a, b in zip(speeds, wf, wh) if a is not b]
        assert not bad, f"D = {damping_ratio}, f_dJ = {f_dj}: Floquet vs Hill words differ at {bad}"
        # the damped glider is never marginal on this grid: each verdict is a real decision
        assert Stability.MARGINAL not in wf, f"D = {damping_ratio}, f_dJ = {f_dj}"
    # the grid is not vacuous: the band near 1300 rpm is found at D = 0.5 % (paper Fig. 6)
    if damping_ratio == 0.005:
        assert Stability.UNSTABLE in wf and Stability.STABLE in wf


def test_floquet_and_hill_agree_on_an_undamped_tube():
    """Without damping the stable speeds are marginal (|mu| = 1): the case two rules split on."""
    d = default_description().with_damping_ratio(0.0)
    speeds = PAPER_SPEEDS_RPM[::4 * SPEED_SUBSAMPLE]
    wf, wh, _ = _words([glider_system(d, s) for s in speeds])
    assert wf == wh, list(zip(speeds.tolist(), wf, wh))
    assert Stability.STABLE not in wf and Stability.MARGINAL in wf
