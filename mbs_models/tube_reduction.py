"""A Craig-Bampton tube for the multibody model: the fem tube on its tip and a few fixed-interface modes.

The multibody tube of a fine mesh carries every fem node (6 coordinates each, plus the
constraints that hold axial motion, torsion and the supports), and one Exudyn step costs
about n_dof^2 (0.12 / 0.54 / 2.3 ms on 1 / 4 / 8 elements per span). The rotor acts on the
tube only at its tip, so the tube can be reduced there exactly as a substructure is
(Craig & Bampton, AIAA J. 6 (1968) 1313): the tip's lateral coordinates y_b (v, v', w, w')
stay physical -- the rotor's joint, its gyroscopic and its periodic inertia terms act on
them as on the full tube -- and the interior y_i is its static response to the tip plus
the lowest fixed-interface modes,

    y = T z,   z = [y_b, eta],   T = [[I, 0], [Psi, Phi]],   Psi = -K_ii^-1 K_ib,

with K_ii Phi = M_ii Phi diag(omega^2) (the tube with its tip held). The reduced tube is
T^T M T, T^T K T, T^T B T of the shared structural matrices
(:func:`linear_models.fem.structure_matrices`: the tube's own mass, the bending stiffness
with the elastic supports' springs, the modal damping of Eq. (1) with the supports'
dashpots). Nothing of the linear model's rotor terms or its reduction
(:mod:`linear_models.reduction`, :mod:`linear_models.mesh_policy`) is used: this module
builds its own basis from the structure alone.

Which modes are kept: every fixed-interface mode up to ``cutoff_rad_s``. A free mode of
the supported tube at omega is represented with an error that falls with (omega /
cutoff)^2 and faster (the static correction Psi carries the tip's load exactly); the
harness sets the cutoff from the modes it observes (:data:`CUTOFF_FREQUENCY_RATIO`).
Pure numpy / scipy; no exudyn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import linalg

from linear_models.fem import StructureMatrices

__all__ = ["CUTOFF_FREQUENCY_RATIO", "TubeReductionError", "TubeReduction", "craig_bampton_tube"]

#: The cutoff of the fixed-interface modes, as a multiple of the highest rest mode a run is
#: observed through (:class:`mbs_models.modal_channels.ModalChannels`, 3815 / 3802 rad/s on the
#: glider at 4 / 8 elements per span). Measured with the linear model projected on the
#: reduction (a check outside the package, docs/meshes.md): the largest Re rho (Hill) at 1125,
#: 1299.07 and 2500 rpm moves by at most 4.4e-6 / 9.0e-7 / 5.8e-7 1/s at a ratio of 4 / 6 / 8
#: on 4 per span (20 / 26 / 30 modes) and by 4.5e-6 / 1.2e-6 / 1.1e-6 on 8 per span (24 / 30 /
#: 34 modes), against the leading tolerance of 1e-3 1/s; the observed rest frequencies by
#: 7.4e-6 relative at 6 on 8 per span. A mode more costs nothing measurable per step.
CUTOFF_FREQUENCY_RATIO = 6.0


class TubeReductionError(ValueError):
    """A reduction that cannot be built as asked (names the argument and its value)."""


@dataclass(frozen=True, eq=False)
class TubeReduction:
    """The tube on its tip's lateral coordinates and its lowest fixed-interface modes.

    Attributes
    ----------
    boundary_dofs : indices into the fem beam coordinates of y_b (the tip's v, v', w, w'),
        ascending.
    transform : (n_dof, n_b + m) T with y = T z, z = [y_b, eta].
    mass, stiffness, damping : (n_b + m) square T^T X T of the tube's own mass, the bending
        stiffness with the supports' springs, the damping with the supports' dashpots
        (zeros when built undamped).
    fixed_interface_rad_s : (m,) the kept fixed-interface modes' frequencies, rad/s, ascending.
    cutoff_rad_s : the cutoff they were kept below, rad/s.
    metric : (n_dof, n_dof) the structure's mass with the rotor's constant inertia, the
        metric of :meth:`coordinates_of` (a least-squares fit in kinetic energy).
    """

    boundary_dofs: tuple[int, ...]
    transform: np.ndarray
    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    fixed_interface_rad_s: np.ndarray
    cutoff_rad_s: float
    metric: np.ndarray

    @property
    def n_modes(self) -> int:
        """Fixed-interface modes kept."""
        return int(self.fixed_interface_rad_s.size)

    @property
    def n_coordinates(self) -> int:
        """Reduced coordinates n_b + m."""
        return int(self.transform.shape[1])

    def coordinates_of(self, y: np.ndarray) -> np.ndarray:
        """z of a beam state y: exact where y lies in the span of T, else the M-orthogonal projection.

        ``y`` : (n_dof,) or (n_dof, k) beam coordinates.
        """
        t = self.transform
        g = t.T @ self.metric @ t
        return linalg.solve(g, t.T @ (self.metric @ np.asarray(y, dtype=float)), assume_a="pos")

    def to_dict(self) -> dict:
        return {"boundary_dofs": list(self.boundary_dofs), "n_modes": self.n_modes,
                "cutoff_rad_s": float(self.cutoff_rad_s),
                "fixed_interface_rad_s": [float(w) for w in self.fixed_interface_rad_s]}


def craig_bampton_tube(structure: StructureMatrices, cutoff_rad_s: float, *,
                       include_damping: bool = True) -> TubeReduction:
    """The Craig-Bampton tube of ``structure`` on its tip, every fixed-interface mode below ``cutoff_rad_s``.

    Parameters
    ----------
    structure : :func:`linear_models.fem.structure_matrices` of the description.
    cutoff_rad_s : keep the fixed-interface modes with omega <= this, rad/s (> 0).
    include_damping : False: the reduced damping is zero (the undamped model).

    Raises
    ------
    TubeReductionError
        A cutoff that is not a finite number > 0.
    """
    c = float(cutoff_rad_s) if isinstance(cutoff_rad_s, (int, float, np.floating)) else math.nan
    if isinstance(cutoff_rad_s, bool) or not (math.isfinite(c) and c > 0.0):
        raise TubeReductionError(f"cutoff_rad_s = {cutoff_rad_s!r}: must be a finite number > 0 (rad/s)")
    dm = structure.dofs
    # the tip's four lateral coordinates are always free (DofMap raises if the rotor end is held)
    boundary = tuple(sorted(int(i) for i in (*dm.tip_displacements, *dm.tip_slopes)))
    n = structure.mass.shape[0]
    interior = np.array([i for i in range(n) if i not in boundary], dtype=int)
    b = np.array(boundary, dtype=int)
    k = structure.stiffness
    m_tube = structure.mass_tube
    k_ii = k[np.ix_(interior, interior)]
    psi = -linalg.solve(k_ii, k[np.ix_(interior, b)], assume_a="pos")
    lam, phi = linalg.eigh(k_ii, m_tube[np.ix_(interior, interior)])
    w = np.sqrt(np.clip(lam, 0.0, None))
    keep = w <= c
    t = np.zeros((n, b.size + int(np.count_nonzero(keep))))
    t[b, np.arange(b.size)] = 1.0
    t[np.ix_(interior, np.arange(b.size))] = psi
    t[np.ix_(interior, np.arange(b.size, t.shape[1]))] = phi[:, keep]
    damping = structure.damping if include_damping else np.zeros_like(structure.damping)
    return TubeReduction(boundary_dofs=boundary, transform=t, mass=t.T @ m_tube @ t, stiffness=t.T @ k @ t,
                         damping=t.T @ damping @ t, fixed_interface_rad_s=w[keep], cutoff_rad_s=c,
                         metric=structure.mass)
