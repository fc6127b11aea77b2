"""A few modal channels of the non-rotating structure, through which a fine-mesh model is observed.

Why
---
Full-state DMD (:func:`mbs_models.identification.identify_from_states`) fits one-period maps
of all ``2 n_dof`` states, so the number of independent runs it needs grows with the mesh:
a 4-elements-per-span tube (46 DOF, 92 states) needs 23 trajectories, an 8-per-span tube
(94 DOF) 47 of a model twice as big. A test rig does not measure every state either: it
measures a few channels. Here the multibody model's beam state ``[y, y']`` is observed
through the lowest ``m`` bending modes per plane of the NON-ROTATING structure (tube plus
the rotor's constant inertia, rotor locked, ``dJ = 0``: the structural matrices of
:func:`linear_models.fem.structure_matrices`, never the rotor's periodic terms)::

    q = Phi^T M y,    q' = Phi^T M y'          (Phi^T M Phi = I, per plane the lowest m modes)

an M-orthogonal projection: a rest mode outside the basis contributes nothing to ``q``.
The random initial states lie in the span of ``Phi`` (the modes above it are only excited
through the rotor's coupling), the DMD fits ``4 m`` observed states, and the number of runs
is that of ``4 m`` states, independent of the mesh.

What the channels cannot remove is the transient of the unobserved modes that the coupling
excites at the start of every run: it reaches ``q`` through the rotating system's
eigenvectors and biases the fit (measured on the linear monodromy of the 4-per-span glider at
1125 rpm, lowest 4 modes per plane: leading exponent off by 3.0e-3 1/s with every sample, by
9.8e-5 with the first two periods left out). :meth:`ModalChannels.transient_periods` is the
number of periods to leave out so that the first unobserved mode has decayed by
``exp(-nepers)`` (its modal decay rate ``phi^T B phi / 2`` at rest).

Everything here is pure numpy on the fem matrices: no exudyn, no rotor terms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import linalg as sla

from linear_models.fem import structure_matrices

__all__ = ["PlaneModes", "ModalChannels", "rest_modes_by_plane", "modal_channels"]


@dataclass(frozen=True, eq=False)
class PlaneModes:
    """All bending modes of one plane of the non-rotating structure, ascending.

    Attributes
    ----------
    frequencies_rad_s : natural frequencies, rad/s.
    shapes : (n_dof, n_plane) mass-normalised shapes in the full free-DOF vector (zero in the
        other plane).
    decay_1_s : modal decay rate ``phi^T B phi / 2`` of each mode, 1/s (zeta omega for modal damping).
    """

    frequencies_rad_s: np.ndarray
    shapes: np.ndarray
    decay_1_s: np.ndarray

    @property
    def n_modes(self) -> int:
        return int(self.frequencies_rad_s.size)


def rest_modes_by_plane(desc) -> tuple[tuple[PlaneModes, PlaneModes], np.ndarray]:
    """The bending modes of each plane at rest and the mass matrix M: ((horizontal, vertical), M).

    The structure's M, K and B are block-diagonal by plane (free DOFs horizontal first), so
    each plane is its own symmetric-definite eigenproblem ``K phi = omega^2 M phi``.
    """
    sm = structure_matrices(desc)
    dm = sm.dofs
    n = dm.n_dof
    plane_of = np.zeros(n, dtype=int)
    for full, free in enumerate(dm.free):
        if free >= 0:
            plane_of[free] = full // (2 * dm.n_nodes)
    planes = []
    for p in (0, 1):
        idx = np.flatnonzero(plane_of == p)
        w2, v = sla.eigh(sm.stiffness[np.ix_(idx, idx)], sm.mass[np.ix_(idx, idx)])
        shapes = np.zeros((n, idx.size))
        shapes[idx] = v
        decay = 0.5 * np.einsum("ik,ij,jk->k", shapes, sm.damping, shapes)
        planes.append(PlaneModes(frequencies_rad_s=np.sqrt(np.clip(w2, 0.0, None)), shapes=shapes, decay_1_s=decay))
    return (planes[0], planes[1]), sm.mass


@dataclass(frozen=True, eq=False)
class ModalChannels:
    """The lowest ``modes_per_plane`` rest modes of each plane as observation channels.

    Attributes
    ----------
    modes_per_plane : m.
    shapes : (n_dof, 2 m) M-orthonormal columns, the horizontal plane's m modes first.
    mass : (n_dof, n_dof) the structure's mass matrix M (the projection's metric).
    frequencies_rad_s : (2 m,) the rest frequencies of the columns, rad/s.
    first_unobserved_decay_1_s : the smaller modal decay rate (1/s) of the two planes' mode
        m + 1, the slowest transient the channels do not see (inf: the basis holds every mode).
    """

    modes_per_plane: int
    shapes: np.ndarray
    mass: np.ndarray
    frequencies_rad_s: np.ndarray
    first_unobserved_decay_1_s: float

    @property
    def n_dof(self) -> int:
        return int(self.shapes.shape[0])

    @property
    def n_states(self) -> int:
        """Observed states: 2 m modal coordinates and their velocities."""
        return 2 * int(self.shapes.shape[1])

    @property
    def top_rad_s(self) -> float:
        """The highest rest frequency the channels hold, rad/s."""
        return float(np.max(self.frequencies_rad_s))

    @property
    def projector(self) -> np.ndarray:
        """(2 m, n_dof) ``Phi^T M``: modal coordinates q = projector @ y."""
        return self.shapes.T @ self.mass

    def transient_periods(self, period_s: float, nepers: float) -> int:
        """Whole periods T_P after which the first unobserved mode has decayed by ``exp(-nepers)``."""
        rate = self.first_unobserved_decay_1_s
        if not math.isfinite(rate) or nepers <= 0:
            return 0
        if rate <= 0:
            raise ValueError(f"first unobserved mode has decay rate {rate!r} 1/s: an undamped mode above the "
                             "basis never decays; raise the modes per plane")
        return int(math.ceil(nepers / (rate * float(period_s))))

    def perturbation(self, amplitude_m: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
        """A random initial beam state (y0, y'0) in the span of the channels (deterministic per ``seed``).

        Modal amplitudes a_i ~ U(-1, 1), velocities omega_i b_i with b_i ~ U(-1, 1) (each mode
        with a comparable share of energy), scaled so that the largest displacement or slope
        entry of y0 is ``amplitude_m``.
        """
        rng = np.random.default_rng(seed)
        k = self.shapes.shape[1]
        a = rng.uniform(-1.0, 1.0, k)
        b = self.frequencies_rad_s * rng.uniform(-1.0, 1.0, k)
        y0 = self.shapes @ a
        yd0 = self.shapes @ b
        scale = float(amplitude_m) / float(np.max(np.abs(y0)))
        return y0 * scale, yd0 * scale

    def to_dict(self) -> dict:
        return {"modes_per_plane": int(self.modes_per_plane), "top_rad_s": self.top_rad_s,
                "n_states": self.n_states,
                "first_unobserved_decay_1_s": float(self.first_unobserved_decay_1_s)}


def modal_channels(desc, modes_per_plane: int) -> ModalChannels:
    """The channels of the lowest ``modes_per_plane`` rest modes per plane of ``desc``'s structure.

    Raises
    ------
    ValueError
        If ``modes_per_plane`` is not a whole number in 1 .. the modes of the smaller plane.
    """
    (hor, ver), mass = rest_modes_by_plane(desc)
    top = min(hor.n_modes, ver.n_modes)
    m = modes_per_plane
    if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or not 1 <= m <= top:
        raise ValueError(f"modes_per_plane = {modes_per_plane!r}: need a whole number in 1 .. {top} "
                         "(the bending modes of a plane)")
    m = int(m)
    shapes = np.hstack([hor.shapes[:, :m], ver.shapes[:, :m]])
    freqs = np.concatenate([hor.frequencies_rad_s[:m], ver.frequencies_rad_s[:m]])
    nxt = [pl.decay_1_s[m] for pl in (hor, ver) if pl.n_modes > m]
    return ModalChannels(modes_per_plane=m, shapes=shapes, mass=mass, frequencies_rad_s=freqs,
                         first_unobserved_decay_1_s=float(min(nxt)) if nxt else math.inf)
