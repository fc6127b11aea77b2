"""Euler-Bernoulli beam finite elements for the tube, in two bending planes.

Pure numerics: functions of a :class:`physical_description.Description`, no I/O.
These structural matrices are the one piece the multibody side may share.

Conventions
-----------
x runs along the tube, y is horizontal, z vertical. Each node carries, per plane,
a lateral displacement and its slope (d/dx of the displacement):

* horizontal plane: (v, v'), stiffness EI_z = ``stiffness_factor_z`` * E I;
* vertical plane:   (w, w'), stiffness EI_y = E I.

Free DOFs are ordered plane by plane (horizontal first), node by node, (disp, slope)
within a node, with the lateral displacements at the sleeves removed.
For the paper's mesh (sleeves at 0, 1.5, 3.0 m, tip at 3.8 m, one element per span)
that gives 4 nodes, 2 x (8 - 3) = 10 DOF.

Structures beyond the glider (``docs/structures.md``): nodes sit at 0, every section end,
every support and the tip (:attr:`physical_description.Description.span_ends_m`), each element
takes the properties of the tube section it lies in, a pinned support removes the node's
lateral displacements, a clamped one its slopes too, and an elastic one removes nothing but
adds springs to K and dashpots to the damping (:func:`support_stiffness`, :func:`support_damping`).

With this choice the small tilt of the rotor about y is -w' and about z is +v';
see :mod:`linear_models.rotor` for what that does to the gyroscopic terms.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physical_description import Description

__all__ = [
    "hermite_shape_functions",
    "beam_element_matrices",
    "DofMap",
    "TubeMatrices",
    "StructureMatrices",
    "build_dof_map",
    "assemble_tube",
    "support_stiffness",
    "support_damping",
    "rotor_hub_transformation",
    "structure_matrices",
    "modal_damping_matrix",
    "ModalResult",
    "modes_at_rest",
]

PLANES = ("horizontal", "vertical")


def beam_element_matrices(length_m: float, ei_n_m2: float, rho_a_kg_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and consistent mass of a 2-node Euler-Bernoulli element.

    DOFs (w1, w1', w2, w2'); no rotary inertia of the cross-section.

    Parameters
    ----------
    length_m : element length l, m.
    ei_n_m2 : bending stiffness EI, N m^2.
    rho_a_kg_m : mass per length, kg/m.

    Returns
    -------
    (K, M) : 4x4 arrays in N/m, N, N m units (per DOF pair) and kg, kg m, kg m^2.

    Examples
    --------
    >>> K, M = beam_element_matrices(2.0, 1.0, 420.0 / 2.0)
    >>> float(M.sum()), float(K[0, 0])
    (428.0, 1.5)
    >>> float(M[0::2, 0::2].sum())  # translational entries: the element mass rho_a l
    420.0
    """
    l = float(length_m)
    k = ei_n_m2 / l**3 * np.array(
        [
            [ 12.0,   6 * l,     -12.0,   6 * l    ],
            [  6 * l, 4 * l**2,   -6 * l, 2 * l**2 ],
            [-12.0,  -6 * l,      12.0,  -6 * l    ],
            [  6 * l, 2 * l**2,   -6 * l, 4 * l**2 ],
        ]
    )  # fmt: skip
    m = rho_a_kg_m * l / 420.0 * np.array(
        [
            [156.0,    22 * l,    54.0,   -13 * l   ],
            [ 22 * l,   4 * l**2, 13 * l,  -3 * l**2],
            [ 54.0,    13 * l,   156.0,   -22 * l   ],
            [-13 * l,  -3 * l**2, -22 * l,  4 * l**2],
        ]
    )  # fmt: skip
    return k, m


@dataclass(frozen=True)
class DofMap:
    """Where each free DOF sits.

    Attributes
    ----------
    node_x_m : axial node positions, m.
    sleeve_nodes : indices of nodes whose lateral displacements are held (the sleeves; every
        pinned and clamped support).
    free : for every full-model DOF (plane, node, kind) its free index or -1.
        Full index = plane * 2 * n_nodes + 2 * node + kind (kind 0 disp, 1 slope).
    clamped_nodes : indices of nodes whose slopes are held too (clamped supports).
    """

    node_x_m: tuple[float, ...]
    sleeve_nodes: tuple[int, ...]
    free: tuple[int, ...]
    clamped_nodes: tuple[int, ...] = ()

    @property
    def n_nodes(self) -> int:
        return len(self.node_x_m)

    @property
    def n_dof(self) -> int:
        return sum(1 for f in self.free if f >= 0)

    def index(self, plane: int, node: int, kind: int) -> int:
        """Free index of (plane 0 horizontal / 1 vertical, node, kind 0 disp / 1 slope); -1 if fixed."""
        return self.free[plane * 2 * self.n_nodes + 2 * node + kind]

    @property
    def tip_node(self) -> int:
        return self.n_nodes - 1

    def _tip(self, kind: int) -> tuple[int, int]:
        out = (self.index(0, self.tip_node, kind), self.index(1, self.tip_node, kind))
        if min(out) < 0:  # the description refuses a held rotor end; -1 would index the last free DOF
            raise RuntimeError(
                f"internal error: the rotor node's {('displacements', 'slopes')[kind]} are held (free indices "
                f"{out}); the rotor end must be free (physical_description refuses pinned and clamped supports "
                "there)")
        return out

    @property
    def tip_displacements(self) -> tuple[int, int]:
        """Free indices of (v, w) at the rotor node (RuntimeError if they are held: never a -1)."""
        return self._tip(0)

    @property
    def tip_slopes(self) -> tuple[int, int]:
        """Free indices of (v', w') at the rotor node (RuntimeError if they are held: never a -1)."""
        return self._tip(1)

    def labels(self) -> list[str]:
        """Human-readable name of each free DOF, e.g. ``'v@3.80'``, ``"w'@1.50"``."""
        names = [""] * self.n_dof
        for p, (d, s) in enumerate((("v", "v'"), ("w", "w'"))):
            for n, x in enumerate(self.node_x_m):
                for kind, nm in enumerate((d, s)):
                    i = self.index(p, n, kind)
                    if i >= 0:
                        names[i] = f"{nm}@{x:.2f}"
        return names


def _node_of(xs: list[float], x: float) -> int:
    """The node at position ``x`` (every support and section end is a span end, hence a node)."""
    return int(np.argmin(np.abs(np.array(xs) - x)))


def build_dof_map(desc: Description) -> DofMap:
    """Nodes at span ends subdivided ``elements_per_span`` times; held translations and slopes removed.

    Span ends are :attr:`~physical_description.Description.span_ends_m` (0, section ends,
    supports, the tip). Pinned and clamped supports remove the node's lateral displacements
    (``sleeve_nodes``), clamped ones its slopes too (``clamped_nodes``).
    """
    t = desc.tube
    ends = desc.span_ends_m
    xs: list[float] = [ends[0]]
    for a, b in zip(ends[:-1], ends[1:]):
        for j in range(1, t.elements_per_span + 1):
            xs.append(a + (b - a) * j / t.elements_per_span)
    supports = desc.support_list
    sleeve_nodes = tuple(_node_of(xs, s.x_m) for s in supports if s.holds_translation)
    clamped_nodes = tuple(_node_of(xs, s.x_m) for s in supports if s.holds_slope)
    n = len(xs)
    free = []
    counter = 0
    for _plane in range(2):
        for node in range(n):
            for kind in range(2):
                if (kind == 0 and node in sleeve_nodes) or (kind == 1 and node in clamped_nodes):
                    free.append(-1)
                else:
                    free.append(counter)
                    counter += 1
    return DofMap(node_x_m=tuple(xs), sleeve_nodes=sleeve_nodes, free=tuple(free), clamped_nodes=clamped_nodes)


@dataclass(frozen=True)
class TubeMatrices:
    """Tube alone (no rotor) on the free DOFs.

    Attributes
    ----------
    dofs : the DOF map.
    mass : consistent mass, symmetric positive definite.
    stiffness : bending stiffness, symmetric; positive definite when pinned and clamped supports
        remove the rigid-body modes (elastic supports add their springs in :func:`structure_matrices`).
    """

    dofs: DofMap
    mass: np.ndarray
    stiffness: np.ndarray


def element_segments(desc: Description, dm: DofMap) -> list:
    """The :class:`~physical_description.TubeSegment` each element lies in (by its midpoint)."""
    segs = desc.tube.segments
    ends = np.array([g.x_end_m for g in segs])
    out = []
    for e in range(dm.n_nodes - 1):
        mid = 0.5 * (dm.node_x_m[e] + dm.node_x_m[e + 1])
        out.append(segs[min(int(np.searchsorted(ends, mid)), len(segs) - 1)])
    return out


def assemble_tube(desc: Description) -> TubeMatrices:
    """Assemble the tube's mass and stiffness matrices in both planes (each element its section's EI, rho A)."""
    dm = build_dof_map(desc)
    n = dm.n_nodes
    full = 4 * n
    k_full = np.zeros((full, full))
    m_full = np.zeros((full, full))
    segs = element_segments(desc, dm)
    for plane in range(2):
        for e in range(n - 1):
            g = segs[e]
            ei = g.bending_stiffness_z_n_m2 if plane == 0 else g.bending_stiffness_y_n_m2
            l = dm.node_x_m[e + 1] - dm.node_x_m[e]
            ke, me = beam_element_matrices(l, ei, g.mass_per_length_kg_m)
            idx = plane * 2 * n + 2 * e + np.arange(4)
            k_full[np.ix_(idx, idx)] += ke
            m_full[np.ix_(idx, idx)] += me
    keep = np.array([i for i, f in enumerate(dm.free) if f >= 0])
    return TubeMatrices(
        dofs=dm,
        mass=m_full[np.ix_(keep, keep)],
        stiffness=k_full[np.ix_(keep, keep)],
    )


def _support_diagonal(desc: Description, dm: DofMap, per_kind: tuple[str, str]) -> np.ndarray:
    """Diagonal matrix on the free DOFs: each elastic support's ``per_kind`` values (disp, slope), both planes."""
    d = np.zeros(dm.n_dof)
    for sp in desc.support_list:
        if not sp.is_elastic:
            continue
        node = _node_of(list(dm.node_x_m), sp.x_m)
        for plane in range(2):
            for kind, name in enumerate(per_kind):
                if name:
                    d[dm.index(plane, node, kind)] += getattr(sp, name)
    return np.diag(d)


def support_stiffness(desc: Description, dm: DofMap) -> np.ndarray:
    """The elastic supports' springs on the free DOFs: ``stiffness_n_m`` on the node's lateral
    displacements (N/m) and ``rotational_stiffness_n_m_rad`` on its slopes (N m/rad), y and z alike.

    Diagonal; zero for a description without elastic supports.
    """
    return _support_diagonal(desc, dm, ("stiffness_n_m", "rotational_stiffness_n_m_rad"))


def support_damping(desc: Description, dm: DofMap) -> np.ndarray:
    """The elastic supports' dashpots on the free DOFs: ``damping_n_s_m`` on the lateral displacements, N s/m."""
    return _support_diagonal(desc, dm, ("damping_n_s_m", ""))


def rotor_hub_transformation(offset_m: float) -> np.ndarray:
    """T with (rotor centre displacement, rotor tilt slope) = T (tip displacement, tip slope), one plane.

    The rotor sits on a rigid massless hub at ``offset_m`` beyond the tip along x. A rigid body
    rotated by the small slope s about the tip moves its point at distance a by a s, so its centre
    moves by u_r = u + a s; its tilt is the slope itself, s_r = s::

        T = [[1, a],
             [0, 1]].

    The rotor's kinetic energy 1/2 m u_r'^2 + 1/2 J s'^2 becomes 1/2 q'^T T^T diag(m, J) T q' on
    q = (u, s), i.e. the mass block [[m, m a], [m a, J + m a^2]]: the parallel-axis term m a^2 on the
    slope and the coupling m a between displacement and slope. The gyroscopic and periodic tilt
    terms act on s_r = s and are unchanged; a force f on the rotor centre acts on q as T^T (f, 0) =
    (f, a f) (a moment a f on the tip). a = 0 gives T = I, today's model.
    """
    return np.array([[1.0, float(offset_m)], [0.0, 1.0]])


def modal_damping_matrix(mass: np.ndarray, stiffness: np.ndarray, zeta: float) -> np.ndarray:
    """Damping matrix with the same ratio ``zeta`` in every mode (paper Eq. (1)).

    B = M Phi diag(2 zeta omega_i) Phi^T M with Phi the mass-normalised modes of (M, K),
    so that Phi^T B Phi = diag(2 zeta omega_i). Equivalently B = 2 zeta M (M^-1 K)^(1/2),
    a matrix function of the pencil, hence invariant under any symmetry of (M, K).
    """
    # mass-normalised modes through M = C C^T, numpy only: importing scipy.linalg costs ~0.25 s
    # of a process start (measured), and a Hill map's worker processes need nothing else from it
    ci = np.linalg.inv(np.linalg.cholesky(mass))
    lam, y = np.linalg.eigh(ci @ stiffness @ ci.T)
    phi = ci.T @ y
    omega = np.sqrt(np.clip(lam, 0.0, None))
    mp = mass @ phi
    b = (mp * (2.0 * zeta * omega)) @ mp.T
    return 0.5 * (b + b.T)


@dataclass(frozen=True)
class StructureMatrices:
    """Non-rotating structure: tube plus the rotor's constant inertia, and its damping.

    Attributes
    ----------
    dofs : the DOF map.
    mass_tube : tube mass only (what a multibody model adds its own rigid rotor to).
    mass : M = tube + the rotor's constant inertia on the tip: T^T diag(m, J_m) T per plane on
        (tip displacement, tip slope), T of :func:`rotor_hub_transformation` (offset 0: m on
        (v, w), J_m on (v', w')).
    stiffness : K = bending + the elastic supports' springs (:func:`support_stiffness`).
    damping : B = modal damping of (M, K) with dJ = 0 (paper Eq. (1), the supported structure's
        modes) + the elastic supports' dashpots (:func:`support_damping`).
    stiffness_tube : the bending stiffness alone (no support springs).
    damping_modal : the modal part of B alone (no dashpots).

    Without elastic supports ``stiffness_tube`` is ``stiffness`` and ``damping_modal`` is ``damping``.
    """

    dofs: DofMap
    mass_tube: np.ndarray
    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    stiffness_tube: np.ndarray
    damping_modal: np.ndarray


def structure_matrices(desc: Description) -> StructureMatrices:
    """Tube + rotor constant inertia (rotor locked, dJ = 0), support springs, modal damping and dashpots."""
    tube = assemble_tube(desc)
    m = tube.mass.copy()
    dm = tube.dofs
    r = desc.rotor
    a = r.offset_m
    for i in dm.tip_displacements:
        m[i, i] += r.mass_kg
    if a == 0.0:
        for i in dm.tip_slopes:
            m[i, i] += r.mean_tilt_inertia_kg_m2
    else:  # T^T diag(m, J_m) T with T = [[1, a], [0, 1]] (rotor_hub_transformation)
        for u, s in zip(dm.tip_displacements, dm.tip_slopes):
            m[u, s] += r.mass_kg * a
            m[s, u] += r.mass_kg * a
            m[s, s] += r.mean_tilt_inertia_kg_m2 + r.mass_kg * a * a
    elastic = desc.has_elastic_supports
    k = tube.stiffness + support_stiffness(desc, dm) if elastic else tube.stiffness
    b_modal = modal_damping_matrix(m, k, desc.damping.modal_damping_ratio)
    b = b_modal + support_damping(desc, dm) if elastic else b_modal
    return StructureMatrices(dofs=dm, mass_tube=tube.mass, mass=m, stiffness=k, damping=b,
                             stiffness_tube=tube.stiffness, damping_modal=b_modal)


@dataclass(frozen=True)
class ModalResult:
    """Undamped modes at rest (rotor locked, dJ = 0).

    Attributes
    ----------
    natural_frequencies_hz : ascending.
    mode_shapes : mass-normalised columns.
    planes : 0 horizontal / 1 vertical, the plane that dominates each mode.
    """

    natural_frequencies_hz: np.ndarray
    mode_shapes: np.ndarray
    planes: tuple[int, ...]

    def to_dict(self) -> dict:
        return {
            "natural_frequencies_hz": self.natural_frequencies_hz.tolist(),
            "planes": [PLANES[p] for p in self.planes],
        }


def modes_at_rest(desc: Description) -> ModalResult:
    """Natural frequencies and mass-normalised modes of the non-rotating structure.

    Examples
    --------
    >>> from physical_description import default_description
    >>> f = modes_at_rest(default_description()).natural_frequencies_hz
    >>> len(f), round(float(f[0]), 2)
    (10, 19.75)
    """
    s = structure_matrices(desc)
    from scipy import linalg  # lazily: ~0.25 s of a process start, which a Hill map's workers need not pay

    lam, phi = linalg.eigh(s.stiffness, s.mass)
    n_h = sum(1 for i in range(2 * s.dofs.n_nodes) if s.dofs.free[i] >= 0)
    planes = tuple(int(np.sum(phi[n_h:, j] ** 2) > np.sum(phi[:n_h, j] ** 2)) for j in range(phi.shape[1]))
    return ModalResult(
        natural_frequencies_hz=np.sqrt(np.clip(lam, 0.0, None)) / (2 * np.pi),
        mode_shapes=phi,
        planes=planes,
    )


def hermite_shape_functions(xi: float, length_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cubic Hermite shape functions of the Euler-Bernoulli element and their x-derivatives.

    The interpolation behind :func:`beam_element_matrices` (used by both sides to read a
    displacement between nodes):
    w(x) = N(xi) . (w1, w1', w2, w2'), xi = (x - x1) / l in [0, 1].

    Returns
    -------
    (N, dN/dx, d2N/dx2) : three arrays of 4 entries (1, 1/m, 1/m^2 per unit DOF).
    """
    l = float(length_m)
    x = float(xi)
    n = np.array([1 - 3 * x**2 + 2 * x**3, l * (x - 2 * x**2 + x**3), 3 * x**2 - 2 * x**3, l * (-x**2 + x**3)])
    dn = np.array([-6 * x + 6 * x**2, l * (1 - 4 * x + 3 * x**2), 6 * x - 6 * x**2, l * (-2 * x + 3 * x**2)]) / l
    ddn = np.array([-6 + 12 * x, l * (-4 + 6 * x), 6 - 12 * x, l * (-2 + 6 * x)]) / l**2
    return n, dn, ddn
