"""Defaults of the harness, defined once and read by the CLI, the validation job and the baselines.

Numbers here are conventions of this harness (which grids to compute), not physics; the
physics lives in the description (:mod:`physical_description`).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "OPERATING_RANGE_RPM",
    "MAP_SPEED_POINTS",
    "MAP_SPEEDS_SPEC",
    "PAPER_DAMPING_RATIOS",
    "PAPER_ASYMMETRY_FACTORS",
    "CAMPBELL_SPEEDS_SPEC",
    "PAPER_SPEEDS_RPM",
    "map_speeds_rpm",
]

#: The paper's operating range (its run-up / run-down covered 300-2500 rpm, section 2.3).
OPERATING_RANGE_RPM = (300.0, 2500.0)
#: Speeds of the default map over the operating range: 400 points put neighbouring grid
#: speeds 5.5 rpm apart, narrower than the glider's 15 rpm band; edges are then refined.
MAP_SPEED_POINTS = 400
#: The same grid as the CLI spells it (``LO:HI:N``).
MAP_SPEEDS_SPEC = f"{OPERATING_RANGE_RPM[0]:g}:{OPERATING_RANGE_RPM[1]:g}:{MAP_SPEED_POINTS}"
#: The paper's Figure 6 grid: modal damping ratios and factors on the inertia asymmetry.
PAPER_DAMPING_RATIOS = (0.005, 0.02, 0.05)
PAPER_ASYMMETRY_FACTORS = (0.1, 0.5, 1.0, 2.0)
#: Speeds the paper discusses (its Figs. 7 and 8): multipliers are reported there.
PAPER_SPEEDS_RPM = (1125.0, 2500.0)
#: Campbell diagram speeds: from rest to the top of the operating range.
CAMPBELL_SPEEDS_SPEC = f"0:{OPERATING_RANGE_RPM[1]:g}:251"


def map_speeds_rpm() -> np.ndarray:
    """The default map grid, rpm (``MAP_SPEED_POINTS`` speeds over ``OPERATING_RANGE_RPM``)."""
    return np.linspace(*OPERATING_RANGE_RPM, MAP_SPEED_POINTS)
