"""Mesh convergence of the beam model: natural frequencies at rest and critical speeds.

The paper's mesh (one element per span, 10 DOF) reproduces the first bending frequency
to ~1e-4 but the second to fourth per-plane modes come out 5-47 % too high; this module
quantifies that for any description and says how many modes a mesh can be trusted for.
Mode indices are per plane (mode i of the horizontal and of the vertical plane; for the
isotropic tube these are the degenerate pair that splits into the i-th forward/backward
whirl mode of :mod:`linear_models.campbell`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from physical_description import Description

from .campbell import critical_speeds
from .fem import structure_matrices
from .mesh_modes import DEFAULT_REL_TOL, REFERENCE_ELEMENTS_PER_SPAN, converged_modes, plane_frequencies_hz
from .reduction import plane_modes

__all__ = ["ConvergenceTable", "mesh_convergence", "converged_modes", "band_edge_hook", "BandEdgeHook",
           "DEFAULT_REL_TOL",
           "REFERENCE_ELEMENTS_PER_SPAN", "BAND_EDGE_TOL_RPM", "EDGE_WINDOW_RPM", "EDGE_WINDOW_MAX_RPM",
           "EDGE_MODES_PER_PLANE", "BAND_SEARCH_RPM"]


@dataclass(frozen=True)
class ConvergenceTable:
    """Frequencies and critical speeds versus mesh.

    Attributes
    ----------
    elements_per_span : meshes, ascending; the last is the reference.
    n_dof : free DOFs of each mesh.
    frequencies_hz : (n_mesh, 2, n_modes) per-plane natural frequencies at rest (NaN: mesh too coarse).
    relative_error : (n_mesh, 2, n_modes) (f - f_finest) / f_finest.
    critical_modes : number of modes with critical speeds reported.
    forward_1x_rpm, backward_1x_rpm : (n_mesh, critical_modes) lowest 1x crossing of each
        mode's forward/backward branch (damped), rpm; NaN if none.
    band_edges : per mesh the output of the optional ``band_edges`` hook (else None).
    band_edge_error_rpm : per mesh, per band (lower, upper) error estimate of the edge, rpm,
        from a hook that states one (:class:`BandEdgeHook`; NaN: an edge at the search
        range's end), else None.
    """

    elements_per_span: tuple[int, ...]
    n_dof: tuple[int, ...]
    frequencies_hz: np.ndarray
    relative_error: np.ndarray
    critical_modes: int
    forward_1x_rpm: np.ndarray
    backward_1x_rpm: np.ndarray
    band_edges: tuple | None = None
    band_edge_error_rpm: tuple | None = None

    def to_dict(self) -> dict:
        def nan_list(a):
            return np.where(np.isfinite(a), a, None).tolist()

        return {
            "elements_per_span": list(self.elements_per_span),
            "n_dof": list(self.n_dof),
            "frequencies_hz": nan_list(self.frequencies_hz),
            "relative_error": nan_list(self.relative_error),
            "critical_modes": int(self.critical_modes),
            "forward_1x_rpm": nan_list(self.forward_1x_rpm),
            "backward_1x_rpm": nan_list(self.backward_1x_rpm),
            "band_edges": None if self.band_edges is None else [
                [[float(a), float(b)] for a, b in edges] for edges in self.band_edges
            ],
            **({} if self.band_edge_error_rpm is None else {"band_edge_error_rpm": [
                [[None if not np.isfinite(x) else float(x) for x in pair] for pair in mesh]
                for mesh in self.band_edge_error_rpm]}),
        }


def mesh_convergence(desc: Description, elements_per_span: Sequence[int] = (1, 2, 4, 8, 16, 32),
                     n_modes: int = 6, *, critical_modes: int = 3,
                     band_edges: Callable[[Description], Sequence[Sequence[float]]] | None = None,
                     ) -> ConvergenceTable:
    """Natural frequencies at rest and 1x critical speeds for a sequence of meshes.

    Parameters
    ----------
    desc : physical description (its ``elements_per_span`` is replaced).
    elements_per_span : meshes to compare, the finest is the reference.
    n_modes : per-plane modes tabulated.
    critical_modes : whirl modes whose 1x forward/backward critical speeds are tabulated.
    band_edges : optional hook ``band_edges(desc) -> [[lo_rpm, hi_rpm], ...]`` (unstable
        speed bands from a stability map), evaluated per mesh and stored as given.
    """
    meshes = tuple(sorted(int(e) for e in elements_per_span))
    if not meshes:
        raise ValueError("elements_per_span: need at least one mesh")
    freqs, dofs, fw, bw, edges = [], [], [], [], []
    for e in meshes:
        d = desc.with_tube(elements_per_span=e)
        pm = plane_modes(d)
        freqs.append(plane_frequencies_hz(d, n_modes, modes=pm))
        dofs.append(int(sum(sh.shape[1] for sh in pm.shapes)))
        cs = critical_speeds(d, order=1, n_modes=critical_modes)
        fw.append([cs.first("forward", i) for i in range(critical_modes)])
        bw.append([cs.first("backward", i) for i in range(critical_modes)])
        if band_edges is not None:
            edges.append(tuple(tuple(float(x) for x in be) for be in band_edges(d)))
    f = np.array(freqs)
    rel = (f - f[-1]) / f[-1]
    errs = getattr(band_edges, "edge_error_rpm", None)
    return ConvergenceTable(
        elements_per_span=meshes,
        n_dof=tuple(dofs),
        frequencies_hz=f,
        relative_error=rel,
        critical_modes=int(critical_modes),
        forward_1x_rpm=np.array(fw),
        backward_1x_rpm=np.array(bw),
        band_edges=tuple(edges) if band_edges is not None else None,
        band_edge_error_rpm=None if errs is None else tuple(errs),
    )


# Band edges of the convergence table are refined to this, rpm (the table prints 0.01 rpm).
BAND_EDGE_TOL_RPM = 0.01
# A finer mesh looks for each edge first within +-EDGE_WINDOW_RPM of the previous mesh's
# edge (measured shifts with refinement: 0.13 rpm from 1 to 2 elements per span, then
# < 0.01 rpm), widening by 4x up to EDGE_WINDOW_MAX_RPM (the old hook's 25 rpm window).
EDGE_WINDOW_RPM = 1.0
EDGE_WINDOW_MAX_RPM = 25.0
# Modes per plane of the reduced model whose Hill exponents locate the band edges: the
# modal error in max Re rho is <~1e-4 1/s at 8 modes (linear_models.fine_mesh), i.e.
# < 0.01 rpm of edge shift for the glider's band slopes (~0.03 1/s per rpm).
EDGE_MODES_PER_PLANE = 8
# Coarsest-mesh band search grid, rpm (the map's default range).
BAND_SEARCH_RPM = (300.0, 2500.0, 400)
# Evaluations the secant edge search may spend before it hands over to the bracketing
# search of _edge_near (measured: 2 per edge on meshes 4-16, 3-4 on meshes 1 and 2).
EDGE_MAX_EVALUATIONS = 8
# Singular values of the modes restricted to the coupled DOFs below this fraction of the
# largest count as zero in _tip_basis (round-off of an orthonormal rotation is ~1e-16).
TIP_RANK_RTOL = 1e-12


def _tip_basis(shapes: np.ndarray, support: np.ndarray) -> np.ndarray:
    """A basis of span(``shapes``) in which only the first r columns touch the DOFs ``support``.

    The plane's modes restricted to ``support`` (r independent rows) are rotated by the
    right singular vectors of that restriction: the remaining m - r columns then vanish on
    ``support`` up to round-off, which is set to exact zeros. The Galerkin projection on the
    same subspace has the same eigenvalues, but its periodic (k >= 1) coefficients now live
    on r coordinates per plane, so the reduced model keeps the few-coupled-DOF structure that
    the reduced Newton solve of :mod:`linear_models.hill_tracking` needs.
    """
    rows = [int(i) for i in support if np.any(shapes[i] != 0.0)]
    if not rows:
        return shapes
    t = shapes[rows]
    _, sv, vt = np.linalg.svd(t)
    r = int(np.sum(sv > sv[0] * TIP_RANK_RTOL)) if sv.size else 0
    out = shapes @ vt.T
    out[np.ix_(rows, range(r, shapes.shape[1]))] = 0.0
    return out


class _ReducedMaxRe:
    """rpm -> max Re rho of mesh ``d`` by robust Hill on its first EDGE_MODES_PER_PLANE modes per plane.

    One reduced model serves isotropic and anisotropic tubes alike (the exact rotor-frame
    solution of the isotropic tube costs a full 2n x 2n eigen-solve per speed, 86 ms at 16
    elements per span against ~5 ms here, for an edge difference below BAND_EDGE_TOL_RPM).
    The basis is rotated by :func:`_tip_basis` so that the periodic terms stay on the tip
    slopes; then each evaluation first tries the reduced Newton solve
    (:func:`linear_models.hill_tracking.tracked_exponents`) seeded with the exponents of the
    previous evaluation (a nearby speed, or the same edge on the previous mesh through
    :attr:`seed`) at its truncation L, accepted only with its certificate; otherwise
    (first call, certificate refused) the dense robust solve :func:`hill_auto` gives the
    value and re-seeds. Measured at 16 elements per span: ~10 ms against 65-100 ms dense,
    max Re rho equal to 1e-9 1/s next to the band.
    """

    def __init__(self, d: Description):
        from .hill_tracking import CoefficientFamily, coupling_support

        self._desc = d
        self._structure = st = structure_matrices(d)
        pm = plane_modes(d, structure=st)
        m = min(EDGE_MODES_PER_PLANE, *(f.size for f in pm.frequencies_hz))
        lo, hi = BAND_SEARCH_RPM[0], BAND_SEARCH_RPM[1]
        self._basis = None
        first = self._system(lo)
        sup = coupling_support(first)
        self._basis = np.hstack([_tip_basis(pm.shapes[0][:, :m], sup), _tip_basis(pm.shapes[1][:, :m], sup)])
        # the glider's coefficients are affine in the speed: interpolate the reduced model
        # between two speeds instead of building (and validating) the full one per evaluation
        # (3 ms of 10 ms per evaluation at 16 elements per span); None if the check fails
        known = (lo, hi, 0.5 * (lo + hi))
        fam = CoefficientFamily.affine([self._system(v) for v in known], known, [lo, hi])
        self._affine = None if fam is None else (fam.take([0]), fam.take([1]), lo, hi)
        self._seeds: np.ndarray | None = None
        self._harmonics: int | None = None
        # averaged eigenvalues of the model the seeds were solved on; set by the seed setter
        # when they come from another mesh (then they are moved class by class, _transfer)
        self._foreign: np.ndarray | None = None
        self._last_system = None

    @property
    def seed(self) -> tuple:
        """The last evaluation's exponents, L and averaged eigenvalues: the start of the next one.

        Assigned to another mesh's function, the exponents are moved to that mesh's model
        (:func:`_transfer`) at its first evaluation.
        """
        from .reduction import averaged_eigenvalues

        lam = None if self._last_system is None else averaged_eigenvalues(self._last_system)
        return self._seeds, self._harmonics, lam

    @seed.setter
    def seed(self, value: tuple) -> None:
        self._seeds, self._harmonics, self._foreign = value

    def _system(self, rpm: float):
        """The (reduced, once the basis is set) periodic system at ``rpm``, built directly."""
        from .reduction import reduce_periodic_system
        from .rotor import glider_system

        s = glider_system(self._desc, rpm, structure=self._structure)
        if self._basis is not None and self._basis.shape[1] < s.n_dof:
            s = reduce_periodic_system(s, self._basis)
        return s

    @property
    def reduces(self) -> bool:
        """True if the basis is smaller than the mesh (the model is reduced)."""
        return self._basis.shape[1] < self._structure.mass.shape[0]

    def reduced_system(self, desc: Description, speed_rpm: float, structure=None):
        """``system_builder`` for :func:`~linear_models.stability_map.stability_map`: the reduced model at a speed.

        ``desc`` is this mesh's description as the map passes it (its own damping ratio and
        dJ); anything else is built and projected directly.
        """
        from .hill_tracking import CoefficientFamily
        from .reduction import reduce_periodic_system
        from .rotor import glider_system

        if desc == self._desc and self._affine is not None:
            return CoefficientFamily.interpolate(*self._affine, [speed_rpm]).system(0)
        s = glider_system(desc, speed_rpm, structure=structure)
        return reduce_periodic_system(s, self._basis) if self._basis.shape[1] < s.n_dof else s

    def __call__(self, rpm: float) -> float:
        from .hill import HARMONICS_LADDER, hill_auto
        from .hill_tracking import CoefficientFamily, reducible, tracked_exponents
        from .reduction import averaged_eigenvalues

        if self._affine is None:
            s = self._system(rpm)
            fam = CoefficientFamily.from_systems([s])
        else:
            fam = CoefficientFamily.interpolate(*self._affine, [rpm])
            s = fam.system(0)
        seeds, L = self._seeds, self._harmonics
        self._last_system = s
        if seeds is not None and seeds.size == 2 * s.n_dof:
            if reducible(fam):
                if self._foreign is not None and self._foreign.size == seeds.size:
                    seeds = _transfer(seeds, self._foreign, averaged_eigenvalues(s), s.parameter_frequency)
                self._foreign = None
                tr = tracked_exponents(fam, L, seeds=seeds[None, :])
                if tr.certified[0]:
                    self._seeds = tr.exponents[0]
                    return float(tr.max_real_exponent[0])
        self._foreign = None
        # nearby speeds need the same L: start the ladder there (and keep f smooth)
        ladder = [k for k in HARMONICS_LADDER if L is None or k >= L] or list(HARMONICS_LADDER[-1:])
        r = hill_auto(s, ladder=ladder, diagnostics=False)
        self._seeds, self._harmonics = np.asarray(r.exponents), int(r.harmonics)
        return float(r.max_real_exponent)


def _transfer(seeds: np.ndarray, lam_from: np.ndarray, lam_to: np.ndarray, omega_rad_s: float) -> np.ndarray:
    """Exponents of one model moved to another of the same size at the same speed (another mesh).

    Each exponent is labelled with its Floquet class, the averaged eigenvalue it is nearest to
    modulo i Omega (a one-to-one assignment), and shifted by how far that averaged eigenvalue
    moved between the models (averaged eigenvalues matched one to one by distance). The high
    modes of a coarse mesh are several percent stiff, 100-200 1/s in lambda between 2 and 4
    elements per span: unshifted seeds leave Newton there, shifted ones keep the parametric
    part (the band pair's splitting) that the new model shares.
    """
    from scipy.optimize import linear_sum_assignment

    d = seeds[:, None] - lam_from[None, :]
    wrapped = d.real + 1j * ((d.imag + omega_rad_s / 2) % omega_rad_s - omega_rad_s / 2)
    rows, cls = linear_sum_assignment(np.abs(wrapped))
    cls = cls[np.argsort(rows)]
    r2, to = linear_sum_assignment(np.abs(lam_from[:, None] - lam_to[None, :]))
    to = to[np.argsort(r2)]
    return seeds + lam_to[to[cls]] - lam_from[cls]


def _margin(f: Callable[[float], float]) -> Callable[[float], float]:
    from .rotor import parameter_period_s
    from .stability import unstable_margin

    def g(rpm: float) -> float:
        return float(unstable_margin(f(rpm), parameter_period_s(rpm)))

    return g


def _tightest_bracket(pts: list[tuple[float, float]], x0: float):
    """Adjacent evaluated points with a sign change, the pair nearest x0 (None if none)."""
    srt = sorted(pts)
    best = None
    for (xa, ga), (xb, gb) in zip(srt, srt[1:]):
        if ga * gb <= 0.0 and (ga != 0.0 or gb != 0.0):
            dist = min(abs(xa - x0), abs(xb - x0))
            if best is None or dist < best[0]:
                best = (dist, (xa, ga), (xb, gb))
    return None if best is None else best[1:]


def _secant_edge(g: Callable[[float], float], x0: float, slope: float, lo_rpm: float,
                 hi_rpm: float) -> tuple[float, float] | None:
    """Root of g next to x0 by secant steps that overshoot their estimate by BAND_EDGE_TOL_RPM / 2.

    Each step aims at the secant (first: ``slope``) estimate r of the root and evaluates g at
    r + BAND_EDGE_TOL_RPM / 2 beyond it, so once the estimate is good to half the tolerance
    the root is bracketed by the last two points within BAND_EDGE_TOL_RPM; inside a bracket
    the step goes half the tolerance from r to the side that leaves the narrower bracket. Returns (edge, slope of g over the final bracket) with the
    edge interpolated linearly in a bracket no wider than BAND_EDGE_TOL_RPM, or None if no
    bracket was found within EDGE_MAX_EVALUATIONS (the caller falls back to _edge_near).
    """
    from scipy.optimize import brentq

    tol = BAND_EDGE_TOL_RPM
    x, gx = float(x0), g(x0)
    pts = [(x, gx)]
    for _ in range(EDGE_MAX_EVALUATIONS):
        br = _tightest_bracket(pts, x0)
        if br is not None and br[1][0] - br[0][0] <= tol:
            (xa, ga), (xb, gb) = br
            return xa - ga * (xb - xa) / (gb - ga), (gb - ga) / (xb - xa)
        if not (np.isfinite(slope) and slope != 0.0):
            return None
        r = x - gx / slope
        d = 1.0 if r >= x else -1.0
        if br is None:
            y = min(hi_rpm, max(lo_rpm, min(x0 + EDGE_WINDOW_MAX_RPM, max(x0 - EDGE_WINDOW_MAX_RPM, r + d * tol / 2))))
        else:
            # the side of r that leaves the narrower bracket if the root is at r
            (xa, _), (xb, _) = br
            r = min(xb, max(xa, r))
            y = r + tol / 2 if r + tol / 2 - xa < xb - (r - tol / 2) else r - tol / 2
            inner = tol / 8.0  # stay strictly inside: every step shrinks the bracket
            y = min(xb - inner, max(xa + inner, y))
        if y == x:
            return None
        gy = g(y)
        pts.append((y, gy))
        slope = (gy - gx) / (y - x)
        x, gx = y, gy
    br = _tightest_bracket(pts, x0)
    if br is None:
        return None
    (xa, ga), (xb, gb) = br
    e = float(brentq(g, xa, xb, xtol=tol))
    return e, (gb - ga) / (xb - xa)


def _edge_near(g: Callable[[float], float], x_rpm: float, lower: bool, lo_rpm: float,
               hi_rpm: float) -> tuple[float, float] | None:
    """Band edge of the margin ``g`` next to x_rpm, searched on the side the sign at x_rpm says.

    ``lower``: the band lies above the edge. The bracket starts EDGE_WINDOW_RPM wide on
    the stable side of x_rpm (inside: towards the edge) and widens 4x up to
    EDGE_WINDOW_MAX_RPM; None if no sign change is found (the band vanished). Returns
    (edge, slope of g over the bracket) like :func:`_secant_edge`.
    """
    from scipy.optimize import brentq

    gx = g(x_rpm)
    # inside the band: the edge is below a lower edge's x, above an upper edge's x
    direction = (-1.0 if lower else 1.0) * (1.0 if gx > 0 else -1.0)
    w = EDGE_WINDOW_RPM
    while w <= EDGE_WINDOW_MAX_RPM:
        y = min(hi_rpm, max(lo_rpm, x_rpm + direction * w))
        gy = g(y)
        if gx * gy < 0:
            a, b = sorted((x_rpm, y))
            return float(brentq(g, a, b, xtol=BAND_EDGE_TOL_RPM)), (gy - gx) / (y - x_rpm)
        if y in (lo_rpm, hi_rpm):
            break
        x_rpm, gx = y, gy
        w *= 4.0
    return None


def _map_edges(d: Description, lo: float, hi: float, n: int, builder=None) -> list[tuple]:
    """Coarsest mesh: the tracked map's bands, each inner edge seeded from its two grid neighbours.

    Returns per band ``((lo_edge, lo_slope), (hi_edge, hi_slope))``; an edge at the search
    range's end has slope None (kept there). The grid neighbours give the secant start of
    :func:`_secant_edge` (the map's values are the same robust Hill values the refinement uses).
    ``builder``: the map's ``system_builder`` (the reduced model of a fine first mesh).
    """
    from .rotor import parameter_period_s
    from .stability import unstable_margin
    from .stability_map import stability_map

    sp = np.linspace(lo, hi, int(n))
    m = stability_map(d, [d.damping.modal_damping_ratio], [1.0], sp, refine_edges=False, system_builder=builder)
    v = m.max_real_exponent[0, 0]
    ok = np.isfinite(v)
    s, gm = sp[ok], unstable_margin(v[ok], parameter_period_s(sp[ok]))
    out = []
    for a, b in m.unstable_bands_rpm[0][0]:
        ends = []
        for x, inner in ((a, -1), (b, +1)):
            i = int(np.searchsorted(s, x))
            j = i + inner
            if x <= lo or x >= hi or not 0 <= j < s.size:
                ends.append((x, None))
                continue
            slope = (gm[j] - gm[i]) / (s[j] - s[i])
            ends.append((float(s[i] - gm[i] / slope), float(slope)))
        out.append(tuple(ends))
    return out


def _refine(g, x: float, slope: float | None, lower: bool, lo: float, hi: float):
    """One edge on the current mesh: secant from (x, slope), else the window search."""
    if slope is None:
        return x, None
    got = _secant_edge(g, x, slope, lo, hi)
    return got if got is not None else _edge_near(g, x, lower, lo, hi)


class BandEdgeHook:
    """The callable :func:`band_edge_hook` returns: ``hook(desc) -> [(lo_rpm, hi_rpm), ...]``.

    Attributes
    ----------
    edge_error_rpm : per mesh called so far, per band (lower, upper) error estimate of the
        reduced model's edge, rpm: the fine-mesh policy's check of an edge
        (:func:`linear_models.mesh_policy.edge_shift`) on the mesh policy's next basis
        (Craig-Bampton, 2 EDGE_MODES_PER_PLANE modes per plane or the complete basis); 0 where
        the model was not reduced, NaN at the search range's end.
    """

    def __init__(self, fn: Callable[[Description], list[tuple[float, float]]], errors: list):
        self._fn = fn
        self.edge_error_rpm = errors

    def __call__(self, d: Description) -> list[tuple[float, float]]:
        return self._fn(d)


def _edge_errors(d: Description, f: "_ReducedMaxRe", found: list[tuple], lo: float, hi: float) -> tuple:
    """Per band (lower, upper) shift of the edge on the policy's next basis (see :class:`BandEdgeHook`).

    ``found``: per band the (edge, margin slope, seed) of both ends. Where the reduced
    model's margin slope at the edge is known, the shift is one Newton step of the next
    basis's margin from the edge, |g_next(x) / g'(x)| (one solve; the two margins' slopes
    differ by the modal error, a second-order change of the shift); elsewhere
    :func:`linear_models.mesh_policy.edge_shift` (a secant, two solves).
    """
    from .mesh_policy import basis_ladder, edge_shift, modal_builder
    from .stability_map import max_real_exponent_at

    if not f.reduces:
        return tuple((0.0, 0.0) for _ in found)
    check = modal_builder(d, basis_ladder(d, 2 * EDGE_MODES_PER_PLANE)[0])
    g_check = _margin(lambda rpm: max_real_exponent_at(d, rpm, "hill", None, check))

    def shift(x, slope):
        if x in (lo, hi):
            return float("nan")
        if slope is not None and np.isfinite(slope) and slope != 0.0:
            return abs(g_check(x) / slope)
        return edge_shift(d, x, check, "hill", None)

    return tuple(tuple(shift(float(end[0]), end[1]) for end in band) for band in found)


def band_edge_hook(desc: Description) -> BandEdgeHook:
    """Band edges per mesh for :func:`mesh_convergence` (``band_edges=band_edge_hook(desc)``).

    Unstable bands at the description's damping ratio and asymmetry. The first (coarsest)
    mesh is searched over BAND_SEARCH_RPM with the tracked stability map (on the reduced
    model if that mesh has more DOFs than the basis); every finer mesh
    only refines each previous edge next to it (secant steps from the previous mesh's edge
    and slope, :func:`_secant_edge`: 2 evaluations per edge when it moved by less than
    BAND_EDGE_TOL_RPM / 2; the windowed bracket search of :func:`_edge_near` if that finds
    no bracket), with robust Hill on the first EDGE_MODES_PER_PLANE bending modes per plane,
    each edge's solve seeded from the previous mesh's exponents at that edge. No 400-speed
    map per mesh: memory is bounded by one reduced eigenproblem. A band edge at the search
    range's end is kept there. The hook must be called for the meshes in ascending order.
    Each edge of a reduced model carries its error estimate (:class:`BandEdgeHook`).
    """
    lo, hi, n = BAND_SEARCH_RPM
    # per band and side: (edge, slope of the margin, exponents and L there) of the last mesh
    previous: list[list[tuple]] = []
    errors: list[tuple] = []

    def hook(d: Description) -> list[tuple[float, float]]:
        f = _ReducedMaxRe(d)
        g = _margin(f)
        if previous:
            guess = previous[-1]
        else:
            # a first mesh finer than the basis is mapped on its reduced model (the full 46-DOF
            # mesh took 160 s for the map, the reduced one ~2 s; the same model refines the edges)
            bands = _map_edges(d, lo, hi, n, f.reduced_system if f.reduces else None)
            guess = [tuple((x, sl, (None, None, None)) for x, sl in band) for band in bands]
        found = []
        for band in guess:
            ends = []
            for (x, slope, seed), lower in zip(band, (True, False)):
                if seed[0] is not None:
                    f.seed = seed
                got = _refine(g, x, slope, lower, lo, hi)
                ends.append(None if got is None else (*got, f.seed))
            if None not in ends and ends[1][0] > ends[0][0]:
                found.append(tuple(ends))
        previous.append(found)
        errors.append(_edge_errors(d, f, found, lo, hi))
        return [(float(a[0]), float(b[0])) for a, b in found]

    return BandEdgeHook(hook, errors)
