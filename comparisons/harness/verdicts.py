"""Every agree / disagree / stable / unstable decision of the harness, next to the one stability rule.

The stability words come from :func:`linear_models.stability.classify` (growth per period
g = max Re rho * T_P against ``MARGINAL_TOL``) on both sides of a comparison; what is judged
here is whether two sides *agree*, with named tolerances:

* :func:`judge_leading_exponent` -- the linear model's leading exponent against the one
  identified from multibody runs (``validate``'s points, the beam-element check).
* :func:`judge_forced` -- the multibody steady 1x unbalance response against the harmonic
  balance (``rotorstab forced --mbs``), one verdict per sensor, direction and speed.

The report (:mod:`comparisons.report`) shows these verdicts; it decides nothing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from linear_models.stability import Stability, classify

from comparisons.results.jsonio import finite_json
from comparisons.results.verdict_words import AGREE, DISAGREE, NO_STEADY_STATE

__all__ = [
    "StabilityJudgement",
    "judge_leading_exponent",
    "FORCED_AMPLITUDE_RTOL",
    "FORCED_PHASE_TOL_DEG",
    "ForcedComparison",
    "forced_errors",
    "judge_forced",
    "with_forced_verdicts",
]


@dataclass(frozen=True)
class StabilityJudgement:
    """Leading-exponent agreement and the two stability verdicts at one speed.

    Attributes
    ----------
    predicted_stable : the linear verdict (:func:`~linear_models.stability.classify` at the
        speed's T_P, "stable" meaning not unstable), or None when the predicted leading Re rho
        is within the identification's sign resolution of zero (not compared).
    identified_stable : the same rule on the identified leading Re rho (False when the
        identification gave no number: a failed identification is never reported stable).
    predicted, identified : the words themselves (None where that side's exponent is NaN).
    reasons : why the two sides disagree (empty: they agree).
    """

    predicted_stable: bool | None
    identified_stable: bool
    predicted: Stability | None
    identified: Stability | None
    reasons: tuple[str, ...]


def judge_leading_exponent(predicted_1_s: float, identified_1_s: float, *, period_s: float, tolerance_1_s: float,
                           sign_resolution_1_s: float) -> StabilityJudgement:
    """The harness's one verdict on the leading exponent (a NaN difference never agrees).

    Parameters
    ----------
    predicted_1_s, identified_1_s : leading Re rho of the linear model and of the
        identification, 1/s (``identified_1_s`` may be NaN: no identified partner).
    period_s : T_P of the speed, s: both stability words are
        :func:`linear_models.stability.classify` at this period.
    tolerance_1_s : largest accepted |identified - predicted|, 1/s.
    sign_resolution_1_s : the identification's sign resolution, 1/s. An identified
        exponent is only known to this much (the accepted leading-exponent error), so a
        *predicted* leading Re rho within it of zero cannot be told stable or unstable by
        the identification: its verdict is not compared (``predicted_stable`` None); the
        exponents themselves still are, with ``tolerance_1_s``.

    A NaN ``predicted_1_s`` (a model the linear side could not solve) is a disagreement
    with that reason, so a sweep of mutated models records it and goes on.

    Raises
    ------
    linear_models.stability.StabilityError
        If ``period_s`` is not > 0 (a caller's bug, not a numerical outcome).
    """
    reasons = []
    delta = identified_1_s - predicted_1_s
    if not abs(delta) <= tolerance_1_s:
        reasons.append(f"leading exponent differs by {delta:+.3e} 1/s (> {tolerance_1_s:g})")
    if math.isnan(predicted_1_s):
        # a linear model without a number (a mutated model Floquet could not solve): nothing
        # to agree with, reported as a disagreement with its reason, never as a crash of the job
        identified = None if math.isnan(identified_1_s) else classify(identified_1_s, period_s)
        return StabilityJudgement(predicted_stable=None, identified_stable=identified is not None
                                  and not identified.is_unstable, predicted=None, identified=identified,
                                  reasons=("no linear prediction: the predicted leading exponent is NaN",))
    predicted = classify(predicted_1_s, period_s)
    identified = None if math.isnan(identified_1_s) else classify(identified_1_s, period_s)
    pred_stable = None if abs(predicted_1_s) <= sign_resolution_1_s else not predicted.is_unstable
    id_stable = identified is not None and not identified.is_unstable
    if pred_stable is not None and pred_stable != id_stable:
        reasons.append(f"stability verdict differs: linear {predicted.value}, "
                       f"multibody {identified.value if identified is not None else 'not identified'}")
    return StabilityJudgement(predicted_stable=pred_stable, identified_stable=id_stable, predicted=predicted,
                              identified=identified, reasons=tuple(reasons))


#: The forced-response bounds (multibody vs harmonic balance, 1x at each station): 1 % on the
#: amplitude and 1 deg on the phase, 20x the measured agreement away from the band (5e-4,
#: 0.002 deg) and still 2x at 33 rpm above it.
FORCED_AMPLITUDE_RTOL = 0.01
FORCED_PHASE_TOL_DEG = 1.0



@dataclass(frozen=True)
class ForcedComparison:
    """The multibody vs harmonic-balance 1x response, judged per [sensor][direction][speed].

    Attributes
    ----------
    relative_error : |A|_MBS / |A|_linear - 1 (NaN where there is no steady state).
    phase_error_deg : phase_MBS - phase_linear wrapped to [-180, 180) deg (NaN likewise).
    verdict : str array of the words of
        :data:`comparisons.results.verdict_words.FORCED_VERDICTS`.
    amplitude_rtol, phase_tol_deg : the bounds judged with.
    """

    relative_error: np.ndarray
    phase_error_deg: np.ndarray
    verdict: np.ndarray
    amplitude_rtol: float
    phase_tol_deg: float

    def tolerances(self) -> dict:
        """The bounds as the payload's ``tolerances`` object."""
        return {"amplitude_rtol": self.amplitude_rtol, "phase_deg": self.phase_tol_deg}


def forced_errors(linear_amplitude_m, linear_phase_deg, mbs_amplitude_m, mbs_phase_deg) -> tuple[np.ndarray,
                                                                                                   np.ndarray]:
    """(relative amplitude error, phase error wrapped to [-180, 180) deg) of the multibody 1x response."""
    a, ph = np.asarray(linear_amplitude_m, dtype=float), np.asarray(linear_phase_deg, dtype=float)
    m, mph = np.asarray(mbs_amplitude_m, dtype=float), np.asarray(mbs_phase_deg, dtype=float)
    return m / a - 1.0, (mph - ph + 180.0) % 360.0 - 180.0


def judge_forced(linear_amplitude_m, linear_phase_deg, mbs_amplitude_m, mbs_phase_deg, *,
                 amplitude_rtol: float = FORCED_AMPLITUDE_RTOL,
                 phase_tol_deg: float = FORCED_PHASE_TOL_DEG) -> ForcedComparison:
    """Agreement of the multibody steady 1x response with the harmonic balance, element by element.

    Parameters
    ----------
    linear_amplitude_m, linear_phase_deg : harmonic-balance amplitude (m) and phase (deg),
        arrays of one shape ([sensor][direction][speed]); NaN where unstable.
    mbs_amplitude_m, mbs_phase_deg : the multibody 1x amplitude and phase, same shape; NaN
        where not run.
    amplitude_rtol, phase_tol_deg : the bounds (defaults :data:`FORCED_AMPLITUDE_RTOL`,
        :data:`FORCED_PHASE_TOL_DEG`).

    Returns
    -------
    ForcedComparison : "agree" where |relative error| <= ``amplitude_rtol`` and |phase error|
        <= ``phase_tol_deg``, "no steady state" where either amplitude is missing, else "disagree".
    """
    rel, dph = forced_errors(linear_amplitude_m, linear_phase_deg, mbs_amplitude_m, mbs_phase_deg)
    present = np.isfinite(np.asarray(linear_amplitude_m, dtype=float)) & np.isfinite(
        np.asarray(mbs_amplitude_m, dtype=float))
    ok = (np.abs(rel) <= amplitude_rtol) & (np.abs(dph) <= phase_tol_deg)
    verdict = np.where(present, np.where(ok, AGREE, DISAGREE), NO_STEADY_STATE)
    return ForcedComparison(relative_error=rel, phase_error_deg=dph, verdict=verdict,
                            amplitude_rtol=float(amplitude_rtol), phase_tol_deg=float(phase_tol_deg))


def with_forced_verdicts(payload: dict) -> dict:
    """A stored ``forced.json`` payload with the harness's verdicts, judging it if they are missing.

    ``rotorstab forced --mbs`` has written ``mbs_verdict`` and ``tolerances`` (and the errors)
    since the verdict moved into the harness; a file written before holds the multibody
    amplitudes and phases but no verdict. Such a file is judged here, by :func:`judge_forced`
    with the default bounds, so that ``rotorstab report`` shows the same section for it
    as the report showed before (it judged with the same bounds). A payload without the
    multibody runs, or with its verdicts, is returned unchanged (not copied).
    """
    if "mbs_amplitude_m" not in payload or ("mbs_verdict" in payload and "tolerances" in payload):
        return payload

    grid = {k: np.array(payload[k], dtype=float) for k in ("amplitude_m", "phase_deg", "mbs_amplitude_m",
                                                           "mbs_phase_deg")}  # null -> NaN
    judged = judge_forced(grid["amplitude_m"], grid["phase_deg"], grid["mbs_amplitude_m"], grid["mbs_phase_deg"])
    out = dict(payload)
    out.setdefault("amplitude_rel_error", finite_json(judged.relative_error))
    out.setdefault("phase_error_deg", finite_json(judged.phase_error_deg))
    out["mbs_verdict"] = judged.verdict.tolist()
    out["tolerances"] = judged.tolerances()
    return out
