"""Exudyn multibody model of the tube on sleeves with a rigid two-blade rotor at its tip.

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
    stiffness and modal damping of :func:`linear_models.fem.structure_matrices` on one
    ``NodeRigidBodyRxyz`` per beam node; the same mesh as the linear model.
``tube="beam_elements"``
    Exudyn's own ``ObjectBeamGeometricallyExact`` elements (shear-flexible, linear
    SE(3) interpolation) with the circular-tube section of the description; fully
    independent of :mod:`linear_models.fem`. Its section damping is not used (Exudyn
    reads it back as zero), so it is undamped unless lumped lateral dashpots are
    requested; :func:`beam_tube_linearization` returns the matching M, K, D.

Parts
-----
The model is assembled from pieces with one job each, all working on a ``MainSystem``
passed in (so k independent copies of tube + rotor can share one system and one solver
loop: call :func:`add_tube_rotor` k times):

* :func:`tube_layout` -- nodes, sleeves and the coordinate maps
  (:mod:`mbs_models.coordinate_map`: node coordinate, sign, plane and DOF kind of every
  beam / lateral coordinate, built once and kept in the handle);
* :func:`add_tube_nodes`, :func:`add_generic_ode2_tube` / :func:`add_beam_element_tube`,
  :func:`add_tube_supports` -- the tube;
* :func:`add_rotor` (rigid body + revolute joint) and :func:`add_drive` (:class:`Drive`:
  constant speed or a fixed blade angle);
* :func:`add_sensors` -- node sensors keyed by fem node, read back by :func:`beam_history`.

Node coordinates of ``NodeRigidBodyRxyz`` are (u_x, u_y, u_z, r_x, r_y, r_z); for small
rotations with r_x = 0, R = R_y(r_y) R_z(r_z) ~ I + [(0, r_y, r_z)]x, so r_y is the tilt
about y and r_z the tilt about z (sign table in :mod:`mbs_models.coordinate_map`);
y = S q with S a signed selection matrix; the GenericODE2 matrices are S^T X S.
Axial translations u_x and torsion r_x of every tube node and the lateral translations
at the sleeves are held by ``CoordinateConstraint``s to a ground node.

The rotor node has reference position (L, 0, 0); its first Tait-Bryan angle is the spin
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

import contextlib
import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any, Iterator, Sequence

import numpy as np

import exudyn as exu
import exudyn.itemInterface as eii
import exudyn.rigidBodyUtilities as erb

from physical_description import Description
from linear_models.fem import build_dof_map, structure_matrices

from .coordinate_map import CoordinateMap, fem_coordinate_map, lateral_coordinate_map, station_weights

__all__ = [
    "TUBE_GENERIC_ODE2",
    "TUBE_BEAM_ELEMENTS",
    "SimulationError",
    "SolverSettings",
    "BeamCoordinateMap",
    "ModelHandle",
    "SimulationResult",
    "LinearizedBeamSystem",
    "BeamTubeLinearization",
    "BeamTubeSection",
    "BEAM_ELEMENT_SOLVER",
    "build_model",
    "simulate",
    "default_perturbation",
    "linearized_beam_system",
    "beam_tube_linearization",
    "beam_tube_section",
    "speed_rad_s",
    "check_speed_rpm",
    "ModelInputError",
    "ModelStructureError",
    "TubeLayout",
    "tube_layout",
    "initial_node_state",
    "Drive",
    "DRIVE_CONSTANT_SPEED",
    "DRIVE_FIXED_ANGLE",
    "DRIVE_SPEED_RAMP",
    "add_drive",
    "add_ground",
    "add_tube_nodes",
    "add_generic_ode2_tube",
    "add_beam_element_tube",
    "add_tube_supports",
    "add_rotor",
    "TubeRotorPart",
    "add_tube_rotor",
    "add_sensors",
    "fem_node_sensor_name",
    "ode2_indices",
    "beam_history",
    "build_copies",
    "add_point_force",
    "StationResponse",
    "station_response",
    "RunStatus",
    "solve",
]

TUBE_GENERIC_ODE2 = "generic_ode2"
TUBE_BEAM_ELEMENTS = "beam_elements"
_TUBES = (TUBE_GENERIC_ODE2, TUBE_BEAM_ELEMENTS)

#: Default number of ObjectBeamGeometricallyExact elements; a prototype found >= 24
#: needed for the first natural frequency within 0.1 % (linear interpolation, from above).
DEFAULT_BEAM_ELEMENTS = 24
#: Shear correction factor of a thin-walled circular tube (Timoshenko: k = 1/2).
THIN_TUBE_SHEAR_FACTOR = 0.5
#: Poisson ratio used for the shear modulus of the beam-element tube (aluminium).
POISSON_RATIO = 0.33
#: A simulation whose beam displacement exceeds this multiple of the initial amplitude
#: is reported as diverging (the model is meant to stay linear).
DEFAULT_GROWTH_LIMIT = 1.0e4
#: Marker frame rotation: its columns are the marker axes in node coordinates; marker z
#: is node x (the tube / spin axis), marker x = node y, marker y = node z (det = +1).
_JOINT_FRAME = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])



class SimulationError(RuntimeError):
    """A multibody simulation failed or diverged; the message names speed and time."""


class ModelInputError(ValueError):
    """Bad input to the multibody model; the message names the option and its value."""


class ModelStructureError(RuntimeError):
    """The assembled model is not what this module built (an internal bug, not bad input)."""


def speed_rad_s(speed_rpm: float) -> float:
    """Rotor speed omega in rad/s from rpm."""
    return float(speed_rpm) * 2.0 * math.pi / 60.0


def check_speed_rpm(speed_rpm: float) -> float:
    """``speed_rpm`` as a float; :class:`ModelInputError` unless a finite number > 0."""
    try:
        v = float(speed_rpm)
    except (TypeError, ValueError) as exc:
        raise ModelInputError(f"speed_rpm = {speed_rpm!r}: expected a number > 0 (rpm)") from exc
    if not math.isfinite(v) or v <= 0.0:
        raise ModelInputError(f"speed_rpm = {speed_rpm!r}: must be a finite number > 0 (rpm)")
    return v


@contextlib.contextmanager
def _quiet_exudyn() -> Iterator[None]:
    """Silence Exudyn's console output while it runs (restored afterwards)."""
    cfg = exu.config
    old = cfg.printToConsole
    cfg.printToConsole = False
    try:
        yield
    finally:
        cfg.printToConsole = old


# --------------------------------------------------------------------------- settings
@dataclass(frozen=True)
class SolverSettings:
    """Implicit time-integration settings (Exudyn ``timeIntegration``).

    Attributes
    ----------
    use_newmark : Newmark mode of the generalized-alpha solver.
    newmark_beta, newmark_gamma : 1/4, 1/2 is the trapezoidal rule (no numerical damping).
    use_index2_constraints : velocity-level (index 2) constraints; index 3 with
        spectral radius 1 lost Newton convergence at speed in a prototype.
    spectral_radius : only used without Newmark (generalized alpha).
    use_modified_newton : reuse the Jacobian within a step.
    newton_absolute_tolerance, newton_relative_tolerance : Newton tolerances (None: Exudyn's).
        Measured at 1125 rpm, amplitude 1e-6 m: full Newton with Exudyn's defaults
        (1e-10 / 1e-8) stopped early and added an artificial energy decay of ~1e-5 per
        period; modified Newton with relative 1e-10 agrees with a 1e-13 reference to
        2e-9 (relative state error) and runs ~2x faster.
    max_newton_iterations : per step.
    adaptive_step : False so that a Newton failure is an error instead of a silent step cut.
    sparse_solver : Eigen's sparse LU instead of Exudyn's dense one. Needed for k copies
        in one system (:func:`build_copies`): dense LU grows as (k n)^3, measured (shared
        machine) 10 copies 27 s dense vs 5.5 s sparse for 6000 steps; one copy 0.54 vs 0.47 s.
    """

    use_newmark: bool = True
    newmark_beta: float = 0.25
    newmark_gamma: float = 0.5
    use_index2_constraints: bool = True
    spectral_radius: float = 1.0
    use_modified_newton: bool = True
    newton_absolute_tolerance: float | None = 1e-14
    newton_relative_tolerance: float | None = 1e-10
    max_newton_iterations: int = 25
    adaptive_step: bool = False
    sparse_solver: bool = False

    def apply(self, ss: Any) -> None:
        """Write these settings into an ``exu.SimulationSettings``."""
        ti = ss.timeIntegration
        ga = ti.generalizedAlpha
        ga.useNewmark = bool(self.use_newmark)
        ga.newmarkBeta = float(self.newmark_beta)
        ga.newmarkGamma = float(self.newmark_gamma)
        ga.useIndex2Constraints = bool(self.use_index2_constraints)
        ga.spectralRadius = float(self.spectral_radius)
        ga.computeInitialAccelerations = True
        ti.newton.useModifiedNewton = bool(self.use_modified_newton)
        if self.newton_absolute_tolerance is not None:
            ti.newton.absoluteTolerance = float(self.newton_absolute_tolerance)
        if self.newton_relative_tolerance is not None:
            ti.newton.relativeTolerance = float(self.newton_relative_tolerance)
        ti.newton.maxIterations = int(self.max_newton_iterations)
        ti.adaptiveStep = bool(self.adaptive_step)
        if self.sparse_solver:
            ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
        ti.verboseMode = 0
        ti.verboseModeFile = 0

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


#: What a prototype found for the beam-element tube: the element's residual floor is
#: ~1e-7, so Exudyn's default tolerances cannot be met (it silently cut the step).
#: Here (amplitude 1e-6 m, 24 elements, 1125 rpm) an absolute tolerance of 1e-9 converged
#: without step cuts (adaptive steps are off, so a failure would be an error) and agreed
#: to 1e-6 (relative) with the prototype's 1e-6 at the same speed.
BEAM_ELEMENT_SOLVER = SolverSettings(use_modified_newton=True, newton_absolute_tolerance=1e-9,
                                     newton_relative_tolerance=1e-10)


def _quiet_settings(solver: SolverSettings) -> Any:
    ss = exu.SimulationSettings()
    ss.solution.file.write = False
    ss.solution.restart.write = False
    ss.solution.sensors.writeHeader = False
    ss.solution.recordImagesInterval = -1
    ss.timeIntegration.verboseMode = 0
    ss.timeIntegration.verboseModeFile = 0
    ss.staticSolver.verboseMode = 0
    solver.apply(ss)
    return ss


# --------------------------------------------------------------------------- DOF map
#: The linear model's beam coordinates in the multibody model: one map class for the fem and
#: the lateral coordinates (:class:`mbs_models.coordinate_map.CoordinateMap`).
BeamCoordinateMap = CoordinateMap


# --------------------------------------------------------------------------- beam section
@dataclass(frozen=True)
class BeamTubeSection:
    """Section data of the circular tube for ``ObjectBeamGeometricallyExact``.

    Attributes
    ----------
    ea_n, ga_n, gj_n_m2, ei_y_n_m2, ei_z_n_m2 : stiffnesses (shear with k = 1/2).
    mass_per_length_kg_m : rho A + added mass.
    rotary_inertia_kg_m : rho I (bending) of the tube material (added mass is translational).
    """

    ea_n: float
    ga_n: float
    gj_n_m2: float
    ei_y_n_m2: float
    ei_z_n_m2: float
    mass_per_length_kg_m: float
    rotary_inertia_kg_m: float

    def to_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)


def beam_tube_section(desc: Description) -> BeamTubeSection:
    """Circular thin-walled tube section properties from the description."""
    t = desc.tube
    e = t.youngs_modulus_pa
    g = e / (2.0 * (1.0 + POISSON_RATIO))
    a = t.area_m2
    i = t.second_moment_m4
    return BeamTubeSection(
        ea_n=e * a,
        ga_n=THIN_TUBE_SHEAR_FACTOR * g * a,
        gj_n_m2=g * 2.0 * i,
        ei_y_n_m2=t.bending_stiffness_y_n_m2,
        ei_z_n_m2=t.bending_stiffness_z_n_m2,
        mass_per_length_kg_m=t.mass_per_length_kg_m,
        rotary_inertia_kg_m=t.density_kg_m3 * i,
    )


def _beam_mesh(desc: Description, n_elements: int) -> tuple[list[float], list[int]]:
    """Beam-element node positions containing every fem node; returns (x, index of fem nodes)."""
    dm = build_dof_map(desc)
    fem_x = list(dm.node_x_m)
    spans = list(zip(fem_x[:-1], fem_x[1:]))
    total = fem_x[-1] - fem_x[0]
    if n_elements < len(spans):
        raise ModelInputError(
            f"n_elements = {n_elements!r}: need at least one element per fem span ({len(spans)})"
        )
    counts = [max(1, int(round(n_elements * (b - a) / total))) for a, b in spans]
    # fix rounding so that the counts sum to n_elements: adjust the longest elements
    while sum(counts) != n_elements:
        lens = [(b - a) / c for (a, b), c in zip(spans, counts)]
        if sum(counts) < n_elements:
            counts[int(np.argmax(lens))] += 1
        else:
            cand = [j for j in range(len(counts)) if counts[j] > 1]
            counts[min(cand, key=lambda j: lens[j])] -= 1
    xs = [fem_x[0]]
    fem_idx = [0]
    for (a, b), c in zip(spans, counts):
        for j in range(1, c + 1):
            xs.append(a + (b - a) * j / c)
        fem_idx.append(len(xs) - 1)
    return xs, fem_idx


# --------------------------------------------------------------------------- layout
@dataclass(frozen=True)
class TubeLayout:
    """Geometry and coordinate maps of one tube, decided before anything is added to Exudyn.

    Attributes
    ----------
    tube : ``"generic_ode2"`` or ``"beam_elements"``.
    node_x_m : axial positions of the multibody tube nodes, m.
    tube_node_of_fem_node : tube node at every fem node of :func:`linear_models.fem.build_dof_map`.
    sleeve_nodes : tube nodes whose lateral translations are held.
    beam_map : the linear model's beam coordinates (fem nodes).
    lateral_map : every lateral coordinate of every tube node (fem ordering convention).
    """

    tube: str
    node_x_m: tuple[float, ...]
    tube_node_of_fem_node: tuple[int, ...]
    sleeve_nodes: frozenset[int]
    beam_map: CoordinateMap
    lateral_map: CoordinateMap

    @property
    def n_nodes(self) -> int:
        return len(self.node_x_m)


def tube_layout(desc: Description, tube: str = TUBE_GENERIC_ODE2,
                n_elements: int = DEFAULT_BEAM_ELEMENTS) -> TubeLayout:
    """Tube nodes and coordinate maps: the fem mesh (GenericODE2) or a refinement of it (beam elements)."""
    if tube not in _TUBES:
        raise ModelInputError(f"tube = {tube!r}: expected one of {', '.join(_TUBES)}")
    dm = build_dof_map(desc)
    if tube == TUBE_GENERIC_ODE2:
        node_x, fem_nodes = list(dm.node_x_m), list(range(dm.n_nodes))
    else:
        if isinstance(n_elements, bool) or not isinstance(n_elements, (int, np.integer)):
            raise ModelInputError(f"n_elements = {n_elements!r}: expected a whole number")
        node_x, fem_nodes = _beam_mesh(desc, int(n_elements))
    sleeves = frozenset(fem_nodes[k] for k in dm.sleeve_nodes)
    return TubeLayout(tube=tube, node_x_m=tuple(float(x) for x in node_x), tube_node_of_fem_node=tuple(fem_nodes),
                      sleeve_nodes=sleeves, beam_map=fem_coordinate_map(desc, fem_nodes),
                      lateral_map=lateral_coordinate_map(node_x, set(sleeves)))


def _check_beam_state(state: Any, n: int) -> tuple[np.ndarray, np.ndarray]:
    if state is None:
        return np.zeros(n), np.zeros(n)
    try:
        y0, yd0 = state
    except (TypeError, ValueError) as exc:
        raise ModelInputError("initial state: expected a pair (y0, ydot0) of beam-coordinate vectors") from exc
    y0 = np.asarray(y0, dtype=float).reshape(-1)
    yd0 = np.asarray(yd0, dtype=float).reshape(-1)
    if y0.shape != (n,) or yd0.shape != (n,):
        raise ModelInputError(
            f"initial state: y0 and ydot0 must have {n} beam coordinates, got {y0.shape[0]} and {yd0.shape[0]}"
        )
    if not (np.all(np.isfinite(y0)) and np.all(np.isfinite(yd0))):
        raise ModelInputError("initial state: y0 and ydot0 must be finite")
    return y0, yd0


def initial_node_state(layout: TubeLayout, initial_state: Any) -> tuple[np.ndarray, np.ndarray]:
    """Coordinates and velocities (6 per tube node) from a beam state.

    ``initial_state`` is (y0, ydot0) in the beam coordinates, or -- beam-element tube only --
    in the tube's own lateral coordinates (``layout.lateral_map``; e.g. an exact mode).
    A beam state of the beam-element tube is interpolated linearly between the fem nodes
    (enough for a tiny perturbation); sleeve translations stay zero.
    """
    bmap, lmap, n = layout.beam_map, layout.lateral_map, layout.n_nodes
    lateral_given = (layout.tube == TUBE_BEAM_ELEMENTS and initial_state is not None
                     and np.size(initial_state[0]) == lmap.n_dof != bmap.n_dof)
    cmap = lmap if lateral_given else bmap
    y0, yd0 = _check_beam_state(initial_state, cmap.n_dof)
    smat = cmap.selection(n)
    q0, qd0 = smat.T @ y0, smat.T @ yd0
    if layout.tube == TUBE_BEAM_ELEMENTS and not lateral_given:
        fem_x = [layout.node_x_m[k] for k in layout.tube_node_of_fem_node]
        for c in (1, 2, 4, 5):
            for vec in (q0, qd0):
                vals = np.array([vec[6 * k + c] for k in layout.tube_node_of_fem_node])
                vec[c::6] = np.interp(layout.node_x_m, fem_x, vals)
        for k in layout.sleeve_nodes:
            for vec in (q0, qd0):
                vec[6 * k + 1] = vec[6 * k + 2] = 0.0
    return q0, qd0


# --------------------------------------------------------------------------- drive
DRIVE_CONSTANT_SPEED = "constant_speed"
DRIVE_FIXED_ANGLE = "fixed_angle"
DRIVE_SPEED_RAMP = "speed_ramp"
_DRIVES = (DRIVE_CONSTANT_SPEED, DRIVE_FIXED_ANGLE, DRIVE_SPEED_RAMP)


@dataclass(frozen=True)
class Drive:
    """How the rotor spin psi is held relative to the tube tip.

    ``constant_speed``: a velocity-level ``CoordinateConstraint`` between the r_x
    coordinates of rotor and tip with offset omega, psi(t) = psi_0 + omega t exactly.
    ``fixed_angle``: a position-level one, the rotor at rest at psi_0.
    ``speed_ramp``: the velocity-level constraint with a symbolic ``offsetUserFunction_t``
    (``exudyn.symbolic``, evaluated in C++, no Python in the solver loop):
    omega(t) = omega_0 + (omega_1 - omega_0) min(t / T_ramp, 1), so psi(t) = psi_0 + int omega dt
    (:meth:`angle_at`); measured: the spin follows the closed form to 8e-13 rad over 1 s.

    Attributes
    ----------
    mode : :data:`DRIVE_CONSTANT_SPEED`, :data:`DRIVE_FIXED_ANGLE` or :data:`DRIVE_SPEED_RAMP`.
    speed_rad_s : omega (the start speed omega_0 of a ramp; 0 for a fixed angle).
    angle_rad : psi_0, angle of the J1 = J_m - dJ principal axis from y at t = 0.
    final_speed_rad_s, ramp_s : omega_1 and T_ramp of a ramp (unused otherwise).
    """

    mode: str = DRIVE_CONSTANT_SPEED
    speed_rad_s: float = 0.0
    angle_rad: float = 0.0
    final_speed_rad_s: float = 0.0
    ramp_s: float = 0.0

    def __post_init__(self) -> None:
        if self.mode not in _DRIVES:
            raise ModelInputError(f"drive mode = {self.mode!r}: expected one of {', '.join(_DRIVES)}")
        for name in ("speed_rad_s", "angle_rad", "final_speed_rad_s", "ramp_s"):
            if not math.isfinite(getattr(self, name)):
                raise ModelInputError(f"{name} = {getattr(self, name)!r}: must be finite")
        if self.mode == DRIVE_FIXED_ANGLE and self.speed_rad_s != 0.0:
            raise ModelInputError(f"speed_rad_s = {self.speed_rad_s!r}: a fixed-angle drive has speed 0")
        if self.mode == DRIVE_SPEED_RAMP and not self.ramp_s > 0.0:
            raise ModelInputError(f"ramp_s = {self.ramp_s!r}: a speed ramp needs a duration > 0 (s)")

    @property
    def spin_rate_rad_s(self) -> float:
        """Initial relative spin rate psi'(0)."""
        return 0.0 if self.mode == DRIVE_FIXED_ANGLE else float(self.speed_rad_s)

    def angle_at(self, t_s: np.ndarray) -> np.ndarray:
        """psi(t) = psi_0 + int_0^t omega dt of this drive, rad."""
        t = np.asarray(t_s, dtype=float)
        w0 = self.spin_rate_rad_s
        if self.mode != DRIVE_SPEED_RAMP:
            return self.angle_rad + w0 * t
        dw, tr = self.final_speed_rad_s - w0, self.ramp_s
        ramp = w0 * t + dw * np.minimum(t, tr) ** 2 / (2 * tr) + dw * np.maximum(t - tr, 0.0)
        return self.angle_rad + ramp

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def _ramp_speed_function(drive: Drive) -> Any:
    """omega(t) of a ramp as an Exudyn symbolic ``offsetUserFunction_t`` expression."""
    w0, dw, tr = drive.speed_rad_s, drive.final_speed_rad_s - drive.speed_rad_s, drive.ramp_s

    def offset_t(mbs: Any, t: Any, item_number: Any, l_offset: Any) -> Any:
        return w0 + dw * exu.symbolic.min(t / tr, 1.0)

    return offset_t


def add_drive(mbs: Any, tip_node: int, rotor_node: int, drive: Drive, spin_angle_rad: float) -> tuple[int, Any]:
    """Add the spin constraint of ``drive``; ``spin_angle_rad`` is the rotor's initial r_x.

    Returns (object number, symbolic user function or None); the caller must keep the
    user function alive as long as the system (Exudyn holds only its expression tree).
    """
    from exudyn.advancedUtilities import CreateSymbolicUserFunction

    ms_tip = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=tip_node, coordinate=3))
    ms_rot = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=rotor_node, coordinate=3))
    if drive.mode == DRIVE_FIXED_ANGLE:
        return int(mbs.AddObject(eii.ObjectConnectorCoordinate(markerNumbers=[ms_tip, ms_rot],
                                                               offset=float(spin_angle_rad)))), None
    obj = mbs.AddObject(eii.ObjectConnectorCoordinate(markerNumbers=[ms_tip, ms_rot], velocityLevel=True,
                                                      offset=float(drive.speed_rad_s)))
    if drive.mode != DRIVE_SPEED_RAMP:
        return int(obj), None
    uf = CreateSymbolicUserFunction(mbs, _ramp_speed_function(drive), "offsetUserFunction_t", obj)
    mbs.SetObjectParameter(obj, "offsetUserFunction_t", uf)
    return int(obj), uf


# --------------------------------------------------------------------------- parts
def _rotor_initial(tip_q: np.ndarray, tip_qd: np.ndarray, psi0: float, omega: float) -> tuple[list[float], list[float]]:
    """Rotor node coordinates/velocities consistent with the revolute joint and the drive.

    Orientation: R_rotor = R_tip R_x(psi0); translations equal the tip's. Velocities:
    spin rate = tip r_x rate + omega (the drive constraint); the two remaining Tait-Bryan
    rates make the relative angular velocity parallel to the joint axis R_tip e_x.
    """
    r_tip = erb.RotXYZ2RotationMatrix(tip_q[3:6])
    r_rot = r_tip @ erb.RotXYZ2RotationMatrix([psi0, 0.0, 0.0])
    ang = np.asarray(erb.RotationMatrix2RotXYZ(r_rot), dtype=float)
    # keep the spin angle on the branch of psi0
    ang[0] = psi0 + (ang[0] - psi0 + math.pi) % (2 * math.pi) - math.pi
    w_tip = erb.RotXYZ2G(tip_q[3:6]) @ tip_qd[3:6]
    g_rot = erb.RotXYZ2G(ang)
    a_dot = tip_qd[3] + omega
    perp = r_tip[:, 1:3]  # joint-perpendicular axes
    lhs = perp.T @ g_rot[:, 1:3]
    rhs = perp.T @ (w_tip - g_rot[:, 0] * a_dot)
    bc_dot = np.linalg.solve(lhs, rhs)
    q = [float(tip_q[0]), float(tip_q[1]), float(tip_q[2]), *map(float, ang)]
    qd = [float(tip_qd[0]), float(tip_qd[1]), float(tip_qd[2]), float(a_dot), float(bc_dot[0]), float(bc_dot[1])]
    return q, qd


def add_ground(mbs: Any) -> int:
    """A ground node and the coordinate marker every support and dashpot attaches to."""
    ground = mbs.AddNode(eii.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    return int(mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=ground, coordinate=0)))


def add_tube_nodes(mbs: Any, layout: TubeLayout, q0: np.ndarray, qd0: np.ndarray) -> list[int]:
    """One ``NodeRigidBodyRxyz`` per tube node with the given initial coordinates / velocities."""
    return [int(mbs.AddNode(eii.NodeRigidBodyRxyz(
        referenceCoordinates=[x, 0.0, 0.0, 0.0, 0.0, 0.0],
        initialCoordinates=[float(v) for v in q0[6 * k:6 * k + 6]],
        initialVelocities=[float(v) for v in qd0[6 * k:6 * k + 6]])))
        for k, x in enumerate(layout.node_x_m)]


def add_generic_ode2_tube(mbs: Any, desc: Description, layout: TubeLayout, nodes: list[int],
                          include_damping: bool, structure: Any = None) -> int:
    """The fem tube as one ``ObjectGenericODE2``: M, K, D of :func:`linear_models.fem.structure_matrices`, S^T X S.

    ``structure`` may pass precomputed :class:`linear_models.fem.StructureMatrices` (e.g.
    when k copies of the tube go into one system).
    """
    s = structure if structure is not None else structure_matrices(desc)
    smat = layout.beam_map.selection(layout.n_nodes)
    damping = s.damping if include_damping else np.zeros_like(s.damping)
    return int(mbs.AddObject(eii.ObjectGenericODE2(
        nodeNumbers=nodes, massMatrix=smat.T @ s.mass_tube @ smat, stiffnessMatrix=smat.T @ s.stiffness @ smat,
        dampingMatrix=smat.T @ damping @ smat)))


def add_beam_element_tube(mbs: Any, desc: Description, layout: TubeLayout, nodes: list[int], m_ground: int,
                          lateral_dashpot_n_s_m: float) -> None:
    """``ObjectBeamGeometricallyExact`` elements between the tube nodes, plus lumped lateral dashpots."""
    sec = beam_tube_section(desc)
    bs = exu.BeamSection()
    bs.stiffnessMatrix = np.diag([sec.ea_n, sec.ga_n, sec.ga_n, sec.gj_n_m2, sec.ei_y_n_m2, sec.ei_z_n_m2])
    bs.dampingMatrix = np.zeros((6, 6))
    bs.massPerLength = sec.mass_per_length_kg_m
    ri = sec.rotary_inertia_kg_m
    bs.inertia = np.diag([2.0 * ri, ri, ri])
    x = layout.node_x_m
    for k in range(layout.n_nodes - 1):
        mbs.AddObject(eii.ObjectBeamGeometricallyExact(
            nodeNumbers=[nodes[k], nodes[k + 1]], length=x[k + 1] - x[k], sectionData=bs))
    if lateral_dashpot_n_s_m > 0.0:
        for k in range(layout.n_nodes):
            if k in layout.sleeve_nodes:
                continue
            for c in (1, 2):
                mk = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=nodes[k], coordinate=c))
                mbs.AddObject(eii.ObjectConnectorCoordinateSpringDamper(
                    markerNumbers=[m_ground, mk], stiffness=0.0, damping=lateral_dashpot_n_s_m))


def add_tube_supports(mbs: Any, layout: TubeLayout, nodes: list[int], m_ground: int) -> None:
    """Hold axial translation and torsion of every tube node, lateral translations at the sleeves."""
    for k, node in enumerate(nodes):
        held = (0, 3, 1, 2) if k in layout.sleeve_nodes else (0, 3)
        for c in held:
            mk = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=c))
            mbs.AddObject(eii.ObjectConnectorCoordinate(markerNumbers=[m_ground, mk]))


def add_rotor(mbs: Any, desc: Description, layout: TubeLayout, tip_node: int, tip_q: np.ndarray,
              tip_qd: np.ndarray, drive: Drive, unbalance_kg_m: float = 0.0) -> tuple[int, int, Any]:
    """Rigid rotor on its own node, revolute joint to the tube tip and the spin drive.

    Returns (rotor node, rotor body, the drive's symbolic user function or None). Principal
    inertias (J_e, J_m - dJ, J_m + dJ) about the centre of mass; the joint frames are rotated
    so that their local z is the node x axis (:data:`_JOINT_FRAME`).

    ``unbalance_kg_m`` U = m e puts the centre of mass at e = U / m along the rotor's J1 axis
    (local y, at angle psi from the tube's y): a static unbalance, the 1x forcing
    m e omega^2. Exudyn takes the inertia about the node, so the parallel-axis terms
    m e^2 are added to J_xx and J_zz.
    """
    r = desc.rotor
    if not math.isfinite(unbalance_kg_m):
        raise ModelInputError(f"unbalance_kg_m = {unbalance_kg_m!r}: must be finite")
    rq, rqd = _rotor_initial(tip_q, tip_qd, float(drive.angle_rad), drive.spin_rate_rad_s)
    rotor_node = int(mbs.AddNode(eii.NodeRigidBodyRxyz(
        referenceCoordinates=[layout.node_x_m[-1], 0.0, 0.0, 0.0, 0.0, 0.0],
        initialCoordinates=rq, initialVelocities=rqd)))
    j1, j2 = r.tilt_inertias_kg_m2
    body = {"nodeNumber": rotor_node, "mass": r.mass_kg, "inertia": [r.polar_inertia_kg_m2, j1, j2, 0.0, 0.0, 0.0]}
    if unbalance_kg_m != 0.0:
        e = float(unbalance_kg_m) / r.mass_kg
        me2 = r.mass_kg * e * e
        body.update(inertia=[r.polar_inertia_kg_m2 + me2, j1, j2 + me2, 0.0, 0.0, 0.0], centerOfMass=[0.0, e, 0.0])
    rotor_body = int(mbs.AddObject(eii.ObjectRigidBody(**body)))
    m_tip = mbs.AddMarker(eii.MarkerNodeRigid(nodeNumber=tip_node, localHT=exu.HT(rotation=_JOINT_FRAME)))
    m_rot = mbs.AddMarker(eii.MarkerNodeRigid(nodeNumber=rotor_node, localHT=exu.HT(rotation=_JOINT_FRAME)))
    mbs.AddObject(eii.ObjectJointRevoluteZ(markerNumbers=[m_tip, m_rot]))
    _, user_function = add_drive(mbs, tip_node, rotor_node, drive, rq[3])
    return rotor_node, rotor_body, user_function


@dataclass(frozen=True)
class TubeRotorPart:
    """One tube + rotor added to a ``MainSystem`` (k copies may share one system and solver loop)."""

    layout: TubeLayout
    tube_nodes: tuple[int, ...]
    rotor_node: int
    rotor_body: int
    user_functions: tuple[Any, ...] = ()  # symbolic functions the system uses: kept alive here


def add_tube_rotor(mbs: Any, m_ground: int, desc: Description, layout: TubeLayout, initial_state: Any,
                   drive: Drive, *, include_damping: bool = True, lateral_dashpot_n_s_m: float = 0.0,
                   structure: Any = None, unbalance_kg_m: float = 0.0) -> TubeRotorPart:
    """Add one complete tube with supports, rotor, joint and drive; independent of anything else in ``mbs``."""
    if not (math.isfinite(lateral_dashpot_n_s_m) and lateral_dashpot_n_s_m >= 0):
        raise ModelInputError(f"lateral_dashpot_n_s_m = {lateral_dashpot_n_s_m!r}: must be finite and >= 0")
    q0, qd0 = initial_node_state(layout, initial_state)
    nodes = add_tube_nodes(mbs, layout, q0, qd0)
    if layout.tube == TUBE_GENERIC_ODE2:
        add_generic_ode2_tube(mbs, desc, layout, nodes, include_damping, structure)
    else:
        add_beam_element_tube(mbs, desc, layout, nodes, m_ground, lateral_dashpot_n_s_m)
    add_tube_supports(mbs, layout, nodes, m_ground)
    rotor_node, rotor_body, uf = add_rotor(mbs, desc, layout, nodes[-1], q0[-6:], qd0[-6:], drive, unbalance_kg_m)
    return TubeRotorPart(layout=layout, tube_nodes=tuple(nodes), rotor_node=rotor_node, rotor_body=rotor_body,
                         user_functions=() if uf is None else (uf,))


# --------------------------------------------------------------------------- loads
def _half_sine_function(amplitude_n: float, pulse_s: float) -> Any:
    """F(t) = F0 sin(pi t / tau) for t < tau, else 0, as an Exudyn symbolic ``loadUserFunction``."""
    esym = exu.symbolic

    def load(mbs: Any, t: Any, load_value: Any) -> Any:
        return esym.IfThenElse(t < pulse_s, amplitude_n * esym.sin(math.pi * t / pulse_s), esym.Real(0.0))

    return load


def add_point_force(mbs: Any, part: TubeRotorPart, x_m: float, plane: int, amplitude_n: float,
                    pulse_s: float) -> tuple[Any, ...]:
    """A lateral point force at station ``x_m`` with a half-sine pulse (a hammer blow), no Python callback.

    The force is distributed on the element's nodal coordinates by the Hermite shape
    functions (work-consistent: Q_i = N_i(x) F, :func:`mbs_models.coordinate_map.station_weights`),
    one ``LoadCoordinate`` with a symbolic time function per coordinate. GenericODE2 tube only.
    Returns the symbolic functions (keep them alive as long as the system).
    """
    if part.layout.tube != TUBE_GENERIC_ODE2:
        raise ModelInputError(f"tube = {part.layout.tube!r}: point forces between nodes need '{TUBE_GENERIC_ODE2}'")
    if not (math.isfinite(pulse_s) and pulse_s > 0) or not math.isfinite(amplitude_n):
        raise ModelInputError(f"pulse_s = {pulse_s!r}, amplitude_n = {amplitude_n!r}: need a finite force and "
                              "a pulse > 0 s")
    from exudyn.advancedUtilities import CreateSymbolicUserFunction

    bmap = part.layout.beam_map
    keep = []
    for i, wi in enumerate(station_weights(bmap, x_m, plane)):
        if wi == 0.0:
            continue
        node = part.tube_nodes[bmap.tube_node_of_dof[i]]
        mk = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=bmap.coordinate_of_dof[i]))
        ld = mbs.AddLoad(eii.LoadCoordinate(markerNumber=mk, load=0.0))
        uf = CreateSymbolicUserFunction(mbs, _half_sine_function(bmap.sign_of_dof[i] * wi * amplitude_n, pulse_s),
                                        "loadUserFunction", ld)
        mbs.SetLoadParameter(ld, "loadUserFunction", uf)
        keep.append(uf)
    return tuple(keep)


# --------------------------------------------------------------------------- sensors
def fem_node_sensor_name(kind: str, fem_node: int) -> str:
    """Name of the node sensor (``kind`` "q", "qd" or "qdd") at fem node ``fem_node``."""
    return f"{kind}{fem_node}"


def add_sensors(mbs: Any, part: TubeRotorPart, *, node_sensors: bool, tip_sensors: bool,
                accelerations: bool = False) -> dict[str, int]:
    """Internally stored node sensors: coordinates and velocities at every fem node, the rotor, the tip.

    ``accelerations`` adds the coordinate accelerations at the fem nodes (``"qdd"``, for
    :func:`station_response`). Sensors are keyed by fem node (:func:`fem_node_sensor_name`), so the beam coordinate i
    reads column ``coordinate_of_dof[i]`` of the sensor at ``beam_map.node_of_dof[i]``; a
    station at any x combines them with :func:`mbs_models.coordinate_map.station_weights`.
    """
    ovt = exu.OutputVariableType
    sensors: dict[str, int] = {}

    def node_sensor(node: int, var: Any) -> int:
        return int(mbs.AddSensor(eii.SensorNode(nodeNumber=node, storeInternal=True, outputVariableType=var)))

    if node_sensors:
        for j, k in enumerate(part.layout.tube_node_of_fem_node):
            sensors[fem_node_sensor_name("q", j)] = node_sensor(part.tube_nodes[k], ovt.Coordinates)
            sensors[fem_node_sensor_name("qd", j)] = node_sensor(part.tube_nodes[k], ovt.Coordinates_t)
            if accelerations:
                sensors[fem_node_sensor_name("qdd", j)] = node_sensor(part.tube_nodes[k], ovt.Coordinates_tt)
        sensors["spin"] = node_sensor(part.rotor_node, ovt.Coordinates)
    if tip_sensors:
        sensors["tip_displacement"] = node_sensor(part.tube_nodes[-1], ovt.Displacement)
        sensors["tip_acceleration"] = node_sensor(part.tube_nodes[-1], ovt.Acceleration)
    return sensors


# --------------------------------------------------------------------------- handle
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
    """

    system_container: Any
    mbs: Any
    part: TubeRotorPart
    drive: Drive
    beam_ode2_index: np.ndarray
    lateral_ode2_index: np.ndarray
    sensors: dict[str, int] = field(default_factory=dict)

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
                 accelerations: bool = False, unbalance_kg_m: float = 0.0) -> tuple[ModelHandle, ...]:
    """k independent tube + rotor copies in ONE assembled Exudyn system, one per initial state.

    The copies share only the ground; one :func:`solve` on any of the handles integrates all
    k trajectories in one solver loop (what a multi-trajectory identification needs). Each
    handle reads its own copy (its own nodes, ODE2 indices and sensors).
    """
    if len(initial_states) < 1:
        raise ModelInputError("initial_states: need at least one copy")
    layout = tube_layout(desc, tube, n_elements)
    structure = structure_matrices(desc) if tube == TUBE_GENERIC_ODE2 else None
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    m_ground = add_ground(mbs)
    parts, sensors = [], []
    for state in initial_states:
        part = add_tube_rotor(mbs, m_ground, desc, layout, state, drive, include_damping=include_damping,
                              lateral_dashpot_n_s_m=lateral_dashpot_n_s_m, structure=structure,
                              unbalance_kg_m=unbalance_kg_m)
        parts.append(part)
        sensors.append(add_sensors(mbs, part, node_sensors=node_sensors, tip_sensors=tip_sensors,
                                   accelerations=accelerations))
    with _quiet_exudyn():
        mbs.Assemble()
    return tuple(ModelHandle(system_container=sc, mbs=mbs, part=part, drive=drive,
                             beam_ode2_index=ode2_indices(mbs, part, layout.beam_map),
                             lateral_ode2_index=ode2_indices(mbs, part, layout.lateral_map), sensors=sens)
                 for part, sens in zip(parts, sensors))


def _build(desc: Description, drive: Drive, *, initial_state: Any, **options: Any) -> ModelHandle:
    """The single-copy model (see :func:`build_copies` for the options)."""
    return build_copies(desc, drive, [initial_state], **options)[0]


def build_model(desc: Description, speed_rpm: float, *, initial_state: Any = None,
                rotor_angle_rad: float = 0.0, tube: str = TUBE_GENERIC_ODE2,
                n_elements: int = DEFAULT_BEAM_ELEMENTS, include_damping: bool = True,
                lateral_dashpot_n_s_m: float = 0.0, tip_sensors: bool = True,
                accelerations: bool = False) -> ModelHandle:
    """Build and assemble the multibody model at constant rotor speed.

    Parameters
    ----------
    desc : physical description.
    speed_rpm : rotor speed, rpm (> 0).
    initial_state : (y0, ydot0) in the beam coordinates (m, rad; m/s, rad/s), or None (rest).
    rotor_angle_rad : psi_0, angle of the J1 = J_m - dJ principal axis from y at t = 0.
    tube : ``"generic_ode2"`` (fem matrices) or ``"beam_elements"`` (Exudyn beams).
    n_elements : number of beam elements (``tube="beam_elements"`` only).
    include_damping : GenericODE2 tube: use the modal damping matrix of the description.
    lateral_dashpot_n_s_m : beam-element tube: lumped lateral dashpots to ground at every
        non-sleeve node (N s/m); the element's own section damping is not used.
    tip_sensors : add tip displacement / acceleration sensors.
    accelerations : add coordinate-acceleration sensors at the fem nodes (:func:`station_response`).

    Returns
    -------
    ModelHandle

    Raises
    ------
    ModelInputError
        ``speed_rpm <= 0`` or a malformed initial state / option.
    """
    drive = Drive(DRIVE_CONSTANT_SPEED, speed_rad_s(check_speed_rpm(speed_rpm)), float(rotor_angle_rad))
    return _build(desc, drive, initial_state=initial_state, tube=tube, n_elements=n_elements,
                  include_damping=include_damping, lateral_dashpot_n_s_m=lateral_dashpot_n_s_m,
                  tip_sensors=tip_sensors, node_sensors=True, accelerations=accelerations)


def default_perturbation(desc: Description, amplitude_m: float = 1e-6, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A tiny pseudo-random initial beam state that excites every mode.

    Displacements ~ ``amplitude_m``, slopes ~ ``amplitude_m`` / m, velocities
    ~ ``amplitude_m`` * 2 pi * 20 Hz; deterministic for a given ``seed``.
    """
    dm = build_dof_map(desc)
    rng = np.random.default_rng(seed)
    y0 = amplitude_m * rng.uniform(-1.0, 1.0, dm.n_dof)
    yd0 = amplitude_m * 2 * math.pi * 20.0 * rng.uniform(-1.0, 1.0, dm.n_dof)
    return y0, yd0


# --------------------------------------------------------------------------- simulate
@dataclass(frozen=True)
class SimulationResult:
    """Time response of the multibody model in the linear model's beam coordinates.

    Attributes
    ----------
    speed_rpm, omega_rad_s : rotor speed.
    tube : tube variant.
    parameter_period_s : T_P = pi / omega.
    step_s : time step (T_P / steps_per_period exactly).
    steps_per_period : steps per T_P.
    n_steps : steps taken.
    duration_s : simulated time n_steps * step_s.
    sample : ``"stroboscopic"`` or ``"every_step"``.
    times_s : sample times (k T_P for stroboscopic).
    displacements : (n_samples, n_dof) beam displacements/slopes y (m, rad).
    velocities : (n_samples, n_dof) y' (m/s, rad/s).
    labels : beam DOF names.
    tip_times_s, tip_displacement_m, tip_acceleration_m_s2 : every stored step, (n, 2) (y, z)
        of the tip node (empty if no tip sensors): every step, or only t = k T_P when
        ``stored_every_step`` is False.
    spin_angle_error_rad : max |psi(t) - psi_0 - omega t| over the run.
    initial_amplitude : max |y0| over the displacement-type beam DOFs (m).
    max_amplitude : max |y| over the stored samples (displacement DOFs, m).
    solver : the settings used.
    success, message : solver status.
    wall_time_s : solver wall time; steps_per_second = n_steps / wall_time_s.
    stored_every_step : False if the sensors were written at t = k T_P only
        (``simulate(..., store_every_step=False)``).
    """

    speed_rpm: float
    omega_rad_s: float
    tube: str
    parameter_period_s: float
    step_s: float
    steps_per_period: int
    n_steps: int
    duration_s: float
    sample: str
    times_s: np.ndarray
    displacements: np.ndarray
    velocities: np.ndarray
    labels: tuple[str, ...]
    tip_times_s: np.ndarray
    tip_displacement_m: np.ndarray
    tip_acceleration_m_s2: np.ndarray
    spin_angle_error_rad: float
    initial_amplitude: float
    max_amplitude: float
    solver: SolverSettings
    success: bool
    message: str
    wall_time_s: float
    stored_every_step: bool = True

    @property
    def tip_stroboscopic_m(self) -> np.ndarray:
        """(n_samples, 2) tip displacement (y, z) at t = k T_P, however the run was stored."""
        return self.tip_displacement_m if not self.stored_every_step else self.tip_displacement_m[::self.steps_per_period]

    @property
    def steps_per_second(self) -> float:
        return self.n_steps / self.wall_time_s if self.wall_time_s > 0 else float("inf")

    @property
    def states(self) -> np.ndarray:
        """(n_samples, 2 n_dof) states x = [y, y']."""
        return np.hstack([self.displacements, self.velocities])

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray):
                v = v.tolist()
            elif isinstance(v, SolverSettings):
                v = v.to_dict()
            elif isinstance(v, tuple):
                v = list(v)
            out[f.name] = v
        out["steps_per_second"] = self.steps_per_second
        return out


def _resolve_steps(period: float, duration_s: float, step_s: float | None,
                   steps_per_period: int | None) -> tuple[int, int]:
    if (step_s is None) == (steps_per_period is None):
        raise ModelInputError("give exactly one of step_s and steps_per_period")
    if steps_per_period is not None:
        if isinstance(steps_per_period, bool) or int(steps_per_period) != steps_per_period or steps_per_period < 1:
            raise ModelInputError(f"steps_per_period = {steps_per_period!r}: expected a whole number >= 1")
        n_per = int(steps_per_period)
    else:
        if not math.isfinite(step_s) or step_s <= 0:
            raise ModelInputError(f"step_s = {step_s!r}: must be a finite number > 0 (s)")
        n_per = max(1, int(round(period / step_s)))
    if not math.isfinite(duration_s) or duration_s <= 0:
        raise ModelInputError(f"duration_s = {duration_s!r}: must be a finite number > 0 (s)")
    h = period / n_per
    n_steps = max(1, int(round(duration_s / h)))
    return n_per, n_steps


@dataclass(frozen=True)
class RunStatus:
    """What the solver did: status, the time it reached and (if Exudyn raised) the cause."""

    ok: bool
    message: str
    t_reached_s: float
    wall_time_s: float
    cause: BaseException | None = None


#: Sensors written once per T_P get the write period T_P (1 - this). Exudyn schedules the
#: next write at the previous *scheduled* time plus the period and writes at the first step
#: at or after it, so a period of exactly T_P skips a step now and then by round-off, and
#: T_P - h/2 drifts by h/2 per write (measured: sample 2 at 1.995 T_P). T_P (1 - 1e-9) wrote
#: exactly at every k T_P (to 3e-14 T_P) for 15-200 periods of 50-400 steps; it stays
#: exact while periods * steps_per_period < 1e9.
STROBOSCOPIC_WRITE_SHORTFALL = 1e-9


def solve(handle: ModelHandle, solver: SolverSettings, n_steps: int, h: float, *,
          write_period_s: float | None = None) -> RunStatus:
    """Run ``SolveDynamic`` for ``n_steps`` steps of ``h``.

    Sensors are stored every step, or every ``write_period_s`` (the first step at or after
    each scheduled write; see :data:`STROBOSCOPIC_WRITE_SHORTFALL`). Storing the eleven
    sensors every step costs little: 3000 steps at 1290 rpm, CPU time, min of 4 interleaved
    runs on a shared machine: 0.206 s every step, 0.199 s once per T_P, 0.200 s without
    sensors (a first, non-interleaved measurement that suggested 22 % was load noise).
    """
    ss = _quiet_settings(solver)
    ti = ss.timeIntegration
    ti.numberOfSteps = n_steps
    ti.endTime = n_steps * h
    ti.startTime = 0.0
    ti.initialStepSize = h
    ti.minimumStepSize = h * 1e-3
    # h / 2: every step (Exudyn writes at most once per step)
    ss.solution.sensors.writePeriod = h * 0.5 if write_period_s is None else float(write_period_s)
    mbs = handle.mbs
    t0 = time.perf_counter()
    try:
        with _quiet_exudyn():
            ok = bool(mbs.SolveDynamic(ss, showHints=False, showCausingItems=False))
    except Exception as exc:  # noqa: BLE001 - Exudyn raises on singular Jacobians etc.; kept as the cause
        return RunStatus(False, f"Exudyn raised {type(exc).__name__}: {exc}", float(mbs.systemData.GetTime()),
                    time.perf_counter() - t0, exc)
    msg = "ok" if ok else "Newton iteration failed (Exudyn SolveDynamic returned False)"
    return RunStatus(ok, msg, float(mbs.systemData.GetTime()), time.perf_counter() - t0)


def _beam_channels(handle: ModelHandle, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """(times, values) of the beam coordinates from the fem-node sensors ``kind`` ("q", "qd", "qdd")."""
    mbs, bmap = handle.mbs, handle.beam_map
    data = [np.asarray(mbs.GetSensorStoredData(handle.sensors[fem_node_sensor_name(kind, j)]))
            for j in range(len(bmap.node_x_m))]
    times = data[0][:, 0] if data[0].ndim == 2 and data[0].size else np.zeros(0)
    out = np.zeros((times.shape[0], bmap.n_dof))
    for i, (j, c, sg) in enumerate(zip(bmap.node_of_dof, bmap.coordinate_of_dof, bmap.sign_of_dof)):
        out[:, i] = sg * data[j][:, 1 + c]
    return times, out


def beam_history(handle: ModelHandle) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(times, y, y') of every stored step in the beam coordinates, read through the coordinate map."""
    times, disp = _beam_channels(handle, "q")
    return times, disp, _beam_channels(handle, "qd")[1]


@dataclass(frozen=True)
class StationResponse:
    """Lateral response at one station x of the tube (every stored step).

    times_s : s. displacement_m, acceleration_m_s2 : in the plane asked for.
    """

    x_m: float
    plane: int
    times_s: np.ndarray
    displacement_m: np.ndarray
    acceleration_m_s2: np.ndarray

    def to_dict(self) -> dict[str, Any]:
        return {k: v.tolist() if isinstance(v, np.ndarray) else v for k, v in self.__dict__.items()}


def station_response(handle: ModelHandle, x_m: float, plane: int) -> StationResponse:
    """Displacement and acceleration at any x, from the fem-node sensors and the beam shape functions.

    GenericODE2 tube only: its displacement field *is* the Hermite interpolation of the fem
    nodes (:func:`mbs_models.coordinate_map.station_weights`); the model must have been built
    with ``add_sensors(..., accelerations=True)`` and solved.
    """
    if handle.tube != TUBE_GENERIC_ODE2:
        raise ModelInputError(f"tube = {handle.tube!r}: stations between nodes need the '{TUBE_GENERIC_ODE2}' tube")
    if fem_node_sensor_name("qdd", 0) not in handle.sensors:
        raise ModelInputError("station_response: the model has no acceleration sensors (accelerations=True)")
    w = station_weights(handle.beam_map, x_m, plane)
    times, disp = _beam_channels(handle, "q")
    return StationResponse(x_m=float(x_m), plane=int(plane), times_s=times, displacement_m=disp @ w,
                           acceleration_m_s2=_beam_channels(handle, "qdd")[1] @ w)


def _judge_run(run: RunStatus, times: np.ndarray, disp: np.ndarray, vel: np.ndarray, disp_idx: np.ndarray,
               amp0: float, growth_limit: float, n_steps: int, h: float, stride: int = 1) -> tuple[RunStatus, float]:
    """Turn a finished run into its verdict: record length, finiteness, growth bound. Returns (run, max amplitude).

    ``stride`` : steps between stored rows (1: every step; steps per T_P: once per period).
    """
    n_rows = times.shape[0]
    ok, message, t_reached = run.ok, run.message, run.t_reached_s
    n_expected = n_steps // stride + 1
    if ok and (n_rows != n_expected or np.max(np.abs(times - stride * h * np.arange(n_rows))) > 1e-6 * h):
        ok = False
        message = (f"sensor record has {n_rows} rows, expected one every {stride} step(s) ({n_expected}); "
                   "cannot sample stroboscopically")
    finite = np.all(np.isfinite(disp), axis=1) & np.all(np.isfinite(vel), axis=1)
    if ok and not np.all(finite):
        k = int(np.argmin(finite))
        ok, message, t_reached = False, f"NaN/inf in the response at t = {times[k]:.6g} s", float(times[k])
    max_amp = float(np.nanmax(np.abs(disp[:, disp_idx]))) if n_rows and disp_idx.size else float("nan")
    if ok and amp0 > 0 and max_amp > growth_limit * amp0:
        k = int(np.argmax(np.max(np.abs(disp[:, disp_idx]), axis=1) > growth_limit * amp0))
        ok = False
        message = (f"amplitude grew beyond {growth_limit:g} x the initial {amp0:.3g} m "
                   f"(reached {max_amp:.3g} m) at t = {times[k]:.6g} s")
        t_reached = float(times[k])
    return dataclasses.replace(run, ok=ok, message=message, t_reached_s=t_reached), max_amp


def _tip_history(handle: ModelHandle) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(times, (y, z) displacement, (y, z) acceleration) of the tip node; empty without tip sensors."""
    if "tip_displacement" not in handle.sensors:
        return np.zeros(0), np.zeros((0, 2)), np.zeros((0, 2))
    td = np.asarray(handle.mbs.GetSensorStoredData(handle.sensors["tip_displacement"]))
    ta = np.asarray(handle.mbs.GetSensorStoredData(handle.sensors["tip_acceleration"]))
    return td[:, 0], td[:, 2:4], ta[:, 2:4]


def _spin_angle_error(handle: ModelHandle) -> float:
    """max |psi(t) - psi_drive(t)| from the rotor node sensor (psi_0 + omega t at constant speed)."""
    spin = np.asarray(handle.mbs.GetSensorStoredData(handle.sensors["spin"]))
    if not spin.size:
        return float("nan")
    return float(np.max(np.abs(spin[:, 4] - handle.drive.angle_at(spin[:, 0]))))


def _check_simulate_options(speed_rpm: float, sample: str, growth_limit: float) -> float:
    v = check_speed_rpm(speed_rpm)
    if sample not in ("stroboscopic", "every_step"):
        raise ModelInputError(f"sample = {sample!r}: expected 'stroboscopic' or 'every_step'")
    if not (isinstance(growth_limit, (int, float)) and math.isfinite(growth_limit) and growth_limit > 0):
        raise ModelInputError(f"growth_limit = {growth_limit!r}: must be a finite number > 0")
    return v


def simulate(desc: Description, speed_rpm: float, *, duration_s: float, step_s: float | None = None,
             steps_per_period: int | None = None, initial_beam_state: Any = None,
             sample: str = "stroboscopic", rotor_angle_rad: float = 0.0, tube: str = TUBE_GENERIC_ODE2,
             n_elements: int = DEFAULT_BEAM_ELEMENTS, include_damping: bool = True,
             lateral_dashpot_n_s_m: float = 0.0, solver: SolverSettings | None = None,
             growth_limit: float = DEFAULT_GROWTH_LIMIT, tip_sensors: bool = True,
             raise_on_failure: bool = True, store_every_step: bool = True) -> SimulationResult:
    """Time-integrate the multibody model at constant speed.

    Parameters
    ----------
    desc : physical description.
    speed_rpm : rotor speed, rpm (> 0).
    duration_s : simulated time, s; rounded to a whole number of steps.
    step_s : requested step, s; rounded so that T_P = pi/omega is a whole number of steps.
    steps_per_period : alternatively, steps per T_P (exactly one of the two).
    initial_beam_state : (y0, ydot0) in the 10 beam coordinates; None: :func:`default_perturbation`.
        For ``tube="beam_elements"`` the beam state is interpolated linearly between the
        fem nodes, or may be given in the tube's own lateral coordinates
        (:func:`beam_tube_linearization` ordering) to start e.g. in an exact mode.
    sample : ``"stroboscopic"`` (states at t = k T_P) or ``"every_step"``.
    rotor_angle_rad : psi_0.
    tube, n_elements, include_damping, lateral_dashpot_n_s_m : see :func:`build_model`.
    solver : integrator settings (default: Newmark/trapezoidal, index-2 constraints; for
        the beam-element tube :data:`BEAM_ELEMENT_SOLVER`).
    growth_limit : a run whose displacement exceeds ``growth_limit`` times the initial
        amplitude is a divergence.
    raise_on_failure : raise :class:`SimulationError` on failure (else return success=False).
    store_every_step : False writes the sensors at t = k T_P only (``sample`` must be
        ``"stroboscopic"``): what identification uses; ~3 % faster, and no per-step
        history is kept in memory (:func:`solve`). The
        divergence checks then see the samples only (a NaN or a growing response persists,
        so it is still caught, at the next sample), and the tip arrays are stroboscopic.

    Raises
    ------
    ModelInputError
        ``speed_rpm <= 0``, bad step / duration / sample.
    SimulationError
        Newton failure, NaN or amplitude growth beyond the bound (names speed and time).
    """
    v = _check_simulate_options(speed_rpm, sample, growth_limit)
    if not store_every_step and sample != "stroboscopic":
        raise ModelInputError(f"store_every_step = False with sample = {sample!r}: only stroboscopic samples "
                              "are stored then; use sample = 'stroboscopic'")
    omega = speed_rad_s(v)
    period = math.pi / omega
    n_per, n_steps = _resolve_steps(period, duration_s, step_s, steps_per_period)
    if not store_every_step and n_steps % n_per:
        raise ModelInputError(f"duration_s = {duration_s!r} with store_every_step = False: must be a whole "
                              f"number of parameter periods T_P = {period:.6g} s")
    h = period / n_per
    if solver is None:
        solver = BEAM_ELEMENT_SOLVER if tube == TUBE_BEAM_ELEMENTS else SolverSettings()
    if initial_beam_state is None:
        initial_beam_state = default_perturbation(desc)
    handle = _build(desc, Drive(DRIVE_CONSTANT_SPEED, omega, float(rotor_angle_rad)),
                    initial_state=initial_beam_state, tube=tube, n_elements=n_elements,
                    include_damping=include_damping, lateral_dashpot_n_s_m=lateral_dashpot_n_s_m,
                    tip_sensors=tip_sensors, node_sensors=True)
    y0, _ = handle.beam_state()  # initial state in the 10 beam coordinates
    disp_idx = handle.beam_map.displacement_dofs
    amp0 = float(np.max(np.abs(y0[disp_idx]))) if disp_idx.size else 0.0
    write = None if store_every_step else period * (1.0 - STROBOSCOPIC_WRITE_SHORTFALL)
    run = solve(handle, solver, n_steps, h, write_period_s=write)
    times, disp, vel = beam_history(handle)
    run, max_amp = _judge_run(run, times, disp, vel, disp_idx, amp0, growth_limit, n_steps, h,
                              stride=1 if store_every_step else n_per)
    if not run.ok and raise_on_failure:
        raise SimulationError(
            f"multibody simulation at speed_rpm = {v:g} ({tube}, step {h:.4g} s) failed at "
            f"t = {run.t_reached_s:.6g} s of {n_steps * h:.6g} s: {run.message}"
        ) from run.cause
    every = store_every_step and sample == "stroboscopic"  # stored every step, sampled once per T_P
    sel = np.arange(0, times.shape[0], n_per) if every else np.arange(times.shape[0])
    tip_t, tip_d, tip_a = _tip_history(handle)
    return SimulationResult(
        speed_rpm=v, omega_rad_s=omega, tube=tube, parameter_period_s=period, step_s=h, steps_per_period=n_per,
        n_steps=n_steps, duration_s=n_steps * h, sample=sample,
        times_s=(np.round(times[sel] / h) * h).astype(float) if run.ok else times[sel],
        displacements=disp[sel], velocities=vel[sel], labels=handle.beam_map.labels,
        tip_times_s=tip_t, tip_displacement_m=tip_d, tip_acceleration_m_s2=tip_a,
        spin_angle_error_rad=_spin_angle_error(handle), initial_amplitude=amp0, max_amplitude=max_amp,
        solver=solver, success=run.ok, message=run.message, wall_time_s=run.wall_time_s,
        stored_every_step=bool(store_every_step),
    )



# --------------------------------------------------------------------------- linearisation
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
    ss = _quiet_settings(SolverSettings())
    with _quiet_exudyn():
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
    if coordinates == "beam" and tube == TUBE_BEAM_ELEMENTS:
        raise ModelInputError("coordinates = 'beam' with tube = 'beam_elements': the other beam nodes "
                              "would be left unconstrained; use coordinates = 'lateral'")
    if speed_rpm is None:
        drive = Drive(DRIVE_FIXED_ANGLE, 0.0, float(rotor_angle_rad))
    else:
        drive = Drive(DRIVE_CONSTANT_SPEED, speed_rad_s(check_speed_rpm(speed_rpm)), float(rotor_angle_rad))
    h = _build(desc, drive, initial_state=None, tube=tube, n_elements=n_elements, include_damping=include_damping,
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
    rotor's m (tip displacements) and J_m (tip slopes).
    """
    d0 = desc.with_asymmetry_factor(0.0)
    lin = linearized_beam_system(d0, tube=TUBE_BEAM_ELEMENTS, n_elements=n_elements,
                                 lateral_dashpot_n_s_m=lateral_dashpot_n_s_m, coordinates="lateral")
    m_tube = lin.mass.copy()
    for i in lin.tip_displacements:
        m_tube[i, i] -= desc.rotor.mass_kg
    for i in lin.tip_slopes:
        m_tube[i, i] -= desc.rotor.mean_tilt_inertia_kg_m2
    return BeamTubeLinearization(labels=lin.labels, node_x_m=lin.node_x_m, mass_tube=m_tube, mass=lin.mass,
                                 stiffness=lin.stiffness, damping=lin.damping,
                                 tip_displacements=lin.tip_displacements, tip_slopes=lin.tip_slopes,
                                 n_elements=int(n_elements), dof_kinds=lin.dof_kinds)
