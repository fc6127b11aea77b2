"""Hill exponents of a speed family by a reduced (Schur-complement) Newton solve.

Why
---
The dense Hill solve costs O(((2L+1) 2n)^3) per speed (3 ms at L = 2 for the glider,
~12 ms at L = 4, which the anisotropic tube needs); a 4800-point map cannot afford it at
every point. In the glider (and in any system whose periodic terms act on a few DOFs
only) the harmonics couple through the p = 2 tip slopes alone, so the Hill determinant
collapses to a p (2L+1) square one.

Derivation
----------
Let the k != 0 Fourier coefficients M_k, C_k, K_k (|k| <= K) vanish outside the index
set P (p entries, Pi the selection). With s_m = rho + i m Omega, the Hill equations of
:mod:`linear_models.hill` read, block n = -L..L,

    P_0(s_n) v_n + Pi^T sum_{m != n} E_{n-m}(s_m) w_m = 0,   E_k(s) = s^2 M_k + s C_k + K_k (on P),

with P_0(s) = s^2 M_0 + s C_0 + K_0 and w_m = Pi v_m. Where P_0(s_n) is regular,
v_n = -P_0(s_n)^{-1} Pi^T sum_m E_{n-m}(s_m) w_m, and restricting to P,

    S(rho) w = 0,   S_nn = I,   S_nm = R(s_n) E_{n-m}(s_m),   R(s) = Pi P_0(s)^{-1} Pi^T.

This is exact (a Schur complement of the truncated Hill pencil): every root of det S is
a Hill eigenvalue of the same truncation L and conversely (away from the poles). With
the eigen-decomposition A_0 = V diag(lambda) V^{-1} of the time-invariant state matrix,
P_0(s)^{-1} = sum_k V_{y,k} (V^{-1}_{k,y'} M_0^{-1}) / (s - lambda_k), so R and the full
hyper-vector cost O(n p) per harmonic: the work is independent of the beam mesh apart
from one 2n x 2n eigen-decomposition per speed.

Roots are found by Newton on the log of the pole-free determinant
det S(rho) prod_{n,k} (s_n - lambda_k) (proportional to the determinant of the Hill pencil),
rho <- rho - 1 / (tr(S^{-1} S') + sum_{n,k} 1 / (s_n - lambda_k)), vectorised over every
(speed, exponent); without the pole terms Newton fails whenever a root sits closer to a
pole lambda_k + i n Omega than the seed error (measured: the weakly coupled mode-1 root
of the anisotropic tube at 300 rpm, 0.08 1/s from its pole). Each Floquet exponent class is seeded at its time-invariant
eigenvalue lambda_k plus the second-order shift from the neighbouring harmonics,

    rho_k ~ lambda_k + b_k^T sum_{m != 0} E_{-m}(s_m) R(s_m) E_m(lambda_k) a_k,   s_m = lambda_k + i m Omega,

or at the exponents of a neighbouring speed (continuation).

The per-root evaluations -- the log-derivative by block LU of the tridiagonal S (harmonics
{1}) and the hyper-vectors by one block-Thomas solve -- run in the compiled kernels of
``csrc/rotorstab_hill.c`` (module ``_rotorstab_hill``, built at install when a C compiler is
there) and otherwise in the numpy recursions below, which compute the same quantities
(tests/test_hill_kernel.py compares both with the dense S). Both treat one root at a time,
in a fixed order of operations, so a root's value does not depend on its batch.

Only half of the roots of a speed are solved: the truncated problem of a real system is
invariant under rho -> conj(rho), u_n -> conj(u_{-n}), so the other half are the
conjugates (a speed whose seeds are self-conjugate, or whose conjugate half is not
distinct, is solved whole; :func:`_conjugate_pairs`).

Certificate (when the result replaces a dense solve)
----------------------------------------------------
A speed is accepted only if its 2n roots (i) converged, (ii) are pairwise distinct
Floquet classes (no two equal within COPY_RTOL, and no two a whole copy i m Omega apart
within COPY_RTOL whose shifted hyper-vectors agree -- the dense solve's copy rule), (iii) are
well resolved (edge weight <= EDGE_RESOLVED_TOL for every exponent within
DECISIVE_MARGIN_PER_S of the leading one, <= EDGE_WARN_TOL for the others, any weight
for an exact solution with no spill beyond the truncation), (iv) have independent
periodic parts, cond U(0) < CERTIFY_COND_MAX, and (v) are closed under conjugation modulo
i Omega within COPY_RTOL (the system is real). Measured without (v): on the reduced
anisotropic 8-element-per-span tube at zeta 0.5 %, 1309.02 rpm, the tracked set lost the
unstable member (+0.682 1/s) of the pair that splits on the Omega/2 line for a root
(-3.448 - 127.17i 1/s) with no conjugate in the set, passed (i)-(iv), and the map put that
band's upper edge at 1309.02 rpm instead of 1311.86.
Then they are 2n independent approximate Floquet solutions: the monodromy is
U(0) e^{diag(rho) T} U(0)^{-1} up to the truncation residual, so they are the complete
set of exponents and max Re rho is theirs -- the same argument that certifies the exact
L = 1 fast path of :mod:`linear_models.hill`. Anything else (a root running into a pole
or another class near a parametric resonance, an unresolved edge, a tie) is reported as
not certified and the caller falls back to the dense robust solve.
"""

from __future__ import annotations

import warnings
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from .hill import CERTIFY_COND_MAX, CERTIFY_RTOL, COPY_RTOL, EDGE_RESOLVED_TOL, EDGE_WARN_TOL

# The compiled kernels (C extension built from csrc/rotorstab_hill.c when the package is
# installed with a C compiler): the block recursion of the log-derivative and the
# hyper-vectors per root, without the numpy recursion's ~130 calls per evaluation
# (measured per call against it: 2.2-15x for the log-derivative, 1.4-7x for the
# hyper-vectors, the larger ratios at small batches; benchmarks/bench_hill_kernel.py).
# Without them (no compiler at install, or a stale build) the numpy recursion computes the
# same quantities (equal to ~1e-9 relative per evaluation).
KERNEL_ABI = 2


def load_kernel():
    """The compiled kernel module ``_rotorstab_hill``, or ``None`` when the numpy recursion must run.

    Returns
    -------
    module or None
        The extension when it is installed and its ``ABI`` equals :data:`KERNEL_ABI`; ``None``
        when it is not importable or of another ABI (a stale build: ``RuntimeWarning``).
        The module loads it once, at import; :func:`compiled_kernel` gives that one.
    """
    try:
        import _rotorstab_hill as kernel
    except ImportError:
        return None
    if getattr(kernel, "ABI", None) != KERNEL_ABI:
        warnings.warn(f"the compiled Hill kernel _rotorstab_hill has ABI {getattr(kernel, 'ABI', None)}, this "
                      f"rotorstab expects {KERNEL_ABI} (a stale build: reinstall with pip install .); using numpy",
                      RuntimeWarning, stacklevel=2)
        return None
    return kernel


_KERNEL = load_kernel()


def compiled_kernel():
    """The compiled kernel this module uses (see :func:`load_kernel`), ``None`` on the numpy path."""
    return _KERNEL


@contextmanager
def use_kernel(kernel):
    """Run the tracked solve with ``kernel`` (``None``: the numpy recursion) inside the ``with`` block.

    For benchmarks and tests that compare the compiled kernel with the numpy recursion in
    one process; the previous kernel is restored on exit, also after an exception. It
    swaps a module-level setting, so it is not for concurrent threads.

    Parameters
    ----------
    kernel : module or None
        What :func:`load_kernel` returns.
    """
    global _KERNEL
    previous = _KERNEL
    _KERNEL = kernel
    try:
        yield kernel
    finally:
        _KERNEL = previous

__all__ = ["CoefficientFamily", "TrackedExponents", "SweepRow", "coupling_support", "tracked_exponents",
           "hill_sweep", "resolve_at", "resolve_many", "reducible", "LOWER_EDGE", "RETRY_LOWER_AFTER", "AFFINE_RTOL",
           "NEWTON_RTOL", "NEWTON_ACCEPT_RTOL", "NEWTON_MAX_ITER", "REDUCED_MAX_FRACTION", "MODAL_COND_MAX",
           # the solve's parts that the benchmarks time on their own and the tests pin against each other
           "KERNEL_ABI", "load_kernel", "compiled_kernel", "use_kernel", "modal_factors", "take_modal_factors",
           "predict_exponents", "kernel_inputs", "compiled_log_derivative", "tridiagonal_log_derivative",
           "hyper_vectors"]

# Exponents more than this below the leading one cannot decide max Re rho: for them the
# certificate asks edge weight <= EDGE_WARN_TOL (0.1) instead of EDGE_RESOLVED_TOL. The
# truncation error of an exponent grows like ~10 1/s x weight^2 (measured on the
# anisotropic tube: 0.44 1/s at weight 0.2, 3e-3 1/s at 0.03), i.e. <= 0.1 1/s at 0.1,
# ten times below this margin. Without it the heavily damped high modes (Re rho ~ -58 1/s)
# force L = 6-8 at low speeds although max Re rho is converged at L = 3-4.
DECISIVE_MARGIN_PER_S = 1.0
# Affine-in-speed check of CoefficientFamily.affine: the interpolated coefficients must
# match a directly built system to round-off of the two-point interpolation (~1e-15 of
# the coefficient scale; 1e-12 leaves margin, a speed-dependent model fails it by O(1)).
AFFINE_RTOL = 1e-12
# Newton stops after a step |step| <= NEWTON_RTOL * max(Omega, |rho|); by quadratic
# convergence the remaining error is ~ step^2 / d with d the distance to the nearest
# other root or pole (>= 0.05 1/s measured on the glider maps), i.e. <= ~1e-12 1/s, far
# below the 1e-6 1/s the map and the Floquet cross-check need.
NEWTON_RTOL = 1e-9
# Accept a root whose last step was below this (a root that stalls above it, e.g. at a
# double root where convergence is only linear, is left to the dense solve).
NEWTON_ACCEPT_RTOL = 1e-9
# Quadratic convergence from the second-order seed takes 3-5 steps away from resonance
# (measured); a root that needs more is treated as failed (dense fallback).
NEWTON_MAX_ITER = 12
# Without the compiled kernel (numpy recursion only): Newton's iterations from this one on
# evaluate S(rho) densely ((2L+1) p square, one batched LAPACK solve) instead of by the
# block recursion. The compiled recursion costs 2-5 us per root and ~10 us per call
# (benchmarks/bench_hill_kernel.py), below the dense solve at any batch size, so with it
# every iteration uses it. The roots still active then are the few
# with poor seeds (measured on the anisotropic map: 2.5 evaluations per root on average,
# but half of all calls were iterations 4-12 with ~5-15 roots), where the recursion's
# ~130 numpy calls cost more than the dense solve (measured at L = 3-6: 135-275 us dense vs
# 305-565 us recursive for 2-5 roots, equal at ~20 roots). The re-centring solve, whose
# few roots start next to their root, is dense throughout.
NEWTON_DENSE_FROM = 3
# Use the reduced solve only if the coupled DOFs are at most this fraction of all DOFs
# (otherwise the dense solve is as cheap).
REDUCED_MAX_FRACTION = 0.5
# The modal form of R(s) needs a well-conditioned eigenbasis of A_0; above this (1-norm
# condition number, within a factor 2n of the 2-norm one) the speed is left to the dense solve.
MODAL_COND_MAX = 1e10


@dataclass(frozen=True)
class CoefficientFamily:
    """Fourier coefficients of periodic systems at several speeds (stacked).

    Attributes
    ----------
    parameter_frequency : (S,) Omega per speed, rad/s.
    mass0, damping0, stiffness0 : (S, n, n) real mean coefficients.
    harmonics : the k >= 1 present, ascending.
    mass_k, damping_k, stiffness_k : (S, len(harmonics), p, p) complex coefficients on the
        coupled DOFs ``support``.
    support : (p,) indices of the DOFs where some k >= 1 coefficient is nonzero.
    """

    parameter_frequency: np.ndarray
    mass0: np.ndarray
    damping0: np.ndarray
    stiffness0: np.ndarray
    harmonics: tuple[int, ...]
    mass_k: np.ndarray
    damping_k: np.ndarray
    stiffness_k: np.ndarray
    support: np.ndarray

    @property
    def n_dof(self) -> int:
        return self.mass0.shape[-1]

    @classmethod
    def from_systems(cls, systems) -> "CoefficientFamily":
        """Stack equal-size :class:`~linear_models.periodic.PeriodicSystem` objects."""
        ks = sorted({k for s in systems for c in (s.mass, s.damping, s.stiffness) for k in c if k > 0})
        sup = np.unique(np.concatenate([coupling_support(s) for s in systems]))

        def stack0(which):
            return np.array([s.coefficient(which, 0).real for s in systems])

        def stackk(which):
            return np.array([[s.coefficient(which, k)[np.ix_(sup, sup)] for k in ks] for s in systems],
                            dtype=complex).reshape(len(systems), len(ks), sup.size, sup.size)

        return cls(np.array([s.parameter_frequency for s in systems]), stack0("mass"), stack0("damping"),
                   stack0("stiffness"), tuple(ks), stackk("mass"), stackk("damping"), stackk("stiffness"), sup)

    @classmethod
    def concat(cls, fams) -> "CoefficientFamily":
        """Speeds of several families (same size, harmonics and support) in one family."""
        f0 = fams[0]
        return cls(*(np.concatenate([getattr(f, k) for f in fams]) for k in
                     ("parameter_frequency", "mass0", "damping0", "stiffness0")), f0.harmonics,
                   *(np.concatenate([getattr(f, k) for f in fams]) for k in ("mass_k", "damping_k", "stiffness_k")),
                   f0.support)

    @classmethod
    def affine(cls, systems, speeds_known, speeds) -> "CoefficientFamily | None":
        """Family at ``speeds`` interpolated linearly from systems at three known speeds.

        Every coefficient of the glider is affine in the speed (G and dG_1 proportional to
        omega, the rest constant, Omega = 2 omega); building 400 systems costs more than a
        tracked sweep, so the family is interpolated from the first two and checked at the
        third. Returns None if the check fails (then build every system).
        """
        sa, sb, sc = (cls.from_systems([x]) for x in systems)
        if not (sa.harmonics == sb.harmonics == sc.harmonics and np.array_equal(sa.support, sb.support)
                and np.array_equal(sa.support, sc.support)):
            return None
        va, vb, vc = (float(v) for v in speeds_known)
        got = cls.interpolate(sa, sb, va, vb, [vc])
        for k in _FIELDS:
            ref = getattr(sc, k)
            scale = float(np.max(np.abs(ref), initial=0.0))
            if not np.max(np.abs(getattr(got, k) - ref), initial=0.0) <= AFFINE_RTOL * scale:
                return None
        return cls.interpolate(sa, sb, va, vb, speeds)

    @classmethod
    def interpolate(cls, fa: "CoefficientFamily", fb: "CoefficientFamily", va: float, vb: float,
                    speeds) -> "CoefficientFamily":
        """Linear interpolation in the speed between the one-speed families ``fa`` (at va) and ``fb`` (at vb)."""
        t = (np.asarray(speeds, dtype=float) - va) / (vb - va)
        vals = {}
        for k in _FIELDS:
            xa, xb = getattr(fa, k), getattr(fb, k)
            v = xa + t.reshape((-1,) + (1,) * (xa.ndim - 1)) * (xb - xa)
            vals[k] = v.real if k in ("parameter_frequency", "mass0", "damping0", "stiffness0") else v
        return cls(vals["parameter_frequency"], vals["mass0"], vals["damping0"], vals["stiffness0"], fa.harmonics,
                   vals["mass_k"], vals["damping_k"], vals["stiffness_k"], fa.support)

    def system(self, i: int):
        """The :class:`~linear_models.periodic.PeriodicSystem` at speed index ``i``."""
        from .periodic import PeriodicSystem

        n, sup = self.n_dof, self.support
        ix = np.ix_(sup, sup)

        def full(x):
            out = np.zeros((n, n), dtype=complex)
            out[ix] = x
            return out

        co = {w: {0: getattr(self, w + "0")[i]} for w in ("mass", "damping", "stiffness")}
        for j, k in enumerate(self.harmonics):
            for w in ("mass", "damping", "stiffness"):
                x = getattr(self, w + "_k")[i, j]
                if np.any(x != 0):
                    co[w][k] = full(x)
        return PeriodicSystem(float(self.parameter_frequency[i]), co["mass"], co["damping"], co["stiffness"])

    def take(self, idx) -> "CoefficientFamily":
        """The sub-family at speed indices ``idx``."""
        idx = np.asarray(idx, dtype=int)
        return CoefficientFamily(self.parameter_frequency[idx], self.mass0[idx], self.damping0[idx],
                                 self.stiffness0[idx], self.harmonics, self.mass_k[idx], self.damping_k[idx],
                                 self.stiffness_k[idx], self.support)


_FIELDS = ("parameter_frequency", "mass0", "damping0", "stiffness0", "mass_k", "damping_k", "stiffness_k")


def coupling_support(system) -> np.ndarray:
    """Indices of the DOFs touched by any k >= 1 Fourier coefficient of ``system``."""
    n = system.n_dof
    mask = np.zeros(n, dtype=bool)
    for c in (system.mass, system.damping, system.stiffness):
        for k, x in c.items():
            if k > 0:
                nz = np.abs(x) > 0
                mask |= nz.any(axis=0) | nz.any(axis=1)
    return np.nonzero(mask)[0]


@dataclass(frozen=True)
class TrackedExponents:
    """Result of :func:`tracked_exponents` per speed.

    Attributes
    ----------
    exponents : (S, 2n) complex roots, one per Floquet class, 1/s.
    certified : (S,) all four certificate conditions hold (see module docstring).
    max_edge_weight : (S,) max edge weight of the 2n hyper-vectors, those more than
        DECISIVE_MARGIN_PER_S below the leading exponent counted at EDGE_RESOLVED_TOL /
        EDGE_WARN_TOL of theirs (inf where not converged).
    max_real_exponent : (S,) max Re of ``exponents``, 1/s (meaningful where certified).
    harmonics : L used.
    """

    exponents: np.ndarray
    certified: np.ndarray
    max_edge_weight: np.ndarray
    max_real_exponent: np.ndarray
    harmonics: int


def modal_factors(fam: CoefficientFamily):
    """Eigen-decomposition of A_0 per speed -> lam (S, 2n), a (S, 2n, p), b (S, 2n, p), ab, vy (S, 2n, n), ok (S,).

    The modal factors the tracked solve starts from (``modal=`` of :func:`tracked_exponents`):
    the eigenvalues ``lam`` of the mean first-order system, its eigenvectors restricted to
    the coupled DOFs (``a``, and the rows of the scaled inverse ``b``), the residues
    ``ab`` (S, 2n, p, p) of its resolvent R(s) = sum_k ab_k / (s - lambda_k), the
    displacement part ``vy`` of the eigenvectors and ``ok``, the speeds whose eigenvector
    matrix is well conditioned (cond < MODAL_COND_MAX; the others go to the dense solve).

    Speeds with the same mean system (M_0, C_0, K_0) share one decomposition: the rows of a
    map that differ only in their periodic terms (the asymmetry factor) have the same A_0
    at each speed (measured: 1200 distinct of the 4800 of the paper's map; the eig was a
    third of the isotropic sweep). Identical inputs, so identical factors.
    """
    ns = fam.parameter_frequency.size
    key = np.ascontiguousarray(np.concatenate([x.reshape(ns, -1) for x in (fam.mass0, fam.damping0,
                                                                          fam.stiffness0)], axis=1))
    # exact duplicates by their bytes (a dict: np.unique(axis=0) sorted the rows, ~0.1 s per map task)
    seen: dict[bytes, int] = {}
    inverse = np.array([seen.setdefault(row.tobytes(), len(seen)) for row in key], dtype=int)
    if len(seen) < ns:
        _, first = np.unique(inverse, return_index=True)  # first speed of each distinct system
        return tuple(x[inverse] for x in _modal_distinct(fam.take(first)))
    return _modal_distinct(fam)


def _modal_distinct(fam: CoefficientFamily):
    """:func:`modal_factors` without the sharing."""
    n = fam.n_dof
    m0inv = np.linalg.inv(fam.mass0)
    a0 = np.zeros((len(fam.parameter_frequency), 2 * n, 2 * n))
    a0[:, :n, n:] = np.eye(n)
    a0[:, n:, :n] = -m0inv @ fam.stiffness0
    a0[:, n:, n:] = -m0inv @ fam.damping0
    lam, v = np.linalg.eig(a0)
    eye = np.eye(2 * n)
    try:  # 1-norm condition from the inverse needed anyway (an SVD per speed costs about as much as the eig)
        w = np.linalg.inv(v)
        cond = np.max(np.sum(np.abs(v), axis=1), axis=1) * np.max(np.sum(np.abs(w), axis=1), axis=1)
    except np.linalg.LinAlgError:  # an exactly defective speed in the stack
        cond, w = np.linalg.cond(v), None
    ok = np.isfinite(cond) & (cond < MODAL_COND_MAX)
    v = np.where(ok[:, None, None], v, eye)
    w = np.linalg.inv(v) if w is None else np.where(ok[:, None, None], w, eye)
    sup = fam.support
    vy = np.swapaxes(v[:, :n, :], 1, 2)  # (S, 2n modes, n)
    a = vy[:, :, sup]
    b = (w[:, :, n:] @ m0inv)[:, :, sup]
    ab = a[:, :, :, None] * b[:, :, None, :]  # (S, 2n, p, p) residues of R(s)
    return lam, a, b, ab, vy, ok


def _coupling(fam: CoefficientFamily, s: np.ndarray, where: np.ndarray):
    """E_k(s) and dE_k/ds for every harmonic k (+ and -): dict k -> (R, nb, p, p) pairs."""
    out = {}
    s4 = s[:, :, None, None]
    for j, k in enumerate(fam.harmonics):
        for sign in (1, -1):
            mk, ck, kk = (x[where, j][:, None] for x in (fam.mass_k, fam.damping_k, fam.stiffness_k))
            if sign < 0:
                mk, ck, kk = np.conj(mk), np.conj(ck), np.conj(kk)
            out[sign * k] = (s4 ** 2 * mk + s4 * ck + kk, 2.0 * s4 * mk + ck)
    return out


def _shifts(fam, where, rho, L):
    """s_n = rho + i n Omega, n = -L..L, (R, 2L + 1)."""
    return rho[:, None] + 1j * fam.parameter_frequency[where][:, None] * np.arange(-L, L + 1)[None, :]


def _resolvent(lam, ab, s, derivative=True):
    """R(s) and R'(s) on the support, (R, nb, p, p) each (R' None without ``derivative``); lam (R, 2n),
    ab (R, 2n, p, p), s (R, nb). Also sum_{n,k} 1 / (s_n - lambda_k) (R,)."""
    nr, m, p, _ = ab.shape
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / (s[:, :, None] - lam[:, None, :])
    flat = ab.reshape(nr, m, p * p)
    r = (inv @ flat).reshape(nr, -1, p, p)  # a root exactly on a pole gives inf/NaN: reported failed
    dr = -((inv * inv) @ flat).reshape(nr, -1, p, p) if derivative else None
    return r, dr, np.sum(inv, axis=(1, 2))


def _inv_small(d):
    """Inverse of a stack of p x p matrices (closed form for p = 2); NaN where singular."""
    if d.shape[-1] == 2:
        det = d[..., 0, 0] * d[..., 1, 1] - d[..., 0, 1] * d[..., 1, 0]
        out = np.empty_like(d)
        out[..., 0, 0], out[..., 1, 1] = d[..., 1, 1], d[..., 0, 0]
        out[..., 0, 1], out[..., 1, 0] = -d[..., 0, 1], -d[..., 1, 0]
        return out / det[..., None, None]
    try:
        return np.linalg.inv(d)
    except np.linalg.LinAlgError:
        return np.full_like(d, np.nan)


def _mm(x, y):
    """x @ y for stacks of tiny matrices (numpy's matmul loop is slow on 2 x 2; measured 4x)."""
    if x.shape[-1] == 2:
        return x[..., :, 0:1] * y[..., 0:1, :] + x[..., :, 1:2] * y[..., 1:2, :]
    return np.sum(x[..., :, :, None] * y[..., None, :, :], axis=-2)


def _s_matrix(fam, where, lam, ab, rho, L, with_derivative=True):
    """S(rho) and S'(rho), (R, nb p, nb p); also s (R, nb) and the couplings E."""
    nb = 2 * L + 1
    p = fam.support.size
    nr = rho.size
    s = _shifts(fam, where, rho, L)
    r, dr, pole_sum = _resolvent(lam, ab, s)
    e = _coupling(fam, s, where)
    big = np.zeros((nr, nb, p, nb, p), dtype=complex)
    dbig = np.zeros_like(big) if with_derivative else None
    for k, (ek, dek) in e.items():
        n_idx = np.arange(max(0, k), min(nb, nb + k))
        m_idx = n_idx - k
        if n_idx.size == 0:
            continue
        rn, em = r[:, n_idx], ek[:, m_idx]
        # advanced indices split by a slice put their axis first: (len, R, p, p)
        big[:, n_idx, :, m_idx, :] = np.swapaxes(_mm(rn, em), 0, 1)
        if with_derivative:
            dbig[:, n_idx, :, m_idx, :] = np.swapaxes(_mm(dr[:, n_idx], em) + _mm(rn, dek[:, m_idx]), 0, 1)
    sm = big.reshape(nr, nb * p, nb * p)
    sm[:, np.arange(nb * p), np.arange(nb * p)] += 1.0
    dsm = None if dbig is None else dbig.reshape(nr, nb * p, nb * p)
    return sm, dsm, s, e, pole_sum


def _second_order_seed(fam, where, lam, a, b, ab, k_idx):
    """lambda_k + second-order shift for mode k_idx of speed ``where`` (see module doc)."""
    rows = np.arange(lam.shape[0])
    lk = lam[rows, k_idx]
    om = fam.parameter_frequency[where]
    ak, bk = a[rows, k_idx], b[rows, k_idx]  # (R, p)
    shift = np.zeros(lk.shape, dtype=complex)
    kmax = max(fam.harmonics)
    e0 = _coupling(fam, lk[:, None], where)
    for m in [m for m in range(-kmax, kmax + 1) if m != 0]:
        sm = (lk + 1j * m * om)[:, None]
        r, *_ = _resolvent(lam, ab, sm)
        e_back = _coupling(fam, sm, where)[-m][0][:, 0]
        x = e_back @ (r[:, 0] @ (e0[m][0][:, 0] @ ak[:, :, None]))
        shift += np.einsum("rp,rp->r", bk, x[:, :, 0])
    return lk + shift


# -- blocks in roots-last layout (harmonics {1}: block tridiagonal S) --------------------
# The block recursions below run on stacks of p x p blocks, one per root. numpy's ufunc
# loops run along the innermost axis: with the roots innermost, (..., p, p, R), each
# operation is one contiguous loop over the roots; with the blocks innermost,
# (R, ..., p, p), it is R loops of length p (measured on the glider, p = 2: a 2 x 2 product
# took ~20 ns per element at 300 roots; the tridiagonal log-derivative is 1.5-1.9x faster
# in roots-last layout at 80-800 roots).


def _mm_t(x, y):
    """x @ y for blocks in roots-last layout (..., p, q, R) @ (..., q, r, R)."""
    out = x[..., :, 0:1, :] * y[..., 0:1, :, :]
    for k in range(1, x.shape[-2]):
        out = out + x[..., :, k:k + 1, :] * y[..., k:k + 1, :, :]
    return out


def _inv_t(d):
    """Inverse of (p, p, R) blocks (closed form for p = 2); NaN where singular."""
    if d.shape[0] == 2:
        det = d[0, 0] * d[1, 1] - d[0, 1] * d[1, 0]
        out = np.empty_like(d)
        out[0, 0], out[1, 1] = d[1, 1], d[0, 0]
        out[0, 1], out[1, 0] = -d[0, 1], -d[1, 0]
        return out / det
    return np.moveaxis(_inv_small(np.moveaxis(d, -1, 0)), 0, -1)


def _trace_product_t(x, y):
    """tr(x @ y) per root for (p, p, R) blocks, summed in a fixed order.

    A numpy reduction over the leading axes adds in an order that depends on R (measured:
    the last bit differs for R = 1), which would make a root's value depend on the rest of
    its batch; elementwise products summed one by one do not.
    """
    out = x[0, 0] * y[0, 0]
    for i in range(x.shape[0]):
        for j in range(x.shape[0]):
            if i or j:
                out = out + x[i, j] * y[j, i]
    return out


def _sum_abs2_t(v):
    """sum |v_ij|^2 per root for (p, q, R) blocks, in a fixed order (see :func:`_trace_product_t`)."""
    a = np.abs(v) ** 2
    out = a[0, 0]
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            if i or j:
                out = out + a[i, j]
    return out


def _eye_minus_t(x):
    """I - x for (p, p, R) blocks."""
    out = -x
    for i in range(x.shape[0]):
        out[i, i] += 1.0
    return out


def _roots_last(x):
    """(R, ...) -> contiguous (..., R)."""
    return np.ascontiguousarray(np.moveaxis(x, 0, -1))


def _tridiagonal_blocks(fam, where, lam, ab, rho, L, derivative=True):
    """Blocks of the block-tridiagonal S (harmonics {1}) in roots-last layout.

    Returns s (R, nb), sum_{n,k} 1 / (s_n - lambda_k) (R,) and a dict of (nb - 1, p, p, R)
    stacks: ``c``, ``b`` (C_n = S_{n,n+1} = R(s_n) E_{-1}(s_{n+1}), B_n = S_{n+1,n} =
    R(s_{n+1}) E_1(s_n)), their rho-derivatives ``dc``, ``db`` (if ``derivative``), and the
    couplings ``e_up`` = E_1(s_n), ``e_dn`` = E_{-1}(s_n) as (nb, p, p, R). The couplings are
    :func:`_coupling`'s formula evaluated in roots-last layout: evaluating them there and
    transposing cost 10-30 % more per call (measured at 80 roots, L = 4).
    """
    s = _shifts(fam, where, rho, L)
    r, dr, pole_sum = _resolvent(lam, ab, s, derivative)
    r = _roots_last(r)
    st = _roots_last(s)[:, None, None, :]
    mk, ck, kk = (_roots_last(x[where, 0]) for x in (fam.mass_k, fam.damping_k, fam.stiffness_k))
    e = {}
    for sign, (a, c, k) in ((1, (mk, ck, kk)), (-1, (np.conj(mk), np.conj(ck), np.conj(kk)))):
        e[sign] = (st ** 2 * a + st * c + k, 2.0 * st * a + c)
    (e_up, de_up), (e_dn, de_dn) = e[1], e[-1]
    out = {"c": _mm_t(r[:-1], e_dn[1:]), "b": _mm_t(r[1:], e_up[:-1]), "e_up": e_up, "e_dn": e_dn}
    if derivative:
        dr = _roots_last(dr)
        out["dc"] = _mm_t(dr[:-1], e_dn[1:]) + _mm_t(r[:-1], de_dn[1:])
        out["db"] = _mm_t(dr[1:], e_up[:-1]) + _mm_t(r[1:], de_up[:-1])
    return s, pole_sum, out


def tridiagonal_log_derivative(fam, where, lam, ab, rho, L):
    """d/drho log(det S prod_{n,k} (s_n - lambda_k)) for harmonics {1} only, by block LU.

    S is then block tridiagonal: D_0 = I, D_n = I - B_n D_{n-1}^{-1} C_{n-1} with
    B_n = S_{n,n-1}, C_n = S_{n,n+1}; log det S = sum_n log det D_n, differentiated term by
    term. O((2L+1) p^3) per root instead of O(((2L+1) p)^3) for the dense solve (measured
    6x faster at L = 4 for the glider). Returns the derivative and a mask of regular pivots.
    """
    _, pole_sum, blk = _tridiagonal_blocks(fam, where, lam, ab, rho, L)
    c_all, dc_all, b_all, db_all = blk["c"], blk["dc"], blk["b"], blk["db"]
    total = np.zeros(rho.size, dtype=complex)
    with np.errstate(all="ignore"):
        x, dx = c_all[0], dc_all[0]  # D_0 = I, D_0' = 0
        for n in range(1, 2 * L + 1):
            if n > 1:
                x = _mm_t(dinv, c_all[n - 1])
                dx = _mm_t(dinv, dc_all[n - 1] - _mm_t(dd, x))
            d = _eye_minus_t(_mm_t(b_all[n - 1], x))
            dd = -_mm_t(db_all[n - 1], x) - _mm_t(b_all[n - 1], dx)
            dinv = _inv_t(d)
            total += _trace_product_t(dinv, dd)
    total = total + pole_sum
    return total, np.isfinite(total)


def _newton(fam, where, lam, ab, rho, L, dense_from=None):
    """Newton on log det S for every root; returns rho and a converged mask.

    For harmonics {1} every iteration uses the compiled block recursion when it is built
    (``dense_from`` is then not used). Without it, iterations from ``dense_from`` on
    (counted per root: the roots still active then are the same whatever else is in the
    batch) evaluate S densely instead of by the numpy recursion of
    :func:`tridiagonal_log_derivative` (default NEWTON_DENSE_FROM).
    """
    dense_from = NEWTON_DENSE_FROM if dense_from is None else dense_from
    om = fam.parameter_frequency[where]
    done = np.zeros(rho.size, dtype=bool)
    last = np.full(rho.size, np.inf)
    rho = rho.astype(complex).copy()
    kin = kernel_inputs(fam, where, lam, ab) if fam.harmonics == (1,) and _KERNEL is not None else None
    for it in range(NEWTON_MAX_ITER):
        act = np.nonzero(~done)[0]
        if act.size == 0:
            break
        # d/drho log of det S * prod (s_n - lambda_k) = det(pencil) / const: no poles
        if kin is not None:  # compiled recursion: cheaper than the dense solve at any batch size
            deriv = compiled_log_derivative(kin, act, rho[act], L)
            regular = np.isfinite(deriv)
        elif fam.harmonics == (1,) and it < dense_from:
            deriv, regular = tridiagonal_log_derivative(fam, where[act], lam[act], ab[act], rho[act], L)
        else:
            sm, dsm, _, _, pole_sum = _s_matrix(fam, where[act], lam[act], ab[act], rho[act], L)
            deriv, regular = _batched_trace_solve(sm, dsm) + pole_sum, np.ones(act.size, dtype=bool)
        with np.errstate(all="ignore"):
            step = np.where(regular, 1.0 / deriv, np.nan)
        bad = ~np.isfinite(step)
        step[bad] = 0.0
        scale = np.maximum(om[act], np.abs(rho[act]))
        # a step larger than Omega / 2 jumps between harmonic copies: the seed was not in the basin
        bad |= np.abs(step) > 0.5 * om[act]
        rho[act] -= step
        # quadratic convergence: the error after a step of relative size e is ~e^2 / (relative
        # distance to the nearest other root or pole), so e <= NEWTON_RTOL ends the iteration
        last[act] = np.abs(step) / scale
        conv = last[act] <= NEWTON_RTOL
        rho[act[bad]] = np.nan
        done[act[conv | bad]] = True
    ok = np.isfinite(rho) & (last <= NEWTON_ACCEPT_RTOL)
    return rho, ok


def kernel_inputs(fam, where, lam, ab):
    """Per-root arrays of the compiled kernels: Omega, lambda, the residues and the k = 1 coefficients.

    ``where`` (R,) is the speed index of each root and ``lam`` (R, 2n), ``ab`` (R, 2n, p, p)
    its modal factors (:func:`modal_factors` taken at ``where``). The arrays are contiguous
    and of the dtypes the C interface checks, so one call serves every Newton step.
    """
    # complex even where the modal factors are real (an overdamped mean system: eig returns float64)
    return (np.ascontiguousarray(fam.parameter_frequency[where], dtype=float),
            np.ascontiguousarray(lam, dtype=complex), np.ascontiguousarray(ab, dtype=complex),
            *(np.ascontiguousarray(x[where, 0], dtype=complex) for x in (fam.mass_k, fam.damping_k, fam.stiffness_k)))


def compiled_log_derivative(kin, idx, rho, L):
    """The compiled log-derivative (R,) of roots ``rho`` whose arrays are row ``idx`` of ``kin`` (:func:`kernel_inputs`).

    The same quantity as :func:`tridiagonal_log_derivative` (harmonics {1} only, equal to
    ~1e-9 relative), computed by :func:`compiled_kernel`, which must not be ``None``; a
    singular pivot gives a non-finite value.
    """
    out = np.empty(rho.size, dtype=complex)
    _KERNEL.log_derivative(np.ascontiguousarray(rho, dtype=complex), np.ascontiguousarray(idx, dtype=np.int64), *kin,
                           out, L, kin[1].shape[1], kin[3].shape[-1])
    return out


def _batched_trace_solve(sm, dsm):
    """tr(S^{-1} S') per matrix; singular matrices give NaN (their root is handled as failed)."""
    try:
        return np.trace(np.linalg.solve(sm, dsm), axis1=1, axis2=2)
    except np.linalg.LinAlgError:
        out = np.full(sm.shape[0], np.nan, dtype=complex)
        for j in range(sm.shape[0]):
            try:
                out[j] = np.trace(np.linalg.solve(sm[j], dsm[j]))
            except np.linalg.LinAlgError:
                continue  # exactly singular: stays NaN, the root is reported as not converged
        return out


def _tridiagonal_solve_ones(blk):
    """w (nb, p, 1, R) solving S w = 1 for the block-tridiagonal S of harmonics {1} (one inverse-iteration step).

    Block Thomas elimination with the blocks of :func:`_tridiagonal_blocks` (roots-last):
    at a root S is singular to Newton tolerance and w is its null vector up to that;
    O(nb p^3) per root instead of the dense O((nb p)^3) solve (measured: the dense build
    and solve were 60 % of the hyper-vector cost). A pivot that is exactly singular gives
    NaN (not certified).
    """
    c_all, b_all = blk["c"], blk["b"]
    nb = c_all.shape[0] + 1
    p, nr = c_all.shape[1], c_all.shape[-1]
    ones = np.ones((p, 1, nr), dtype=complex)
    dinv = [None]  # D_0 = I
    y = [ones]
    with np.errstate(all="ignore"):
        for n in range(1, nb):
            bn = b_all[n - 1]
            if n == 1:
                dinv.append(_inv_t(_eye_minus_t(_mm_t(bn, c_all[0]))))
                y.append(ones - _mm_t(bn, y[0]))
            else:
                dinv.append(_inv_t(_eye_minus_t(_mm_t(bn, _mm_t(dinv[-1], c_all[n - 1])))))
                y.append(ones - _mm_t(bn, _mm_t(dinv[-2], y[-1])))
        w = np.empty((nb, p, 1, nr), dtype=complex)
        nxt = _mm_t(dinv[-1], y[-1])
        w[-1] = nxt
        for n in range(nb - 2, -1, -1):
            z = y[n] - _mm_t(c_all[n], nxt)
            nxt = z if n == 0 else _mm_t(dinv[n], z)
            w[n] = nxt
    return w


def _tridiagonal_null_couplings(fam, where, lam, ab, rho, L):
    """f_n (R, nb, p) of the null vector w of the tridiagonal S, its squared spill (R,) and s (R, nb).

    f_n = E_1(s_{n-1}) w_{n-1} + E_{-1}(s_{n+1}) w_{n+1}; the spill is what flows out of
    the blocks |n| <= L (E_1(s_L) w_L and E_{-1}(s_{-L}) w_{-L}).
    """
    s, _, blk = _tridiagonal_blocks(fam, where, lam, ab, rho, L, derivative=False)
    w = _tridiagonal_solve_ones(blk)
    e_up, e_dn = blk["e_up"], blk["e_dn"]
    f = np.zeros_like(w)
    f[1:] += _mm_t(e_up[:-1], w[:-1])
    f[:-1] += _mm_t(e_dn[1:], w[1:])
    spill2 = _sum_abs2_t(_mm_t(e_up[-1], w[-1])) + _sum_abs2_t(_mm_t(e_dn[0], w[0]))
    return np.moveaxis(f[:, :, 0, :], -1, 0), spill2, s


def _dense_null_couplings(fam, where, lam, ab, rho, L):
    """:func:`_tridiagonal_null_couplings` for any harmonics, by a dense solve of S w = 1."""
    nb = 2 * L + 1
    p = fam.support.size
    sm, _, s, e, _ = _s_matrix(fam, where, lam, ab, rho, L, with_derivative=False)
    rhs = np.ones((rho.size, nb * p, 1), dtype=complex)
    with np.errstate(all="ignore"):
        try:
            w = np.linalg.solve(sm, rhs)[:, :, 0].reshape(rho.size, nb, p)
        except np.linalg.LinAlgError:
            w = np.full((rho.size, nb, p), np.nan, dtype=complex)
    # f_n = sum_{m != n} E_{n-m}(s_m) w_m
    f = np.zeros((rho.size, nb, p), dtype=complex)
    for k, (ek, _) in e.items():
        n_idx = np.arange(max(0, k), min(nb, nb + k))
        m_idx = n_idx - k
        if n_idx.size:
            f[:, n_idx] += (ek[:, m_idx] @ w[:, m_idx, :, None])[..., 0]
    spill2 = np.zeros(rho.size)
    for k, (ek, _) in e.items():
        m_out = np.array([m for m in range(nb) if not 0 <= m + k < nb], dtype=int)
        if m_out.size:
            spill2 += np.sum(np.abs(ek[:, m_out] @ w[:, m_out, :, None]) ** 2, axis=(1, 2, 3))
    return f, spill2, s


def hyper_vectors(fam, where, lam, b, ab, vy, rho, L):
    """First-order blocks u (R, nb, 2n), unit norm, from the null vector of S; and the spill.

    The spill is |sum of couplings into the blocks |n| > L| / |couplings inside|: zero means
    the truncated vector solves the untruncated Hill equations, i.e. it is an exact Floquet
    solution (the isotropic tube at L = 1) and its edge weight does not matter.
    """
    if fam.harmonics == (1,) and _KERNEL is not None:
        om, lam_c, ab_c, mk, ck, kk = kernel_inputs(fam, where, lam, ab)
        u = np.empty((rho.size, 2 * L + 1, 2 * fam.n_dof), dtype=complex)
        spill = np.empty(rho.size)
        _KERNEL.hyper_vectors(np.ascontiguousarray(rho), np.arange(rho.size, dtype=np.int64), om, lam_c, ab_c,
                              np.ascontiguousarray(b, dtype=complex), np.ascontiguousarray(vy, dtype=complex), mk,
                              ck, kk, u, spill, L,
                              lam.shape[1], fam.support.size, fam.n_dof)
        return u, spill
    null = _tridiagonal_null_couplings if fam.harmonics == (1,) else _dense_null_couplings
    f, spill2, s = null(fam, where, lam, ab, rho, L)
    with np.errstate(all="ignore"):  # non-finite vectors fail the certificate
        inside = np.sqrt(np.sum(np.abs(f) ** 2, axis=(1, 2)))
        spill = np.where(inside > 0, np.sqrt(spill2) / inside, 0.0)
        # v_n = -P_0(s_n)^{-1} Pi^T f_n
        inv = 1.0 / (s[:, :, None] - lam[:, None, :])  # (R, nb, 2n)
        coef = (f @ np.swapaxes(b, 1, 2)) * inv  # b_k . f_n / (s_n - lambda_k)
        v = -(coef @ vy)
        u = np.concatenate([v, s[:, :, None] * v], axis=-1)
        nrm = np.sqrt(np.sum(np.abs(u) ** 2, axis=(1, 2)))
        return u / nrm[:, None, None], spill


def _certify(rho, u, om, edge_tol=EDGE_RESOLVED_TOL, spill=None):
    """Per speed: max edge weight and the certificate. rho (S, m), u (S, m, nb, 2n), spill (S, m)."""
    bw = np.sqrt(np.sum(np.abs(u) ** 2, axis=3))  # (S, m, nb)
    edge = np.sqrt(bw[..., 0] ** 2 + bw[..., -1] ** 2)
    if spill is not None:  # exact solutions (no spill beyond the truncation) are resolved at any L
        edge = np.where(spill <= CERTIFY_RTOL, 0.0, edge)
    # exponents that cannot decide max Re rho need only EDGE_WARN_TOL: count them scaled down
    lead = np.max(rho.real, axis=1, keepdims=True)
    far = rho.real < lead - DECISIVE_MARGIN_PER_S
    max_edge = np.max(np.where(far, edge * (EDGE_RESOLVED_TOL / EDGE_WARN_TOL), edge), axis=1)
    scale = np.maximum(om, np.max(np.abs(rho), axis=1))
    d = rho[:, None, :] - rho[:, :, None]
    shift = np.rint(d.imag / om[:, None, None])
    dist = np.abs(d - 1j * shift * om[:, None, None])
    m = rho.shape[1]
    dist[:, np.arange(m), np.arange(m)] = np.inf
    close = dist <= COPY_RTOL * scale[:, None, None]
    u0 = np.swapaxes(np.sum(u, axis=2), 1, 2)  # (S, 2n, modes)
    ok = (max_edge <= edge_tol) & (_cond2(u0) < CERTIFY_COND_MAX)
    for k in np.nonzero(ok & np.any(close, axis=(1, 2)))[0]:  # the vector test only where it can decide
        ok[k] = _distinct_classes(rho[k], u[k], om[k], scale[k], close[k], shift[k])
    ok &= _conjugate_closed(rho, om, scale)
    return ok, max_edge


def _conjugate_closed(rho, om, scale):
    """Per speed: every conj(rho_i) is some rho_j + i m Omega within COPY_RTOL x scale (rho (S, m))."""
    d = np.conj(rho)[:, :, None] - rho[:, None, :]
    dist = np.abs(d - 1j * np.rint(d.imag / om[:, None, None]) * om[:, None, None])
    return np.all(np.min(dist, axis=2) <= COPY_RTOL * scale[:, None], axis=1)


def _cond2(a):
    """2-norm condition numbers of a stack of square matrices (inf where singular or not finite).

    Decided first from the 1-norm condition kappa_1 = |A|_1 |A^-1|_1, half the cost of the
    SVD (measured at 20 x 20 complex: 17 vs 33 us): kappa_1 / n <= kappa_2 <= n kappa_1, so
    where n kappa_1 < CERTIFY_COND_MAX or kappa_1 / n >= CERTIFY_COND_MAX the certificate's
    comparison has the same outcome as with kappa_2, and that bound is returned; the SVD is
    taken only for the matrices in between (none on the glider maps).
    """
    n = a.shape[-1]
    out = np.full(a.shape[0], np.inf)
    fin = np.nonzero(np.all(np.isfinite(a), axis=(1, 2)))[0]
    if fin.size == 0:
        return out
    x = a[fin]
    with np.errstate(all="ignore"):
        try:
            inv = np.linalg.inv(x)
        except np.linalg.LinAlgError:  # an exactly singular matrix in the stack: one by one
            inv = np.array([_inv_or_nan(y) for y in x])
        k1 = np.max(np.sum(np.abs(x), axis=1), axis=1) * np.max(np.sum(np.abs(inv), axis=1), axis=1)
    k1 = np.where(np.isfinite(k1), k1, np.inf)
    lo, hi = k1 / n, k1 * n
    out[fin] = np.where(hi < CERTIFY_COND_MAX, hi, np.where(lo >= CERTIFY_COND_MAX, lo, np.nan))
    mid = fin[np.isnan(out[fin])]
    if mid.size:
        with np.errstate(all="ignore"):
            out[mid] = np.linalg.cond(a[mid])
    return out


def _inv_or_nan(y):
    try:
        return np.linalg.inv(y)
    except np.linalg.LinAlgError:
        return np.full_like(y, np.nan)


def _distinct_classes(rho, u, om, scale, close, shift) -> bool:
    """Whether roots closer than COPY_RTOL x scale (modulo i Omega) are still distinct Floquet classes.

    Two roots of one shift (m = 0) are the same root. Roots a whole copy apart (m != 0) are
    copies of one class only if their shifted hyper-vectors agree -- the robust rule of the
    dense solve (:func:`linear_models.hill.copy_matrix`, same constants); otherwise they
    are two classes that happen to lie close (measured: classes 0.014-0.02 1/s apart at
    300-650 rpm on the anisotropic tube, within 1e-5 x the largest |rho|, sent those speeds
    to the dense solve). cond U(0) does not replace this test: a copy two blocks apart left
    cond U(0) at 2.8e6, below CERTIFY_COND_MAX. Pairs more than 2L copies apart, which the
    copy rule does not compare, are distinct: every root is re-centred on its heaviest block
    (:func:`_solve_roots`), so two representatives of one class are the same copy (m = 0).
    """
    from .hill import copy_matrix

    if np.any(close & (shift == 0)):
        return False
    copy = copy_matrix(rho, u, float(om), (u.shape[1] - 1) // 2, float(scale))
    return not np.any(copy & close)


def _solve_roots(fam, where, modal, rho0, L):
    """Newton + re-centering on the best-resolved copy for the roots seeded at ``rho0`` (speed index ``where``)."""
    lam, a, b, ab, vy, _ = modal
    n2 = lam.shape[1]
    lam_r, b_r, ab_r, vy_r = lam[where], b[where], ab[where], vy[where]
    rho, conv = _newton(fam, where, lam_r, ab_r, rho0, L)
    u = np.full((rho.size, 2 * L + 1, n2), np.nan, dtype=complex)
    spill = np.full(rho.size, np.inf)
    # a speed with a root that did not converge is not certified: no vectors for its other roots
    good = np.nonzero(conv & ~np.isin(where, where[~conv]))[0]
    if good.size:
        ug, sg = hyper_vectors(fam, where[good], lam_r[good], b_r[good], ab_r[good], vy_r[good], rho[good], L)
        # the copy rho + i m Omega has u'_l = u_{l+m}: move the heaviest block to the centre
        m = np.argmax(np.sum(np.abs(ug) ** 2, axis=2), axis=1) - L
        mv = np.nonzero(m != 0)[0]
        if mv.size:
            gi = good[mv]
            r2, c2 = _newton(fam, where[gi], lam_r[gi], ab_r[gi],
                             rho[gi] + 1j * m[mv] * fam.parameter_frequency[where[gi]], L, dense_from=0)
            rho[gi], conv[gi] = r2, c2
            ok2 = np.nonzero(c2)[0]
            if ok2.size:
                ug[mv[ok2]], sg[mv[ok2]] = hyper_vectors(fam, where[gi[ok2]], lam_r[gi[ok2]], b_r[gi[ok2]],
                                                          ab_r[gi[ok2]], vy_r[gi[ok2]], r2[ok2], L)
        u[good], spill[good] = ug, sg
    return rho, conv, u, spill


# A seed whose imaginary part, folded modulo Omega, lies within this fraction of Omega of
# 0 or Omega / 2 may be a self-conjugate class (a real multiplier: principal resonance,
# overdamped mode); a speed with such a seed is solved for all 2n roots. Exactly
# self-conjugate roots sit there to round-off (~1e-12 Omega); 1e-6 leaves margin, and a
# wrongly split speed only costs a fallback (its conjugate copies fail the distinct-class test).
SELF_CONJUGATE_RTOL = 1e-6


def _conjugate_pairs(rho0, om):
    """Per speed, which seeds to solve and the conjugate partner of the others.

    The truncated Hill problem of a real system is invariant under rho -> conj(rho) with
    blocks u_n -> conj(u_{-n}) (s_n -> conj(s_{-n}), E_k -> E_{-k} = conj(E_k)), so the
    roots come in conjugate classes and half of them give the rest. Returns ``solve``
    (S, 2n) bool and ``partner`` (S, 2n) int: for an unsolved seed, the solved seed whose
    conjugate it is (modulo i Omega). A speed whose seeds do not split into two halves
    paired one to one (self-conjugate seeds, an odd split) is solved whole.
    """
    ns, n2 = rho0.shape
    om = om[:, None]
    f = rho0.imag - om * np.rint(rho0.imag / om)  # folded into [-Omega/2, Omega/2]
    edge = np.minimum(np.abs(f), 0.5 * om - np.abs(f))
    pos, neg = f > 0, f < 0
    solve = np.ones((ns, n2), dtype=bool)
    partner = np.full((ns, n2), -1)
    split = np.nonzero(np.all(edge > SELF_CONJUGATE_RTOL * om, axis=1) & (pos.sum(axis=1) == n2 // 2)
                       & np.all(pos | neg, axis=1) & (n2 % 2 == 0))[0]
    if split.size == 0:
        return solve, partner
    half = n2 // 2
    order = np.argsort(~pos[split], axis=1, kind="stable")  # per speed: its positive seeds, then the negative
    p_idx, q_idx = order[:, :half], order[:, half:]
    rows = split[:, None]
    d = rho0[rows, q_idx][:, :, None] - np.conj(rho0[rows, p_idx])[:, None, :]  # (S', n, n)
    w = om[split][:, :, None]
    best = np.argmin(np.abs(d - 1j * w * np.rint(d.imag / w)), axis=2)
    one_to_one = np.all(np.sort(best, axis=1) == np.arange(half), axis=1)
    ok, q_ok = split[one_to_one], q_idx[one_to_one]
    solve[ok[:, None], q_ok] = False
    partner[ok[:, None], q_ok] = np.take_along_axis(p_idx[one_to_one], best[one_to_one], axis=1)
    return solve, partner


def _solve_conjugate_half(fam, idx, modal, rho0, L, halve=True):
    """:func:`_solve_roots` for the speeds ``idx`` (seeds rho0 (S, 2n)), half of each speed by conjugation.

    Also returns which speeds were split (``halve`` False: none).
    """
    ns, n2 = rho0.shape
    if halve:
        solve, partner = _conjugate_pairs(rho0, fam.parameter_frequency[idx])
    else:
        solve, partner = np.ones((ns, n2), dtype=bool), np.full((ns, n2), -1)
    sel = solve.ravel()
    r_s, c_s, u_s, sp_s = _solve_roots(fam, np.repeat(idx, n2)[sel], modal, rho0.ravel()[sel], L)
    rho = np.full(ns * n2, np.nan, dtype=complex)
    conv = np.zeros(ns * n2, dtype=bool)
    u = np.full((ns * n2,) + u_s.shape[1:], np.nan, dtype=complex)
    spill = np.full(ns * n2, np.inf)
    rho[sel], conv[sel], u[sel], spill[sel] = r_s, c_s, u_s, sp_s
    ri, ci = np.nonzero(~solve)
    src, dst = ri * n2 + partner[ri, ci], ri * n2 + ci
    rho[dst], conv[dst], spill[dst] = np.conj(rho[src]), conv[src], spill[src]
    u[dst] = np.conj(u[src][:, ::-1, :])
    return rho, conv, u, spill, ~np.all(solve, axis=1)


def _solve_and_certify(fam, idx, modal, rho0, L, edge_tol, halve):
    """Roots (S, 2n), converged (S,), certified (S,), max edge weight (S,) and split-by-conjugation (S,)."""
    n2 = rho0.shape[1]
    rho, conv, u, spill, split = _solve_conjugate_half(fam, idx, modal, rho0, L, halve)
    spill = spill.reshape(idx.size, n2)
    rho = rho.reshape(idx.size, n2)
    conv = conv.reshape(idx.size, n2).all(axis=1)
    u = u.reshape(idx.size, n2, 2 * L + 1, n2)
    cert = np.zeros(idx.size, dtype=bool)
    max_edge = np.full(idx.size, np.inf)
    g = np.nonzero(conv)[0]
    if g.size:
        cert[g], max_edge[g] = _certify(rho[g], u[g], fam.parameter_frequency[idx[g]], edge_tol, spill[g])
    return rho, conv, cert, max_edge, split


def tracked_exponents(fam: CoefficientFamily, harmonics: int, seeds: np.ndarray | None = None,
                      modal=None, edge_tol: float = EDGE_RESOLVED_TOL) -> TrackedExponents:
    """All 2n Floquet exponents per speed of ``fam`` by the reduced Newton solve.

    Parameters
    ----------
    fam : the speeds (any order; they are solved independently).
    harmonics : Hill truncation L >= 1.
    seeds : optional (S, 2n) complex start values (continuation from a neighbouring speed);
        default: time-invariant eigenvalues plus the second-order harmonic shift.
    modal : the modal factors of ``fam`` (:func:`modal_factors`, e.g. from a previous call); computed when None.
    edge_tol : largest edge weight the certificate accepts.

    Returns
    -------
    :class:`TrackedExponents`; ``certified`` False marks speeds the caller must solve densely.
    """
    L = int(harmonics)
    ns = fam.parameter_frequency.size
    n2 = 2 * fam.n_dof
    modal = modal_factors(fam) if modal is None else modal
    lam, a, b, ab, vy, ok_modal = modal
    idx = np.nonzero(ok_modal)[0]
    ex_all = np.full((ns, n2), np.nan, dtype=complex)
    cert_all, edge_all, mre_all = np.zeros(ns, dtype=bool), np.full(ns, np.inf), np.full(ns, np.nan)
    if idx.size == 0:
        return TrackedExponents(ex_all, cert_all, edge_all, mre_all, L)
    where = np.repeat(idx, n2)
    if seeds is None:
        rho0 = _second_order_seed(fam, where, lam[where], a[where], b[where], ab[where],
                                  np.tile(np.arange(n2), idx.size))
    else:
        rho0 = np.asarray(seeds, dtype=complex)[idx].reshape(-1)
    rho0 = rho0.reshape(idx.size, n2)
    rho, conv, cert, max_edge, split = _solve_and_certify(fam, idx, modal, rho0, L, edge_tol, halve=True)
    redo = np.nonzero(split & ~cert)[0]
    if redo.size:  # a half whose conjugates are not distinct (e.g. a pair turned self-conjugate): all 2n roots
        rho[redo], conv[redo], cert[redo], max_edge[redo], _ = _solve_and_certify(
            fam, idx[redo], modal, rho0[redo], L, edge_tol, halve=False)
    ex_all[idx], cert_all[idx], edge_all[idx] = rho, cert, max_edge
    with np.errstate(invalid="ignore"):
        mre_all[idx] = np.where(conv, np.nanmax(np.where(np.isfinite(rho), rho.real, np.nan), axis=1), np.nan)
    return TrackedExponents(ex_all, cert_all, edge_all, mre_all, L)


# A certified point whose largest edge weight is below this tries the next smaller L at the
# next speed (edge weights fall roughly geometrically with L, measured factor 10-100 per
# step for the glider, so one step down stays below EDGE_RESOLVED_TOL).
LOWER_EDGE = 1e-4
# After a smaller L failed the edge criterion, it is not tried again for this many speeds
# (the isotropic tube has edge weight 0 at L = 2 but needs L = 2: without the pause every
# speed would be solved twice).
RETRY_LOWER_AFTER = 32


@dataclass(frozen=True)
class SweepRow:
    """Hill exponents along one ascending speed row (see :func:`hill_sweep`).

    Attributes
    ----------
    max_real_exponent : (S,) max Re rho, 1/s.
    harmonics : (S,) truncation L used at each speed.
    tracked : (S,) True where the certified reduced solve was used, False where dense.
    exponents : (S, 2n) complex exponents (one per Floquet class), 1/s.
    failures : (speed index, message) of points whose dense solve raised (value NaN).
    """

    max_real_exponent: np.ndarray
    harmonics: np.ndarray
    tracked: np.ndarray
    exponents: np.ndarray
    failures: tuple = ()


def predict_exponents(hist, om):
    """Lagrange extrapolation in Omega of the last exponents to Omega = ``om`` (linear for two): the seeds of the sweep.

    ``om`` may be a column (B, 1) of speeds: the result is then (B, 2n) (one row per speed).

    ``hist`` holds (exponents, Omega) of the last speeds, newest first (None where absent).
    The increments are taken modulo i Omega first (re-centring may have moved a root by a
    whole copy), so the extrapolation follows each class smoothly. The sweep keeps two
    speeds: quadratic extrapolation measured worse on the anisotropic map (11 % more Newton
    steps, 2.6x more dense fallbacks), as the classes bend sharply near resonances.
    """
    h = [x for x in hist if x is not None]
    if len(h) == 1:
        return h[0][0]
    base = h[0][0]
    pts = [(np.zeros_like(base), h[0][1])]
    for ex, w in h[1:]:
        d = ex - base
        pts.append((d - 1j * om * np.rint(d.imag / om), w))
    out = np.zeros_like(base)
    for i, (yi, wi) in enumerate(pts):
        li = 1.0
        for j, (_, wj) in enumerate(pts):
            if j != i:
                li *= (om - wj) / (wi - wj)
        out = out + li * yi
    return base + out


def take_modal_factors(modal, idx):
    """The modal factors (:func:`modal_factors`) of the speeds ``idx`` only, for a sub-family ``fam.take(idx)``."""
    return tuple(x[idx] for x in modal)


# Rungs of the truncation ladder solved densely at a row's first speed; higher L are
# reached by the tracked solve from the last dense rung's exponents (see _Sweep.start).
START_DENSE_RUNGS = 2

# Speeds a row advances per lock-step call, at most. A row's block doubles after each fully
# certified block (1, 2, 4, ... MAX_BLOCK) and drops to 1 at the first uncertified speed,
# which is then retried from its certified predecessor: far from resonances one call
# serves MAX_BLOCK speeds of every row (numpy call overhead, not arithmetic, dominated the
# one-speed steps: 12 rows x 20 roots per call), near them the sweep is the one-speed
# continuation. Linear extrapolation over 8 speeds of the 400-speed grid (44 rpm) still
# lands in Newton's basin away from resonances (measured on the anisotropic map).
MAX_BLOCK = 8


class _Sweep:
    """State of a lock-step sweep over rows (all rows batched, each advancing by adaptive blocks)."""

    def __init__(self, fams, ladder, edge_tol, reduced):
        self.ladder = tuple(ladder)
        self.edge_tol, self.reduced = edge_tol, reduced
        self.failures = [[] for _ in fams]
        self.n_rows, self.n_speeds = len(fams), fams[0].parameter_frequency.size
        self.big = CoefficientFamily.concat(fams)
        self.modal = modal_factors(self.big) if reduced else None
        n2 = 2 * self.big.n_dof
        shape = (self.n_rows, self.n_speeds)
        self.mre = np.full(shape, np.nan)
        self.lused = np.zeros(shape, dtype=int)
        self.tracked = np.zeros(shape, dtype=bool)
        self.ex = np.full(shape + (n2,), np.nan, dtype=complex)
        self.lcur = [self.ladder[0]] * self.n_rows
        self.floor = [(self.ladder[0], 0)] * self.n_rows  # (lowest L worth trying, from speed index)
        self.hist = [(None, None)] * self.n_rows
        self.pos = [1] * self.n_rows  # next speed index of each row
        self.block = [1] * self.n_rows
        self.retry = [None] * self.n_rows  # seeds for re-solving speed pos at a higher L

    def dense(self, r, j, start_l, rungs=None):
        """hill_auto at speed j of row r from L = start_l, on at most ``rungs`` rungs of the ladder.

        The result is stored, unless the ladder was cut short and left it unresolved: then
        it is returned, for the tracked solve to climb from (None otherwise).
        """
        from .hill import hill_auto, is_resolved

        lad = tuple(L for L in self.ladder if L >= start_l) or self.ladder[-1:]
        cut = rungs is not None and len(lad) > rungs
        try:
            res = hill_auto(self.big.system(r * self.n_speeds + j), ladder=lad[:rungs] if cut else lad,
                            diagnostics=False)
        except (ValueError, np.linalg.LinAlgError) as exc:  # a singular point: recorded, the sweep goes on
            self.failures[r].append((j, str(exc)))
            self.hist[r] = (None, None)
            return None
        self.hist[r] = ((res.exponents, float(self.big.parameter_frequency[r * self.n_speeds + j])), None)
        if cut and not is_resolved(res):
            return res
        self._store(r, j, res.exponents, res.max_real_exponent, res.harmonics, False)
        return None

    def _store(self, r, j, ex, mre, L, tracked):
        self.ex[r, j], self.mre[r, j], self.lused[r, j], self.tracked[r, j] = ex, mre, L, tracked
        self.lcur[r] = L

    def _dense_at_pos(self, r):
        self.dense(r, self.pos[r], self.lcur[r])
        self.pos[r] += 1
        self.block[r], self.retry[r] = 1, None

    def step(self):
        """One lock-step round: every unfinished row advances by its block (one call per L)."""
        om = self.big.parameter_frequency
        by_l: dict[int, list] = {}
        for r in range(self.n_rows):
            if self.pos[r] >= self.n_speeds:
                continue
            if not self.reduced or self.hist[r][0] is None:
                self._dense_at_pos(r)
                continue
            if self.retry[r] is not None:
                js, sd = [self.pos[r]], [self.retry[r]]
            else:
                js = list(range(self.pos[r], min(self.pos[r] + self.block[r], self.n_speeds)))
                oms = om[r * self.n_speeds + np.array(js)][:, None]
                sd = list(np.broadcast_to(predict_exponents(self.hist[r], oms), (len(js), self.ex.shape[-1])))
            by_l.setdefault(self.lcur[r], []).append((r, js, sd))
        for L, items in by_l.items():
            idx = np.array([r * self.n_speeds + j for r, js, _ in items for j in js])
            seeds = np.array([x for _, _, sd in items for x in sd])
            tr = tracked_exponents(self.big.take(idx), L, seeds=seeds, modal=take_modal_factors(self.modal, idx),
                                   edge_tol=self.edge_tol)
            k0 = 0
            for r, js, _ in items:
                self._after(r, js, L, tr, k0)
                k0 += len(js)

    def _after(self, r, js, L, tr, k0):
        """Accept the certified leading speeds of row r's block; decide how the row continues."""
        li = self.ladder.index(L) if L in self.ladder else 0
        self.retry[r] = None
        for n, j in enumerate(js):
            k = k0 + n
            if not tr.certified[k]:
                break
            self._store(r, j, tr.exponents[k], tr.max_real_exponent[k], L, True)
            om_j = float(self.big.parameter_frequency[r * self.n_speeds + j])
            prev = self.hist[r][0]
            if prev is not None and prev[1] == om_j:  # the unresolved dense start at this speed (_Sweep.start)
                prev = self.hist[r][1]
            self.hist[r] = ((tr.exponents[k], om_j), prev)
            floor_l, since = self.floor[r]
            if j - since >= RETRY_LOWER_AFTER:
                floor_l = self.ladder[0]
            if tr.max_edge_weight[k] < LOWER_EDGE and li > 0 and self.ladder[li - 1] >= floor_l:
                self.lcur[r] = self.ladder[li - 1]
        else:
            self.pos[r] = js[-1] + 1
            self.block[r] = min(2 * self.block[r], MAX_BLOCK)
            return
        self.pos[r], self.block[r] = j, 1
        if np.isfinite(tr.max_edge_weight[k]) and tr.max_edge_weight[k] > self.edge_tol and li + 1 < len(self.ladder):
            # resolved roots, edge weight too large: the same speed at the next L from these roots
            self.lcur[r] = self.ladder[li + 1]
            self.floor[r] = (self.ladder[li + 1], j)
            self.retry[r] = tr.exponents[k]
        elif n == 0:
            self._dense_at_pos(r)
        # else: retried next round from its certified predecessor (a one-speed step)

    def start(self, r):
        """The first speed of row r: dense on the first rungs of the ladder, tracked from there up.

        Neither the second-order seeds nor a neighbouring row's exponents certify there
        (measured: the strongly coupled high modes land on copies of other classes), so the
        first speed is dense -- but only up to START_DENSE_RUNGS rungs: if those leave the
        edge weights unresolved, their exponents seed the tracked solve at the next L (the
        in-sweep ladder climb). The dense solve grows like (2L + 1)^3 (measured: the L = 3
        and 4 rungs were 3/4 of a first speed's ~30 ms on the anisotropic tube); a tracked
        start that fails its certificate is solved densely from that L after all.
        """
        res = self.dense(r, 0, self.ladder[0], START_DENSE_RUNGS if self.reduced else None)
        if res is not None:  # unresolved on the dense rungs: the tracked solve climbs from its exponents
            self.pos[r], self.lcur[r], self.retry[r] = 0, self.ladder[START_DENSE_RUNGS], res.exponents

    def run(self):
        for r in range(self.n_rows):
            self.start(r)
        while any(p < self.n_speeds for p in self.pos):
            self.step()


def reducible(fam: CoefficientFamily) -> bool:
    """True if the reduced solve applies: periodic terms on at most REDUCED_MAX_FRACTION of the DOFs."""
    return bool(fam.harmonics) and 0 < fam.support.size <= REDUCED_MAX_FRACTION * fam.n_dof


def _ladder(harmonics):
    from .hill import EDGE_WARN_TOL, HARMONICS_LADDER

    if harmonics is None:
        return HARMONICS_LADDER, EDGE_RESOLVED_TOL
    # a fixed L is the caller's choice: certify up to the edge weight hill_many warns at
    return (int(harmonics),), EDGE_WARN_TOL


def hill_sweep(fams, harmonics: int | None = None, *, reduced: bool = True) -> list[SweepRow]:
    """Robust Hill max Re rho along ascending speed rows, tracked where certified.

    Parameters
    ----------
    fams : sequence of :class:`CoefficientFamily`, one per row, all with the same number
        of speeds (ascending) and the same size / harmonics / support.
    harmonics : fixed truncation L, or None to choose it per point from the edge-weight
        criterion (ladder :data:`linear_models.hill.HARMONICS_LADDER`).
    reduced : False solves every point densely (for families that are not :func:`reducible`).

    Notes
    -----
    The first speed of a row is solved densely (:func:`linear_models.hill.hill_auto`).
    Each row then advances by blocks of up to MAX_BLOCK speeds: every speed of a block
    starts Newton from the last two certified exponents extrapolated linearly, re-centres
    every root on its best-resolved copy, and the block is accepted up to its first speed
    without the certificate of :func:`tracked_exponents`. That speed is retried alone
    from its certified predecessor; if it still fails, a root set that is resolved but has
    an edge weight above the tolerance is retried with the next L, anything else (a
    parametric-resonance tie, a failed Newton) is solved densely and re-seeds the
    tracking. All rows advance together, one call per L in use, so each numpy call serves
    every row; a row's results do not depend on the other rows of the sweep.
    """
    ladder, edge_tol = _ladder(harmonics)
    sw = _Sweep(list(fams), ladder, edge_tol, reduced)
    sw.run()
    return [SweepRow(sw.mre[r], sw.lused[r], sw.tracked[r], sw.ex[r], tuple(sw.failures[r]))
            for r in range(sw.n_rows)]


def resolve_at(fam: CoefficientFamily, seeds: np.ndarray, harmonics_seed: int, harmonics: int | None) -> float:
    """max Re rho of a one-speed family: tracked from ``seeds`` if certified, else dense.

    Used for the band-edge refinement next to a swept grid point (``seeds`` are its
    exponents, ``harmonics_seed`` its L). See :func:`resolve_many`.
    """
    return float(resolve_many(fam, np.asarray(seeds)[None, :], [harmonics_seed], harmonics)[0])


def resolve_many(fam: CoefficientFamily, seeds: np.ndarray, harmonics_seed, harmonics: int | None,
                 alt_seeds: np.ndarray | None = None) -> np.ndarray:
    """max Re rho (S,) of every speed of ``fam``: tracked if certified, else dense (``hill_auto``).

    Parameters
    ----------
    seeds : (S, 2n) start exponents (e.g. of the nearest swept grid point).
    harmonics_seed : (S,) the L of those exponents; the solve starts at max(L, ladder[0]).
    harmonics : fixed L, or None for the edge-weight ladder.
    alt_seeds : optional (S, 2n) second start (the other neighbouring grid point), tried
        before the dense solve when the first is not certified for a reason other than its
        edge weight (a pair of classes that merged or split between the grid point and here).

    Notes
    -----
    A resolved root set whose edge weight exceeds the tolerance climbs the ladder from its
    own roots, as in :func:`hill_sweep`. All speeds that need the same L share one call.
    A dense solve that raises propagates (the caller decides what a failed point means).
    """
    from .hill import hill_auto

    ladder, edge_tol = _ladder(harmonics)
    ns = fam.parameter_frequency.size
    out = np.full(ns, np.nan)
    start = [max(int(h), ladder[0]) for h in np.broadcast_to(np.asarray(harmonics_seed), (ns,))]
    attempts = [np.asarray(seeds, dtype=complex)]
    if alt_seeds is not None:
        attempts.append(np.asarray(alt_seeds, dtype=complex))
    dense = []
    pending = []
    for i in range(ns):
        if reducible(fam) and np.all(np.isfinite(attempts[0][i])):
            pending.append((i, start[i], attempts[0][i], 0))
        else:
            dense.append((i, start[i]))
    modal = modal_factors(fam) if pending else None
    while pending:
        by_l: dict[int, list] = {}
        for item in pending:
            by_l.setdefault(item[1], []).append(item)
        pending = []
        for L, items in by_l.items():
            ix = np.array([it[0] for it in items])
            tr = tracked_exponents(fam.take(ix), L, seeds=np.array([it[2] for it in items]),
                                   modal=take_modal_factors(modal, ix), edge_tol=edge_tol)
            for k, (i, _, _, att) in enumerate(items):
                li = ladder.index(L) if L in ladder else len(ladder) - 1
                if tr.certified[k]:
                    out[i] = tr.max_real_exponent[k]
                elif np.isfinite(tr.max_edge_weight[k]) and tr.max_edge_weight[k] > edge_tol and li + 1 < len(ladder):
                    pending.append((i, ladder[li + 1], tr.exponents[k], att))
                elif att + 1 < len(attempts) and np.all(np.isfinite(attempts[att + 1][i])):
                    pending.append((i, L, attempts[att + 1][i], att + 1))
                else:
                    dense.append((i, L))
    for i, L in dense:
        lad = tuple(x for x in ladder if x >= L) or ladder[-1:]
        out[i] = hill_auto(fam.system(i), ladder=lad, diagnostics=False).max_real_exponent
    return out
