"""Sensors the model records: coordinates and velocities at every fem node, the rotor spin, the tip."""

from __future__ import annotations

from typing import Any

import exudyn as exu
import exudyn.itemInterface as eii

from .model_parts import TubeRotorPart

__all__ = ["fem_node_sensor_name", "reduced_sensor_name", "add_sensors"]


def fem_node_sensor_name(kind: str, fem_node: int) -> str:
    """Name of the node sensor (``kind`` "q", "qd" or "qdd") at fem node ``fem_node``."""
    return f"{kind}{fem_node}"


def reduced_sensor_name(kind: str, source: str) -> str:
    """Name of the Craig-Bampton tube's sensor ``kind`` ("q", "qd", "qdd") of ``source`` ("tip" or "modes")."""
    return f"{kind}_{source}"


def add_sensors(mbs: Any, part: TubeRotorPart, *, node_sensors: bool, tip_sensors: bool,
                accelerations: bool = False) -> dict[str, int]:
    """Internally stored node sensors: coordinates and velocities at every fem node, the rotor, the tip.

    ``accelerations`` adds the coordinate accelerations at the fem nodes (``"qdd"``, for
    :func:`station_response`). Sensors are keyed by fem node (:func:`fem_node_sensor_name`), so the beam coordinate i
    reads column ``coordinate_of_dof[i]`` of the sensor at ``beam_map.node_of_dof[i]``; a
    station at any x combines them with :func:`mbs_models.coordinate_map.station_weights`.
    """
    ovt = exu.OutputVariableType
    sensors: dict[str, int] = {}

    def node_sensor(node: int, var: Any) -> int:
        return int(mbs.AddSensor(eii.SensorNode(nodeNumber=node, storeInternal=True, outputVariableType=var)))

    if node_sensors and part.modal_node is not None:  # the Craig-Bampton tube: y = T z from the tip and the modes
        for kind, var in (("q", ovt.Coordinates), ("qd", ovt.Coordinates_t)) + (
                (("qdd", ovt.Coordinates_tt),) if accelerations else ()):
            sensors[reduced_sensor_name(kind, "tip")] = node_sensor(part.tube_nodes[-1], var)
            sensors[reduced_sensor_name(kind, "modes")] = node_sensor(part.modal_node, var)
        sensors["spin"] = node_sensor(part.rotor_node, ovt.Coordinates)
    elif node_sensors:
        for j, k in enumerate(part.layout.tube_node_of_fem_node):
            sensors[fem_node_sensor_name("q", j)] = node_sensor(part.tube_nodes[k], ovt.Coordinates)
            sensors[fem_node_sensor_name("qd", j)] = node_sensor(part.tube_nodes[k], ovt.Coordinates_t)
            if accelerations:
                sensors[fem_node_sensor_name("qdd", j)] = node_sensor(part.tube_nodes[k], ovt.Coordinates_tt)
        sensors["spin"] = node_sensor(part.rotor_node, ovt.Coordinates)
    if tip_sensors:
        sensors["tip_displacement"] = node_sensor(part.tube_nodes[-1], ovt.Displacement)
        sensors["tip_acceleration"] = node_sensor(part.tube_nodes[-1], ovt.Acceleration)
    return sensors
