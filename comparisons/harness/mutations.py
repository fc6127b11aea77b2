"""Deliberately wrong copies of the linear model: the harness must flag each one.

A validation harness is only worth something if it catches a wrong model. Each builder
here has the signature of :func:`linear_models.rotor.glider_system` and returns the
periodic system with one typical derivation error injected:

``flipped_gyroscopic``     G -> -G (sign lost in the printed equations)
``no_delta_g``             dG(t) left out (only dM(t) kept)
``doubled_delta_j``        dJ counted twice in dM and dG
``damping_from_omega1``    modal damping 2 zeta omega_1 used for every mode (B = 2 zeta omega_1 M)
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from linear_models.fem import StructureMatrices, modes_at_rest, structure_matrices
from linear_models.periodic import PeriodicSystem
from linear_models.rotor import glider_system
from physical_description import Description

__all__ = ["MUTATIONS", "mutated_builder"]


def _base(desc: Description, speed_rpm: float, structure: StructureMatrices | None, **kw):
    s = structure if structure is not None else structure_matrices(desc)
    return s, glider_system(desc, speed_rpm, structure=s, **kw)


def flipped_gyroscopic(desc: Description, speed_rpm: float, *, structure=None, **kw) -> PeriodicSystem:
    s, p = _base(desc, speed_rpm, structure, **kw)
    g = p.damping[0].real - s.damping
    return PeriodicSystem(p.parameter_frequency, dict(p.mass), {0: s.damping - g, 1: p.damping[1]}, dict(p.stiffness))


def no_delta_g(desc: Description, speed_rpm: float, *, structure=None, **kw) -> PeriodicSystem:
    _, p = _base(desc, speed_rpm, structure, **kw)
    return PeriodicSystem(p.parameter_frequency, dict(p.mass), {0: p.damping[0]}, dict(p.stiffness))


def doubled_delta_j(desc: Description, speed_rpm: float, *, structure=None, **kw) -> PeriodicSystem:
    _, p = _base(desc, speed_rpm, structure, **kw)
    return PeriodicSystem(p.parameter_frequency, {0: p.mass[0], 1: 2.0 * p.mass[1]},
                          {0: p.damping[0], 1: 2.0 * p.damping[1]}, dict(p.stiffness))


def damping_from_omega1(desc: Description, speed_rpm: float, *, structure=None, **kw) -> PeriodicSystem:
    s, p = _base(desc, speed_rpm, structure, **kw)
    omega1 = 2.0 * np.pi * float(modes_at_rest(desc).natural_frequencies_hz[0])
    b_wrong = 2.0 * desc.damping.modal_damping_ratio * omega1 * s.mass
    g = p.damping[0].real - s.damping
    return PeriodicSystem(p.parameter_frequency, dict(p.mass), {0: b_wrong + g, 1: p.damping[1]}, dict(p.stiffness))


MUTATIONS: dict[str, Callable[..., PeriodicSystem]] = {
    "flipped_gyroscopic": flipped_gyroscopic,
    "no_delta_g": no_delta_g,
    "doubled_delta_j": doubled_delta_j,
    "damping_from_omega1": damping_from_omega1,
}


def mutated_builder(name: str) -> Callable[..., PeriodicSystem]:
    """The builder for mutation ``name`` (KeyError lists the known ones)."""
    try:
        return MUTATIONS[name]
    except KeyError as exc:
        raise KeyError(f"unknown mutation {name!r}; known: {', '.join(MUTATIONS)}") from exc
