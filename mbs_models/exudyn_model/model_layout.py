"""Where the tube's nodes and coordinates are, decided from the description before Exudyn is touched.

:func:`tube_layout` places the multibody tube nodes (the fem mesh, or a refinement of it
for the beam-element tube), decides which of them the supports hold (pinned: the lateral
translations; clamped: also the two bending rotations) or spring to ground (elastic), where
the rotor sits (``rotor.offset_m`` beyond the tip on a rigid hub) and builds the coordinate
maps (:mod:`mbs_models.coordinate_map`); :func:`initial_node_state` turns a beam state into
node coordinates. :class:`ModelLayout` bundles everything that depends on the description
and the tube only -- build it once per description and pass it on. No exudyn here.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from physical_description import Description
from linear_models.fem import DofMap, StructureMatrices, build_dof_map, structure_matrices

from ..coordinate_map import CoordinateMap, fem_coordinate_map, lateral_coordinate_map
from ..tube_reduction import TubeReduction, TubeReductionError, craig_bampton_tube
from .model_inputs import (
    DEFAULT_BEAM_ELEMENTS,
    TUBE_BEAM_ELEMENTS,
    TUBE_CRAIG_BAMPTON,
    TUBE_GENERIC_ODE2,
    TUBE_KINDS,
    ModelInputError,
    ModelStructureError,
)

__all__ = ["BeamCoordinateMap", "ElasticSupport", "TubeLayout", "tube_layout", "initial_node_state", "ModelLayout"]

#: A support must sit on a fem node (the mesh puts nodes at supports, :func:`linear_models.fem.build_dof_map`);
#: the nearest node farther than this fraction of the tube length means the mesh and the
#: supports disagree (a bug, not bad input).
SUPPORT_NODE_TOLERANCE = 1e-9

#: The linear model's beam coordinates in the multibody model: one map class for the fem and
#: the lateral coordinates (:class:`mbs_models.coordinate_map.CoordinateMap`).
BeamCoordinateMap = CoordinateMap


def _beam_mesh(dm: DofMap, n_elements: int) -> tuple[list[float], list[int]]:
    """Beam-element node positions containing every fem node; returns (x, index of fem nodes)."""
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


@dataclass(frozen=True)
class ElasticSupport:
    """An elastic support on a tube node: springs and a dashpot to ground, the same in y and z.

    Attributes
    ----------
    tube_node : index of the tube node it acts on.
    x_m : its axial position, m.
    stiffness_n_m : translational spring on u_y and u_z, N/m.
    rotational_stiffness_n_m_rad : rotational spring on the bending rotations r_y and r_z, N m/rad.
    damping_n_s_m : translational dashpot on u_y and u_z, N s/m.
    """

    tube_node: int
    x_m: float
    stiffness_n_m: float
    rotational_stiffness_n_m_rad: float
    damping_n_s_m: float


@dataclass(frozen=True)
class TubeLayout:
    """Geometry and coordinate maps of one tube, decided before anything is added to Exudyn.

    Attributes
    ----------
    tube : ``"generic_ode2"``, ``"beam_elements"`` or ``"craig_bampton"``.
    node_x_m : axial positions of the multibody tube nodes, m (the Craig-Bampton tube: the
        fem nodes its beam coordinates are recovered at; only the tip is a node in Exudyn).
    tube_node_of_fem_node : tube node at every fem node of :func:`linear_models.fem.build_dof_map`.
    sleeve_nodes : tube nodes whose lateral translations are held (pinned and clamped supports).
    beam_map : the linear model's beam coordinates (fem nodes).
    lateral_map : every lateral coordinate of every tube node (fem ordering convention).
    clamped_nodes : tube nodes whose two bending rotations are held too (clamped supports).
    elastic_supports : the elastic supports, each on its tube node.
    rotor_offset_m : the rotor centre's distance beyond the tip along x (a rigid hub), m.
    reduction : the Craig-Bampton tube's :class:`~mbs_models.tube_reduction.TubeReduction`
        (None for the other tubes).
    """

    tube: str
    node_x_m: tuple[float, ...]
    tube_node_of_fem_node: tuple[int, ...]
    sleeve_nodes: frozenset[int]
    beam_map: CoordinateMap
    lateral_map: CoordinateMap
    clamped_nodes: frozenset[int] = frozenset()
    elastic_supports: tuple[ElasticSupport, ...] = ()
    rotor_offset_m: float = 0.0
    reduction: TubeReduction | None = None

    @property
    def n_nodes(self) -> int:
        return len(self.node_x_m)

    @property
    def rotor_x_m(self) -> float:
        """Axial position of the rotor centre (its node's reference position), m."""
        return self.node_x_m[-1] + self.rotor_offset_m


def _fem_node_at(dm: DofMap, x_m: float, key: str) -> int:
    """The fem node at a support position; :class:`ModelStructureError` if the mesh has none there."""
    xs = np.asarray(dm.node_x_m)
    j = int(np.argmin(np.abs(xs - x_m)))
    if abs(xs[j] - x_m) > SUPPORT_NODE_TOLERANCE * max(abs(xs[-1] - xs[0]), 1.0):
        raise ModelStructureError(f"{key} = {x_m!r}: the fem mesh has no node there (nearest {xs[j]!r} m)")
    return j


def tube_layout(desc: Description, tube: str = TUBE_GENERIC_ODE2,
                n_elements: int = DEFAULT_BEAM_ELEMENTS, *, dof_map: DofMap | None = None) -> TubeLayout:
    """Tube nodes and coordinate maps: the fem mesh (GenericODE2) or a refinement of it (beam elements).

    ``dof_map`` : :func:`linear_models.fem.build_dof_map` of ``desc`` if the caller has it
    (:meth:`ModelLayout.build`); built here otherwise.
    """
    if tube not in TUBE_KINDS:
        raise ModelInputError(f"tube = {tube!r}: expected one of {', '.join(TUBE_KINDS)}")
    dm = build_dof_map(desc) if dof_map is None else dof_map
    if tube in (TUBE_GENERIC_ODE2, TUBE_CRAIG_BAMPTON):
        node_x, fem_nodes = list(dm.node_x_m), list(range(dm.n_nodes))
    else:
        if isinstance(n_elements, bool) or not isinstance(n_elements, (int, np.integer)):
            raise ModelInputError(f"n_elements = {n_elements!r}: expected a whole number")
        node_x, fem_nodes = _beam_mesh(dm, int(n_elements))
    sleeves = frozenset(fem_nodes[k] for k in dm.sleeve_nodes)
    clamped = frozenset(fem_nodes[k] for k in dm.clamped_nodes)
    elastic = tuple(
        ElasticSupport(tube_node=fem_nodes[_fem_node_at(dm, s.x_m, f"supports[{i}].x_m")], x_m=float(s.x_m),
                       stiffness_n_m=float(s.stiffness_n_m),
                       rotational_stiffness_n_m_rad=float(s.rotational_stiffness_n_m_rad),
                       damping_n_s_m=float(s.damping_n_s_m))
        for i, s in enumerate(desc.support_list) if s.kind == "elastic")
    return TubeLayout(tube=tube, node_x_m=tuple(float(x) for x in node_x), tube_node_of_fem_node=tuple(fem_nodes),
                      sleeve_nodes=sleeves, beam_map=fem_coordinate_map(desc, fem_nodes, dof_map=dm),
                      lateral_map=lateral_coordinate_map(node_x, set(sleeves), set(clamped)),
                      clamped_nodes=clamped, elastic_supports=elastic, rotor_offset_m=float(desc.rotor.offset_m))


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
    (enough for a tiny perturbation); held translations (sleeves) and held rotations
    (clamped supports) stay zero.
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
        for k in layout.clamped_nodes:
            for vec in (q0, qd0):
                vec[6 * k + 4] = vec[6 * k + 5] = 0.0
    return q0, qd0


@dataclass(frozen=True, eq=False)
class ModelLayout:
    """Everything the model takes from one description before Exudyn is touched; build it once.

    The fem DOF map, the tube layout (nodes, sleeves, coordinate maps) and, for the
    GenericODE2 tube, the structural matrices depend on the description and the tube only,
    not on the speed, the drive, the initial state or the run. A caller that runs many
    simulations of one description (the validate sweep: several trajectories at two or
    three step sizes per speed) builds this once with :meth:`build` (or
    :meth:`~mbs_models.exudyn_model.ModelOptions.layout_for`) and passes it to
    :func:`~mbs_models.exudyn_model.default_perturbation`,
    :func:`~mbs_models.exudyn_model.simulate` and
    :func:`~mbs_models.exudyn_model.build_copies`; without it each of them decides the
    layout again (before this class: :func:`linear_models.fem.build_dof_map` three to
    four times per run).

    What it saves is small. Measured (default description, one thread, ``timeit`` min of 5):
    :meth:`build` takes 0.5 ms on an idle core (build_dof_map 20 us, tube_layout 117 us,
    structure_matrices 332 us) and 1.2 ms on the shared, loaded machine, where passing it
    took :func:`~mbs_models.exudyn_model.build_copies` from 4.4 to 2.7 ms and
    :func:`~mbs_models.exudyn_model.default_perturbation` from 130 to 50 us per run;
    one validate trajectory (11 periods of 100 steps) takes 120 ms idle, 300 ms loaded.
    So ~0.5-1 % per run: the gain is one place where the layout of a description is
    decided, not speed. Carrying it across processes would cost about as much in pickling
    as rebuilding it, so each worker (each validated speed) builds its own.

    Attributes
    ----------
    description : the description it was built from.
    dof_map : :func:`linear_models.fem.build_dof_map` of it (the fem beam coordinates).
    geometry : the :class:`TubeLayout` (tube nodes, supports, rotor position, coordinate maps).
    n_elements : beam elements of the beam-element tube (unused for the other tubes).
    structure : :func:`linear_models.fem.structure_matrices` for the GenericODE2 and
        Craig-Bampton tubes, else None.
    cutoff_rad_s : the Craig-Bampton tube's fixed-interface cutoff, rad/s (None for the others).
    include_damping : whether the Craig-Bampton tube's reduced damping is the description's
        (the other tubes take damping when they are built).
    """

    description: Description
    dof_map: DofMap
    geometry: TubeLayout
    n_elements: int
    structure: StructureMatrices | None
    cutoff_rad_s: float | None = None
    include_damping: bool = True

    @classmethod
    def build(cls, desc: Description, tube: str = TUBE_GENERIC_ODE2,
              n_elements: int = DEFAULT_BEAM_ELEMENTS, *, cutoff_rad_s: float | None = None,
              include_damping: bool = True) -> "ModelLayout":
        """The layout of ``desc`` for ``tube`` (and ``n_elements`` beam elements, or the
        Craig-Bampton tube's ``cutoff_rad_s``)."""
        dm = build_dof_map(desc)
        geometry = tube_layout(desc, tube, n_elements, dof_map=dm)
        structure = structure_matrices(desc) if tube in (TUBE_GENERIC_ODE2, TUBE_CRAIG_BAMPTON) else None
        if tube == TUBE_CRAIG_BAMPTON:
            if cutoff_rad_s is None:
                raise ModelInputError(f"reduction_cutoff_rad_s = None: the '{TUBE_CRAIG_BAMPTON}' tube needs "
                                      "the cutoff of its fixed-interface modes (rad/s)")
            try:
                red = craig_bampton_tube(structure, cutoff_rad_s, include_damping=include_damping)
            except TubeReductionError as exc:
                raise ModelInputError(f"reduction_{exc}") from exc
            geometry = dataclasses.replace(geometry, reduction=red)
        return cls(description=desc, dof_map=dm, geometry=geometry, n_elements=n_elements, structure=structure,
                   cutoff_rad_s=None if tube != TUBE_CRAIG_BAMPTON else float(cutoff_rad_s),
                   include_damping=bool(include_damping))

    @property
    def tube(self) -> str:
        """``generic_ode2`` or ``beam_elements``."""
        return self.geometry.tube

    @property
    def n_beam_dof(self) -> int:
        """Number of beam coordinates (the fem free DOFs)."""
        return self.dof_map.n_dof

    def require(self, desc: Description, tube: str | None = None, n_elements: int | None = None) -> None:
        """Raise :class:`ModelInputError` unless this is the layout of ``desc`` (and ``tube``, ``n_elements``).

        A layout passed in with another description or tube would build a different model
        silently; this makes it an error that names the mismatch. ``None`` skips that check.
        """
        if self.description is not desc and self.description != desc:
            raise ModelInputError("layout: built for another description than the one simulated")
        if tube is not None and self.tube != tube:
            raise ModelInputError(f"layout: built for tube = {self.tube!r}, the options ask for {tube!r}")
        if n_elements is not None and self.tube == TUBE_BEAM_ELEMENTS and self.n_elements != n_elements:
            raise ModelInputError(f"layout: built with n_elements = {self.n_elements!r}, the options ask for "
                                  f"{n_elements!r}")

    def require_reduction(self, cutoff_rad_s: float | None, include_damping: bool) -> None:
        """Raise :class:`ModelInputError` unless a Craig-Bampton layout has this cutoff and damping."""
        if self.tube != TUBE_CRAIG_BAMPTON:
            return
        if cutoff_rad_s is not None and self.cutoff_rad_s != float(cutoff_rad_s):
            raise ModelInputError(f"layout: built with reduction_cutoff_rad_s = {self.cutoff_rad_s!r}, the options "
                                  f"ask for {cutoff_rad_s!r}")
        if self.include_damping != bool(include_damping):
            raise ModelInputError(f"layout: built with include_damping = {self.include_damping!r}, the options "
                                  f"ask for {include_damping!r}")
