"""Per-plane natural frequencies of a mesh and how many of them are converged.

The shared bottom layer of :mod:`linear_models.convergence` (mesh-convergence tables)
and :mod:`linear_models.campbell` (which warns about unconverged modes): both import
this module, neither imports the other.
"""

from __future__ import annotations

import numpy as np

from physical_description import Description

from .reduction import PlaneModes, plane_modes

__all__ = ["plane_frequencies_hz", "converged_modes", "DEFAULT_REL_TOL", "REFERENCE_ELEMENTS_PER_SPAN",
           "MAX_ELEMENTS_PER_SPAN"]

# Default relative tolerance of a "converged" frequency: 0.1 %, well below the spread of
# the measured frequencies (horizontal/vertical, propeller position) in the paper.
DEFAULT_REL_TOL = 1e-3
# Reference mesh for converged_modes: the cubic Hermite element converges as h^4, so at
# 32 elements per span the first ten per-plane frequencies are converged to < 1e-7.
REFERENCE_ELEMENTS_PER_SPAN = 32
MAX_ELEMENTS_PER_SPAN = 200  # validation limit of the description


def plane_frequencies_hz(desc: Description, n_modes: int, modes: PlaneModes | None = None) -> np.ndarray:
    """(2, n_modes) per-plane frequencies, NaN where the mesh has fewer modes.

    ``modes``: the :func:`~linear_models.reduction.plane_modes` of ``desc`` if already computed.
    """
    pm = modes if modes is not None else plane_modes(desc)
    out = np.full((2, n_modes), np.nan)
    for p, f in enumerate(pm.frequencies_hz):
        k = min(n_modes, f.size)
        out[p, :k] = f[:k]
    return out


def converged_modes(desc: Description, rel_tol: float = DEFAULT_REL_TOL) -> int:
    """How many leading per-plane modes of the current mesh are within ``rel_tol`` of convergence.

    The reference is the same description at ``max(REFERENCE_ELEMENTS_PER_SPAN, 4 x current)``
    elements per span (capped at 200). Mode i counts if both planes' i-th frequency is
    within ``rel_tol``; counting stops at the first mode that is not.

    Examples
    --------
    >>> from physical_description import default_description
    >>> converged_modes(default_description())
    1
    """
    e = desc.tube.elements_per_span
    e_ref = min(MAX_ELEMENTS_PER_SPAN, max(REFERENCE_ELEMENTS_PER_SPAN, 4 * e))
    cur = plane_modes(desc).frequencies_hz
    n = min(f.size for f in cur)
    ref = plane_frequencies_hz(desc.with_tube(elements_per_span=e_ref), n)
    count = 0
    for i in range(n):
        err = max(abs(cur[p][i] - ref[p, i]) / ref[p, i] for p in range(2))
        if not err <= rel_tol:
            break
        count += 1
    return count
