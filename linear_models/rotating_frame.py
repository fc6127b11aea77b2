"""Exact exponents of an isotropic tube with a two-blade rotor, from the rotor-fixed frame.

If both bending planes are identical (``stiffness_factor_z == 1``; the supports are
rotationally symmetric), rotating every node's (v, w) and (v', w') pair with the rotor,

    y(t) = R(psi(t)) z(t),   psi = omega t + psi_0,

makes the periodic system time invariant: R^T (M + dM) R = M + dJ diag(1, -1) on the tip
slopes, and, with R' = omega R J (J the 90-degree generator), R'' = -omega^2 R,

    M_r z'' + (2 omega M_r J + C_r) z' + (-omega^2 M_r + omega C_r J + K_r) z = 0,

where X_r = R^T X(t) R are constant. Its eigenvalues lambda are exact. In the fixed frame
the solution carries e^{(lambda +- i omega) t}; as R(omega T_P) = R(pi) = -I, the Floquet
multipliers over T_P = pi/omega are mu = -exp(lambda T_P), i.e. exponents lambda + i omega
(modulo i Omega_P). This is the independent reference for Floquet and Hill on the glider.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import linalg
from scipy.optimize import brentq

from physical_description import Description
from physical_description.results import complex_pairs

from .fem import DofMap, structure_matrices
from .rotor import glider_system, speed_rad_s
from .stability import Stability, classify, unstable_margin

__all__ = [
    "RotatingFrameResult",
    "NotIsotropicError",
    "rotating_frame_exponents",
    "rotation_generator",
    "exact_unstable_bands",
]

# R^T X(t) R must be constant; entries varying more than this (relative to the matrix
# norm) mean the structure is not rotationally symmetric and the method does not apply.
ISOTROPY_TOL = 1e-10


class NotIsotropicError(ValueError):
    """The rotating-frame transformation does not make the system time invariant."""


@dataclass(frozen=True)
class RotatingFrameResult:
    """Exact exponents of the isotropic rotor system.

    Attributes
    ----------
    speed_rpm : rotor speed.
    rotating_eigenvalues : lambda of the constant rotor-frame system, 1/s.
    exponents : lambda + i omega, fixed-frame characteristic exponents (Im modulo Omega_P), 1/s.
    multipliers : -exp(lambda T_P).
    max_real_exponent : max Re lambda, 1/s.
    period_s : T_P = pi / omega.
    stability : :func:`linear_models.stability.classify` of (max_real_exponent, period_s).
    """

    speed_rpm: float
    rotating_eigenvalues: np.ndarray
    exponents: np.ndarray
    multipliers: np.ndarray
    max_real_exponent: float
    period_s: float
    stability: Stability

    def to_dict(self) -> dict:
        return {
            "speed_rpm": self.speed_rpm,
            "exponents_1_s": complex_pairs(self.exponents),
            "multipliers": complex_pairs(self.multipliers),
            "max_real_exponent": self.max_real_exponent,
            "stability": self.stability.value,
        }


def rotation_generator(dofs: DofMap) -> np.ndarray:
    """J with exp(psi J) rotating every (horizontal, vertical) DOF pair by psi about +x.

    A DOF whose partner in the other plane is fixed (sleeve displacements are fixed in
    both planes, so this does not occur for the default supports) makes the map invalid.
    """
    n = dofs.n_dof
    j = np.zeros((n, n))
    for node in range(dofs.n_nodes):
        for kind in range(2):
            a, b = dofs.index(0, node, kind), dofs.index(1, node, kind)
            if (a < 0) != (b < 0):
                raise NotIsotropicError(f"node {node}: only one plane is constrained")
            if a >= 0:
                j[b, a] = 1.0  # (v, w) -> (-w, v): d/dpsi of a positive rotation
                j[a, b] = -1.0
    return j


def rotating_frame_exponents(desc: Description, speed_rpm: float, *, structure=None) -> RotatingFrameResult:
    """Exact exponents for an isotropic tube (raises :class:`NotIsotropicError` otherwise).

    ``structure``: precomputed :func:`~linear_models.fem.structure_matrices` of ``desc``.
    """
    s = structure if structure is not None else structure_matrices(desc)
    sys = glider_system(desc, speed_rpm, structure=s)
    om = speed_rad_s(speed_rpm)
    jg = rotation_generator(s.dofs)
    n = s.dofs.n_dof
    ts = np.linspace(0.0, sys.period_s, 7, endpoint=False)
    mats = []
    for t in ts:
        r = linalg.expm(om * t * jg)
        mats.append(
            [r.T @ x @ r for x in (sys.mass_at(t), sys.damping_at(t), sys.stiffness_at(t))]
        )
    for which, name in enumerate(("mass", "damping", "stiffness")):
        ref = mats[0][which]
        dev = max(np.max(np.abs(m[which] - ref)) for m in mats[1:])
        if dev > ISOTROPY_TOL * max(1.0, np.max(np.abs(ref))):
            raise NotIsotropicError(
                f"{name} is not invariant in the rotor frame (deviation {dev:.3g}); "
                f"tube.stiffness_factor_z = {desc.tube.stiffness_factor_z!r} must be 1"
            )
    mr, cr, kr = mats[0]
    c_rot = 2.0 * om * mr @ jg + cr
    k_rot = -(om**2) * mr + om * cr @ jg + kr
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:, :n] = -np.linalg.solve(mr, k_rot)
    a[n:, n:] = -np.linalg.solve(mr, c_rot)
    lam = np.linalg.eigvals(a)
    lam = lam[np.argsort(-lam.real)]
    tp = np.pi / om
    max_re = float(np.max(lam.real))
    return RotatingFrameResult(
        speed_rpm=float(speed_rpm),
        rotating_eigenvalues=lam,
        exponents=lam + 1j * om,
        multipliers=-np.exp(lam * tp),
        max_real_exponent=max_re,
        period_s=tp,
        stability=classify(max_re, tp),
    )


def exact_unstable_bands(desc: Description, lo_rpm: float = 300.0, hi_rpm: float = 2500.0,
                         step_rpm: float = 2.0, edge_tol_rpm: float = 0.01) -> list[tuple[float, float]]:
    """Unstable speed bands of an isotropic tube from the exact rotor-frame exponents.

    "Unstable" is the verdict of :func:`linear_models.stability.classify`: the range is
    scanned every ``step_rpm`` (bands narrower than that can be missed) and each sign
    change of :func:`~linear_models.stability.unstable_margin` (so an undamped, marginal
    tube has no band) is refined by Brent's method to ``edge_tol_rpm``.
    """
    st = structure_matrices(desc)

    def f(rpm: float) -> float:
        r = rotating_frame_exponents(desc, rpm, structure=st)
        return unstable_margin(r.max_real_exponent, r.period_s)

    sp = np.arange(lo_rpm, hi_rpm + 0.5 * step_rpm, step_rpm)
    v = np.array([f(s) for s in sp])
    bands, start = [], None
    for k in range(len(sp)):
        if v[k] > 0 and start is None:
            start = float(sp[0]) if k == 0 else brentq(f, sp[k - 1], sp[k], xtol=edge_tol_rpm)
        if start is not None and (v[k] <= 0 or k == len(sp) - 1):
            end = float(sp[-1]) if v[k] > 0 else brentq(f, sp[k - 1], sp[k], xtol=edge_tol_rpm)
            bands.append((float(start), float(end)))
            start = None
    return bands
