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

DOF and sign map
----------------
Node coordinates of ``NodeRigidBodyRxyz`` are (u_x, u_y, u_z, r_x, r_y, r_z); for small
rotations with r_x = 0, R = R_y(r_y) R_z(r_z) ~ I + [(0, r_y, r_z)]x, so r_y is the tilt
about y and r_z the tilt about z. The beam coordinates of :func:`linear_models.fem.build_dof_map`
map to them as

==========  ===============  =====
beam DOF    node coordinate  sign
==========  ===============  =====
v           u_y              +1
v'          r_z              +1
w           u_z              +1
w'          r_y              -1  (a rising w(x) tilts the section by -w' about y)
==========  ===============  =====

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
from typing import Any, Iterator

import numpy as np

import exudyn as exu
import exudyn.itemInterface as eii
import exudyn.rigidBodyUtilities as erb

from physical_description import Description
from linear_models.fem import build_dof_map, structure_matrices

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

# (node coordinate, sign) of (plane, kind): plane 0 horizontal (v, v'), 1 vertical (w, w').
_SIGN_MAP: dict[tuple[int, int], tuple[int, float]] = {
    (0, 0): (1, 1.0),   # v  -> u_y
    (0, 1): (5, 1.0),   # v' -> r_z
    (1, 0): (2, 1.0),   # w  -> u_z
    (1, 1): (4, -1.0),  # w' -> r_y, tilt about y = -w'
}


class SimulationError(RuntimeError):
    """A multibody simulation failed or diverged; the message names speed and time."""


def speed_rad_s(speed_rpm: float) -> float:
    """Rotor speed omega in rad/s from rpm."""
    return float(speed_rpm) * 2.0 * math.pi / 60.0


def _check_speed(speed_rpm: float) -> float:
    try:
        v = float(speed_rpm)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"speed_rpm = {speed_rpm!r}: expected a number > 0 (rpm)") from exc
    if not math.isfinite(v) or v <= 0.0:
        raise ValueError(f"speed_rpm = {speed_rpm!r}: must be a finite number > 0 (rpm)")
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
@dataclass(frozen=True)
class BeamCoordinateMap:
    """Where each of the linear model's beam coordinates lives in the multibody model.

    Attributes
    ----------
    labels : beam DOF names in the order of :func:`linear_models.fem.build_dof_map`.
    node_x_m : axial positions of the beam (fem) nodes, m.
    tube_node_of_dof : index into ``ModelHandle.tube_nodes`` for every beam DOF.
    coordinate_of_dof : node coordinate 0..5 (u_x, u_y, u_z, r_x, r_y, r_z) of every beam DOF.
    sign_of_dof : +1 / -1, beam DOF = sign * node coordinate.
    tip_displacements, tip_slopes : beam indices of (v, w) and (v', w') at the tip.
    """

    labels: tuple[str, ...]
    node_x_m: tuple[float, ...]
    tube_node_of_dof: tuple[int, ...]
    coordinate_of_dof: tuple[int, ...]
    sign_of_dof: tuple[float, ...]
    tip_displacements: tuple[int, int]
    tip_slopes: tuple[int, int]

    @property
    def n_dof(self) -> int:
        return len(self.labels)

    def to_dict(self) -> dict[str, Any]:
        return {
            "labels": list(self.labels),
            "node_x_m": list(self.node_x_m),
            "tube_node_of_dof": list(self.tube_node_of_dof),
            "coordinate_of_dof": list(self.coordinate_of_dof),
            "sign_of_dof": list(self.sign_of_dof),
            "tip_displacements": list(self.tip_displacements),
            "tip_slopes": list(self.tip_slopes),
        }


def _beam_map(desc: Description, tube_node_at_fem_node: list[int]) -> BeamCoordinateMap:
    dm = build_dof_map(desc)
    n = dm.n_dof
    node_of = [0] * n
    coord_of = [0] * n
    sign_of = [0.0] * n
    for p in range(2):
        for node in range(dm.n_nodes):
            for kind in range(2):
                i = dm.index(p, node, kind)
                if i < 0:
                    continue
                c, sg = _SIGN_MAP[(p, kind)]
                node_of[i] = tube_node_at_fem_node[node]
                coord_of[i] = c
                sign_of[i] = sg
    return BeamCoordinateMap(
        labels=tuple(dm.labels()),
        node_x_m=tuple(dm.node_x_m),
        tube_node_of_dof=tuple(node_of),
        coordinate_of_dof=tuple(coord_of),
        sign_of_dof=tuple(sign_of),
        tip_displacements=dm.tip_displacements,
        tip_slopes=dm.tip_slopes,
    )


def _selection(bmap: BeamCoordinateMap, n_tube_nodes: int) -> np.ndarray:
    """Signed selection S (n_dof x 6 n_tube_nodes) with y = S q_tube."""
    s = np.zeros((bmap.n_dof, 6 * n_tube_nodes))
    for i in range(bmap.n_dof):
        s[i, 6 * bmap.tube_node_of_dof[i] + bmap.coordinate_of_dof[i]] = bmap.sign_of_dof[i]
    return s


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
        raise ValueError(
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


# --------------------------------------------------------------------------- handle
@dataclass(frozen=True, eq=False)
class ModelHandle:
    """An assembled Exudyn model and where its pieces are.

    Attributes
    ----------
    system_container, mbs : the Exudyn ``SystemContainer`` and its ``MainSystem`` (assembled).
    tube : ``"generic_ode2"`` or ``"beam_elements"``.
    speed_rpm, omega_rad_s : rotor speed (0 for a locked rotor).
    rotor_angle_rad : psi_0, angle of the J1 = J_m - dJ principal axis from y at t = 0.
    tube_nodes : Exudyn node numbers of the tube, along x.
    tube_node_x_m : their axial positions.
    rotor_node, rotor_body : the rotor's node and ``ObjectRigidBody``.
    beam_map : DOF / sign map of the linear model's beam coordinates.
    beam_ode2_index : global ODE2 index of every beam coordinate.
    lateral_ode2_index : global ODE2 index of every lateral tube coordinate (all tube
        nodes, fem ordering convention), the coordinates of :func:`beam_tube_linearization`.
    lateral_sign : signs of those (beam coordinate = sign * node coordinate).
    sensors : sensor name -> Exudyn sensor number.
    spin_locked : rotor spin held by a position constraint instead of driven.
    """

    system_container: Any
    mbs: Any
    tube: str
    speed_rpm: float
    omega_rad_s: float
    rotor_angle_rad: float
    tube_nodes: tuple[int, ...]
    tube_node_x_m: tuple[float, ...]
    rotor_node: int
    rotor_body: int
    beam_map: BeamCoordinateMap
    beam_ode2_index: np.ndarray
    beam_sign: np.ndarray
    lateral_ode2_index: np.ndarray
    lateral_sign: np.ndarray
    lateral_labels: tuple[str, ...]
    sensors: dict[str, int] = field(default_factory=dict)
    spin_locked: bool = False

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


def _lateral_layout(node_x: list[float], sleeve_nodes: set[int]) -> tuple[list[int], list[int], list[float], list[str]]:
    """Lateral coordinates of all tube nodes, fem ordering: plane, node, (disp, slope)."""
    nodes, coords, signs, labels = [], [], [], []
    for p, names in enumerate((("v", "v'"), ("w", "w'"))):
        for k, x in enumerate(node_x):
            for kind in range(2):
                if kind == 0 and k in sleeve_nodes:
                    continue
                c, sg = _SIGN_MAP[(p, kind)]
                nodes.append(k)
                coords.append(c)
                signs.append(sg)
                labels.append(f"{names[kind]}@{x:.3f}")
    return nodes, coords, signs, labels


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


def _check_beam_state(state: Any, n: int) -> tuple[np.ndarray, np.ndarray]:
    if state is None:
        return np.zeros(n), np.zeros(n)
    try:
        y0, yd0 = state
    except (TypeError, ValueError) as exc:
        raise ValueError("initial state: expected a pair (y0, ydot0) of beam-coordinate vectors") from exc
    y0 = np.asarray(y0, dtype=float).reshape(-1)
    yd0 = np.asarray(yd0, dtype=float).reshape(-1)
    if y0.shape != (n,) or yd0.shape != (n,):
        raise ValueError(
            f"initial state: y0 and ydot0 must have {n} beam coordinates, got {y0.shape[0]} and {yd0.shape[0]}"
        )
    if not (np.all(np.isfinite(y0)) and np.all(np.isfinite(yd0))):
        raise ValueError("initial state: y0 and ydot0 must be finite")
    return y0, yd0


def _build(desc: Description, omega: float, *, initial_state: Any, rotor_angle_rad: float,
           tube: str, n_elements: int, include_damping: bool, lateral_dashpot_n_s_m: float,
           lock_spin: bool, tip_sensors: bool, all_step_sensors: bool) -> ModelHandle:
    if tube not in _TUBES:
        raise ValueError(f"tube = {tube!r}: expected one of {', '.join(_TUBES)}")
    if lateral_dashpot_n_s_m < 0 or not math.isfinite(lateral_dashpot_n_s_m):
        raise ValueError(f"lateral_dashpot_n_s_m = {lateral_dashpot_n_s_m!r}: must be finite and >= 0")
    dm = build_dof_map(desc)
    if tube == TUBE_GENERIC_ODE2:
        node_x = list(dm.node_x_m)
        fem_nodes = list(range(dm.n_nodes))
    else:
        if isinstance(n_elements, bool) or not isinstance(n_elements, (int, np.integer)):
            raise ValueError(f"n_elements = {n_elements!r}: expected a whole number")
        node_x, fem_nodes = _beam_mesh(desc, int(n_elements))
    n_nodes = len(node_x)
    sleeve_nodes = {fem_nodes[k] for k in dm.sleeve_nodes}
    bmap = _beam_map(desc, fem_nodes)
    lat_nodes, lat_coords, lat_signs, lat_labels = _lateral_layout(node_x, sleeve_nodes)
    smat = _selection(bmap, n_nodes)
    lateral_given = (tube == TUBE_BEAM_ELEMENTS and initial_state is not None
                     and np.size(initial_state[0]) == len(lat_labels) != bmap.n_dof)
    if lateral_given:
        # beam-element tube started in its own lateral coordinates (fem ordering convention)
        y0, yd0 = _check_beam_state(initial_state, len(lat_labels))
        q0 = np.zeros(6 * n_nodes)
        qd0 = np.zeros(6 * n_nodes)
        for i, (k, c, sg) in enumerate(zip(lat_nodes, lat_coords, lat_signs)):
            q0[6 * k + c] = sg * y0[i]
            qd0[6 * k + c] = sg * yd0[i]
    else:
        y0, yd0 = _check_beam_state(initial_state, bmap.n_dof)
        # node initial coordinates from the beam state (6 per tube node)
        q0 = smat.T @ y0
        qd0 = smat.T @ yd0
    if tube == TUBE_BEAM_ELEMENTS and not lateral_given:
        # beam state given only at fem nodes: interpolate lateral coordinates in between
        # (piecewise linear in each coordinate; enough for a tiny perturbation)
        for c in (1, 2, 4, 5):
            for vec in (q0, qd0):
                vals = np.array([vec[6 * k + c] for k in fem_nodes])
                vec[c::6] = np.interp(node_x, [node_x[k] for k in fem_nodes], vals)
        for k in sleeve_nodes:
            for vec in (q0, qd0):
                vec[6 * k + 1] = vec[6 * k + 2] = 0.0

    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    nodes = []
    for k in range(n_nodes):
        nodes.append(int(mbs.AddNode(eii.NodeRigidBodyRxyz(
            referenceCoordinates=[node_x[k], 0.0, 0.0, 0.0, 0.0, 0.0],
            initialCoordinates=[float(v) for v in q0[6 * k:6 * k + 6]],
            initialVelocities=[float(v) for v in qd0[6 * k:6 * k + 6]],
        ))))
    ground = mbs.AddNode(eii.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    m_ground = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))

    def fix(node: int, coord: int) -> None:
        mk = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=coord))
        mbs.AddObject(eii.ObjectConnectorCoordinate(markerNumbers=[m_ground, mk]))

    if tube == TUBE_GENERIC_ODE2:
        s = structure_matrices(desc)
        mq = smat.T @ s.mass_tube @ smat
        kq = smat.T @ s.stiffness @ smat
        dq = smat.T @ (s.damping if include_damping else np.zeros_like(s.damping)) @ smat
        mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=nodes, massMatrix=mq, stiffnessMatrix=kq,
                                            dampingMatrix=dq))
    else:
        sec = beam_tube_section(desc)
        bs = exu.BeamSection()
        bs.stiffnessMatrix = np.diag([sec.ea_n, sec.ga_n, sec.ga_n, sec.gj_n_m2, sec.ei_y_n_m2, sec.ei_z_n_m2])
        bs.dampingMatrix = np.zeros((6, 6))
        bs.massPerLength = sec.mass_per_length_kg_m
        ri = sec.rotary_inertia_kg_m
        bs.inertia = np.diag([2.0 * ri, ri, ri])
        for k in range(n_nodes - 1):
            mbs.AddObject(eii.ObjectBeamGeometricallyExact(
                nodeNumbers=[nodes[k], nodes[k + 1]], length=node_x[k + 1] - node_x[k], sectionData=bs))
        if lateral_dashpot_n_s_m > 0.0:
            for k in range(n_nodes):
                if k in sleeve_nodes:
                    continue
                for c in (1, 2):
                    mk = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=nodes[k], coordinate=c))
                    mbs.AddObject(eii.ObjectConnectorCoordinateSpringDamper(
                        markerNumbers=[m_ground, mk], stiffness=0.0, damping=lateral_dashpot_n_s_m))
    for k in range(n_nodes):
        fix(nodes[k], 0)   # axial translation
        fix(nodes[k], 3)   # torsion
        if k in sleeve_nodes:
            fix(nodes[k], 1)
            fix(nodes[k], 2)

    # rotor
    r = desc.rotor
    tip = nodes[-1]
    rq, rqd = _rotor_initial(q0[-6:], qd0[-6:], float(rotor_angle_rad), 0.0 if lock_spin else omega)
    rotor_node = int(mbs.AddNode(eii.NodeRigidBodyRxyz(
        referenceCoordinates=[node_x[-1], 0.0, 0.0, 0.0, 0.0, 0.0],
        initialCoordinates=rq, initialVelocities=rqd)))
    j1, j2 = r.tilt_inertias_kg_m2
    rotor_body = int(mbs.AddObject(eii.ObjectRigidBody(
        nodeNumber=rotor_node, mass=r.mass_kg, inertia=[r.polar_inertia_kg_m2, j1, j2, 0.0, 0.0, 0.0])))
    m_tip = mbs.AddMarker(eii.MarkerNodeRigid(nodeNumber=tip, localHT=exu.HT(rotation=_JOINT_FRAME)))
    m_rot = mbs.AddMarker(eii.MarkerNodeRigid(nodeNumber=rotor_node, localHT=exu.HT(rotation=_JOINT_FRAME)))
    mbs.AddObject(eii.ObjectJointRevoluteZ(markerNumbers=[m_tip, m_rot]))
    ms_tip = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=tip, coordinate=3))
    ms_rot = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=rotor_node, coordinate=3))
    if lock_spin:
        mbs.AddObject(eii.ObjectConnectorCoordinate(markerNumbers=[ms_tip, ms_rot], offset=float(rq[3])))
    else:
        mbs.AddObject(eii.ObjectConnectorCoordinate(markerNumbers=[ms_tip, ms_rot], velocityLevel=True,
                                                    offset=float(omega)))

    sensors: dict[str, int] = {}
    ovt = exu.OutputVariableType
    if all_step_sensors:
        for j, k in enumerate(fem_nodes):
            sensors[f"q{j}"] = int(mbs.AddSensor(eii.SensorNode(
                nodeNumber=nodes[k], storeInternal=True, outputVariableType=ovt.Coordinates)))
            sensors[f"qd{j}"] = int(mbs.AddSensor(eii.SensorNode(
                nodeNumber=nodes[k], storeInternal=True, outputVariableType=ovt.Coordinates_t)))
        sensors["spin"] = int(mbs.AddSensor(eii.SensorNode(
            nodeNumber=rotor_node, storeInternal=True, outputVariableType=ovt.Coordinates)))
    if tip_sensors:
        sensors["tip_displacement"] = int(mbs.AddSensor(eii.SensorNode(
            nodeNumber=tip, storeInternal=True, outputVariableType=ovt.Displacement)))
        sensors["tip_acceleration"] = int(mbs.AddSensor(eii.SensorNode(
            nodeNumber=tip, storeInternal=True, outputVariableType=ovt.Acceleration)))
    with _quiet_exudyn():
        mbs.Assemble()

    def ode2(node_list_idx: list[int], coords: list[int]) -> np.ndarray:
        return np.array([mbs.GetNodeODE2Index(nodes[k]) + c for k, c in zip(node_list_idx, coords)], dtype=int)

    return ModelHandle(
        system_container=sc,
        mbs=mbs,
        tube=tube,
        speed_rpm=omega * 60.0 / (2 * math.pi),
        omega_rad_s=float(omega),
        rotor_angle_rad=float(rotor_angle_rad),
        tube_nodes=tuple(nodes),
        tube_node_x_m=tuple(float(x) for x in node_x),
        rotor_node=rotor_node,
        rotor_body=rotor_body,
        beam_map=bmap,
        beam_ode2_index=ode2(list(bmap.tube_node_of_dof), list(bmap.coordinate_of_dof)),
        beam_sign=np.array(bmap.sign_of_dof),
        lateral_ode2_index=ode2(lat_nodes, lat_coords),
        lateral_sign=np.array(lat_signs),
        lateral_labels=tuple(lat_labels),
        sensors=sensors,
        spin_locked=lock_spin,
    )


def build_model(desc: Description, speed_rpm: float, *, initial_state: Any = None,
                rotor_angle_rad: float = 0.0, tube: str = TUBE_GENERIC_ODE2,
                n_elements: int = DEFAULT_BEAM_ELEMENTS, include_damping: bool = True,
                lateral_dashpot_n_s_m: float = 0.0, tip_sensors: bool = True) -> ModelHandle:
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

    Returns
    -------
    ModelHandle

    Raises
    ------
    ValueError
        ``speed_rpm <= 0`` or a malformed initial state / option.
    """
    v = _check_speed(speed_rpm)
    return _build(desc, speed_rad_s(v), initial_state=initial_state, rotor_angle_rad=rotor_angle_rad,
                  tube=tube, n_elements=n_elements, include_damping=include_damping,
                  lateral_dashpot_n_s_m=lateral_dashpot_n_s_m, lock_spin=False,
                  tip_sensors=tip_sensors, all_step_sensors=True)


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
    tip_times_s, tip_displacement_m, tip_acceleration_m_s2 : every step, (n, 2) (y, z)
        of the tip node (empty if no tip sensors).
    spin_angle_error_rad : max |psi(t) - psi_0 - omega t| over the run.
    initial_amplitude : max |y0| over the displacement-type beam DOFs (m).
    max_amplitude : max |y| over the run (displacement DOFs, m).
    solver : the settings used.
    success, message : solver status.
    wall_time_s : solver wall time; steps_per_second = n_steps / wall_time_s.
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
        raise ValueError("give exactly one of step_s and steps_per_period")
    if steps_per_period is not None:
        if isinstance(steps_per_period, bool) or int(steps_per_period) != steps_per_period or steps_per_period < 1:
            raise ValueError(f"steps_per_period = {steps_per_period!r}: expected a whole number >= 1")
        n_per = int(steps_per_period)
    else:
        if not math.isfinite(step_s) or step_s <= 0:
            raise ValueError(f"step_s = {step_s!r}: must be a finite number > 0 (s)")
        n_per = max(1, int(round(period / step_s)))
    if not math.isfinite(duration_s) or duration_s <= 0:
        raise ValueError(f"duration_s = {duration_s!r}: must be a finite number > 0 (s)")
    h = period / n_per
    n_steps = max(1, int(round(duration_s / h)))
    return n_per, n_steps


def simulate(desc: Description, speed_rpm: float, *, duration_s: float, step_s: float | None = None,
             steps_per_period: int | None = None, initial_beam_state: Any = None,
             sample: str = "stroboscopic", rotor_angle_rad: float = 0.0, tube: str = TUBE_GENERIC_ODE2,
             n_elements: int = DEFAULT_BEAM_ELEMENTS, include_damping: bool = True,
             lateral_dashpot_n_s_m: float = 0.0, solver: SolverSettings | None = None,
             growth_limit: float = DEFAULT_GROWTH_LIMIT, tip_sensors: bool = True,
             raise_on_failure: bool = True) -> SimulationResult:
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

    Raises
    ------
    ValueError
        ``speed_rpm <= 0``, bad step / duration / sample.
    SimulationError
        Newton failure, NaN or amplitude growth beyond the bound (names speed and time).
    """
    v = _check_speed(speed_rpm)
    if sample not in ("stroboscopic", "every_step"):
        raise ValueError(f"sample = {sample!r}: expected 'stroboscopic' or 'every_step'")
    if not (isinstance(growth_limit, (int, float)) and math.isfinite(growth_limit) and growth_limit > 0):
        raise ValueError(f"growth_limit = {growth_limit!r}: must be a finite number > 0")
    omega = speed_rad_s(v)
    period = math.pi / omega
    n_per, n_steps = _resolve_steps(period, duration_s, step_s, steps_per_period)
    h = period / n_per
    if solver is None:
        solver = BEAM_ELEMENT_SOLVER if tube == TUBE_BEAM_ELEMENTS else SolverSettings()
    if initial_beam_state is None:
        initial_beam_state = default_perturbation(desc)
    handle = _build(desc, omega, initial_state=initial_beam_state, rotor_angle_rad=rotor_angle_rad,
                    tube=tube, n_elements=n_elements, include_damping=include_damping,
                    lateral_dashpot_n_s_m=lateral_dashpot_n_s_m, lock_spin=False,
                    tip_sensors=tip_sensors, all_step_sensors=True)
    y0, _ = handle.beam_state()  # initial state in the 10 beam coordinates
    disp_idx = np.array([i for i, lab in enumerate(handle.beam_map.labels) if "'" not in lab])
    amp0 = float(np.max(np.abs(y0[disp_idx]))) if disp_idx.size else 0.0

    ss = _quiet_settings(solver)
    ss.timeIntegration.numberOfSteps = n_steps
    ss.timeIntegration.endTime = n_steps * h
    ss.timeIntegration.startTime = 0.0
    ss.timeIntegration.initialStepSize = h
    ss.timeIntegration.minimumStepSize = h * 1e-3
    ss.solution.sensors.writePeriod = h * 0.5  # every step (Exudyn writes at most once per step)
    mbs = handle.mbs
    message = "ok"
    t0 = time.perf_counter()
    try:
        with _quiet_exudyn():
            ok = bool(mbs.SolveDynamic(ss, showHints=False, showCausingItems=False))
    except Exception as exc:  # Exudyn raises on singular Jacobians etc.
        ok = False
        message = f"Exudyn raised {type(exc).__name__}: {exc}"
    wall = time.perf_counter() - t0
    t_reached = float(mbs.systemData.GetTime())
    if not ok and message == "ok":
        message = "Newton iteration failed (Exudyn SolveDynamic returned False)"

    # collect sensor data
    qs = [np.asarray(mbs.GetSensorStoredData(handle.sensors[f"q{j}"])) for j in range(len(handle.beam_map.node_x_m))]
    qds = [np.asarray(mbs.GetSensorStoredData(handle.sensors[f"qd{j}"])) for j in range(len(handle.beam_map.node_x_m))]
    times = qs[0][:, 0] if qs[0].ndim == 2 and qs[0].size else np.zeros(0)
    n_rows = times.shape[0]
    disp = np.zeros((n_rows, handle.n_beam_dof))
    vel = np.zeros((n_rows, handle.n_beam_dof))
    # beam DOF i -> the q/qd sensor pair j at its fem node, node coordinate c, sign
    for i in range(handle.n_beam_dof):
        tn = handle.beam_map.tube_node_of_dof[i]
        j = _fem_sensor_index(handle, tn)
        c = handle.beam_map.coordinate_of_dof[i]
        sg = handle.beam_map.sign_of_dof[i]
        disp[:, i] = sg * qs[j][:, 1 + c]
        vel[:, i] = sg * qds[j][:, 1 + c]
    spin = np.asarray(mbs.GetSensorStoredData(handle.sensors["spin"]))
    spin_err = float(np.max(np.abs(spin[:, 4] - rotor_angle_rad - omega * spin[:, 0]))) if spin.size else float("nan")

    if ok:
        expected = n_steps + 1
        if n_rows != expected or np.max(np.abs(times - h * np.arange(n_rows))) > 1e-6 * h:
            ok = False
            message = (f"sensor record has {n_rows} rows, expected one per step ({expected}); "
                       "cannot sample stroboscopically")
    finite = np.all(np.isfinite(disp), axis=1) & np.all(np.isfinite(vel), axis=1)
    if ok and not np.all(finite):
        ok = False
        k = int(np.argmin(finite))
        message = f"NaN/inf in the response at t = {times[k]:.6g} s"
        t_reached = float(times[k])
    max_amp = float(np.nanmax(np.abs(disp[:, disp_idx]))) if n_rows and disp_idx.size else float("nan")
    if ok and amp0 > 0 and max_amp > growth_limit * amp0:
        k = int(np.argmax(np.max(np.abs(disp[:, disp_idx]), axis=1) > growth_limit * amp0))
        ok = False
        message = (f"amplitude grew beyond {growth_limit:g} x the initial {amp0:.3g} m "
                   f"(reached {max_amp:.3g} m) at t = {times[k]:.6g} s")
        t_reached = float(times[k])
    if not ok and raise_on_failure:
        raise SimulationError(
            f"multibody simulation at speed_rpm = {v:g} ({tube}, step {h:.4g} s) failed at "
            f"t = {t_reached:.6g} s of {n_steps * h:.6g} s: {message}"
        )

    if sample == "stroboscopic" and n_rows:
        sel = np.arange(0, n_rows, n_per)
    else:
        sel = np.arange(n_rows)
    if tip_sensors:
        td = np.asarray(mbs.GetSensorStoredData(handle.sensors["tip_displacement"]))
        ta = np.asarray(mbs.GetSensorStoredData(handle.sensors["tip_acceleration"]))
        tip_t, tip_d, tip_a = td[:, 0], td[:, 2:4], ta[:, 2:4]
    else:
        tip_t, tip_d, tip_a = np.zeros(0), np.zeros((0, 2)), np.zeros((0, 2))
    return SimulationResult(
        speed_rpm=v,
        omega_rad_s=omega,
        tube=tube,
        parameter_period_s=period,
        step_s=h,
        steps_per_period=n_per,
        n_steps=n_steps,
        duration_s=n_steps * h,
        sample=sample,
        times_s=(sel * h).astype(float) if ok else times[sel],
        displacements=disp[sel],
        velocities=vel[sel],
        labels=handle.beam_map.labels,
        tip_times_s=tip_t,
        tip_displacement_m=tip_d,
        tip_acceleration_m_s2=tip_a,
        spin_angle_error_rad=spin_err,
        initial_amplitude=amp0,
        max_amplitude=max_amp,
        solver=solver,
        success=ok,
        message=message,
        wall_time_s=wall,
    )


def _fem_sensor_index(handle: ModelHandle, tube_node: int) -> int:
    """Index j of the q/qd sensor pair at the fem node whose tube node is ``tube_node``."""
    x = handle.tube_node_x_m[tube_node]
    return int(np.argmin(np.abs(np.asarray(handle.beam_map.node_x_m) - x)))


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
        raise RuntimeError(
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
    if speed_rpm is None:
        omega, lock = 0.0, True
    else:
        omega, lock = speed_rad_s(_check_speed(speed_rpm)), False
    if coordinates not in ("beam", "lateral"):
        raise ValueError(f"coordinates = {coordinates!r}: expected 'beam' or 'lateral'")
    h = _build(desc, omega, initial_state=None, rotor_angle_rad=rotor_angle_rad, tube=tube,
               n_elements=n_elements, include_damping=include_damping,
               lateral_dashpot_n_s_m=lateral_dashpot_n_s_m, lock_spin=lock, tip_sensors=False,
               all_step_sensors=False)
    if coordinates == "beam":
        if tube == TUBE_BEAM_ELEMENTS:
            raise ValueError("coordinates = 'beam' with tube = 'beam_elements': the other beam nodes "
                             "would be left unconstrained; use coordinates = 'lateral'")
        idx, sign, labels = h.beam_ode2_index, h.beam_sign, h.beam_map.labels
        x = h.beam_map.node_x_m
        tip_d, tip_s = h.beam_map.tip_displacements, h.beam_map.tip_slopes
    else:
        idx, sign, labels = h.lateral_ode2_index, h.lateral_sign, h.lateral_labels
        x = h.tube_node_x_m
        n_h = len(labels) // 2
        tip_d = (n_h - 2, len(labels) - 2)
        tip_s = (n_h - 1, len(labels) - 1)
    m, k, d = _project(h, idx, sign)
    return LinearizedBeamSystem(labels=tuple(labels), node_x_m=tuple(x), mass=m, stiffness=k, damping=d,
                                tip_displacements=tip_d, tip_slopes=tip_s,
                                rotor_angle_rad=float(rotor_angle_rad))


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
                                 n_elements=int(n_elements))
