"""External loads on the tube: a hammer blow anywhere, a force rotating at twice the spin at the tip.

Both are Exudyn symbolic user functions (evaluated in C++, no Python in the solver loop);
the caller keeps the returned functions alive as long as the system.
"""

from __future__ import annotations

import math
from typing import Any

import exudyn as exu
import exudyn.itemInterface as eii

from ..coordinate_map import PLANE_HORIZONTAL, PLANE_VERTICAL, station_weights
from .model_inputs import TUBE_GENERIC_ODE2, ModelInputError
from .model_parts import TubeRotorPart
from .spin_drive import Drive

__all__ = ["add_point_force", "add_two_per_rev_force"]


def _half_sine_function(amplitude_n: float, pulse_s: float) -> Any:
    """F(t) = F0 sin(pi t / tau) for t < tau, else 0, as an Exudyn symbolic ``loadUserFunction``."""
    esym = exu.symbolic

    def load(mbs: Any, t: Any, load_value: Any) -> Any:
        return esym.IfThenElse(t < pulse_s, amplitude_n * esym.sin(math.pi * t / pulse_s), esym.Real(0.0))

    return load


def add_point_force(mbs: Any, part: TubeRotorPart, x_m: float, plane: int, amplitude_n: float,
                    pulse_s: float) -> tuple[Any, ...]:
    """A lateral point force at station ``x_m`` with a half-sine pulse (a hammer blow), no Python callback.

    The force is distributed on the element's nodal coordinates by the Hermite shape
    functions (work-consistent: Q_i = N_i(x) F, :func:`mbs_models.coordinate_map.station_weights`),
    one ``LoadCoordinate`` with a symbolic time function per coordinate. GenericODE2 tube only.
    Returns the symbolic functions (keep them alive as long as the system).
    """
    if part.layout.tube != TUBE_GENERIC_ODE2:
        raise ModelInputError(f"tube = {part.layout.tube!r}: point forces between nodes need '{TUBE_GENERIC_ODE2}'")
    if not (math.isfinite(pulse_s) and pulse_s > 0) or not math.isfinite(amplitude_n):
        raise ModelInputError(f"pulse_s = {pulse_s!r}, amplitude_n = {amplitude_n!r}: need a finite force and "
                              "a pulse > 0 s")
    from exudyn.advancedUtilities import CreateSymbolicUserFunction

    bmap = part.layout.beam_map
    keep = []
    for i, wi in enumerate(station_weights(bmap, x_m, plane)):
        if wi == 0.0:
            continue
        node = part.tube_nodes[bmap.tube_node_of_dof[i]]
        mk = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=bmap.coordinate_of_dof[i]))
        ld = mbs.AddLoad(eii.LoadCoordinate(markerNumber=mk, load=0.0))
        uf = CreateSymbolicUserFunction(mbs, _half_sine_function(bmap.sign_of_dof[i] * wi * amplitude_n, pulse_s),
                                        "loadUserFunction", ld)
        mbs.SetLoadParameter(ld, "loadUserFunction", uf)
        keep.append(uf)
    return tuple(keep)


def _two_per_rev_function(amplitude_n: float, drive: Drive, quadrature: bool) -> Any:
    """F cos(2 psi(t)) (or sin) as a symbolic ``loadUserFunction``, psi(t) the ramp's closed form."""
    esym = exu.symbolic
    w0, dw, tr, p0 = drive.speed_rad_s, drive.final_speed_rad_s - drive.speed_rad_s, drive.ramp_s, drive.angle_rad

    def load(mbs: Any, t: Any, load_value: Any) -> Any:
        tc = esym.min(t, tr)
        psi = p0 + w0 * t + dw * tc * tc / (2.0 * tr) + dw * (t - tc)
        return amplitude_n * (esym.sin(2.0 * psi) if quadrature else esym.cos(2.0 * psi))

    return load


def add_two_per_rev_force(mbs: Any, part: TubeRotorPart, drive: Drive, amplitude_n: float) -> tuple[Any, ...]:
    """A tip force rotating at 2 psi: F (cos 2psi, sin 2psi) on (v, w), the blade passing of two blades.

    psi(t) is the closed form of a :data:`~mbs_models.exudyn_model.DRIVE_SPEED_RAMP` drive
    (:meth:`Drive.angle_at`; a constant speed is a ramp of zero rise). One ``LoadCoordinate``
    per plane on the tip displacement, with a symbolic time function; call ``mbs.Assemble()``
    afterwards. Returns the symbolic functions (keep them alive as long as the system).
    """
    from exudyn.advancedUtilities import CreateSymbolicUserFunction

    bmap = part.layout.beam_map
    keep = []
    for plane, i in zip((PLANE_HORIZONTAL, PLANE_VERTICAL), bmap.tip_displacements):
        node = part.tube_nodes[bmap.tube_node_of_dof[i]]
        mk = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=bmap.coordinate_of_dof[i]))
        ld = mbs.AddLoad(eii.LoadCoordinate(markerNumber=mk, load=0.0))
        fn = _two_per_rev_function(bmap.sign_of_dof[i] * amplitude_n, drive, quadrature=bool(plane))
        uf = CreateSymbolicUserFunction(mbs, fn, "loadUserFunction", ld)
        mbs.SetLoadParameter(ld, "loadUserFunction", uf)
        keep.append(uf)
    return tuple(keep)
