"""The vocabulary of the multibody model's inputs: tube kinds, defaults, errors and the speed check.

No exudyn here; every other module of :mod:`mbs_models.exudyn_model` takes its tube names,
default sizes and error classes from this one.
"""

from __future__ import annotations

import math

__all__ = [
    "TUBE_GENERIC_ODE2",
    "TUBE_BEAM_ELEMENTS",
    "TUBE_CRAIG_BAMPTON",
    "TUBE_KINDS",
    "DEFAULT_BEAM_ELEMENTS",
    "DEFAULT_GROWTH_LIMIT",
    "SimulationError",
    "ModelInputError",
    "ModelStructureError",
    "speed_rad_s",
    "check_speed_rpm",
]

TUBE_GENERIC_ODE2 = "generic_ode2"
TUBE_BEAM_ELEMENTS = "beam_elements"
#: The fem tube reduced on its tip and its lowest fixed-interface modes
#: (:mod:`mbs_models.tube_reduction`): one rigid tip node and one modal node.
TUBE_CRAIG_BAMPTON = "craig_bampton"
#: Every tube the model can build (see the package docstring).
TUBE_KINDS = (TUBE_GENERIC_ODE2, TUBE_BEAM_ELEMENTS, TUBE_CRAIG_BAMPTON)

#: Default number of ObjectBeamGeometricallyExact elements; a prototype found >= 24
#: needed for the first natural frequency within 0.1 % (linear interpolation, from above).
DEFAULT_BEAM_ELEMENTS = 24
#: A simulation whose beam displacement exceeds this multiple of the initial amplitude
#: is reported as diverging (the model is meant to stay linear).
DEFAULT_GROWTH_LIMIT = 1.0e4


class SimulationError(RuntimeError):
    """A multibody simulation failed or diverged; the message names speed and time."""


class ModelInputError(ValueError):
    """Bad input to the multibody model; the message names the option and its value."""


class ModelStructureError(RuntimeError):
    """The assembled model is not what this module built (an internal bug, not bad input)."""


def speed_rad_s(speed_rpm: float) -> float:
    """Rotor speed omega in rad/s from rpm."""
    return float(speed_rpm) * 2.0 * math.pi / 60.0


def check_speed_rpm(speed_rpm: float) -> float:
    """``speed_rpm`` as a float; :class:`ModelInputError` unless a finite number > 0."""
    try:
        v = float(speed_rpm)
    except (TypeError, ValueError) as exc:
        raise ModelInputError(f"speed_rpm = {speed_rpm!r}: expected a number > 0 (rpm)") from exc
    if not math.isfinite(v) or v <= 0.0:
        raise ModelInputError(f"speed_rpm = {speed_rpm!r}: must be a finite number > 0 (rpm)")
    return v
