"""Floquet exponents of a linear periodic system from sampled sensor data (a spin test).

A rotor spinning at constant speed omega makes the tube a linear *periodic* system of
period ``T_P`` (for two blades ``T_P = pi / omega``: the rotor angle psi advances by pi).
Its free response, sampled at the same phase of every period, obeys
``x_{k+1} = Phi x_k`` with the monodromy matrix Phi; its eigenvalues are the Floquet
multipliers mu, the exponents are ``rho = ln(mu) / T_P`` (``Re rho`` unique, ``Im rho``
modulo ``Omega_P = 2 pi / T_P``). Stability is the sign of the largest ``Re rho``.

Method and why
--------------
Three published routes identify a periodic system from output data:

* **Lifting + ERA / Kung** (Markovsky, Goos, Usevich & Pintelon, *Automatica* 2014 -- the
  lifted representation of a periodic system and its identification by a shift-invariant
  realisation): the m samples of one period at fixed phases are stacked into one vector,
  ``Y_k = [y(t_k + 0), y(t_k + T_P/m), ...]``; the lifted sequence is the output of a
  *time-invariant* system whose state matrix is Phi. A block Hankel matrix of ``Y_k``
  factors as (observability) x (states), and Kung's shift invariance of the observability
  factor gives Phi.
* **Covariance-driven subspace identification of the monodromy** (Jhinaoui, Mevel &
  Morlier, IFAC SYSID 2012): the same shift invariance on a Hankel matrix of the *lifted
  output covariances* -- output-only, for ambient (unmeasured random) excitation.
* **Harmonic power spectra** (Allen, Sracic, Chauhan & Hansen, *MSSP* 2011): an OMA on the
  harmonic transfer function's spectra; it needs many periods of stationary response and
  fits peaks in the frequency domain, which for a damping estimate near zero (the
  stability boundary, the quantity we want) is the least accurate route.

This module uses the first for hammer hits: they give free decays, and ERA/Kung on the
stacked lifted decays of all hits (:func:`identify_free_decays`) uses them directly, with
the model order from the data. For ambient (output-only) tests it uses the second
(:func:`identify_ambient`): the lifted process is stationary when the rotor speed is
constant, its covariances at lags of whole periods are ``R_i = C Phi^(i-1) G``, a free
decay of the lifted system, and the same Kung step on their block Hankel gives Phi. The
multi-blade coordinate transform (MBC), the usual way to make
a rotor time-invariant, needs three or more blades and does not apply to two.

Phase locking. The samples of a rig are not an integer number per period; the rotor angle
psi(t) is recorded, so each period is resampled at the m phases ``psi = pi (k + j / m)``
(times from psi, values by a cubic spline of each channel: :func:`lift`). Only periods that
start after the excitation ends are used (the free decay).

Model order from the data (stabilisation). The realisation is computed at every even order
2, 4, ..., ``max_order``; a pole of order n is *stable* if order n - 2 has a pole within
:data:`STABLE_MU_TOL` (relative, on the multiplier). The leading exponent at each order is
the largest ``Re rho`` among its stable poles; the longest run of consecutive orders whose
leading exponents agree within the same tolerance (at least :data:`STABLE_ORDERS` orders)
is the stable region, and the model order is the one with the run's median leading value.

Standard deviation from the data. A delete-one jackknife over the independent pieces of
data -- the hits -- repeats the fit without each piece at the chosen order; ``std = sqrt((g-1)/g sum (theta_i - mean)^2)``
(Efron & Stein 1981) estimates the spread of the all-data estimate, noise and
hit-to-hit differences included.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

__all__ = [
    "PeriodicIdError", "LiftedRecord", "PeriodicIdentification", "lift", "identify_free_decays",
    "MAX_PHASES", "STABLE_MU_TOL", "STABLE_RE_TOL_1_S", "STABLE_ORDERS", "DEFAULT_MAX_ORDER",
    "METHOD_FREE_DECAY", "METHOD_AMBIENT", "identify_ambient", "ambient_min_periods", "AMBIENT_BLOCK_ROWS",
    "AMBIENT_SEGMENTS", "AMBIENT_MU_TOL",
]

METHOD_FREE_DECAY = "lifted ERA/Kung, stabilisation over orders, jackknife over hits"
METHOD_AMBIENT = ("covariance-driven SSI on the lifted outputs, order from the singular-value gap checked by "
                  "stabilisation, jackknife over record segments")

#: Phases per period kept by the lifting. The lifted output has m x channels entries; m = 16
#: samples the glider's response up to 8 Omega_P (>= 300 Hz at 1125 rpm) per period, far
#: above the first bending modes (20 Hz) that decide stability, and keeps the Hankel SVD
#: small (4 channels: 64 rows per block); more phases add rows, not information on Phi.
MAX_PHASES = 16
#: Relative distance of two multipliers at neighbouring orders for a pole to be stable:
#: 1e-3 of |mu| is ~1e-3 / T_P = 0.04 1/s in Re rho at 1125 rpm, well inside the spread of
#: noise-driven poles (which move by O(1) between orders) and above the noise jitter of the
#: physical ones at 1 % noise (measured ~1e-4).
STABLE_MU_TOL = 2e-3
#: Floor of the leading exponent's tolerance across orders, 1/s (the pole tolerance in Re rho,
#: STABLE_MU_TOL / T_P, is larger at every speed of the glider's range).
STABLE_RE_TOL_1_S = 2e-3
#: Fewest consecutive orders over which the leading exponent must hold.
STABLE_ORDERS = 3
#: Highest order tried: the glider's 2 x 5 lowest bending modes give 20 states per plane
#: pair, of which the sensors see fewer; 30 leaves room for the noise subspace.
DEFAULT_MAX_ORDER = 30
#: Block rows of the Hankel matrix of lifted outputs (>= 2 for Kung's shift); with 64 rows
#: per block, 6 block rows (384 rows) exceed every order tried.
DEFAULT_BLOCK_ROWS = 6
#: Multipliers above this modulus are not physical for a test that survives (growth by e^5
#: per period); they are fit artefacts and never a leading pole.
MAX_MULTIPLIER = 150.0

#: Block rows (= block columns) of the ambient covariance Hankel: lags 1 .. 2 x 5 - 1 = 9
#: periods (0.24 s at 1125 rpm, half a decay time of the least damped modes). Deeper Hankels
#: add covariances whose relative error grows with the lag: measured on the linear model's
#: ambient response at 1125 rpm (60 s, 1 % noise, three seeds), 5 rows gave a std of
#: 0.17-0.29 1/s, 10 rows 0.21-0.31, 20 rows 0.22-0.54.
AMBIENT_BLOCK_ROWS = 5
#: Segments of an ambient record for the jackknife (each must hold many correlation times:
#: 60 s / 8 = 7.5 s, 17 decay times of the least damped stable mode).
AMBIENT_SEGMENTS = 8
#: Relative distance of the leading multiplier at the next orders for it to be stable
#: (ambient): the covariance estimate's scatter is larger than a free decay's (relative std
#: of Re rho ~ 1 / sqrt(2 |Re rho| T_record)), so the leading pole moves by ~1e-3 of |mu|
#: between orders; noise poles move by O(1e-1).
AMBIENT_MU_TOL = 1e-2


class PeriodicIdError(ValueError):
    """The data cannot give Floquet exponents; the message names the record and the reason."""


@dataclass(frozen=True)
class LiftedRecord:
    """One record resampled at fixed phases of every period.

    Attributes
    ----------
    data : (K, m * p) lifted outputs, row k = period k, columns phase-major
        ``[ch_0(phase 0), ..., ch_{p-1}(phase 0), ch_0(phase 1), ...]``.
    start_s : time of the first lifted sample (phase 0 of period 0), s.
    period_s : T_P, s.
    phases : m.
    """

    data: np.ndarray
    start_s: float
    period_s: float
    phases: int


@dataclass(frozen=True)
class PeriodicIdentification:
    """Floquet exponents identified from lifted records.

    Attributes
    ----------
    method : the method's one-line name.
    period_s : T_P, s.
    records : independent pieces the std was estimated from (the hits).
    model_order : the order chosen by stabilisation.
    exponents : (n,) complex exponents at that order, 1/s, sorted by decreasing real part.
    leading : the leading exponent, 1/s.
    leading_std_1_s : its jackknife standard deviation (real part), 1/s.
    jackknife_1_s : (g,) the leave-one-out leading real parts, 1/s.
    orders : (o,) orders of the stabilisation diagram.
    diagram : per order, (exponents, stable flags).
    singular_values : of the Hankel matrix (normalised to the first).
    envelope_t_s, envelope : per-period norm of the first record's lifted data for the decay
        figure; the identified envelope is ``exp(Re leading t)``.
    """

    method: str
    period_s: float
    records: int
    model_order: int
    exponents: np.ndarray
    leading: complex
    leading_std_1_s: float
    jackknife_1_s: np.ndarray
    orders: np.ndarray
    diagram: tuple
    singular_values: np.ndarray
    envelope_t_s: np.ndarray
    envelope: np.ndarray

    def to_dict(self) -> dict:
        return {
            "method": self.method, "period_s": self.period_s, "records": self.records,
            "model_order": self.model_order,
            "exponents_1_s": [[float(z.real), float(z.imag)] for z in self.exponents],
            "leading": {"real_1_s": float(self.leading.real), "imag_1_s": float(self.leading.imag),
                        "std_1_s": float(self.leading_std_1_s)},
            "jackknife_1_s": [float(x) for x in self.jackknife_1_s],
            "stabilisation": [{"order": int(n), "exponents_1_s": [[float(z.real), float(z.imag)] for z in e],
                               "stable": [bool(s) for s in st]} for n, (e, st) in zip(self.orders, self.diagram)],
            "singular_values": [float(s) for s in self.singular_values],
            "envelope_t_s": [float(t) for t in self.envelope_t_s],
            "envelope": [float(v) for v in self.envelope],
        }


# --------------------------------------------------------------------------- lifting
def lift(times_s: np.ndarray, psi_rad: np.ndarray, signals: np.ndarray, *, start_s: float,
         phase_period_rad: float = math.pi, phases: int | None = None, name: str = "record") -> LiftedRecord:
    """Resample ``signals`` at fixed rotor phases of every period after ``start_s``.

    Parameters
    ----------
    times_s : (n,) strictly increasing sample times, s (even or uneven).
    psi_rad : (n,) rotor angle at those times, rad, increasing (unwrapped).
    signals : (p, n) channels.
    start_s : the first period starts at the first phase boundary at or after this time, s.
    phase_period_rad : angle per period (pi for two blades).
    phases : m phases per period (default: samples per period, at most :data:`MAX_PHASES`).
    name : the record's name for error messages.
    """
    from scipy.interpolate import CubicSpline

    t = np.asarray(times_s, dtype=float)
    psi = np.asarray(psi_rad, dtype=float)
    y = np.atleast_2d(np.asarray(signals, dtype=float))
    if t.ndim != 1 or t.size < 4 or np.any(np.diff(t) <= 0):
        raise PeriodicIdError(f"{name}: time axis must be strictly increasing with >= 4 samples")
    if psi.shape != t.shape or y.shape[-1] != t.size:
        raise PeriodicIdError(f"{name}: rotor angle {psi.shape} / signals {y.shape} do not match the time axis "
                              f"({t.size} samples)")
    if not (np.all(np.isfinite(psi)) and np.all(np.isfinite(y))):
        raise PeriodicIdError(f"{name}: NaN or infinite samples")
    if np.any(np.diff(psi) <= 0):
        raise PeriodicIdError(f"{name}: the rotor angle does not increase (the rotor must spin forward)")
    period_s = phase_period_rad / ((psi[-1] - psi[0]) / (t[-1] - t[0]))
    per_period = period_s / float(np.median(np.diff(t)))
    m = int(min(MAX_PHASES, math.floor(per_period))) if phases is None else int(phases)
    if m < 1:
        raise PeriodicIdError(f"{name}: fewer than one sample per period ({per_period:.3g}); sample faster")
    psi_start = float(np.interp(start_s, t, psi)) if start_s > t[0] else float(psi[0])
    k0 = math.ceil(psi_start / phase_period_rad - 1e-12)
    k_end = math.floor(psi[-1] / phase_period_rad) - 1  # last complete period
    n_per = k_end - k0 + 1
    if n_per < 1:
        raise PeriodicIdError(f"{name}: shorter than one period ({period_s:.4g} s) after the excitation")
    targets = phase_period_rad * (k0 + np.arange(n_per)[:, None] + np.arange(m)[None, :] / m)
    tt = np.interp(targets.ravel(), psi, t)
    vals = CubicSpline(t, y, axis=-1)(tt)  # (p, K m)
    data = vals.reshape(y.shape[0], n_per, m).transpose(1, 2, 0).reshape(n_per, m * y.shape[0])
    return LiftedRecord(data=data, start_s=float(tt[0]), period_s=float(period_s), phases=m)


# --------------------------------------------------------------------------- realisation
def _hankel(seq: np.ndarray, rows: int) -> np.ndarray:
    """Block Hankel (rows x q, K - rows + 1 columns) of a (K, q) sequence."""
    k, q = seq.shape
    cols = k - rows + 1
    return np.concatenate([seq[i:i + cols].T for i in range(rows)], axis=0)


def _kung(u: np.ndarray, s: np.ndarray, order: int, q: int) -> np.ndarray:
    """Multipliers of the order-``order`` realisation from the left singular vectors (shift invariance)."""
    obs = u[:, :order] * np.sqrt(s[:order])
    a = np.linalg.lstsq(obs[:-q], obs[q:], rcond=None)[0]
    return np.linalg.eigvals(a)


def _stable_flags(mu: np.ndarray, previous: np.ndarray | None, mu_tol: float) -> np.ndarray:
    if previous is None or previous.size == 0:
        return np.zeros(mu.size, dtype=bool)
    d = np.min(np.abs(mu[:, None] - previous[None, :]), axis=1)
    return d <= mu_tol * np.maximum(np.abs(mu), 1e-12)


def _exponents(mu: np.ndarray, period_s: float) -> np.ndarray:
    return np.log(mu.astype(complex)) / period_s


def _leading(mu: np.ndarray, stable: np.ndarray, period_s: float) -> complex | None:
    ok = stable & (np.abs(mu) < MAX_MULTIPLIER) & (np.abs(mu) > 0)
    if not np.any(ok):
        return None
    e = _exponents(mu[ok], period_s)
    return complex(e[np.argmax(e.real)])


@dataclass(frozen=True)
class _Fit:
    orders: np.ndarray
    multipliers: tuple
    stable: tuple
    singular_values: np.ndarray


def _fit_orders(h: np.ndarray, q: int, max_order: int, mu_tol: float) -> _Fit:
    u, s, _ = np.linalg.svd(h, full_matrices=False)
    top = min(max_order, s.size - 1, h.shape[0] - q)
    orders = np.arange(2, top + 1, 2)
    if orders.size == 0:
        raise PeriodicIdError("too little data for a realisation of order 2")
    mus, flags, prev = [], [], None
    for n in orders:
        mu = _kung(u, s, int(n), q)
        flags.append(_stable_flags(mu, prev, mu_tol))
        mus.append(mu)
        prev = mu
    return _Fit(orders=orders, multipliers=tuple(mus), stable=tuple(flags), singular_values=s / s[0])


def _choose_order(fit: _Fit, period_s: float, what: str, mu_tol: float) -> int:
    """Index into ``fit.orders`` of the model order (see the module docstring: stabilisation).

    The longest run of consecutive orders whose leading exponents lie within the pole
    tolerance (``mu_tol`` of |mu|, i.e. ``mu_tol / T_P`` in Re rho, at least
    :data:`STABLE_RE_TOL_1_S`); in it, the order whose leading exponent is the run's median.
    """
    lead = [_leading(mu, st, period_s) for mu, st in zip(fit.multipliers, fit.stable)]
    re = np.array([np.nan if z is None else z.real for z in lead])
    tol = max(STABLE_RE_TOL_1_S, mu_tol / period_s)
    best = (0, 0)
    for i in range(re.size):
        j = i
        while j < re.size and np.isfinite(re[j]) and np.ptp(re[i:j + 1]) <= tol:
            j += 1
        if j - i > best[1] - best[0]:
            best = (i, j)
    if best[1] - best[0] < STABLE_ORDERS:
        raise PeriodicIdError(f"{what}: no leading exponent is stable over {STABLE_ORDERS} consecutive model orders "
                              f"(within {tol:.3g} 1/s, orders 2-{int(fit.orders[-1])}); the records are too "
                              "noisy or too short")
    run = np.arange(*best)
    return int(run[np.argsort(re[run])[(run.size - 1) // 2]])


def _leading_at(h: np.ndarray, q: int, order: int, target: complex, period_s: float) -> float:
    """Real part of the pole of an order-``order`` realisation closest to ``target`` (jackknife)."""
    u, s, _ = np.linalg.svd(h, full_matrices=False)
    mu = _kung(u, s, order, q)
    mu_t = np.exp(target * period_s)
    return float(_exponents(mu[[int(np.argmin(np.abs(mu - mu_t)))]], period_s)[0].real)


def _jackknife_std(values: np.ndarray) -> float:
    g = values.size
    return float(math.sqrt((g - 1) / g * float(np.sum((values - values.mean()) ** 2))))


def _result(method: str, fit: _Fit, i: int, period_s: float, records: int, jack: np.ndarray,
            env_t: np.ndarray, env: np.ndarray) -> PeriodicIdentification:
    mu = fit.multipliers[i]
    st = fit.stable[i]
    e = _exponents(mu, period_s)
    order = np.argsort(-e.real)
    lead = _leading(mu, st, period_s)
    diagram = tuple((_exponents(m, period_s), f) for m, f in zip(fit.multipliers, fit.stable))
    return PeriodicIdentification(method=method, period_s=float(period_s), records=int(records),
                                  model_order=int(fit.orders[i]), exponents=e[order], leading=complex(lead),
                                  leading_std_1_s=_jackknife_std(jack), jackknife_1_s=jack,
                                  orders=fit.orders, diagram=diagram, singular_values=fit.singular_values,
                                  envelope_t_s=env_t, envelope=env)


def _check_records(records: Sequence[LiftedRecord], need: int, what: str) -> tuple[float, int]:
    if len(records) < need:
        raise PeriodicIdError(f"{what}: {len(records)} record(s); the std from the data needs >= {need}")
    q = records[0].data.shape[1]
    period = records[0].period_s
    for j, r in enumerate(records):
        if r.data.shape[1] != q:
            raise PeriodicIdError(f"{what}: record {j + 1} has {r.data.shape[1]} lifted channels, record 1 has {q}")
    return period, q


def identify_free_decays(records: Sequence[LiftedRecord], *, max_order: int = DEFAULT_MAX_ORDER,
                         block_rows: int = DEFAULT_BLOCK_ROWS) -> PeriodicIdentification:
    """Exponents from the lifted free decays of several hits (ERA / Kung, all hits in one Hankel matrix).

    Each hit contributes the block Hankel matrix of its own lifted decay as columns (a
    different initial state per hit; the shift invariance holds row-wise for all of them).
    The std is the delete-one-hit jackknife at the chosen order.

    Raises
    ------
    PeriodicIdError
        Fewer than 2 records, records shorter than ``block_rows + 1`` periods, or no leading
        exponent stable across orders.
    """
    period, q = _check_records(records, 2, "free decays")
    rows = int(block_rows)
    for j, r in enumerate(records):
        if r.data.shape[0] < rows + 2:
            raise PeriodicIdError(f"hit {j + 1}: {r.data.shape[0]} periods of free decay, need >= {rows + 2} "
                                  f"(record longer than {(rows + 2) * period:.3g} s after the hit)")
    # each hit scaled to unit energy: a hard and a soft hit weigh alike in the subspace
    blocks = [_hankel(r.data / np.linalg.norm(r.data), rows) for r in records]
    h = np.concatenate(blocks, axis=1)
    fit = _fit_orders(h, q, int(max_order), STABLE_MU_TOL)
    i = _choose_order(fit, period, "free decays", STABLE_MU_TOL)
    lead = _leading(fit.multipliers[i], fit.stable[i], period)
    n = int(fit.orders[i])
    jack = np.array([_leading_at(np.concatenate(blocks[:j] + blocks[j + 1:], axis=1), q, n, lead, period)
                     for j in range(len(blocks))])
    d0 = records[0].data
    env = np.linalg.norm(d0, axis=1)
    return _result(METHOD_FREE_DECAY, fit, i, period, len(records), jack, np.arange(env.size) * period, env)


def _covariance_sums(data: np.ndarray, lags: int, segments: int) -> list[np.ndarray]:
    """Per segment, the lifted output covariances ``R_i = mean_k Y_(k+i) Y_k^T``, i = 1 .. lags."""
    d = data - data.mean(axis=0)
    n = (d.shape[0] - lags) // segments
    out = []
    for g in range(segments):
        k = np.arange(g * n, (g + 1) * n)
        out.append(np.array([d[k + i].T @ d[k] for i in range(1, lags + 1)]) / n)
    return out


def _cov_hankel(cov: np.ndarray, rows: int) -> np.ndarray:
    """Block Hankel ``H_ab = R_(a+b+1)`` (a, b = 0 .. rows-1) of covariances ``cov[i-1] = R_i``."""
    return np.block([[cov[a + b] for b in range(rows)] for a in range(rows)])


def ambient_min_periods(block_rows: int = AMBIENT_BLOCK_ROWS, segments: int = AMBIENT_SEGMENTS) -> int:
    """Fewest lifted periods :func:`identify_ambient` accepts: each segment holds 4 x the Hankel's lags.

    (A covariance at lag i from n periods has a relative error ~ 1/sqrt(n - i); below 4 x the
    longest lag the segments' jackknife std is dominated by that error, not by the record.)
    """
    lags = 2 * int(block_rows) - 1
    return int(segments) * 4 * lags + lags


def identify_ambient(record: LiftedRecord, *, block_rows: int = AMBIENT_BLOCK_ROWS,
                     segments: int = AMBIENT_SEGMENTS, max_order: int = DEFAULT_MAX_ORDER) -> PeriodicIdentification:
    """Exponents from one lifted record under unmeasured random excitation (output-only).

    Covariance-driven subspace identification of the monodromy (Jhinaoui, Mevel & Morlier
    2012) on the lifted data: the covariances at lags of whole periods, ``R_i = C Phi^(i-1)
    G`` (the lifted force is white across periods), fill a block Hankel matrix whose column
    space is the lifted observability matrix; Kung's shift gives Phi. The factorisation
    holds for the sample sums themselves, not only for their expectations of a stationary
    process: ``E[x_(k+i) Y_k^T] = Phi^(i-1) E[x_(k+1) Y_k^T]`` for every k, because the force
    after period k is independent of the past. So a growing response (inside an unstable
    band) is identified too, its leading multiplier the more sharply the more it grows.

    Order: covariance-driven realisations of every order above the true one make noise poles,
    often near the unit circle, which a "largest stable Re rho" rule takes for the leading
    mode (measured at 1125 rpm: spurious +0.2 .. +1.3 1/s poles at orders >= 8, stable over
    neighbouring orders). The order is therefore the singular-value gap of the Hankel (the
    largest ratio ``s_n / s_(n+1)``, n <= ``max_order``), and the leading pole of that order
    must be stable: present within :data:`AMBIENT_MU_TOL` at one of the next two orders.

    Std: delete-one-segment jackknife over :data:`AMBIENT_SEGMENTS` consecutive segments of
    the record, at the chosen order. Output-only damping estimates have a relative std of
    about ``1 / sqrt(2 zeta omega T)`` (~0.06 of 2.26 1/s at 60 s and 1125 rpm); the
    covariance-driven estimate is near it (``docs/spintest.md``).

    Raises
    ------
    PeriodicIdError
        Too short a record for the Hankel and the segments, or a leading pole that is not
        stable across orders.
    """
    rows, g = int(block_rows), int(segments)
    lags = 2 * rows - 1
    k, q = record.data.shape
    need = ambient_min_periods(rows, g)
    if k < need:
        raise PeriodicIdError(f"ambient record: {k} periods, need >= {need} (longer than {need * record.period_s:.3g} s)")
    sums = _covariance_sums(record.data, lags, g)
    mean = np.mean(sums, axis=0)
    h = _cov_hankel(mean, rows)
    u, s, _ = np.linalg.svd(h, full_matrices=False)
    top = int(min(max_order, s.size - 2, h.shape[0] - q))
    if top < 3 or not s[0] > 0:
        raise PeriodicIdError("ambient record: too little data (or no response) for a realisation")
    gap_top = top - 2  # the two orders above the gap's must exist for its stabilisation check
    ratio = s[:gap_top] / np.maximum(s[1:gap_top + 1], np.finfo(float).tiny)
    n = int(np.argmax(ratio)) + 1
    orders = np.arange(1, top + 1)  # the whole diagram, for the figure
    mus = [_kung(u, s, int(o), q) for o in orders]
    flags = [np.zeros(mus[0].size, dtype=bool)] + [_stable_flags(mus[j], mus[j - 1], AMBIENT_MU_TOL)
                                                    for j in range(1, len(mus))]
    mu = mus[n - 1]
    ok = (np.abs(mu) < MAX_MULTIPLIER) & (np.abs(mu) > 0)
    if not np.any(ok):
        raise PeriodicIdError(f"ambient record: no physical pole at the order {n} of the singular-value gap")
    e = _exponents(mu, record.period_s)
    j = int(np.argmax(np.where(ok, e.real, -np.inf)))
    lead = complex(e[j])
    mu_lead = mu[j]
    later = mus[n:n + 2]
    if not any(np.min(np.abs(m - mu_lead)) <= AMBIENT_MU_TOL * abs(mu_lead) for m in later):
        raise PeriodicIdError(f"ambient record: the leading pole of order {n} (Re rho {lead.real:.4g} 1/s) is not "
                              f"stable at orders {n + 1}-{n + len(later)} (within {AMBIENT_MU_TOL:g} of |mu|); "
                              "the record is too short or too noisy")
    flags[n - 1] = flags[n - 1].copy()
    flags[n - 1][j] = True
    jack = np.array([_leading_at(_cov_hankel((mean * g - sums[i]) / (g - 1), rows), q, n, lead, record.period_s)
                     for i in range(g)])
    fit = _Fit(orders=orders, multipliers=tuple(mus), stable=tuple(flags), singular_values=s / s[0])
    order = np.argsort(-e.real)
    diagram = tuple((_exponents(m, record.period_s), f) for m, f in zip(fit.multipliers, fit.stable))
    env = np.linalg.norm(record.data, axis=1)
    return PeriodicIdentification(method=METHOD_AMBIENT, period_s=float(record.period_s), records=g, model_order=n,
                                  exponents=e[order], leading=lead, leading_std_1_s=_jackknife_std(jack),
                                  jackknife_1_s=jack, orders=orders, diagram=diagram,
                                  singular_values=fit.singular_values,
                                  envelope_t_s=np.arange(env.size) * record.period_s, envelope=env)
