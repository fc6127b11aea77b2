"""Identification of Floquet multipliers from a stroboscopically sampled free response.

A linear periodic system with period ``T_P`` (for the two-blade rotor ``T_P = pi / omega``)
maps its state over one period by the monodromy matrix ``C``::

    x_{k+1} = C x_k,      x_k = x(t0 + k T_P).

The eigenvalues ``mu`` of ``C`` are the characteristic (Floquet) multipliers, independent of
the sampling phase ``t0`` (``C(t0)`` is similar to ``C(0)``); the characteristic exponents
are ``rho = ln(mu) / T_P`` in 1/s, ``Re rho = ln|mu| / T_P`` and ``Im rho`` defined only modulo
``Omega_P = 2 pi / T_P`` (the principal branch ``(-Omega_P/2, Omega_P/2]`` is returned).

This module estimates them from simulated or measured response data:

* :func:`identify_from_states` -- full state observed (e.g. the 20 states of the 10-DOF beam):
  least-squares DMD ``C = Y X^+`` over one or several trajectories, with SVD truncation.
* :func:`identify_through_channels` -- the state observed through a modal basis (a few
  modal coordinates and their velocities, e.g. of a fine-mesh tube): full-state DMD of the
  projected states, the modes expanded back to the full state.
* :func:`identify_from_outputs` -- only a few output channels observed ("as measured"):
  block-Hankel embedding and the Eigensystem Realization Algorithm (ERA, Juang & Pappa 1985)
  for a free response.
* :func:`match_exponents` -- one-to-one assignment of identified to predicted exponents on the
  complex plane of the multipliers.
* :func:`richardson` -- step-size (Richardson) extrapolation of an exponent.

Model-order rule (both identification functions, unless the order is given)
----------------------------------------------------------------------------
With ``s_0 >= s_1 >= ...`` the singular values of the (scaled) data matrix
(:func:`select_model_order`):

1. Threshold. ``t = rank_rtol * s_0`` (default ``rank_rtol = 1e-10``: far above the
   double-precision round-off of the SVD, far below any physically excited mode). For ERA,
   whose Hankel matrix has more rows than modes, the noise floor is estimated by the median
   singular value and ``t = max(t, noise_floor_factor * median(s))`` (default factor 10; the
   largest singular value of a noise-only matrix of this aspect ratio is ~2 median). The
   order is ``r = #{s_i > t}``.
2. Gap. Only if the relative threshold is the active one (no noise floor: noise-free or
   round-off-level data), the order is cut at the *last* ratio ``s_i / s_{i+1} >= gap_ratio``
   (default ``1e6``) with ``i < r``: the step down to a round-off or integration-error floor.
   Taking the last (not the largest) gap keeps weakly excited modes that lie below a strongly
   growing one (a mode that grows by 1.05 per period dominates a long run by orders of
   magnitude).

When the full state of an ``n``-state system is observed from several independent initial
conditions, ``X`` has full rank and the order is ``n``. With noisy data the rule keeps the
modes above the noise; noise-dominated modes that slip through are recognisable by large
``exponent_errors``.

Error estimate
--------------
The fit ``A = Y_r X_r^+`` (in the reduced coordinates) is an ordinary least-squares problem.
With the residual ``R = Y_r - A X_r``, its row covariance ``S = R R^T / (M - r)`` (``M``
snapshot pairs, ``r`` model order) and ``G = (X_r X_r^T)^{-1}``, the error ``dA`` has
covariance ``S (x) G`` (Kronecker: rows correlated by ``S``, columns by ``G``); the
first-order eigenvalue perturbation ``d mu_i = l_i^H dA r_i / (l_i^H r_i)`` (left / right
eigenvectors) then has standard deviation::

    std(mu_i) = sqrt(l_i^H S l_i) sqrt(r_i^H G r_i) / |l_i^H r_i|

to which a round-off floor ``eps * cond(X_r) * ||A|| * kappa_i`` is added
(``kappa_i = ||l_i|| ||r_i|| / |l_i^H r_i|``). The exponent standard error is
``std(mu_i) / (|mu_i| T_P)`` in 1/s (it also bounds the error of ``Re rho`` to first order).
This is a *one-sigma* estimate of the random error; it neglects the bias of least squares
when the regressors ``X`` are noisy as well (errors in variables, relative size
``~ noise^2 / signal^2``; use ``method="tls"`` in :func:`identify_from_states` to remove it)
and, for ERA, the correlation between overlapping Hankel columns.

All functions are pure (no I/O, no printing); invalid input raises :class:`IdentificationError`.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass
import numpy as np
from scipy import linalg as sla
from scipy.optimize import linear_sum_assignment

from physical_description.results import complex_pairs

__all__ = [
    "IdentificationError",
    "IdentificationResult",
    "Matching",
    "identify_from_states",
    "identify_through_channels",
    "identify_from_outputs",
    "match_exponents",
    "richardson",
    "select_model_order",
]


class IdentificationError(ValueError):
    """The identification input is unusable (shapes, non-finite values, too few samples)."""


# Default relative singular-value threshold of the model-order rule: well above the
# round-off floor of an SVD in double precision (~1e-15 relative), well below any mode
# that is physically excited in a simulation.
DEFAULT_RANK_RTOL = 1e-10
# Default minimum ratio s_i / s_{i+1} that counts as the step down to a round-off /
# integration-error floor: larger than the amplitude ratios of physically excited modes in
# typical runs, much smaller than the ~1e10 step to double-precision round-off.
DEFAULT_GAP_RATIO = 1e6
# Default factor above the median Hankel singular value (noise-floor estimate) for ERA;
# the largest singular value of a pure-noise Hankel matrix is ~2x its median.
DEFAULT_NOISE_FLOOR_FACTOR = 10.0
# Relative residual ||Y - C X|| / ||Y|| above which a fit is flagged ``success=False``
# (a linear time-periodic free response fitted with the right order leaves only noise and
# integration error, typically far below 1 %).
DEFAULT_MAX_RESIDUAL = 0.05
# Default number of Hankel rows times channels for ERA when neither order nor rows are given:
# room for a 20-state model plus as many noise directions, for a clear singular-value gap.
_DEFAULT_HANKEL_SIZE = 80


# --------------------------------------------------------------------------------------
# Result types
# --------------------------------------------------------------------------------------
def _cplx_matrix(a: np.ndarray) -> list[list[list[float]]]:
    return [complex_pairs(row) for row in np.asarray(a, dtype=complex)]


@dataclass(frozen=True)
class IdentificationResult:
    """Identified Floquet multipliers and exponents.

    Attributes
    ----------
    method : ``"dmd-ls"``, ``"dmd-tls"`` or ``"era"``.
    period_s : sampling period = parameter period T_P, s.
    multipliers : identified multipliers mu, complex, sorted by decreasing |mu|
        (i.e. decreasing Re rho), positive imaginary part first within a conjugate pair.
    exponents : rho = ln(mu) / T_P, 1/s, principal branch Im in (-pi/T_P, pi/T_P].
    multiplier_errors : one-sigma first-order error estimate of each mu (see module doc).
    exponent_errors : one-sigma error estimate of each rho, 1/s (= multiplier_errors / (|mu| T_P)).
    max_real_exponent : max Re rho, 1/s (the stability indicator: > 0 is unstable).
    model_order : number of identified multipliers r.
    singular_values : all singular values of the (scaled) data matrix used for the order
        selection (state snapshot matrix X, or block-Hankel matrix H0 for ERA).
    residual : relative one-step residual ||Y - C X||_F / ||Y||_F in the scaled coordinates
        (for ERA: of the shifted Hankel matrix, ||H1 - O A Q|| / ||H1||).
    system_matrix : the identified one-period map. For states: an n x n estimate of the
        monodromy matrix in the original state coordinates (rank r if truncated). For ERA:
        the r x r matrix in balanced (internally scaled) coordinates.
    modes : eigenvectors mapped to the observed channels, shape (n_channels, r), complex:
        exact DMD modes (state coordinates) or ERA output mode shapes (channel units).
    n_trajectories : number of trajectories used.
    n_pairs : number of one-period snapshot pairs (columns of X / of the Hankel matrix).
    hankel_rows : number of block rows of the Hankel matrix (ERA only, 0 otherwise).
    success : False when the fit is suspect (residual above the limit, non-finite values).
    message : human-readable summary / reason of failure.
    """

    method: str
    period_s: float
    multipliers: np.ndarray
    exponents: np.ndarray
    multiplier_errors: np.ndarray
    exponent_errors: np.ndarray
    max_real_exponent: float
    model_order: int
    singular_values: np.ndarray
    residual: float
    system_matrix: np.ndarray
    modes: np.ndarray
    n_trajectories: int
    n_pairs: int
    hankel_rows: int
    success: bool
    message: str

    @property
    def leading_exponent(self) -> complex:
        """The exponent with the largest real part, 1/s."""
        return complex(self.exponents[int(np.argmax(self.exponents.real))])

    def to_dict(self, *, include_matrices: bool = False) -> dict:
        """JSON-able dict (complex numbers as [re, im]).

        Parameters
        ----------
        include_matrices : also store ``system_matrix`` and ``modes`` (large; off by default).
        """
        out = {
            "method": self.method,
            "period_s": float(self.period_s),
            "multipliers": complex_pairs(self.multipliers),
            "exponents_1_s": complex_pairs(self.exponents),
            "multiplier_errors": [float(v) for v in self.multiplier_errors],
            "exponent_errors": [float(v) for v in self.exponent_errors],
            "max_real_exponent": float(self.max_real_exponent),
            "model_order": int(self.model_order),
            "singular_values": [float(v) for v in self.singular_values],
            "residual": float(self.residual),
            "n_trajectories": int(self.n_trajectories),
            "n_pairs": int(self.n_pairs),
            "hankel_rows": int(self.hankel_rows),
            "success": bool(self.success),
            "message": self.message,
        }
        if include_matrices:
            out["system_matrix"] = [[float(v) for v in row] for row in np.real(self.system_matrix)]
            out["modes"] = _cplx_matrix(self.modes)
        return out


@dataclass(frozen=True)
class Matching:
    """One-to-one assignment of identified to predicted exponents.

    Attributes
    ----------
    period_s : T_P used to map exponents to multipliers mu = exp(rho T_P), s.
    pairs : tuple of (index into identified, index into predicted), sorted by decreasing
        Re of the predicted exponent.
    identified : matched identified exponents (1/s), in the order of ``pairs``.
    predicted : matched predicted exponents (1/s), in the order of ``pairs``.
    real_differences : Re rho_identified - Re rho_predicted per pair, 1/s.
    imag_differences : Im difference per pair wrapped to (-Omega_P/2, Omega_P/2], rad/s.
    multiplier_distances : |mu_identified - mu_predicted| per pair.
    unmatched_identified : indices of identified exponents without a partner.
    unmatched_predicted : indices of predicted exponents without a partner.
    max_abs_real_difference : max |real_differences| (0 if no pair), 1/s.
    max_real_exponent_difference : max Re rho_identified - max Re rho_predicted over all
        given exponents (matched or not), 1/s: the error of the stability indicator.
    """

    period_s: float
    pairs: tuple[tuple[int, int], ...]
    identified: np.ndarray
    predicted: np.ndarray
    real_differences: np.ndarray
    imag_differences: np.ndarray
    multiplier_distances: np.ndarray
    unmatched_identified: tuple[int, ...]
    unmatched_predicted: tuple[int, ...]
    max_abs_real_difference: float
    max_real_exponent_difference: float

    def to_dict(self) -> dict:
        """JSON-able dict (complex numbers as [re, im])."""
        return {
            "period_s": float(self.period_s),
            "pairs": [[int(i), int(j)] for i, j in self.pairs],
            "identified": complex_pairs(self.identified),
            "predicted": complex_pairs(self.predicted),
            "real_differences": [float(v) for v in self.real_differences],
            "imag_differences": [float(v) for v in self.imag_differences],
            "multiplier_distances": [float(v) for v in self.multiplier_distances],
            "unmatched_identified": [int(i) for i in self.unmatched_identified],
            "unmatched_predicted": [int(i) for i in self.unmatched_predicted],
            "max_abs_real_difference": float(self.max_abs_real_difference),
            "max_real_exponent_difference": float(self.max_real_exponent_difference),
        }


# --------------------------------------------------------------------------------------
# Input validation
# --------------------------------------------------------------------------------------
def _check_period(period_s: float) -> float:
    try:
        t = float(period_s)
    except (TypeError, ValueError) as exc:
        raise IdentificationError(f"period_s must be a positive number, got {period_s!r}") from exc
    if not np.isfinite(t) or t <= 0.0:
        raise IdentificationError(f"period_s must be finite and > 0, got {period_s!r}")
    return t


def _as_trajectories(data, name: str, *, allow_1d: bool) -> list[np.ndarray]:
    """List of real float arrays (n_samples, n_channels), time along axis 0."""
    if isinstance(data, np.ndarray):
        if data.ndim == 3:
            items = list(data)
        else:
            items = [data]
    elif isinstance(data, (list, tuple)):
        if len(data) == 0:
            raise IdentificationError(f"{name}: empty list of trajectories")
        items = list(data)
    else:
        raise IdentificationError(
            f"{name}: expected an array (n_samples, n_channels) or a list of such arrays, "
            f"got {type(data).__name__}"
        )
    out = []
    n_ch = None
    for i, item in enumerate(items):
        try:
            a = np.asarray(item)
        except Exception as exc:  # ragged nested lists etc.
            raise IdentificationError(f"{name}[{i}]: cannot be converted to an array") from exc
        if a.dtype == object:
            raise IdentificationError(f"{name}[{i}]: ragged or non-numeric data")
        if np.iscomplexobj(a):
            raise IdentificationError(f"{name}[{i}]: response data must be real, got complex")
        try:
            a = a.astype(float)
        except (TypeError, ValueError) as exc:
            raise IdentificationError(f"{name}[{i}]: non-numeric data") from exc
        if a.ndim == 1 and allow_1d:
            a = a[:, None]
        if a.ndim != 2:
            raise IdentificationError(
                f"{name}[{i}]: expected a 2-D array (n_samples, n_channels), got shape {a.shape}"
            )
        if n_ch is None:
            n_ch = a.shape[1]
        elif a.shape[1] != n_ch:
            raise IdentificationError(
                f"{name}[{i}]: {a.shape[1]} channels, but trajectory 0 has {n_ch} "
                "(all trajectories must observe the same channels; time runs along axis 0)"
            )
        if a.shape[1] == 0:
            raise IdentificationError(f"{name}[{i}]: no channels")
        if not np.all(np.isfinite(a)):
            bad = int(np.count_nonzero(~np.isfinite(a)))
            raise IdentificationError(f"{name}[{i}]: contains {bad} non-finite value(s) (NaN/inf)")
        if a.shape[0] < 2:
            raise IdentificationError(
                f"{name}[{i}]: too few samples ({a.shape[0]}); at least 2 periods are needed"
            )
        out.append(a)
    return out


def _channel_scale(trajs: list[np.ndarray], scale: bool) -> np.ndarray:
    """Per-channel RMS over all samples (1 where scaling is off or a channel is zero)."""
    n_ch = trajs[0].shape[1]
    if not scale:
        return np.ones(n_ch)
    ss = sum(np.sum(a**2, axis=0) for a in trajs)
    cnt = sum(a.shape[0] for a in trajs)
    rms = np.sqrt(ss / cnt)
    top = float(np.max(rms))
    if top == 0.0:
        raise IdentificationError("all response data are zero; nothing to identify")
    # a channel identically (or nearly) zero is left unscaled instead of blown up
    rms = np.where(rms > 1e-300 + 1e-14 * top, rms, 1.0)
    return rms


# --------------------------------------------------------------------------------------
# Core numerics
# --------------------------------------------------------------------------------------
def select_model_order(
    singular_values,
    *,
    rank_rtol: float = DEFAULT_RANK_RTOL,
    gap_ratio: float = DEFAULT_GAP_RATIO,
    noise_floor_factor: float | None = None,
    max_order: int | None = None,
) -> int:
    """Model order from singular values (the rule of the module docstring).

    Parameters
    ----------
    singular_values : descending non-negative singular values.
    rank_rtol : keep only values above ``rank_rtol * s_0``.
    gap_ratio : minimum ``s_i / s_{i+1}`` accepted as the step to a round-off floor.
    noise_floor_factor : if given, also keep only values above this factor times the median
        singular value (for matrices with more rows than modes, e.g. Hankel matrices).
    max_order : upper bound on the returned order.

    Returns
    -------
    int, the order r >= 1 (0 only if all singular values are zero).
    """
    s = np.asarray(singular_values, dtype=float)
    if not (0.0 < rank_rtol < 1.0):
        raise IdentificationError(f"rank_rtol must be in (0, 1), got {rank_rtol!r}")
    if not gap_ratio > 1.0:
        raise IdentificationError(f"gap_ratio must be > 1, got {gap_ratio!r}")
    if noise_floor_factor is not None and not noise_floor_factor > 1.0:
        raise IdentificationError(f"noise_floor_factor must be > 1 or None, got {noise_floor_factor!r}")
    if s.ndim != 1 or s.size == 0 or s[0] <= 0.0:
        return 0
    thr_rel = rank_rtol * s[0]
    thr = thr_rel
    if noise_floor_factor is not None and s.size >= 3:
        thr = max(thr, noise_floor_factor * float(np.median(s)))
    r = int(np.count_nonzero(s > thr))
    if max_order is not None:
        r = min(r, int(max_order))
    r = max(r, 1)
    if thr <= thr_rel and s.size >= 2:
        upto = min(r + 1, s.size)
        sv = s[:upto]
        ratios = sv[:-1] / np.maximum(sv[1:], np.finfo(float).tiny)
        big = np.flatnonzero(ratios >= gap_ratio)
        if big.size:
            r = min(r, int(big[-1]) + 1)
    return r


def _principal_log(mu: np.ndarray, period_s: float) -> np.ndarray:
    with np.errstate(divide="ignore"):
        rho = np.log(mu.astype(complex)) / period_s
    # np.log gives Im in (-pi, pi]; real negative mu (imag +0.0 or -0.0) -> +pi/T_P
    neg_real = (mu.imag == 0) & (mu.real < 0)
    rho[neg_real] = rho[neg_real].real + 1j * np.pi / period_s
    return rho


def _sort_order(mu: np.ndarray) -> np.ndarray:
    # decreasing |mu|, then positive imaginary part first; rounding keeps conjugates adjacent
    mag = np.round(np.abs(mu), 12)
    return np.lexsort((-mu.imag, -mag))


def _eig_with_errors(a: np.ndarray, xr: np.ndarray, yr: np.ndarray):
    """Eigen-decomposition of the LS fit a = yr xr^+ with first-order error estimates.

    Returns the eigenvalues, the right eigenvectors (columns) and the one-sigma error
    estimate of each eigenvalue (module docstring), as three arrays.
    """
    r, m = xr.shape
    mu, vl, vr = sla.eig(a, left=True, right=True)
    res = yr - a @ xr
    # residual covariance across rows (r x r); vec(dA) ~ Sigma_R (x) G
    sigma_r = res @ res.T / (m - r) if m > r else np.full((r, r), np.inf)
    gram = xr @ xr.T
    try:
        # Modes that decayed to round-off within a few periods make the Gram matrix nearly
        # singular; that is expected and is what the error estimate's round-off floor and
        # its large sigma for such modes express, so the LinAlgWarning is not news here.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", sla.LinAlgWarning)
            gram_inv_vr = sla.solve(gram, vr, assume_a="pos")
    except (sla.LinAlgError, ValueError):
        gram_inv_vr = np.linalg.pinv(gram) @ vr
    quad = np.real(np.sum(np.conj(vr) * gram_inv_vr, axis=0))
    lhr = np.abs(np.sum(np.conj(vl) * vr, axis=0))
    nl = np.linalg.norm(vl, axis=0)
    nr = np.linalg.norm(vr, axis=0)
    lhr = np.maximum(lhr, np.finfo(float).tiny)
    lsl = np.real(np.sum(np.conj(vl) * (sigma_r @ vl), axis=0))
    std = np.sqrt(np.maximum(lsl, 0.0) * np.maximum(quad, 0.0)) / lhr
    sx = np.linalg.svd(xr, compute_uv=False)
    cond_x = sx[0] / sx[-1] if sx[-1] > 0 else np.inf
    kappa = nl * nr / lhr
    floor = np.finfo(float).eps * cond_x * np.linalg.norm(a, 2) * kappa
    return mu, vr, std + floor


def _finish(
    *,
    method: str,
    period_s: float,
    mu: np.ndarray,
    std_mu: np.ndarray,
    modes: np.ndarray,
    system_matrix: np.ndarray,
    singular_values: np.ndarray,
    residual: float,
    n_traj: int,
    n_pairs: int,
    hankel_rows: int,
    max_residual: float,
    notes: list[str],
) -> IdentificationResult:
    idx = _sort_order(mu)
    mu = mu[idx]
    std_mu = std_mu[idx]
    modes = modes[:, idx]
    rho = _principal_log(mu, period_s)
    with np.errstate(divide="ignore", invalid="ignore"):
        rho_err = std_mu / (np.abs(mu) * period_s)
    max_re = float(np.max(rho.real)) if rho.size else float("nan")
    success = True
    msgs = [f"{method}: order {mu.size} from {n_pairs} snapshot pairs in {n_traj} trajectory(ies)"]
    if not np.all(np.isfinite(mu)) or not np.all(np.isfinite(rho)):
        success = False
        msgs.append("non-finite multipliers/exponents (zero multiplier or singular fit)")
    if not np.isfinite(residual) or residual > max_residual:
        success = False
        msgs.append(f"relative residual {residual:.3g} exceeds max_residual = {max_residual:.3g}")
    if not np.all(np.isfinite(rho_err)):
        msgs.append("error estimate unavailable (no redundant snapshot pairs)")
    msgs.extend(notes)
    return IdentificationResult(
        method=method,
        period_s=float(period_s),
        multipliers=mu,
        exponents=rho,
        multiplier_errors=std_mu,
        exponent_errors=rho_err,
        max_real_exponent=max_re,
        model_order=int(mu.size),
        singular_values=np.asarray(singular_values, dtype=float),
        residual=float(residual),
        system_matrix=system_matrix,
        modes=modes,
        n_trajectories=int(n_traj),
        n_pairs=int(n_pairs),
        hankel_rows=int(hankel_rows),
        success=success,
        message="; ".join(msgs),
    )


def _check_order(value, name: str, upper: int, why: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise IdentificationError(f"{name} must be a positive integer or None, got {value!r}")
    if value < 1:
        raise IdentificationError(f"{name} must be >= 1, got {value}")
    if value > upper:
        raise IdentificationError(f"{name} = {value} too large: at most {upper} ({why})")
    return int(value)


# --------------------------------------------------------------------------------------
# Full-state identification (DMD)
# --------------------------------------------------------------------------------------
def _tls_projection(x: np.ndarray, y: np.ndarray, rank, upper: int, *, rank_rtol: float,
                    gap_ratio: float) -> tuple[np.ndarray, np.ndarray]:
    """Hemati et al. (2017): project X and Y on the leading right singular subspace of [X; Y]."""
    _, sz, vzh = np.linalg.svd(np.vstack([x, y]), full_matrices=False)
    if rank is not None:
        r_tls = rank
    else:
        r_tls = select_model_order(sz, rank_rtol=rank_rtol, gap_ratio=gap_ratio, max_order=upper)
    proj = vzh[:r_tls].T @ vzh[:r_tls]
    return x @ proj, y @ proj


def _dmd_rank(s: np.ndarray, rank, upper: int, n: int, m: int, notes: list[str], *, rank_rtol: float,
              gap_ratio: float) -> int:
    """DMD model order: the given (checked) rank or the singular-value rule; appends notes."""
    if rank is not None:
        r = rank
    else:
        r = select_model_order(s, rank_rtol=rank_rtol, gap_ratio=gap_ratio)
        if r == 0:
            raise IdentificationError("state data have zero rank; nothing to identify")
        if r > upper:
            raise IdentificationError(
                f"too few samples: the data have rank {r} but only {m} snapshot pairs; "
                f"more than {r} pairs (longer or more trajectories) are needed"
            )
        if r < n:
            notes.append(f"rank truncated to {r} of {n} states (singular-value rule)")
    if s[r - 1] <= 0.0:
        raise IdentificationError(f"rank {r} exceeds the numerical rank of the state data")
    return r


def _dmd_fit(a: np.ndarray, ur: np.ndarray, xr: np.ndarray, x0: np.ndarray, y0: np.ndarray, y: np.ndarray,
             d: np.ndarray):
    """Multipliers, their errors, exact DMD modes (state units), monodromy estimate and residual of a fit A."""
    # error estimate and residual from the original (unprojected) data
    mu, w, std_mu = _eig_with_errors(a, ur.T @ x0, ur.T @ y0)
    # exact DMD modes in scaled coordinates, then back to state units, normalised
    lam_safe = np.where(np.abs(mu) > 0, mu, 1.0)
    phi = (y @ np.linalg.pinv(xr)) @ w / lam_safe
    phi = d[:, None] * phi
    phi = phi / np.maximum(np.linalg.norm(phi, axis=0), np.finfo(float).tiny)
    # n x n monodromy estimate in original coordinates: D U A U^T D^{-1}
    c_full = (d[:, None] * (ur @ a @ ur.T)) / d[None, :]
    ny = np.linalg.norm(y0)
    residual = float(np.linalg.norm(y0 - ur @ a @ (ur.T @ x0)) / ny) if ny > 0 else float("inf")
    return mu, std_mu, phi, c_full, residual


def identify_from_states(
    trajectories,
    period_s: float,
    *,
    rank: int | None = None,
    method: str = "ls",
    scale: bool = True,
    rank_rtol: float = DEFAULT_RANK_RTOL,
    gap_ratio: float = DEFAULT_GAP_RATIO,
    max_residual: float = DEFAULT_MAX_RESIDUAL,
) -> IdentificationResult:
    """Identify Floquet multipliers from stroboscopic samples of the full state.

    Parameters
    ----------
    trajectories : array (n_samples, n_states), array (n_traj, n_samples, n_states), or a
        list of arrays (n_samples_i, n_states) -- the state x(t0 + k T_P), k = 0, 1, ...
        (time along axis 0). Several short runs from different initial states are stacked
        into one regression. All runs must be sampled at the same phase t0 (mod T_P): the
        map C(t0) depends on t0 (only its eigenvalues do not), so mixing phases in one
        regression is inconsistent. Several short runs (until the well-damped modes have
        decayed) identify all modes better than one long run, in which a growing mode
        dominates the data by orders of magnitude.
    period_s : sampling period = parameter period T_P, s.
    rank : model order; None selects it from the singular values of X (module docstring).
    method : ``"ls"`` -- least squares ``C = Y X^+``; ``"tls"`` -- total least squares
        (projection of X and Y on the leading right singular vectors of [X; Y]), which removes
        the bias of noisy regressors.
    scale : scale every state by its RMS over all samples before the SVD (displacements in m
        and velocities in m/s differ by ~omega; without scaling the truncation would drop the
        small-unit channels). The multipliers do not depend on the scaling.
    rank_rtol, gap_ratio : parameters of the order rule.
    max_residual : relative residual above which ``success`` is False.

    Returns
    -------
    IdentificationResult (method ``"dmd-ls"`` or ``"dmd-tls"``).

    Raises
    ------
    IdentificationError
        Bad shapes, non-finite or complex data, too few samples (the number of snapshot
        pairs must exceed the model order), bad period, bad option.
    """
    t_p = _check_period(period_s)
    if method not in ("ls", "tls"):
        raise IdentificationError(f"method must be 'ls' or 'tls', got {method!r}")
    trajs = _as_trajectories(trajectories, "trajectories", allow_1d=False)
    n = trajs[0].shape[1]
    d = _channel_scale(trajs, scale)
    x = np.concatenate([(a[:-1] / d).T for a in trajs], axis=1)
    y = np.concatenate([(a[1:] / d).T for a in trajs], axis=1)
    m = x.shape[1]
    if m < 2:
        raise IdentificationError(
            f"too few samples: {m} snapshot pair(s) in total; at least 2 (and more than the "
            "model order) are needed"
        )
    notes: list[str] = []
    upper = min(n, m - 1)
    why = f"n_states = {n} and snapshot pairs - 1 = {m - 1}: the fit must be overdetermined"
    if rank is not None:
        rank = _check_order(rank, "rank", upper, why)
    x0, y0 = x, y
    if method == "tls":
        x, y = _tls_projection(x, y, rank, upper, rank_rtol=rank_rtol, gap_ratio=gap_ratio)
    u, s, vh = np.linalg.svd(x, full_matrices=False)
    r = _dmd_rank(s, rank, upper, n, m, notes, rank_rtol=rank_rtol, gap_ratio=gap_ratio)
    ur = u[:, :r]
    xr = ur.T @ x
    yr = ur.T @ y
    a = yr @ np.linalg.pinv(xr)
    mu, std_mu, phi, c_full, residual = _dmd_fit(a, ur, xr, x0, y0, y, d)
    if m < 2 * r:
        notes.append(f"weakly overdetermined fit ({m} pairs for order {r}); errors are uncertain")
    return _finish(
        method=f"dmd-{method}",
        period_s=t_p,
        mu=mu,
        std_mu=std_mu,
        modes=phi,
        system_matrix=c_full,
        singular_values=s,
        residual=residual,
        n_traj=len(trajs),
        n_pairs=m,
        hankel_rows=0,
        max_residual=max_residual,
        notes=notes,
    )


def identify_through_channels(
    trajectories,
    period_s: float,
    projector,
    shapes,
    *,
    skip_samples: int = 0,
    **kwargs,
) -> IdentificationResult:
    """Identify Floquet multipliers from full states observed through a modal basis.

    Every sample ``x = [y, y']`` (``n`` coordinates and their velocities) is observed as
    ``z = [P y, P y']`` with ``P = projector`` (``k x n``, e.g. ``Phi^T M`` for mass-normalised
    shapes ``Phi``: an M-orthogonal projection, in which a mode outside the basis leaves no
    trace), the first ``skip_samples`` samples of every run are left out (the transient of the
    unobserved modes), and :func:`identify_from_states` fits the ``2 k`` observed states. The
    identified modes (and the one-period map) are expanded back to the full state with
    ``shapes`` (``n x k``, ``x = [Phi q, Phi q']``), so they compare with full-state
    eigenvectors; the multipliers are those of the observed dynamics.

    Parameters
    ----------
    trajectories : as for :func:`identify_from_states`, each sample of ``2 n`` states.
    period_s : T_P, s.
    projector : (k, n) real array, ``q = projector @ y``.
    shapes : (n, k) real array, ``y = shapes @ q`` on the basis (``projector @ shapes = I``).
    skip_samples : samples left out at the start of every run (>= 0; each run must keep at
        least 2).
    **kwargs : passed to :func:`identify_from_states` (rank, method, scale, ...).

    Returns
    -------
    IdentificationResult whose ``modes`` are (2 n, r) and ``system_matrix`` (2 n, 2 n) of rank <= 2 k.

    Raises
    ------
    IdentificationError
        Bad shapes of the basis or the data, a negative or too large ``skip_samples``, and
        everything :func:`identify_from_states` raises.
    """
    pr = np.asarray(projector, dtype=float)
    sh = np.asarray(shapes, dtype=float)
    if pr.ndim != 2 or sh.ndim != 2 or sh.shape != pr.shape[::-1]:
        raise IdentificationError(f"projector {pr.shape} and shapes {sh.shape} must be (k, n) and (n, k)")
    if not (np.all(np.isfinite(pr)) and np.all(np.isfinite(sh))):
        raise IdentificationError("projector and shapes must be finite")
    if isinstance(skip_samples, bool) or not isinstance(skip_samples, (int, np.integer)) or skip_samples < 0:
        raise IdentificationError(f"skip_samples must be a whole number >= 0, got {skip_samples!r}")
    k, n = pr.shape
    trajs = _as_trajectories(trajectories, "trajectories", allow_1d=False)
    if trajs[0].shape[1] != 2 * n:
        raise IdentificationError(f"trajectories have {trajs[0].shape[1]} states, the basis needs 2 x {n}")
    short = [i for i, a in enumerate(trajs) if a.shape[0] - skip_samples < 2]
    if short:
        raise IdentificationError(f"trajectories[{short[0]}]: {trajs[short[0]].shape[0]} samples, fewer than "
                                  f"skip_samples = {skip_samples} + 2")
    observed = [np.hstack([a[skip_samples:, :n] @ pr.T, a[skip_samples:, n:] @ pr.T]) for a in trajs]
    res = identify_from_states(observed, period_s, **kwargs)
    expand = np.zeros((2 * n, 2 * k))
    expand[:n, :k] = sh
    expand[n:, k:] = sh
    project = np.zeros((2 * k, 2 * n))
    project[:k, :n] = pr
    project[k:, n:] = pr
    modes = expand @ np.asarray(res.modes)
    modes = modes / np.maximum(np.linalg.norm(modes, axis=0), np.finfo(float).tiny)
    return dataclasses.replace(res, modes=modes, system_matrix=expand @ np.asarray(res.system_matrix) @ project,
                               message=f"{res.message}; observed through {k} modal coordinates per "
                                       f"position and velocity, first {skip_samples} sample(s) of every run left out")


# --------------------------------------------------------------------------------------
# Output-only identification (ERA)
# --------------------------------------------------------------------------------------
def _hankel(sig: np.ndarray, rows: int, shift: int) -> np.ndarray:
    """Block-Hankel matrix: column k = [y_{k+shift}; ...; y_{k+shift+rows-1}], k = 0..N-rows-1."""
    n_s, p = sig.shape
    cols = n_s - rows
    # windows of length rows starting at shift .. shift+cols-1
    idx = np.arange(rows)[:, None] + np.arange(cols)[None, :] + shift
    return sig[idx].transpose(0, 2, 1).reshape(rows * p, cols)


def _hankel_pair(trajs: list[np.ndarray], q: int, d: np.ndarray):
    """(runs used, H0, H1) of the scaled runs longer than q samples, side by side."""
    usable = [a for a in trajs if a.shape[0] > q]
    if not usable:
        raise IdentificationError(
            f"too few samples: every signal is shorter than hankel_rows + 1 = {q + 1} "
            f"(lengths {[a.shape[0] for a in trajs]})"
        )
    h0 = np.concatenate([_hankel(a / d, q, 0) for a in usable], axis=1)
    h1 = np.concatenate([_hankel(a / d, q, 1) for a in usable], axis=1)
    return usable, h0, h1


def _hankel_block_rows(hankel_rows, order, lengths: list[int], p: int) -> int:
    """Block rows q of the Hankel matrix: given, or ``ceil(max(80, 4 r) / p)`` shrunk to fit the data."""
    if hankel_rows is not None:
        if isinstance(hankel_rows, bool) or not isinstance(hankel_rows, (int, np.integer)) or hankel_rows < 1:
            raise IdentificationError(f"hankel_rows must be a positive integer or None, got {hankel_rows!r}")
        return int(hankel_rows)
    target = max(_DEFAULT_HANKEL_SIZE, 4 * int(order)) if order is not None else _DEFAULT_HANKEL_SIZE
    q = int(np.ceil(target / p))
    # shrink until the Hankel matrix has at least as many columns as rows
    while q > 1 and sum(max(n_s - q, 0) for n_s in lengths) < q * p:
        q -= 1
    return q


def _era_order(s: np.ndarray, order, upper: int, n_rows: int, m: int, notes: list[str], *, rank_rtol: float,
               gap_ratio: float, noise_floor_factor: float | None) -> int:
    """Model order of the ERA fit: checked if given, else by the singular-value rule (appends notes)."""
    if order is not None:
        r = _check_order(
            order, "order", upper,
            f"Hankel matrix {n_rows} x {m}: the order must be below hankel_rows * n_channels "
            "and the number of Hankel columns",
        )
    else:
        r = select_model_order(
            s, rank_rtol=rank_rtol, gap_ratio=gap_ratio, noise_floor_factor=noise_floor_factor
        )
        if r == 0:
            raise IdentificationError("output data have zero rank; nothing to identify")
        if r > upper:
            raise IdentificationError(
                f"too few samples / Hankel rows: rank {r} found but the Hankel matrix "
                f"{n_rows} x {m} allows at most order {upper}; give longer data or more "
                "hankel_rows"
            )
        if r >= n_rows - 1:
            notes.append("no singular-value gap inside the Hankel matrix: increase hankel_rows")
    if s[r - 1] <= 0.0:
        raise IdentificationError(f"order {r} exceeds the numerical rank of the Hankel matrix")
    return r


def _era_realisation(u: np.ndarray, s: np.ndarray, vh: np.ndarray, h1: np.ndarray, r: int, d: np.ndarray):
    """Balanced realisation of order r: (A, multipliers, their errors, output mode shapes, residual)."""
    p = d.shape[0]
    ur = u[:, :r]
    sr = s[:r]
    vr = vh[:r].T
    s_half = np.sqrt(sr)
    xr = s_half[:, None] * vr.T  # balanced state sequence (r x m)
    yr = (ur.T @ h1) / s_half[:, None]  # shifted state sequence, LS-consistent
    a = yr @ vr / s_half[None, :]
    mu, w, std_mu = _eig_with_errors(a, xr, yr)
    c_out = (ur[:p] * s_half[None, :])  # output matrix, scaled channels
    shapes = d[:, None] * (c_out @ w)
    shapes = shapes / np.maximum(np.linalg.norm(shapes, axis=0), np.finfo(float).tiny)
    recon = (ur * s_half[None, :]) @ a @ xr
    nh = np.linalg.norm(h1)
    residual = float(np.linalg.norm(h1 - recon) / nh) if nh > 0 else float("inf")
    return a, mu, std_mu, shapes, residual


def identify_from_outputs(
    signals,
    period_s: float,
    *,
    order: int | None = None,
    hankel_rows: int | None = None,
    scale: bool = True,
    rank_rtol: float = DEFAULT_RANK_RTOL,
    gap_ratio: float = DEFAULT_GAP_RATIO,
    noise_floor_factor: float | None = DEFAULT_NOISE_FLOOR_FACTOR,
    max_residual: float = DEFAULT_MAX_RESIDUAL,
) -> IdentificationResult:
    """Identify Floquet multipliers from a few output channels sampled once per period (ERA).

    The free response of the sampled system is ``y_k = H C^k x_0``: a sequence of Markov-like
    parameters. With the block-Hankel matrices (``q = hankel_rows`` block rows)::

        H0[:, k] = [y_k; y_{k+1}; ...; y_{k+q-1}],     H1[:, k] = [y_{k+1}; ...; y_{k+q}]

    (columns from every trajectory side by side), the SVD ``H0 = U S V^T`` truncated to the
    model order r gives the balanced realisation ``A = S^{-1/2} U^T H1 V S^{-1/2}``, whose
    eigenvalues are the multipliers of the excited and observable modes (Juang & Pappa 1985;
    for a single trajectory this is Hankel-DMD with balanced coordinates).

    Parameters
    ----------
    signals : array (n_samples, n_channels), (n_samples,) for one channel,
        (n_traj, n_samples, n_channels), or a list of (n_samples_i, n_channels) arrays;
        output samples y(t0 + k T_P), time along axis 0, the same phase t0 (mod T_P) for
        every run. Channels may mix units (displacements and accelerations); see ``scale``.
        Runs shorter than ``hankel_rows + 1`` samples are skipped (``n_trajectories``
        counts the runs used).
    period_s : sampling period = parameter period T_P, s.
    order : model order r; None selects it from the Hankel singular values (module doc).
    hankel_rows : number of block rows q; None chooses ``ceil(max(80, 4 r) / n_channels)``,
        reduced if the data are too short (``q * n_channels`` must not exceed the number of
        Hankel columns). ``q * n_channels`` must exceed the number of modes to identify.
    scale : divide every channel by its RMS first (needed when channels mix units).
    rank_rtol, gap_ratio, noise_floor_factor : parameters of the order rule (None switches
        the noise-floor threshold off).
    max_residual : relative residual above which ``success`` is False.

    Returns
    -------
    IdentificationResult (method ``"era"``); ``modes`` are output mode shapes in channel units.

    Raises
    ------
    IdentificationError
        Bad shapes, non-finite or complex data, too few samples for the Hankel matrix or for
        the requested order, bad period, bad option.
    """
    t_p = _check_period(period_s)
    trajs = _as_trajectories(signals, "signals", allow_1d=True)
    p = trajs[0].shape[1]
    lengths = [a.shape[0] for a in trajs]
    n_total = sum(lengths)
    if order is not None and (isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 1):
        raise IdentificationError(f"order must be a positive integer or None, got {order!r}")
    q = _hankel_block_rows(hankel_rows, order, lengths, p)
    d = _channel_scale(trajs, scale)
    usable, h0, h1 = _hankel_pair(trajs, q, d)
    m = h0.shape[1]
    upper = min(q * p - 1, m - 1)
    if upper < 1:
        raise IdentificationError(
            f"too few samples: Hankel matrix {q * p} x {m} from {n_total} samples; "
            "need more samples or more block rows"
        )
    u, s, vh = np.linalg.svd(h0, full_matrices=False)
    notes: list[str] = []
    r = _era_order(s, order, upper, q * p, m, notes, rank_rtol=rank_rtol, gap_ratio=gap_ratio,
                   noise_floor_factor=noise_floor_factor)
    a, mu, std_mu, shapes, residual = _era_realisation(u, s, vh, h1, r, d)
    if m < 2 * r:
        notes.append(f"weakly overdetermined fit ({m} Hankel columns for order {r})")
    return _finish(
        method="era",
        period_s=t_p,
        mu=mu,
        std_mu=std_mu,
        modes=shapes,
        system_matrix=a,
        singular_values=s,
        residual=residual,
        n_traj=len(usable),
        n_pairs=m,
        hankel_rows=q,
        max_residual=max_residual,
        notes=notes,
    )


# --------------------------------------------------------------------------------------
# Matching and extrapolation helpers
# --------------------------------------------------------------------------------------
def _as_exponents(values, name: str) -> np.ndarray:
    try:
        a = np.asarray(values, dtype=complex)
    except (TypeError, ValueError) as exc:
        raise IdentificationError(f"{name}: expected a 1-D array of complex exponents") from exc
    if a.ndim == 0:
        a = a[None]
    if a.ndim != 1:
        raise IdentificationError(f"{name}: expected a 1-D array of exponents, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise IdentificationError(f"{name}: contains non-finite exponents")
    return a


def match_exponents(
    identified,
    predicted,
    period_s: float | None = None,
    *,
    max_multiplier_distance: float = np.inf,
) -> Matching:
    """One-to-one assignment of identified to predicted characteristic exponents.

    The exponents are mapped to multipliers ``mu = exp(rho T_P)`` (this removes the
    ambiguity ``Im rho mod Omega_P``) and assigned with
    :func:`scipy.optimize.linear_sum_assignment` minimising the total distance
    ``|mu_id - mu_pred|`` on the complex plane. With fewer identified than predicted
    exponents every identified one gets a distinct partner; pairs farther apart than
    ``max_multiplier_distance`` are dropped to the unmatched lists.

    Parameters
    ----------
    identified : an :class:`IdentificationResult` or a 1-D array of exponents, 1/s.
    predicted : 1-D array of predicted exponents, 1/s (e.g. from a Floquet analysis).
    period_s : T_P, s. Optional when ``identified`` is an IdentificationResult (its period
        is used; if both are given they must agree to 1e-12 relative).
    max_multiplier_distance : largest |mu difference| accepted as a pair.

    Returns
    -------
    Matching
    """
    if isinstance(identified, IdentificationResult):
        if period_s is not None and not np.isclose(float(period_s), identified.period_s, rtol=1e-12, atol=0):
            raise IdentificationError(
                f"period_s = {period_s!r} differs from the identification period "
                f"{identified.period_s!r}"
            )
        t_p = identified.period_s
        rho_id = np.asarray(identified.exponents, dtype=complex)
    else:
        if period_s is None:
            raise IdentificationError("period_s is required when identified is an array of exponents")
        t_p = _check_period(period_s)
        rho_id = _as_exponents(identified, "identified")
    rho_pr = _as_exponents(predicted, "predicted")
    if not max_multiplier_distance > 0:
        raise IdentificationError(f"max_multiplier_distance must be > 0, got {max_multiplier_distance!r}")
    mu_id = np.exp(rho_id * t_p)
    mu_pr = np.exp(rho_pr * t_p)
    pairs: list[tuple[int, int]] = []
    if rho_id.size and rho_pr.size:
        cost = np.abs(mu_id[:, None] - mu_pr[None, :])
        rows, cols = linear_sum_assignment(cost)
        for i, j in zip(rows, cols):
            if cost[i, j] <= max_multiplier_distance:
                pairs.append((int(i), int(j)))
    pairs.sort(key=lambda ij: (-rho_pr[ij[1]].real, -rho_pr[ij[1]].imag))
    ii = np.array([i for i, _ in pairs], dtype=int)
    jj = np.array([j for _, j in pairs], dtype=int)
    z_id = rho_id[ii]
    z_pr = rho_pr[jj]
    d_re = z_id.real - z_pr.real
    omega_p = 2.0 * np.pi / t_p
    d_im = -np.remainder(-(z_id.imag - z_pr.imag) + omega_p / 2.0, omega_p) + omega_p / 2.0
    d_mu = np.abs(mu_id[ii] - mu_pr[jj])
    un_id = tuple(sorted(set(range(rho_id.size)) - set(ii.tolist())))
    un_pr = tuple(sorted(set(range(rho_pr.size)) - set(jj.tolist())))
    max_diff = float(np.max(np.abs(d_re))) if d_re.size else 0.0
    if rho_id.size and rho_pr.size:
        lead_diff = float(np.max(rho_id.real) - np.max(rho_pr.real))
    else:
        lead_diff = float("nan")
    return Matching(
        period_s=float(t_p),
        pairs=tuple(pairs),
        identified=z_id,
        predicted=z_pr,
        real_differences=d_re,
        imag_differences=d_im,
        multiplier_distances=d_mu,
        unmatched_identified=un_id,
        unmatched_predicted=un_pr,
        max_abs_real_difference=max_diff,
        max_real_exponent_difference=lead_diff,
    )


def richardson(value_h1, value_h2, h1: float, h2: float, order: float = 2):
    """Richardson extrapolation to step size zero.

    For a quantity converging as ``v(h) = v_0 + c h^p + O(h^{p+1})`` (e.g. an exponent
    identified from a simulation with integrator step ``h``, ``p`` the integrator order)::

        v_0 ~ v(h2) + (v(h2) - v(h1)) / ((h1 / h2)^p - 1)

    The difference ``|result - value_h2|`` estimates the error of ``value_h2``.

    Parameters
    ----------
    value_h1, value_h2 : values (scalars or arrays, real or complex) at step sizes h1, h2.
    h1, h2 : the two step sizes (same unit, positive, different).
    order : convergence order p > 0 of the method.

    Returns
    -------
    The extrapolated value (same shape as the inputs).

    Examples
    --------
    >>> # v(h) = 1 + h^2 sampled at h = 0.5 and 0.25
    >>> float(richardson(1.25, 1.0625, 0.5, 0.25, order=2))
    1.0
    """
    try:
        h1f, h2f, p = float(h1), float(h2), float(order)
    except (TypeError, ValueError) as exc:
        raise IdentificationError("h1, h2 and order must be numbers") from exc
    if not (np.isfinite(h1f) and np.isfinite(h2f) and h1f > 0 and h2f > 0):
        raise IdentificationError(f"step sizes must be finite and > 0, got h1={h1!r}, h2={h2!r}")
    if not (np.isfinite(p) and p > 0):
        raise IdentificationError(f"order must be finite and > 0, got {order!r}")
    ratio = (h1f / h2f) ** p
    if abs(ratio - 1.0) < 1e-12:
        raise IdentificationError(f"h1 and h2 must differ, got h1={h1!r}, h2={h2!r}")
    v1 = np.asarray(value_h1)
    v2 = np.asarray(value_h2)
    if v1.shape != v2.shape:
        raise IdentificationError(f"value shapes differ: {v1.shape} vs {v2.shape}")
    out = v2 + (v2 - v1) / (ratio - 1.0)
    return out[()] if out.ndim == 0 else out
