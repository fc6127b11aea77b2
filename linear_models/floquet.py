"""Floquet multipliers of a :class:`~linear_models.periodic.PeriodicSystem` by a batched Magnus integrator.

The monodromy matrix Phi(T) of x' = A(t) x, x = [y, y'], A(t) the first-order state
matrix of ``M(t) y'' + C(t) y' + K(t) y = 0`` (see
:meth:`PeriodicSystem.state_matrix_at`), is the product of N step propagators

    Phi(T) ~ exp(Omega_N) ... exp(Omega_1),

Omega_j the sixth-order Magnus approximation with three Gauss-Legendre nodes
(Blanes, Casas & Ros, BIT 40 (2000) 434; Blanes, Casas, Oteo & Ros, Phys. Rep. 470
(2009) 151, eq. (253)):

    a1 = h A2,  a2 = sqrt(15) h / 3 (A3 - A1),  a3 = 10 h / 3 (A3 - 2 A2 + A1),
    C1 = [a1, a2],  C2 = -[a1, 2 a3 + C1] / 60,
    Omega = a1 + a3 / 12 + [-20 a1 - a3 + C1, a2 + C2] / 240.

The method is exact for constant A, time-symmetric (its global error has an
expansion in even powers h^6, h^8, ...) and needs no step-size restriction from
stability, only from accuracy: the error grows with h * rho(A) (rho the spectral
radius, i.e. the highest natural frequency) because the time-varying part of A
does not commute with its stiff constant part.

Accuracy control
----------------
Each system is integrated with three step counts N_a < N_b < N_c (ratio 2). Two
Richardson steps remove the h^6 term,

    R_ab = (N_b^6 Phi_b - N_a^6 Phi_a) / (N_b^6 - N_a^6),   same for R_bc,

and the returned monodromy is R_bc (error O(h^8)). Its error is estimated from the
h^8 term, ``(R_ab - R_bc) g(b, c) / (g(a, b) - g(b, c))`` (= (R_ab - R_bc)/255 for
ratio 2); ``error_estimate`` is that estimate for the multipliers (eigenvalues
matched by minimal assignment). If it exceeds ``tol`` a finer level is added and the
estimate is redone with the three finest levels. A monodromy that has converged
(matrix estimate << tol) while its multipliers still move is an ill-conditioned
(defective, e.g. a Jordan block on a transition curve) eigenvalue problem: refining
does not help, the result is returned with its (honest, larger) estimate.

Vectorisation
-------------
:func:`floquet_many` works on many systems of equal ``n_dof`` (any periods). All
systems use a step count per *own* period, so the Gauss nodes are the same
dimensionless times tau = t / T for all systems of a level; there the Fourier
factors e^{i k Omega t} = e^{2 pi i k tau} are shared, M(t)^{-1} is computed once per
distinct mass coefficient set, and Magnus, exponential (Taylor, Paterson-Stockmeyer,
scaling and squaring) and the step products (binary tree) are batched numpy matmuls
over (systems x steps). The state is diagonally balanced
(:func:`scipy.linalg.matrix_balance` of the mean state matrix) so that matrix norms
reflect frequencies, not units. Nothing is parallelised or pinned here: the caller
may run chunks of systems in processes.

Conventions
-----------
Multipliers mu are the eigenvalues of Phi(T) for the first-order state x = [y, y'];
exponents lambda = log(mu) / T (principal branch, 1/s; Im lambda only modulo
Omega = 2 pi / T).

>>> import numpy as np
>>> from linear_models.periodic import PeriodicSystem
>>> s = PeriodicSystem(2.0, {0: np.eye(1)}, {}, {0: [[4.0]]})   # y'' + 4 y = 0, T = pi
>>> r = floquet(s)
>>> bool(np.allclose(r.multipliers, [1.0, 1.0], atol=1e-10)), r.stability.value
(True, 'marginal')
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from physical_description.results import complex_pairs

from .periodic import PeriodicSystem, check_batch
from .stability import MARGINAL_TOL, Stability, classify

__all__ = [
    "FloquetError",
    "FloquetAccuracyWarning",
    "FloquetOverflowError",
    "FloquetResult",
    "floquet",
    "floquet_many",
    "magnus_monodromy",
]


class FloquetError(ValueError):
    """Bad input to the Floquet analysis (empty batch, mixed n_dof, not a PeriodicSystem, bad option)."""


class FloquetOverflowError(np.linalg.LinAlgError):
    """The monodromy is not finite: the system grows past the float range within one period.

    A numerical outcome of the system, not bad input (e.g. a mutated rotor whose tilt inertia
    changes sign, exponents ~1e3 1/s: e^(1e3 T_P) overflows); callers that judge many models
    record it for that model. A ``LinAlgError``, as numpy's eigenvalue routines raise for a
    non-finite matrix, so the map's per-point handling records it as before.
    """


class FloquetAccuracyWarning(RuntimeWarning):
    """The requested multiplier accuracy was not reached within the step budget."""


# Gauss-Legendre nodes (3 points) on [0, 1].
_GL3 = np.array([0.5 - np.sqrt(15.0) / 10.0, 0.5, 0.5 + np.sqrt(15.0) / 10.0])
# Order of the Magnus integrator and of the first Richardson-corrected result.
_ORDER = 6
# Coarsest level: steps per period >= kappa / _COARSE_H_RHO with kappa = rho(A) * T, so
# that h * rho(A) <= 2.5 < pi on every level (the Magnus series converges and all
# three levels are in the asymptotic range; measured on the glider at 300..2500 rpm).
_COARSE_H_RHO = 2.5
# Fewest steps per period on the coarsest level (resolves the parametric excitation,
# hOmega <= 2 pi / 8, for systems whose structure is not stiff, e.g. Mathieu).
_MIN_COARSE_STEPS = 8
# Refinement stops when the monodromy (balanced max-abs) estimate is below this fraction
# of tol while the multipliers still miss tol: an ill-conditioned eigenvalue problem.
_MATRIX_CONVERGED_FRACTION = 1e-2
# Default cap on the finest number of steps per period.
_DEFAULT_MAX_STEPS = 1 << 16
# A mode whose averaged exponent lies this far (times the period) below the leading one is
# "dead" over a period: exp(-36.04) = 2.2e-16 is double round-off, so the monodromy holds
# none of its multiplier. It sets no accuracy step; see _MAX_DECAY_PER_STEP.
_DEAD_DECAY_PER_PERIOD = 36.04
# Multipliers below this fraction of the largest are taken from the factored product of
# the finest level's step propagators (periodic Schur deflation, _factored_log_multipliers)
# instead of the eigenvalues of the monodromy, which carry an absolute round-off of
# ~1e-16 |mu_max| cond: at 1e-6 |mu_max| that is already 1e-10 relative.
_FACTORED_BELOW = 1e-6
# On the finest level, one step lets a dead mode decay by at most exp(-15) against the
# leading ones, so every factor of the product keeps it at >= 3e-7 of its norm: a
# relative round-off of ~1e-16 * 3.3e6 = 3e-10 per factor in the dead multiplier.
_MAX_DECAY_PER_STEP = 15.0
# Taylor degree and the 1-norm up to which it is accurate to double precision:
# theta^(m+1) / (m+1)! <= 1e-16 for m = 16 gives theta = 0.82.
_TAYLOR_DEGREE = 16
_TAYLOR_THETA = 0.82
_TAYLOR_COEF = 1.0 / np.cumprod(np.r_[1.0, np.arange(1.0, _TAYLOR_DEGREE + 1)])  # 1/k!
_TAYLOR_BLOCKS = np.array([[_TAYLOR_COEF[4 * j + i] for i in (1, 2, 3)] for j in range(4)])
# Work arrays hold about this many (20 x 20)-equivalents: small enough for L2 cache.
_WORK_MATRICES_20 = 128
# Multipliers sort by modulus rounded to this many decimals, then by -Im (stable order
# of conjugate pairs whose moduli differ by round-off).
_SORT_DECIMALS = 10


@dataclass(frozen=True)
class FloquetResult:
    """Floquet multipliers and exponents of one periodic system.

    Attributes
    ----------
    multipliers : complex (2n,), eigenvalues of the monodromy, descending modulus.
    exponents : complex (2n,), log(mu) / T, 1/s, principal branch (Im modulo Omega).
    max_real_exponent : max Re(exponents), 1/s (> 0: unstable).
    max_multiplier_modulus : max |mu|.
    monodromy : (2n, 2n) real, Phi(T) for x = [y, y'] (Richardson-corrected).
    period_s : T, s.
    steps : steps per period of the finest level used.
    error_estimate : estimated max abs error of the multipliers.
    stability : :func:`linear_models.stability.classify` of (max_real_exponent, period_s),
        i.e. ln max|mu| against ``MARGINAL_TOL``.
    """

    multipliers: np.ndarray
    exponents: np.ndarray
    max_real_exponent: float
    max_multiplier_modulus: float
    monodromy: np.ndarray
    period_s: float
    steps: int
    error_estimate: float
    stability: Stability

    def to_dict(self, *, include_monodromy: bool = False) -> dict:
        """JSON-able form; complex numbers as [re, im] (:func:`physical_description.results.complex_pairs`)."""
        out = {
            "multipliers": complex_pairs(self.multipliers),
            "exponents_1_s": complex_pairs(self.exponents),
            "max_real_exponent_1_s": float(self.max_real_exponent),
            "max_multiplier_modulus": float(self.max_multiplier_modulus),
            "period_s": float(self.period_s),
            "steps": int(self.steps),
            "error_estimate": float(self.error_estimate),
            "stability": self.stability.value,
            "marginal_tol": MARGINAL_TOL,
        }
        if include_monodromy:
            out["monodromy"] = self.monodromy.tolist()
        return out


# --------------------------------------------------------------------------------------
# batched linear algebra
# --------------------------------------------------------------------------------------
def _expm_taylor(x: np.ndarray) -> np.ndarray:
    """exp of a stack of real square matrices: Taylor degree 16 (Paterson-Stockmeyer), scaling and squaring.

    One squaring count for the whole stack (the largest needed): over-scaling costs a
    little round-off, never truncation error. ``x`` is overwritten.
    """
    nrm = float(np.max(np.sum(np.abs(x), axis=-2))) if x.size else 0.0  # max 1-norm
    s = 0 if nrm <= _TAYLOR_THETA else int(np.ceil(np.log2(nrm / _TAYLOR_THETA)))
    if s:
        x *= 0.5**s
    m = x.shape[-1]
    x2 = x @ x
    x3 = x2 @ x
    x4 = x2 @ x2
    # blocks B_j = c_{4j} I + c_{4j+1} X + c_{4j+2} X^2 + c_{4j+3} X^3, j = 0..3, by one gemm
    pw = np.stack([x, x2, x3]).reshape(3, -1)
    blocks = (_TAYLOR_BLOCKS @ pw).reshape((4,) + x.shape)
    diag = np.arange(m)
    blocks[..., diag, diag] += _TAYLOR_COEF[0:16:4].reshape((4,) + (1,) * (x.ndim - 2) + (1,))
    p = blocks[3] + _TAYLOR_COEF[16] * x4
    tmp = np.empty_like(p)
    for j in (2, 1, 0):
        np.matmul(x4, p, out=tmp)
        np.add(tmp, blocks[j], out=p)
    for _ in range(s):
        np.matmul(p, p, out=tmp)
        p, tmp = tmp, p
    return p


def _tree_product(e: np.ndarray) -> np.ndarray:
    """E[..., m-1, :, :] @ ... @ E[..., 0, :, :] by pairwise products along axis -3."""
    while e.shape[-3] > 1:
        m = e.shape[-3]
        half = m // 2
        prod = e[..., 1 : 2 * half : 2, :, :] @ e[..., 0 : 2 * half : 2, :, :]
        if m % 2:
            prod = np.concatenate([prod, e[..., m - 1 :, :, :]], axis=-3)
        e = prod
    return e[..., 0, :, :]


def _comm(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = a @ b
    out -= b @ a
    return out


# --------------------------------------------------------------------------------------
# batched evaluation of the state matrix at dimensionless times
# --------------------------------------------------------------------------------------
class _Batch:
    """Fourier data of systems of equal n_dof, stacked, with balancing and shared mass inverses."""

    def __init__(self, systems: Sequence[PeriodicSystem]):
        self.systems = list(systems)
        n = systems[0].n_dof
        self.n = n
        self.periods = np.array([s.period_s for s in systems])
        kmax = max(s.max_harmonic for s in systems)
        self.kmax = kmax
        b = len(systems)

        def stack(which):
            out = np.zeros((b, kmax + 1, n, n), dtype=complex)
            for i, s in enumerate(systems):
                for k, v in getattr(s, which).items():
                    out[i, k] = v
            return out

        self.mass = stack("mass")
        self.damping = stack("damping")
        self.stiffness = stack("stiffness")
        # systems sharing their mass coefficients share M(tau)^-1
        keys = [self.mass[i].tobytes() for i in range(b)]
        uniq: dict[bytes, int] = {}
        self.mass_group = np.array([uniq.setdefault(k, len(uniq)) for k in keys])
        self.mass_first = np.array([keys.index(k) for k in uniq])
        # diagonal balancing from the mean state matrix; kappa = rho * T
        a_mean = self.state_matrices(np.linspace(0.0, 1.0, 2 * kmax + 3, endpoint=False)).mean(axis=1)
        self.scale = np.empty((b, 2 * n))
        self.kappa = np.empty(b)
        self.dead_decay = np.zeros(b)
        from scipy import linalg  # lazily: ~0.25 s of a process start, which a Hill map's workers need not pay

        for i in range(b):
            bal, (sc, _) = linalg.matrix_balance(a_mean[i], permute=False, separate=True)
            self.scale[i] = sc
            lam = np.linalg.eigvals(bal) * self.periods[i]
            # modes that decay below round-off against the slowest one within a period are dead for
            # the monodromy: they set no accuracy step (their exponents come from the factored product)
            gap = float(np.max(lam.real)) - lam.real
            dead = gap > _DEAD_DECAY_PER_PERIOD
            self.kappa[i] = float(np.max(np.abs(lam[~dead])))
            self.dead_decay[i] = float(np.max(gap[dead])) if np.any(dead) else 0.0
        self.bal_factor = self.scale[:, None, :] / self.scale[:, :, None]  # B = D^-1 A D

    def _fourier(self, coef: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Real X(tau) for coef (b, K+1, n, n) at tau (J,) -> (b, J, n, n)."""
        k = np.arange(self.kmax + 1)
        ph = 2.0 * np.pi * np.outer(k, tau)  # (K+1, J)
        w = np.where(k == 0, 1.0, 2.0)[:, None]
        cr, ci = w * np.cos(ph), w * np.sin(ph)
        out = np.einsum("bkij,kt->btij", coef.real, cr) - np.einsum("bkij,kt->btij", coef.imag, ci)
        return out

    def state_matrices(self, tau: np.ndarray, idx: np.ndarray | None = None, balanced: bool = False,
                       factor: np.ndarray | None = None) -> np.ndarray:
        """A(t = tau T_b) for systems ``idx`` (default all), shape (b, J, 2n, 2n).

        ``balanced``: D^-1 A D (see ``scale``); ``factor`` (b,): multiply system b by it.
        """
        if idx is None:
            idx = np.arange(len(self.systems))
        n = self.n
        groups = self.mass_group[idx]
        ug, inv_idx = np.unique(groups, return_inverse=True)
        m_u = self._fourier(self.mass[self.mass_first[ug]], tau)
        minv = np.linalg.inv(m_u)[inv_idx]  # (b, J, n, n)
        kc = np.concatenate(
            [self._fourier(self.stiffness[idx], tau), self._fourier(self.damping[idx], tau)], axis=-1
        )
        a = np.zeros((len(idx), len(tau), 2 * n, 2 * n))
        a[..., :n, n:] = np.eye(n)
        a[..., n:, :] = -(minv @ kc)
        if balanced or factor is not None:
            f = self.bal_factor[idx] if balanced else np.ones((len(idx), 2 * n, 2 * n))
            if factor is not None:
                f = f * np.asarray(factor, dtype=float)[:, None, None]
            a *= f[:, None]
        return a


def _step_exponentials(batch: _Batch, sel: np.ndarray, steps: int, js: np.ndarray) -> np.ndarray:
    """Balanced one-step propagators exp(Omega_j), shape (len(sel), len(js), 2n, 2n), of steps ``js`` of ``steps``."""
    n2 = 2 * batch.n
    k2, k3 = np.sqrt(15.0) / 3.0, 10.0 / 3.0
    h = batch.periods[sel] / steps
    # node-major order: tau[q, j]
    tau = ((js[None, :] + _GL3[:, None]) / steps).ravel()
    a = batch.state_matrices(tau, sel, balanced=True, factor=h).reshape(len(sel), 3, len(js), n2, n2)
    a = np.moveaxis(a, 1, 0)  # (3, b, nb, n2, n2) views
    aa, a1, ac = a[0], a[1], a[2]
    a2 = ac - aa
    a2 *= k2
    a3 = ac + aa
    a3 -= 2.0 * a1
    a3 *= k3
    c1 = _comm(a1, a2)
    u = a3 * 2.0
    u += c1
    c2 = _comm(a1, u)
    c2 *= -1.0 / 60.0
    c2 += a2  # w = a2 + C2
    v = a1 * -20.0
    v -= a3
    v += c1
    om = _comm(v, c2)
    om *= 1.0 / 240.0
    om += a1
    a3 *= 1.0 / 12.0
    om += a3
    return _expm_taylor(om)


def _work_matrices(n2: int) -> int:
    return max(1, int(_WORK_MATRICES_20 * (20.0 / n2) ** 2))


def _magnus_level(batch: _Batch, idx: np.ndarray, steps: int) -> np.ndarray:
    """Balanced monodromy (b, 2n, 2n) of systems ``idx`` with ``steps`` Magnus-6 steps per period."""
    n2 = 2 * batch.n
    b = len(idx)
    work = _work_matrices(n2)
    out = np.empty((b, n2, n2))
    chunk = max(1, min(b, work))
    for c0 in range(0, b, chunk):
        sel = idx[c0 : c0 + chunk]
        nb = max(1, work // len(sel))  # steps per block
        phi = np.broadcast_to(np.eye(n2), (len(sel), n2, n2)).copy()
        for j0 in range(0, steps, nb):
            js = np.arange(j0, min(steps, j0 + nb))
            phi = _tree_product(_step_exponentials(batch, sel, steps, js)) @ phi
        out[c0 : c0 + chunk] = phi
    return out


def magnus_monodromy(system: PeriodicSystem, steps_per_period: int) -> np.ndarray:
    """Plain (not Richardson-corrected) Magnus-6 monodromy with a fixed step count, (2n, 2n).

    For convergence studies; :func:`floquet` is the accurate, error-controlled entry point.
    """
    _check_systems([system])
    if int(steps_per_period) < 1:
        raise FloquetError(f"steps_per_period = {steps_per_period!r}: must be >= 1")
    batch = _Batch([system])
    phi = _magnus_level(batch, np.arange(1), int(steps_per_period))[0]
    return phi / batch.bal_factor[0]


# --------------------------------------------------------------------------------------
# accuracy control
# --------------------------------------------------------------------------------------
def _nice(x: float) -> int:
    """Smallest number >= x of the form m 2^k, m in {4, 5, 6, 7}."""
    x = max(4.0, float(x))
    k = int(np.floor(np.log2(x))) - 2
    while True:
        for m in (4, 5, 6, 7):
            v = m * (1 << k) if k >= 0 else m
            if v >= x:
                return int(v)
        k += 1


def _g(a: int, b: int) -> float:
    """h^8 coefficient of R_ab (up to the common factor -e8 T^8), see the module docstring."""
    a, b = float(a), float(b)
    return (b * b - a * a) / (a * a * b * b * (b**6 - a**6))


def _richardson(pa: np.ndarray, pb: np.ndarray, na: int, nb: int) -> np.ndarray:
    wa, wb = float(na) ** _ORDER, float(nb) ** _ORDER
    return (wb * pb - wa * pa) / (wb - wa)


def _match_error(mu: np.ndarray, nu: np.ndarray) -> float:
    """max |mu_i - nu_p(i)| over the assignment p minimising the total distance."""
    from scipy.optimize import linear_sum_assignment  # scipy.optimize: ~0.15 s of every start-up, needed rarely

    d = np.abs(mu[:, None] - nu[None, :])
    r, c = linear_sum_assignment(d)
    return float(np.max(d[r, c]))


def _sort_multipliers(mu: np.ndarray) -> np.ndarray:
    order = np.lexsort((-mu.imag, -np.round(np.abs(mu), _SORT_DECIMALS)))
    return mu[order]


def _check_systems(systems) -> list[PeriodicSystem]:
    return check_batch(systems, FloquetError, "floquet_many")


def floquet_many(
    systems: Sequence[PeriodicSystem],
    *,
    steps_per_period: int | None = None,
    tol: float = 1e-11,
    max_steps_per_period: int = _DEFAULT_MAX_STEPS,
) -> list[FloquetResult]:
    """Floquet analysis of many periodic systems of equal ``n_dof`` at once (vectorised).

    Parameters
    ----------
    systems : PeriodicSystem objects of equal n_dof (periods may differ).
    steps_per_period : fixed finest step count (levels ceil(N/4), ceil(N/2), N, no
        refinement); default None chooses it per system from ``tol``.
    tol : target max abs error of the multipliers.
    max_steps_per_period : cap of the adaptive refinement; if reached, a
        :class:`FloquetAccuracyWarning` is issued and the best result returned.

    Returns
    -------
    list of FloquetResult, in the order of ``systems``.

    Raises
    ------
    FloquetError
        Empty input, mixed n_dof, a non-PeriodicSystem, or bad options.
    """
    systems = _check_systems(systems)
    if not (isinstance(tol, (int, float, np.floating)) and np.isfinite(tol) and tol > 0):
        raise FloquetError(f"tol = {tol!r}: must be a finite number > 0")
    if steps_per_period is not None and (
        isinstance(steps_per_period, bool) or not isinstance(steps_per_period, (int, np.integer)) or steps_per_period < 4
    ):
        raise FloquetError(f"steps_per_period = {steps_per_period!r}: must be an integer >= 4 (or None)")
    batch = _Batch(systems)
    nsys = len(systems)

    # level sequences per system
    if steps_per_period is not None:
        nfin = int(steps_per_period)
        levels = [[int(np.ceil(nfin / 4)), int(np.ceil(nfin / 2)), nfin] for _ in range(nsys)]
    else:
        levels = []
        for kap, dead in zip(batch.kappa, batch.dead_decay):
            # finest level (4 n1 steps): a dead mode decays by at most _MAX_DECAY_PER_STEP per step
            n1 = _nice(max(_MIN_COARSE_STEPS, kap / _COARSE_H_RHO, dead / (4.0 * _MAX_DECAY_PER_STEP)))
            levels.append([n1, 2 * n1, 4 * n1])
    phis: list[dict[int, np.ndarray]] = [dict() for _ in range(nsys)]
    done = np.zeros(nsys, dtype=bool)
    final: list[tuple[np.ndarray, float, int] | None] = [None] * nsys

    while not np.all(done):
        # compute every missing (system, level)
        need: dict[int, list[int]] = {}
        for i in np.flatnonzero(~done):
            for lv in levels[i][-3:]:
                if lv not in phis[i]:
                    need.setdefault(lv, []).append(int(i))
        for lv, members in sorted(need.items()):
            res = _magnus_level(batch, np.array(members), lv)
            for i, p in zip(members, res):
                phis[i][lv] = p
        # Richardson + error estimate
        for i in np.flatnonzero(~done):
            na, nb, nc = levels[i][-3:]
            pa, pb, pc = phis[i][na], phis[i][nb], phis[i][nc]
            rab, rbc = _richardson(pa, pb, na, nb), _richardson(pb, pc, nb, nc)
            if not (np.all(np.isfinite(rab)) and np.all(np.isfinite(rbc))):
                raise FloquetOverflowError(f"system {int(i)}: monodromy not finite after {int(nc)} steps per "
                                           "period (the solution grows past the float range within one period)")
            fac = _g(nb, nc) / (_g(na, nb) - _g(nb, nc))
            mu_ab, mu_bc = np.linalg.eigvals(rab), np.linalg.eigvals(rbc)
            est_mu = fac * _match_error(mu_bc, mu_ab)
            est_mat = fac * float(np.max(np.abs(rab - rbc)))
            final[i] = (rbc, est_mu, nc)
            ok = est_mu <= tol or est_mat <= _MATRIX_CONVERGED_FRACTION * tol
            if ok or steps_per_period is not None:
                done[i] = True
                continue
            grow = (est_mu / (0.25 * tol)) ** (1.0 / (_ORDER + 2))
            nxt = _nice(nc * min(4.0, max(1.5, grow)))
            if nxt > max_steps_per_period:
                warnings.warn(
                    f"system {i}: multiplier error estimate {est_mu:.3g} > tol = {tol:.3g} with "
                    f"{nc} steps per period; cap max_steps_per_period = {max_steps_per_period} reached",
                    FloquetAccuracyWarning,
                    stacklevel=2,
                )
                done[i] = True
                continue
            levels[i].append(nxt)
            for lv in levels[i][:-3]:  # free memory of levels no longer used
                phis[i].pop(lv, None)

    out = []
    for i, s in enumerate(systems):
        rbc, est, nc = final[i]
        phi = rbc / batch.bal_factor[i]  # back to x = [y, y']: A = D B D^-1
        mu = np.linalg.eigvals(phi).astype(complex)
        log_mu = None
        mod = np.abs(mu)
        if batch.dead_decay[i] > 0 or np.min(mod) < _FACTORED_BELOW * np.max(mod):
            log_mu = _factored_log_multipliers(batch, i, nc, rbc)
        out.append(_result(phi, s.period_s, nc, est, mu, log_mu))
    return out


# --------------------------------------------------------------------------------------
# multipliers below round-off of the monodromy: periodic Schur deflation of the factors
# --------------------------------------------------------------------------------------
def _scaled_product(factors: Sequence[np.ndarray]) -> tuple[np.ndarray, float]:
    """(P, s) with F_last ... F_1 = e^s P and max |P| = 1 (no under- or overflow)."""
    p = np.eye(factors[0].shape[0], dtype=complex)
    s = 0.0
    for f in factors:
        p = f @ p
        nrm = float(np.max(np.abs(p)))
        p /= nrm
        s += np.log(nrm)
    return p, s


def _deflate(factors: Sequence[np.ndarray], z: np.ndarray, k: int) -> tuple[list[np.ndarray], float]:
    """Factors of the quotient map on the complement of span z[:, :k] (invariant for the product).

    One pass of the product QR, Q_j R_j = F_j Q_{j-1} with Q_0 = z: then
    z^H (F_N ... F_1) z = W R_N ... R_1 with W = z^H Q_N, and the small eigenvalues are
    those of the Schur complement (W22 - W21 W11^-1 W12) R22_N ... R22_1, in which the
    coupling blocks R12 (as large as the leading multipliers) cancel exactly; W21 is the
    non-invariance of z, so the error is second order in it. Every factor is returned
    divided by its largest entry (the returned log scale is the sum of the logs of those
    divisors). Consecutive R22 are merged while the merged diagonal (the product's, as both
    are triangular) spans at most exp(_MAX_DECAY_PER_STEP), which bounds the memory by the
    decay, not the step count.
    """
    q = z
    out: list[np.ndarray] = []
    scale = 0.0
    group, group_scale = None, 0.0

    def emit(x, x_scale):
        nonlocal scale
        nrm = float(np.max(np.abs(x)))
        out.append(x / nrm)
        scale += x_scale + np.log(nrm)

    for f in factors:
        q, r = np.linalg.qr(f @ q)
        r22 = r[k:, k:]
        if group is not None:
            merged = r22 @ group
            nrm = float(np.max(np.abs(merged)))
            merged /= nrm
            d = np.log(np.abs(np.diag(merged)))
            if np.max(d) - np.min(d) <= _MAX_DECAY_PER_STEP:
                group, group_scale = merged, group_scale + np.log(nrm)
                continue
            emit(group, group_scale)
        group, group_scale = r22, 0.0
    emit(group, group_scale)
    w = z.conj().T @ q
    emit(w[k:, k:] - w[k:, :k] @ np.linalg.solve(w[:k, :k], w[:k, k:]), 0.0)
    return out, scale


def _log_eigs_of_product(factors: Sequence[np.ndarray]) -> np.ndarray:
    """log of every eigenvalue of F_last ... F_1, however widely their moduli spread.

    The scaled product gives the eigenvalues within _FACTORED_BELOW of the largest to
    round-off; the rest are the eigenvalues of the quotient map on the complement of their
    invariant subspace (:func:`_deflate`), found the same way, until none is left.
    """
    from scipy import linalg

    p, s = _scaled_product(factors)
    lam = np.linalg.eigvals(p)
    thr = _FACTORED_BELOW * float(np.max(np.abs(lam)))
    t, z, k = linalg.schur(p, output="complex", sort=lambda x: abs(x) >= thr)
    big = np.log(np.diag(t)[:k]) + s
    if k == p.shape[0]:
        return big
    rest, scale = _deflate(factors, z, k)
    return np.concatenate([big, _log_eigs_of_product(rest) + scale])


def _factored_log_multipliers(batch: _Batch, i: int, steps: int, monodromy: np.ndarray) -> np.ndarray:
    """log of every multiplier of system ``i``: the leading ones from the (Richardson) monodromy,
    the ones it cannot hold from the finest level's ``steps`` step propagators in factored form.
    """
    from scipy import linalg

    n2 = 2 * batch.n
    mu = np.linalg.eigvals(monodromy)
    thr = _FACTORED_BELOW * float(np.max(np.abs(mu)))
    t, z, k = linalg.schur(monodromy.astype(complex), output="complex", sort=lambda x: abs(x) >= thr)
    big = np.log(np.diag(t)[:k])
    if k == n2:
        return big
    nb = _work_matrices(n2)
    factors = []
    for j0 in range(0, steps, nb):
        js = np.arange(j0, min(steps, j0 + nb))
        factors.extend(_step_exponentials(batch, np.array([i]), steps, js)[0].astype(complex))
    rest, scale = _deflate(factors, z, k)
    return np.concatenate([big, _log_eigs_of_product(rest) + scale])


def _result(phi: np.ndarray, period: float, steps: int, est: float, mu: np.ndarray,
            log_mu: np.ndarray | None = None) -> FloquetResult:
    if log_mu is None:
        mu = _sort_multipliers(mu)
        expo = np.log(mu) / period
    else:  # factored: sort on log|mu| (the smallest moduli underflow to 0)
        order = np.lexsort((-log_mu.imag, -np.round(log_mu.real, _SORT_DECIMALS)))
        log_mu = log_mu[order]
        expo = log_mu / period
        mu = np.exp(log_mu)
    mod = float(np.max(np.abs(mu)))
    max_re = float(np.max(expo.real))
    for a in (mu, expo, phi):
        a.setflags(write=False)
    return FloquetResult(
        multipliers=mu,
        exponents=expo,
        max_real_exponent=max_re,
        max_multiplier_modulus=mod,
        monodromy=phi,
        period_s=float(period),
        steps=int(steps),
        error_estimate=float(est),
        stability=classify(max_re, period),
    )


def floquet(
    system: PeriodicSystem,
    *,
    steps_per_period: int | None = None,
    tol: float = 1e-11,
    max_steps_per_period: int = _DEFAULT_MAX_STEPS,
) -> FloquetResult:
    """Floquet multipliers of one periodic system; see :func:`floquet_many` for the parameters."""
    if not isinstance(system, PeriodicSystem):
        raise FloquetError(f"expected a PeriodicSystem, got {type(system).__name__}")
    return floquet_many(
        [system], steps_per_period=steps_per_period, tol=tol, max_steps_per_period=max_steps_per_period
    )[0]
