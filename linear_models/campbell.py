"""Campbell diagram of the time-invariant gyroscopic system (dJ = 0): whirl frequencies and critical speeds.

For each rotor speed omega the averaged system (no parametric terms)

    M y'' + (B + G(omega)) y' + K y = 0,   G(omega) = omega G_1,

is solved as a quadratic eigenvalue problem; the damped natural frequencies are
Im(lambda) / 2 pi for the eigenvalues with Im(lambda) > 0. M contains J_m on the tip
slopes, B is the modal damping of the non-rotating structure and G_1 = J_e [[0, 1], [-1, 0]]
on (v', w') (see :mod:`linear_models.rotor`).

Whirl direction
---------------
The rotor spins about +x; the positive sense of rotation takes y into z. An eigenvector
y with eigenvalue lambda = i nu, nu > 0, describes at every node the orbit
(v, w)(t) = Re((y_v, y_w) e^{i nu t}). A forward (y -> z) circle is (y_v, y_w) = (1, -i),
i.e. Im(conj(y_v) y_w) < 0. We use the mass-weighted whirl ratio over all nodes,

    r = -2 Im(y_h^H M_hh y_v) / (y_h^H M_hh y_h + y_v^H M_vv y_v)   in [-1, 1],

(y_h, y_v the horizontal and vertical parts, paired node by node and kind by kind),
r = +1 pure forward circular whirl, r = -1 pure backward. With this sign the forward
branches stiffen with speed (the tests check it, and against the closed-form disc).

Tracking
--------
Branches are followed from speed to speed by an assignment (Hungarian method) on the
cost (1 - MAC) + |f - f_predicted| / (FREQ_SCALE f), MAC the mass-weighted modal
assurance criterion of the complex eigenvectors. Each branch is called forward or
backward by the sign of its median whirl ratio; within each family branches are
numbered by their frequency at the first speed: mode i has the i-th forward and i-th
backward branch. At speed 0 the isotropic pairs are degenerate; there the eigenvectors
and whirl sense are taken at a tiny speed (``ZERO_SPEED_RPM``) and the exact speed-0
frequencies are assigned to them, so forward and backward coincide.

Critical speeds
---------------
Crossings of a tracked branch with the r-th engine order line f = r n / 60 (r = 1, 2) are
bracketed on the grid and refined with :func:`scipy.optimize.brentq` on the branch
re-evaluated at any speed (``CRITICAL_XTOL_RPM``). :func:`critical_speeds` finds the same
crossings without a speed grid: for the undamped system the condition nu = r omega gives the
Hermitian pencil K y = omega^2 (r^2 M - i r G_1) y; each root then seeds Newton on the damped
crossing (:func:`_damped_crossing`: the speed updated with d lambda / d omega from the left
and right eigenvectors of the quadratic pencil, each eigenvalue by nonlinear inverse
iteration, O(n^3) per step with no Arnoldi solve), brentq on the Arnoldi-solved branch
being the fallback. Measured on the 16-element anisotropic tube (190 DOF, 4 crossings):
0.85 s -> 0.2 s, crossings equal to 2e-6 rpm.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from scipy import linalg, optimize
from scipy.sparse import linalg as sparse_linalg

from physical_description import Description

from .fem import StructureMatrices, structure_matrices
from .mesh_modes import converged_modes
from .rotor import rotor_terms, speed_rad_s

__all__ = [
    "CampbellError",
    "NotConvergedWarning",
    "GyroscopicSystem",
    "gyroscopic_system",
    "WhirlFrequencies",
    "whirl_frequencies_hz",
    "CampbellResult",
    "campbell",
    "CriticalSpeeds",
    "critical_speeds",
    "ORDERS",
]

# Engine orders for which critical speeds are reported (1x and 2x lines).
ORDERS = (1, 2)
# brentq tolerance on the speed of a crossing, rpm (brief: refined to < 0.01 rpm).
CRITICAL_XTOL_RPM = 1e-5
# Speed used to resolve the whirl sense of the degenerate pairs at rest, rpm. The split
# is O(J_e omega / J) ~ 1e-4 rad/s here: far above round-off, far below any mode spacing.
ZERO_SPEED_RPM = 1e-3
# Relative frequency mismatch that costs as much as a fully orthogonal eigenvector in
# the tracking assignment.
FREQ_SCALE = 0.05
# Half-width of the first bracket around an undamped critical speed for the damped
# refinement, relative (damping shifts frequencies by ~zeta^2 ~ 4e-4 for zeta = 2 %).
DAMPED_BRACKET_REL = 0.01
# Models with more DOFs than this evaluate a branch near a known frequency with a
# shift-invert Arnoldi solve (LOCAL_PAIRS pairs) instead of a full dense eigen-solve.
DENSE_LIMIT = 60
LOCAL_PAIRS = 4
# critical_speeds skips crossings whose eigenvector is dominated by a mode at rest with
# (joint, both-plane) index // 2 >= n_modes + this margin before the exact rank check.
PREFILTER_MARGIN = 3
# Newton on the damped crossing (critical_speeds): outer steps in the speed and inner
# nonlinear inverse-iteration steps in the eigenvalue, both converge quadratically from the
# undamped crossing (measured: 3-4 outer steps of 2-4 inner ones to CROSSING_RTOL);
# beyond these counts the crossing is refined by brentq on the re-solved branch instead.
CROSSING_MAX_NEWTON = 12
CROSSING_MAX_INNER = 8
# Relative step at which the eigenvalue and the speed iterations stop: the eigenvalue of the
# quadratic pencil in physical coordinates stagnates at ~1e-11 relative at 190 DOF
# (measured, backward mode 1 at 16 elements per span); 1e-10 of the speed is 1e-7 rpm,
# far below CRITICAL_XTOL_RPM.
CROSSING_RTOL = 1e-10
# Finer meshes raise that floor (~ eps omega_max^2 / |lambda|^2; at 64 elements per span, 766
# DOF, it is above CROSSING_RTOL): an iteration whose step has stopped halving is at its
# round-off floor and is accepted if the step is below this (1e-8 of 1000 rpm is 1e-5 rpm,
# CRITICAL_XTOL_RPM).
CROSSING_FLOOR_RTOL = 1e-8
# The converged damped eigenvector must keep this mass-weighted MAC with the undamped one it
# started from (they differ by O(zeta) ~ 0.02, MAC ~ 1 - zeta^2); the forward and backward
# whirl of the same mode, which a wrong convergence would pick, have MAC ~ 0.
CROSSING_MAC_MIN = 0.9


class CampbellError(ValueError):
    """The whirl spectrum cannot be split into forward/backward branches (e.g. overdamped modes)."""


class NotConvergedWarning(UserWarning):
    """A requested mode's frequency is not converged with the current FE mesh."""


@dataclass(frozen=True)
class GyroscopicSystem:
    """Time-invariant system M y'' + (B + omega G_1) y' + K y = 0 and the whirl pairing.

    Attributes
    ----------
    mass, damping, stiffness : M, B, K (n, n).
    gyroscopic_per_rad_s : G_1 = G(omega) / omega, real skew, kg m^2.
    horizontal, vertical : index arrays pairing horizontal and vertical DOFs (same node, same kind).
    modal_basis : Phi, mass-normalised real modes of (M, K) (all of them: an exact change of basis).
    modal_omega_rad_s : their natural angular frequencies.
    modal_damping, modal_gyroscopic_per_rad_s : Phi^T B Phi and Phi^T G_1 Phi.

    Notes
    -----
    Eigen-solves use the balanced first-order form in z = [Omega q, q'], y = Phi q:
    z' = [[0, Omega], [-Omega, -Phi^T (B + omega G_1) Phi]] z, whose norm is omega_max
    rather than omega_max^2 of the usual [y, y'] form, so the low whirl frequencies of a
    fine mesh keep ~eps * omega_max absolute accuracy instead of ~eps * omega_max^2.
    """

    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    gyroscopic_per_rad_s: np.ndarray
    horizontal: np.ndarray
    vertical: np.ndarray
    modal_basis: np.ndarray
    modal_omega_rad_s: np.ndarray
    modal_damping: np.ndarray
    modal_gyroscopic_per_rad_s: np.ndarray

    @property
    def n_dof(self) -> int:
        return self.mass.shape[0]


def gyroscopic_system(desc: Description, structure: StructureMatrices | None = None) -> GyroscopicSystem:
    """The averaged (dJ = 0) system of ``desc``; dJ of ``desc`` is ignored.

    Parameters
    ----------
    desc : physical description.
    structure : precomputed :func:`linear_models.fem.structure_matrices` of ``desc``.
    """
    s = structure if structure is not None else structure_matrices(desc)
    n = s.mass.shape[0]
    g1 = rotor_terms(desc, 1.0, n, s.dofs.tip_slopes).gyroscopic
    dm = s.dofs
    h, v = [], []
    for node in range(dm.n_nodes):
        for kind in range(2):
            i, j = dm.index(0, node, kind), dm.index(1, node, kind)
            if i >= 0 and j >= 0:
                h.append(i)
                v.append(j)
    lam, phi = linalg.eigh(s.stiffness, s.mass)
    return GyroscopicSystem(
        s.mass, s.damping, s.stiffness, g1, np.array(h), np.array(v),
        phi, np.sqrt(np.clip(lam, 0.0, None)), phi.T @ s.damping @ phi, phi.T @ g1 @ phi,
    )


@dataclass(frozen=True)
class WhirlSpectrum:
    """Damped whirl spectrum of the averaged gyroscopic system at one speed (see :func:`whirl_spectrum`)."""

    freq_hz: np.ndarray  # (m,) damped natural frequencies, ascending
    whirl: np.ndarray  # (m,) whirl ratio, +1 forward
    vectors: np.ndarray  # (n, m) displacement parts, unit mass norm


def _raw_spectrum(sys: GyroscopicSystem, omega_rad_s: float) -> tuple[np.ndarray, np.ndarray]:
    n = sys.n_dof
    lam, x = linalg.eig(_state_matrix(sys, omega_rad_s))
    keep = lam.imag > 0.0
    if int(np.sum(keep)) != n:
        raise CampbellError(
            f"{int(np.sum(keep))} of {n} eigenvalue pairs oscillate at omega = {omega_rad_s:.6g} rad/s; "
            "overdamped modes have no whirl frequency"
        )
    lam, y = lam[keep], _physical(sys, x[:, keep])
    order = np.argsort(lam.imag)
    return lam[order], y[:, order]


def _physical(sys: GyroscopicSystem, z: np.ndarray) -> np.ndarray:
    """Displacement y = Phi Omega^-1 u from balanced state vectors z = [u, q']."""
    n = sys.n_dof
    return sys.modal_basis @ (z[:n] / sys.modal_omega_rad_s[:, None])


def _whirl_ratio(sys: GyroscopicSystem, y: np.ndarray) -> np.ndarray:
    m = sys.mass
    yh, yv = y[sys.horizontal], y[sys.vertical]
    mh = m[np.ix_(sys.horizontal, sys.horizontal)]
    mv = m[np.ix_(sys.vertical, sys.vertical)]
    # column-wise y^H M y through one matrix product each (numpy's three-operand einsum runs
    # an unblocked loop over all index triples: 2.9 s for the 766 candidates at 64 el/span)
    num = -2.0 * np.imag(np.sum(yh.conj() * (mh @ yv), axis=0))
    den = np.real(np.sum(yh.conj() * (mh @ yh), axis=0) + np.sum(yv.conj() * (mv @ yv), axis=0))
    return num / den


def _normalise(sys: GyroscopicSystem, y: np.ndarray) -> np.ndarray:
    norms = np.sqrt(np.real(np.sum(y.conj() * (sys.mass @ y), axis=0)))
    return y / norms


def whirl_spectrum(sys: GyroscopicSystem, speed_rpm: float) -> WhirlSpectrum:
    """Damped whirl spectrum at one speed (speed 0 resolved as described in the module doc)."""
    if speed_rpm < 0.0 or not np.isfinite(speed_rpm):
        raise CampbellError(f"speed_rpm = {speed_rpm!r}: must be finite and >= 0")
    if speed_rpm > 0.0:
        lam, y = _raw_spectrum(sys, speed_rad_s(speed_rpm))
        y = _normalise(sys, y)
        return WhirlSpectrum(lam.imag / (2 * np.pi), _whirl_ratio(sys, y), y)
    lam_eps, y = _raw_spectrum(sys, speed_rad_s(ZERO_SPEED_RPM))
    lam0, _ = _raw_spectrum(sys, 0.0)
    # both sorted ascending; the eps-split pairs map onto the exact (degenerate) values
    f0 = lam0.imag / (2 * np.pi)
    y = _normalise(sys, y)
    return WhirlSpectrum(f0, _whirl_ratio(sys, y), y)


def _mac(sys: GyroscopicSystem, ya: np.ndarray, yb: np.ndarray) -> np.ndarray:
    """|ya_i^H M yb_j|^2 for mass-normalised columns; (ma, mb)."""
    return np.abs(ya.conj().T @ sys.mass @ yb) ** 2


def _match_cost(sys, ref_vec, ref_freq, spec: WhirlSpectrum) -> np.ndarray:
    mac = _mac(sys, ref_vec, spec.vectors)
    df = np.abs(np.asarray(ref_freq)[:, None] - spec.freq_hz[None, :])
    return (1.0 - mac) + df / (FREQ_SCALE * np.maximum(np.asarray(ref_freq)[:, None], 1e-12))


@dataclass(frozen=True)
class WhirlFrequencies:
    """Whirl frequencies at one speed (no tracking).

    Attributes
    ----------
    speed_rpm : rotor speed.
    forward_hz, backward_hz : ascending damped natural frequencies of the forward and backward modes, Hz.
    forward_whirl_ratio, backward_whirl_ratio : the whirl ratios r (+1 circular forward, -1 backward).
    """

    speed_rpm: float
    forward_hz: np.ndarray
    backward_hz: np.ndarray
    forward_whirl_ratio: np.ndarray
    backward_whirl_ratio: np.ndarray

    def to_dict(self) -> dict:
        return {
            "speed_rpm": float(self.speed_rpm),
            "forward_hz": self.forward_hz.tolist(),
            "backward_hz": self.backward_hz.tolist(),
            "forward_whirl_ratio": self.forward_whirl_ratio.tolist(),
            "backward_whirl_ratio": self.backward_whirl_ratio.tolist(),
        }


def whirl_frequencies_hz(desc: Description, speed_rpm: float) -> WhirlFrequencies:
    """Forward and backward whirl frequencies of the averaged system at one speed.

    Parameters
    ----------
    desc : physical description (dJ ignored).
    speed_rpm : rotor speed, rpm (>= 0).

    Examples
    --------
    >>> from physical_description import default_description
    >>> w = whirl_frequencies_hz(default_description(), 2500.0)
    >>> bool(w.forward_hz[0] > w.backward_hz[0])
    True
    """
    sys = gyroscopic_system(desc)
    sp = whirl_spectrum(sys, float(speed_rpm))
    fw = sp.whirl > 0.0
    return WhirlFrequencies(float(speed_rpm), sp.freq_hz[fw], sp.freq_hz[~fw], sp.whirl[fw], sp.whirl[~fw])


def _track(sys: GyroscopicSystem, speeds: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Tracked branches: freq (m, n_speeds), whirl (m, n_speeds), vectors per speed (n, m)."""
    specs = [whirl_spectrum(sys, float(s)) for s in speeds]
    m = specs[0].freq_hz.size
    freq = np.empty((m, speeds.size))
    whirl = np.empty((m, speeds.size))
    vecs: list[np.ndarray] = []
    freq[:, 0], whirl[:, 0] = specs[0].freq_hz, specs[0].whirl
    vecs.append(specs[0].vectors)
    for i in range(1, speeds.size):
        pred = freq[:, i - 1].copy()
        if i >= 2 and speeds[i - 1] != speeds[i - 2]:
            slope = (freq[:, i - 1] - freq[:, i - 2]) / (speeds[i - 1] - speeds[i - 2])
            pred = pred + slope * (speeds[i] - speeds[i - 1])
        cost = _match_cost(sys, vecs[-1], pred, specs[i])
        rows, cols = optimize.linear_sum_assignment(cost)
        perm = cols[np.argsort(rows)]
        freq[:, i] = specs[i].freq_hz[perm]
        whirl[:, i] = specs[i].whirl[perm]
        vecs.append(specs[i].vectors[:, perm])
    return freq, whirl, vecs


def _state_matrix(sys: GyroscopicSystem, omega_rad_s: float) -> np.ndarray:
    """Balanced first-order matrix in z = [Omega q, q'] (see :class:`GyroscopicSystem`)."""
    n = sys.n_dof
    om = np.diag(sys.modal_omega_rad_s)
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = om
    a[n:, :n] = -om
    a[n:, n:] = -(sys.modal_damping + omega_rad_s * sys.modal_gyroscopic_per_rad_s)
    return a


def _local_spectrum(sys: GyroscopicSystem, speed_rpm: float, shift_hz: float, k: int) -> WhirlSpectrum:
    """The ~k eigenpairs (Im > 0) nearest i 2 pi shift_hz; dense for small models."""
    if sys.n_dof <= DENSE_LIMIT or speed_rpm == 0.0 or 2 * k + 2 >= 2 * sys.n_dof:
        return whirl_spectrum(sys, speed_rpm)
    a = _state_matrix(sys, speed_rad_s(speed_rpm))
    lam, x = sparse_linalg.eigs(a, k=2 * k, sigma=2j * np.pi * shift_hz)
    keep = lam.imag > 0.0
    lam, y = lam[keep], _physical(sys, x[:, keep])
    order = np.argsort(lam.imag)
    y = _normalise(sys, y[:, order])
    return WhirlSpectrum(lam[order].imag / (2 * np.pi), _whirl_ratio(sys, y), y)


def _branch_at(sys, ref_vec, ref_freq, speed_rpm) -> float:
    sp = _local_spectrum(sys, speed_rpm, ref_freq, LOCAL_PAIRS)
    cost = _match_cost(sys, ref_vec[:, None], [ref_freq], sp)[0]
    return float(sp.freq_hz[int(np.argmin(cost))])


def _family_rank(sys: GyroscopicSystem, speed_rpm: float, freq_hz: float, forward: bool, n_max: int) -> int:
    """Rank of the family frequency nearest ``freq_hz`` at a speed; ``n_max`` if it is >= n_max."""
    k = 2 * n_max + 4
    while True:
        complete = sys.n_dof <= DENSE_LIMIT or 2 * k + 2 >= 2 * sys.n_dof
        sp = whirl_spectrum(sys, speed_rpm) if complete else _local_spectrum(sys, speed_rpm, 0.0, k)
        fam = np.sort(sp.freq_hz[(sp.whirl > 0.0) == forward])
        inside = fam.size > 0 and freq_hz <= np.max(sp.freq_hz)
        if complete or inside:
            rank = int(np.argmin(np.abs(fam - freq_hz))) if fam.size else n_max
            return min(rank, n_max)
        if fam.size >= n_max:
            return n_max
        k *= 2


def _crossings(sys, speeds, freq_row, vecs_col, order) -> list[float]:
    """Refined speeds where a tracked branch crosses f = order * n / 60."""
    g = freq_row - order * speeds / 60.0
    out: list[float] = []
    for i in range(speeds.size - 1):
        if g[i] == 0.0:
            out.append(float(speeds[i]))
            continue
        if g[i] * g[i + 1] < 0.0:
            a, b = float(speeds[i]), float(speeds[i + 1])
            ref_v, ref_f = vecs_col(i), freq_row[i]

            def h(s, ref_v=ref_v, ref_f=ref_f):
                return _branch_at(sys, ref_v, ref_f, s) - order * s / 60.0

            out.append(float(optimize.brentq(h, a, b, xtol=CRITICAL_XTOL_RPM, rtol=4 * np.finfo(float).eps)))
    if g[-1] == 0.0:
        out.append(float(speeds[-1]))
    return out


def _family_split(freq: np.ndarray, whirl: np.ndarray, speeds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    use = speeds > 0.0 if np.any(speeds > 0.0) else np.ones(speeds.size, bool)
    sense = np.median(whirl[:, use], axis=1) if np.any(use) else whirl[:, 0]
    fwd = np.flatnonzero(sense > 0.0)
    bwd = np.flatnonzero(sense <= 0.0)
    if fwd.size != bwd.size:
        raise CampbellError(
            f"{fwd.size} forward and {bwd.size} backward branches: cannot pair them into whirl modes"
        )
    fwd = fwd[np.argsort(freq[fwd, 0], kind="stable")]
    bwd = bwd[np.argsort(freq[bwd, 0], kind="stable")]
    return fwd, bwd


def _warn_unconverged(desc: Description, n_modes: int) -> None:
    n_ok = converged_modes(desc)
    if n_modes > n_ok:
        bad = list(range(n_ok + 1, n_modes + 1))
        warnings.warn(
            f"modes {bad} (numbered from 1) are not converged with elements_per_span = "
            f"{desc.tube.elements_per_span} (only the first {n_ok} within the convergence tolerance); "
            "refine tube.elements_per_span",
            NotConvergedWarning,
            stacklevel=3,
        )


def _crit_dict(fw1, bw1, fw2, bw2) -> dict[str, list[float]]:
    return {"forward_1x": fw1, "backward_1x": bw1, "forward_2x": fw2, "backward_2x": bw2}


@dataclass(frozen=True)
class CampbellResult:
    """Tracked whirl frequencies and critical speeds.

    Attributes
    ----------
    speeds_rpm : (n_speeds,) rotor speeds, rpm.
    forward_hz, backward_hz : (n_modes, n_speeds) damped whirl frequencies of each mode's
        forward and backward branch, Hz.
    forward_whirl_ratio, backward_whirl_ratio : (n_modes, n_speeds) whirl ratios r.
    critical_speeds_rpm : per mode a dict with keys ``forward_1x``, ``backward_1x``,
        ``forward_2x``, ``backward_2x``: lists of crossing speeds, rpm, within the speed range.
    """

    speeds_rpm: np.ndarray
    forward_hz: np.ndarray
    backward_hz: np.ndarray
    forward_whirl_ratio: np.ndarray
    backward_whirl_ratio: np.ndarray
    critical_speeds_rpm: tuple[dict[str, list[float]], ...] = field(default=())

    @property
    def n_modes(self) -> int:
        return self.forward_hz.shape[0]

    def to_dict(self) -> dict:
        return {
            "speeds_rpm": self.speeds_rpm.tolist(),
            "forward_hz": self.forward_hz.tolist(),
            "backward_hz": self.backward_hz.tolist(),
            "critical_speeds_rpm": [{k: list(v) for k, v in d.items()} for d in self.critical_speeds_rpm],
        }


def campbell(desc: Description, speeds_rpm: Sequence[float], n_modes: int | None = None, *,
             warn_unconverged: bool = True, system: GyroscopicSystem | None = None) -> CampbellResult:
    """Campbell diagram of the averaged gyroscopic system (dJ = 0) with tracked branches.

    Parameters
    ----------
    desc : physical description (dJ ignored).
    speeds_rpm : strictly increasing speeds, rpm, >= 0; fine enough that the branches move
        little between neighbours (tracking) and each crossing is bracketed.
    n_modes : number of whirl modes (forward/backward pairs) to return; None: all.
    warn_unconverged : emit :class:`NotConvergedWarning` if a returned mode is not
        converged with the current mesh (see :func:`linear_models.mesh_modes.converged_modes`).
    system : the averaged system to use instead of :func:`gyroscopic_system` of ``desc``
        (a fine mesh's modal basis: :func:`linear_models.mesh_policy.converged_campbell`).

    Returns
    -------
    CampbellResult

    Examples
    --------
    >>> import numpy as np
    >>> from physical_description import default_description
    >>> r = campbell(default_description(), np.linspace(0, 2500, 26), n_modes=1)
    >>> [round(x) for x in r.critical_speeds_rpm[0]["backward_1x"]]
    [1090]
    """
    speeds = np.asarray(speeds_rpm, dtype=float)
    if speeds.ndim != 1 or speeds.size < 2 or np.any(np.diff(speeds) <= 0) or speeds[0] < 0:
        raise CampbellError("speeds_rpm: need >= 2 strictly increasing speeds >= 0 rpm")
    sys = system if system is not None else gyroscopic_system(desc)
    freq, whirl, vecs = _track(sys, speeds)
    fwd, bwd = _family_split(freq, whirl, speeds)
    n_all = fwd.size
    n = n_all if n_modes is None else int(n_modes)
    if not 1 <= n <= n_all:
        raise CampbellError(f"n_modes = {n_modes!r}: must be in 1..{n_all} for this mesh")
    if warn_unconverged:
        _warn_unconverged(desc, n)
    fwd, bwd = fwd[:n], bwd[:n]
    crit = []
    for i in range(n):
        per = {}
        for fam, idx in (("forward", fwd[i]), ("backward", bwd[i])):
            for order in ORDERS:
                per[f"{fam}_{order}x"] = _crossings(sys, speeds, freq[idx], lambda k, idx=idx: vecs[k][:, idx], order)
        crit.append(_crit_dict(per["forward_1x"], per["backward_1x"], per["forward_2x"], per["backward_2x"]))
    return CampbellResult(
        speeds_rpm=speeds,
        forward_hz=freq[fwd],
        backward_hz=freq[bwd],
        forward_whirl_ratio=whirl[fwd],
        backward_whirl_ratio=whirl[bwd],
        critical_speeds_rpm=tuple(crit),
    )


def _damped_crossing_brentq(sys: GyroscopicSystem, speed_rpm: float, vec: np.ndarray, r: float) -> float:
    """Damped crossing next to the undamped one at ``speed_rpm`` by brentq on the re-solved branch."""
    f_ref = r * speed_rpm / 60.0

    def g(s):
        return _branch_at(sys, vec, f_ref, s) - r * s / 60.0

    lo, hi = speed_rpm * (1 - DAMPED_BRACKET_REL), speed_rpm * (1 + DAMPED_BRACKET_REL)
    for _ in range(6):
        if g(lo) * g(hi) < 0.0:
            break
        lo, hi = speed_rpm - 2 * (speed_rpm - lo), speed_rpm + 2 * (hi - speed_rpm)
        lo = max(lo, 0.0)
    return float(optimize.brentq(g, lo, hi, xtol=CRITICAL_XTOL_RPM, rtol=4 * np.finfo(float).eps))


def _qep_eigenpair(sys: GyroscopicSystem, omega_rad_s: float, lam: complex, x: np.ndarray):
    """Eigenpair of Q(lam) = lam^2 M + lam (B + omega G_1) + K next to (lam, x); None if not converged.

    Nonlinear inverse iteration (Ruhe 1973): solve Q(lam_k) v = Q'(lam_k) x_k, then
    lam_{k+1} = lam_k - x_k^H x_k / x_k^H v, x_{k+1} = v / |v| (quadratic convergence).
    Returns (lam, x, lu), lu the factorisation of Q at the last iterate (nearly singular:
    one solve with its adjoint gives the left eigenvector).
    """
    c = sys.damping + omega_rad_s * sys.gyroscopic_per_rad_s
    x = x / np.linalg.norm(x)
    prev = np.inf
    for _ in range(CROSSING_MAX_INNER):
        lu = linalg.lu_factor(lam * lam * sys.mass + lam * c + sys.stiffness, check_finite=False)
        v = linalg.lu_solve(lu, (2.0 * lam * sys.mass + c) @ x, check_finite=False)
        den = np.vdot(x, v)
        if not (np.all(np.isfinite(v)) and den != 0.0):
            return None
        step = 1.0 / den
        lam = lam - step
        x = v / np.linalg.norm(v)
        if _converged(abs(step), prev, abs(lam)):
            return lam, x, lu
        prev = abs(step)
    return None


def _converged(step: float, previous_step: float, scale: float) -> bool:
    """Quadratically converging iteration done: step below CROSSING_RTOL, or stagnant below CROSSING_FLOOR_RTOL."""
    return step <= CROSSING_RTOL * scale or (step <= CROSSING_FLOOR_RTOL * scale and step > 0.5 * previous_step)


def _damped_crossing(sys: GyroscopicSystem, speed_rpm: float, vec: np.ndarray, r: float) -> float | None:
    """Speed where the damped branch through the undamped crossing (speed_rpm, vec) meets nu = r omega.

    Newton on h(omega) = Im lambda(omega) - r omega with the eigenvalue derivative of the
    quadratic pencil, d lambda / d omega = -w^H (lambda G_1) x / w^H Q'(lambda) x (w, x left and
    right eigenvectors), each lambda(omega) by :func:`_qep_eigenpair` continued from the previous
    step. None if it does not converge or ends on another branch (MAC with ``vec`` below
    CROSSING_MAC_MIN); the caller then uses :func:`_damped_crossing_brentq`.
    """
    om = speed_rad_s(speed_rpm)
    lam, x = 1j * r * om, vec.astype(complex)
    prev = np.inf
    for _ in range(CROSSING_MAX_NEWTON):
        got = _qep_eigenpair(sys, om, lam, x)
        if got is None:
            return None
        lam, x, lu = got
        w = linalg.lu_solve(lu, x, trans=2, check_finite=False)
        den = np.vdot(w, (2.0 * lam * sys.mass + sys.damping + om * sys.gyroscopic_per_rad_s) @ x)
        if not (np.all(np.isfinite(w)) and den != 0.0):
            return None
        dlam = -np.vdot(w, lam * (sys.gyroscopic_per_rad_s @ x)) / den
        dh = dlam.imag - r
        if not dh != 0.0:
            return None
        step = -(lam.imag - r * om) / dh
        om += step
        if not (np.isfinite(om) and om > 0.0):
            return None
        if _converged(abs(step), prev, om):
            y = _normalise(sys, x[:, None])
            mac = float(_mac(sys, _normalise(sys, vec[:, None].astype(complex)), y)[0, 0])
            return float(om * 60.0 / (2 * np.pi)) if mac >= CROSSING_MAC_MIN else None
        prev = abs(step)
    return None


@dataclass(frozen=True)
class CriticalSpeeds:
    """Critical speeds from the Hermitian crossing problem, per whirl mode.

    Attributes
    ----------
    order : engine order r of the line f = r n / 60.
    damped : True if refined to the damped branch (as in the Campbell diagram).
    forward_rpm, backward_rpm : per mode index (rank of the crossing frequency within its
        family at that speed) a list of crossing speeds, rpm, ascending.
    """

    order: int
    damped: bool
    forward_rpm: tuple[tuple[float, ...], ...]
    backward_rpm: tuple[tuple[float, ...], ...]

    def first(self, family: str, mode: int) -> float:
        """Lowest crossing speed of ``family`` ('forward'/'backward') for ``mode``; NaN if none."""
        lst = (self.forward_rpm if family == "forward" else self.backward_rpm)
        return float(lst[mode][0]) if mode < len(lst) and lst[mode] else float("nan")

    def to_dict(self) -> dict:
        return {
            "order": self.order,
            "damped": self.damped,
            "forward_rpm": [list(x) for x in self.forward_rpm],
            "backward_rpm": [list(x) for x in self.backward_rpm],
        }


def critical_speeds(desc: Description, order: int = 1, n_modes: int | None = None, *,
                    damped: bool = True, max_speed_rpm: float = np.inf,
                    system: GyroscopicSystem | None = None) -> CriticalSpeeds:
    """Critical speeds for the line f = order * n / 60 without a speed grid.

    The undamped crossings solve K y = omega^2 (r^2 M - i r G_1) y (Hermitian, K positive
    definite), all at once; with ``damped`` each is refined by brentq on the damped branch.
    The mode index of a crossing is its frequency's rank within its whirl family at that speed.

    Parameters
    ----------
    desc : physical description (dJ ignored).
    order : engine order r >= 1.
    n_modes : keep modes 0..n_modes-1 (None: all).
    damped : refine onto the damped whirl frequencies (as :func:`campbell` reports them).
    max_speed_rpm : drop crossings above this speed.
    system : the averaged system to use instead of :func:`gyroscopic_system` of ``desc``
        (e.g. a fine mesh's modal basis, :func:`linear_models.mesh_policy.gyroscopic_system_on`).
    """
    if order < 1:
        raise CampbellError(f"order = {order!r}: must be >= 1")
    sys = system if system is not None else gyroscopic_system(desc)
    r = float(order)
    h = r * r * sys.mass - 1j * r * sys.gyroscopic_per_rad_s
    sigma, y = linalg.eigh(h, sys.stiffness)
    n_pairs = sys.n_dof // 2
    n = n_pairs if n_modes is None else int(n_modes)
    fwd: list[list[float]] = [[] for _ in range(n)]
    bwd: list[list[float]] = [[] for _ in range(n)]
    pos = np.flatnonzero(sigma > 0.0)
    vecs = _normalise(sys, y[:, pos])
    senses = _whirl_ratio(sys, vecs)
    # cheap pre-filter: the dominant mode at rest of a low whirl mode is a low one
    dominants = np.argmax(np.abs(sys.modal_basis.T @ sys.mass @ vecs), axis=0) // 2
    for j, k in enumerate(pos):
        om = 1.0 / np.sqrt(float(sigma[k]))
        speed = float(om * 60.0 / (2 * np.pi))
        if speed > max_speed_rpm or dominants[j] >= n + PREFILTER_MARGIN:
            continue
        vec = vecs[:, [j]]
        forward = bool(senses[j] > 0.0)
        if _family_rank(sys, speed, r * speed / 60.0, forward, n) >= n:
            continue
        if damped:
            newton = _damped_crossing(sys, speed, vec[:, 0], r)
            speed = newton if newton is not None else _damped_crossing_brentq(sys, speed, vec[:, 0], r)
        rank = _family_rank(sys, speed, r * speed / 60.0, forward, n)
        if rank < n:
            (fwd if forward else bwd)[rank].append(speed)
    return CriticalSpeeds(
        order=int(order),
        damped=bool(damped),
        forward_rpm=tuple(tuple(sorted(x)) for x in fwd),
        backward_rpm=tuple(tuple(sorted(x)) for x in bwd),
    )
