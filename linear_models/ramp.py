"""Could a run-up see the instability? Linear amplification through the unstable bands of a speed profile.

Along a speed profile omega(t) that changes slowly compared with the growth (quasi-static,
frozen-speed exponents), a free perturbation grows through an unstable band by

    factor = exp( int max(Re rho(omega(t)), 0) dt ),

rho the largest exponent of the periodic system at the frozen speed. For a linear ramp at
rate a (rpm/s) this is exp( (1/a) int_band Re rho d(rpm) ): halving the rate squares the
factor. The dwell at the band's peak speed needed for x10 growth is ln 10 / max Re rho.
Bands and exponents come from :mod:`linear_models.stability_map` (read-only use).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from physical_description import Description

from .rotor import MIN_SPEED_RPM
from .stability_map import max_real_exponent_at, unstable_bands

__all__ = ["RampError", "BandPassage", "RampAmplification", "linear_ramp", "band_amplification"]

#: Default coarse grid step (rpm) to find bands; bands narrower than this can be missed
#: (the glider's band is ~15 rpm wide at zeta = 0.02).
DEFAULT_GRID_STEP_RPM = 5.0
#: Exponent samples across each refined band for the integral (the exponent is smooth in the
#: band: ~sqrt-shaped at the edges; 81 points put the trapezoid error below 1e-3 relative).
POINTS_PER_BAND = 81
#: Time samples of the profile used for the time integral.
PROFILE_SAMPLES = 200_001


class RampError(ValueError):
    """Bad speed profile (non-finite, duration <= 0, from = to, below the minimum speed)."""


@dataclass(frozen=True)
class BandPassage:
    """Passage of the profile through one unstable band.

    Attributes
    ----------
    band_rpm : (lo, hi) refined edges, rpm.
    log_factor : int max(Re rho, 0) dt over the passage(s), dimensionless.
    factor : exp(log_factor).
    peak_speed_rpm : speed of the largest exponent in the band, rpm.
    max_real_exponent_1_s : that exponent, 1/s.
    dwell_s_for_10x : ln 10 / max Re rho, s.
    time_in_band_s : time the profile spends inside the band, s.
    """

    band_rpm: tuple[float, float]
    log_factor: float
    factor: float
    peak_speed_rpm: float
    max_real_exponent_1_s: float
    dwell_s_for_10x: float
    time_in_band_s: float

    def to_dict(self) -> dict:
        return {"band_rpm": list(self.band_rpm), "log_factor": self.log_factor, "factor": self.factor,
                "peak_speed_rpm": self.peak_speed_rpm, "max_real_exponent_1_s": self.max_real_exponent_1_s,
                "dwell_s_for_10x": self.dwell_s_for_10x, "time_in_band_s": self.time_in_band_s}


@dataclass(frozen=True)
class RampAmplification:
    """Amplification of a speed profile through every unstable band it crosses.

    Attributes
    ----------
    from_rpm, to_rpm : first and last speed of the profile, rpm.
    duration_s : profile duration, s.
    sweep_rate_rpm_s : (to - from) / duration, rpm/s (negative for a run-down).
    bands : one :class:`BandPassage` per unstable band inside the profile's speed range.
    method : exponent method, a name of :data:`linear_models.methods.METHODS`.
    """

    from_rpm: float
    to_rpm: float
    duration_s: float
    sweep_rate_rpm_s: float
    bands: tuple[BandPassage, ...]
    method: str

    def to_dict(self) -> dict:
        return {
            "from_rpm": self.from_rpm, "to_rpm": self.to_rpm, "duration_s": self.duration_s,
            "sweep_rate_rpm_s": self.sweep_rate_rpm_s, "method": self.method,
            "band_amplification": [{"band_rpm": list(b.band_rpm), "factor": b.factor} for b in self.bands],
            "dwell_s_for_10x": [b.dwell_s_for_10x for b in self.bands],
            "bands": [b.to_dict() for b in self.bands],
        }


def linear_ramp(from_rpm: float, to_rpm: float, duration_s: float, samples: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """(times_s, speeds_rpm) of a linear ramp; ``from_rpm > to_rpm`` is a run-down."""
    for name, v in (("from_rpm", from_rpm), ("to_rpm", to_rpm), ("duration_s", duration_s)):
        if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) or not np.isfinite(v):
            raise RampError(f"{name} = {v!r}: must be a finite number")
    if duration_s <= 0:
        raise RampError(f"duration_s = {duration_s!r}: must be > 0 s")
    if from_rpm == to_rpm:
        raise RampError(f"from_rpm = to_rpm = {from_rpm!r}: a ramp needs two different speeds")
    t = np.linspace(0.0, float(duration_s), max(int(samples), 2))
    return t, float(from_rpm) + (float(to_rpm) - float(from_rpm)) * t / float(duration_s)


def _check_profile(times_s, speeds_rpm) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(times_s, dtype=float)
    w = np.asarray(speeds_rpm, dtype=float)
    if t.ndim != 1 or t.shape != w.shape or t.size < 2:
        raise RampError(f"times_s {t.shape} and speeds_rpm {w.shape}: need equal 1-d arrays of >= 2 samples")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(w))):
        raise RampError("times_s / speeds_rpm: non-finite samples")
    if np.any(np.diff(t) <= 0):
        raise RampError("times_s: must be strictly increasing")
    if np.min(w) < MIN_SPEED_RPM:
        raise RampError(f"speeds_rpm: minimum {np.min(w)!r} below {MIN_SPEED_RPM} rpm (no periodic model there)")
    return t, w


def _passage(desc, band, t, w, method, harmonics) -> BandPassage:
    lo, hi = band
    sp = np.linspace(lo, hi, POINTS_PER_BAND)
    re = np.array([max_real_exponent_at(desc, s, method, harmonics) for s in sp])
    re_pos = np.clip(re, 0.0, None)
    inside = (w >= lo) & (w <= hi)
    g = np.where(inside, np.interp(w, sp, re_pos), 0.0)
    log_f = float(np.trapezoid(g, t))
    dt = np.diff(t)
    t_in = float(np.sum(dt * 0.5 * (inside[1:].astype(float) + inside[:-1])))
    k = int(np.argmax(re))
    mx = float(re[k])
    return BandPassage(band_rpm=(float(lo), float(hi)), log_factor=log_f, factor=float(np.exp(log_f)),
                       peak_speed_rpm=float(sp[k]), max_real_exponent_1_s=mx,
                       dwell_s_for_10x=float(np.log(10.0) / mx) if mx > 0 else float("inf"), time_in_band_s=t_in)


def band_amplification(desc: Description, times_s: Sequence[float], speeds_rpm: Sequence[float], *,
                       method: str = "floquet", harmonics: int = 4,
                       grid_step_rpm: float = DEFAULT_GRID_STEP_RPM) -> RampAmplification:
    """Linear amplification exp(int max(Re rho, 0) dt) through each unstable band along a profile.

    Parameters
    ----------
    desc : physical description.
    times_s, speeds_rpm : the speed profile omega(t) (any shape: ramp, dwell, up-and-down);
        it is resampled linearly at :data:`PROFILE_SAMPLES` points.
    method, harmonics : exponent method of :func:`linear_models.stability_map.max_real_exponent_at`
        (Floquet by default: Hill's selection warns on anisotropic tubes).
    grid_step_rpm : coarse grid step to find the bands, rpm (their edges are then refined).
    """
    t0, w0 = _check_profile(times_s, speeds_rpm)
    if not np.isfinite(grid_step_rpm) or grid_step_rpm <= 0:
        raise RampError(f"grid_step_rpm = {grid_step_rpm!r}: must be > 0")
    lo, hi = float(np.min(w0)), float(np.max(w0))
    grid = np.unique(np.concatenate([np.arange(lo, hi, grid_step_rpm), [hi]]))
    vals = np.array([max_real_exponent_at(desc, s, method, harmonics) for s in grid])
    bands = unstable_bands(desc, grid, vals, method=method, harmonics=harmonics) if grid.size > 1 else []
    t = np.linspace(t0[0], t0[-1], PROFILE_SAMPLES)
    w = np.interp(t, t0, w0)
    passages = tuple(_passage(desc, b, t, w, method, harmonics) for b in bands)
    dur = float(t0[-1] - t0[0])
    return RampAmplification(from_rpm=float(w0[0]), to_rpm=float(w0[-1]), duration_s=dur,
                             sweep_rate_rpm_s=float((w0[-1] - w0[0]) / dur), bands=passages, method=method)
