"""JSON helpers shared by the CLI, the sweep, baselines and results: one encoder, one writer."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from physical_description.results import complex_pairs

__all__ = ["cplx", "finite_json", "json_default", "write_json"]

# Complex array -> flat list of [re, im]: the one implementation, re-exported under the
# name the CLI, validation and beam check import.
cplx = complex_pairs


def finite_json(o: Any) -> Any:
    """Replace non-finite floats by None (JSON has no NaN/inf) throughout a nested structure."""
    if isinstance(o, (float, np.floating)):
        return float(o) if math.isfinite(o) else None
    if isinstance(o, dict):
        return {k: finite_json(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [finite_json(v) for v in o]
    if isinstance(o, np.ndarray):
        return finite_json(o.tolist())
    return o


def json_default(o: Any):
    """``json.dumps(default=...)`` for numpy scalars and arrays."""
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def write_json(path: str | Path, payload: Any) -> None:
    """Write JSON atomically (temp file + rename) so an interrupted run leaves no half file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(finite_json(payload), indent=1, allow_nan=False, default=json_default) + "\n",
                   encoding="utf-8")
    os.replace(tmp, path)
