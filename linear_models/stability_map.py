"""Stability map over damping ratio x asymmetry factor x speed (the paper's Figure 6).

For every (zeta, f_dJ, speed) the glider system is built with
``desc.with_damping_ratio(zeta).with_asymmetry_factor(f_dJ)`` and its largest real
exponent computed (Hill by default, or Floquet). Sign changes between neighbouring grid
speeds are then refined with Brent's method on the same scalar function, so band edges
are located to ``edge_tol_rpm`` rather than to the grid spacing. A point that fails (a
singular system, a solver error) is recorded with its reason as NaN and the sweep goes on.

Hill maps are swept along speed (:func:`linear_models.hill_tracking.hill_sweep`): the
exponents are tracked from speed to speed by the reduced Newton solve and accepted only
where its certificate holds (2n distinct, well-resolved, independent Floquet classes);
elsewhere the dense robust solve runs. The truncation L is chosen per point by the
edge-weight criterion (``harmonics=None``, the default) and reported in
``StabilityMap.harmonics_used``. Measured on the anisotropic tube (EI_z/EI_y = 0.95, the
3 x 4 x 400 grid): 99 % of the points tracked; see ``benchmarks/bench_map.py``. The band
edges of all rows are refined together (:func:`_bands_many`: bracketing probes, one batch
per step, each probe tracked from its nearest grid point), and the map keeps its
exponents (``StabilityMap.exponents``) so that later off-grid evaluations
(:func:`max_real_exponents_near`, e.g. the band origins' peak search) use its truncation.
The glider's coefficients are affine in the speed, so a row's systems are interpolated
from three built ones (checked) instead of building 400.
"""

from __future__ import annotations

from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from physical_description import Description

from .fem import structure_matrices
from .periodic import PeriodicSystem
from .rotor import MIN_SPEED_RPM, glider_system, parameter_period_s
from .methods import MethodError, get_method
from .stability import unstable_margin

__all__ = ["StabilityMap", "PointFailure", "stability_map", "max_real_exponent_at", "unstable_bands", "bands_from_values", "MapError",
           "max_real_exponents_near"]

# Band edges are refined until the bracketing interval is below this (rpm): 20x finer than
# the 1 rpm a speed-range decision needs, and far below the mesh's own 0.14 rpm band shift.
DEFAULT_EDGE_TOL_RPM = 0.05
# Hill rows per executor task. Rows of a task are swept in lock-step (each numpy call
# serves all of them), so larger tasks are cheaper per row: without an executor all rows
# are one task; with one, 6 rows per task gives two tasks for the paper's 3 x 4 map, one
# per core with the CLI's default two workers. Measured on the anisotropic map
# (`rotorstab map --json`, shared 2-core machine, load ~1.1): two tasks on 2 workers
# 4.4-5.4 s wall, one 12-row task 5.8-6.3 s (at load ~4 the pool lost: 14 s vs 10-11 s);
# serially one 12-row task 4.7 s CPU, two 6-row tasks 5.7 s. A row's result does not
# depend on the other rows of its task, so the split does not change the map (tested
# bit-identical through a process pool).
HILL_ROWS_PER_TASK = 6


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
    method, harmonics : how it was computed (harmonics None: chosen per point).
    failures : points that failed, with reasons.
    harmonics_used : int array [damping][asymmetry][speed], the Hill truncation L of each
        point (0 for Floquet and for failed points).
    tracked : bool array [damping][asymmetry][speed], True where the certified tracked
        solve gave the point (False: dense solve, Floquet, or failed).
    exponents : complex array [damping][asymmetry][speed][2n] of a Hill map, one exponent
        per Floquet class at each point (NaN where failed; None for Floquet or rows of
        different sizes). Not part of ``to_dict``: they seed :func:`max_real_exponents_near`.
    """

    speeds_rpm: np.ndarray
    damping_ratios: np.ndarray
    asymmetry_factors: np.ndarray
    max_real_exponent: np.ndarray
    unstable_bands_rpm: tuple
    method: str
    harmonics: int | None
    failures: tuple[PointFailure, ...] = field(default=())
    harmonics_used: np.ndarray | None = None
    tracked: np.ndarray | None = None
    exponents: np.ndarray | None = None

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
            "harmonics_used": None if self.harmonics_used is None else self.harmonics_used.tolist(),
            "tracked_points": None if self.tracked is None else int(np.sum(self.tracked)),
        }


def _method(method):
    """The registry's :class:`~linear_models.methods.Method` for ``method``, or MapError naming the value."""
    try:
        return get_method(method)
    except MethodError as exc:
        raise MapError(str(exc)) from exc


def _batch_max_real(systems: list, method: str, harmonics: int) -> np.ndarray:
    res = _method(method).solve_many(systems, harmonics=harmonics, diagnostics=False)
    return np.array([r.max_real_exponent for r in res], dtype=float)


SystemBuilder = Callable[..., PeriodicSystem]


def max_real_exponent_at(desc: Description, speed_rpm: float, method: str = "hill", harmonics: int | None = None,
                         system_builder: SystemBuilder | None = None) -> float:
    """Largest real exponent of the glider system (or ``system_builder(desc, speed_rpm)``) at one speed, 1/s.

    For Hill, ``harmonics=None`` chooses L by the edge-weight criterion (:func:`~linear_models.hill.hill_auto`).
    """
    build = system_builder or glider_system
    s = build(desc, speed_rpm)
    return float(_method(method).solve(s, harmonics=harmonics, diagnostics=False).max_real_exponent)


def unstable_bands(desc: Description, speeds_rpm: np.ndarray, values: np.ndarray, *, method: str = "hill",
                   harmonics: int | None = None, edge_tol_rpm: float = DEFAULT_EDGE_TOL_RPM,
                   system_builder: SystemBuilder | None = None) -> list[tuple[float, float]]:
    """Unstable speed intervals from grid values, edges refined by Brent's method.

    Parameters
    ----------
    speeds_rpm : ascending grid, rpm.
    values : max Re rho on that grid, 1/s (NaN points are skipped).
    """
    def f(rpm: float) -> float:
        return max_real_exponent_at(desc, rpm, method, harmonics, system_builder)

    return bands_from_values(np.asarray(speeds_rpm, dtype=float), np.asarray(values, dtype=float), f, edge_tol_rpm)


def bands_from_values(speeds_rpm: np.ndarray, values: np.ndarray, max_re: Callable[[float], float],
           edge_tol_rpm: float) -> list[tuple[float, float]]:
    """Runs of unstable grid points, each inner edge refined on ``max_re`` (see :func:`_bands_many`).

    The band finder of :func:`unstable_bands` for any exponent function: ``max_re(rpm)``
    returns max Re rho (1/s) at a speed, so a caller with its own solver (a benchmark's
    dense Hill loop) refines edges by the same rule and steps as the map.
    """
    def margins(points):
        return np.array([float(unstable_margin(max_re(rpm), parameter_period_s(rpm))) for _, rpm in points])

    return _bands_many([(np.asarray(speeds_rpm, dtype=float), np.asarray(values, dtype=float))], margins,
                       edge_tol_rpm)[0]


# Bracketing steps of the band-edge refinement at most: a step that does not halve the
# bracket is followed by a trisection, so 2 x log(grid spacing / tolerance) / log(2)
# steps always suffice (~14 for 5.5 rpm -> 0.05 rpm); measured 2-3 on the glider maps.
EDGE_MAX_STEPS = 40


def _bands_many(rows, margins: Callable, edge_tol_rpm: float) -> list[list[tuple[float, float]]]:
    """Bands of several rows (speeds_rpm, values), every inner edge refined at once.

    Each step probes every open bracket [a, b] (stable / unstable grid neighbours) at the
    regula-falsi point x of the margin (:func:`linear_models.stability.unstable_margin` at T_P) +- 0.4 ``edge_tol_rpm``,
    or at its thirds after a step that did not halve it, and keeps the part where the
    margin changes sign; ``margins(list of (row, rpm)) -> array`` evaluates all probes of
    a step in one call. An edge is done when its bracket is below ``edge_tol_rpm``; it is
    reported at the regula-falsi point of that bracket (within the tolerance of the true
    edge, as Brent's method with ``xtol = edge_tol_rpm``). NaN grid values are skipped.
    """
    edges, plan = [], []
    for r, (speeds, values) in enumerate(rows):
        ok = np.isfinite(values)
        s = speeds[ok]
        m = unstable_margin(values[ok], parameter_period_s(s))
        unstable = m > 0
        i, n, cells = 0, len(s), []
        while i < n:
            if not unstable[i]:
                i += 1
                continue
            j = i
            while j + 1 < n and unstable[j + 1]:
                j += 1
            lo = float(s[0]) if i == 0 else len(edges)
            if i > 0:
                edges.append([r, float(s[i - 1]), float(s[i]), float(m[i - 1]), float(m[i])])
            hi = float(s[-1]) if j == n - 1 else len(edges)
            if j < n - 1:
                edges.append([r, float(s[j]), float(s[j + 1]), float(m[j]), float(m[j + 1])])
            cells.append((lo, hi))
            i = j + 1
        plan.append(cells)
    x = _refine_brackets(edges, margins, edge_tol_rpm)
    return [[tuple(float(x[e]) if isinstance(e, int) else e for e in cell) for cell in cells] for cells in plan]


def _refine_brackets(edges, margins, tol):
    """Sign-change brackets [row, a, b, m(a), m(b)] refined to width <= tol; returns the edges (rpm)."""
    br = np.array([e[1:] for e in edges], dtype=float).reshape(-1, 4)
    rows = [e[0] for e in edges]
    slow = np.zeros(len(br), dtype=bool)
    for _ in range(EDGE_MAX_STEPS):
        act = np.nonzero(br[:, 1] - br[:, 0] > tol)[0]
        if act.size == 0:
            break
        a, b, fa, fb = br[act].T
        w = b - a
        xs = a - fa * w / (fb - fa)
        p1 = np.where(slow[act], a + w / 3.0, xs - 0.4 * tol)
        p2 = np.where(slow[act], a + 2.0 * w / 3.0, xs + 0.4 * tol)
        p1, p2 = (np.clip(p, a + 1e-3 * w, b - 1e-3 * w) for p in (p1, p2))
        vals = margins([(rows[e], float(p)) for e, pair in zip(act, zip(p1, p2)) for p in pair]).reshape(-1, 2)
        if not np.all(np.isfinite(vals)):
            raise ValueError("band-edge refinement: max Re rho is not finite at a probed speed")
        for k, e in enumerate(act):
            pts = [(a[k], fa[k]), (p1[k], vals[k, 0]), (p2[k], vals[k, 1]), (b[k], fb[k])]
            q = next(q for q in range(3) if (pts[q][1] > 0) != (pts[q + 1][1] > 0))
            new = (pts[q][0], pts[q + 1][0], pts[q][1], pts[q + 1][1])
            slow[e] = new[1] - new[0] > 0.5 * w[k]
            br[e] = new
    a, b, fa, fb = br.T
    with np.errstate(invalid="ignore", divide="ignore"):
        x = a - fa * (b - a) / (fb - fa)
    return np.where(np.isfinite(x) & (x >= a) & (x <= b), x, 0.5 * (a + b))


def stability_map(desc: Description, damping_ratios: Sequence[float], asymmetry_factors: Sequence[float],
                  speeds_rpm: Sequence[float], *, method: str = "hill", harmonics: int | None = None,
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
    method : a name of :data:`linear_models.methods.METHODS`, 'hill' (default) or 'floquet'.
    harmonics : Hill truncation L (>= 1), or None (default) to choose it per point by the
        edge-weight criterion (reported in ``harmonics_used``).
    progress : optional callback(done, total) after each (zeta, f_dJ) row.
    system_builder : ``f(desc, speed_rpm, structure=...) -> PeriodicSystem`` replacing
        :func:`~linear_models.rotor.glider_system` (e.g. a deliberately wrong model in the
        harness's self-tests).
    executor : ``concurrent.futures.Executor`` that runs the tasks (None: serially in this
        process); a task is one damping ratio's rows for Hill (they are swept together), one
        (zeta, f_dJ) row for Floquet. Tasks are submitted as a top-level function with picklable
        arguments (``system_builder`` must then be a top-level function too) and collected in
        submission order, so the map is bit-identical to the serial run (given the same build of
        the compiled Hill kernel, or none, in every process). Worker processes
        should run with one BLAS thread (``OMP_NUM_THREADS=1`` before numpy is imported).
    """
    meth = _method(method)
    method = meth.name  # the name travels to the workers and into the map
    if meth.takes_harmonics and harmonics is not None and (
            isinstance(harmonics, bool) or not isinstance(harmonics, (int, np.integer)) or harmonics < 1):
        raise MapError(f"harmonics = {harmonics!r}: the map's robust Hill selection needs an integer >= 1")
    sp, zs, fs = _check_grid(speeds_rpm, damping_ratios, asymmetry_factors)
    out = np.full((len(zs), len(fs), len(sp)), np.nan)
    bands: list[list[list[tuple[float, float]]]] = [[[] for _ in fs] for _ in zs]
    failures: list[PointFailure] = []
    lused = np.zeros(out.shape, dtype=int)
    tracked = np.zeros(out.shape, dtype=bool)
    exps: dict = {}
    if executor is not None and not isinstance(executor, Executor):
        raise MapError(f"executor = {executor!r}: expected a concurrent.futures.Executor or None")
    if meth.tracks_over_speed:
        keys = [(iz, ia) for iz in range(len(zs)) for ia in range(len(fs))]
        per = HILL_ROWS_PER_TASK if executor is not None else max(len(keys), 1)  # serial: one lock-step sweep
        jobs = [keys[i:i + per] for i in range(0, len(keys), per)]
        args = [(desc, tuple((float(zs[iz]), float(fs[ia])) for iz, ia in job), sp, harmonics, refine_edges,
                 edge_tol_rpm, system_builder) for job in jobs]
        task = _hill_rows
    else:
        jobs = [[(iz, ia)] for iz in range(len(zs)) for ia in range(len(fs))]
        args = [(desc, float(zs[iz]), float(fs[ia]), sp, method, harmonics, refine_edges, edge_tol_rpm,
                 system_builder) for ((iz, ia),) in jobs]
        task = _row
    total = len(zs) * len(fs)
    if executor is None or len(args) == 1:
        results = (task(*a) for a in args)
    else:
        futures = [executor.submit(task, *a) for a in args]
        results = (f.result() for f in futures)
    done = 0
    for keys, res in zip(jobs, results):
        for (iz, ia), row in zip(keys, res if meth.tracks_over_speed else [res]):
            out[iz, ia], bands[iz][ia] = row.values, row.bands
            lused[iz, ia], tracked[iz, ia] = row.harmonics_used, row.tracked
            exps[(iz, ia)] = row.exponents
            failures.extend(row.failures)
            done += 1
            if progress is not None:
                progress(done, total)
    return StabilityMap(
        speeds_rpm=sp, damping_ratios=zs, asymmetry_factors=fs, max_real_exponent=out,
        unstable_bands_rpm=tuple(tuple(tuple(r) for r in row) for row in bands), method=method,
        harmonics=harmonics if meth.takes_harmonics else None, failures=tuple(failures),
        harmonics_used=lused, tracked=tracked, exponents=_stack_exponents(exps, out.shape),
    )


def _stack_exponents(exps: dict, shape) -> np.ndarray | None:
    """The rows' exponents as one [damping][asymmetry][speed][2n] array (None unless all alike)."""
    vals = list(exps.values())
    if not vals or any(v is None for v in vals) or len({v.shape for v in vals}) != 1:
        return None
    out = np.full(tuple(shape) + vals[0].shape[1:], np.nan, dtype=complex)
    for (iz, ia), v in exps.items():
        out[iz, ia] = v
    return out


def max_real_exponents_near(desc: Description, smap: StabilityMap, points, *,
                            system_builder: SystemBuilder | None = None) -> np.ndarray:
    """max Re rho (1/s) at off-grid speeds of a Hill map's rows, the way its band edges were refined.

    Parameters
    ----------
    desc : the map's base description; row (iz, ia) is
        ``desc.with_damping_ratio(zeta_iz).with_asymmetry_factor(f_ia)``.
    smap : a Hill map of ``stability_map`` (with ``exponents``).
    points : sequence of (iz, ia, speed_rpm).

    Each speed is solved by :func:`~linear_models.hill_tracking.resolve_many` from the
    exponents and L of its nearest grid point of the same row (the second nearest as the
    alternative), so the truncation is the map's: chosen per point by the edge-weight
    criterion (or the map's fixed L), all points of alike rows in one batch. A map without
    exponents (Floquet) is evaluated point by point with its own method.
    """
    pts = [(int(iz), int(ia), float(v)) for iz, ia, v in points]
    if smap.exponents is None or not _method(smap.method).tracks_over_speed:
        return np.array([max_real_exponent_at(desc.with_damping_ratio(float(smap.damping_ratios[iz]))
                                              .with_asymmetry_factor(float(smap.asymmetry_factors[ia])), v,
                                              smap.method, smap.harmonics, system_builder) for iz, ia, v in pts])
    rows = {}
    for iz, ia, _ in pts:
        if (iz, ia) not in rows:
            d = desc.with_damping_ratio(float(smap.damping_ratios[iz])).with_asymmetry_factor(
                float(smap.asymmetry_factors[ia]))
            fam, idx, _, at = _family(d, smap.speeds_rpm, system_builder)
            ok = idx[np.all(np.isfinite(smap.exponents[iz, ia, idx]), axis=1)] if fam is not None else idx
            rows[(iz, ia)] = (fam, ok, at)
    out = np.full(len(pts), np.nan)
    groups: dict = {}
    for q, (iz, ia, _) in enumerate(pts):
        fam = rows[(iz, ia)][0]
        groups.setdefault(None if fam is None else (fam.harmonics, tuple(fam.support)), []).append(q)
    for key, qs in groups.items():
        if key is None:
            raise MapError("max_real_exponents_near: a row of the map has no valid speed")
        out[qs] = _resolve_near(smap.speeds_rpm, [(rows[pts[q][:2]][1], smap.exponents[pts[q][0], pts[q][1]],
                                                   smap.harmonics_used[pts[q][0], pts[q][1]], rows[pts[q][:2]][2])
                                                  for q in qs], [pts[q][2] for q in qs], smap.harmonics)
    return out


def _resolve_near(sp, rows, speeds, harmonics) -> np.ndarray:
    """max Re rho at ``speeds``.

    rows[q] = (valid grid indices, exponents [speed][2n], L [speed], at) of point q's row.
    """
    from .hill_tracking import CoefficientFamily, resolve_many

    fams, seeds, alts, ls = [], [], [], []
    for (idx, ex, lused, at), rpm in zip(rows, speeds):
        order = np.argsort(np.abs(sp[idx] - rpm), kind="stable")
        j0, j1 = idx[order[0]], idx[order[min(1, len(order) - 1)]]
        fams.append(at([rpm]))
        seeds.append(ex[j0])
        alts.append(ex[j1])
        ls.append(int(lused[j0]))
    return resolve_many(CoefficientFamily.concat(fams), np.array(seeds), np.array(ls), harmonics,
                        alt_seeds=np.array(alts))


def _check_grid(speeds_rpm, damping_ratios, asymmetry_factors):
    """The three grid axes as float arrays, or MapError naming the bad one."""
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
    return sp, zs, fs


@dataclass(frozen=True)
class _RowResult:
    values: np.ndarray
    bands: list
    failures: list
    harmonics_used: np.ndarray
    tracked: np.ndarray
    exponents: np.ndarray | None = None


def _row(desc: Description, z: float, fa: float, sp: np.ndarray, method: str, harmonics: int | None,
         refine_edges: bool, edge_tol_rpm: float, system_builder) -> _RowResult:
    """One (zeta, f_dJ) row of a Floquet map: values, bands, failures (runs in a worker)."""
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
    b = _refined_bands(sp, vals, lambda rpm: max_real_exponent_at(d, rpm, method, harmonics, system_builder),
                       refine_edges, edge_tol_rpm, z, fa, failures)
    return _RowResult(vals, b, failures, np.zeros(len(sp), dtype=int), np.zeros(len(sp), dtype=bool))


def _refined_bands(sp, vals, max_re, refine_edges, edge_tol_rpm, z, fa, failures):
    """Grid bands, refined by Brent's method if asked; a failed refinement keeps the grid bands."""
    b = _grid_bands(sp, vals)
    if refine_edges:
        try:
            b = bands_from_values(sp, vals, max_re, edge_tol_rpm)
        except (ValueError, np.linalg.LinAlgError) as exc:
            # keep the grid-resolution bands and say why they were not refined
            failures.append(PointFailure(z, fa, float("nan"), f"band-edge refinement failed: {exc}"))
    return b


def _grid_bands(sp: np.ndarray, v: np.ndarray) -> list[tuple[float, float]]:
    """Bands as runs of unstable grid points (no refinement)."""
    bands = []
    unstable = np.isfinite(v) & (unstable_margin(np.where(np.isfinite(v), v, 0.0), parameter_period_s(sp)) > 0)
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


def _family(d: Description, sp: np.ndarray, system_builder):
    """A row's coefficient family: (family or None, valid speed indices, failures, at(rpms) -> family)."""
    from .hill_tracking import CoefficientFamily

    build = system_builder or glider_system
    # a builder that keeps its own (reduced) structure is not handed the full-size one
    st = structure_matrices(d) if getattr(build, "needs_structure", True) else None
    fails: list[tuple[float, str]] = []
    ok = np.ones(len(sp), dtype=bool)
    if system_builder is None or getattr(system_builder, "affine_in_speed", False):  # affine in speed
        ok = sp >= MIN_SPEED_RPM
        for rpm in sp[~ok]:
            try:
                build(d, float(rpm), structure=st)
            except ValueError as exc:
                fails.append((float(rpm), str(exc)))
        vs = sp[ok]
        if len(vs) >= 3:
            known = [float(vs[0]), float(vs[-1]), float(vs[len(vs) // 2])]
            systems = [build(d, v, structure=st) for v in known]
            fam = CoefficientFamily.affine(systems, known, vs)
            if fam is not None:
                ends = fam.take([0, len(vs) - 1])
                fa, fb = ends.take([0]), ends.take([1])
                return fam, np.nonzero(ok)[0], fails, lambda rpms: CoefficientFamily.interpolate(
                    fa, fb, known[0], known[1], rpms)
    systems, idx = [], []
    for k, rpm in enumerate(sp):
        if not ok[k]:
            continue
        try:
            systems.append(build(d, float(rpm), structure=st))
            idx.append(k)
        except ValueError as exc:
            fails.append((float(rpm), str(exc)))
    fam = CoefficientFamily.from_systems(systems) if systems else None
    return fam, np.array(idx, dtype=int), fails, lambda rpms: CoefficientFamily.from_systems(
        [build(d, float(rpm), structure=st) for rpm in rpms])


def _hill_rows(desc: Description, pairs: tuple[tuple[float, float], ...], sp: np.ndarray, harmonics: int | None,
               refine_edges: bool, edge_tol_rpm: float, system_builder) -> list[_RowResult]:
    """The (zeta, f_dJ) rows ``pairs``, swept together in lock-step (runs in a worker)."""
    from .hill_tracking import hill_sweep, reducible, resolve_at

    rows = []
    for z, fa in pairs:
        fam, idx, fails, at = _family(desc.with_damping_ratio(z).with_asymmetry_factor(fa), sp, system_builder)
        rows.append((z, fa, fam, idx, [PointFailure(z, fa, r, m) for r, m in fails], at))
    groups: dict[tuple, list[int]] = {}
    for k, (_, _, fam, idx, _, _) in enumerate(rows):
        if fam is not None:
            groups.setdefault((tuple(idx), reducible(fam)), []).append(k)
    swept = {}
    for (idx, red), ks in groups.items():
        for k, res in zip(ks, hill_sweep([rows[k][2] for k in ks], harmonics, reduced=red)):
            swept[k] = res
    refined = _hill_edges(sp, rows, swept, harmonics, edge_tol_rpm) if refine_edges else {}
    out = []
    for k, (z, fa, fam, idx, fails, at) in enumerate(rows):
        vals = np.full(len(sp), np.nan)
        lused = np.zeros(len(sp), dtype=int)
        trk = np.zeros(len(sp), dtype=bool)
        exps = None
        if k in swept:
            res = swept[k]
            vals[idx], lused[idx], trk[idx] = res.max_real_exponent, res.harmonics, res.tracked
            exps = np.full((len(sp), res.exponents.shape[1]), np.nan, dtype=complex)
            exps[idx] = res.exponents
            fails += [PointFailure(z, fa, float(sp[idx[j]]), m) for j, m in res.failures]
            if k in refined:
                b = refined[k]
            else:  # not refined, or its batch failed: this row alone, a failure recorded with its reason

                def max_re(rpm, res=res, idx=idx, at=at):
                    j = int(np.argmin(np.abs(sp[idx] - rpm)))
                    return resolve_at(at([rpm]), res.exponents[j], int(res.harmonics[j]), harmonics)

                b = _refined_bands(sp, vals, max_re, refine_edges, edge_tol_rpm, z, fa, fails)
        else:
            b = []
        out.append(_RowResult(vals, b, fails, lused, trk, exps))
    return out


def _hill_edges(sp, rows, swept, harmonics, edge_tol_rpm) -> dict:
    """Refined bands of the swept rows, all edges of rows with alike families in one batch.

    Every probe speed starts from the exponents (and L) of its nearest grid point, the
    second nearest as the alternative (:func:`_resolve_near`). A batch whose evaluation
    raises is left out (its rows are refined one by one).
    """
    groups: dict[tuple, list[int]] = {}
    for k in swept:
        fam = rows[k][2]
        groups.setdefault((fam.harmonics, tuple(fam.support)), []).append(k)
    out = {}
    for ks in groups.values():
        full = []
        for k in ks:  # on the whole grid, as _resolve_near indexes them
            idx, res = rows[k][3], swept[k]
            ex = np.full((len(sp), res.exponents.shape[1]), np.nan, dtype=complex)
            lu = np.zeros(len(sp), dtype=int)
            ex[idx], lu[idx] = res.exponents, res.harmonics
            full.append((idx, ex, lu, rows[k][5]))

        def margins(points, full=full):
            mre = _resolve_near(sp, [full[q] for q, _ in points], [rpm for _, rpm in points], harmonics)
            return unstable_margin(mre, parameter_period_s(np.array([rpm for _, rpm in points])))

        data = []
        for k in ks:
            vals = np.full(len(sp), np.nan)
            vals[rows[k][3]] = swept[k].max_real_exponent
            data.append((sp, vals))
        try:
            bands = _bands_many(data, margins, edge_tol_rpm)
        except (ValueError, np.linalg.LinAlgError):
            continue
        out.update(zip(ks, bands))
    return out
