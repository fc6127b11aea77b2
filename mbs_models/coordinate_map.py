"""Where every lateral coordinate of the tube lives in the multibody model (pure numpy).

Built once per model from the mesh and kept: the simulation reads its sensors through it,
the linearisation projects onto it, and callers select displacements or slopes by the
explicit :attr:`CoordinateMap.kind_of_dof` field (never by parsing labels). No exudyn here,
so the map and the station interpolation are unit-testable without it.

Node coordinates of ``NodeRigidBodyRxyz`` are (u_x, u_y, u_z, r_x, r_y, r_z); the beam
coordinates of :func:`linear_models.fem.build_dof_map` map to them as

==========  ===============  =====
beam DOF    node coordinate  sign
==========  ===============  =====
v           u_y              +1
v'          r_z              +1
w           u_z              +1
w'          r_y              -1  (a rising w(x) tilts the section by -w' about y)
==========  ===============  =====
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from linear_models.fem import build_dof_map, hermite_shape_functions

__all__ = [
    "DOF_DISPLACEMENT",
    "DOF_SLOPE",
    "PLANE_HORIZONTAL",
    "PLANE_VERTICAL",
    "CoordinateMapError",
    "CoordinateMap",
    "node_coordinate",
    "fem_coordinate_map",
    "lateral_coordinate_map",
    "station_weights",
]

#: Kind of a lateral coordinate: the displacement (v or w, m) or its slope (v' or w', rad).
DOF_DISPLACEMENT = "displacement"
DOF_SLOPE = "slope"
_KINDS = (DOF_DISPLACEMENT, DOF_SLOPE)
#: Bending planes: horizontal (v, displacement along y), vertical (w, along z).
PLANE_HORIZONTAL = 0
PLANE_VERTICAL = 1
_NAMES = (("v", "v'"), ("w", "w'"))

# (node coordinate, sign) of (plane, kind index): see the module docstring's table.
_SIGN_MAP: dict[tuple[int, int], tuple[int, float]] = {
    (0, 0): (1, 1.0),   # v  -> u_y
    (0, 1): (5, 1.0),   # v' -> r_z
    (1, 0): (2, 1.0),   # w  -> u_z
    (1, 1): (4, -1.0),  # w' -> r_y, tilt about y = -w'
}


class CoordinateMapError(ValueError):
    """A station or coordinate request outside the map (names the field and value)."""


def node_coordinate(plane: int, kind: str) -> tuple[int, float]:
    """(node coordinate 0..5, sign) of a lateral coordinate; beam DOF = sign * node coordinate."""
    if plane not in (PLANE_HORIZONTAL, PLANE_VERTICAL):
        raise CoordinateMapError(f"plane = {plane!r}: expected 0 (horizontal) or 1 (vertical)")
    if kind not in _KINDS:
        raise CoordinateMapError(f"kind = {kind!r}: expected one of {', '.join(_KINDS)}")
    return _SIGN_MAP[(plane, _KINDS.index(kind))]


@dataclass(frozen=True)
class CoordinateMap:
    """Lateral coordinates on a set of tube nodes, fem ordering (plane, node, kind).

    Attributes
    ----------
    labels : coordinate names (e.g. ``"v@3.80"``), for people only.
    node_x_m : axial positions of the nodes this map is defined on, m.
    node_of_dof : index into ``node_x_m`` of every coordinate.
    tube_node_of_dof : index into the model's tube nodes (``ModelHandle.tube_nodes``).
    coordinate_of_dof : node coordinate 0..5 (u_x, u_y, u_z, r_x, r_y, r_z).
    sign_of_dof : +1 / -1, coordinate = sign * node coordinate.
    plane_of_dof : 0 horizontal, 1 vertical.
    kind_of_dof : :data:`DOF_DISPLACEMENT` or :data:`DOF_SLOPE`.
    tip_displacements, tip_slopes : indices of (v, w) and (v', w') at the last node (-1 where
        held, as :class:`linear_models.fem.DofMap` gives them).
    """

    labels: tuple[str, ...]
    node_x_m: tuple[float, ...]
    node_of_dof: tuple[int, ...]
    tube_node_of_dof: tuple[int, ...]
    coordinate_of_dof: tuple[int, ...]
    sign_of_dof: tuple[float, ...]
    plane_of_dof: tuple[int, ...]
    kind_of_dof: tuple[str, ...]
    tip_displacements: tuple[int, int]
    tip_slopes: tuple[int, int]

    @property
    def n_dof(self) -> int:
        return len(self.labels)

    @property
    def displacement_dofs(self) -> np.ndarray:
        """Indices of the displacement-type coordinates (v, w)."""
        return np.array([i for i, k in enumerate(self.kind_of_dof) if k == DOF_DISPLACEMENT], dtype=int)

    def index(self, plane: int, node: int, kind: str) -> int:
        """Index of (plane, node of ``node_x_m``, kind); -1 if that coordinate is held (a support)."""
        for i, (p, n, k) in enumerate(zip(self.plane_of_dof, self.node_of_dof, self.kind_of_dof)):
            if p == plane and n == node and k == kind:
                return i
        return -1

    def selection(self, n_tube_nodes: int) -> np.ndarray:
        """Signed selection S (n_dof x 6 n_tube_nodes) with y = S q_tube."""
        s = np.zeros((self.n_dof, 6 * n_tube_nodes))
        s[np.arange(self.n_dof), 6 * np.asarray(self.tube_node_of_dof) + np.asarray(self.coordinate_of_dof)] = \
            self.sign_of_dof
        return s

    def to_dict(self) -> dict[str, Any]:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in self.__dict__.items()}


def _coordinate_map(node_x: Sequence[float], tube_node: Sequence[int], held: set[int], held_slopes: set[int],
                    label_format: str) -> CoordinateMap:
    """Coordinates of every node, without the displacements of ``held`` and the slopes of ``held_slopes``."""
    cols: dict[str, list] = {k: [] for k in ("labels", "node", "tube", "coord", "sign", "plane", "kind")}
    for p in (PLANE_HORIZONTAL, PLANE_VERTICAL):
        for n, x in enumerate(node_x):
            for ki, kind in enumerate(_KINDS):
                if n in (held if kind == DOF_DISPLACEMENT else held_slopes):
                    continue
                c, sg = _SIGN_MAP[(p, ki)]
                for key, val in zip(cols, (label_format.format(_NAMES[p][ki], x), n, tube_node[n], c, sg, p, kind)):
                    cols[key].append(val)
    last = len(node_x) - 1
    tip_idx = {(p, k): i for i, (p, n, k) in enumerate(zip(cols["plane"], cols["node"], cols["kind"])) if n == last}
    return CoordinateMap(
        labels=tuple(cols["labels"]), node_x_m=tuple(float(x) for x in node_x), node_of_dof=tuple(cols["node"]),
        tube_node_of_dof=tuple(cols["tube"]), coordinate_of_dof=tuple(cols["coord"]),
        sign_of_dof=tuple(cols["sign"]), plane_of_dof=tuple(cols["plane"]), kind_of_dof=tuple(cols["kind"]),
        tip_displacements=(tip_idx.get((0, DOF_DISPLACEMENT), -1), tip_idx.get((1, DOF_DISPLACEMENT), -1)),
        tip_slopes=(tip_idx.get((0, DOF_SLOPE), -1), tip_idx.get((1, DOF_SLOPE), -1)),
    )


def fem_coordinate_map(desc: Any, tube_node_of_fem_node: Sequence[int], *, dof_map: Any = None) -> CoordinateMap:
    """The linear model's beam coordinates (order and labels of :func:`linear_models.fem.build_dof_map`).

    ``tube_node_of_fem_node[j]`` is the multibody tube node at fem node j. ``dof_map`` is
    ``build_dof_map(desc)`` if the caller has already built it (it is built here otherwise).
    The displacements of its ``sleeve_nodes`` (pinned and clamped supports) and the slopes of
    its ``clamped_nodes`` are held, so they are not coordinates here either.
    """
    dm = build_dof_map(desc) if dof_map is None else dof_map
    if len(tube_node_of_fem_node) != dm.n_nodes:
        raise CoordinateMapError(f"tube_node_of_fem_node: {len(tube_node_of_fem_node)} entries for "
                                 f"{dm.n_nodes} fem nodes")
    cmap = _coordinate_map(dm.node_x_m, tube_node_of_fem_node, set(dm.sleeve_nodes), set(dm.clamped_nodes),
                           "{}@{:.2f}")
    if cmap.labels != tuple(dm.labels()):  # the fem ordering is the contract of this map
        raise AssertionError("coordinate map order differs from linear_models.fem.build_dof_map")
    return cmap


def lateral_coordinate_map(node_x_m: Sequence[float], sleeve_nodes: set[int],
                           clamped_nodes: set[int] | frozenset[int] = frozenset()) -> CoordinateMap:
    """All lateral coordinates of every tube node (fem ordering), held ones removed.

    ``sleeve_nodes`` : nodes whose displacements are held (pinned and clamped supports);
    ``clamped_nodes`` : nodes whose slopes are held too (clamped supports).
    """
    return _coordinate_map(node_x_m, range(len(node_x_m)), set(sleeve_nodes), set(clamped_nodes), "{}@{:.3f}")


def station_weights(cmap: CoordinateMap, x_m: float, plane: int, *, derivative: int = 0) -> np.ndarray:
    """Row w with (w . y) = lateral displacement (or its x-derivative) at station ``x_m``.

    Cubic Hermite interpolation of the element containing ``x_m`` (the Euler-Bernoulli
    shape functions, exact for the GenericODE2 tube); held coordinates contribute zero.
    The same row applied to y'' gives the station's acceleration, so a sensor station at any
    x needs only the node sensors the model records anyway.

    Parameters
    ----------
    cmap : the coordinate map (nodes ascending in x).
    x_m : axial position, m, within [first node, last node].
    plane : :data:`PLANE_HORIZONTAL` or :data:`PLANE_VERTICAL`.
    derivative : 0 displacement, 1 slope, 2 curvature.
    """
    xs = np.asarray(cmap.node_x_m)
    x = float(x_m)
    if not (np.isfinite(x) and xs[0] <= x <= xs[-1]):
        raise CoordinateMapError(f"x_m = {x_m!r}: station must lie on the tube, {xs[0]:g} .. {xs[-1]:g} m")
    if derivative not in (0, 1, 2):
        raise CoordinateMapError(f"derivative = {derivative!r}: expected 0, 1 or 2")
    node_coordinate(plane, DOF_DISPLACEMENT)  # validates the plane
    e = min(int(np.searchsorted(xs, x, side="right")) - 1, len(xs) - 2)
    length = xs[e + 1] - xs[e]
    shapes = hermite_shape_functions((x - xs[e]) / length, length)[derivative]
    w = np.zeros(cmap.n_dof)
    for s, (node, kind) in zip(shapes, ((e, DOF_DISPLACEMENT), (e, DOF_SLOPE), (e + 1, DOF_DISPLACEMENT),
                                        (e + 1, DOF_SLOPE))):
        i = cmap.index(plane, node, kind)
        if i >= 0:
            w[i] = s
    return w
