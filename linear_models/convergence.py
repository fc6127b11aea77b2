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
from .mesh_modes import DEFAULT_REL_TOL, REFERENCE_ELEMENTS_PER_SPAN, converged_modes, plane_frequencies_hz
from .reduction import plane_modes

__all__ = ["ConvergenceTable", "mesh_convergence", "converged_modes", "DEFAULT_REL_TOL",
           "REFERENCE_ELEMENTS_PER_SPAN"]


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
