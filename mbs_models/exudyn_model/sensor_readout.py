"""Reading a solved model's sensors back: beam coordinates, any station, the tip and the spin.

Everything is read through the coordinate map kept in the handle (never by parsing labels).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..coordinate_map import station_weights
from .model_handle import ModelHandle
from .model_inputs import TUBE_CRAIG_BAMPTON, TUBE_GENERIC_ODE2, ModelInputError
from .sensors import fem_node_sensor_name, reduced_sensor_name

__all__ = ["beam_channels", "beam_history", "StationResponse", "station_response", "tip_history",
           "spin_angle_error"]


def beam_channels(handle: ModelHandle, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """(times, values) of the beam coordinates from the fem-node sensors ``kind`` ("q", "qd", "qdd")."""
    mbs, bmap = handle.mbs, handle.beam_map
    if handle.part.modal_node is not None:  # the Craig-Bampton tube: y = T z, z = (S_b q_tip, eta)
        tip = np.asarray(mbs.GetSensorStoredData(handle.sensors[reduced_sensor_name(kind, "tip")]))
        modes = np.asarray(mbs.GetSensorStoredData(handle.sensors[reduced_sensor_name(kind, "modes")]))
        times = tip[:, 0] if tip.ndim == 2 and tip.size else np.zeros(0)
        if not times.size:
            return times, np.zeros((0, bmap.n_dof))
        return times, np.hstack([tip[:, 1:], modes[:, 1:]]) @ handle.beam_recovery.T
    data = [np.asarray(mbs.GetSensorStoredData(handle.sensors[fem_node_sensor_name(kind, j)]))
            for j in range(len(bmap.node_x_m))]
    times = data[0][:, 0] if data[0].ndim == 2 and data[0].size else np.zeros(0)
    out = np.zeros((times.shape[0], bmap.n_dof))
    for i, (j, c, sg) in enumerate(zip(bmap.node_of_dof, bmap.coordinate_of_dof, bmap.sign_of_dof)):
        out[:, i] = sg * data[j][:, 1 + c]
    return times, out


def beam_history(handle: ModelHandle) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(times, y, y') of every stored step in the beam coordinates, read through the coordinate map."""
    times, disp = beam_channels(handle, "q")
    return times, disp, beam_channels(handle, "qd")[1]


@dataclass(frozen=True)
class StationResponse:
    """Lateral response at one station x of the tube (every stored step).

    times_s : s. displacement_m, acceleration_m_s2 : in the plane asked for.
    """

    x_m: float
    plane: int
    times_s: np.ndarray
    displacement_m: np.ndarray
    acceleration_m_s2: np.ndarray

    def to_dict(self) -> dict[str, Any]:
        return {k: v.tolist() if isinstance(v, np.ndarray) else v for k, v in self.__dict__.items()}


def station_response(handle: ModelHandle, x_m: float, plane: int) -> StationResponse:
    """Displacement and acceleration at any x, from the fem-node sensors and the beam shape functions.

    GenericODE2 and Craig-Bampton tubes only: their displacement field *is* the Hermite
    interpolation of the fem nodes (:func:`mbs_models.coordinate_map.station_weights`; the
    Craig-Bampton tube's beam coordinates are recovered, y = T z); the model must have been built
    with ``add_sensors(..., accelerations=True)`` and solved.
    """
    if handle.tube not in (TUBE_GENERIC_ODE2, TUBE_CRAIG_BAMPTON):
        raise ModelInputError(f"tube = {handle.tube!r}: stations between nodes need the '{TUBE_GENERIC_ODE2}' "
                              f"or '{TUBE_CRAIG_BAMPTON}' tube")
    if fem_node_sensor_name("qdd", 0) not in handle.sensors and reduced_sensor_name("qdd", "tip") not in handle.sensors:
        raise ModelInputError("station_response: the model has no acceleration sensors (accelerations=True)")
    w = station_weights(handle.beam_map, x_m, plane)
    times, disp = beam_channels(handle, "q")
    return StationResponse(x_m=float(x_m), plane=int(plane), times_s=times, displacement_m=disp @ w,
                           acceleration_m_s2=beam_channels(handle, "qdd")[1] @ w)


def tip_history(handle: ModelHandle) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(times, (y, z) displacement, (y, z) acceleration) of the tip node; empty without tip sensors."""
    if "tip_displacement" not in handle.sensors:
        return np.zeros(0), np.zeros((0, 2)), np.zeros((0, 2))
    td = np.asarray(handle.mbs.GetSensorStoredData(handle.sensors["tip_displacement"]))
    ta = np.asarray(handle.mbs.GetSensorStoredData(handle.sensors["tip_acceleration"]))
    return td[:, 0], td[:, 2:4], ta[:, 2:4]


def spin_angle_error(handle: ModelHandle) -> float:
    """max |psi(t) - psi_drive(t)| from the rotor node sensor (psi_0 + omega t at constant speed)."""
    spin = np.asarray(handle.mbs.GetSensorStoredData(handle.sensors["spin"]))
    if not spin.size:
        return float("nan")
    return float(np.max(np.abs(spin[:, 4] - handle.drive.angle_at(spin[:, 0]))))
