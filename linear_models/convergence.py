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

__all__ = ["ConvergenceTable", "mesh_convergence", "converged_modes", "band_edge_hook", "DEFAULT_REL_TOL",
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
    """

    elements_per_span: tuple[int, ...]
    n_dof: tuple[int, ...]
    frequencies_hz: np.ndarray
    relative_error: np.ndarray
    critical_modes: int
    forward_1x_rpm: np.ndarray
    backward_1x_rpm: np.ndarray
    band_edges: tuple | None = None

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
        freqs.append(plane_frequencies_hz(d, n_modes))
        dofs.append(int(sum(sh.shape[1] for sh in plane_modes(d).shapes)))
        cs = critical_speeds(d, order=1, n_modes=critical_modes)
        fw.append([cs.first("forward", i) for i in range(critical_modes)])
        bw.append([cs.first("backward", i) for i in range(critical_modes)])
        if band_edges is not None:
            edges.append(tuple(tuple(float(x) for x in be) for be in band_edges(d)))
    f = np.array(freqs)
    rel = (f - f[-1]) / f[-1]
    return ConvergenceTable(
        elements_per_span=meshes,
        n_dof=tuple(dofs),
        frequencies_hz=f,
        relative_error=rel,
        critical_modes=int(critical_modes),
        forward_1x_rpm=np.array(fw),
        backward_1x_rpm=np.array(bw),
        band_edges=tuple(edges) if band_edges is not None else None,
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


def _max_re_function(d: Description):
    """rpm -> max Re rho of mesh ``d`` by robust Hill on its first EDGE_MODES_PER_PLANE modes per plane.

    One reduced model serves isotropic and anisotropic tubes alike (the exact rotor-frame
    solution of the isotropic tube costs a full 2n x 2n eigen-solve per speed, 86 ms at 16
    elements per span against ~5 ms here, for an edge difference below BAND_EDGE_TOL_RPM).
    """
    from .hill import HARMONICS_LADDER, hill_auto
    from .reduction import reduce_periodic_system
    from .rotor import glider_system

    st = structure_matrices(d)
    pm = plane_modes(d, structure=st)
    m = min(EDGE_MODES_PER_PLANE, *(f.size for f in pm.frequencies_hz))
    basis = np.hstack([pm.shapes[0][:, :m], pm.shapes[1][:, :m]])
    ladder = list(HARMONICS_LADDER)

    def f(rpm: float) -> float:
        s = glider_system(d, rpm, structure=st)
        if basis.shape[1] < s.n_dof:
            s = reduce_periodic_system(s, basis)
        r = hill_auto(s, ladder=ladder, diagnostics=False)
        # nearby speeds need the same L: start the next evaluation there (and keep f smooth)
        ladder[:] = [L for L in HARMONICS_LADDER if L >= r.harmonics]
        return float(r.max_real_exponent)

    return f


def _edge_near(f: Callable[[float], float], x_rpm: float, lower: bool, lo_rpm: float, hi_rpm: float) -> float | None:
    """Band edge of f - threshold next to x_rpm, searched on the side the sign at x_rpm says.

    ``lower``: the band lies above the edge. The bracket starts EDGE_WINDOW_RPM wide on
    the stable side of x_rpm (inside: towards the edge) and widens 4x up to
    EDGE_WINDOW_MAX_RPM; None if no sign change is found (the band vanished).
    """
    from scipy.optimize import brentq

    from .stability_map import unstable_margin_at

    def g(rpm: float) -> float:
        return float(unstable_margin_at(f(rpm), rpm))

    gx = g(x_rpm)
    # inside the band: the edge is below a lower edge's x, above an upper edge's x
    direction = (-1.0 if lower else 1.0) * (1.0 if gx > 0 else -1.0)
    w = EDGE_WINDOW_RPM
    while w <= EDGE_WINDOW_MAX_RPM:
        y = min(hi_rpm, max(lo_rpm, x_rpm + direction * w))
        gy = g(y)
        if gx * gy < 0:
            a, b = sorted((x_rpm, y))
            return float(brentq(g, a, b, xtol=BAND_EDGE_TOL_RPM))
        if y in (lo_rpm, hi_rpm):
            break
        x_rpm, gx = y, gy
        w *= 4.0
    return None


def band_edge_hook(desc: Description) -> Callable[[Description], list[tuple[float, float]]]:
    """Band edges per mesh for :func:`mesh_convergence` (``band_edges=band_edge_hook(desc)``).

    Unstable bands at the description's damping ratio and asymmetry. The first (coarsest)
    mesh is searched over BAND_SEARCH_RPM with the tracked stability map; every finer mesh
    only refines each previous edge in a window around it (root-finding on a few speeds:
    no 400-speed map per mesh, memory bounded by one reduced eigenproblem), with robust
    Hill on the first EDGE_MODES_PER_PLANE bending modes per plane. A band edge at the search range's end is
    kept there. The hook must be called for the meshes in ascending order.
    """
    from .stability_map import stability_map

    lo, hi, n = BAND_SEARCH_RPM
    previous: list[list[tuple[float, float]]] = []

    def hook(d: Description) -> list[tuple[float, float]]:
        f = _max_re_function(d)
        if not previous:
            m = stability_map(d, [d.damping.modal_damping_ratio], [1.0], np.linspace(lo, hi, int(n)),
                              refine_edges=False)
            guess = list(m.unstable_bands_rpm[0][0])
        else:
            guess = previous[-1]
        bands = []
        for a, b in guess:
            ea = a if a <= lo else _edge_near(f, a, True, lo, hi)
            eb = b if b >= hi else _edge_near(f, b, False, lo, hi)
            if ea is not None and eb is not None and eb > ea:
                bands.append((ea, eb))
        previous.append(bands)
        return bands

    return hook
