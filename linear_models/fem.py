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
    sleeve_nodes : indices of nodes held at a sleeve.
    free : for every full-model DOF (plane, node, kind) its free index or -1.
        Full index = plane * 2 * n_nodes + 2 * node + kind (kind 0 disp, 1 slope).
    """

    node_x_m: tuple[float, ...]
    sleeve_nodes: tuple[int, ...]
    free: tuple[int, ...]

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

    @property
    def tip_displacements(self) -> tuple[int, int]:
        """Free indices of (v, w) at the rotor node."""
        return (self.index(0, self.tip_node, 0), self.index(1, self.tip_node, 0))

    @property
    def tip_slopes(self) -> tuple[int, int]:
        """Free indices of (v', w') at the rotor node."""
        return (self.index(0, self.tip_node, 1), self.index(1, self.tip_node, 1))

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


def build_dof_map(desc: Description) -> DofMap:
    """Nodes at span ends subdivided ``elements_per_span`` times; sleeve translations removed."""
    t = desc.tube
    ends = t.span_ends_m
    xs: list[float] = [ends[0]]
    for a, b in zip(ends[:-1], ends[1:]):
        for j in range(1, t.elements_per_span + 1):
            xs.append(a + (b - a) * j / t.elements_per_span)
    sleeve_nodes = tuple(int(np.argmin(np.abs(np.array(xs) - s))) for s in t.sleeve_positions_m)
    n = len(xs)
    free = []
    counter = 0
    for _plane in range(2):
        for node in range(n):
            for kind in range(2):
                if kind == 0 and node in sleeve_nodes:
                    free.append(-1)
                else:
                    free.append(counter)
                    counter += 1
    return DofMap(node_x_m=tuple(xs), sleeve_nodes=sleeve_nodes, free=tuple(free))


@dataclass(frozen=True)
class TubeMatrices:
    """Tube alone (no rotor) on the free DOFs.

    Attributes
    ----------
    dofs : the DOF map.
    mass : consistent mass, symmetric positive definite.
    stiffness : bending stiffness, symmetric positive definite (sleeves remove rigid modes).
    """

    dofs: DofMap
    mass: np.ndarray
    stiffness: np.ndarray


def assemble_tube(desc: Description) -> TubeMatrices:
    """Assemble the tube's mass and stiffness matrices in both planes."""
    t = desc.tube
    dm = build_dof_map(desc)
    n = dm.n_nodes
    full = 4 * n
    k_full = np.zeros((full, full))
    m_full = np.zeros((full, full))
    rho_a = t.mass_per_length_kg_m
    for plane, ei in enumerate((t.bending_stiffness_z_n_m2, t.bending_stiffness_y_n_m2)):
        for e in range(n - 1):
            l = dm.node_x_m[e + 1] - dm.node_x_m[e]
            ke, me = beam_element_matrices(l, ei, rho_a)
            idx = plane * 2 * n + 2 * e + np.arange(4)
            k_full[np.ix_(idx, idx)] += ke
            m_full[np.ix_(idx, idx)] += me
    keep = np.array([i for i, f in enumerate(dm.free) if f >= 0])
    return TubeMatrices(
        dofs=dm,
        mass=m_full[np.ix_(keep, keep)],
        stiffness=k_full[np.ix_(keep, keep)],
    )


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
    mass : M = tube + rotor mass on tip (v, w) + J_m on tip (v', w').
    stiffness : K.
    damping : B from modal damping of (M, K) with dJ = 0 (paper Eq. (1)).
    """

    dofs: DofMap
    mass_tube: np.ndarray
    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray


def structure_matrices(desc: Description) -> StructureMatrices:
    """Tube + rotor constant inertia (rotor locked, dJ = 0) and modal damping."""
    tube = assemble_tube(desc)
    m = tube.mass.copy()
    dm = tube.dofs
    for i in dm.tip_displacements:
        m[i, i] += desc.rotor.mass_kg
    for i in dm.tip_slopes:
        m[i, i] += desc.rotor.mean_tilt_inertia_kg_m2
    b = modal_damping_matrix(m, tube.stiffness, desc.damping.modal_damping_ratio)
    return StructureMatrices(dofs=dm, mass_tube=tube.mass, mass=m, stiffness=tube.stiffness, damping=b)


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
