"""Leading Hill exponent of a finely meshed tube by modal reduction with an a-posteriori check.

Why
---
The dense Hill problem of a 32-elements-per-span tube (382 DOF) has size 764 (2L+1) and
costs ~42 s per speed at L = 2 (and more at the L the anisotropic tube needs). The
leading exponents belong to the lowest bending modes; the parametric terms act on the
tip slopes only and couple modes whose frequencies differ by multiples of Omega_P, so
high modes change the leading exponent little. The model is therefore projected on the
m lowest bending modes per plane (:func:`linear_models.reduction.reduce_system`, exact
Galerkin projection of every Fourier coefficient), solved densely with the truncation L
chosen by the edge-weight criterion (:func:`linear_models.hill.hill_auto`), and m is
doubled until two successive bases agree on max Re rho to ``abs_tol_per_s``: the
difference is reported as the error estimate (the modal truncation error falls
monotonically with m: measured 1.6e-2, 9.7e-5, 1.9e-6, 4e-8 1/s for m = 2, 4, 8, 16 at
1125 rpm on the anisotropic 32-element tube). When m reaches the plane's DOF count the projection is exact.
"""

from __future__ import annotations

from dataclasses import dataclass

from physical_description import Description

from .hill import HillResult, hill_auto
from .reduction import ReductionError, plane_modes, reduce_system

__all__ = ["ReducedLeadingExponent", "leading_exponent", "FineMeshError", "DEFAULT_ABS_TOL_PER_S",
           "START_MODES_PER_PLANE"]

# Two successive bases must agree on max Re rho to this, 1/s: the validation's tolerance
# on the leading exponent. The modal error falls ~50x per doubling of m (measured on the
# anisotropic 32-element tube at 1299 rpm: 3e-3, 5.9e-5, 1.2e-6 1/s for m = 4 -> 8 -> 16 -> 32),
# so the returned value is ~50x closer to the complete basis than the estimate says.
DEFAULT_ABS_TOL_PER_S = 1e-4
# First basis: 4 modes per plane cover the first three whirl modes and their 2x lines.
START_MODES_PER_PLANE = 4


class FineMeshError(ValueError):
    """Bad arguments to :func:`leading_exponent`."""


@dataclass(frozen=True)
class ReducedLeadingExponent:
    """max Re rho of the full model, from reduced models.

    Attributes
    ----------
    speed_rpm : rotor speed, rpm.
    max_real_exponent : max Re rho of the largest basis, 1/s.
    error_estimate_per_s : |difference to the previous basis|, 1/s (0 if the basis is complete).
    modes_per_plane : modes per plane of the largest basis.
    full_n_dof : DOFs of the unreduced model.
    hill : :class:`~linear_models.hill.HillResult` of the largest reduced model.
    """

    speed_rpm: float
    max_real_exponent: float
    error_estimate_per_s: float
    modes_per_plane: int
    full_n_dof: int
    hill: HillResult

    def to_dict(self) -> dict:
        return {
            "speed_rpm": float(self.speed_rpm),
            "max_real_exponent_per_s": float(self.max_real_exponent),
            "error_estimate_per_s": float(self.error_estimate_per_s),
            "modes_per_plane": int(self.modes_per_plane),
            "full_n_dof": int(self.full_n_dof),
            "hill": self.hill.to_dict(),
        }


def leading_exponent(desc: Description, speed_rpm: float, *, abs_tol_per_s: float = DEFAULT_ABS_TOL_PER_S,
                     start_modes_per_plane: int = START_MODES_PER_PLANE) -> ReducedLeadingExponent:
    """max Re rho of the glider at ``speed_rpm`` on any mesh; see the module docstring.

    Raises
    ------
    FineMeshError
        If ``abs_tol_per_s`` is not positive or ``start_modes_per_plane`` < 1.
    """
    if not abs_tol_per_s > 0:
        raise FineMeshError(f"abs_tol_per_s = {abs_tol_per_s!r}: must be > 0")
    if isinstance(start_modes_per_plane, bool) or int(start_modes_per_plane) < 1:
        raise FineMeshError(f"start_modes_per_plane = {start_modes_per_plane!r}: must be an integer >= 1")
    pm = plane_modes(desc)
    m_max = min(f.size for f in pm.frequencies_hz)
    full = int(pm.shapes[0].shape[0])
    m = min(int(start_modes_per_plane), m_max)
    prev = None
    while True:
        try:
            red = reduce_system(desc, speed_rpm, m)
        except ReductionError as exc:  # cannot happen for m <= m_max: a bug, keep it visible
            raise RuntimeError(f"reduction to {m} modes per plane failed") from exc
        r = hill_auto(red.system, diagnostics=False)
        if m == m_max:  # complete basis: the projection is exact
            return ReducedLeadingExponent(float(speed_rpm), r.max_real_exponent, 0.0, m, full, r)
        if prev is not None and abs(r.max_real_exponent - prev) <= abs_tol_per_s:
            return ReducedLeadingExponent(float(speed_rpm), r.max_real_exponent, abs(r.max_real_exponent - prev), m,
                                          full, r)
        prev = r.max_real_exponent
        m = min(2 * m, m_max)
