"""Multibody side of the validation harness: an Exudyn model of the tube and rotor.

Independent of :mod:`linear_models` except for the structural matrices of
:mod:`linear_models.fem`; see :mod:`mbs_models.exudyn_model`.

The Exudyn-based names below are imported lazily (module ``__getattr__``), so the
pure-numpy submodules (:mod:`mbs_models.identification`, :mod:`mbs_models.coordinate_map`)
import, and their tests collect, without exudyn.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["SimulationError", "SimulationResult", "SolverSettings", "ModelOptions", "TimeGrid", "ModelLayout",
           "build_model", "simulate"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        return getattr(importlib.import_module(".exudyn_model", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
