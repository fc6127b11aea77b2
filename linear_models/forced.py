"""Steady periodic response of a periodic system to harmonic forcing (harmonic balance).

Formulation
-----------
For M(t) y'' + C(t) y' + K(t) y = Re(F e^{i w t}) with coefficients periodic in
Omega (X(t) = sum_k X_k e^{i k Omega t}), the steady response of the complex forcing
F e^{i w t} is sought as

    y(t) = sum_{l=-L..L} Y_l e^{i (w + l Omega) t}.

Balancing the coefficient of e^{i (w + n Omega) t} gives, for n = -L..L,

    sum_l [ -(w + l Omega)^2 M_{n-l} + i (w + l Omega) C_{n-l} + K_{n-l} ] Y_l = F delta_{n0},

which is exactly the truncated Hill operator of :mod:`linear_models.hill` evaluated at
rho = i w: (i w Â_1 + Â_0) û = [F; 0] in block 0 (:func:`linear_models.hill.hill_matrices`,
û_l = [Y_l; i (w + l Omega) Y_l]). The coefficients are real, so the real forcing gives
y(t) = Re sum_l Y_l e^{i (w + l Omega) t}.

For the rotor, the 1x unbalance has w = omega = Omega_P / 2, half the parameter
frequency: the harmonic set w + l Omega_P = (2 l + 1) omega holds the odd multiples of
omega only (the shifted set; even orders are not excited by a 1x force). The real
component of order 2m + 1 >= 1 collects l = m and the conjugate of l = -m - 1
(frequency -(2m + 1) omega): A_{2m+1} = Y_m + conj(Y_{-m-1}), q(t) = Re(A e^{i (2m+1) omega t}).

Inside an unstable band no steady state exists (any particular solution is swamped by the
growing free response): the response is NaN there and ``unstable`` is True. Stability is
decided by the ``stability_method`` (:mod:`linear_models.methods`, Floquet by default) with
the one rule of :func:`linear_models.stability.classify`.

Sensors between nodes are interpolated with the cubic Hermite shape functions of the
Euler-Bernoulli elements of :mod:`linear_models.fem` (exact for the element's deflection).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from physical_description import Description

from .fem import PLANES, DofMap, hermite_shape_functions, structure_matrices
from .hill import hill_matrices
from .methods import MethodError, get_method
from .periodic import PeriodicSystem
from .rotor import glider_system, speed_rad_s, unbalance_force
from .stability import classify

__all__ = [
    "ForcedResponseError",
    "HarmonicResponse",
    "harmonic_response",
    "UnbalanceResponse",
    "unbalance_response",
    "sensor_matrix",
    "DEFAULT_HARMONICS",
    "ForcedReduction",
    "FORCED_REDUCTION_RTOL",
]

#: Harmonics L each side. Measured at 300-2500 rpm (outside the band) on an anisotropic tube
#: (stiffness_factor_z = 1.3; 3x up to 10 % of the 1x), max relative change of the complex 1x
#: amplitude against L = 10: L = 1: 3e-3, 2: 2e-4, 3: 1e-5, 4: 8e-7, 6: 9e-10. The isotropic
#: tube is exact at any L (its response is a pure 1x circle). L = 4 is far below 1 % / 1 deg.
DEFAULT_HARMONICS = 4
#: Orders (multiples of omega) reported by :func:`unbalance_response`.
REPORTED_ORDERS = (1, 3)
#: On a fine mesh two modal bases agree when every 1x amplitude (complex, per sensor and
#: direction) differs by at most this, relative to the largest amplitude at its speed: 100x
#: below the harness's amplitude tolerance against the multibody model (1 %).
FORCED_REDUCTION_RTOL = 1e-4


@dataclass(frozen=True)
class ForcedReduction:
    """How a fine mesh's forced response was reduced (:mod:`linear_models.mesh_policy`).

    Attributes
    ----------
    modes_per_plane, check_modes_per_plane : the basis solved on and the next one it was
        checked on (0: the basis is complete, the projection is exact).
    full_n_dof, reduced_n_dof : DOF of the mesh and of the reduced system.
    amplitude_rel_error : per speed, max over sensors and directions of |A_next - A| /
        max |A| at that speed (NaN at unstable speeds).
    rtol : the tolerance the two bases had to meet.
    converged : every stable speed within ``rtol`` and both bases agree on which are unstable.
    """

    modes_per_plane: int
    check_modes_per_plane: int
    full_n_dof: int
    reduced_n_dof: int
    amplitude_rel_error: tuple[float, ...]
    rtol: float
    converged: bool

    @property
    def max_amplitude_rel_error(self) -> float:
        v = [e for e in self.amplitude_rel_error if np.isfinite(e)]
        return float(max(v)) if v else 0.0

    def to_dict(self) -> dict:
        return {"modes_per_plane": int(self.modes_per_plane), "check_modes_per_plane": int(self.check_modes_per_plane),
                "full_n_dof": int(self.full_n_dof), "reduced_n_dof": int(self.reduced_n_dof),
                "amplitude_rel_error": [float(e) if np.isfinite(e) else None for e in self.amplitude_rel_error],
                "max_amplitude_rel_error": self.max_amplitude_rel_error, "rtol": float(self.rtol),
                "converged": bool(self.converged)}


class ForcedResponseError(ValueError):
    """Invalid input to the forced response (speeds, sensors, forcing vector)."""


@dataclass(frozen=True)
class HarmonicResponse:
    """Steady response y(t) = Re sum_l Y_l e^{i (w + l Omega) t} to Re(F e^{i w t}).

    Attributes
    ----------
    forcing_frequency_rad_s : w, rad/s.
    parameter_frequency_rad_s : Omega, rad/s.
    frequencies_rad_s : (2L+1,) w + l Omega, l = -L..L.
    coefficients : (2L+1, n) complex Y_l (NaN if unstable).
    max_real_exponent : largest Re rho of the free system (Hill), 1/s.
    unstable : True when no steady state exists.
    """

    forcing_frequency_rad_s: float
    parameter_frequency_rad_s: float
    frequencies_rad_s: np.ndarray
    coefficients: np.ndarray
    max_real_exponent: float
    unstable: bool

    @property
    def harmonics(self) -> int:
        return (self.coefficients.shape[0] - 1) // 2

    def component(self, l: int) -> np.ndarray:
        """Y_l (zero outside the truncation)."""
        L = self.harmonics
        if abs(l) > L:
            return np.zeros(self.coefficients.shape[1], dtype=complex)
        return self.coefficients[l + L]

    def at(self, t) -> np.ndarray:
        """y(t), shape ``t.shape + (n,)``."""
        t = np.asarray(t, dtype=float)
        e = np.exp(1j * t[..., None] * self.frequencies_rad_s)
        return np.real(e @ self.coefficients)

    def to_dict(self) -> dict:
        c = self.coefficients
        return {
            "forcing_frequency_rad_s": self.forcing_frequency_rad_s,
            "parameter_frequency_rad_s": self.parameter_frequency_rad_s,
            "frequencies_rad_s": self.frequencies_rad_s.tolist(),
            "coefficients": None if self.unstable else np.stack([c.real, c.imag], axis=-1).tolist(),
            "max_real_exponent": self.max_real_exponent,
            "unstable": self.unstable,
        }


def _max_real_exponent(system: PeriodicSystem, method: str) -> float:
    try:
        m = get_method(method)
    except MethodError as exc:
        raise ForcedResponseError(f"stability_method: {exc}") from exc
    # Hill at the balance's own truncation; Floquet ignores it
    return float(m.solve(system, harmonics=DEFAULT_HARMONICS).max_real_exponent)


def harmonic_response(system: PeriodicSystem, forcing_frequency_rad_s: float, force, *,
                      harmonics: int = DEFAULT_HARMONICS, stability_method: str = "floquet",
                      max_real_exponent: float | None = None) -> HarmonicResponse:
    """Steady periodic response of ``system`` to the real force Re(F e^{i w t}).

    Parameters
    ----------
    system : the periodic system (parameter frequency Omega).
    forcing_frequency_rad_s : w, rad/s (any real value; w = Omega/2 for the rotor's 1x).
    force : (n,) complex amplitude F.
    harmonics : L, harmonics each side in the balance.
    stability_method : a name of :data:`linear_models.methods.METHODS` for the stability
        check, ``"floquet"`` (default) or ``"hill"`` (at L = ``DEFAULT_HARMONICS``). Floquet
        because Hill's selection warns of large edge weights on anisotropic tubes even at
        L = 4 (measured at 300-2500 rpm, stiffness_factor_z = 1.3) while Floquet costs ~20 ms
        per speed (under contention), less than Hill at L = 8.
    max_real_exponent : the free system's max Re rho if already known (skips the check).

    Returns
    -------
    HarmonicResponse : NaN coefficients and ``unstable=True`` when max Re rho exceeds
        the stability map's threshold.
    """
    w = float(forcing_frequency_rad_s)
    if not np.isfinite(w):
        raise ForcedResponseError(f"forcing_frequency_rad_s = {forcing_frequency_rad_s!r}: must be finite")
    f = np.asarray(force, dtype=complex)
    n = system.n_dof
    if f.shape != (n,):
        raise ForcedResponseError(f"force: shape {f.shape} does not match n_dof = {n}")
    mre = _max_real_exponent(system, stability_method) if max_real_exponent is None else float(max_real_exponent)
    L = int(harmonics)
    om = system.parameter_frequency
    freqs = w + om * np.arange(-L, L + 1)
    unstable = classify(mre, system.period_s).is_unstable
    if unstable:
        coeffs = np.full((2 * L + 1, n), np.nan + 0j)
    else:
        hm = hill_matrices(system, L)
        rhs = np.zeros(hm.a1_hat.shape[0], dtype=complex)
        rhs[L * 2 * n: L * 2 * n + n] = f  # block l = 0, first (force) half
        u = np.linalg.solve(1j * w * hm.a1_hat + hm.a0_hat, rhs)
        coeffs = u.reshape(2 * L + 1, 2 * n)[:, :n]
    return HarmonicResponse(w, om, freqs, coeffs, mre, unstable)


def order_amplitude(resp: HarmonicResponse, order: int) -> np.ndarray:
    """Complex amplitude A (per DOF) of the real component Re(A e^{i order w t}), order odd >= 1.

    Valid for the shifted set w = Omega/2: A_{2m+1} = Y_m + conj(Y_{-m-1}).
    """
    if order < 1 or order % 2 == 0:
        raise ForcedResponseError(f"order = {order!r}: must be odd >= 1 (w = Omega/2 excites odd orders only)")
    m = (order - 1) // 2
    return resp.component(m) + np.conj(resp.component(-m - 1))


def sensor_matrix(dofs: DofMap, positions_m: Sequence[float]) -> np.ndarray:
    """(n_sensors, 2, n_dof) map from the free DOF vector to (v, w) at each position.

    Positions outside the meshed tube raise :class:`ForcedResponseError`; a sleeve
    displacement (fixed) contributes zero.
    """
    xs = np.asarray(dofs.node_x_m)
    out = np.zeros((len(positions_m), 2, dofs.n_dof))
    for s, x in enumerate(positions_m):
        if not xs[0] <= x <= xs[-1]:
            raise ForcedResponseError(f"sensor position {x!r} m: outside the tube [{xs[0]}, {xs[-1]}] m")
        e = int(min(np.searchsorted(xs, x, side="right") - 1, xs.size - 2))
        le = xs[e + 1] - xs[e]
        nvec = hermite_shape_functions((x - xs[e]) / le, le)[0]
        for p in range(2):
            for a, (node, kind) in enumerate(((e, 0), (e, 1), (e + 1, 0), (e + 1, 1))):
                i = dofs.index(p, node, kind)
                if i >= 0:
                    out[s, p, i] += nvec[a]
    return out


@dataclass(frozen=True)
class UnbalanceResponse:
    """1x unbalance response of the glider at the sensor stations versus speed.

    The displacement in direction d (0 horizontal v, 1 vertical w) at sensor s is
    q(t) = A cos(omega t + phase) + (3x, ...) with t = 0 where the rotor angle is psi0
    and the unbalance points at psi0 + unbalance angle from +y.

    Attributes
    ----------
    speeds_rpm : (m,) speeds.
    sensors : ``({"name", "x_m"}, ...)``, the order of the first array axis.
    directions : ``("horizontal", "vertical")``, the order of the second axis.
    unbalance_kg_m : U, kg m.
    amplitude_m : (s, 2, m) 1x amplitudes |A|, m; NaN at unstable speeds.
    phase_deg : (s, 2, m) arg A, deg, in (-180, 180]; NaN at unstable speeds.
    complex_amplitude_m : (s, 2, m) A (complex), NaN at unstable speeds.
    order3_amplitude_m : (s, 2, m) 3x amplitudes (from the parametric coupling), m.
    unstable : (m,) no steady state there.
    max_real_exponent : (m,) Hill max Re rho, 1/s.
    harmonics : L used.
    reduction : how a fine mesh was reduced, with its error (None: the full mesh was solved).
    """

    speeds_rpm: np.ndarray
    sensors: tuple
    directions: tuple
    unbalance_kg_m: float
    amplitude_m: np.ndarray
    phase_deg: np.ndarray
    complex_amplitude_m: np.ndarray
    order3_amplitude_m: np.ndarray
    unstable: np.ndarray
    max_real_exponent: np.ndarray
    harmonics: int = field(default=DEFAULT_HARMONICS)
    reduction: ForcedReduction | None = None

    def to_dict(self) -> dict:
        """Plain floats and lists; NaN (unstable speeds) stays NaN -- the JSON writers turn it
        into null (:func:`comparisons.results.jsonio.finite_json`, the one place that does).
        A fine mesh adds ``fine_mesh_reduction`` (:meth:`ForcedReduction.to_dict`)."""
        out = {
            "speeds_rpm": self.speeds_rpm.tolist(),
            "sensors": list(self.sensors),
            "directions": list(self.directions),
            "unbalance_kg_m": self.unbalance_kg_m,
            "amplitude_m": self.amplitude_m.tolist(),
            "phase_deg": self.phase_deg.tolist(),
            "order3_amplitude_m": self.order3_amplitude_m.tolist(),
            "unstable": [bool(u) for u in self.unstable],
            "max_real_exponent": self.max_real_exponent.tolist(),
            "harmonics": self.harmonics,
        }
        if self.reduction is not None:
            out["fine_mesh_reduction"] = self.reduction.to_dict()
        return out


def unbalance_response(desc: Description, speeds_rpm: Sequence[float], *, unbalance_kg_m: float | None = None,
                       sensors: Sequence[dict] | None = None, rotor_angle_rad: float = 0.0,
                       unbalance_angle_rad: float = 0.0,
                       harmonics: int = DEFAULT_HARMONICS) -> UnbalanceResponse:
    """Steady 1x (and 3x) unbalance response at the sensor stations versus speed.

    Parameters
    ----------
    desc : physical description.
    speeds_rpm : speeds, rpm (each >= :data:`linear_models.rotor.MIN_SPEED_RPM`).
    unbalance_kg_m : U = m e, kg m; default ``desc.rig.unbalance_kg_m``.
    sensors : ``[{"name", "x_m"}, ...]``; default ``desc.rig.sensors``.
    rotor_angle_rad : blade angle psi0 at t = 0 (dM(t) phase), rad.
    unbalance_angle_rad : angle of the unbalance from the blade axis, rad.
    harmonics : L of the balance.

    On a fine mesh (:func:`linear_models.mesh_policy.is_fine`) the balance is solved on the
    Craig-Bampton bases of :func:`linear_models.mesh_policy.basis_ladder` (force projected,
    sensors read through the basis), each basis checked on the next one, until every 1x
    amplitude agrees to :data:`FORCED_REDUCTION_RTOL` (at most
    :data:`linear_models.mesh_policy.MAX_MODES_PER_PLANE` modes per plane); ``reduction``
    holds the basis and the error.
    """
    sp = np.atleast_1d(np.asarray(speeds_rpm, dtype=float))
    if sp.ndim != 1 or sp.size == 0 or not np.all(np.isfinite(sp)):
        raise ForcedResponseError(f"speeds_rpm = {speeds_rpm!r}: expected a non-empty list of finite speeds")
    u = desc.rig.unbalance_kg_m if unbalance_kg_m is None else float(unbalance_kg_m)
    if not np.isfinite(u) or u < 0:
        raise ForcedResponseError(f"unbalance_kg_m = {unbalance_kg_m!r}: must be >= 0 (kg m)")
    sens = tuple(desc.rig.sensors if sensors is None else ({"name": str(s["name"]), "x_m": float(s["x_m"])}
                                                           for s in sensors))
    from .mesh_policy import is_fine

    st = structure_matrices(desc)
    smat = sensor_matrix(st.dofs, [s["x_m"] for s in sens])
    args = (desc, sp, st, smat, u, rotor_angle_rad, unbalance_angle_rad, int(harmonics))
    reduction = None
    if is_fine(desc):
        amp, unst, mre, reduction = _reduced_responses(*args)
    else:
        amp, unst, mre = _responses(*args, None)
    a1 = amp[1]
    return UnbalanceResponse(
        speeds_rpm=sp, sensors=sens, directions=PLANES, unbalance_kg_m=u,
        amplitude_m=np.abs(a1), phase_deg=np.degrees(np.angle(a1)), complex_amplitude_m=a1,
        order3_amplitude_m=np.abs(amp[3]), unstable=unst, max_real_exponent=mre, harmonics=int(harmonics),
        reduction=reduction,
    )


def _responses(desc, sp, st, smat, u, rotor_angle_rad, unbalance_angle_rad, harmonics, builder, known_mre=None):
    """Complex order amplitudes at the sensors, unstable flags and max Re rho per speed.

    ``builder`` : a :class:`~linear_models.mesh_policy.ModalBuilder` to solve on its basis
    (force Phi^T f, sensors S Phi), or None for the full mesh. ``known_mre`` : max Re rho per
    speed if already known (the stability check is then skipped).
    """
    ns = len(smat)
    amp = {o: np.full((ns, 2, sp.size), np.nan + 0j) for o in REPORTED_ORDERS}
    unst = np.zeros(sp.size, dtype=bool)
    mre = np.zeros(sp.size)
    phi = None if builder is None else builder.basis
    sens = smat if phi is None else smat @ phi
    for k, rpm in enumerate(sp):
        if phi is None:
            system = glider_system(desc, rpm, rotor_angle_rad=rotor_angle_rad, structure=st)
        else:
            system = builder(desc, rpm, structure=st, rotor_angle_rad=rotor_angle_rad)
        om = speed_rad_s(rpm)
        f = unbalance_force(st.mass.shape[0], st.dofs.tip_displacements, u, om, rotor_angle_rad + unbalance_angle_rad,
                            tip_slopes=st.dofs.tip_slopes, offset_m=desc.rotor.offset_m)
        r = harmonic_response(system, om, f if phi is None else phi.T @ f, harmonics=harmonics,
                              max_real_exponent=None if known_mre is None else float(known_mre[k]))
        unst[k], mre[k] = r.unstable, r.max_real_exponent
        if not r.unstable:
            for o in REPORTED_ORDERS:
                amp[o][:, :, k] = sens @ order_amplitude(r, o)
    return amp, unst, mre


def _reduced_responses(desc, sp, st, smat, u, rotor_angle_rad, unbalance_angle_rad, harmonics):
    """:func:`_responses` on a modal basis, checked on the next one (see :func:`unbalance_response`).

    The check solves the balance on the next basis with the stability found on this one
    (the Floquet check of a larger basis costs the most: its step is set by the basis's
    highest mode), so it compares amplitudes only; an amplitude that a stability boundary
    near the speed makes sensitive to the basis shows as a large difference.
    """
    from .mesh_policy import MAX_MODES_PER_PLANE, basis_ladder, modal_builder

    full = basis_ladder(desc, structure=st)
    ladder = [m for m in full if m <= MAX_MODES_PER_PLANE] or [full[0]]
    rest = (desc, sp, st, smat, u, rotor_angle_rad, unbalance_angle_rad, harmonics)
    for i, m in enumerate(ladder):
        b = modal_builder(desc, m, st)
        amp, unst, mre = _responses(*rest, b)
        red_n = int(b.basis.shape[1])
        if m == full[-1]:  # complete basis: the projection is exact
            zero = tuple(float("nan") if x else 0.0 for x in unst)
            return amp, unst, mre, ForcedReduction(m, 0, b.full_n_dof, red_n, zero, FORCED_REDUCTION_RTOL, True)
        nxt = ladder[i + 1] if i + 1 < len(ladder) else full[full.index(m) + 1]
        check, _, _ = _responses(*rest, modal_builder(desc, nxt, st), known_mre=mre)
        a, c = amp[1], check[1]
        scale = np.max(np.abs(a), axis=(0, 1))
        err = np.where(unst, np.nan, np.max(np.abs(a - c), axis=(0, 1)) / np.where(scale > 0, scale, 1.0))
        ok = bool(np.all(np.nan_to_num(err, nan=0.0) <= FORCED_REDUCTION_RTOL))
        if ok or i + 1 == len(ladder):
            return amp, unst, mre, ForcedReduction(m, nxt, b.full_n_dof, red_n, tuple(float(e) for e in err),
                                                   FORCED_REDUCTION_RTOL, ok)
    raise RuntimeError("the basis ladder is empty")  # basis_ladder returns at least one basis
