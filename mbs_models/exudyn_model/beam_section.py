"""Section data of the circular thin-walled tube for Exudyn's ``ObjectBeamGeometricallyExact``.

:func:`beam_segment_section` gives the data of one resolved section of the tube
(``desc.tube.segments``, a stepped tube has several); :func:`beam_tube_section` that of the
``[tube]`` values (a uniform tube's only segment).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from physical_description import Description, TubeSegment

__all__ = ["THIN_TUBE_SHEAR_FACTOR", "POISSON_RATIO", "BeamTubeSection", "beam_tube_section", "beam_segment_section"]

#: Shear correction factor of a thin-walled circular tube (Timoshenko: k = 1/2).
THIN_TUBE_SHEAR_FACTOR = 0.5
#: Poisson ratio used for the shear modulus of the beam-element tube (aluminium).
POISSON_RATIO = 0.33


@dataclass(frozen=True)
class BeamTubeSection:
    """Section data of the circular tube for ``ObjectBeamGeometricallyExact``.

    Attributes
    ----------
    ea_n, ga_n, gj_n_m2, ei_y_n_m2, ei_z_n_m2 : stiffnesses (shear with k = 1/2).
    mass_per_length_kg_m : rho A + added mass.
    rotary_inertia_kg_m : rho I (bending) of the tube material (added mass is translational).
    """

    ea_n: float
    ga_n: float
    gj_n_m2: float
    ei_y_n_m2: float
    ei_z_n_m2: float
    mass_per_length_kg_m: float
    rotary_inertia_kg_m: float

    def to_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)


def _section(t: Any) -> BeamTubeSection:
    """Section data from anything with the tube's material and derived section properties."""
    e = t.youngs_modulus_pa
    g = e / (2.0 * (1.0 + POISSON_RATIO))
    a = t.area_m2
    i = t.second_moment_m4
    return BeamTubeSection(
        ea_n=e * a,
        ga_n=THIN_TUBE_SHEAR_FACTOR * g * a,
        gj_n_m2=g * 2.0 * i,
        ei_y_n_m2=t.bending_stiffness_y_n_m2,
        ei_z_n_m2=t.bending_stiffness_z_n_m2,
        mass_per_length_kg_m=t.mass_per_length_kg_m,
        rotary_inertia_kg_m=t.density_kg_m3 * i,
    )


def beam_tube_section(desc: Description) -> BeamTubeSection:
    """Circular thin-walled tube section properties of the ``[tube]`` values (a uniform tube)."""
    return _section(desc.tube)


def beam_segment_section(segment: TubeSegment) -> BeamTubeSection:
    """Section properties of one resolved section of the tube (an entry of ``desc.tube.segments``).

    The same expressions as :func:`beam_tube_section`, so the only segment of a tube without
    sections gives the same numbers.
    """
    return _section(segment)
