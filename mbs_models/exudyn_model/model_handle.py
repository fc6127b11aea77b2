"""An assembled model and where its pieces are (:class:`ModelHandle`), and the functions that build one.

:func:`build_copies` assembles k independent tube + rotor copies in one Exudyn system,
:func:`build_model` one copy at constant speed; both take a :class:`ModelLayout` built
once per description, or build it. :func:`default_perturbation` is the initial state the
harness starts from.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

import exudyn as exu

from physical_description import Description
from linear_models.fem import build_dof_map

from ..coordinate_map import CoordinateMap
from .model_inputs import DEFAULT_BEAM_ELEMENTS, TUBE_GENERIC_ODE2, ModelInputError, check_speed_rpm, speed_rad_s
from .model_layout import ModelLayout
from .model_parts import TubeRotorPart, add_ground, add_tube_rotor, reduced_selection
from .run_options import ModelOptions
from .sensors import add_sensors
from .solver_settings import quiet_exudyn
from .spin_drive import DRIVE_CONSTANT_SPEED, DRIVE_FIXED_ANGLE, Drive

__all__ = ["ModelHandle", "ode2_indices", "build_copies", "build_model", "default_perturbation"]


@dataclass(frozen=True, eq=False)
class ModelHandle:
    """An assembled Exudyn model and where its pieces are.

    Attributes
    ----------
    system_container, mbs : the Exudyn ``SystemContainer`` and its ``MainSystem`` (assembled).
    part : the tube + rotor (layout with its coordinate maps, node and body numbers).
    drive : how the spin is held.
    beam_ode2_index : global ODE2 index of every beam coordinate.
    lateral_ode2_index : global ODE2 index of every lateral tube coordinate (all tube
        nodes, fem ordering convention), the coordinates of :func:`beam_tube_linearization`.
    sensors : sensor name -> Exudyn sensor number.
    beam_recovery : the Craig-Bampton tube's R (n_dof x (6 + m)) with y = R q[beam_ode2_index],
        ``beam_ode2_index`` then the tip node's six and the modal node's m coordinates
        (R = T blockdiag(S_b, I), :mod:`mbs_models.tube_reduction`); None for the other
        tubes, whose beam coordinates are node coordinates (y = sign * q[beam_ode2_index]).
    """

    system_container: Any
    mbs: Any
    part: TubeRotorPart
    drive: Drive
    beam_ode2_index: np.ndarray
    lateral_ode2_index: np.ndarray
    sensors: dict[str, int] = field(default_factory=dict)
    beam_recovery: np.ndarray | None = None

    tube = property(lambda self: self.part.layout.tube, doc="``generic_ode2`` or ``beam_elements``.")
    omega_rad_s = property(lambda self: float(self.drive.speed_rad_s), doc="Rotor speed (0 at a fixed angle).")
    speed_rpm = property(lambda self: self.omega_rad_s * 60.0 / (2 * math.pi), doc="Rotor speed, rpm.")
    rotor_angle_rad = property(lambda self: float(self.drive.angle_rad), doc="psi_0.")
    spin_locked = property(lambda self: self.drive.mode == DRIVE_FIXED_ANGLE, doc="Rotor held at psi_0.")
    tube_nodes = property(lambda self: self.part.tube_nodes, doc="Exudyn node numbers of the tube, along x.")
    tube_node_x_m = property(lambda self: self.part.layout.node_x_m, doc="Their axial positions, m.")
    rotor_node = property(lambda self: self.part.rotor_node, doc="The rotor's node.")
    rotor_body = property(lambda self: self.part.rotor_body, doc="The rotor's ``ObjectRigidBody``.")
    beam_map = property(lambda self: self.part.layout.beam_map, doc="The linear model's beam coordinates.")
    lateral_map = property(lambda self: self.part.layout.lateral_map, doc="All lateral tube coordinates.")
    beam_sign = property(lambda self: np.array(self.beam_map.sign_of_dof), doc="Beam coordinate signs.")
    lateral_sign = property(lambda self: np.array(self.lateral_map.sign_of_dof), doc="Lateral signs.")
    lateral_labels = property(lambda self: self.lateral_map.labels, doc="Lateral coordinate names.")

    @property
    def n_beam_dof(self) -> int:
        return self.beam_map.n_dof

    def beam_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Current (y, y') in the beam coordinates (sign map inverted)."""
        sd = self.mbs.systemData
        q = np.asarray(sd.GetODE2Coordinates())
        qd = np.asarray(sd.GetODE2Coordinates_t())
        if self.beam_recovery is not None:
            return self.beam_recovery @ q[self.beam_ode2_index], self.beam_recovery @ qd[self.beam_ode2_index]
        return self.beam_sign * q[self.beam_ode2_index], self.beam_sign * qd[self.beam_ode2_index]

    def to_dict(self) -> dict[str, Any]:
        return {
            "tube": self.tube,
            "speed_rpm": self.speed_rpm,
            "omega_rad_s": self.omega_rad_s,
            "rotor_angle_rad": self.rotor_angle_rad,
            "drive": self.drive.to_dict(),
            "tube_nodes": [int(n) for n in self.tube_nodes],
            "tube_node_x_m": list(self.tube_node_x_m),
            "rotor_node": int(self.rotor_node),
            "rotor_body": int(self.rotor_body),
            "beam_map": self.beam_map.to_dict(),
            "beam_ode2_index": self.beam_ode2_index.tolist(),
            "spin_locked": self.spin_locked,
            "n_ode2": int(self.mbs.systemData.ODE2Size()),
            "n_ae": int(self.mbs.systemData.AEsize()),
        }


def ode2_indices(mbs: Any, part: TubeRotorPart, cmap: CoordinateMap) -> np.ndarray:
    """Global ODE2 index of every coordinate of ``cmap`` (after ``Assemble``)."""
    return np.array([mbs.GetNodeODE2Index(part.tube_nodes[k]) + c
                     for k, c in zip(cmap.tube_node_of_dof, cmap.coordinate_of_dof)], dtype=int)


def build_copies(desc: Description, drive: Drive, initial_states: Sequence[Any], *, tube: str = TUBE_GENERIC_ODE2,
                 n_elements: int = DEFAULT_BEAM_ELEMENTS, include_damping: bool = True,
                 lateral_dashpot_n_s_m: float = 0.0, tip_sensors: bool = False, node_sensors: bool = True,
                 accelerations: bool = False, unbalance_kg_m: float = 0.0,
                 layout: ModelLayout | None = None) -> tuple[ModelHandle, ...]:
    """k independent tube + rotor copies in ONE assembled Exudyn system, one per initial state.

    The copies share only the ground; one :func:`solve` on any of the handles integrates all
    k trajectories in one solver loop (what a multi-trajectory identification needs). Each
    handle reads its own copy (its own nodes, ODE2 indices and sensors). ``layout`` is the
    :class:`ModelLayout` of ``desc``, ``tube`` and ``n_elements`` if the caller built it
    once (checked: :meth:`ModelLayout.require`); built here otherwise.
    """
    if len(initial_states) < 1:
        raise ModelInputError("initial_states: need at least one copy")
    if layout is None:
        layout = ModelLayout.build(desc, tube, n_elements, include_damping=include_damping)
    else:
        layout.require(desc, tube, n_elements)
        layout.require_reduction(None, include_damping)
    geometry, structure = layout.geometry, layout.structure
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    m_ground = add_ground(mbs)
    parts, sensors = [], []
    for state in initial_states:
        part = add_tube_rotor(mbs, m_ground, desc, geometry, state, drive, include_damping=include_damping,
                              lateral_dashpot_n_s_m=lateral_dashpot_n_s_m, structure=structure,
                              unbalance_kg_m=unbalance_kg_m)
        parts.append(part)
        sensors.append(add_sensors(mbs, part, node_sensors=node_sensors, tip_sensors=tip_sensors,
                                   accelerations=accelerations))
    with quiet_exudyn():
        mbs.Assemble()
    if geometry.reduction is not None:
        return tuple(_reduced_handle(sc, mbs, part, drive, sens) for part, sens in zip(parts, sensors))
    return tuple(ModelHandle(system_container=sc, mbs=mbs, part=part, drive=drive,
                             beam_ode2_index=ode2_indices(mbs, part, geometry.beam_map),
                             lateral_ode2_index=ode2_indices(mbs, part, geometry.lateral_map), sensors=sens)
                 for part, sens in zip(parts, sensors))


def _reduced_handle(sc: Any, mbs: Any, part: TubeRotorPart, drive: Drive, sensors: dict[str, int]) -> ModelHandle:
    """The handle of a Craig-Bampton copy: its beam coordinates recovered from the tip and the modes."""
    red = part.layout.reduction
    tip0, modal0 = mbs.GetNodeODE2Index(part.tube_nodes[-1]), mbs.GetNodeODE2Index(part.modal_node)
    idx = np.concatenate([tip0 + np.arange(6), modal0 + np.arange(red.n_modes)]).astype(int)
    return ModelHandle(system_container=sc, mbs=mbs, part=part, drive=drive, beam_ode2_index=idx,
                       lateral_ode2_index=np.zeros(0, dtype=int), sensors=sensors,
                       beam_recovery=red.transform @ reduced_selection(part.layout))


def build_model(desc: Description, speed_rpm: float, options: ModelOptions | None = None, *,
                initial_state: Any = None, rotor_angle_rad: float = 0.0, accelerations: bool = False,
                layout: ModelLayout | None = None) -> ModelHandle:
    """Build and assemble the multibody model at constant rotor speed.

    Parameters
    ----------
    desc : physical description.
    speed_rpm : rotor speed, rpm (> 0).
    options : tube, elements, damping and sensors (:class:`ModelOptions`; its solver and
        growth limit are for runs, unused here); None: the defaults.
    initial_state : (y0, ydot0) in the beam coordinates (m, rad; m/s, rad/s), or None (rest).
    rotor_angle_rad : psi_0, angle of the J1 = J_m - dJ principal axis from y at t = 0.
    accelerations : add coordinate-acceleration sensors at the fem nodes (:func:`station_response`).
    layout : the :class:`ModelLayout` of ``desc`` for these options, if built once already.

    Returns
    -------
    ModelHandle

    Raises
    ------
    ModelInputError
        ``speed_rpm <= 0`` or a malformed initial state / option.
    """
    opt = ModelOptions() if options is None else options
    drive = Drive(DRIVE_CONSTANT_SPEED, speed_rad_s(check_speed_rpm(speed_rpm)), float(rotor_angle_rad))
    return build_copies(desc, drive, [initial_state], tube=opt.tube, n_elements=opt.n_elements,
                        include_damping=opt.include_damping, lateral_dashpot_n_s_m=opt.lateral_dashpot_n_s_m,
                        tip_sensors=opt.tip_sensors, node_sensors=True, accelerations=accelerations,
                        layout=layout)[0]


def default_perturbation(desc: Description, amplitude_m: float = 1e-6, seed: int = 0, *,
                         layout: ModelLayout | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A tiny pseudo-random initial beam state that excites every mode.

    Displacements ~ ``amplitude_m``, slopes ~ ``amplitude_m`` / m, velocities
    ~ ``amplitude_m`` * 2 pi * 20 Hz; deterministic for a given ``seed``. ``layout`` : the
    :class:`ModelLayout` of ``desc`` if built once already (its fem DOF map is used).
    """
    if layout is None:
        n_dof = build_dof_map(desc).n_dof
    else:
        layout.require(desc)
        n_dof = layout.n_beam_dof
    rng = np.random.default_rng(seed)
    y0 = amplitude_m * rng.uniform(-1.0, 1.0, n_dof)
    yd0 = amplitude_m * 2 * math.pi * 20.0 * rng.uniform(-1.0, 1.0, n_dof)
    return y0, yd0
