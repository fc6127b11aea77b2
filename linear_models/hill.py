"""Hill's hyper-eigenvalue method for a :class:`~linear_models.periodic.PeriodicSystem`.

Formulation (paper Sec. 4.3, here built directly from the second-order coefficients)
-------------------------------------------------------------------------------------
With the Floquet-Hill ansatz

    y(t) = e^{rho t} sum_{l=-L..L} v_l e^{i l Omega t},

the coefficient of e^{i n Omega t} (n = -L..L) of M(t) y'' + C(t) y' + K(t) y = 0 is

    sum_l [ (rho + i l Omega)^2 M_{n-l} + (rho + i l Omega) C_{n-l} + K_{n-l} ] v_l = 0,

a quadratic eigenproblem rho^2 T(M) v + rho Q_1 v + Q_0 v = 0 with the block-Toeplitz
matrices T(X)_{nl} = X_{n-l} and, with D = diag(i l Omega) (x) I_n acting on the column
index l,

    Q_1 = T(C) + 2 T(M) D,     Q_0 = T(K) + T(C) D + T(M) D^2.

T(M) is invertible (M(t) is), so the companion linearisation in z = [v; rho v],

    H = [[0, I], [-T(M)^{-1} Q_0, -T(M)^{-1} Q_1]],   H z = rho z,

is a standard eigenproblem of size (2L+1) 2n. It is *exactly* equivalent to the
truncated first-order form of the paper, Eq. (28)-(31), with x = [y, y'],
A_1 = [[C, M], [M, 0]], A_0 = [[K, 0], [0, -M]] (signs restored):
(rho Â_1 + Â_0) û = 0, Â_1 = T(A_1), Â_0 = T(A_1) D + T(A_0); the second block row
forces the first-order subvectors to be u_l = [v_l; (rho + i l Omega) v_l]
(:func:`hill_matrices` builds both forms; the tests check that they agree).
All block weights below are measured on these first-order subvectors u_l.

Because the system is real, H = P conj(H) P with P the block flip l -> -l; with the
unitary Q = a I + conj(a) P, a = (1 + i)/2, Q^H H Q is real, so the eigenproblem is
solved in real arithmetic (about 2x faster than complex ``eig``).

Sign convention: x(t) = e^{rho t} u(t), multipliers mu = exp(rho T), T = 2 pi / Omega.

Selection of 2n exponents among the (2L+1) 2n hyper-eigenvalues
------------------------------------------------------------------
* ``"central"`` (paper strategy 1): the 2n hyper-eigenvectors with the largest
  central-block fraction ||u_0|| / ||û||.
* ``"nearest"`` (paper strategy 2): one-to-one assignment (``linear_sum_assignment``)
  minimising |Im rho - Im lambda| to the eigenvalues lambda of the time-invariant
  system (all k >= 1 coefficients zeroed, gyroscopics kept).
* ``"robust"`` (default): copies of one Floquet exponent, rho + i m Omega, have
  hyper-eigenvectors shifted by m blocks (u'_l = u_{l+m}). Candidates are visited by
  decreasing central fraction (ties: larger Re first) and a candidate is rejected
  when it is a copy (m != 0, |rho_j - rho_i - i m Omega| small, shifted-vector cosine
  close to 1) of an already accepted one; the first 2n accepted are reported.
  As a conservative guard ``max_real_exponent`` is the maximum of Re over the selected
  exponents *and over every well-resolved hyper-eigenvalue* (edge weight below
  :data:`EDGE_RESOLVED_TOL`): every well-resolved hyper-eigenvalue approximates a
  Floquet exponent (a copy of one), so the guard cannot create a false "unstable"
  from truncation noise, and it cannot miss an unstable exponent whose best copy is
  resolved, whatever the selection does with ties (the central-weight tie of the
  copies at +-Omega/2 inside parametric-resonance bands).

For ``"central"`` and ``"nearest"``, ``max_real_exponent`` is the max over the selected
exponents only (the literal paper strategies, so that their failure modes are visible).
"""

from __future__ import annotations

import warnings
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from physical_description.results import complex_pairs

from .periodic import PeriodicSystem, check_batch
from .stability import MARGINAL_TOL, Stability, classify

__all__ = [
    "HillError",
    "HillResult",
    "Eq35Residual",
    "HillMatrices",
    "hill",
    "hill_many",
    "hill_matrices",
    "SELECTIONS",
    "EDGE_RESOLVED_TOL",
    "HARMONICS_LADDER",
    "hill_auto",
    "companion_matrices",
    "flip_permutation",
]


class HillError(ValueError):
    """Invalid input to Hill's method (harmonics, selection, systems)."""


SELECTIONS = ("robust", "central", "nearest")


# A hyper-eigenvector whose |l| = L blocks carry less than this fraction of its norm
# is "well resolved" (its eigenvalue is a converged copy of a Floquet exponent) and
# enters the robust guard. Truncation error of the eigenvalue scales like the
# square of this weight, so 1e-2 bounds it to ~1e-4 relative.
EDGE_RESOLVED_TOL = 1e-2

# Copy detection (robust rule): |rho_j - rho_i - i m Omega| <= COPY_RTOL * scale with
# m != 0, and shifted-subvector cosine >= COPY_COSINE_MIN on a window that holds at
# least COPY_WINDOW_MIN of both vectors' norm^2. Converged copies agree to round-off
# times the spread of the Fourier coefficients; 1e-5 accepts the L = 2 copies of
# the glider map (measured <~1e-8) while distinct exponents are separated further.
COPY_RTOL = 1e-5
COPY_COSINE_MIN = 0.99
COPY_WINDOW_MIN = 0.5

# Selected exponents whose edge weight exceeds this trigger a RuntimeWarning
# ("increase harmonics").
EDGE_WARN_TOL = 0.1

# Certified fast path (robust selection): solve with _FAST_L0 harmonics first and keep
# the result where the selected solutions are exact, i.e. the relative residual spill
# into |n| > L0 is below CERTIFY_RTOL (eig round-off ~1e-13 times modest conditioning)
# and U(0) has cond < CERTIFY_COND_MAX (independent solutions). Exact solutions of the
# L0 problem, zero-padded, are exact eigenvectors of every larger truncation.
_FAST_L0 = 1
CERTIFY_RTOL = 1e-9
CERTIFY_COND_MAX = 1e8

# Truncations tried by hill_auto (and the tracked map), smallest first. The isotropic glider
# is exact at L = 1; the anisotropic tube (EI_z/EI_y = 0.95) needs L = 3-6 for every
# selected edge weight to stay below EDGE_RESOLVED_TOL (measured, benchmarks/bench_hill.py).
HARMONICS_LADDER = (1, 2, 3, 4, 6, 8)

# Points per chunk in hill_many: bounds memory (a chunk holds chunk * (2L+1)^2 (2n)^2 complex).
_CHUNK = 128

_FLIP_ALPHA = 0.5 + 0.5j


# ---------------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Eq35Residual:
    """Quality of the modal (Lyapunov) transformation, paper Eq. (35).

    With U(t) = [u_1(t) .. u_2n(t)] built from the selected hyper-eigenvectors
    (first-order subvectors), Lambda(t) = U^{-1} (A(t) U - U') should equal diag(rho)
    for x' = A(t) x (equivalently (A_1 U)^{-1}(A_1 U' + A_0 U) = -diag(rho)).

    Attributes
    ----------
    offdiag_ratio : max |off-diagonal of Lambda| / min |diagonal of Lambda| over the samples.
    max_diag_deviation_per_s : max |diag Lambda(t) - rho_k|, 1/s.
    n_samples : number of equally spaced sample times over one period.
    """

    offdiag_ratio: float
    max_diag_deviation_per_s: float
    n_samples: int

    def to_dict(self) -> dict:
        return {
            "offdiag_ratio": float(self.offdiag_ratio),
            "max_diag_deviation_per_s": float(self.max_diag_deviation_per_s),
            "n_samples": int(self.n_samples),
        }


@dataclass(frozen=True)
class HillResult:
    """Characteristic exponents from Hill's method.

    Attributes
    ----------
    exponents : (2n,) complex, selected characteristic exponents rho, 1/s, sorted by Im.
    max_real_exponent : largest growth rate, 1/s (for "robust" including the guard, see module doc).
    multipliers : (2n,) complex, exp(rho T).
    stable : not unstable (marginal counts as stable).
    stability : the one verdict of :func:`linear_models.stability.classify` on
        ``max_real_exponent`` and the period (the same rule as Floquet).
    stability_tol_per_s : the half-width of the marginal band in 1/s, MARGINAL_TOL / T.
    harmonics : L.
    selection : "robust", "central" or "nearest".
    edge_weight : (2n,) norm of the |l| = L blocks / norm of the hyper-vector, per exponent
        (1.0 for L = 0, where there is no truncation check). Large: increase L.
    central_weight : (2n,) ||u_0|| / ||û|| per exponent.
    residual_eq35 : :class:`Eq35Residual` of the selected modal matrix (None when computed
        with ``diagnostics=False``, e.g. inside stability maps).
    max_real_resolved : max Re over all well-resolved hyper-eigenvalues (the guard), 1/s
        (-inf if none is resolved, e.g. L = 0).
    hyper_eigenvalues : ((2L+1) 2n,) complex, all hyper-eigenvalues, 1/s.
    parameter_frequency : Omega, rad/s.
    period_s : T, s.
    harmonics_solved : size actually solved (< harmonics only on the certified fast path).
    certified_exact : the selected solutions were verified to be exact solutions of the
        ODE (zero residual spill, regular U(0)): exponents exact and complete.
    """

    exponents: np.ndarray
    max_real_exponent: float
    multipliers: np.ndarray
    stable: bool
    stability: Stability
    stability_tol_per_s: float
    harmonics: int
    selection: str
    edge_weight: np.ndarray
    central_weight: np.ndarray
    residual_eq35: Eq35Residual | None
    max_real_resolved: float
    hyper_eigenvalues: np.ndarray
    parameter_frequency: float
    period_s: float
    harmonics_solved: int
    certified_exact: bool

    def to_dict(self) -> dict:
        """JSON-able plain data (complex numbers as [re, im])."""
        return {
            "exponents_1_s": complex_pairs(self.exponents),
            "max_real_exponent_per_s": float(self.max_real_exponent),
            "multipliers": complex_pairs(self.multipliers),
            "stable": bool(self.stable),
            "stability": self.stability.value,
            "stability_tol_per_s": float(self.stability_tol_per_s),
            "harmonics": int(self.harmonics),
            "selection": self.selection,
            "edge_weight": [float(x) for x in self.edge_weight],
            "central_weight": [float(x) for x in self.central_weight],
            "residual_eq35": None if self.residual_eq35 is None else self.residual_eq35.to_dict(),
            "max_real_resolved_per_s": float(self.max_real_resolved) if np.isfinite(self.max_real_resolved) else None,
            "hyper_eigenvalues_per_s": complex_pairs(self.hyper_eigenvalues),
            "parameter_frequency_rad_s": float(self.parameter_frequency),
            "period_s": float(self.period_s),
            "harmonics_solved": int(self.harmonics_solved),
            "certified_exact": bool(self.certified_exact),
        }


@dataclass(frozen=True)
class HillMatrices:
    """The truncated Hill problem in two equivalent forms (for checks and custom solvers).

    Attributes
    ----------
    companion : (2N, 2N) complex H, N = (2L+1) n, H z = rho z, z = [v; rho v], v = [v_-L..v_L].
    a1_hat, a0_hat : (2N, 2N) complex paper form (rho Â_1 + Â_0) û = 0, û = [u_-L..u_L],
        u_l = [v_l; (rho + i l Omega) v_l].
    harmonics : L.
    """

    companion: np.ndarray
    a1_hat: np.ndarray
    a0_hat: np.ndarray
    harmonics: int


# ---------------------------------------------------------------------------------
# input checks
# ---------------------------------------------------------------------------------
def _check_harmonics(harmonics) -> int:
    if isinstance(harmonics, bool) or not isinstance(harmonics, (int, np.integer)):
        raise HillError(f"harmonics = {harmonics!r}: must be an integer >= 0 (got {type(harmonics).__name__})")
    if harmonics < 0:
        raise HillError(f"harmonics = {harmonics}: must be >= 0")
    return int(harmonics)


def _check_selection(selection) -> str:
    if selection not in SELECTIONS:
        raise HillError(f"selection = {selection!r}: must be one of {SELECTIONS}")
    return selection


def _check_systems(systems) -> list[PeriodicSystem]:
    return check_batch(systems, HillError, "hill_many")


# ---------------------------------------------------------------------------------
# assembly
# ---------------------------------------------------------------------------------
def _coeff_stack(systems: Sequence[PeriodicSystem], which: str, L: int) -> np.ndarray:
    """(B, 4L+1, n, n) coefficients X_k, k = -2L..2L."""
    n = systems[0].n_dof
    out = np.zeros((len(systems), 4 * L + 1, n, n), dtype=complex)
    for b, s in enumerate(systems):
        for k, xk in getattr(s, which).items():
            if k <= 2 * L:
                out[b, 2 * L + k] += xk
                if k > 0:
                    out[b, 2 * L - k] += np.conj(xk)
    return out


def _toeplitz(stack: np.ndarray, L: int) -> np.ndarray:
    """Block Toeplitz T_{ac} = X_{a-c} from a (B, 4L+1, n, n) stack -> (B, N, N)."""
    nb = 2 * L + 1
    B, _, n, _ = stack.shape
    idx = np.arange(nb)[:, None] - np.arange(nb)[None, :] + 2 * L
    t = stack[:, idx]  # (B, nb, nb, n, n)
    return t.transpose(0, 1, 3, 2, 4).reshape(B, nb * n, nb * n)


def companion_matrices(systems: Sequence[PeriodicSystem], L: int) -> np.ndarray:
    """Hill companion matrices (B, 2N, 2N), N = (2L+1) n, of a stack of systems of one size.

    The first-order form of the truncated Hill problem whose eigenvalues are the
    exponents: state [v; rho v] over the harmonics -L..L (the matrix of
    :func:`hill_matrices`, for many systems at once). ``L`` is not checked here.
    """
    n = systems[0].n_dof
    nb = 2 * L + 1
    N = nb * n
    om = np.array([s.parameter_frequency for s in systems])
    tm = _toeplitz(_coeff_stack(systems, "mass", L), L)
    tc = _toeplitz(_coeff_stack(systems, "damping", L), L)
    tk = _toeplitz(_coeff_stack(systems, "stiffness", L), L)
    sol = np.linalg.solve(tm, np.concatenate([tk, tc], axis=-1))
    mk, mc = sol[..., :N], sol[..., N:]
    d = 1j * om[:, None] * np.repeat(np.arange(-L, L + 1), n)[None, :]  # (B, N)
    h = np.zeros((len(systems), 2 * N, 2 * N), dtype=complex)
    h[:, :N, N:] = np.eye(N)
    h[:, N:, :N] = -(mk + mc * d[:, None, :])
    i = np.arange(N)
    h[:, N + i, i] -= d**2
    h[:, N:, N:] = -mc
    h[:, N + i, N + i] -= 2.0 * d
    return h


def hill_matrices(system: PeriodicSystem, harmonics: int = 2) -> HillMatrices:
    """Companion matrix and the paper's first-order form (Eq. 29) of the truncated Hill problem."""
    L = _check_harmonics(harmonics)
    (s,) = _check_systems([system])
    n = s.n_dof
    nb = 2 * L + 1
    om = s.parameter_frequency
    h = companion_matrices([s], L)[0]
    z = np.zeros((n, n), dtype=complex)
    a1 = np.zeros((nb, nb, 2 * n, 2 * n), dtype=complex)
    a0 = np.zeros_like(a1)
    for a in range(nb):
        for c in range(nb):
            k = a - c
            mk, ck, kk = (s.coefficient(w, k) for w in ("mass", "damping", "stiffness"))
            a1k = np.block([[ck, mk], [mk, z]])
            a0k = np.block([[kk, z], [z, -mk]])
            lc = c - L
            a1[a, c] = a1k
            a0[a, c] = 1j * lc * om * a1k + a0k
    a1 = a1.transpose(0, 2, 1, 3).reshape(nb * 2 * n, nb * 2 * n)
    a0 = a0.transpose(0, 2, 1, 3).reshape(nb * 2 * n, nb * 2 * n)
    return HillMatrices(companion=h, a1_hat=a1, a0_hat=a0, harmonics=L)


# ---------------------------------------------------------------------------------
# eigen-solve (real form)
# ---------------------------------------------------------------------------------
def flip_permutation(n: int, L: int) -> np.ndarray:
    """Index permutation P of the companion's state that maps harmonic l to -l in both halves.

    For a real system P conj(H) P = H, so Re(H) + Im(H)[:, P] is an exactly real matrix
    similar to the companion matrix H (:func:`companion_matrices`; ``n`` DOFs, ``L``
    harmonics): the form the eigen-solve uses.
    """
    N = (2 * L + 1) * n
    i = np.arange(2 * N)
    half, r = np.divmod(i, N)
    blk, off = np.divmod(r, n)
    return half * N + (2 * L - blk) * n + off


def _eig_real_form(h: np.ndarray, n: int, L: int) -> tuple[np.ndarray, np.ndarray]:
    """Eigenpairs of a stack of Hill companion matrices via the real similar matrix."""
    p = flip_permutation(n, L)
    # Q^H H Q = Re(H) + Im(H) P  (uses P conj(H) P = H), exactly real
    r = h.real + h.imag[:, :, p]
    w, vr = np.linalg.eig(r)
    a = _FLIP_ALPHA
    v = a * vr + np.conj(a) * vr[:, p, :]  # Q V_R
    return w, v


# ---------------------------------------------------------------------------------
# per-point post-processing
# ---------------------------------------------------------------------------------
def _first_order_blocks(z: np.ndarray, rho: np.ndarray, n: int, L: int, om: float) -> np.ndarray:
    """u_l = [v_l; rho v_l + i l Omega v_l] for each eigenvector column -> (m, 2L+1, 2n), unit norm."""
    nb = 2 * L + 1
    N = nb * n
    v = z[:N].T.reshape(-1, nb, n)
    w = z[N:].T.reshape(-1, nb, n)
    lw = 1j * om * np.arange(-L, L + 1)[None, :, None]
    u = np.concatenate([v, w + lw * v], axis=-1)
    nrm = np.sqrt(np.sum(np.abs(u) ** 2, axis=(1, 2)))
    return u / nrm[:, None, None]


def copy_matrix(rho: np.ndarray, u: np.ndarray, om: float, L: int, scale: float) -> np.ndarray:
    """Boolean (m, m): j is a shifted copy (m != 0) of i."""
    m = rho.size
    delta = rho[None, :] - rho[:, None]
    shift = np.rint(delta.imag / om).astype(int)
    close = (shift != 0) & (np.abs(shift) <= 2 * L) & (np.abs(delta - 1j * shift * om) <= COPY_RTOL * scale)
    out = np.zeros((m, m), dtype=bool)
    if not np.any(close):
        return out
    nb = 2 * L + 1
    for s in np.unique(shift[close]):
        ii, jj = np.nonzero(close & (shift == s))
        # u_j[l] ~ u_i[l + s], l with both l and l + s in range
        lo, hi = max(0, -s), min(nb, nb - s)
        uj = u[jj, lo:hi]
        ui = u[ii, lo + s:hi + s]
        dot = np.abs(np.sum(np.conj(ui) * uj, axis=(1, 2)))
        wi = np.sum(np.abs(ui) ** 2, axis=(1, 2))
        wj = np.sum(np.abs(uj) ** 2, axis=(1, 2))
        ok = (np.minimum(wi, wj) >= COPY_WINDOW_MIN) & (dot >= COPY_COSINE_MIN * np.sqrt(wi * wj))
        out[ii[ok], jj[ok]] = True
    return out


def _select(selection: str, rho: np.ndarray, u: np.ndarray, om: float, L: int, n2: int,
            ref: np.ndarray | None, central: np.ndarray) -> np.ndarray:
    if selection == "central":
        order = np.lexsort((-rho.real, -central))
        return order[:n2]
    if selection == "nearest":
        from scipy.optimize import linear_sum_assignment  # scipy.optimize: ~0.15 s of every start-up, needed rarely

        cost = np.abs(ref.imag[:, None] - rho.imag[None, :])
        _, cols = linear_sum_assignment(cost)
        return cols
    # robust
    scale = max(om, float(np.max(np.abs(rho))))
    copy = copy_matrix(rho, u, om, L, scale)
    order = np.lexsort((-rho.real, -central))
    acc: list[int] = []
    for j in order:
        if acc and np.any(copy[acc, j]):
            continue
        acc.append(int(j))
        if len(acc) == n2:
            break
    if len(acc) < n2:  # everything left is a copy: fill with the most central remaining
        rest = [int(j) for j in order if j not in acc]
        acc.extend(rest[: n2 - len(acc)])
    return np.array(acc)


def _residual(system: PeriodicSystem, rho: np.ndarray, u: np.ndarray, L: int) -> Eq35Residual:
    """Paper Eq. (35) check, u: (2n modes, 2L+1, 2n) first-order blocks of the selected vectors."""
    om = system.parameter_frequency
    nt = 4 * (L + system.max_harmonic) + 8
    ts = np.arange(nt) * system.period_s / nt
    ls = np.arange(-L, L + 1)
    e = np.exp(1j * om * ts[:, None] * ls[None, :])  # (nt, nb)
    ut = np.einsum("tl,mls->tsm", e, u)  # U(t): columns = modes
    udt = np.einsum("tl,mls->tsm", e * (1j * om * ls)[None, :], u)
    a = system.state_matrix_at(ts)
    try:
        lam = np.linalg.solve(ut, a @ ut - udt)
    except np.linalg.LinAlgError:
        return Eq35Residual(float("inf"), float("inf"), nt)
    if not np.all(np.isfinite(lam)):
        return Eq35Residual(float("inf"), float("inf"), nt)
    diag = np.diagonal(lam, axis1=1, axis2=2)
    off = lam - diag[..., None] * np.eye(lam.shape[-1])
    dmin = float(np.min(np.abs(diag)))
    ratio = float(np.max(np.abs(off))) / dmin if dmin > 0 else float("inf")
    dev = float(np.max(np.abs(diag - rho[None, :])))
    return Eq35Residual(ratio, dev, nt)


def _solve(systems: list[PeriodicSystem], L: int, selection: str):
    """Dense Hill solve + selection: per point (rho_all, u_all, central, edge, sel)."""
    n = systems[0].n_dof
    h = companion_matrices(systems, L)
    w, vecs = _eig_real_form(h, n, L)
    refs = _time_invariant_eigenvalues(systems) if selection == "nearest" else None
    out = []
    for b, s in enumerate(systems):
        om = s.parameter_frequency
        rho = w[b]
        u = _first_order_blocks(vecs[b], rho, n, L, om)
        bw = np.sqrt(np.sum(np.abs(u) ** 2, axis=2))  # (m, nb) block norms (unit total)
        central = bw[:, L]
        edge = np.sqrt(bw[:, 0] ** 2 + bw[:, -1] ** 2) if L > 0 else np.ones(rho.size)
        sel = _select(selection, rho, u, om, L, 2 * n, None if refs is None else refs[b], central)
        out.append((rho, u, central, edge, sel))
    return out


def _certified(system: PeriodicSystem, rho: np.ndarray, u: np.ndarray, L0: int) -> bool:
    """True if the selected truncated solutions are exact solutions of the ODE.

    The second-order residual of y = e^{rho t} sum_{|l|<=L0} v_l e^{i l Omega t} has
    Fourier coefficients r_n, |n| <= L0 + K (K = max harmonic of the system); the
    truncated Hill equations zero |n| <= L0, so the solution is exact iff the spill
    |n| > L0 vanishes. With 2n independent exact solutions (U(0) regular) the
    monodromy is U(0) e^{diag(rho) T} U(0)^{-1}: the exponents are exact and complete.
    """
    n = system.n_dof
    om = system.parameter_frequency
    kmax = system.max_harmonic
    v = u[:, :, :n]  # (modes, nb, n) second-order blocks
    sl = rho[:, None] + 1j * om * np.arange(-L0, L0 + 1)[None, :]  # (modes, nb)
    cs = {w: {k: system.coefficient(w, k) for k in range(-kmax, kmax + 1)} for w in ("mass", "damping", "stiffness")}
    nm = {w: max(float(np.sqrt(np.sum(np.abs(x) ** 2))) for x in c.values()) for w, c in cs.items()}  # Frobenius >= 2-norm
    vn = np.linalg.norm(v, axis=2)
    scale = np.sum((np.abs(sl) ** 2 * nm["mass"] + np.abs(sl) * nm["damping"] + nm["stiffness"]) * vn, axis=1)
    worst = 0.0
    for nn in range(-L0 - kmax, L0 + kmax + 1):
        r = np.zeros((rho.size, n), dtype=complex)
        for li, l in enumerate(range(-L0, L0 + 1)):
            k = nn - l
            if abs(k) > kmax:
                continue
            s2 = sl[:, li, None]
            vl = v[:, li, :]
            r += s2**2 * (vl @ cs["mass"][k].T) + s2 * (vl @ cs["damping"][k].T) + vl @ cs["stiffness"][k].T
        worst = max(worst, float(np.max(np.linalg.norm(r, axis=1) / scale)))
    if not worst <= CERTIFY_RTOL:
        return False
    u0 = np.sum(u, axis=1).T  # U(0), columns = modes
    return bool(np.linalg.cond(u0) < CERTIFY_COND_MAX)


def _build(s: PeriodicSystem, L: int, selection: str, rho, u, central, edge, sel, certified: bool,
           solved: int, diagnostics: bool = True) -> HillResult:
    order = np.lexsort((rho[sel].real, rho[sel].imag))
    sel = sel[order]
    ex = rho[sel]
    us = u[sel]
    ee = edge[sel]
    if solved < L:  # exact solution: zero-pad the Fourier blocks to -L..L
        pad = L - solved
        us = np.pad(us, ((0, 0), (pad, pad), (0, 0)))
        ee = np.zeros(ex.size)
    om = s.parameter_frequency
    resolved = edge < EDGE_RESOLVED_TOL
    if solved < L or certified:
        resolved = resolved | np.isin(np.arange(rho.size), sel)
    max_res = float(np.max(rho.real[resolved])) if np.any(resolved) else float("-inf")
    max_re = float(np.max(ex.real))
    if selection == "robust":
        max_re = max(max_re, max_res)
    verdict = classify(max_re, s.period_s)
    return HillResult(
        exponents=ex,
        max_real_exponent=max_re,
        multipliers=np.exp(ex * s.period_s),
        stable=not verdict.is_unstable,
        stability=verdict,
        stability_tol_per_s=MARGINAL_TOL / s.period_s,
        harmonics=L,
        selection=selection,
        edge_weight=ee,
        central_weight=central[sel],
        residual_eq35=_residual(s, ex, us, L) if diagnostics else None,
        max_real_resolved=max_res,
        hyper_eigenvalues=rho.copy(),
        parameter_frequency=om,
        period_s=s.period_s,
        harmonics_solved=solved,
        certified_exact=certified,
    )


def _chunk(systems: list[PeriodicSystem], L: int, selection: str, fast: bool,
           diagnostics: bool = True) -> list[HillResult]:
    out: list[HillResult | None] = [None] * len(systems)
    todo = list(range(len(systems)))
    if fast and selection == "robust" and L > _FAST_L0:
        sols = _solve(systems, _FAST_L0, selection)
        rest = []
        for i, (s, sol) in enumerate(zip(systems, sols)):
            rho, u, central, edge, sel = sol
            if _certified(s, rho[sel], u[sel], _FAST_L0):
                out[i] = _build(s, L, selection, *sol, certified=True, solved=_FAST_L0, diagnostics=diagnostics)
            else:
                rest.append(i)
        todo = rest
    if todo:
        sub = [systems[i] for i in todo]
        for i, s, sol in zip(todo, sub, _solve(sub, L, selection)):
            rho, u, central, edge, sel = sol
            cert = selection == "robust" and _certified(s, rho[sel], u[sel], L)
            out[i] = _build(s, L, selection, *sol, certified=cert, solved=L, diagnostics=diagnostics)
    return out


def _time_invariant_eigenvalues(systems: Sequence[PeriodicSystem]) -> np.ndarray:
    """(B, 2n) eigenvalues of M_0 y'' + C_0 y' + K_0 y = 0."""
    n = systems[0].n_dof
    a = np.zeros((len(systems), 2 * n, 2 * n))
    for b, s in enumerate(systems):
        m0 = s.coefficient("mass", 0).real
        rhs = np.concatenate([s.coefficient("stiffness", 0).real, s.coefficient("damping", 0).real], axis=1)
        sol = np.linalg.solve(m0, rhs)
        a[b, :n, n:] = np.eye(n)
        a[b, n:] = -sol
    return np.linalg.eigvals(a)


# ---------------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------------
def hill_many(systems: Sequence[PeriodicSystem], harmonics: int = 2, selection: str = "robust", *,
              executor: Executor | None = None, fast_path: bool = True,
              diagnostics: bool = True) -> list[HillResult]:
    """Hill's method for many systems of the same size (vectorised, optionally parallel).

    Parameters
    ----------
    systems : sequence of :class:`PeriodicSystem`, all with the same ``n_dof``.
    harmonics : L >= 0, Fourier harmonics -L..L of the periodic eigenvector.
    selection : "robust" (default), "central" or "nearest" (see module docstring).
    executor : ``concurrent.futures.Executor`` that runs the chunks of ``_CHUNK`` systems
        (None: serially in this process). The chunks are submitted as a top-level function
        with picklable arguments and collected in submission order, so the result is
        bit-identical to the serial run. Give worker processes one BLAS thread
        (``OMP_NUM_THREADS=1`` before numpy is imported): threaded OpenBLAS is many times
        slower on these 100 x 100 problems.
    fast_path : ("robust" only) first solve with 1 harmonic and keep points whose
        selected solutions are certified exact (see ``HillResult.certified_exact``);
        the others are solved with ``harmonics``. Exact for e.g. an isotropic support,
        where the fixed-frame solution has only the harmonics 0 and -1 (or +1).
    diagnostics : compute the paper's Eq. (35) residual (about a third of the cost of a
        point); stability maps switch it off, single-point calls keep it.

    Returns
    -------
    list of :class:`HillResult`, in the order of ``systems``.

    Raises
    ------
    HillError
        On invalid harmonics / selection / systems / executor.
    """
    L = _check_harmonics(harmonics)
    selection = _check_selection(selection)
    sys_list = _check_systems(systems)
    if selection == "robust" and L < 1 and not all(s.is_time_invariant for s in sys_list):
        # with L = 0 every hyper-vector is all edge: no copy can be recognised and the guard
        # sees nothing, so an unstable band would be reported stable (exact only for a
        # time-invariant system)
        raise HillError(f"harmonics = {L}: the robust selection needs harmonics >= 1 for a periodic system")
    if executor is not None and not isinstance(executor, Executor):
        raise HillError(f"executor = {executor!r}: expected a concurrent.futures.Executor or None")
    chunks = [sys_list[i:i + _CHUNK] for i in range(0, len(sys_list), _CHUNK)]
    fast = bool(fast_path)
    if executor is None or len(chunks) == 1:
        parts = [_chunk(c, L, selection, fast, diagnostics) for c in chunks]
    else:
        futures = [executor.submit(_chunk, c, L, selection, fast, diagnostics) for c in chunks]
        parts = [f.result() for f in futures]
    res = [r for p in parts for r in p]
    worst = max(float(np.max(r.edge_weight)) for r in res)
    if L > 0 and worst > EDGE_WARN_TOL:
        warnings.warn(
            f"Hill: a selected hyper-eigenvector has edge weight {worst:.3g} > {EDGE_WARN_TOL} "
            f"with harmonics = {L}; increase harmonics", RuntimeWarning, stacklevel=2)
    return res


def hill(system: PeriodicSystem, harmonics: int = 2, selection: str = "robust", *,
         fast_path: bool = True) -> HillResult:
    """Characteristic exponents of one periodic system by Hill's method.

    Parameters
    ----------
    system : :class:`PeriodicSystem`.
    harmonics : L >= 0; the hyper-eigenproblem has size (2L+1) 2n.
    selection : "robust" (default), "central" or "nearest".
    fast_path : see :func:`hill_many`.

    Returns
    -------
    :class:`HillResult`

    Examples
    --------
    >>> import numpy as np
    >>> from linear_models import PeriodicSystem
    >>> s = PeriodicSystem(2.0, {0: np.eye(1)}, {}, {0: [[1.0]], 1: [[-0.1]]})  # Mathieu a=1, q=0.1
    >>> r = hill(s, harmonics=6)
    >>> r.stability.value
    'unstable'
    """
    if not isinstance(system, PeriodicSystem):
        raise HillError(f"system: expected a PeriodicSystem, got {type(system).__name__}")
    return hill_many([system], harmonics, selection, fast_path=fast_path)[0]


def is_resolved(r: HillResult) -> bool:
    """Every selected exponent has edge weight <= EDGE_RESOLVED_TOL (the truncation criterion)."""
    return bool(np.max(r.edge_weight) <= EDGE_RESOLVED_TOL) if r.edge_weight.size else True


def hill_auto(system: PeriodicSystem, *, ladder: Sequence[int] = HARMONICS_LADDER,
              diagnostics: bool = True) -> HillResult:
    """Robust Hill with the truncation L chosen by the edge-weight criterion.

    Tries the harmonics of ``ladder`` in ascending order and returns the first result whose
    selected exponents all have edge weight <= :data:`EDGE_RESOLVED_TOL` (truncation error
    of the exponents ~ weight^2, i.e. ~1e-4 relative); ``result.harmonics`` reports the L
    used. If no L of the ladder resolves them, the largest is returned (its edge weights
    say how far from resolved it is). No warning is issued: the choice is the method's.

    Parameters
    ----------
    system : :class:`PeriodicSystem`.
    ladder : ascending truncations >= 1 to try.
    diagnostics : compute the Eq. (35) residual of the returned result.
    """
    if not isinstance(system, PeriodicSystem):
        raise HillError(f"system: expected a PeriodicSystem, got {type(system).__name__}")
    ls = [_check_harmonics(L) for L in ladder]
    if not ls or min(ls) < 1 or ls != sorted(ls):
        raise HillError(f"ladder = {tuple(ladder)!r}: need ascending harmonics >= 1")
    fast = True
    for L in ls:
        r = _chunk([system], L, "robust", fast, diagnostics=False)[0]
        if is_resolved(r):
            break
        # the certified L = 1 shortcut failed once: it fails for every larger L too
        fast = fast and r.certified_exact
    if diagnostics:
        r = _chunk([system], r.harmonics, "robust", fast, diagnostics=True)[0]
    return r
