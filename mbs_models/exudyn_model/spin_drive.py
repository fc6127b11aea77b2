"""How the rotor spin is held: :class:`Drive` (constant speed, fixed angle, speed ramp) and its constraint."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

import exudyn as exu
import exudyn.itemInterface as eii

from .model_inputs import ModelInputError

__all__ = ["DRIVE_CONSTANT_SPEED", "DRIVE_FIXED_ANGLE", "DRIVE_SPEED_RAMP", "DRIVES", "Drive", "add_drive"]

DRIVE_CONSTANT_SPEED = "constant_speed"
DRIVE_FIXED_ANGLE = "fixed_angle"
DRIVE_SPEED_RAMP = "speed_ramp"
#: Every drive mode.
DRIVES = (DRIVE_CONSTANT_SPEED, DRIVE_FIXED_ANGLE, DRIVE_SPEED_RAMP)


@dataclass(frozen=True)
class Drive:
    """How the rotor spin psi is held relative to the tube tip.

    ``constant_speed``: a velocity-level ``CoordinateConstraint`` between the r_x
    coordinates of rotor and tip with offset omega, psi(t) = psi_0 + omega t exactly.
    ``fixed_angle``: a position-level one, the rotor at rest at psi_0.
    ``speed_ramp``: the velocity-level constraint with a symbolic ``offsetUserFunction_t``
    (``exudyn.symbolic``, evaluated in C++, no Python in the solver loop):
    omega(t) = omega_0 + (omega_1 - omega_0) min(t / T_ramp, 1), so psi(t) = psi_0 + int omega dt
    (:meth:`angle_at`); measured: the spin follows the closed form to 8e-13 rad over 1 s.

    Attributes
    ----------
    mode : :data:`DRIVE_CONSTANT_SPEED`, :data:`DRIVE_FIXED_ANGLE` or :data:`DRIVE_SPEED_RAMP`.
    speed_rad_s : omega (the start speed omega_0 of a ramp; 0 for a fixed angle).
    angle_rad : psi_0, angle of the J1 = J_m - dJ principal axis from y at t = 0.
    final_speed_rad_s, ramp_s : omega_1 and T_ramp of a ramp (unused otherwise).
    """

    mode: str = DRIVE_CONSTANT_SPEED
    speed_rad_s: float = 0.0
    angle_rad: float = 0.0
    final_speed_rad_s: float = 0.0
    ramp_s: float = 0.0

    def __post_init__(self) -> None:
        if self.mode not in DRIVES:
            raise ModelInputError(f"drive mode = {self.mode!r}: expected one of {', '.join(DRIVES)}")
        for name in ("speed_rad_s", "angle_rad", "final_speed_rad_s", "ramp_s"):
            if not math.isfinite(getattr(self, name)):
                raise ModelInputError(f"{name} = {getattr(self, name)!r}: must be finite")
        if self.mode == DRIVE_FIXED_ANGLE and self.speed_rad_s != 0.0:
            raise ModelInputError(f"speed_rad_s = {self.speed_rad_s!r}: a fixed-angle drive has speed 0")
        if self.mode == DRIVE_SPEED_RAMP and not self.ramp_s > 0.0:
            raise ModelInputError(f"ramp_s = {self.ramp_s!r}: a speed ramp needs a duration > 0 (s)")

    @property
    def spin_rate_rad_s(self) -> float:
        """Initial relative spin rate psi'(0)."""
        return 0.0 if self.mode == DRIVE_FIXED_ANGLE else float(self.speed_rad_s)

    def angle_at(self, t_s: np.ndarray) -> np.ndarray:
        """psi(t) = psi_0 + int_0^t omega dt of this drive, rad."""
        t = np.asarray(t_s, dtype=float)
        w0 = self.spin_rate_rad_s
        if self.mode != DRIVE_SPEED_RAMP:
            return self.angle_rad + w0 * t
        dw, tr = self.final_speed_rad_s - w0, self.ramp_s
        ramp = w0 * t + dw * np.minimum(t, tr) ** 2 / (2 * tr) + dw * np.maximum(t - tr, 0.0)
        return self.angle_rad + ramp

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def _ramp_speed_function(drive: Drive) -> Any:
    """omega(t) of a ramp as an Exudyn symbolic ``offsetUserFunction_t`` expression."""
    w0, dw, tr = drive.speed_rad_s, drive.final_speed_rad_s - drive.speed_rad_s, drive.ramp_s

    def offset_t(mbs: Any, t: Any, item_number: Any, l_offset: Any) -> Any:
        return w0 + dw * exu.symbolic.min(t / tr, 1.0)

    return offset_t


def add_drive(mbs: Any, tip_node: int, rotor_node: int, drive: Drive, spin_angle_rad: float) -> tuple[int, Any]:
    """Add the spin constraint of ``drive``; ``spin_angle_rad`` is the rotor's initial r_x.

    Returns (object number, symbolic user function or None); the caller must keep the
    user function alive as long as the system (Exudyn holds only its expression tree).
    """
    from exudyn.advancedUtilities import CreateSymbolicUserFunction

    ms_tip = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=tip_node, coordinate=3))
    ms_rot = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=rotor_node, coordinate=3))
    if drive.mode == DRIVE_FIXED_ANGLE:
        return int(mbs.AddObject(eii.ObjectConnectorCoordinate(markerNumbers=[ms_tip, ms_rot],
                                                               offset=float(spin_angle_rad)))), None
    obj = mbs.AddObject(eii.ObjectConnectorCoordinate(markerNumbers=[ms_tip, ms_rot], velocityLevel=True,
                                                      offset=float(drive.speed_rad_s)))
    if drive.mode != DRIVE_SPEED_RAMP:
        return int(obj), None
    uf = CreateSymbolicUserFunction(mbs, _ramp_speed_function(drive), "offsetUserFunction_t", obj)
    mbs.SetObjectParameter(obj, "offsetUserFunction_t", uf)
    return int(obj), uf
