"""Leading exponent of a finely meshed tube at one speed, by modal reduction with an a-posteriori check.

Why
---
The dense Hill problem of a 32-elements-per-span tube (382 DOF) has size 764 (2L+1) and
cost ~42 s per speed at L = 2 (minutes at the L a band's peak needs). The leading exponents
belong to the lowest bending modes, so the model is solved on the Craig-Bampton basis of
:func:`linear_models.mesh_policy.modal_builder` (the tip slopes kept, m interior modes per
plane), densely with the truncation L chosen by the edge-weight criterion
(:func:`linear_models.hill.hill_auto`), and m is doubled until two successive bases agree
on max Re rho to ``abs_tol_per_s``: the difference is reported as the error estimate. The
basis stops growing at :data:`linear_models.mesh_policy.MAX_MODES_PER_PLANE` modes (the
reduced system then has 66 DOF, so even L = 8 is a dense problem of size 2244, seconds):
the cost is bounded by the reduced size, not by the mesh. Measured on the default glider
(32 elements per span): max Re rho at 1299.2855 rpm 0.095993, 0.095513, 0.095474, 0.095473
1/s for m = 2, 4, 8, 16 (L = 2 each), i.e. differences 4.8e-4, 3.9e-5, 5.7e-7 1/s; at
1125 rpm 3.9e-5, 6.5e-6, 1.2e-7 1/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physical_description import Description

from .fem import structure_matrices
from .hill import HillResult, hill_auto
from .mesh_policy import MAX_MODES_PER_PLANE, START_MODES_PER_PLANE, ModalBuilder, basis_ladder, modal_builder

__all__ = ["ReducedLeadingExponent", "leading_exponent", "FineMeshError", "DEFAULT_ABS_TOL_PER_S",
           "START_MODES_PER_PLANE", "ConvergedBasis", "converged_basis"]

# Two successive bases must agree on max Re rho to this, 1/s: the validation's tolerance
# on the leading exponent. The modal error falls ~10-70x per doubling of m (module
# docstring), so the returned value is that much closer to the complete basis than the
# estimate says.
DEFAULT_ABS_TOL_PER_S = 1e-4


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
    modes_per_plane : interior modes per plane of the largest basis.
    full_n_dof : DOFs of the unreduced model.
    hill : :class:`~linear_models.hill.HillResult` of the largest reduced model.
    converged : the two last bases agreed to the tolerance (or the basis is complete);
        False when the basis reached MAX_MODES_PER_PLANE first.
    """

    speed_rpm: float
    max_real_exponent: float
    error_estimate_per_s: float
    modes_per_plane: int
    full_n_dof: int
    hill: HillResult
    converged: bool = True

    def to_dict(self) -> dict:
        return {
            "speed_rpm": float(self.speed_rpm),
            "max_real_exponent_per_s": float(self.max_real_exponent),
            "error_estimate_per_s": float(self.error_estimate_per_s),
            "modes_per_plane": int(self.modes_per_plane),
            "full_n_dof": int(self.full_n_dof),
            "converged": bool(self.converged),
            "hill": self.hill.to_dict(),
        }


def leading_exponent(desc: Description, speed_rpm: float, *, abs_tol_per_s: float = DEFAULT_ABS_TOL_PER_S,
                     start_modes_per_plane: int = START_MODES_PER_PLANE,
                     harmonics: int | None = None) -> ReducedLeadingExponent:
    """max Re rho of the glider at ``speed_rpm`` on any mesh; see the module docstring.

    Parameters
    ----------
    harmonics : fixed Hill truncation L, or None (default) to choose it by the edge-weight
        criterion at every basis.

    Raises
    ------
    FineMeshError
        If ``abs_tol_per_s`` is not positive or ``start_modes_per_plane`` < 1.
    """
    from .hill import hill

    if not abs_tol_per_s > 0:
        raise FineMeshError(f"abs_tol_per_s = {abs_tol_per_s!r}: must be > 0")
    if isinstance(start_modes_per_plane, bool) or int(start_modes_per_plane) < 1:
        raise FineMeshError(f"start_modes_per_plane = {start_modes_per_plane!r}: must be an integer >= 1")
    s = structure_matrices(desc)
    full_ladder = basis_ladder(desc, int(start_modes_per_plane), s)
    ladder = [m for m in full_ladder if m <= MAX_MODES_PER_PLANE] or [full_ladder[0]]
    prev = None
    for m in ladder:
        b = modal_builder(desc, m, s)
        sys_ = b(desc, speed_rpm, structure=s)
        r = hill_auto(sys_, diagnostics=False) if harmonics is None else hill(sys_, harmonics)
        full = b.full_n_dof
        if m == full_ladder[-1]:  # complete basis: the projection is exact
            return ReducedLeadingExponent(float(speed_rpm), r.max_real_exponent, 0.0, m, full, r)
        if prev is not None and abs(r.max_real_exponent - prev) <= abs_tol_per_s:
            return ReducedLeadingExponent(float(speed_rpm), r.max_real_exponent, abs(r.max_real_exponent - prev), m,
                                          full, r)
        est = abs(r.max_real_exponent - prev) if prev is not None else float("inf")
        prev = r.max_real_exponent
    return ReducedLeadingExponent(float(speed_rpm), r.max_real_exponent, est, m, full, r, converged=False)


@dataclass(frozen=True)
class ConvergedBasis:
    """The modal basis on which one speed's leading exponent is converged (the point-wise policy).

    Attributes
    ----------
    builder : the :class:`ModalBuilder` of the basis.
    modes_per_plane : its interior modes per plane.
    error_estimate_1_s : |max Re rho on this basis - on the previous one|, 1/s (0 if the basis
        is complete: the projection is exact).
    converged : the two bases agreed to the tolerance (or the basis is complete).
    """

    builder: ModalBuilder
    modes_per_plane: int
    error_estimate_1_s: float
    converged: bool

    def expand(self, v: np.ndarray) -> np.ndarray:
        """Full-mesh coordinates Phi v of reduced coordinates ``v`` (rows: the reduced DOFs)."""
        return self.builder.basis @ np.asarray(v)

    def expand_state(self, v: np.ndarray) -> np.ndarray:
        """Full state [Phi p; Phi p'] of reduced states [p; p'] (columns of ``v``)."""
        v = np.asarray(v)
        r = self.builder.basis.shape[1]
        return np.concatenate([self.expand(v[:r]), self.expand(v[r:])], axis=0)


def converged_basis(desc: Description, speed_rpm: float, *, harmonics: int | None = None,
                    abs_tol_per_s: float | None = None) -> ConvergedBasis:
    """The basis of :func:`leading_exponent` at ``speed_rpm``, for other solves.

    Every point-wise command (``stability``, validate's predictions) uses this one rule: the
    basis doubles until two bases agree on max Re rho (Hill) to ``abs_tol_per_s`` (default
    :data:`DEFAULT_ABS_TOL_PER_S`); Floquet and its modes are then solved on the basis that
    rule picked (the forced response checks its own amplitudes: :mod:`linear_models.forced`).
    """
    tol = DEFAULT_ABS_TOL_PER_S if abs_tol_per_s is None else abs_tol_per_s
    red = leading_exponent(desc, speed_rpm, abs_tol_per_s=tol, harmonics=harmonics)
    return ConvergedBasis(modal_builder(desc, red.modes_per_plane), int(red.modes_per_plane),
                          float(red.error_estimate_per_s), bool(red.converged))
