"""The verdict words of every result: written to JSON by the harness, read back by the
result types, shown by the report. Defined once here, in the lowest room, so that the
harness that decides, the types that read and the pages that show use the same words
(the schema document lists them too; ``tests/test_results_types.py`` checks it does).

>>> POINT_VERDICTS, FORCED_VERDICTS
(('agree', 'disagree', 'not resolved', 'failed'), ('agree', 'disagree', 'no steady state'))
"""

from __future__ import annotations

__all__ = ["AGREE", "DISAGREE", "NOT_RESOLVED", "FAILED", "NO_STEADY_STATE", "POINT_VERDICTS", "FORCED_VERDICTS"]

#: The two sides agree within the stated tolerances.
AGREE = "agree"
#: They do not (the reasons say why).
DISAGREE = "disagree"
#: Nothing judged disagrees, but at least one judged exponent's identification error estimate
#: exceeds its tolerance: the multibody side could not resolve it well enough to say either
#: way (a statement about the identification, never a disagreement of the two models).
NOT_RESOLVED = "not resolved"
#: A sweep point whose computation failed (its message says why); no comparison was made.
FAILED = "failed"
#: Forced response: no steady state to compare (the linear response is unstable there, so no
#: multibody run is made inside an unstable band, or the multibody run is missing).
NO_STEADY_STATE = "no steady state"

#: Verdicts of one validated speed (``comparisons.harness.validation.compare``, or a failed point).
POINT_VERDICTS = (AGREE, DISAGREE, NOT_RESOLVED, FAILED)
#: Verdicts of the forced-response comparison, one per sensor, direction and speed.
FORCED_VERDICTS = (AGREE, DISAGREE, NO_STEADY_STATE)
