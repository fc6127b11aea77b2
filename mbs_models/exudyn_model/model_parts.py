"""The parts of one tube + rotor, each added to a ``MainSystem`` passed in.

Ground, tube nodes, the tube itself (one ``ObjectGenericODE2``, beam elements with each
element's own section properties, or the Craig-Bampton tube: a rigid tip node and a modal
node in one ``ObjectGenericODE2``), its supports (pinned and clamped: coordinate
constraints; elastic: coordinate spring-dampers to ground), the rigid rotor on a rigid hub
with its revolute joint and drive; :func:`add_tube_rotor` adds a complete independent copy
(k copies may share one system and one solver loop).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

import exudyn as exu
import exudyn.itemInterface as eii
import exudyn.rigidBodyUtilities as erb

from physical_description import Description
from linear_models.fem import structure_matrices

from .beam_section import beam_segment_section
from .model_inputs import TUBE_CRAIG_BAMPTON, TUBE_GENERIC_ODE2, ModelInputError, ModelStructureError
from .model_layout import TubeLayout, initial_node_state
from .spin_drive import Drive, add_drive

__all__ = [
    "add_ground",
    "add_tube_nodes",
    "add_generic_ode2_tube",
    "add_beam_element_tube",
    "reduced_selection",
    "add_craig_bampton_tube",
    "element_segments",
    "add_tube_supports",
    "add_rotor",
    "TubeRotorPart",
    "add_tube_rotor",
]

#: Marker frame rotation: its columns are the marker axes in node coordinates; marker z
#: is node x (the tube / spin axis), marker x = node y, marker y = node z (det = +1).
_JOINT_FRAME = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def _rotor_initial(tip_q: np.ndarray, tip_qd: np.ndarray, psi0: float, omega: float,
                   offset_m: float = 0.0) -> tuple[list[float], list[float]]:
    """Rotor node coordinates/velocities consistent with the rigid hub, the revolute joint and the drive.

    Orientation: R_rotor = R_tip R_x(psi0). Position: the hub is rigid, so the rotor centre
    is at p_tip + R_tip (offset_m, 0, 0); the rotor node's reference position is offset_m
    beyond the tip's, so its displacement is u_tip + R_tip (offset_m, 0, 0) - (offset_m, 0, 0)
    (equal to the tip's for offset 0), and its velocity u'_tip + w_tip x R_tip (offset_m, 0, 0).
    Angular velocities: spin rate = tip r_x rate + omega (the drive constraint); the two
    remaining Tait-Bryan rates make the relative angular velocity parallel to the joint axis
    R_tip e_x.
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
    u, ud = np.asarray(tip_q[0:3], dtype=float), np.asarray(tip_qd[0:3], dtype=float)
    if offset_m != 0.0:
        hub = r_tip @ np.array([offset_m, 0.0, 0.0])
        u = u + hub - np.array([offset_m, 0.0, 0.0])
        ud = ud + np.cross(w_tip, hub)
    q = [float(u[0]), float(u[1]), float(u[2]), *map(float, ang)]
    qd = [float(ud[0]), float(ud[1]), float(ud[2]), float(a_dot), float(bc_dot[0]), float(bc_dot[1])]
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
    """The fem tube as one ``ObjectGenericODE2``: the tube's own M, K, D of
    :func:`linear_models.fem.structure_matrices`, S^T X S.

    The tube's own matrices: ``mass_tube`` (no rotor), ``stiffness_tube`` (bending only, no
    support springs) and ``damping_modal`` (the modal damping of the supported structure,
    Eq. (1), no support dashpots); the elastic supports' springs and dashpots are Exudyn
    spring-dampers (:func:`add_tube_supports`), the rotor a rigid body (:func:`add_rotor`).
    ``structure`` may pass precomputed :class:`linear_models.fem.StructureMatrices` (e.g.
    when k copies of the tube go into one system).
    """
    s = structure if structure is not None else structure_matrices(desc)
    smat = layout.beam_map.selection(layout.n_nodes)
    damping = s.damping_modal if include_damping else np.zeros_like(s.damping_modal)
    return int(mbs.AddObject(eii.ObjectGenericODE2(
        nodeNumbers=nodes, massMatrix=smat.T @ s.mass_tube @ smat, stiffnessMatrix=smat.T @ s.stiffness_tube @ smat,
        dampingMatrix=smat.T @ damping @ smat)))


def reduced_selection(layout: TubeLayout) -> np.ndarray:
    """Q ((n_b + m) x (6 + m)) with z = Q (q_tip, eta): the Craig-Bampton tube's reduced
    coordinates from its object's coordinates, the tip node's six and the modal node's m.

    Q = blockdiag(S_b, I): S_b the signed selection of the boundary coordinates
    (``layout.reduction.boundary_dofs``) from the tip node, one signed unit per row."""
    bmap, red = layout.beam_map, layout.reduction
    nb, tip = len(red.boundary_dofs), layout.n_nodes - 1
    q = np.zeros((red.n_coordinates, 6 + red.n_modes))
    for row, i in enumerate(red.boundary_dofs):
        if bmap.tube_node_of_dof[i] != tip:
            raise ModelStructureError(f"boundary coordinate {bmap.labels[i]} is not on the tip node")
        q[row, bmap.coordinate_of_dof[i]] = bmap.sign_of_dof[i]
    q[nb:, 6:] = np.eye(red.n_modes)
    return q


def add_craig_bampton_tube(mbs: Any, layout: TubeLayout, y0: np.ndarray, yd0: np.ndarray) -> tuple[int, int]:
    """The Craig-Bampton tube (:mod:`mbs_models.tube_reduction`): one ``ObjectGenericODE2`` on the
    tip node (``NodeRigidBodyRxyz``) and a ``NodeGenericODE2`` of the fixed-interface modes.

    The object's coordinates are (the tip node's six, eta); its matrices are
    Q^T X_z Q with z = Q (q_tip, eta) (:func:`reduced_selection`),
    X_z the reduced mass, stiffness and damping (the supports' springs and dashpots are in
    them, so no support item is added). The initial state (y0, yd0) in beam coordinates is
    taken to z by :meth:`~mbs_models.tube_reduction.TubeReduction.coordinates_of`. The tip's
    axial translation and torsion are held like every tube node's (:func:`add_tube_supports`).
    Returns (tip node, modal node).
    """
    red = layout.reduction
    z0, zd0 = red.coordinates_of(y0), red.coordinates_of(yd0)
    nb = len(red.boundary_dofs)
    q = reduced_selection(layout)
    # S_b = Q[:nb, :6] has one signed unit per row: its transpose takes y_b back to the tip node
    q_tip, qd_tip = q[:nb, :6].T @ z0[:nb], q[:nb, :6].T @ zd0[:nb]
    tip = int(mbs.AddNode(eii.NodeRigidBodyRxyz(
        referenceCoordinates=[layout.node_x_m[-1], 0.0, 0.0, 0.0, 0.0, 0.0],
        initialCoordinates=[float(v) for v in q_tip], initialVelocities=[float(v) for v in qd_tip])))
    modal = int(mbs.AddNode(eii.NodeGenericODE2(
        referenceCoordinates=[0.0] * red.n_modes, initialCoordinates=[float(v) for v in z0[nb:]],
        initialCoordinates_t=[float(v) for v in zd0[nb:]], numberOfODE2Coordinates=red.n_modes)))
    mbs.AddObject(eii.ObjectGenericODE2(
        nodeNumbers=[tip, modal], massMatrix=q.T @ red.mass @ q, stiffnessMatrix=q.T @ red.stiffness @ q,
        dampingMatrix=q.T @ red.damping @ q))
    return tip, modal


def _exudyn_section(segment: Any) -> Any:
    """``exu.BeamSection`` of one resolved tube section (:func:`beam_segment_section`)."""
    sec = beam_segment_section(segment)
    bs = exu.BeamSection()
    bs.stiffnessMatrix = np.diag([sec.ea_n, sec.ga_n, sec.ga_n, sec.gj_n_m2, sec.ei_y_n_m2, sec.ei_z_n_m2])
    bs.dampingMatrix = np.zeros((6, 6))
    bs.massPerLength = sec.mass_per_length_kg_m
    ri = sec.rotary_inertia_kg_m
    bs.inertia = np.diag([2.0 * ri, ri, ri])
    return bs


def element_segments(desc: Description, node_x_m: tuple[float, ...]) -> tuple[int, ...]:
    """Index into ``desc.tube.segments`` of every element between neighbouring ``node_x_m``.

    An element belongs to the section containing its midpoint; the mesh has nodes at every
    section end, so no element straddles two sections.
    """
    ends = np.array([seg.x_end_m for seg in desc.tube.segments])
    mids = 0.5 * (np.asarray(node_x_m[:-1]) + np.asarray(node_x_m[1:]))
    return tuple(int(min(np.searchsorted(ends, m), len(ends) - 1)) for m in mids)


def add_beam_element_tube(mbs: Any, desc: Description, layout: TubeLayout, nodes: list[int], m_ground: int,
                          lateral_dashpot_n_s_m: float) -> None:
    """``ObjectBeamGeometricallyExact`` elements between the tube nodes, plus lumped lateral dashpots.

    Every element takes the section properties of the tube section it lies in
    (``desc.tube.segments``, :func:`element_segments`).
    """
    sections = [_exudyn_section(seg) for seg in desc.tube.segments]
    x = layout.node_x_m
    for k, j in enumerate(element_segments(desc, x)):
        mbs.AddObject(eii.ObjectBeamGeometricallyExact(
            nodeNumbers=[nodes[k], nodes[k + 1]], length=x[k + 1] - x[k], sectionData=sections[j]))
    if lateral_dashpot_n_s_m > 0.0:
        for k in range(layout.n_nodes):
            if k in layout.sleeve_nodes:
                continue
            for c in (1, 2):
                mk = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=nodes[k], coordinate=c))
                mbs.AddObject(eii.ObjectConnectorCoordinateSpringDamper(
                    markerNumbers=[m_ground, mk], stiffness=0.0, damping=lateral_dashpot_n_s_m))


def add_tube_supports(mbs: Any, layout: TubeLayout, nodes: list[int], m_ground: int, *,
                      include_damping: bool = True) -> None:
    """Hold axial translation and torsion of every tube node, and add the supports.

    Pinned (sleeves): the lateral translations u_y, u_z held; clamped: also the bending
    rotations r_y, r_z (``ObjectConnectorCoordinate`` to ground). Elastic:
    ``ObjectConnectorCoordinateSpringDamper`` to ground on u_y and u_z (stiffness and dashpot)
    and on r_y and r_z (rotational stiffness); a built-in Exudyn item, no Python callback.
    ``include_damping`` False leaves the dashpots out (the undamped model).
    """
    for k, node in enumerate(nodes):
        held = (0, 3, 1, 2) if k in layout.sleeve_nodes else (0, 3)
        if k in layout.clamped_nodes:
            held = held + (4, 5)
        for c in held:
            mk = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=c))
            mbs.AddObject(eii.ObjectConnectorCoordinate(markerNumbers=[m_ground, mk]))
    for sup in layout.elastic_supports:
        damping = sup.damping_n_s_m if include_damping else 0.0
        springs = ((1, sup.stiffness_n_m, damping), (2, sup.stiffness_n_m, damping),
                   (4, sup.rotational_stiffness_n_m_rad, 0.0), (5, sup.rotational_stiffness_n_m_rad, 0.0))
        for c, stiffness, dashpot in springs:
            if stiffness == 0.0 and dashpot == 0.0:
                continue  # nothing to add: a free coordinate
            mk = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=nodes[sup.tube_node], coordinate=c))
            mbs.AddObject(eii.ObjectConnectorCoordinateSpringDamper(
                markerNumbers=[m_ground, mk], stiffness=float(stiffness), damping=float(dashpot)))


def add_rotor(mbs: Any, desc: Description, layout: TubeLayout, tip_node: int, tip_q: np.ndarray,
              tip_qd: np.ndarray, drive: Drive, unbalance_kg_m: float = 0.0) -> tuple[int, int, Any]:
    """Rigid rotor on its own node, on a rigid hub: revolute joint to the tube tip and the spin drive.

    Returns (rotor node, rotor body, the drive's symbolic user function or None). Principal
    inertias (J_e, J_m - dJ, J_m + dJ) about the centre of mass; the joint frames are rotated
    so that their local z is the node x axis (:data:`_JOINT_FRAME`).

    The hub: the rotor node sits at ``layout.rotor_x_m`` = tip + d, d = ``rotor.offset_m``,
    along x. The joint's tip-side marker is the tip node's frame; its rotor-side marker is the
    rotor body's frame at the local position (-d, 0, 0), a point on the spin axis (Exudyn's
    node markers carry no offset, a body marker does). The joint makes that point coincide
    with the tip and the two axes parallel, so the rotor centre is at p_tip + R_tip (d, 0, 0)
    whatever the spin angle: a massless rigid hub. Offset 0: both markers are node frames at
    the same point, as the rotor always was.

    ``unbalance_kg_m`` U = m e puts the centre of mass at e = U / m along the rotor's J1 axis
    (local y, at angle psi from the tube's y): a static unbalance, the 1x forcing
    m e omega^2. Exudyn takes the inertia about the node, so the parallel-axis terms
    m e^2 are added to J_xx and J_zz.
    """
    r = desc.rotor
    if not math.isfinite(unbalance_kg_m):
        raise ModelInputError(f"unbalance_kg_m = {unbalance_kg_m!r}: must be finite")
    offset = float(layout.rotor_offset_m)
    rq, rqd = _rotor_initial(tip_q, tip_qd, float(drive.angle_rad), drive.spin_rate_rad_s, offset)
    rotor_node = int(mbs.AddNode(eii.NodeRigidBodyRxyz(
        referenceCoordinates=[layout.rotor_x_m, 0.0, 0.0, 0.0, 0.0, 0.0],
        initialCoordinates=rq, initialVelocities=rqd)))
    j1, j2 = r.tilt_inertias_kg_m2
    body = {"nodeNumber": rotor_node, "mass": r.mass_kg, "inertia": [r.polar_inertia_kg_m2, j1, j2, 0.0, 0.0, 0.0]}
    if unbalance_kg_m != 0.0:
        e = float(unbalance_kg_m) / r.mass_kg
        me2 = r.mass_kg * e * e
        body.update(inertia=[r.polar_inertia_kg_m2 + me2, j1, j2 + me2, 0.0, 0.0, 0.0], centerOfMass=[0.0, e, 0.0])
    rotor_body = int(mbs.AddObject(eii.ObjectRigidBody(**body)))
    m_tip = mbs.AddMarker(eii.MarkerNodeRigid(nodeNumber=tip_node, localHT=exu.HT(rotation=_JOINT_FRAME)))
    if offset == 0.0:
        m_rot = mbs.AddMarker(eii.MarkerNodeRigid(nodeNumber=rotor_node, localHT=exu.HT(rotation=_JOINT_FRAME)))
    else:  # the hub: the rotor body's point on its spin axis at -offset meets the tip node
        m_rot = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=rotor_body, localHT=exu.HT(
            rotation=_JOINT_FRAME, translation=[-offset, 0.0, 0.0])))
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
    modal_node: int | None = None  # the Craig-Bampton tube's fixed-interface modes (else None)


def add_tube_rotor(mbs: Any, m_ground: int, desc: Description, layout: TubeLayout, initial_state: Any,
                   drive: Drive, *, include_damping: bool = True, lateral_dashpot_n_s_m: float = 0.0,
                   structure: Any = None, unbalance_kg_m: float = 0.0) -> TubeRotorPart:
    """Add one complete tube with supports, rotor, joint and drive; independent of anything else in ``mbs``."""
    if not (math.isfinite(lateral_dashpot_n_s_m) and lateral_dashpot_n_s_m >= 0):
        raise ModelInputError(f"lateral_dashpot_n_s_m = {lateral_dashpot_n_s_m!r}: must be finite and >= 0")
    if layout.tube == TUBE_CRAIG_BAMPTON:
        return _add_craig_bampton_tube_rotor(mbs, m_ground, desc, layout, initial_state, drive, unbalance_kg_m)
    q0, qd0 = initial_node_state(layout, initial_state)
    nodes = add_tube_nodes(mbs, layout, q0, qd0)
    if layout.tube == TUBE_GENERIC_ODE2:
        add_generic_ode2_tube(mbs, desc, layout, nodes, include_damping, structure)
    else:
        add_beam_element_tube(mbs, desc, layout, nodes, m_ground, lateral_dashpot_n_s_m)
    add_tube_supports(mbs, layout, nodes, m_ground, include_damping=include_damping)
    rotor_node, rotor_body, uf = add_rotor(mbs, desc, layout, nodes[-1], q0[-6:], qd0[-6:], drive, unbalance_kg_m)
    return TubeRotorPart(layout=layout, tube_nodes=tuple(nodes), rotor_node=rotor_node, rotor_body=rotor_body,
                         user_functions=() if uf is None else (uf,))


def _add_craig_bampton_tube_rotor(mbs: Any, m_ground: int, desc: Description, layout: TubeLayout,
                                  initial_state: Any, drive: Drive, unbalance_kg_m: float) -> TubeRotorPart:
    """:func:`add_tube_rotor` for the Craig-Bampton tube: tip and modal node, the tip's axial and
    torsion holds, the rotor on the tip."""
    q_all, qd_all = initial_node_state(layout, initial_state)  # checks the state's size and values
    smat = layout.beam_map.selection(layout.n_nodes)
    y0, yd0 = smat @ q_all, smat @ qd_all
    tip, modal = add_craig_bampton_tube(mbs, layout, y0, yd0)
    for c in (0, 3):
        mk = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=tip, coordinate=c))
        mbs.AddObject(eii.ObjectConnectorCoordinate(markerNumbers=[m_ground, mk]))
    tip_q = np.asarray(mbs.GetNode(tip)["initialCoordinates"], dtype=float)
    tip_qd = np.asarray(mbs.GetNode(tip)["initialVelocities"], dtype=float)
    rotor_node, rotor_body, uf = add_rotor(mbs, desc, layout, tip, tip_q, tip_qd, drive, unbalance_kg_m)
    return TubeRotorPart(layout=layout, tube_nodes=(tip,), rotor_node=rotor_node, rotor_body=rotor_body,
                         user_functions=() if uf is None else (uf,), modal_node=modal)
