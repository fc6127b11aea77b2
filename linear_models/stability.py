"""The one stability classification: stable / marginal / unstable with one tolerance rule.

Every method (Floquet, Hill, the exact rotating-frame solution) reports the largest
real characteristic exponent ``max_real_exponent`` (1/s) of a system with period
``period_s`` = T. The verdict is taken on the dimensionless growth per period

    g = max Re(lambda) * T = ln max |mu|,

(mu = exp(lambda T) the Floquet multipliers, so ``g`` is the same number whether a method
returns exponents or multipliers; for small g it is max |mu| - 1 to first order):

    g >  MARGINAL_TOL  -> "unstable"
    g < -MARGINAL_TOL  -> "stable"       (asymptotically)
    otherwise          -> "marginal"

Why the growth per period and why ``MARGINAL_TOL = 1e-6``
--------------------------------------------------------
* A per-period quantity is what every method resolves with a speed-independent
  relative accuracy: the Floquet multipliers carry an absolute error (``error_estimate``
  ~1e-10 at the default tol = 1e-11), i.e. an error of ~1e-10 in g at any period, while an
  absolute threshold on Re(lambda) in 1/s would mean a different multiplier accuracy at
  300 rpm (T_P = 0.1 s) than at 2500 rpm (T_P = 0.012 s).
* An undamped system (Mathieu, a conservative structure) has |mu| = 1 exactly in its
  stable regions: g must be classified "marginal", not "unstable" by round-off. At a
  double multiplier on a transition curve (Jordan block) the computed multipliers split
  by ~sqrt(eps ||Phi||) ~ 1e-8. Hill's dense eigen-solve has ~1e-13 relative round-off
  in rho, i.e. g error ~1e-13 * |rho| T; over the glider's spectrum (|rho| up to
  ~2 pi 500 Hz, T up to 0.1 s) that is < 1e-9. 1e-6 sits two orders above all of these.
* g = 1e-6 is an exponent of 1e-6 / T ~ 1e-5 .. 1e-4 1/s for the glider (T_P = 0.012 ..
  0.1 s), an e-folding time of hours: physically marginal.
* Measured on the paper's Figure 6 grid (D = 0.5, 2, 5 %, f_dJ = 0.1, 0.5, 1, 2,
  300 .. 2500 rpm in 400 steps; 4800 points): the damped glider's smallest |g| is 4.8e-4
  (480 MARGINAL_TOL, next to a band edge near 1292 rpm), and Floquet and Hill (robust
  selection, L = 2) differ by at most 5e-13 in g, so with this one rule they give the same
  word on every point; ``tests/test_stability_classification.py`` checks a subsample and
  an undamped tube, where the stable speeds are "marginal". Before, Floquet used
  |mu| - 1 vs 1e-6 and Hill |Re rho| vs 1e-9 max(Omega, |rho|): two rules, two bands.

>>> classify(-0.5, 0.02).value, classify(0.0, 0.02).value, classify(1e-3, 0.02).value
('stable', 'marginal', 'unstable')
"""

from __future__ import annotations

import enum

import numpy as np

__all__ = ["MARGINAL_TOL", "Stability", "StabilityError", "classify", "growth_per_period", "unstable_margin"]

# Half-width of the "marginal" band on g = max Re(lambda) T = ln max|mu|; the reasons are in
# the module docstring (round-off and Jordan-block splitting <= 1e-8, physical e-folding of hours).
MARGINAL_TOL = 1e-6


class StabilityError(ValueError):
    """The inputs of a stability verdict are not numbers a verdict can be taken on (NaN, T <= 0)."""


class Stability(enum.StrEnum):
    """Stability verdict; a ``str`` whose value is the word ("stable", "marginal", "unstable")."""

    STABLE = "stable"
    MARGINAL = "marginal"
    UNSTABLE = "unstable"

    @property
    def is_unstable(self) -> bool:
        """True only for UNSTABLE (a marginal point counts as not unstable)."""
        return self is Stability.UNSTABLE


def growth_per_period(max_real_exponent, period_s):
    """g = max Re(lambda) * T = ln max|mu|, the dimensionless quantity the verdict is taken on.

    Parameters
    ----------
    max_real_exponent : float or array, largest real part of the characteristic exponents,
        1/s (+inf allowed: an overflowing, certainly unstable solution).
    period_s : float or array (broadcast against ``max_real_exponent``), period T of the
        system, s (finite, > 0).

    Returns
    -------
    float for scalar inputs, else a float array of the broadcast shape.

    Raises
    ------
    StabilityError
        If any ``max_real_exponent`` is NaN or any ``period_s`` is not finite and > 0: a
        failed computation must not be given a verdict.
    """
    lam = np.asarray(max_real_exponent, dtype=float)
    t = np.asarray(period_s, dtype=float)
    if np.any(np.isnan(lam)):
        raise StabilityError(f"max_real_exponent = {max_real_exponent!r}: no verdict on NaN")
    if not np.all(np.isfinite(t) & (t > 0.0)):
        raise StabilityError(f"period_s = {period_s!r}: must be finite and > 0")
    g = lam * t
    return float(g) if g.ndim == 0 else g


def unstable_margin(max_real_exponent, period_s):
    """g - MARGINAL_TOL: > 0 exactly where :func:`classify` says "unstable".

    Vectorised like :func:`growth_per_period` (same errors): a map's band edges are the
    sign changes of this margin along speed (``period_s`` = T_P of each speed), so a map's
    bands and every point's verdict come from the one rule.

    >>> unstable_margin(np.array([-1.0, 0.0, 1e-3]), 0.02) > 0
    array([False, False,  True])
    """
    return growth_per_period(max_real_exponent, period_s) - MARGINAL_TOL


def classify(max_real_exponent: float, period_s: float) -> Stability:
    """The verdict for a system with largest real exponent ``max_real_exponent`` (1/s) and period ``period_s`` (s).

    See the module docstring for the rule and the tolerance; :func:`growth_per_period`
    for the errors raised.
    """
    if np.ndim(max_real_exponent) or np.ndim(period_s):
        raise StabilityError("classify takes one exponent and one period (unstable_margin is the vectorised rule)")
    g = growth_per_period(max_real_exponent, period_s)
    if g > MARGINAL_TOL:
        return Stability.UNSTABLE
    if g < -MARGINAL_TOL:
        return Stability.STABLE
    return Stability.MARGINAL
