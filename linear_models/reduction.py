"""Modal reduction of the periodic glider system onto bending modes at rest (paper Appendix B).

The paper reduces the ODE before the Floquet time integration, using the bending modes
of the horizontal and vertical plane ("reduction to two bending modes with four DOF in
state space", Figs. 7-8: one mode per plane). Here the basis is the real, mass-normalised
modes of the non-rotating pencil (M, K) (rotor locked, dJ = 0), computed plane by plane:
M and K do not couple the planes, so each plane's block gives pure planar modes even when
the isotropic tube makes the two planes' frequencies coincide (a joint eigen-solve would
return arbitrary mixtures of a degenerate pair). With Phi = [Phi_h, Phi_v] every Fourier
coefficient is projected,

    M_k^r = Phi^T M_k Phi,  C_k^r = Phi^T C_k Phi,  K_k^r = Phi^T K_k Phi,

so M_0^r = I, K_0^r = diag(omega_i^2), and the modal damping gives Phi^T B Phi = diag(2 zeta omega_i).
With all modes kept Phi is square and invertible and the exponents are unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import linalg, optimize

from physical_description import Description
from physical_description.results import complex_pairs

from .fem import PLANES, StructureMatrices, structure_matrices
from .floquet import floquet
from .periodic import PeriodicSystem
from .rotor import glider_system
from .stability import Stability, classify

__all__ = [
    "ReductionError",
    "PlaneModes",
    "plane_modes",
    "ReducedModel",
    "reduce_system",
    "reduce_periodic_system",
    "ReductionEffect",
    "reduction_effect",
    "averaged_eigenvalues",
]

# Off-plane blocks of M and K below this (relative to the largest entry) count as zero,
# so the planes are solved separately.
PLANE_COUPLING_TOL = 1e-13


class ReductionError(ValueError):
    """A modal reduction request cannot be met (e.g. more modes than a plane has DOFs)."""


@dataclass(frozen=True)
class PlaneModes:
    """Real mass-normalised modes at rest, per bending plane.

    Attributes
    ----------
    frequencies_hz : (horizontal, vertical) ascending natural frequencies, Hz.
    shapes : (horizontal, vertical) (n, m_p) full-DOF mode shapes, Phi^T M Phi = I.
    """

    frequencies_hz: tuple[np.ndarray, np.ndarray]
    shapes: tuple[np.ndarray, np.ndarray]

    def to_dict(self) -> dict:
        return {f"{p}_hz": f.tolist() for p, f in zip(PLANES, self.frequencies_hz)}


def plane_modes(desc: Description, structure: StructureMatrices | None = None) -> PlaneModes:
    """Natural frequencies and mass-normalised modes of the non-rotating structure, per plane.

    Parameters
    ----------
    desc : physical description.
    structure : precomputed :func:`linear_models.fem.structure_matrices` of ``desc``.

    Examples
    --------
    >>> from physical_description import default_description
    >>> pm = plane_modes(default_description())
    >>> [round(float(f[0]), 2) for f in pm.frequencies_hz]
    [19.75, 19.75]
    """
    s = structure if structure is not None else structure_matrices(desc)
    m, k = s.mass, s.stiffness
    n = m.shape[0]
    n_h = sum(1 for i in range(2 * s.dofs.n_nodes) if s.dofs.free[i] >= 0)
    idx = (np.arange(n_h), np.arange(n_h, n))
    cross = max(np.max(np.abs(x[np.ix_(idx[0], idx[1])])) / np.max(np.abs(x)) for x in (m, k))
    freqs, shapes = [], []
    if cross <= PLANE_COUPLING_TOL:
        for ii in idx:
            lam, phi = linalg.eigh(k[np.ix_(ii, ii)], m[np.ix_(ii, ii)])
            full = np.zeros((n, ii.size))
            full[ii] = phi
            freqs.append(np.sqrt(np.clip(lam, 0.0, None)) / (2 * np.pi))
            shapes.append(full)
    else:  # coupled planes: joint solve, classify each mode by its dominant plane
        lam, phi = linalg.eigh(k, m)
        vert = np.sum(phi[n_h:] ** 2, axis=0) > np.sum(phi[:n_h] ** 2, axis=0)
        for p in (False, True):
            sel = vert == p
            freqs.append(np.sqrt(np.clip(lam[sel], 0.0, None)) / (2 * np.pi))
            shapes.append(phi[:, sel])
    return PlaneModes(frequencies_hz=(freqs[0], freqs[1]), shapes=(shapes[0], shapes[1]))


def reduce_periodic_system(system: PeriodicSystem, basis: np.ndarray) -> PeriodicSystem:
    """Galerkin projection Phi^T X_k Phi of every Fourier coefficient of ``system``."""
    phi = np.asarray(basis, dtype=float)
    if phi.ndim != 2 or phi.shape[0] != system.n_dof:
        raise ReductionError(f"basis shape {phi.shape} does not fit n_dof = {system.n_dof}")

    def proj(c):
        return {k: phi.T @ v @ phi for k, v in c.items()}

    return PeriodicSystem(system.parameter_frequency, proj(system.mass), proj(system.damping), proj(system.stiffness))


@dataclass(frozen=True)
class ReducedModel:
    """A periodic system reduced onto bending modes at rest.

    Attributes
    ----------
    speed_rpm : rotor speed, rpm.
    n_modes_per_plane : modes kept in each plane.
    basis : (n, 2 n_modes_per_plane) Phi, horizontal modes first.
    natural_frequencies_hz : frequencies of the kept modes (same order as the columns), Hz.
    planes : plane index (0 horizontal, 1 vertical) of each column.
    system : the reduced :class:`PeriodicSystem`.
    """

    speed_rpm: float
    n_modes_per_plane: int
    basis: np.ndarray
    natural_frequencies_hz: np.ndarray
    planes: tuple[int, ...]
    system: PeriodicSystem

    def to_dict(self) -> dict:
        return {
            "speed_rpm": float(self.speed_rpm),
            "n_modes_per_plane": int(self.n_modes_per_plane),
            "natural_frequencies_hz": self.natural_frequencies_hz.tolist(),
            "planes": [PLANES[p] for p in self.planes],
            "system": self.system.to_dict(),
        }


def reduce_system(desc: Description, speed_rpm: float, n_modes_per_plane: int) -> ReducedModel:
    """Reduce :func:`linear_models.rotor.glider_system` onto the lowest modes of each plane.

    Parameters
    ----------
    desc : physical description.
    speed_rpm : rotor speed, rpm (> 0).
    n_modes_per_plane : bending modes kept per plane (1 gives the paper's 2 modes, 4 states).

    Raises
    ------
    ReductionError
        If ``n_modes_per_plane`` is not in 1..(DOFs of a plane).
    """
    s = structure_matrices(desc)
    pm = plane_modes(desc, s)
    n_max = min(sh.shape[1] for sh in pm.shapes)
    if isinstance(n_modes_per_plane, bool) or not 1 <= int(n_modes_per_plane) <= n_max:
        raise ReductionError(f"n_modes_per_plane = {n_modes_per_plane!r}: must be in 1..{n_max} for this mesh")
    m = int(n_modes_per_plane)
    phi = np.hstack([pm.shapes[0][:, :m], pm.shapes[1][:, :m]])
    freqs = np.concatenate([pm.frequencies_hz[0][:m], pm.frequencies_hz[1][:m]])
    red = reduce_periodic_system(glider_system(desc, speed_rpm, structure=s), phi)
    return ReducedModel(float(speed_rpm), m, phi, freqs, tuple([0] * m + [1] * m), red)


def averaged_eigenvalues(system: PeriodicSystem) -> np.ndarray:
    """Eigenvalues of the time-averaged system M_0 y'' + C_0 y' + K_0 y = 0 (un-aliased), 1/s."""
    n = system.n_dof
    m0, c0, k0 = (system.coefficient(w, 0).real for w in ("mass", "damping", "stiffness"))
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:] = -np.linalg.solve(m0, np.hstack([k0, c0]))
    return linalg.eigvals(a)


def _unwrap(system: PeriodicSystem, mu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Label each multiplier with an averaged eigenvalue; exponents with Im unwrapped to it.

    Returns (exponents, averaged eigenvalue per multiplier). The label is the minimal
    assignment on |mu - exp(lambda_avg T)|, the exponent log(mu)/T + i k Omega with k the
    integer that brings its imaginary part nearest Im(lambda_avg).
    """
    lam = averaged_eigenvalues(system)
    t = system.period_s
    rows, cols = optimize.linear_sum_assignment(np.abs(mu[:, None] - np.exp(lam[None, :] * t)))
    lab = lam[cols[np.argsort(rows)]]
    ex = np.log(mu.astype(complex)) / t
    om = system.parameter_frequency
    k = np.round((lab.imag - ex.imag) / om)
    return ex + 1j * k * om, lab


@dataclass(frozen=True)
class ReductionEffect:
    """Floquet exponents of the full and the reduced model, matched one to one.

    Attributes
    ----------
    speed_rpm : rotor speed, rpm.
    n_modes_per_plane : modes kept per plane.
    full_exponents : (2n,) exponents of the full model, 1/s; Im unwrapped (multiples of
        Omega_P added) to the nearest eigenvalue of the time-averaged system.
    reduced_exponents : (2m,) exponents of the reduced model, 1/s, likewise.
    matched_full_index : for each reduced exponent the index of its full partner. Each
        multiplier is labelled by an eigenvalue of its time-averaged system (assignment on
        |mu - exp(lambda_avg T)|); reduced and full labels are then matched by minimal
        assignment on |lambda_avg,r - lambda_avg,f| (un-aliased frequencies, so a 100 Hz
        mode is not matched to a 137.5 Hz one whose multiplier happens to lie close).
    delta_real_per_s : Re(reduced) - Re(matched full), 1/s.
    full_max_real_exponent, reduced_max_real_exponent : leading real parts, 1/s.
    delta_max_real_per_s : reduced - full leading real part, 1/s.
    full_stability, reduced_stability : :func:`linear_models.stability.classify` verdicts
        of the two models (same period): does the reduction change the word?
    """

    speed_rpm: float
    n_modes_per_plane: int
    full_exponents: np.ndarray
    reduced_exponents: np.ndarray
    matched_full_index: np.ndarray
    delta_real_per_s: np.ndarray
    full_max_real_exponent: float
    reduced_max_real_exponent: float
    delta_max_real_per_s: float
    full_stability: Stability
    reduced_stability: Stability

    def to_dict(self) -> dict:
        return {
            "speed_rpm": float(self.speed_rpm),
            "n_modes_per_plane": int(self.n_modes_per_plane),
            "full_exponents_1_s": complex_pairs(self.full_exponents),
            "reduced_exponents_1_s": complex_pairs(self.reduced_exponents),
            "matched_full_index": [int(i) for i in self.matched_full_index],
            "delta_real_per_s": [float(x) for x in self.delta_real_per_s],
            "full_max_real_exponent": float(self.full_max_real_exponent),
            "reduced_max_real_exponent": float(self.reduced_max_real_exponent),
            "delta_max_real_per_s": float(self.delta_max_real_per_s),
            "full_stability": self.full_stability.value,
            "reduced_stability": self.reduced_stability.value,
        }


def reduction_effect(desc: Description, speed_rpm: float, n_modes_per_plane: int) -> ReductionEffect:
    """Compare Floquet exponents of the full and the reduced periodic model at one speed.

    Parameters
    ----------
    desc : physical description.
    speed_rpm : rotor speed, rpm (> 0).
    n_modes_per_plane : bending modes kept per plane.
    """
    red = reduce_system(desc, speed_rpm, n_modes_per_plane)
    full = glider_system(desc, speed_rpm)
    ex_f, lab_f = _unwrap(full, np.asarray(floquet(full).multipliers))
    ex_r, lab_r = _unwrap(red.system, np.asarray(floquet(red.system).multipliers))
    rows, cols = optimize.linear_sum_assignment(np.abs(lab_r[:, None] - lab_f[None, :]))
    match = cols[np.argsort(rows)]
    max_f, max_r = float(np.max(ex_f.real)), float(np.max(ex_r.real))
    return ReductionEffect(
        speed_rpm=float(speed_rpm),
        n_modes_per_plane=int(n_modes_per_plane),
        full_exponents=ex_f,
        reduced_exponents=ex_r,
        matched_full_index=match,
        delta_real_per_s=ex_r.real - ex_f.real[match],
        full_max_real_exponent=max_f,
        reduced_max_real_exponent=max_r,
        delta_max_real_per_s=max_r - max_f,
        full_stability=classify(max_f, full.period_s),
        reduced_stability=classify(max_r, red.system.period_s),
    )
