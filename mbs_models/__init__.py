"""Multibody side of the validation harness: an Exudyn model of the tube and rotor.

Independent of :mod:`linear_models` except for the structural matrices of
:mod:`linear_models.fem`; see :mod:`mbs_models.exudyn_model`.
"""

from .exudyn_model import (
    SimulationError,
    SimulationResult,
    SolverSettings,
    build_model,
    simulate,
)

__all__ = ["SimulationError", "SimulationResult", "SolverSettings", "build_model", "simulate"]
