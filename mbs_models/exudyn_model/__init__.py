"""Exudyn multibody model of the tube on its supports with a rigid two-blade rotor at its tip.

This is the independent half of the validation harness. The tube's structural matrices
may come from :func:`linear_models.fem.structure_matrices` (that is the one shared piece),
but everything the rotor does -- gyroscopic coupling, the periodic inertia dM(t) and its
rate dG(t) -- comes out of Exudyn's rigid-body kinematics: a real rigid body with
principal inertias (J_e, J_m - dJ, J_m + dJ) on its own node, a revolute joint to the
tube tip and a velocity constraint that drives the spin at exactly constant speed.
Nothing here imports the linear package's rotor terms, periodic matrices or stability code.

Two tubes are available:

``tube="generic_ode2"`` (default)
    an ``ObjectGenericODE2`` carrying the Euler-Bernoulli tube mass ``mass_tube``,
    bending stiffness ``stiffness_tube`` and modal damping ``damping_modal`` of
    :func:`linear_models.fem.structure_matrices` (a stepped tube's sections are in them)
    on one ``NodeRigidBodyRxyz`` per beam node; the same mesh as the linear model.
``tube="beam_elements"``
    Exudyn's own ``ObjectBeamGeometricallyExact`` elements (shear-flexible, linear
    SE(3) interpolation), each element with the circular-tube section of the tube section
    it lies in (``desc.tube.segments``); fully
    independent of :mod:`linear_models.fem`. Its section damping is not used (Exudyn
    reads it back as zero), so it is undamped unless lumped lateral dashpots are
    requested; :func:`beam_tube_linearization` returns the matching M, K, D.

Modules
-------
One module per concern; everything public is re-exported here, so
``from mbs_models.exudyn_model import X`` is the one way in. The model is assembled from
pieces with one job each, all working on a ``MainSystem`` passed in (so k independent
copies of tube + rotor can share one system and one solver loop: call
:func:`add_tube_rotor` k times):

* ``model_inputs`` -- tube kinds, defaults, the error classes, the speed check;
* ``solver_settings`` -- :class:`SolverSettings`, :func:`quiet_settings`, :func:`quiet_exudyn`;
* ``beam_section`` -- :func:`beam_tube_section`, :func:`beam_segment_section` of the beam-element tube;
* ``model_layout`` -- :func:`tube_layout`: nodes, supports, the rotor's position and the coordinate maps
  (:mod:`mbs_models.coordinate_map`: node coordinate, sign, plane and DOF kind of every
  beam / lateral coordinate, built once and kept in the handle); :class:`ModelLayout`,
  everything taken from one description, built once and passed on;
* ``spin_drive`` -- :class:`Drive` (constant speed, a fixed blade angle, a speed ramp)
  and :func:`add_drive`;
* ``model_parts`` -- :func:`add_tube_nodes`, :func:`add_generic_ode2_tube` /
  :func:`add_beam_element_tube`, :func:`add_tube_supports` (the tube), :func:`add_rotor`
  (rigid body + revolute joint + drive), :func:`add_tube_rotor` (one complete copy);
* ``loads`` -- :func:`add_point_force` (a hammer blow), :func:`add_two_per_rev_force`;
* ``sensors`` -- :func:`add_sensors`: node sensors keyed by fem node;
* ``model_handle`` -- :class:`ModelHandle`, :func:`build_copies`, :func:`build_model`,
  :func:`default_perturbation`;
* ``sensor_readout`` -- :func:`beam_history`, :func:`station_response`, :func:`tip_history`;
* ``run_options`` -- :class:`ModelOptions` (how the model is built and a run judged) and
  :class:`TimeGrid` (duration, step, samples);
* ``time_integration`` -- :func:`solve` and :func:`simulate`;
* ``linearisation`` -- :func:`linearized_beam_system`, :func:`beam_tube_linearization`.

Node coordinates of ``NodeRigidBodyRxyz`` are (u_x, u_y, u_z, r_x, r_y, r_z); for small
rotations with r_x = 0, R = R_y(r_y) R_z(r_z) ~ I + [(0, r_y, r_z)]x, so r_y is the tilt
about y and r_z the tilt about z (sign table in :mod:`mbs_models.coordinate_map`);
y = S q with S a signed selection matrix; the GenericODE2 matrices are S^T X S.
Axial translations u_x and torsion r_x of every tube node, the lateral translations at
pinned and clamped supports (the sleeves) and the bending rotations r_y, r_z at clamped
supports are held by ``CoordinateConstraint``s to a ground node; an elastic support is a
``CoordinateSpringDamper`` to ground on u_y, u_z (stiffness and dashpot) and on r_y, r_z
(rotational stiffness). The held coordinates are not coordinates of the maps, as in the
linear model's DOF map.

The rotor node has reference position (L + d, 0, 0), d = ``rotor.offset_m`` the rigid hub
beyond the tip (the joint's tip-side marker sits at the local position (d, 0, 0) of the tip
node); its first Tait-Bryan angle is the spin
psi (the Rxyz singularity is at the *second* angle, which stays ~ tilt). The rotor
orientation is R_tip R_x(phi); the joint ``ObjectJointRevoluteZ`` has both marker frames
rotated so that their local z is the node x axis. The spin is driven by a velocity-level
``CoordinateConstraint`` between the r_x coordinates of rotor and tip node with offset
omega (no user function): psi(t) = psi_0 + omega t exactly.

Integrator
----------
Exudyn's generalized-alpha solver in its Newmark mode (beta = 1/4, gamma = 1/2, the
trapezoidal rule) with index-2 constraints: no numerical damping of a linear undamped
system, second-order step error. Step sizes divide the parameter period T_P = pi/omega
exactly so that stroboscopic samples fall on steps.
"""

from __future__ import annotations

from .beam_section import (
    POISSON_RATIO,
    THIN_TUBE_SHEAR_FACTOR,
    BeamTubeSection,
    beam_segment_section,
    beam_tube_section,
)
from .linearisation import BeamTubeLinearization, LinearizedBeamSystem, beam_tube_linearization, linearized_beam_system
from .loads import add_point_force, add_two_per_rev_force
from .model_handle import ModelHandle, build_copies, build_model, default_perturbation, ode2_indices
from .model_inputs import (
    DEFAULT_BEAM_ELEMENTS,
    DEFAULT_GROWTH_LIMIT,
    TUBE_BEAM_ELEMENTS,
    TUBE_CRAIG_BAMPTON,
    TUBE_GENERIC_ODE2,
    TUBE_KINDS,
    ModelInputError,
    ModelStructureError,
    SimulationError,
    check_speed_rpm,
    speed_rad_s,
)
from .model_layout import BeamCoordinateMap, ElasticSupport, ModelLayout, TubeLayout, initial_node_state, tube_layout
from .model_parts import (
    TubeRotorPart,
    add_beam_element_tube,
    add_generic_ode2_tube,
    add_ground,
    add_rotor,
    add_tube_nodes,
    add_tube_rotor,
    add_tube_supports,
    element_segments,
)
from .run_options import SAMPLE_EVERY_STEP, SAMPLE_STROBOSCOPIC, SAMPLES, ModelOptions, TimeGrid
from .sensor_readout import (
    StationResponse,
    beam_channels,
    beam_history,
    spin_angle_error,
    station_response,
    tip_history,
)
from .sensors import add_sensors, fem_node_sensor_name
from .solver_settings import BEAM_ELEMENT_SOLVER, SolverSettings, quiet_exudyn, quiet_settings
from .spin_drive import DRIVE_CONSTANT_SPEED, DRIVE_FIXED_ANGLE, DRIVE_SPEED_RAMP, DRIVES, Drive, add_drive
from .time_integration import STROBOSCOPIC_WRITE_SHORTFALL, RunStatus, SimulationResult, simulate, solve

__all__ = [
    "TUBE_GENERIC_ODE2",
    "TUBE_BEAM_ELEMENTS",
    "TUBE_CRAIG_BAMPTON",
    "TUBE_KINDS",
    "DEFAULT_BEAM_ELEMENTS",
    "DEFAULT_GROWTH_LIMIT",
    "THIN_TUBE_SHEAR_FACTOR",
    "POISSON_RATIO",
    "SimulationError",
    "ModelInputError",
    "ModelStructureError",
    "speed_rad_s",
    "check_speed_rpm",
    "SolverSettings",
    "BEAM_ELEMENT_SOLVER",
    "quiet_exudyn",
    "quiet_settings",
    "BeamCoordinateMap",
    "BeamTubeSection",
    "beam_tube_section",
    "beam_segment_section",
    "ElasticSupport",
    "TubeLayout",
    "tube_layout",
    "initial_node_state",
    "ModelLayout",
    "Drive",
    "DRIVES",
    "DRIVE_CONSTANT_SPEED",
    "DRIVE_FIXED_ANGLE",
    "DRIVE_SPEED_RAMP",
    "add_drive",
    "add_ground",
    "add_tube_nodes",
    "add_generic_ode2_tube",
    "add_beam_element_tube",
    "element_segments",
    "add_tube_supports",
    "add_rotor",
    "TubeRotorPart",
    "add_tube_rotor",
    "add_point_force",
    "add_two_per_rev_force",
    "add_sensors",
    "fem_node_sensor_name",
    "ModelHandle",
    "ode2_indices",
    "build_copies",
    "build_model",
    "default_perturbation",
    "beam_channels",
    "beam_history",
    "StationResponse",
    "station_response",
    "tip_history",
    "spin_angle_error",
    "SAMPLE_STROBOSCOPIC",
    "SAMPLE_EVERY_STEP",
    "SAMPLES",
    "ModelOptions",
    "TimeGrid",
    "SimulationResult",
    "RunStatus",
    "STROBOSCOPIC_WRITE_SHORTFALL",
    "solve",
    "simulate",
    "LinearizedBeamSystem",
    "BeamTubeLinearization",
    "linearized_beam_system",
    "beam_tube_linearization",
]
