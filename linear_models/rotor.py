"""Rotor terms of a rigid rotor on the tube tip: G, dM(t), dG(t); and the glider's periodic system.

Derivation (small tilt, constant spin)
--------------------------------------
The rotor spins at constant omega about the tube axis x; its principal axes are
(x; eta, zeta) with inertias (J_e; J1, J2), eta at angle psi(t) = omega t + psi_0
from y. Let theta = (theta_y, theta_z) be the small tilt of the spin axis (rotation
vector components about the fixed y and z axes). The body's rotation is
R = R_tilt(theta) R_x(psi), its angular velocity omega_abs = theta' + omega (e_x + theta x e_x).
With J_s(t) = R_x J_body R_x^T (spin only), the world inertia is, to first order,
J_w = J_s + [theta]x J_s - J_s [theta]x, and J_s e_x = J_e e_x. The angular momentum
about the centre of mass is, to first order in theta,

    H = J_w omega_abs = J_e omega e_x + J_tt(t) theta' + J_e omega (theta x e_x)|_(y,z),

(the two terms omega J_s (theta x e_x) cancel), where J_tt(t) is the 2x2 tilt block
of J_s:  J_tt = J_m I + dJ [[-cos 2psi, -sin 2psi], [-sin 2psi, cos 2psi]],
J_m = (J1+J2)/2, dJ = (J2-J1)/2. Since theta x e_x = (0, theta_z, -theta_y), the tilt
moment equation M = dH/dt reads

    J_tt(t) theta'' + ( J_tt'(t) + J_e omega [[0, 1], [-1, 0]] ) theta' = M_tilt.

The beam slopes are s = (v', w') with theta_y = -w', theta_z = v'; the map theta = T s,
T = [[0, -1], [1, 0]], commutes with rotations and swaps the principal axes, so in
beam coordinates

    J_m I + dM(t),  dM(t) = dJ [[ cos 2psi,  sin 2psi], [ sin 2psi, -cos 2psi]],
    G  = J_e omega [[0, 1], [-1, 0]]             (skew: forward whirl stiffens),
    dG(t) = dM'(t) = 2 omega dJ [[-sin 2psi,  cos 2psi], [ cos 2psi,  sin 2psi]].

dG is symmetric, dM traceless; both have period T_P = pi / omega, Omega_P = 2 omega.
With E = exp(i(Omega_P t + 2 psi_0)) the Fourier coefficients (k = 1) are

    dM_1 = dJ/2 e^{2 i psi_0} [[1, -i], [-i, -1]],   dG_1 = i Omega_P dM_1.

The rotor mass acts on the tip displacements (v, w) and J_m on the tip slopes; both
are already in :func:`linear_models.fem.structure_matrices`.

Rotor offset (``rotor.offset_m`` = a): the rotor sits on a rigid massless hub a beyond the
tip, so its centre moves by u + a u' (per plane) and tilts by the tip slope u'
(:func:`linear_models.fem.rotor_hub_transformation`, T = [[1, a], [0, 1]] on (u, u')). The
tilt is still the tip slope, so G, dM(t), dG(t) above act on the tip slopes unchanged; only
the rotor's mass moves: T^T diag(m, J_m) T adds m a on (u, u') and m a^2 on u'
(``structure_matrices``), and a force on the rotor centre gains the moment a f on u'
(:func:`unbalance_force`). The printed paper
equations lost their signs; the signs here are fixed by this derivation and checked
in the tests against the rotating-frame solution
(:mod:`linear_models.rotating_frame`) and, independently, by the multibody model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physical_description import Description

from .fem import StructureMatrices, structure_matrices
from .periodic import PeriodicSystem

__all__ = ["RotorTerms", "rotor_terms", "glider_system", "speed_rad_s", "MIN_SPEED_RPM", "unbalance_force",
           "glider_at_rest"]

#: Lowest speed a periodic model is built for, rpm: T_P = 30 s there, and the Floquet step
#: count grows with T_P times the highest natural frequency (1e-9 rpm never finished).
MIN_SPEED_RPM = 1.0


def speed_rad_s(speed_rpm: float) -> float:
    """Rotor speed omega in rad/s from rpm."""
    return float(speed_rpm) * 2.0 * np.pi / 60.0


def parameter_period_s(speed_rpm):
    """Period of the parametric excitation of the two-blade rotor, T_P = pi / omega = 30 / rpm, s.

    Vectorised over arrays of speeds (the tilt inertia repeats twice per revolution).
    """
    return np.pi / (np.asarray(speed_rpm, dtype=float) * 2.0 * np.pi / 60.0)


@dataclass(frozen=True)
class RotorTerms:
    """Rotor contributions on the tip-slope block (v', w') of the full DOF vector.

    Attributes
    ----------
    gyroscopic : G, (n, n) real skew, J_e omega on the slope pair.
    mass_1 : dM_1, (n, n) complex, first Fourier coefficient of dM(t) in Omega_P.
    damping_1 : dG_1 = i Omega_P dM_1.
    parameter_frequency : Omega_P = 2 omega, rad/s.
    """

    gyroscopic: np.ndarray
    mass_1: np.ndarray
    damping_1: np.ndarray
    parameter_frequency: float


def rotor_terms(desc: Description, omega_rad_s: float, n_dof: int, tip_slopes: tuple[int, int],
                rotor_angle_rad: float = 0.0) -> RotorTerms:
    """G, dM_1, dG_1 of the rotor for spin speed ``omega_rad_s`` (> 0), rotor angle psi_0 at t = 0."""
    if not np.isfinite(omega_rad_s) or omega_rad_s <= 0.0:
        raise ValueError(f"speed = {omega_rad_s!r} rad/s: must be > 0")
    je = desc.rotor.polar_inertia_kg_m2
    dj = desc.rotor.inertia_asymmetry_kg_m2
    i, j = tip_slopes
    idx = np.ix_([i, j], [i, j])
    g = np.zeros((n_dof, n_dof))
    g[idx] = je * omega_rad_s * np.array([[0.0, 1.0], [-1.0, 0.0]])
    om_p = 2.0 * omega_rad_s
    dm1 = np.zeros((n_dof, n_dof), dtype=complex)
    dm1[idx] = 0.5 * dj * np.exp(2j * rotor_angle_rad) * np.array([[1.0, -1j], [-1j, -1.0]])
    return RotorTerms(gyroscopic=g, mass_1=dm1, damping_1=1j * om_p * dm1, parameter_frequency=om_p)


def check_periodic_speed(speed_rpm: float) -> None:
    """Raise ValueError unless ``speed_rpm`` >= MIN_SPEED_RPM (the periodic model's speeds)."""
    if not np.isfinite(speed_rpm) or speed_rpm < MIN_SPEED_RPM:
        raise ValueError(f"speed_rpm = {speed_rpm!r}: must be >= {MIN_SPEED_RPM} rpm (> 0; below this the "
                         "parameter period T_P = 30/rpm s makes the periodic analysis meaningless and unbounded in cost)")


def glider_system(desc: Description, speed_rpm: float, *, rotor_angle_rad: float = 0.0,
                  structure: StructureMatrices | None = None) -> PeriodicSystem:
    """(M + dM(t)) y'' + (B + G + dG(t)) y' + K y = 0 as a :class:`PeriodicSystem`.

    Parameters
    ----------
    desc : physical description.
    speed_rpm : rotor speed, rpm (> 0).
    rotor_angle_rad : rotor angle psi_0 at t = 0 (the exponents do not depend on it).
    structure : precomputed :func:`structure_matrices` of ``desc`` (to save work in sweeps).
    """
    check_periodic_speed(speed_rpm)
    s = structure if structure is not None else structure_matrices(desc)
    om = speed_rad_s(speed_rpm)
    r = rotor_terms(desc, om, s.mass.shape[0], s.dofs.tip_slopes, rotor_angle_rad)
    return PeriodicSystem(
        r.parameter_frequency,
        mass={0: s.mass, 1: r.mass_1},
        damping={0: s.damping + r.gyroscopic, 1: r.damping_1},
        stiffness={0: s.stiffness},
    )


def unbalance_force(n_dof: int, tip_displacements: tuple[int, int], unbalance_kg_m: float, omega_rad_s: float,
                    phase_rad: float = 0.0, *, tip_slopes: tuple[int, int] | None = None,
                    offset_m: float = 0.0) -> np.ndarray:
    """Complex amplitude F of the 1x unbalance force on the tip displacements (v, w).

    Derivation: the rotor's centre of mass sits at e (cos psi_u, sin psi_u) off the spin
    axis in the (y, z) plane, psi_u(t) = omega t + phase_rad measured from +y towards +z
    (the positive rotation about +x, the sense of psi in this module). With the tip
    displacement q = (v, w), the rotor's translation equation is
    m (q + r)'' = F_shaft->rotor with r'' = -omega^2 r, so the force the rotor puts on the
    tube tip is minus that, and on the tip DOFs the equation gains

        f(t) = m e omega^2 (cos psi_u, sin psi_u) = U omega^2 (cos psi_u, sin psi_u),

    U = m e. Written as f(t) = Re(F e^{i omega t}): F = U omega^2 e^{i phase} (1, -i)
    (Re(-i e^{i a}) = sin a). The sense is that of the spin, a forward-rotating force.
    Omitted: the e-offset's own (second-order small) change of the rotor inertia.

    Parameters
    ----------
    n_dof : number of free DOFs.
    tip_displacements : free indices of (v, w) at the rotor node.
    unbalance_kg_m : U = m e, kg m (>= 0).
    omega_rad_s : spin speed, rad/s.
    phase_rad : angle of the unbalance from +y at t = 0, rad.
    tip_slopes : free indices of (v', w') at the rotor node; needed when ``offset_m`` is not 0.
    offset_m : rotor offset a beyond the tip (``rotor.offset_m``): the force acts on the rotor
        centre, u + a u', so the tip slopes get a times the tip force
        (T^T of :func:`linear_models.fem.rotor_hub_transformation`).
    """
    f = np.zeros(n_dof, dtype=complex)
    iv, iw = tip_displacements
    a = float(unbalance_kg_m) * omega_rad_s**2 * np.exp(1j * phase_rad)
    f[iv], f[iw] = a, -1j * a
    if offset_m != 0.0:
        if tip_slopes is None:
            raise ValueError(f"offset_m = {offset_m!r}: give tip_slopes (the force's moment acts on them)")
        sv, sw = tip_slopes
        f[sv], f[sw] = offset_m * a, offset_m * (-1j * a)
    return f


def glider_at_rest(desc: Description, blade_angle_rad: float = 0.0, *,
                   structure: StructureMatrices | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(M + dM(psi0), B, K) of the glider with the rotor at rest at blade angle psi0.

    At rest (omega = 0) G = dG = 0 and dM is frozen at its value for psi = psi0:
    dM(psi0) = dJ [[cos 2psi0, sin 2psi0], [sin 2psi0, -cos 2psi0]] on the tip slopes (v', w').
    psi0 = 0 (blades along y) gives tilt inertia J_m + dJ on v' (horizontal bending turns the
    rotor about z, across the blades) and J_m - dJ on w' (about y, along the blades): the
    first mode splits per plane. B is the modal damping of the rotor-locked structure with
    dJ = 0 (paper Eq. (1)), unchanged by the blade angle.

    Returns
    -------
    (mass, damping, stiffness) : real (n, n) arrays.
    """
    s = structure if structure is not None else structure_matrices(desc)
    # dM(t = 0) = 2 Re dM_1 (the Fourier series at t = 0); dM_1 does not depend on the speed
    dm1 = rotor_terms(desc, 1.0, s.mass.shape[0], s.dofs.tip_slopes, blade_angle_rad).mass_1
    return s.mass + 2.0 * dm1.real, s.damping.copy(), s.stiffness.copy()
