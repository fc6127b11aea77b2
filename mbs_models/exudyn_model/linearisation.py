"""Exudyn's own linearisation of the model at rest, projected onto beam or lateral coordinates.

:func:`linearized_beam_system` projects ``ComputeLinearizedSystem`` into the null space of
the model's constraints; :func:`beam_tube_linearization` gives M, K, D of the beam-element
tube for the beam-element cross-check.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from physical_description import Description

from .model_handle import ModelHandle, build_copies
from .model_inputs import (
    DEFAULT_BEAM_ELEMENTS,
    TUBE_BEAM_ELEMENTS,
    TUBE_CRAIG_BAMPTON,
    TUBE_GENERIC_ODE2,
    ModelInputError,
    ModelStructureError,
    check_speed_rpm,
    speed_rad_s,
)
from .solver_settings import SolverSettings, quiet_exudyn, quiet_settings
from .spin_drive import DRIVE_CONSTANT_SPEED, DRIVE_FIXED_ANGLE, Drive

__all__ = ["LinearizedBeamSystem", "linearized_beam_system", "BeamTubeLinearization", "beam_tube_linearization"]


@dataclass(frozen=True)
class LinearizedBeamSystem:
    """Exudyn's frozen-time linearisation projected onto beam coordinates.

    The projection uses Exudyn's own constraint Jacobian: with N a basis of its null
    space and S the signed selection of the chosen coordinates, T = N (S N)^-1 maps
    beam coordinates to all ODE2 coordinates consistently with every constraint, and
    X_beam = T^T X T. No rotor kinematics of this module enter.

    Attributes
    ----------
    labels : coordinate names (fem ordering convention).
    node_x_m : node positions of the underlying tube mesh, m.
    mass, stiffness, damping : projected matrices. Mass: exact (M + dM(psi)). At speed
        the velocity Jacobian is a frozen-time linearisation in the rotor's spinning
        Tait-Bryan coordinates: measured tip-slope block (J_e - 2 J_m) omega [[0, 1], [-1, 0]]
        instead of G = J_e omega [[0, 1], [-1, 0]] (the transport terms are missing), and
        the stiffness picks up O(J omega^2) terms; use it at rest (spin locked) only.
    tip_displacements, tip_slopes : indices of (v, w) and (v', w') at the tip.
    dof_kinds : :data:`~mbs_models.coordinate_map.DOF_DISPLACEMENT` or ``DOF_SLOPE`` per coordinate.
    rotor_angle_rad : psi at which it was taken.
    """

    labels: tuple[str, ...]
    node_x_m: tuple[float, ...]
    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    tip_displacements: tuple[int, int]
    tip_slopes: tuple[int, int]
    rotor_angle_rad: float
    dof_kinds: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        return {
            "labels": list(self.labels),
            "node_x_m": list(self.node_x_m),
            "mass": self.mass.tolist(),
            "stiffness": self.stiffness.tolist(),
            "damping": self.damping.tolist(),
            "tip_displacements": list(self.tip_displacements),
            "tip_slopes": list(self.tip_slopes),
            "rotor_angle_rad": self.rotor_angle_rad,
            "dof_kinds": list(self.dof_kinds),
        }


def _project(handle: ModelHandle, idx: np.ndarray, sign: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    mbs = handle.mbs
    ss = quiet_settings(SolverSettings())
    with quiet_exudyn():
        m, k, d, c, _ = mbs.ComputeLinearizedSystem(
            ss, projectIntoConstraintNullspace=False, returnConstraintJacobian=True,
            returnConstraintNullspace=True)
    m, k, d, c = (np.asarray(a, dtype=float) for a in (m, k, d, c))
    n_q = m.shape[0]
    cj = c.T if c.shape[0] == n_q else c  # rows = constraints
    u, sv, vt = np.linalg.svd(cj)
    rank = int(np.sum(sv > 1e-10 * sv[0]))
    null = vt[rank:].T  # (n_q, n_free)
    sel = np.zeros((idx.size, n_q))
    sel[np.arange(idx.size), idx] = sign
    sn = sel @ null
    if null.shape[1] != idx.size:
        raise ModelStructureError(
            f"constraint null space has {null.shape[1]} directions, expected {idx.size} beam coordinates"
        )
    t = null @ np.linalg.inv(sn)
    sym = lambda a: 0.5 * (a + a.T)
    return sym(t.T @ m @ t), sym(t.T @ k @ t), t.T @ d @ t


def linearized_beam_system(desc: Description, *, rotor_angle_rad: float = 0.0, speed_rpm: float | None = None,
                           tube: str = TUBE_GENERIC_ODE2, n_elements: int = DEFAULT_BEAM_ELEMENTS,
                           include_damping: bool = True, lateral_dashpot_n_s_m: float = 0.0,
                           coordinates: str = "beam") -> LinearizedBeamSystem:
    """Exudyn's ``ComputeLinearizedSystem`` of the model at rest, projected onto beam coordinates.

    Parameters
    ----------
    desc : physical description.
    rotor_angle_rad : rotor angle psi of the configuration.
    speed_rpm : None: rotor spin locked (position constraint); else spin driven at this
        speed (the configuration is still at rest: frozen-time, no transport terms).
    tube, n_elements, include_damping, lateral_dashpot_n_s_m : see :func:`build_model`.
    coordinates : ``"beam"`` (the 10 fem beam coordinates; for ``beam_elements`` the
        other nodes are condensed only kinematically, so use it for the GenericODE2 tube)
        or ``"lateral"`` (all lateral coordinates of every tube node).
    """
    if coordinates not in ("beam", "lateral"):
        raise ModelInputError(f"coordinates = {coordinates!r}: expected 'beam' or 'lateral'")
    if tube == TUBE_CRAIG_BAMPTON:
        raise ModelInputError(f"tube = {tube!r}: its reduced coordinates are fewer than the beam coordinates "
                              "a linearisation is projected on; use the 'generic_ode2' tube")
    if coordinates == "beam" and tube == TUBE_BEAM_ELEMENTS:
        raise ModelInputError("coordinates = 'beam' with tube = 'beam_elements': the other beam nodes "
                              "would be left unconstrained; use coordinates = 'lateral'")
    if speed_rpm is None:
        drive = Drive(DRIVE_FIXED_ANGLE, 0.0, float(rotor_angle_rad))
    else:
        drive = Drive(DRIVE_CONSTANT_SPEED, speed_rad_s(check_speed_rpm(speed_rpm)), float(rotor_angle_rad))
    (h,) = build_copies(desc, drive, [None], tube=tube, n_elements=n_elements, include_damping=include_damping,
                        lateral_dashpot_n_s_m=lateral_dashpot_n_s_m, tip_sensors=False, node_sensors=False)
    cmap, idx = (h.beam_map, h.beam_ode2_index) if coordinates == "beam" else (h.lateral_map, h.lateral_ode2_index)
    m, k, d = _project(h, idx, np.array(cmap.sign_of_dof))
    return LinearizedBeamSystem(labels=cmap.labels, node_x_m=cmap.node_x_m, mass=m, stiffness=k, damping=d,
                                tip_displacements=cmap.tip_displacements, tip_slopes=cmap.tip_slopes,
                                rotor_angle_rad=float(rotor_angle_rad), dof_kinds=cmap.kind_of_dof)


@dataclass(frozen=True)
class BeamTubeLinearization:
    """M, K (and D) of the beam-element tube on its lateral bending coordinates.

    Coordinates follow the fem convention: horizontal plane first, node by node,
    (disp, slope), lateral displacements at the sleeves removed; "slope" is the node
    rotation (sign map of the module docstring), for a shear-flexible beam the cross-section
    rotation rather than d/dx of the displacement.

    Attributes
    ----------
    labels, node_x_m : coordinates and node positions of the beam-element mesh.
    mass_tube : beam elements only (no rotor).
    mass : with the locked rotor at rest and dJ = 0: rotor mass on the tip
        displacements and J_m on the tip slopes (what a periodic model adds dM(t) to).
    stiffness, damping : from Exudyn; damping is zero unless lumped dashpots are used.
    tip_displacements, tip_slopes : indices at the rotor node.
    dof_kinds : displacement or slope per coordinate (:mod:`mbs_models.coordinate_map`).
    n_elements : number of beam elements.
    """

    labels: tuple[str, ...]
    node_x_m: tuple[float, ...]
    mass_tube: np.ndarray
    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    tip_displacements: tuple[int, int]
    tip_slopes: tuple[int, int]
    n_elements: int
    dof_kinds: tuple[str, ...]

    @property
    def n_dof(self) -> int:
        return len(self.labels)

    def to_dict(self) -> dict[str, Any]:
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        return {k: (v.tolist() if isinstance(v, np.ndarray) else list(v) if isinstance(v, tuple) else v)
                for k, v in out.items()}


def beam_tube_linearization(desc: Description, n_elements: int = DEFAULT_BEAM_ELEMENTS, *,
                            lateral_dashpot_n_s_m: float = 0.0) -> BeamTubeLinearization:
    """Linearise the beam-element tube at rest (rotor locked, dJ = 0) on its lateral coordinates.

    Uses ``ComputeLinearizedSystem`` of the Exudyn model and projects it into the null space
    of its constraints (see :class:`LinearizedBeamSystem`). ``mass_tube`` is ``mass`` minus the
    rigid rotor's: on a hub of length d = ``rotor.offset_m`` its centre moves by
    (tip displacement + d * tip slope) per plane, so per plane the rotor adds
    m [[1, d], [d, d^2]] + J_m [[0, 0], [0, 1]] to the tip's (displacement, slope) block
    (for d = 0: m on the displacements, J_m on the slopes). A held tip coordinate is zero
    and drops out.
    """
    d0 = desc.with_asymmetry_factor(0.0)
    lin = linearized_beam_system(d0, tube=TUBE_BEAM_ELEMENTS, n_elements=n_elements,
                                 lateral_dashpot_n_s_m=lateral_dashpot_n_s_m, coordinates="lateral")
    m_tube = lin.mass.copy()
    m, jm, d = desc.rotor.mass_kg, desc.rotor.mean_tilt_inertia_kg_m2, float(desc.rotor.offset_m)
    for i, j in zip(lin.tip_displacements, lin.tip_slopes):
        block = {(i, i): m, (j, j): jm + m * d * d, (i, j): m * d, (j, i): m * d}
        for (r, c), value in block.items():
            if r >= 0 and c >= 0 and value != 0.0:
                m_tube[r, c] -= value
    return BeamTubeLinearization(labels=lin.labels, node_x_m=lin.node_x_m, mass_tube=m_tube, mass=lin.mass,
                                 stiffness=lin.stiffness, damping=lin.damping,
                                 tip_displacements=lin.tip_displacements, tip_slopes=lin.tip_slopes,
                                 n_elements=int(n_elements), dof_kinds=lin.dof_kinds)
