"""One policy for fine meshes: above a size, solve on the lowest modes per plane and state the error.

Why
---
The fast paths (the tracked Hill map, the dense Hill and Floquet solves) cost a power of
the DOF count: a 32-elements-per-span tube has 382 DOF, its Floquet steps are set by its
highest bending mode (kHz) and its dense Hill problem has size (2L+1) 764. The leading
exponents belong to the lowest bending modes, so above :data:`FINE_MESH_DOF` every
command solves the periodic system projected on the m lowest bending modes per plane at
rest (:func:`linear_models.reduction.reduce_periodic_system`, an exact Galerkin
projection of every Fourier coefficient; the basis depends on M and K only, so one basis
serves every speed, damping ratio and inertia asymmetry of a description). The basis grows
(m -> 2m) until two bases agree to a stated tolerance, and the difference is returned as
the error estimate with the result.

Below the threshold nothing changes: the callers use the full system as before.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from physical_description import Description

from .fem import StructureMatrices, build_dof_map, modal_damping_matrix, structure_matrices, support_damping
from .periodic import PeriodicSystem
from .rotor import check_periodic_speed, rotor_terms, speed_rad_s

__all__ = [
    "FINE_MESH_DOF",
    "START_MODES_PER_PLANE",
    "MeshPolicyError",
    "ModalBuilder",
    "ProjectedBuilder",
    "is_fine",
    "modal_builder",
    "basis_ladder",
    "ReducedMap",
    "band_edge_errors",
    "converged_map",
    "EDGE_AGREE_RPM",
    "MAX_MODES_PER_PLANE",
    "ReducedCampbell",
    "converged_campbell",
    "edge_shift",
]

#: Above this many DOF the periodic system is solved on a modal basis: the 1- and 2-element-
#: per-span tubes (10 and 22 DOF) keep their full, exact solves; at 46 DOF (4 per span) the
#: full map of 200 speeds cost 27.8 s against 1.8 s at 10 DOF (15x), the reduced map (10 DOF)
#: costs about what the paper mesh does.
FINE_MESH_DOF = 30
#: First basis: 4 modes per plane cover the first three whirl modes and their 2x lines.
START_MODES_PER_PLANE = 4


class MeshPolicyError(ValueError):
    """A reduction request the mesh cannot meet (bad mode count)."""


def is_fine(desc: Description) -> bool:
    """True when the reduction applies: ``desc``'s mesh has more than :data:`FINE_MESH_DOF` DOF, or
    the structure has elastic supports.

    An elastic support's spring is a free parameter, from a rubber mount to a support meant rigid
    (1e12 N/m puts a support mode of the glider at 3.7e5 Hz, against 464 Hz for the highest
    mode of its 10-DOF pinned mesh); the Floquet step count grows with that frequency and a full Floquet solve of the
    glider on 1e10 N/m springs already overflows. On the modal basis the support modes above the
    retained ones drop out, their effect on the low modes stays in the static constraint modes, and
    the basis ladder states the error as for a fine mesh.
    """
    return build_dof_map(desc).n_dof > FINE_MESH_DOF or desc.has_elastic_supports


@dataclass(frozen=True, eq=False)
class ModalBuilder:
    """``builder(desc, speed_rpm, structure=None) -> PeriodicSystem`` on a fixed modal basis.

    A drop-in for :func:`linear_models.rotor.glider_system` wherever a ``system_builder`` is
    taken (the map, its band refinement): the glider at ``speed_rpm`` projected on ``basis``.
    Picklable (a top-level class holding arrays), so pooled maps can use it. The projection
    is linear, so its coefficients are affine in the speed like the glider's.

    M and K do not depend on the damping ratio or the inertia asymmetry dJ, and the modal
    damping matrix is linear in the ratio (B = 2 zeta M (M^-1 K)^(1/2)), so the projected
    Phi^T M Phi, Phi^T K Phi and Phi^T B Phi / zeta are kept: a call for a description that
    differs from the basis's only in zeta and dJ costs no full-size structure assembly. Any
    other description is assembled and projected in full.

    Attributes
    ----------
    basis : (n, r) Craig-Bampton basis (:func:`modal_builder`), horizontal plane first.
    modes_per_plane : interior modes per plane.
    full_n_dof : n.
    key : what M and K depend on (tube, rotor mass, mean tilt inertia) of the basis's description.
    mass, stiffness, damping_per_zeta : the projected (r, r) structure matrices (the modal
        damping per unit ratio; the stiffness with the elastic supports' springs).
    damping_fixed : the projected dashpots of elastic supports (not modal, not scaled by the
        ratio), or None when there are none.
    plane_pairs : (horizontal, vertical) reduced coordinates that pair up as v and w of
        the same shape (the whirl pairing of :class:`~linear_models.campbell.GyroscopicSystem`),
        or None if the planes are coupled (one joint basis).
    """

    basis: np.ndarray
    modes_per_plane: int
    full_n_dof: int
    key: tuple
    mass: np.ndarray
    stiffness: np.ndarray
    damping_per_zeta: np.ndarray
    plane_pairs: tuple | None = None
    damping_fixed: np.ndarray | None = None

    affine_in_speed = True
    needs_structure = False

    def __call__(self, desc: Description, speed_rpm: float, *, structure: StructureMatrices | None = None,
                 rotor_angle_rad: float = 0.0) -> PeriodicSystem:
        """Phi^T X_k Phi of every coefficient of :func:`~linear_models.rotor.glider_system` (same arguments)."""
        check_periodic_speed(speed_rpm)
        phi = self.basis

        def proj(x):
            return phi.T @ x @ phi

        if _structure_key(desc) == self.key:
            m, k = self.mass, self.stiffness
            b = desc.damping.modal_damping_ratio * self.damping_per_zeta
            if self.damping_fixed is not None:
                b = b + self.damping_fixed
            dofs = self.key[0]
        else:
            s = structure if structure is not None else structure_matrices(desc)
            if s.mass.shape[0] != phi.shape[0]:
                raise MeshPolicyError(f"basis of {phi.shape[0]} DOF does not fit a mesh of {s.mass.shape[0]} DOF")
            m, k, b, dofs = proj(s.mass), proj(s.stiffness), proj(s.damping), s.dofs
        r = rotor_terms(desc, speed_rad_s(speed_rpm), phi.shape[0], dofs.tip_slopes, rotor_angle_rad)
        return PeriodicSystem(
            r.parameter_frequency,
            mass={0: m, 1: proj(r.mass_1)},
            damping={0: b + proj(r.gyroscopic), 1: proj(r.damping_1)},
            stiffness={0: k},
        )


    def gyroscopic_system(self, desc: Description):
        """The averaged (dJ = 0) :class:`~linear_models.campbell.GyroscopicSystem` of ``desc`` on this basis.

        Its whirl pairing is :attr:`plane_pairs`; the Campbell crossings and band origins of a
        fine mesh are computed on it (the low whirls a band involves are converged on the
        basis as its exponents are).
        """
        from scipy import linalg

        from .campbell import GyroscopicSystem

        if self.plane_pairs is None:
            raise MeshPolicyError("a joint basis (coupled planes) has no whirl pairing of its coordinates")
        p0 = self(desc, 1000.0)  # k = 0 terms: M, B + omega G_1, K
        m, k = np.real(p0.coefficient("mass", 0)), np.real(p0.coefficient("stiffness", 0))
        dofs = self.key[0] if _structure_key(desc) == self.key else build_dof_map(desc)
        g1 = self.basis.T @ rotor_terms(desc, 1.0, self.full_n_dof, dofs.tip_slopes).gyroscopic @ self.basis
        b = np.real(p0.coefficient("damping", 0)) - speed_rad_s(1000.0) * g1
        lam, phi = linalg.eigh(k, m)
        return GyroscopicSystem(m, b, k, g1, np.asarray(self.plane_pairs[0]), np.asarray(self.plane_pairs[1]),
                                phi, np.sqrt(np.clip(lam, 0.0, None)), phi.T @ b @ phi, phi.T @ g1 @ phi)


@dataclass(frozen=True, eq=False)
class ProjectedBuilder:
    """Any full-mesh ``system_builder`` (e.g. a mutated model) projected on a fixed modal basis.

    ``builder(desc, speed_rpm, ...)`` is built on the full mesh and every Fourier coefficient
    is projected, Phi^T X_k Phi (:func:`linear_models.reduction.reduce_periodic_system`). A
    mutated copy of the glider is so judged on the same basis as the glider itself on a fine
    mesh, at the cost of one full-size assembly per call instead of a full-size solve.
    Picklable when ``builder`` is a top-level function.

    Attributes
    ----------
    builder : the full-mesh builder, ``f(desc, speed_rpm, structure=None, **kw) -> PeriodicSystem``.
    basis : (n, r) basis, e.g. :attr:`ModalBuilder.basis`.
    plane_pairs : the basis's whirl pairing (:attr:`ModalBuilder.plane_pairs`), or None: what the
        band origins of the projected model need to name the whirl senses of its coordinates.
    """

    builder: object
    basis: np.ndarray
    plane_pairs: tuple | None = None

    @property
    def affine_in_speed(self) -> bool:
        """As the wrapped builder's (a projection is linear, so it keeps the affine speed dependence)."""
        return bool(getattr(self.builder, "affine_in_speed", False))

    @property
    def needs_structure(self) -> bool:
        return bool(getattr(self.builder, "needs_structure", True))

    def __call__(self, desc: Description, speed_rpm: float, **kw) -> PeriodicSystem:
        from .reduction import reduce_periodic_system

        return reduce_periodic_system(self.builder(desc, speed_rpm, **kw), self.basis)


def _structure_key(desc: Description) -> tuple:
    """What M, K and the dashpots of ``desc`` depend on (not zeta, not dJ); the DOF map comes first."""
    return (build_dof_map(desc), desc.tube, desc.rotor.mass_kg, desc.rotor.mean_tilt_inertia_kg_m2,
            desc.support_list, desc.rotor.offset_m)


def _plane_sets(structure: StructureMatrices) -> list[np.ndarray]:
    """Free-DOF index sets of the planes (horizontal first), or one set if M or K couples them."""
    from .reduction import PLANE_COUPLING_TOL  # lazily: reduction imports scipy

    m, k = structure.mass, structure.stiffness
    n = m.shape[0]
    n_h = sum(1 for i in range(2 * structure.dofs.n_nodes) if structure.dofs.free[i] >= 0)
    sets = [np.arange(n_h), np.arange(n_h, n)]
    cross = max(np.max(np.abs(x[np.ix_(sets[0], sets[1])])) / np.max(np.abs(x)) for x in (m, k))
    return sets if cross <= PLANE_COUPLING_TOL else [np.arange(n)]


def _periodic_support(structure: StructureMatrices) -> np.ndarray:
    """DOFs the glider's k >= 1 coefficients touch: the rotor's tip slopes (``rotor_terms``)."""
    return np.array(structure.dofs.tip_slopes, dtype=int)


def _max_modes(desc: Description, structure: StructureMatrices | None = None) -> int:
    s = structure if structure is not None else structure_matrices(desc)
    support = _periodic_support(s)
    sets = _plane_sets(s)
    per_set = min(ii.size - np.isin(ii, support).sum() for ii in sets)
    return int(per_set // (2 // len(sets)) if len(sets) == 1 else per_set)


def modal_builder(desc: Description, modes_per_plane: int, structure: StructureMatrices | None = None) -> ModalBuilder:
    """The :class:`ModalBuilder` of ``desc`` with ``modes_per_plane`` interior modes per plane.

    The basis is Craig-Bampton's, plane by plane: the DOFs that carry the periodic terms
    (the rotor's tip slopes, where dM and dG act) stay
    physical through their static constraint modes [I; -K_ii^-1 K_ib], and the interior is
    spanned by its ``modes_per_plane`` lowest fixed-interface modes (K_ii, M_ii), mass-
    normalised. The periodic coefficients of the projected system then stay on those few
    coordinates, so the map's tracked Hill solve (which needs the periodic terms on a small
    part of the DOFs) runs on it, which a projection on the free modes at rest (every
    coordinate coupled) would not allow. The span contains the static response of the tip,
    so the first bending modes converge fast with ``modes_per_plane``.

    Raises
    ------
    MeshPolicyError
        If ``modes_per_plane`` is not in 1..(interior DOFs of a plane).
    """
    from scipy import linalg  # lazily: the coarse-mesh callers only ask is_fine

    s = structure if structure is not None else structure_matrices(desc)
    support = _periodic_support(s)
    sets = _plane_sets(s)
    n = s.mass.shape[0]
    n_max = _max_modes(desc, s)
    if isinstance(modes_per_plane, bool) or not 1 <= int(modes_per_plane) <= n_max:
        raise MeshPolicyError(f"modes_per_plane = {modes_per_plane!r}: must be in 1..{n_max} for this mesh")
    m = int(modes_per_plane) * (2 // len(sets))  # a joint set (coupled planes) keeps 2 m modes
    cols = []
    for ii in sets:
        b = ii[np.isin(ii, support)]
        i = ii[~np.isin(ii, support)]
        k_ii, m_ii = s.stiffness[np.ix_(i, i)], s.mass[np.ix_(i, i)]
        block = np.zeros((n, b.size + m))
        if b.size:
            block[b, np.arange(b.size)] = 1.0
            block[np.ix_(i, np.arange(b.size))] = -linalg.solve(k_ii, s.stiffness[np.ix_(i, b)], assume_a="pos")
        _, phi = linalg.eigh(k_ii, m_ii, subset_by_index=[0, m - 1])
        # sign: largest entry positive, so that the planes' like modes pair with like signs
        peak = np.argmax(np.abs(phi), axis=0)
        phi = phi * np.sign(phi[peak, np.arange(m)])
        block[np.ix_(i, np.arange(b.size, b.size + m))] = phi
        cols.append(block)
    basis = np.hstack(cols)
    zeta = desc.damping.modal_damping_ratio
    # B is linear in zeta: reuse the assembled one (an eigen-solve of the full pencil) unless zeta = 0
    # (the modal part only: the dashpots of elastic supports do not scale with zeta, kept apart)
    b_modal = s.damping_modal
    b1 = b_modal / zeta if zeta > 0 else modal_damping_matrix(s.mass, s.stiffness, 1.0)
    arrays = [basis, basis.T @ s.mass @ basis, basis.T @ s.stiffness @ basis, basis.T @ b1 @ basis]
    fixed = None
    if desc.has_elastic_supports:  # their dashpots, projected once
        fixed = basis.T @ support_damping(desc, s.dofs) @ basis
        fixed.setflags(write=False)
    for a in arrays:
        a.setflags(write=False)
    pairs = None
    if len(cols) == 2 and cols[0].shape[1] == cols[1].shape[1]:
        r = cols[0].shape[1]
        pairs = (np.arange(r), np.arange(r, 2 * r))
    return ModalBuilder(arrays[0], int(modes_per_plane), n, _structure_key(desc), *arrays[1:], plane_pairs=pairs,
                        damping_fixed=fixed)


def basis_ladder(desc: Description, start: int = START_MODES_PER_PLANE,
                 structure: StructureMatrices | None = None) -> tuple[int, ...]:
    """Interior modes per plane tried in turn: start, 2 start, ... up to all of them (then exact)."""
    n_max = _max_modes(desc, structure)
    m = min(int(start), n_max)
    out = [m]
    while m < n_max:
        m = min(2 * m, n_max)
        out.append(m)
    return tuple(out)


# -- the map on a fine mesh --------------------------------------------------------------
#: Two bases agree when every inner band edge moves by at most this, rpm: the map's own edge
#: tolerance (stability_map.DEFAULT_EDGE_TOL_RPM) is of this order, and the bands of the
#: 8- and 32-element tubes must agree to 0.05 rpm.
EDGE_AGREE_RPM = 0.02
#: Secant step of the check of an edge on the next basis, rpm (the edge moves by ~1e-3 to
#: 1e-2 rpm between bases 4 and 8, so the margin is linear over this step).
EDGE_CHECK_STEP_RPM = 0.01
#: The basis grows at most to this many interior modes per plane (beyond it the reduced map
#: costs as much as the full one of a 4-element-per-span tube).
MAX_MODES_PER_PLANE = 32


@dataclass(frozen=True)
class ReducedMap:
    """A stability map computed on a modal basis, with the error of its band edges.

    Attributes
    ----------
    map : the :class:`~linear_models.stability_map.StabilityMap` on ``modes_per_plane``.
    modes_per_plane : interior modes per plane of the map's basis.
    check_modes_per_plane : the next basis, on which every inner band edge was checked
        (0 if the map's basis is already complete, then the projection is exact).
    full_n_dof, reduced_n_dof : DOF of the mesh and of the reduced system.
    band_edge_error_rpm : [damping][asymmetry] -> per band (lower, upper) |edge on the
        next basis - edge|, rpm (NaN for an edge at the grid's end: not an edge).
    edge_agree_rpm : the tolerance the two bases had to meet.
    converged : every checked edge within ``edge_agree_rpm``.
    builder : the :class:`ModalBuilder` of the map's basis (band origins, peaks: same system).
    """

    map: object
    modes_per_plane: int
    check_modes_per_plane: int
    full_n_dof: int
    reduced_n_dof: int
    band_edge_error_rpm: tuple
    edge_agree_rpm: float
    converged: bool
    builder: ModalBuilder

    @property
    def max_band_edge_error_rpm(self) -> float:
        vals = [e for row in self.band_edge_error_rpm for bands in row for pair in bands for e in pair
                if np.isfinite(e)]
        return float(max(vals)) if vals else 0.0

    def to_dict(self) -> dict:
        """The reduction's part of a map payload (the map itself is ``map.to_dict()``)."""
        return {
            "modes_per_plane": int(self.modes_per_plane),
            "check_modes_per_plane": int(self.check_modes_per_plane),
            "full_n_dof": int(self.full_n_dof),
            "reduced_n_dof": int(self.reduced_n_dof),
            "band_edge_error_rpm": [[[[None if not np.isfinite(e) else float(e) for e in pair] for pair in bands]
                                     for bands in row] for row in self.band_edge_error_rpm],
            "max_band_edge_error_rpm": self.max_band_edge_error_rpm,
            "edge_agree_rpm": float(self.edge_agree_rpm),
            "converged": bool(self.converged),
        }


def edge_shift(desc: Description, edge_rpm: float, builder, method: str, harmonics: int | None,
                tol_rpm: float = EDGE_AGREE_RPM) -> float:
    """|edge on ``builder``'s basis - ``edge_rpm``|, rpm.

    A secant step of the stability margin from the edge (two solves). Where the margin is
    not linear over the step (measured: an edge where two exponents' branches meet, the
    secant said 4 rpm for an edge that moved by 6e-5 rpm between bases), the margin is
    also evaluated at ``edge_rpm`` -+ ``tol_rpm``: a sign change there puts the edge within
    ``tol_rpm``, and the regula-falsi point of that bracket is returned; without one the
    secant's value stands (the edge moved further).
    """
    from .rotor import parameter_period_s
    from .stability import unstable_margin
    from .stability_map import max_real_exponent_at

    def margin(x):
        return float(unstable_margin(max_real_exponent_at(desc, x, method, harmonics, builder), parameter_period_s(x)))

    x0, x1 = float(edge_rpm), float(edge_rpm) + EDGE_CHECK_STEP_RPM
    f0, f1 = margin(x0), margin(x1)
    shift = abs(f0 * (x1 - x0) / (f1 - f0)) if f1 != f0 else float("inf")
    if shift <= tol_rpm:
        return shift
    a, b = x0 - tol_rpm, x0 + tol_rpm
    fa, fb = margin(a), margin(b)
    if fa * fb < 0.0:
        return abs(a - fa * (b - a) / (fb - fa) - x0)
    return shift


#: Edge of a dense re-solve inside the grid bracket (Brent), rpm.
REPAIR_XTOL_RPM = 1e-3
#: The dense re-solve looks for the sign change this many grid intervals either side of the
#: map's edge (the measured misplaced edge was 3.9 rpm = 0.7 intervals of the paper grid off).
REPAIR_GRID_REACH = 2


def _dense_edge(desc: Description, edge_rpm: float, speeds_rpm: np.ndarray, builder, method: str,
                harmonics: int | None) -> float | None:
    """The sign change of the margin (dense solves on ``builder``) on the grid next to ``edge_rpm``.

    The grid intervals within REPAIR_GRID_REACH of the edge are searched; the sign change
    nearest the edge is refined by Brent's method. None if the dense margin changes sign in
    none of them.
    """
    from scipy import optimize

    from .rotor import parameter_period_s
    from .stability import unstable_margin
    from .stability_map import max_real_exponent_at

    def margin(x):
        return float(unstable_margin(max_real_exponent_at(desc, x, method, harmonics, builder), parameter_period_s(x)))

    k = int(np.searchsorted(speeds_rpm, edge_rpm))
    xs = [float(x) for x in speeds_rpm[max(k - REPAIR_GRID_REACH, 0):k + REPAIR_GRID_REACH]]
    fs = [margin(x) for x in xs]
    changes = [j for j in range(len(xs) - 1) if fs[j] * fs[j + 1] < 0.0]
    if not changes:
        return None
    j = min(changes, key=lambda q: abs(0.5 * (xs[q] + xs[q + 1]) - edge_rpm))
    return float(optimize.brentq(margin, xs[j], xs[j + 1], xtol=REPAIR_XTOL_RPM))


def _repair_edges(desc: Description, smap, errs, builder: ModalBuilder, nxt: ModalBuilder, method: str,
                  harmonics: int | None, tol_rpm: float):
    """Edges the next basis moves by more than ``tol_rpm``, re-located by a dense solve on the map's basis.

    A shift that does not shrink as the basis grows is not the modal truncation but the
    map's own edge (measured: an edge of the anisotropic tube at zeta 0.5 % that the tracked
    sweep put at 1309.02 rpm on every basis, the dense solve at 1311.86, from a certified
    tracked set that had lost the unstable root; the tracking certificate now refuses such
    a set (:mod:`linear_models.hill_tracking`, condition (v)), and this repair stays as the
    safeguard for an edge the map misplaces): such an edge is found again by Brent's method
    on the dense margin inside its grid interval, on the map's basis, and checked on the
    next basis.
    Returns (bands, errors, repaired count).
    """
    sp = smap.speeds_rpm
    bands_out, errs_out, repaired = [], [], 0
    for iz, z in enumerate(smap.damping_ratios):
        brow, erow = [], []
        for ia, fa in enumerate(smap.asymmetry_factors):
            d = desc.with_damping_ratio(float(z)).with_asymmetry_factor(float(fa))
            bb, ee = [], []
            for (lo, hi), (elo, ehi) in zip(smap.unstable_bands_rpm[iz][ia], errs[iz][ia]):
                edges, shifts = [lo, hi], [elo, ehi]
                for q in (0, 1):
                    if np.isfinite(shifts[q]) and shifts[q] > tol_rpm:
                        x = _dense_edge(d, edges[q], sp, builder, method, harmonics)
                        if x is not None:
                            edges[q], shifts[q] = x, edge_shift(d, x, nxt, method, harmonics, tol_rpm)
                            repaired += 1
                bb.append((float(edges[0]), float(edges[1])))
                ee.append((float(shifts[0]), float(shifts[1])))
            brow.append(tuple(bb))
            erow.append(tuple(ee))
        bands_out.append(tuple(brow))
        errs_out.append(tuple(erow))
    return tuple(bands_out), tuple(errs_out), repaired


def band_edge_errors(desc: Description, smap, builder: ModalBuilder, *, method: str = "hill",
                     harmonics: int | None = None) -> tuple:
    """Per band edge of ``smap``, its shift on ``builder``'s basis, rpm (NaN at the grid's ends)."""
    sp = smap.speeds_rpm
    out = []
    for iz, z in enumerate(smap.damping_ratios):
        row = []
        for ia, fa in enumerate(smap.asymmetry_factors):
            d = desc.with_damping_ratio(float(z)).with_asymmetry_factor(float(fa))
            bands = []
            for lo, hi in smap.unstable_bands_rpm[iz][ia]:
                bands.append(tuple(float("nan") if e in (float(sp[0]), float(sp[-1]))
                                   else edge_shift(d, e, builder, method, harmonics) for e in (lo, hi)))
            row.append(tuple(bands))
        out.append(tuple(row))
    return tuple(out)


def converged_map(desc: Description, damping_ratios, asymmetry_factors, speeds_rpm, *, method: str = "hill",
                  harmonics: int | None = None, progress=None, executor=None,
                  edge_agree_rpm: float = EDGE_AGREE_RPM,
                  start_modes_per_plane: int = START_MODES_PER_PLANE) -> ReducedMap:
    """The stability map of a (fine) mesh on a modal basis, grown until two bases agree on every band edge.

    The map (the tracked Hill sweep or the Floquet rows, edges refined by the map's own rule)
    runs on the Craig-Bampton basis of :func:`modal_builder`; every inner band edge is then
    checked on the next basis of :func:`basis_ladder` (a secant step of the stability margin
    from the edge, two solves per edge). If an edge moves by more than ``edge_agree_rpm`` the
    map is recomputed on the next basis, at most up to :data:`MAX_MODES_PER_PLANE` modes.

    Parameters
    ----------
    desc, damping_ratios, asymmetry_factors, speeds_rpm, method, harmonics, progress, executor :
        as :func:`linear_models.stability_map.stability_map`.
    edge_agree_rpm : tolerance on every band edge between two bases, rpm (> 0).
    start_modes_per_plane : first basis.

    Raises
    ------
    MeshPolicyError
        If ``edge_agree_rpm`` is not a positive number.
    """
    from .stability_map import stability_map

    if not (isinstance(edge_agree_rpm, (int, float)) and np.isfinite(edge_agree_rpm) and edge_agree_rpm > 0):
        raise MeshPolicyError(f"edge_agree_rpm = {edge_agree_rpm!r}: must be a finite number > 0")
    s = structure_matrices(desc)
    ladder = [m for m in basis_ladder(desc, start_modes_per_plane, s) if m <= MAX_MODES_PER_PLANE]
    for i, m in enumerate(ladder):
        b = modal_builder(desc, m, s)
        smap = stability_map(desc, damping_ratios, asymmetry_factors, speeds_rpm, method=method,
                             harmonics=harmonics, progress=progress, system_builder=b, executor=executor)
        red_n = int(b.basis.shape[1])
        if m == _max_modes(desc, s):  # complete basis: the projection is exact
            zero = tuple(tuple(tuple((0.0, 0.0) for _ in bands) for bands in row) for row in smap.unstable_bands_rpm)
            return ReducedMap(smap, m, 0, b.full_n_dof, red_n, zero, float(edge_agree_rpm), True, b)
        nxt = ladder[i + 1] if i + 1 < len(ladder) else min(2 * m, _max_modes(desc, s))
        b_next = modal_builder(desc, nxt, s)
        errs = band_edge_errors(desc, smap, b_next, method=method, harmonics=harmonics)
        flat = [e for row in errs for bands in row for pair in bands for e in pair if not np.isnan(e)]
        if not all(e <= edge_agree_rpm for e in flat):  # the map's own edge may be the one that is off
            bands, errs, repaired = _repair_edges(desc, smap, errs, b, b_next, method, harmonics, edge_agree_rpm)
            if repaired:
                smap = dataclasses.replace(smap, unstable_bands_rpm=bands)
            flat = [e for row in errs for bands in row for pair in bands for e in pair if not np.isnan(e)]
        ok = all(e <= edge_agree_rpm for e in flat)
        if ok or i + 1 == len(ladder):
            return ReducedMap(smap, m, nxt, b.full_n_dof, red_n, errs, float(edge_agree_rpm), ok, b)
    raise RuntimeError("the basis ladder is empty")  # basis_ladder returns at least one basis


# -- the Campbell diagram on a fine mesh ---------------------------------------------------
#: Two bases agree on a whirl mode when its forward and backward frequencies differ by at
#: most this (relative, at every speed): the model's own convergence tolerance on frequencies
#: (``rotorstab model`` calls a mode converged within 1e-3; this is 10x tighter).
CAMPBELL_RTOL = 1e-4
#: Modes a Campbell diagram of a fine mesh returns at least when none are asked for: as many
#: as the paper mesh has per plane (5), so the default diagram shows what it showed there.
CAMPBELL_DEFAULT_MODES = 5


@dataclass(frozen=True)
class ReducedCampbell:
    """A Campbell diagram computed on a modal basis, with the modes two bases agree on.

    Attributes
    ----------
    campbell : :class:`~linear_models.campbell.CampbellResult` of the basis, its modes cut to
        ``n_modes``.
    modes_per_plane, check_modes_per_plane : the basis and the next one it was checked on
        (0: the basis is complete).
    full_n_dof, reduced_n_dof : DOF of the mesh and of the reduced system.
    frequency_rel_error : per returned mode, max over speeds and both whirls of the relative
        difference to the next basis.
    converged_modes : leading modes within ``rtol`` (all returned ones when ``converged``).
    rtol : the tolerance.
    converged : the requested modes (or, for all, at least one) are within ``rtol``.
    """

    campbell: object
    modes_per_plane: int
    check_modes_per_plane: int
    full_n_dof: int
    reduced_n_dof: int
    frequency_rel_error: tuple[float, ...]
    converged_modes: int
    rtol: float
    converged: bool

    def to_dict(self) -> dict:
        return {"modes_per_plane": int(self.modes_per_plane), "check_modes_per_plane": int(self.check_modes_per_plane),
                "full_n_dof": int(self.full_n_dof), "reduced_n_dof": int(self.reduced_n_dof),
                "frequency_rel_error": [float(x) for x in self.frequency_rel_error],
                "converged_modes": int(self.converged_modes), "rtol": float(self.rtol),
                "converged": bool(self.converged)}


def converged_campbell(desc: Description, speeds_rpm, n_modes: int | None = None, *, rtol: float = CAMPBELL_RTOL,
                       start_modes_per_plane: int = START_MODES_PER_PLANE) -> ReducedCampbell:
    """The Campbell diagram of a (fine) mesh on a modal basis, grown until the modes asked for agree.

    Each basis's diagram (:func:`linear_models.campbell.campbell` on
    :meth:`ModalBuilder.gyroscopic_system`) is compared with the next basis's mode by mode;
    the basis grows until the ``n_modes`` leading modes agree to ``rtol`` (None: at least
    :data:`CAMPBELL_DEFAULT_MODES`, and every leading mode that agrees is returned; the top
    modes of a basis are its least accurate), at most to :data:`MAX_MODES_PER_PLANE`.

    Raises
    ------
    MeshPolicyError
        If ``rtol`` is not a positive number or ``n_modes`` < 1.
    """
    from .campbell import campbell

    if not (isinstance(rtol, (int, float)) and np.isfinite(rtol) and rtol > 0):
        raise MeshPolicyError(f"rtol = {rtol!r}: must be a finite number > 0")
    if n_modes is not None and (isinstance(n_modes, bool) or int(n_modes) < 1):
        raise MeshPolicyError(f"n_modes = {n_modes!r}: must be an integer >= 1 (or None)")
    s = structure_matrices(desc)
    full = basis_ladder(desc, start_modes_per_plane, s)
    ladder = [m for m in full if m <= MAX_MODES_PER_PLANE] or [full[0]]
    want = None if n_modes is None else int(n_modes)

    def diagram(m):
        b = modal_builder(desc, m, s)
        return b, campbell(desc, speeds_rpm, None, warn_unconverged=False, system=b.gyroscopic_system(desc))

    b, cur = diagram(ladder[0])
    for i, m in enumerate(ladder):
        red_n = int(b.basis.shape[1])
        if m == full[-1]:  # complete basis: exact
            n = cur.n_modes if want is None else min(want, cur.n_modes)
            return ReducedCampbell(_cut(cur, n), m, 0, b.full_n_dof, red_n, (0.0,) * n, n, float(rtol), True)
        nxt_m = ladder[i + 1] if i + 1 < len(ladder) else full[full.index(m) + 1]
        b_next, nxt = diagram(nxt_m)
        k = min(cur.n_modes, nxt.n_modes)
        err = [max(float(np.max(np.abs(cur.forward_hz[j] - nxt.forward_hz[j]) / np.abs(nxt.forward_hz[j]).clip(1e-300))),
                   float(np.max(np.abs(cur.backward_hz[j] - nxt.backward_hz[j]) / np.abs(nxt.backward_hz[j]).clip(1e-300))))
               for j in range(k)]
        good = next((j for j, e in enumerate(err) if not e <= rtol), k)
        last = i + 1 == len(ladder)
        target = CAMPBELL_DEFAULT_MODES if want is None else want
        if good >= target or last:
            n = max(good, 1) if want is None else min(want, cur.n_modes)
            ok = good >= min(target, k)
            return ReducedCampbell(_cut(cur, n), m, nxt_m, b.full_n_dof, red_n, tuple(err[:n]), good, float(rtol), ok)
        b, cur = b_next, nxt
    raise RuntimeError("the basis ladder is empty")  # basis_ladder returns at least one basis


def _cut(c, n: int):
    """A CampbellResult with its first ``n`` modes."""
    return dataclasses.replace(c, forward_hz=c.forward_hz[:n], backward_hz=c.backward_hz[:n],
                               forward_whirl_ratio=c.forward_whirl_ratio[:n],
                               backward_whirl_ratio=c.backward_whirl_ratio[:n],
                               critical_speeds_rpm=tuple(c.critical_speeds_rpm[:n]))
