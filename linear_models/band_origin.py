"""Origin of an unstable band: which parametric resonance of which whirls, computed.

Physics
-------
The periodic system is (M + dM(t)) y'' + (B + G + dG(t)) y' + K y = 0 with T_P = pi/Omega,
Omega_P = 2 Omega (Omega the rotor speed, :mod:`linear_models.rotor`). Its *averaged*
system keeps the k = 0 Fourier terms, M y'' + (B + G) y' + K y = 0: the time-invariant
gyroscopic system of the Campbell diagram (:mod:`linear_models.campbell`), with whirl
frequencies omega_i > 0 in the inertial frame, forward (F) or backward (B).

*Isotropic tube.* Write every (v, w) pair as u = v + i w. A forward whirl is
u ~ e^{+i omega_F t}, a backward one u ~ e^{-i omega_B t}: signed frequencies
nu = +omega_F, -omega_B. On the tip slopes dM(t) q = dJ e^{2 i psi} conj(q) (psi = Omega t):
the inertia asymmetry couples u to its conjugate shifted by Omega_P, i.e. a component
e^{i nu t} forces e^{i (Omega_P - nu) t}. Resonance, to first order in dJ, when both nu
and Omega_P - nu are natural signed frequencies, nu_a + nu_b = Omega_P:

1. nu_a = nu_b = omega_F,i = Omega_P / 2 = Omega: the forward 1x critical speed of
   mode i, a *principal* resonance (k = 1). In the rotor frame the whirl has frequency
   omega_F - Omega, which passes zero there; the asymmetric inertia (constant in the
   rotor frame) splits the zero-frequency pair into a real, positive eigenvalue: a
   divergence in the rotor frame, e^{lambda t} with real lambda, i.e. a fixed-frame
   exponent lambda + i Omega: Im rho = Omega_P / 2 *exactly*, multiplier negative.
2. omega_F,i + omega_F,j = Omega_P (i != j): *sum* combination of two forward whirls.
3. omega_F,i - omega_B,j = Omega_P: *difference* combination forward i / backward j.
4. -omega_B,i - omega_B,j = Omega_P: impossible (Omega > 0).

So for an isotropic tube the backward critical speed (omega_B = Omega), the 2x crossings
and omega_F + omega_B = Omega_P are *not* resonances: the rotor frame makes the system
exactly time invariant (:mod:`linear_models.rotating_frame`), the fixed-frame solution
carries only e^{rho t} and e^{(rho - i Omega_P) t}, and nothing of order k >= 2 exists.

*Anisotropic tube* (``stiffness_factor_z != 1``). K then couples u to conj(u) without
time dependence (nu -> -nu); with nu -> Omega_P - nu every shift nu -> nu + k Omega_P is
reached, and all conditions of a general real periodic system appear (Yakubovich &
Starzhinskii; Nayfeh & Mook): principal 2 omega_i = k Omega_P (the crossing of branch i
with the k x order line of the Campbell diagram, either family) and combination
omega_i +- omega_j = k Omega_P (i != j), each of strength O(dJ^a eps^b) with eps the tube
anisotropy; damping decides which of them is actually unstable.

*What the exponent says.* At a principal resonance of order k the two components
e^{i nu t}, e^{i (k Omega_P - nu) t} lock at nu = k Omega_P / 2, so Im rho = k Omega_P / 2
(mod Omega_P): r = |Im rho| / (Omega_P / 2) folded into [0, 1] is k mod 2 (the
multiplier is real, negative for odd k). At a combination omega_a +- omega_b = k Omega_P
the components lock at the midpoint, nu = (omega_a -+ omega_b + k Omega_P) / 2 for the
sum / difference, a generic r. The principal conditions are the Campbell crossings; the
combination conditions are not on the diagram.

Method
------
For a band [lo, hi] (edges of a stability map): max Re rho is sampled and maximised
(Brent) to find the peak -- for all bands of a map at once by Newton's method on three-point
stencils with the map's own truncation (:func:`_map_peaks`); there the Floquet monodromy
gives the leading exponent rho and its eigenvector x0. Every condition 2 omega_a,
omega_a + omega_b, |omega_a - omega_b| = k Omega_P of the averaged system whose speed lies
inside the band is found (sign changes on the samples, solved on the interpolating
polynomial of the whirl frequencies through the samples where its error is certified
small, else by brentq on the eigen-solve). A condition *explains* the band when it is
consistent with the computed exponent: (a) r predicted by the locking frequency agrees
with r measured (``IMAG_TOL``), and (b) the whirls it names carry most of the energy of
the unstable solution x0 expanded in the averaged system's modes
(``PARTICIPATION_MIN``). The consistent condition with the largest participation gives
the kind; if none is consistent (nothing lies inside, or what lies inside does not match
the exponent) the band is "unexplained" and the conditions found are listed, never
guessed. Modes are numbered 1-based by frequency rank within their whirl family at the
condition's speed (the numbering of :func:`linear_models.campbell.critical_speeds`).

With a ``system_builder`` (a deliberately wrong model) the averaged system is that of
the builder (its k = 0 terms, B' + Omega G_1' affine in speed, checked), so a flipped
gyroscopic sign swaps the whirl senses as the model says; ``campbell_crossings`` always
lists the description's own Campbell crossings (the correct model) inside the band.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
from scipy import linalg, optimize

from physical_description import Description

from .campbell import ORDERS, GyroscopicSystem, critical_speeds, gyroscopic_system
from .campbell import whirl_spectrum
from .fem import structure_matrices
from .floquet import floquet
from .periodic import PeriodicSystem
from .rotor import MIN_SPEED_RPM, glider_system, parameter_period_s, speed_rad_s
from .stability import Stability, classify, unstable_margin
from .stability_map import StabilityMap, max_real_exponent_at, max_real_exponents_near, unstable_bands

__all__ = [
    "BandOriginError",
    "KINDS",
    "ResonanceCondition",
    "CampbellCrossing",
    "BandOrigin",
    "MapBandOrigins",
    "band_origin",
    "exponent_origin",
    "map_band_origins",
    "imag_over_half_omega_p",
]

KINDS = ("forward-critical", "backward-critical", "sum-combination", "difference-combination", "unexplained")

# Speeds sampled across a band for the peak bracket and the sign changes of the conditions.
# The conditions are smooth in speed (whirl frequencies move by ~1e-3 relative across a
# band); 9 points resolve any single crossing per condition in bands up to ~100 rpm wide.
N_SAMPLES = 9
# Peak of max Re rho located to this (rpm); Re rho is flat at the peak, so the exponent
# examined there is insensitive to it.
PEAK_XTOL_RPM = 0.01
# Measured r = |Im rho| / (Omega_P / 2) must match the locking prediction within this.
# At a principal resonance r is exactly 0 or 1 (real multiplier; round-off ~1e-12);
# at a combination the locking frequency is the midpoint only to first order in the
# detuning, which inside a band is below the coupling strength ~ dJ / J_m * omega
# (measured < 1e-2 on the glider cases of tests/test_band_origin.py).
IMAG_TOL = 0.05
# The whirls a condition names must carry at least this energy fraction of the unstable
# Floquet solution (expanded in the averaged modes) for the condition to explain it.
# Measured: > 0.99 at the resonances of the test cases, < 1e-3 for spurious high-order
# conditions that merely fall inside a band.
PARTICIPATION_MIN = 0.5
# ... and each whirl of a combination at least this fraction: at a combination resonance
# energy flows into both whirls (Manley-Rowe: E_a / omega_a = E_b / omega_b for the sum
# type), so a combination with one silent whirl is a principal resonance of the other
# that merely shares the band. Spurious partners measured < 1e-3.
PARTICIPATION_EACH_MIN = 0.05
# Matching the eigen-solve of the averaged state matrix to the Campbell whirl spectrum:
# both solve the same system, so the frequencies agree to round-off (relative).
SPECTRUM_MATCH_RTOL = 1e-8
# The builder's averaged damping C_0(Omega) must be affine in Omega (B' + Omega G_1') to
# this relative accuracy (round-off of the finite difference ~1e-13).
AFFINE_RTOL = 1e-9
# brentq tolerance on the speed of a condition, rpm.
CONDITION_XTOL_RPM = 1e-6

SystemBuilder = Callable[..., PeriodicSystem]


class BandOriginError(ValueError):
    """Bad band / speed, a band without an unstable speed, or a builder whose averaged system is not gyroscopic."""


@dataclass(frozen=True)
class ResonanceCondition:
    """A resonance condition of the averaged system that holds inside a band.

    Attributes
    ----------
    kind : "forward-critical" / "backward-critical" (principal, 2 omega_a = k Omega_P),
        "sum-combination" (omega_a + omega_b = k Omega_P) or "difference-combination".
    modes : 1-based mode numbers within their whirl family, one per whirl.
    whirls : "forward" / "backward", one per mode.
    order : k.
    crossing_rpm : speed where the condition holds exactly.
    predicted_imag_over_half_omega_p : r of the locking frequency at the examined speed.
    participation : energy fraction of the named whirls in the unstable Floquet solution.
    weakest_participation : the smallest fraction carried by one of the named whirls.
    consistent : all checks pass: r within IMAG_TOL, participation >= PARTICIPATION_MIN,
        weakest_participation >= PARTICIPATION_EACH_MIN.
    """

    kind: str
    modes: tuple[int, ...]
    whirls: tuple[str, ...]
    order: int
    crossing_rpm: float
    predicted_imag_over_half_omega_p: float
    participation: float
    weakest_participation: float
    consistent: bool

    def to_dict(self) -> dict:
        return {"kind": self.kind, "modes": list(self.modes), "whirls": list(self.whirls), "order": self.order,
                "crossing_rpm": self.crossing_rpm,
                "predicted_imag_over_half_omega_p": self.predicted_imag_over_half_omega_p,
                "participation": self.participation, "weakest_participation": self.weakest_participation,
                "consistent": self.consistent}


@dataclass(frozen=True)
class CampbellCrossing:
    """A critical speed of the description's Campbell diagram (:func:`critical_speeds`) inside a band."""

    whirl: str
    mode: int
    order: int
    speed_rpm: float

    def to_dict(self) -> dict:
        return {"whirl": self.whirl, "mode": self.mode, "order": self.order, "speed_rpm": self.speed_rpm}


@dataclass(frozen=True)
class BandOrigin:
    """The computed origin of one unstable band (or of the leading exponent at one speed).

    Attributes
    ----------
    band_rpm : (lo, hi), rpm.
    kind : one of :data:`KINDS`.
    modes, whirls, order, crossing_rpm : of the explaining condition (empty / None if unexplained).
    exponent_imag_over_half_omega_p : measured r = |Im rho| / (Omega_P / 2) in [0, 1] of the
        leading Floquet exponent at ``speed_rpm``.
    speed_rpm : where the exponent was examined (the band's peak for :func:`band_origin`).
    real_exponent_1_s : Re rho there, 1/s.
    peak_rpm, peak_real_exponent_1_s : the band's maximum of max Re rho.
    participation : energy fraction of the explaining whirls (NaN if unexplained).
    dominant_whirls : ((whirl, mode, energy fraction), ...) of the averaged whirls carrying at
        least PARTICIPATION_EACH_MIN of the unstable solution, largest first: what the
        exponent is made of, whether or not a condition inside the band explains it.
    conditions : every condition of the averaged system inside the band, checked.
    campbell_crossings : the description's Campbell crossings (1x, 2x) inside the band.
    """

    band_rpm: tuple[float, float]
    kind: str
    modes: tuple[int, ...]
    whirls: tuple[str, ...]
    order: int | None
    crossing_rpm: float | None
    exponent_imag_over_half_omega_p: float
    speed_rpm: float
    real_exponent_1_s: float
    peak_rpm: float
    peak_real_exponent_1_s: float
    participation: float
    dominant_whirls: tuple[tuple[str, int, float], ...]
    conditions: tuple[ResonanceCondition, ...]
    campbell_crossings: tuple[CampbellCrossing, ...]

    def to_dict(self) -> dict:
        return {
            "band_rpm": [float(self.band_rpm[0]), float(self.band_rpm[1])],
            "kind": self.kind, "modes": list(self.modes), "whirls": list(self.whirls), "order": self.order,
            "crossing_rpm": self.crossing_rpm,
            "exponent_imag_over_half_omega_p": self.exponent_imag_over_half_omega_p,
            "speed_rpm": self.speed_rpm, "real_exponent_1_s": self.real_exponent_1_s,
            "peak_rpm": self.peak_rpm, "peak_real_exponent_1_s": self.peak_real_exponent_1_s,
            "participation": None if np.isnan(self.participation) else self.participation,
            "dominant_whirls": [{"whirl": w, "mode": m, "energy_fraction": e} for w, m, e in self.dominant_whirls],
            "conditions": [c.to_dict() for c in self.conditions],
            "campbell_crossings": [c.to_dict() for c in self.campbell_crossings],
        }


@dataclass(frozen=True)
class MapBandOrigins:
    """Band origins of a stability map, nested like ``StabilityMap.unstable_bands_rpm``.

    Attributes
    ----------
    damping_ratios, asymmetry_factors : the map's grid.
    origins : [damping][asymmetry] -> tuple of :class:`BandOrigin`, one per band.
    """

    damping_ratios: tuple[float, ...]
    asymmetry_factors: tuple[float, ...]
    origins: tuple[tuple[tuple[BandOrigin, ...], ...], ...]

    def to_dict(self) -> dict:
        return {"damping_ratios": list(self.damping_ratios), "asymmetry_factors": list(self.asymmetry_factors),
                "band_origins": [[[o.to_dict() for o in cell] for cell in row] for row in self.origins]}


# ---------------------------------------------------------------------------------
# the averaged system and its whirls
# ---------------------------------------------------------------------------------
def imag_over_half_omega_p(imag_rad_s: float, parameter_frequency_rad_s: float) -> float:
    """|nu| folded modulo Omega_P into [0, Omega_P/2], divided by Omega_P/2: 0 (mu > 0) ... 1 (mu < 0)."""
    op = float(parameter_frequency_rad_s)
    x = float(np.mod(imag_rad_s, op))
    return min(x, op - x) / (0.5 * op)


def _builder_averaged(desc: Description, build: SystemBuilder, speeds_rpm: Sequence[float]) -> GyroscopicSystem:
    """Averaged system M_0 y'' + (B' + Omega G_1') y' + K_0 y = 0 of a builder, from its k = 0 terms."""
    base = gyroscopic_system(desc)
    st = structure_matrices(desc)
    sa, sm, sb = (float(s) for s in speeds_rpm)
    pa, pm, pb = (build(desc, s, structure=st) for s in (sa, sm, sb))
    (oa, om, ob) = (speed_rad_s(s) for s in (sa, sm, sb))
    c = [np.real(p.coefficient("damping", 0)) for p in (pa, pm, pb)]
    g1 = (c[2] - c[0]) / (ob - oa)
    b = c[0] - oa * g1
    scale = max(1.0, float(np.max(np.abs(c[1]))))
    if float(np.max(np.abs(b + om * g1 - c[1]))) > AFFINE_RTOL * scale:
        raise BandOriginError("system_builder: its averaged damping C_0 is not B + Omega G_1 (affine in speed); "
                              "the whirl spectrum of its averaged system is undefined")
    m0 = np.real(pa.coefficient("mass", 0))
    k0 = np.real(pa.coefficient("stiffness", 0))
    for p in (pm, pb):
        if not (np.allclose(np.real(p.coefficient("mass", 0)), m0, rtol=AFFINE_RTOL, atol=0.0)
                and np.allclose(np.real(p.coefficient("stiffness", 0)), k0, rtol=AFFINE_RTOL, atol=0.0)):
            raise BandOriginError("system_builder: its averaged mass or stiffness depends on the speed")
    lam, phi = linalg.eigh(k0, m0)
    pairs = getattr(build, "plane_pairs", None)  # a builder in its own (reduced) coordinates pairs them itself
    if pairs is not None:
        base = dataclasses.replace(base, horizontal=np.asarray(pairs[0]), vertical=np.asarray(pairs[1]))
    elif m0.shape[0] != base.n_dof:
        raise BandOriginError(f"system_builder: its {m0.shape[0]} coordinates are not the mesh's {base.n_dof} DOFs "
                              "and it names no plane pairs (plane_pairs) for the whirl senses")
    return dataclasses.replace(
        base, mass=m0, damping=b, stiffness=k0, gyroscopic_per_rad_s=g1, modal_basis=phi,
        modal_omega_rad_s=np.sqrt(np.clip(lam, 0.0, None)), modal_damping=phi.T @ b @ phi,
        modal_gyroscopic_per_rad_s=phi.T @ g1 @ phi)


def _branches_hz(sys: GyroscopicSystem, speed_rpm: float) -> tuple[np.ndarray, np.ndarray]:
    """Forward and backward whirl frequencies (ascending, Hz) of the averaged system at one speed."""
    sp = whirl_spectrum(sys, float(speed_rpm))
    fw = sp.whirl > 0.0
    return sp.freq_hz[fw], sp.freq_hz[~fw]


def _branch_labels(sys: GyroscopicSystem, speed_rpm: float) -> list[tuple[str, int]]:
    """(whirl, 1-based mode) of each eigenvalue of the spectrum, in ascending frequency."""
    sp = whirl_spectrum(sys, float(speed_rpm))
    out, counts = [], {"forward": 0, "backward": 0}
    for r in sp.whirl:
        fam = "forward" if r > 0.0 else "backward"
        counts[fam] += 1
        out.append((fam, counts[fam]))
    return out


def _participation(sys: GyroscopicSystem, speed_rpm: float, x0: np.ndarray) -> dict[tuple[str, int], float]:
    """Energy fraction of each averaged whirl (whirl, mode) in the state x0 = [y, y'].

    x0 is expanded in the eigenvectors X_m = [y_m, lambda_m y_m] of the averaged state
    matrix; mode m carries |c_m|^2 (y_m^H K y_m + |lambda_m|^2 y_m^H M y_m) / 2 (cross
    terms of non-orthogonal damped gyroscopic modes are neglected), conjugates summed.
    """
    om = speed_rad_s(speed_rpm)
    c0 = sys.damping + om * sys.gyroscopic_per_rad_s
    p0 = PeriodicSystem(2.0 * om, mass={0: sys.mass}, damping={0: c0}, stiffness={0: sys.stiffness})
    lam, x = np.linalg.eig(p0.state_matrix_at(0.0))
    n = sys.n_dof
    coef = np.linalg.solve(x, x0)
    y = x[:n]
    energy = 0.5 * (np.real(np.einsum("im,ij,jm->m", y.conj(), sys.stiffness, y))
                    + np.abs(lam) ** 2 * np.real(np.einsum("im,ij,jm->m", y.conj(), sys.mass, y)))
    w = np.abs(coef) ** 2 * energy
    up = np.flatnonzero(lam.imag > 0.0)
    up = up[np.argsort(lam.imag[up])]
    ref = whirl_spectrum(sys, float(speed_rpm)).freq_hz
    got = lam.imag[up] / (2 * np.pi)
    if up.size != ref.size or np.max(np.abs(got - ref)) > SPECTRUM_MATCH_RTOL * np.max(ref):
        raise RuntimeError("averaged state matrix and whirl spectrum disagree (internal error)")
    total = float(np.sum(w))
    out: dict[tuple[str, int], float] = {}
    for k, label in zip(up, _branch_labels(sys, speed_rpm)):
        partner = int(np.argmin(np.abs(lam - np.conj(lam[k]))))
        out[label] = float((w[k] + w[partner]) / total)
    return out


# ---------------------------------------------------------------------------------
# resonance conditions inside a band
# ---------------------------------------------------------------------------------
def _labelled(sys: GyroscopicSystem, speed_rpm: float) -> dict[tuple[str, int], float]:
    fw, bw = _branches_hz(sys, speed_rpm)
    out = {("forward", i + 1): float(f) for i, f in enumerate(fw)}
    out.update({("backward", i + 1): float(f) for i, f in enumerate(bw)})
    return out


def _combination_value(freqs: dict, a, b, op: str) -> float:
    """2 f_a (principal), f_a + f_b (sum) or |f_a - f_b| (difference), Hz."""
    if op == "principal":
        return 2.0 * freqs[a]
    if op == "sum":
        return freqs[a] + freqs[b]
    return abs(freqs[a] - freqs[b])


def _locking_ratio(freqs: dict, a, b, op: str, order: int, speed_rpm: float) -> float:
    """Predicted r of the exponent: the locking frequency of the two components (module doc)."""
    fp = speed_rpm / 30.0  # Omega_P in Hz
    if op == "principal":
        nu = 0.5 * order * fp
    elif op == "sum":
        nu = 0.5 * (freqs[a] - freqs[b] + order * fp)
    else:
        hi, lo = (a, b) if freqs[a] >= freqs[b] else (b, a)
        nu = 0.5 * (freqs[hi] + freqs[lo] + order * fp)
    return imag_over_half_omega_p(nu, fp)


class _BranchLost(Exception):
    """A (whirl, rank) label is absent at some speed: a nearly linear whirl changed sense (anisotropic tube)."""


def _value(labelled, s: float, a, b, op: str) -> float:
    freqs = labelled(s)
    if a not in freqs or b not in freqs:
        raise _BranchLost
    return _combination_value(freqs, a, b, op)


def _condition_roots(sys: GyroscopicSystem, samples: np.ndarray,
                     speed_rpm: float) -> list[tuple[tuple, tuple, str, int, float]]:
    """(a, b, op, k, speed) for every condition value = k Omega_P crossed between the samples.

    Only whirls labelled alike at every sample and at ``speed_rpm`` are combined; a
    condition whose whirl loses its label inside a sample interval (a nearly linear whirl
    of an anisotropic tube changing sense) cannot be followed there and is not reported.

    Each root is first solved on the interpolating polynomial of the whirl frequencies
    through the samples (:func:`_interpolated_roots`); where that is not certified to
    CONDITION_XTOL_RPM the condition is solved by brentq on the eigen-solve itself.
    """
    table = [_labelled(sys, s) for s in samples]
    known = dict(zip((float(s) for s in samples), table))

    def labelled(s: float) -> dict:  # brentq starts at the sample ends: their spectra are known
        if s not in known:
            known[s] = _labelled(sys, s)
        return known[s]

    labels = sorted(set(_labelled(sys, speed_rpm)).intersection(*table))
    freqs = np.array([[t[lab] for lab in labels] for t in table]).reshape(samples.size, len(labels))
    candidates = _candidates(labels, freqs, samples)
    fast = _interpolated_roots(samples, freqs, labelled, labels, candidates)
    roots, seen = [], {}
    for (a, b, op, k, i, g0, g1), x in zip(candidates, fast):
        s0, s1 = float(samples[i]), float(samples[i + 1])
        if x is None:
            try:
                x = s0 if g0 == 0.0 else s1 if g1 == 0.0 else float(optimize.brentq(
                    lambda s: _value(labelled, s, a, b, op) - k * s / 30.0, s0, s1, xtol=CONDITION_XTOL_RPM))
            except _BranchLost:
                continue
        same = seen.setdefault((a, b, op, k), [])
        if not any(abs(y - x) < 1e-3 for y in same):  # a root on a sample, found from both sides
            same.append(x)
            roots.append((a, b, op, k, x))
    return roots


def _candidates(labels: list, freqs: np.ndarray, samples: np.ndarray) -> list[tuple]:
    """(a, b, op, k, interval, g0, g1): every condition value = k Omega_P whose sides differ at an interval's ends.

    ``freqs``: [sample][label] whirl frequencies, Hz; g = value - k Omega_P (Hz) at the two
    ends. Combinations in the order principal (a), then (a, b) sum, difference for a < b.
    """
    n = len(labels)
    pairs = [(i, i, "principal") for i in range(n)]
    pairs += [(i, j, op) for i in range(n) for j in range(i + 1, n) for op in ("sum", "difference")]
    if not pairs:
        return []
    ia, ib = (np.array([p[q] for p in pairs], dtype=int) for q in (0, 1))
    op = np.array([p[2] for p in pairs])
    fa, fb = freqs[:, ia], freqs[:, ib]
    value = np.where(op == "principal", 2.0 * fa, np.where(op == "sum", fa + fb, np.abs(fa - fb)))
    fp = samples / 30.0
    q = value / fp[:, None]  # [sample][combination], in units of Omega_P
    k_lo = np.maximum(1.0, np.ceil(np.minimum(q[:-1], q[1:])))
    k_hi = np.floor(np.maximum(q[:-1], q[1:]))
    out = []
    for c, i in np.argwhere((k_hi >= k_lo).T):  # combination-major, as the conditions are listed
        a, b = labels[ia[c]], labels[ib[c]]
        out += [(a, b, str(op[c]), k, int(i), (q[i, c] - k) * fp[i], (q[i + 1, c] - k) * fp[i + 1])
                for k in range(int(k_lo[i, c]), int(k_hi[i, c]) + 1)]
    return out


# Interpolated condition roots are used where the interpolation error of the whirl
# frequencies, estimated at the interval's midpoint (where the nodal polynomial of the
# equispaced samples peaks), moves the root by at most this fraction of CONDITION_XTOL_RPM.
# Measured on every band of the glider maps: frequency error ~3e-12 Hz (round-off of the
# eigen-solve) on slopes |d g / d speed| >= 1e-2 Hz/rpm, i.e. root errors ~3e-10 rpm.
INTERPOLATED_ROOT_SAFETY = 0.1
# Newton iterations on the interpolating polynomials (quadratic convergence from the chord's
# root of a nearly linear function: 3-4 are used; all candidates of a band iterate together).
INTERPOLATED_NEWTON_STEPS = 12


def _interpolated_roots(samples: np.ndarray, freqs: np.ndarray, labelled, labels: list,
                        candidates: list) -> list[float | None]:
    """Root speed of each candidate (a, b, op, k, interval, g0, g1) on the interpolant, or None.

    The frequencies of ``labels`` through all samples are interpolated by the polynomial of
    degree N_SAMPLES - 1 in t = (speed - middle) / half-width; each candidate's
    g(t) = value(t) - k Omega_P(t) (Hz) is solved by Newton's method from the chord's root,
    all candidates at once. A root is None (to be solved on the eigen-solve) when its
    interval's midpoint spectrum lacks one of its whirls, the interpolation error there is
    too large (see INTERPOLATED_ROOT_SAFETY), the two whirls of a difference swap order in
    the interval, or Newton's method does not converge inside the interval.
    """
    out: list[float | None] = [None] * len(candidates)
    if not candidates or not labels:
        return out
    mid, hw = 0.5 * (samples[0] + samples[-1]), 0.5 * (samples[-1] - samples[0])
    col = {lab: j for j, lab in enumerate(labels)}
    coef = np.linalg.solve(np.vander((samples - mid) / hw, samples.size), freqs)  # rows: t^(n-1) ... t^0
    err: dict[int, dict] = {}
    idx, polys, start, bounds, errs = [], [], [], [], []
    for c, (a, b, op, k, i, g0, g1) in enumerate(candidates):
        if i not in err:
            sm = 0.5 * (float(samples[i]) + float(samples[i + 1]))
            spec, at = labelled(sm), np.vander([(sm - mid) / hw], samples.size)[0] @ coef
            err[i] = {lab: abs(float(at[col[lab]]) - spec[lab]) for lab in labels if lab in spec}
        if a not in err[i] or b not in err[i]:
            continue
        if op == "principal":
            poly = 2.0 * coef[:, col[a]]
        elif op == "sum":
            poly = coef[:, col[a]] + coef[:, col[b]]
        else:  # |f_a - f_b|, the order of the two kept across the interval
            d0, d1 = freqs[i, col[a]] - freqs[i, col[b]], freqs[i + 1, col[a]] - freqs[i + 1, col[b]]
            if d0 * d1 <= 0.0:
                continue
            poly = np.sign(d0) * (coef[:, col[a]] - coef[:, col[b]])
        poly[-2:] -= (k * hw / 30.0, k * mid / 30.0)  # - k Omega_P(t) in Hz, Omega_P = speed / 30
        t0, t1 = (float(samples[i]) - mid) / hw, (float(samples[i + 1]) - mid) / hw
        idx.append(c)
        polys.append(poly)
        start.append(t0 + (t1 - t0) * g0 / (g0 - g1) if g0 != g1 else 0.5 * (t0 + t1))
        bounds.append((t0, t1))
        errs.append(2.0 * max(err[i][a], err[i][b]))
    if not idx:
        return out
    p = np.array(polys)
    dp = p[:, :-1] * np.arange(p.shape[1] - 1, 0, -1)
    t = np.array(start)
    with np.errstate(divide="ignore", invalid="ignore"):  # a zero slope gives a non-finite t: not accepted
        for _ in range(INTERPOLATED_NEWTON_STEPS):
            step = _horner(p, t) / _horner(dp, t)
            t = t - step
            if np.all(np.abs(step) * hw <= 1e-3 * CONDITION_XTOL_RPM):
                break
        bound_rpm = np.array(errs) * hw / np.abs(_horner(dp, t))
    t0, t1 = np.array(bounds).T
    ok = ((np.abs(step) * hw <= 1e-3 * CONDITION_XTOL_RPM) & (t0 <= t) & (t <= t1)
          & (bound_rpm <= INTERPOLATED_ROOT_SAFETY * CONDITION_XTOL_RPM))
    for c, x, good in zip(idx, mid + hw * t, ok):
        if good:
            out[c] = float(x)
    return out


def _horner(coef: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Row-wise polynomials (highest power first) at the points t, one point per row."""
    v = coef[:, 0].copy()
    for c in coef[:, 1:].T:
        v = v * t + c
    return v


def _conditions(sys: GyroscopicSystem, samples: np.ndarray, speed_rpm: float, r_meas: float,
                part: dict) -> list[ResonanceCondition]:
    freqs = _labelled(sys, speed_rpm)
    out = []
    for a, b, op, k, x in _condition_roots(sys, samples, speed_rpm):
        named = (a,) if op == "principal" else (a, b)
        if op == "difference" and freqs[b] > freqs[a]:
            named = (b, a)
        kind = f"{a[0]}-critical" if op == "principal" else f"{op}-combination"
        r_pred = _locking_ratio(freqs, a, b, op, k, speed_rpm)
        p = float(sum(part.get(n, 0.0) for n in named))
        weakest = float(min(part.get(n, 0.0) for n in named))
        ok = abs(r_pred - r_meas) <= IMAG_TOL and p >= PARTICIPATION_MIN and weakest >= PARTICIPATION_EACH_MIN
        out.append(ResonanceCondition(kind, tuple(n[1] for n in named), tuple(n[0] for n in named), int(k),
                                      float(x), float(r_pred), p, weakest, bool(ok)))
    return sorted(out, key=lambda c: (not c.consistent, -c.weakest_participation, c.order))


def _campbell_crossings(desc: Description, lo: float, hi: float,
                        table: Sequence[CampbellCrossing] | None = None) -> tuple[CampbellCrossing, ...]:
    """The description's Campbell crossings inside [lo, hi], from ``table`` if given.

    ``table``: :func:`_campbell_table` of ``desc`` (or of a description differing only in
    dJ, which the averaged system ignores) up to at least ``hi``.
    """
    table = _campbell_table(desc, hi) if table is None else table
    return tuple(c for c in table if lo <= c.speed_rpm <= hi)


def _campbell_table(desc: Description, max_speed_rpm: float,
                    system: GyroscopicSystem | None = None) -> tuple[CampbellCrossing, ...]:
    """Every 1x, 2x crossing of :func:`critical_speeds` whose undamped speed is <= ``max_speed_rpm``, sorted.

    ``system``: the averaged system to take them from (default: the description's own).
    """
    out = []
    for order in ORDERS:
        cs = critical_speeds(desc, order, max_speed_rpm=max_speed_rpm, system=system)
        for whirl, per_mode in (("forward", cs.forward_rpm), ("backward", cs.backward_rpm)):
            out += [CampbellCrossing(whirl, m + 1, order, float(x)) for m, xs in enumerate(per_mode) for x in xs]
    return tuple(sorted(out, key=lambda c: c.speed_rpm))


# ---------------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------------
def _check_band(band_rpm) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in band_rpm)
    except (TypeError, ValueError) as exc:
        raise BandOriginError(f"band_rpm = {band_rpm!r}: expected two speeds (lo, hi) in rpm") from exc
    if not (np.isfinite(lo) and np.isfinite(hi) and MIN_SPEED_RPM <= lo < hi):
        raise BandOriginError(f"band_rpm = {band_rpm!r}: need finite {MIN_SPEED_RPM:g} <= lo < hi rpm")
    return lo, hi


def _peak(desc, lo, hi, samples, method, harmonics, builder) -> tuple[float, float]:
    def f(s):
        return max_real_exponent_at(desc, float(s), method, harmonics, builder)

    vals = np.array([f(s) for s in samples])
    i = int(np.argmax(vals))
    a, b = float(samples[max(i - 1, 0)]), float(samples[min(i + 1, samples.size - 1)])
    res = optimize.minimize_scalar(lambda s: -f(s), bounds=(a, b), method="bounded",
                                   options={"xatol": PEAK_XTOL_RPM})
    if -res.fun > vals[i]:
        return float(res.x), float(-res.fun)
    return float(samples[i]), float(vals[i])


def _leading(desc: Description, speed_rpm: float, build: SystemBuilder):
    """Leading Floquet exponent, its multiplier's eigenvector x0 = [y, y'] and Omega_P."""
    p = build(desc, speed_rpm)
    fl = floquet(p)
    k = int(np.argmax(fl.exponents.real))
    mu, vec = np.linalg.eig(fl.monodromy)
    x0 = vec[:, int(np.argmin(np.abs(mu - fl.multipliers[k])))]
    return complex(fl.exponents[k]), x0, p.parameter_frequency


def _analyse(desc: Description, band: tuple[float, float], speed_rpm: float | None, method: str,
             harmonics: int, system_builder: SystemBuilder | None, peak=None, averaged=None,
             campbell=None) -> BandOrigin:
    """``peak`` (rpm, max Re rho) if already located (:func:`map_band_origins`), else searched here.

    ``averaged`` (the description's :func:`gyroscopic_system`, only without a builder) and
    ``campbell`` (its :func:`_campbell_table` up to at least the band's top) if already
    computed for another band of the same damping ratio (both ignore dJ).
    """
    lo, hi = band
    build = system_builder or glider_system
    samples = np.linspace(lo, hi, N_SAMPLES)
    peak_rpm, peak_re = peak if peak is not None else _peak(desc, lo, hi, samples, method, harmonics,
                                                            system_builder)
    if unstable_margin(peak_re, parameter_period_s(peak_rpm)) <= 0:
        raise BandOriginError(f"band_rpm = [{lo:g}, {hi:g}]: no unstable speed inside (max Re rho = "
                              f"{peak_re:.3g} 1/s at {peak_rpm:.2f} rpm)")
    at = peak_rpm if speed_rpm is None else float(speed_rpm)
    rho, x0, om_p = _leading(desc, at, build)
    if system_builder is not None:
        sys = _builder_averaged(desc, system_builder, (lo, 0.5 * (lo + hi), hi))
    else:
        sys = averaged if averaged is not None else gyroscopic_system(desc)
    r_meas = imag_over_half_omega_p(rho.imag, om_p)
    part = _participation(sys, at, x0)
    conds = _conditions(sys, samples, at, r_meas, part)
    best = conds[0] if conds and conds[0].consistent else None
    return BandOrigin(
        band_rpm=(lo, hi), kind=best.kind if best else "unexplained", modes=best.modes if best else (),
        whirls=best.whirls if best else (), order=best.order if best else None,
        crossing_rpm=best.crossing_rpm if best else None, exponent_imag_over_half_omega_p=float(r_meas),
        speed_rpm=float(at), real_exponent_1_s=float(rho.real), peak_rpm=peak_rpm,
        peak_real_exponent_1_s=peak_re, participation=best.participation if best else float("nan"),
        dominant_whirls=tuple(sorted(((w, m, e) for (w, m), e in part.items() if e >= PARTICIPATION_EACH_MIN),
                                     key=lambda t: -t[2])),
        conditions=tuple(conds), campbell_crossings=_campbell_crossings(desc, lo, hi, campbell if campbell is not None
                                                                        else _builder_campbell(desc, hi, system_builder)))


def _builder_campbell(desc: Description, hi: float, system_builder) -> tuple[CampbellCrossing, ...] | None:
    """The Campbell table on a builder's own averaged system (a fine mesh's modal basis), None without one."""
    own = getattr(system_builder, "gyroscopic_system", None)
    return None if own is None else _campbell_table(desc, hi, own(desc))


def band_origin(desc: Description, band_rpm: Sequence[float], *, method: str = "hill", harmonics: int | None = None,
                system_builder: SystemBuilder | None = None) -> BandOrigin:
    """Origin of one unstable band of ``desc`` (see the module docstring).

    Parameters
    ----------
    desc : the description whose band it is (its own zeta and dJ).
    band_rpm : (lo, hi), rpm, e.g. an entry of ``StabilityMap.unstable_bands_rpm``.
    method, harmonics : how max Re rho is evaluated for the peak search (as in the map): a
        name of :data:`linear_models.methods.METHODS` and, for Hill, L; ``harmonics=None`` chooses L per point by the edge-weight criterion (a fixed L = 2 is
        under-resolved on anisotropic tubes, which need L ~ 4).
    system_builder : replaces :func:`~linear_models.rotor.glider_system` (a mutated model).

    Examples
    --------
    >>> from physical_description import default_description
    >>> o = band_origin(default_description(), (1291.63, 1306.95))
    >>> o.kind, o.modes, o.order, round(o.crossing_rpm, 1)
    ('forward-critical', (1,), 1, 1298.8)
    """
    return _analyse(desc, _check_band(band_rpm), None, method, harmonics, system_builder)


# Half-width of the first step outward from a speed when looking for the band around it,
# relative to the speed (bands of the glider are 1-10 % wide); the step doubles until a
# stable speed is found or BAND_SEARCH_MAX_FACTOR times (or below 1/that of) the speed.
BAND_SEARCH_REL = 0.002
BAND_SEARCH_MAX_FACTOR = 4.0


def _band_around(desc, speed_rpm, method, harmonics, builder) -> tuple[float, float]:
    def f(s):
        return max_real_exponent_at(desc, s, method, harmonics, builder)

    pts = {speed_rpm: f(speed_rpm)}
    for sign, limit in ((-1.0, max(MIN_SPEED_RPM, speed_rpm / BAND_SEARCH_MAX_FACTOR)),
                        (1.0, speed_rpm * BAND_SEARCH_MAX_FACTOR)):
        step = BAND_SEARCH_REL * speed_rpm
        while True:
            s = speed_rpm + sign * step
            s = max(s, limit) if sign < 0 else min(s, limit)
            pts[s] = f(s)
            if unstable_margin(pts[s], parameter_period_s(s)) <= 0 or s == limit:
                break
            step *= 2.0
    sp = np.array(sorted(pts))
    bands = unstable_bands(desc, sp, np.array([pts[s] for s in sp]), method=method, harmonics=harmonics,
                           system_builder=builder)
    return next(b for b in bands if b[0] <= speed_rpm <= b[1])


def exponent_origin(desc: Description, speed_rpm: float, *, method: str = "hill", harmonics: int | None = None,
                    system_builder: SystemBuilder | None = None) -> BandOrigin | None:
    """Origin of the leading exponent at one speed if it is unstable, else None.

    "Unstable" is the one verdict rule, :func:`linear_models.stability.classify`.

    The band containing ``speed_rpm`` is located (steps outward, edges by Brent's method)
    and the conditions inside it are checked against the Floquet exponent *at this speed*.
    """
    s = float(speed_rpm)
    if not (np.isfinite(s) and s >= MIN_SPEED_RPM):
        raise BandOriginError(f"speed_rpm = {speed_rpm!r}: must be >= {MIN_SPEED_RPM:g} rpm")
    # the one verdict rule (growth per period T_P = 30 / rpm s), as ``rotorstab stability`` reports it
    if classify(max_real_exponent_at(desc, s, method, harmonics, system_builder), 30.0 / s) is not Stability.UNSTABLE:
        return None
    band = _band_around(desc, s, method, harmonics, system_builder)
    return _analyse(desc, band, s, method, harmonics, system_builder)


def map_band_origins(desc: Description, smap: StabilityMap, *,
                     system_builder: SystemBuilder | None = None) -> MapBandOrigins:
    """Origins of every band of a stability map computed from ``desc`` (same builder).

    Each (zeta, f_dJ) cell uses ``desc.with_damping_ratio(zeta).with_asymmetry_factor(f_dJ)``
    as :func:`~linear_models.stability_map.stability_map` does. The peaks of all bands are
    searched together (:func:`_map_peaks`) with the map's own truncation: max Re rho by
    :func:`~linear_models.stability_map.max_real_exponents_near`, L per point by the
    edge-weight criterion for a map with ``harmonics=None`` (a fixed L = 2 there was
    under-resolved on anisotropic tubes: edge weight 0.18).
    """
    cells = [(iz, ia, b) for iz in range(len(smap.damping_ratios)) for ia in range(len(smap.asymmetry_factors))
             for b in smap.unstable_bands_rpm[iz][ia]]
    peaks = _map_peaks(desc, smap, cells, system_builder)
    found: dict = {}
    shared: dict = {}  # per damping ratio: averaged system and Campbell crossings (dJ ignored by both)
    for (iz, ia, b), pk in zip(cells, peaks):
        d = desc.with_damping_ratio(float(smap.damping_ratios[iz])).with_asymmetry_factor(
            float(smap.asymmetry_factors[ia]))
        if iz not in shared:
            top = max(hi for jz, _, (_, hi) in cells if jz == iz)
            own = getattr(system_builder, "gyroscopic_system", None)  # a builder with its own averaged system
            avg = own(d) if own is not None else None
            shared[iz] = (gyroscopic_system(d) if system_builder is None else avg, _campbell_table(d, top, avg))
        found.setdefault((iz, ia), []).append(_analyse(d, _check_band(b), None, smap.method, smap.harmonics,
                                                       system_builder, peak=pk, averaged=shared[iz][0],
                                                       campbell=shared[iz][1]))
    rows = tuple(tuple(tuple(found.get((iz, ia), ())) for ia in range(len(smap.asymmetry_factors)))
                 for iz in range(len(smap.damping_ratios)))
    return MapBandOrigins(tuple(float(z) for z in smap.damping_ratios),
                          tuple(float(f) for f in smap.asymmetry_factors), rows)


# Fallback peak search of a map (bands where the Newton search below does not apply):
# interior points per band and zoom step; the bracket around the best point shrinks to
# 2 / (PEAK_ZOOM_POINTS + 1) of itself per step (5 steps from a 100 rpm band to
# PEAK_XTOL_RPM); every band's points of a step are one batch.
PEAK_ZOOM_POINTS = 7
# Newton peak search of a map: the first three-point stencil is the band's middle +- this
# fraction of its width. Re rho across a band is one smooth hump, close to an ellipse
# (Re rho + zeta omega)^2 + kappa^2 (Omega - Omega_0)^2 = eps^2 and symmetric about the
# middle to a few 1e-3 rpm (every band of the 3 x 4 x 400 maps of both glider tubes).
PEAK_STENCIL_REL = 0.0625
# ... each following stencil is centred on the previous vertex, half-width this many times
# the last step (never wider than before, never below PEAK_XTOL_RPM), so that the
# central-difference step's own error ~ f''' h^2 / (6 f'') stays below the step.
PEAK_STENCIL_STEP_FACTOR = 4.0
# Rounds of the Newton search before a band falls back to the zoom (measured: 2 on every
# band of both tubes).
PEAK_MAX_ROUNDS = 5
# The hump found must be the band's highest: max Re rho at the map's grid points inside the
# band may exceed the peak value by at most this relative amount (the map and the search
# solve the same truncation from different seeds: Newton tolerance ~1e-9 1/s on ~0.1-5 1/s).
PEAK_GRID_RTOL = 1e-6


def _map_peaks(desc, smap, cells, builder) -> list[tuple[float, float]]:
    """(peak rpm, max Re rho) of each band (iz, ia, (lo, hi)) of a map.

    Newton's method on d(max Re rho)/d(speed) with central differences: a stencil
    (c - h, c, c + h) per band, all bands in one batch per round, vertex
    x = c + h (v_- - v_+) / (2 (v_- - 2 v_0 + v_+)) of the parabola through it. When the
    step |x - c| <= PEAK_XTOL_RPM / 2 the centre c is reported with its value (within
    PEAK_XTOL_RPM / 2 of the maximiser to first order; Re rho is flat there). Measured
    against a bounded Brent search to 1e-5 rpm on every band of the 3 x 4 x 400 maps of
    both glider tubes: peak speeds within 0.004 rpm, values within 3e-8 1/s, in two rounds
    (six points per band) where the zoom takes 7 rounds of 7-9 points; each round costs a
    fixed ~20 ms (coefficient families of the rows) plus ~1.4 ms a point.

    A band falls back to :func:`_zoom_peaks` when the hump is not concave at a stencil,
    the vertex lies outside it or outside the band (a peak at the band's edge, e.g. at the
    end of the map), it takes more than PEAK_MAX_ROUNDS, or a grid value of the map inside
    the band exceeds the peak found (a second, higher hump).
    """
    if not cells:
        return []
    centre = [0.5 * (lo + hi) for _, _, (lo, hi) in cells]
    half = [PEAK_STENCIL_REL * (hi - lo) for _, _, (lo, hi) in cells]
    found: dict[int, tuple[float, float]] = {}
    failed: list[int] = []
    active = list(range(len(cells)))
    for _ in range(PEAK_MAX_ROUNDS):
        if not active:
            break
        vals = max_real_exponents_near(desc, smap, [(cells[c][0], cells[c][1], centre[c] + k * half[c])
                                                    for c in active for k in (-1.0, 0.0, 1.0)],
                                       system_builder=builder)
        nxt = []
        for c, (vm, v0, vp) in zip(active, vals.reshape(len(active), 3)):
            lo, hi = cells[c][2]
            curv = vm - 2.0 * v0 + vp
            x = centre[c] + 0.5 * half[c] * (vm - vp) / curv if curv < 0.0 else np.nan
            if not (abs(x - centre[c]) <= half[c] and lo <= x <= hi):  # also NaN: not concave
                failed.append(c)
            elif abs(x - centre[c]) <= 0.5 * PEAK_XTOL_RPM:
                found[c] = (float(centre[c]), float(v0))
            else:
                half[c] = min(half[c], max(PEAK_STENCIL_STEP_FACTOR * abs(x - centre[c]), PEAK_XTOL_RPM))
                centre[c] = float(x)
                nxt.append(c)
        active = nxt
    failed += active + [c for c, pk in found.items() if _higher_on_grid(smap, cells[c], pk[1])]
    failed = sorted(set(failed))
    found.update(zip(failed, _zoom_peaks(desc, smap, [cells[c] for c in failed], builder)))
    return [found[c] for c in range(len(cells))]


def _higher_on_grid(smap, cell, peak_value: float) -> bool:
    """Whether the map's own max Re rho at a grid speed inside the band exceeds ``peak_value``."""
    iz, ia, (lo, hi) = cell
    sp = smap.speeds_rpm
    inside = smap.max_real_exponent[iz, ia, (sp > lo) & (sp < hi)]
    inside = inside[np.isfinite(inside)]
    return bool(inside.size and np.max(inside) > peak_value + PEAK_GRID_RTOL * abs(peak_value))


def _zoom_peaks(desc, smap, cells, builder) -> list[tuple[float, float]]:
    """(peak rpm, max Re rho) of each band (iz, ia, (lo, hi)): N_SAMPLES across it, then zooming on the best."""
    if not cells:
        return []

    def f(points):
        return max_real_exponents_near(desc, smap, points, system_builder=builder)

    grids = [np.linspace(lo, hi, N_SAMPLES) for _, _, (lo, hi) in cells]
    vals = f([(iz, ia, x) for (iz, ia, _), g in zip(cells, grids) for x in g]).reshape(len(cells), N_SAMPLES)
    best = [(float(g[int(np.argmax(v))]), float(np.max(v))) for g, v in zip(grids, vals)]
    brackets = []
    for g, v in zip(grids, vals):
        i = int(np.argmax(v))
        brackets.append((float(g[max(i - 1, 0)]), float(g[min(i + 1, len(g) - 1)])))
    while True:
        act = [c for c, (a, b) in enumerate(brackets) if b - a > PEAK_XTOL_RPM]
        if not act:
            return best
        grids = {c: np.linspace(*brackets[c], PEAK_ZOOM_POINTS + 2) for c in act}
        got = f([(cells[c][0], cells[c][1], x) for c in act for x in grids[c][1:-1]]).reshape(len(act), -1)
        for c, v in zip(act, got):
            g = grids[c][1:-1]
            i = int(np.argmax(v))
            if v[i] > best[c][1]:
                best[c] = (float(g[i]), float(v[i]))
            k = int(np.argmin(np.abs(grids[c] - best[c][0])))
            brackets[c] = (float(grids[c][max(k - 1, 0)]), float(grids[c][min(k + 1, len(grids[c]) - 1)]))
