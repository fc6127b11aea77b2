"""Stability map over damping ratio x asymmetry factor x speed (the paper's Figure 6).

For every (zeta, f_dJ, speed) the glider system is built with
``desc.with_damping_ratio(zeta).with_asymmetry_factor(f_dJ)`` and its largest real
exponent computed in one vectorised batch (Hill by default, or Floquet). Sign changes
between neighbouring grid speeds are then refined with Brent's method on the same
scalar function, so band edges are located to ``edge_tol_rpm`` rather than to the grid
spacing. A point that fails (a singular system, a solver error) is recorded with its
reason as NaN and the sweep goes on.
"""

from __future__ import annotations

from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
from scipy import optimize

from physical_description import Description

from .fem import structure_matrices
from .periodic import PeriodicSystem
from .rotor import glider_system

__all__ = ["StabilityMap", "PointFailure", "stability_map", "max_real_exponent_at", "unstable_bands", "MapError"]

# Band edges are refined until the bracketing interval is below this (rpm); the issue
# asks for better than 1 rpm.
DEFAULT_EDGE_TOL_RPM = 0.05
# Re rho above this counts as unstable when locating bands (1/s). Zero would let round-off
# of a marginal point flip the verdict; both methods are accurate far below this.
UNSTABLE_THRESHOLD_1_S = 1e-9


class MapError(ValueError):
    """Bad map arguments (empty grid, unknown method, non-positive speeds)."""


@dataclass(frozen=True)
class PointFailure:
    """A map point that could not be computed."""

    damping_ratio: float
    asymmetry_factor: float
    speed_rpm: float
    message: str

    def to_dict(self) -> dict:
        return {
            "damping_ratio": self.damping_ratio,
            "asymmetry_factor": self.asymmetry_factor,
            "speed_rpm": self.speed_rpm,
            "message": self.message,
        }


@dataclass(frozen=True)
class StabilityMap:
    """Max Re rho on a (zeta, f_dJ, speed) grid and the unstable bands.

    Attributes
    ----------
    speeds_rpm, damping_ratios, asymmetry_factors : the grid.
    max_real_exponent : array [damping][asymmetry][speed], 1/s (NaN where failed).
    unstable_bands_rpm : nested lists [damping][asymmetry] -> list of (lo, hi) rpm.
        An edge at the grid's end means the band continues beyond it.
    method, harmonics : how it was computed.
    failures : points that failed, with reasons.
    """

    speeds_rpm: np.ndarray
    damping_ratios: np.ndarray
    asymmetry_factors: np.ndarray
    max_real_exponent: np.ndarray
    unstable_bands_rpm: tuple
    method: str
    harmonics: int | None
    failures: tuple[PointFailure, ...] = field(default=())

    def to_dict(self) -> dict:
        mre = np.where(np.isfinite(self.max_real_exponent), self.max_real_exponent, np.nan)
        return {
            "method": self.method,
            "harmonics": self.harmonics,
            "speeds_rpm": self.speeds_rpm.tolist(),
            "damping_ratios": self.damping_ratios.tolist(),
            "asymmetry_factors": self.asymmetry_factors.tolist(),
            "max_real_exponent": [[[None if np.isnan(x) else float(x) for x in row] for row in blk] for blk in mre],
            "unstable_bands_rpm": [[[list(b) for b in bands] for bands in row] for row in self.unstable_bands_rpm],
            "failures": [f.to_dict() for f in self.failures],
        }


def _batch_max_real(systems: list, method: str, harmonics: int) -> np.ndarray:
    if method == "hill":
        from .hill import hill_many

        res = hill_many(systems, harmonics=harmonics, diagnostics=False)
    elif method == "floquet":
        from .floquet import floquet_many

        res = floquet_many(systems)
    else:
        raise MapError(f"method = {method!r}: expected 'hill' or 'floquet'")
    return np.array([r.max_real_exponent for r in res], dtype=float)


SystemBuilder = Callable[..., PeriodicSystem]


def max_real_exponent_at(desc: Description, speed_rpm: float, method: str = "hill", harmonics: int = 2,
                         system_builder: SystemBuilder | None = None) -> float:
    """Largest real exponent of the glider system (or ``system_builder(desc, speed_rpm)``) at one speed, 1/s."""
    build = system_builder or glider_system
    return float(_batch_max_real([build(desc, speed_rpm)], method, harmonics)[0])


def unstable_bands(desc: Description, speeds_rpm: np.ndarray, values: np.ndarray, *, method: str = "hill",
                   harmonics: int = 2, edge_tol_rpm: float = DEFAULT_EDGE_TOL_RPM,
                   system_builder: SystemBuilder | None = None) -> list[tuple[float, float]]:
    """Unstable speed intervals from grid values, edges refined by Brent's method.

    Parameters
    ----------
    speeds_rpm : ascending grid, rpm.
    values : max Re rho on that grid, 1/s (NaN points are skipped).
    """
    ok = np.isfinite(values)
    s, v = np.asarray(speeds_rpm)[ok], np.asarray(values)[ok]
    if len(s) == 0:
        return []
    unstable = v > UNSTABLE_THRESHOLD_1_S

    def f(rpm: float) -> float:
        return max_real_exponent_at(desc, rpm, method, harmonics, system_builder) - UNSTABLE_THRESHOLD_1_S

    def edge(a: float, b: float) -> float:
        return float(optimize.brentq(f, a, b, xtol=edge_tol_rpm, rtol=1e-12))

    bands = []
    i = 0
    n = len(s)
    while i < n:
        if not unstable[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and unstable[j + 1]:
            j += 1
        lo = float(s[0]) if i == 0 else edge(float(s[i - 1]), float(s[i]))
        hi = float(s[-1]) if j == n - 1 else edge(float(s[j]), float(s[j + 1]))
        bands.append((lo, hi))
        i = j + 1
    return bands


def stability_map(desc: Description, damping_ratios: Sequence[float], asymmetry_factors: Sequence[float],
                  speeds_rpm: Sequence[float], *, method: str = "hill", harmonics: int = 2,
                  refine_edges: bool = True, edge_tol_rpm: float = DEFAULT_EDGE_TOL_RPM,
                  progress: Callable[[int, int], None] | None = None,
                  system_builder: SystemBuilder | None = None,
                  executor: Executor | None = None) -> StabilityMap:
    """Compute the stability map; see the module docstring.

    Parameters
    ----------
    desc : base description (its own zeta and dJ are replaced by the grid values; dJ is
        the base dJ times the asymmetry factor).
    damping_ratios : zeta values (fractions).
    asymmetry_factors : f_dJ values.
    speeds_rpm : ascending speeds > 0, rpm.
    method : 'hill' (default) or 'floquet'.
    progress : optional callback(done, total) after each (zeta, f_dJ) row.
    system_builder : ``f(desc, speed_rpm, structure=...) -> PeriodicSystem`` replacing
        :func:`~linear_models.rotor.glider_system` (e.g. a deliberately wrong model in the
        harness's self-tests).
    executor : ``concurrent.futures.Executor`` that runs the (zeta, f_dJ) rows (None: serially
        in this process). Rows are submitted as a top-level function with picklable
        arguments (``system_builder`` must then be a top-level function too) and collected in
        submission order, so the map is bit-identical to the serial run. Worker processes
        should run with one BLAS thread (``OMP_NUM_THREADS=1`` before numpy is imported).
    """
    if method not in ("hill", "floquet"):
        raise MapError(f"method = {method!r}: expected 'hill' or 'floquet'")
    if method == "hill" and (isinstance(harmonics, bool) or not isinstance(harmonics, (int, np.integer))
                             or harmonics < 1):
        raise MapError(f"harmonics = {harmonics!r}: the map's robust Hill selection needs an integer >= 1")
    sp = np.asarray(speeds_rpm, dtype=float)
    zs = np.asarray(damping_ratios, dtype=float)
    fs = np.asarray(asymmetry_factors, dtype=float)
    for name, a in (("speeds_rpm", sp), ("damping_ratios", zs), ("asymmetry_factors", fs)):
        if a.ndim != 1 or a.size == 0:
            raise MapError(f"{name}: need a non-empty list, got {a.tolist()!r}")
        if not np.all(np.isfinite(a)):
            raise MapError(f"{name}: non-finite entry in {a.tolist()!r}")
    if np.any(sp <= 0):
        raise MapError(f"speeds_rpm: every speed must be > 0, got {sp[sp <= 0][0]!r}")
    if np.any(np.diff(sp) <= 0):
        raise MapError("speeds_rpm: must be strictly increasing")
    out = np.full((len(zs), len(fs), len(sp)), np.nan)
    bands: list[list[list[tuple[float, float]]]] = [[[] for _ in fs] for _ in zs]
    failures: list[PointFailure] = []
    jobs = [(iz, ia) for iz in range(len(zs)) for ia in range(len(fs))]
    args = [(desc, float(zs[iz]), float(fs[ia]), sp, method, harmonics, refine_edges, edge_tol_rpm, system_builder)
            for iz, ia in jobs]
    total = len(jobs)
    if executor is not None and not isinstance(executor, Executor):
        raise MapError(f"executor = {executor!r}: expected a concurrent.futures.Executor or None")
    if executor is None or total == 1:
        results = (_row(*a) for a in args)
    else:
        futures = [executor.submit(_row, *a) for a in args]
        results = (f.result() for f in futures)
    for done, ((iz, ia), (vals, b, fails)) in enumerate(zip(jobs, results), start=1):
        out[iz, ia] = vals
        bands[iz][ia] = b
        failures.extend(fails)
        if progress is not None:
            progress(done, total)
    return StabilityMap(
        speeds_rpm=sp, damping_ratios=zs, asymmetry_factors=fs, max_real_exponent=out,
        unstable_bands_rpm=tuple(tuple(tuple(r) for r in row) for row in bands), method=method,
        harmonics=harmonics if method == "hill" else None, failures=tuple(failures),
    )


def _row(desc: Description, z: float, fa: float, sp: np.ndarray, method: str, harmonics: int,
         refine_edges: bool, edge_tol_rpm: float, system_builder):
    """One (zeta, f_dJ) row of the map: values, bands, failures (runs in a worker)."""
    build = system_builder or glider_system
    d = desc.with_damping_ratio(z).with_asymmetry_factor(fa)
    st = structure_matrices(d)
    vals = np.full(len(sp), np.nan)
    failures = []
    systems, idx = [], []
    for k, rpm in enumerate(sp):
        try:
            systems.append(build(d, float(rpm), structure=st))
            idx.append(k)
        except ValueError as exc:
            failures.append(PointFailure(z, fa, float(rpm), str(exc)))
    if systems:
        try:
            vals[idx] = _batch_max_real(systems, method, harmonics)
        except (ValueError, np.linalg.LinAlgError):
            for k, sy in zip(idx, systems):
                try:
                    vals[k] = _batch_max_real([sy], method, harmonics)[0]
                except (ValueError, np.linalg.LinAlgError) as exc:
                    failures.append(PointFailure(z, fa, float(sp[k]), str(exc)))
    b = _grid_bands(sp, vals)
    if refine_edges:
        try:
            b = unstable_bands(d, sp, vals, method=method, harmonics=harmonics, edge_tol_rpm=edge_tol_rpm,
                               system_builder=system_builder)
        except (ValueError, np.linalg.LinAlgError) as exc:
            # keep the grid-resolution bands and say why they were not refined
            failures.append(PointFailure(z, fa, float("nan"), f"band-edge refinement failed: {exc}"))
    return vals, b, failures


def _grid_bands(sp: np.ndarray, v: np.ndarray) -> list[tuple[float, float]]:
    """Bands as runs of unstable grid points (no refinement)."""
    bands = []
    unstable = np.isfinite(v) & (v > UNSTABLE_THRESHOLD_1_S)
    i = 0
    while i < len(sp):
        if unstable[i]:
            j = i
            while j + 1 < len(sp) and unstable[j + 1]:
                j += 1
            bands.append((float(sp[i]), float(sp[j])))
            i = j + 1
        else:
            i += 1
    return bands
