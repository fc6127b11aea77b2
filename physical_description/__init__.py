"""The shared physical description of a tube on sleeves carrying a rigid two-blade rotor.

This small package is the one thing both sides of the validation harness read:
:mod:`linear_models` (the periodic linear model) and :mod:`mbs_models` (the Exudyn
multibody model). It imports neither of them, nor any dynamics: it only parses,
validates and holds numbers.

A description is a frozen dataclass tree, loaded from TOML with every key checked::

    >>> from physical_description import default_description
    >>> d = default_description()
    >>> d.tube.sleeve_positions_m
    (0.0, 1.5, 3.0)
    >>> round(d.rotor.tilt_inertias_kg_m2[0], 3), round(d.rotor.tilt_inertias_kg_m2[1], 3)
    (0.094, 0.226)

Bad input raises :class:`DescriptionError` with one message that names the key and
the value::

    >>> from physical_description import description_from_dict
    >>> description_from_dict({"tube": {"length_m": -1}})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    physical_description.DescriptionError: missing key 'tube.youngs_modulus_pa' ...
"""

from __future__ import annotations

import dataclasses
import json
import math
import numbers
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import tomllib

__all__ = [
    "DescriptionError",
    "TubeSpec",
    "TubeSectionSpec",
    "TubeSegment",
    "SupportSpec",
    "SUPPORT_KINDS",
    "RotorSpec",
    "DampingSpec",
    "RigSpec",
    "Description",
    "default_description",
    "default_toml_text",
    "EXAMPLES",
    "example_toml_text",
    "example_description",
    "description_from_dict",
    "load_description",
    "dumps_description",
]


class DescriptionError(ValueError):
    """A physical description is malformed or non-physical.

    The message names the offending key (dotted, e.g. ``tube.length_m``) and value.
    """

    def __init__(self, message: str, key: str | None = None, value: Any = None):
        super().__init__(message)
        self.key = key
        self.value = value


def _plain(value: Any, annotation: str) -> Any:
    """``value`` as the plain Python type its field is declared as, when it is one in disguise.

    A user's script passes numpy scalars (``np.float64``, ``np.float32``, ``np.int64``) and numpy
    arrays or lists where the fields hold ``float``, ``int`` and tuples; they are stored as
    ``float``, ``int`` and tuples of those, so the description writes itself as plain TOML and
    compares equal to what is read back. Duck-typed (``numbers`` and ``tolist``): this package
    does not import numpy. Anything that is not a number in disguise is left as it is, for the
    validation to refuse with the key and the value (a bool, a string, ``None``).
    """
    if hasattr(value, "tolist") and hasattr(value, "ndim"):  # a numpy array or scalar
        value = value.tolist()
    if annotation.startswith("tuple") and isinstance(value, (list, tuple)):
        if value and all(isinstance(v, _PlainFields) for v in value):  # specs store plain fields themselves
            return tuple(value)
        return tuple(_plain(v, "str" if "str" in annotation else "float") for v in value)
    if isinstance(value, bool) or value is None:
        return value
    if annotation.startswith("float") and isinstance(value, numbers.Real):
        return float(value)
    if annotation == "int" and isinstance(value, numbers.Integral):
        return int(value)
    if annotation == "str" and isinstance(value, str):
        return str(value)
    return value


class _PlainFields:
    """Mixin of the frozen specs: the constructor stores every field as a plain Python type."""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            object.__setattr__(self, f.name, _plain(getattr(self, f.name), str(f.type)))


# Plausibility windows: far wider than any real tube, but they catch values given in
# the wrong unit (GPa for Pa, mm for m, g/cm^3 for kg/m^3). A value outside its window
# is rejected with the expected unit in the message.
_PLAUSIBLE: dict[str, tuple[float, float, str]] = {
    "tube.youngs_modulus_pa": (1.0e6, 1.0e13, "Pa (not GPa or MPa)"),
    "tube.density_kg_m3": (10.0, 3.0e4, "kg/m^3 (not g/cm^3)"),
    "tube.outer_diameter_m": (1.0e-4, 10.0, "m (not mm)"),
    "tube.wall_thickness_m": (1.0e-6, 5.0, "m (not mm)"),
    "tube.length_m": (1.0e-3, 1.0e3, "m (not mm)"),
    "tube.added_mass_kg_per_m": (0.0, 1.0e5, "kg/m"),
    "tube.stiffness_factor_z": (1.0e-3, 1.0e3, "(dimensionless ratio EI_z/EI_y)"),
    "rotor.mass_kg": (0.0, 1.0e5, "kg"),
    "rotor.polar_inertia_kg_m2": (0.0, 1.0e5, "kg m^2 (not kg cm^2)"),
    "rotor.mean_tilt_inertia_kg_m2": (0.0, 1.0e5, "kg m^2 (not kg cm^2)"),
    "rotor.offset_m": (0.0, 1.0e3, "m (not mm)"),
    "damping.modal_damping_ratio": (0.0, 1.0, "(a fraction: 0.02 means 2 %, not 2)"),
}


#: The section properties a ``[[tube.sections]]`` entry may set; each defaults to the ``[tube]`` value.
SECTION_PROPERTIES = ("outer_diameter_m", "wall_thickness_m", "youngs_modulus_pa", "density_kg_m3",
                      "added_mass_kg_per_m", "stiffness_factor_z")


@dataclass(frozen=True)
class TubeSectionSpec(_PlainFields):
    """One section of a stepped tube, from the previous section's end (0 for the first) to ``x_end_m``.

    Attributes
    ----------
    x_end_m : axial position where the section ends, m.
    outer_diameter_m, wall_thickness_m, youngs_modulus_pa, density_kg_m3, added_mass_kg_per_m,
    stiffness_factor_z : the section's own values; None takes the ``[tube]`` value.
    """

    x_end_m: float
    outer_diameter_m: float | None = None
    wall_thickness_m: float | None = None
    youngs_modulus_pa: float | None = None
    density_kg_m3: float | None = None
    added_mass_kg_per_m: float | None = None
    stiffness_factor_z: float | None = None


@dataclass(frozen=True)
class TubeSegment:
    """A resolved section of the tube: its extent and every property (none left to a default).

    The one definition of the section formulas (area, I, mass per length, EI): :class:`TubeSpec`'s
    derived properties are those of its uniform segment, so a tube without sections has one
    segment whose numbers equal the tube's to the bit.
    """

    x_start_m: float
    x_end_m: float
    youngs_modulus_pa: float
    density_kg_m3: float
    outer_diameter_m: float
    wall_thickness_m: float
    added_mass_kg_per_m: float
    stiffness_factor_z: float

    @property
    def length_m(self) -> float:
        """Axial length of the segment, m."""
        return self.x_end_m - self.x_start_m

    @property
    def area_m2(self) -> float:
        """Cross-section area, m^2."""
        ro = 0.5 * self.outer_diameter_m
        ri = ro - self.wall_thickness_m
        return math.pi * (ro**2 - ri**2)

    @property
    def second_moment_m4(self) -> float:
        """Area moment of inertia I (about a diameter), m^4."""
        ro = 0.5 * self.outer_diameter_m
        ri = ro - self.wall_thickness_m
        return math.pi / 4.0 * (ro**4 - ri**4)

    @property
    def mass_per_length_kg_m(self) -> float:
        """Translational mass per length including the added mass, kg/m."""
        return self.density_kg_m3 * self.area_m2 + self.added_mass_kg_per_m

    @property
    def bending_stiffness_y_n_m2(self) -> float:
        """EI_y (vertical plane, displacement along z), N m^2."""
        return self.youngs_modulus_pa * self.second_moment_m4

    @property
    def bending_stiffness_z_n_m2(self) -> float:
        """EI_z (horizontal plane, displacement along y), N m^2."""
        return self.stiffness_factor_z * self.youngs_modulus_pa * self.second_moment_m4


#: Support kinds: ``pinned`` holds both lateral translations, ``clamped`` the translations and
#: both slopes, ``elastic`` holds nothing and adds springs and dashpots to ground instead.
SUPPORT_KINDS = ("pinned", "clamped", "elastic")
#: The keys only an elastic support may give.
ELASTIC_KEYS = ("stiffness_n_m", "rotational_stiffness_n_m_rad", "damping_n_s_m")


@dataclass(frozen=True)
class SupportSpec(_PlainFields):
    """One support of the tube (a ``[[supports]]`` entry).

    Attributes
    ----------
    x_m : axial position, m, in [0, length_m].
    kind : ``"pinned"`` (lateral translations held, slopes free), ``"clamped"`` (translations and
        slopes held) or ``"elastic"`` (springs and dashpots to ground, the same in y and z).
    stiffness_n_m : elastic only: translational spring per direction, N/m.
    rotational_stiffness_n_m_rad : elastic only: rotational spring on each slope, N m/rad.
    damping_n_s_m : elastic only: translational dashpot per direction, N s/m.
    """

    x_m: float
    kind: str
    stiffness_n_m: float = 0.0
    rotational_stiffness_n_m_rad: float = 0.0
    damping_n_s_m: float = 0.0

    @property
    def is_elastic(self) -> bool:
        """True for an elastic support (springs and dashpots to ground; nothing held)."""
        return self.kind == "elastic"

    @property
    def holds_translation(self) -> bool:
        """True for a pinned or clamped support (the lateral displacements are removed there)."""
        return self.kind in ("pinned", "clamped")

    @property
    def holds_slope(self) -> bool:
        """True for a clamped support (the slopes are removed there too)."""
        return self.kind == "clamped"

    def to_dict(self) -> dict[str, Any]:
        """The TOML table: the elastic keys only for an elastic support."""
        out: dict[str, Any] = {"x_m": self.x_m, "kind": self.kind}
        if self.is_elastic:
            out.update({k: getattr(self, k) for k in ELASTIC_KEYS})
        return out


@dataclass(frozen=True)
class TubeSpec(_PlainFields):
    """Thin-walled circular tube held laterally in sleeves, rotor at its free end.

    Attributes
    ----------
    youngs_modulus_pa : Young's modulus E, Pa.
    density_kg_m3 : material density, kg/m^3.
    outer_diameter_m : outer diameter, m.
    wall_thickness_m : wall thickness, m (less than the outer radius).
    added_mass_kg_per_m : translational mass per length carried inside (shaft, bearings), kg/m.
    sleeve_positions_m : axial positions of the sleeves, m, strictly increasing, in [0, length).
        Lateral translations are fixed there, rotations free.
    length_m : tube length, m; the rotor sits at x = length_m.
    elements_per_span : Euler-Bernoulli elements between neighbouring nodes of interest.
    stiffness_factor_z : EI_z / EI_y. EI_z (bending about z) governs the horizontal
        plane (displacement along y); EI_y governs the vertical plane (along z).
    sections : optional :class:`TubeSectionSpec` entries, in order, that together cover
        [0, length_m] exactly; the values above are the defaults of every section. Empty: one
        uniform tube. The derived properties below (area, EI, ...) are those of the ``[tube]``
        values; a model of a stepped tube reads :attr:`segments`.
    """

    youngs_modulus_pa: float
    density_kg_m3: float
    outer_diameter_m: float
    wall_thickness_m: float
    added_mass_kg_per_m: float
    sleeve_positions_m: tuple[float, ...]
    length_m: float
    elements_per_span: int = 1
    stiffness_factor_z: float = 1.0
    sections: tuple[TubeSectionSpec, ...] = ()

    def _uniform_segment(self) -> TubeSegment:
        """The whole tube as one segment of the ``[tube]`` values (its section formulas are TubeSpec's)."""
        return TubeSegment(x_start_m=0.0, x_end_m=self.length_m, **{k: getattr(self, k) for k in SECTION_PROPERTIES})

    @property
    def segments(self) -> tuple[TubeSegment, ...]:
        """The resolved sections (one covering the tube when there are none), from x = 0 to length_m."""
        base = {k: getattr(self, k) for k in SECTION_PROPERTIES}
        if not self.sections:
            return (self._uniform_segment(),)
        out, x0 = [], 0.0
        for sec in self.sections:
            props = {k: (base[k] if getattr(sec, k) is None else getattr(sec, k)) for k in SECTION_PROPERTIES}
            out.append(TubeSegment(x_start_m=x0, x_end_m=sec.x_end_m, **props))
            x0 = sec.x_end_m
        return tuple(out)

    @property
    def area_m2(self) -> float:
        """Cross-section area of the ``[tube]`` values, m^2."""
        return self._uniform_segment().area_m2

    @property
    def second_moment_m4(self) -> float:
        """Area moment of inertia I (about a diameter) of the ``[tube]`` values, m^4."""
        return self._uniform_segment().second_moment_m4

    @property
    def mass_per_length_kg_m(self) -> float:
        """Translational mass per length including the added mass, of the ``[tube]`` values, kg/m."""
        return self._uniform_segment().mass_per_length_kg_m

    @property
    def bending_stiffness_y_n_m2(self) -> float:
        """EI_y (vertical plane, displacement along z) of the ``[tube]`` values, N m^2."""
        return self._uniform_segment().bending_stiffness_y_n_m2

    @property
    def bending_stiffness_z_n_m2(self) -> float:
        """EI_z (horizontal plane, displacement along y) of the ``[tube]`` values, N m^2."""
        return self._uniform_segment().bending_stiffness_z_n_m2

    @property
    def span_ends_m(self) -> tuple[float, ...]:
        """Sorted axial positions of the tube ends and sleeves, m (the older callers' view).

        It ignores sections and ``[[supports]]``: a model reads
        :attr:`Description.span_ends_m`, which equals this for a tube without either.
        """
        pts = sorted(set((0.0, *self.sleeve_positions_m, self.length_m)))
        return tuple(pts)


@dataclass(frozen=True)
class RotorSpec(_PlainFields):
    """Rigid two-blade rotor lumped at the tube's free end.

    Attributes
    ----------
    mass_kg : rotor mass, kg (on the tip translations).
    polar_inertia_kg_m2 : J_e, about the spin axis, kg m^2.
    mean_tilt_inertia_kg_m2 : J_m = (J1 + J2) / 2, kg m^2.
    inertia_asymmetry_kg_m2 : dJ = (J2 - J1) / 2, kg m^2 (0 for a disc).
    offset_m : distance of the rotor's centre beyond the tube's free end along x, m (>= 0),
        on a rigid massless hub: the centre moves with the tip displacement plus offset_m
        times the tip slope (docs/structures.md).
    """

    mass_kg: float
    polar_inertia_kg_m2: float
    mean_tilt_inertia_kg_m2: float
    inertia_asymmetry_kg_m2: float
    offset_m: float = 0.0

    @property
    def tilt_inertias_kg_m2(self) -> tuple[float, float]:
        """Principal tilt inertias (J1, J2) = (J_m - dJ, J_m + dJ), kg m^2."""
        jm, dj = self.mean_tilt_inertia_kg_m2, self.inertia_asymmetry_kg_m2
        return (jm - dj, jm + dj)


@dataclass(frozen=True)
class DampingSpec(_PlainFields):
    """Modal damping of the non-rotating structure (rotor locked, dJ = 0).

    Attributes
    ----------
    modal_damping_ratio : zeta, the same for every mode, each mode at its own
        natural frequency (paper Eq. (1)).
    """

    modal_damping_ratio: float


#: ISO 21940-11 balance quality grade G 6.3 (e_per * Omega <= 6.3 mm/s: fans, general machinery,
#: the grade usually asked of propellers) at the top speed 2500 rpm and the 2.8 kg rotor:
#: e_per = 6.3e-3 / (2500 * 2 pi / 60) = 2.406e-5 m, U = m e_per = 6.74e-5 kg m (67 g mm).
DEFAULT_UNBALANCE_KG_M = 6.7e-5


@dataclass(frozen=True)
class RigSpec(_PlainFields):
    """The test rig of the paper's experiments (Sec. 2.2 tap test, Sec. 2.3 run-up).

    Optional table ``[rig]``; every key has a default that works for the embedded glider.

    Attributes
    ----------
    sensor_names : names of the accelerometer stations (unique, non-empty).
    sensor_positions_m : their axial positions x along the tube, m, in [0, length_m] and
        not at a sleeve (the lateral displacement is held there, a sensor would read 0).
        Default: ``rotor_end`` at x = length_m (the paper's "very end close to the
        propeller") and ``overhang`` at 3.4 m, the middle of the 3.0-3.8 m overhang (the
        paper's second station, "the end of the vertical tail", has no published position;
        mid-overhang keeps it off the sleeve and with a first-mode amplitude of ~40 % of the tip).
        Without ``sensor_positions_m`` in the table the defaults are taken from the tube at load
        time (x = length_m, overhang midpoint if 3.4 m is not on the overhang); they are then
        fixed values: ``Description.with_tube(length_m=...)`` keeps them.
    sample_rate_hz : test-lab sampling rate, Hz.
    unbalance_kg_m : static unbalance U = m e of the rotor, kg m. Default
        :data:`DEFAULT_UNBALANCE_KG_M` (ISO 21940 G 6.3 at 2500 rpm for the 2.8 kg rotor).
    noise_ratio : measurement noise, standard deviation relative to the RMS of each
        clean channel (0 = no noise).
    blade_angle_deg : blade angle at rest for the tap test, deg (0 = blades along horizontal y).
    hammer_pulse_s : duration of the half-sine hammer pulse, s.
    """

    sensor_names: tuple[str, ...] = ("rotor_end", "overhang")
    sensor_positions_m: tuple[float, ...] | None = None
    sample_rate_hz: float = 2048.0
    unbalance_kg_m: float = DEFAULT_UNBALANCE_KG_M
    noise_ratio: float = 0.01
    blade_angle_deg: float = 0.0
    hammer_pulse_s: float = 1.0e-3

    @property
    def sensors(self) -> tuple[dict[str, Any], ...]:
        """``({"name", "x_m"}, ...)`` in the order used by every nested sensor array."""
        return tuple({"name": n, "x_m": float(x)} for n, x in zip(self.sensor_names, self.sensor_positions_m or ()))


#: Default second station on the overhang, m (see :class:`RigSpec`).
DEFAULT_OVERHANG_SENSOR_M = 3.4


def _rig_defaults(rig: RigSpec, d: "Description") -> RigSpec:
    """Fill default sensor positions (rotor end = length_m, overhang station) when not given."""
    if rig.sensor_positions_m is not None:
        return rig
    if rig.sensor_names != RigSpec.sensor_names:
        raise DescriptionError(
            f"rig.sensor_names = {list(rig.sensor_names)!r}: give rig.sensor_positions_m too "
            "(defaults exist only for the default names)", "rig.sensor_positions_m", None)
    tube = d.tube
    # the overhang begins at the outermost support short of the tip (an elastic one may sit at the tip)
    last = max((s.x_m for s in d.support_list if s.x_m < tube.length_m), default=0.0)
    over = DEFAULT_OVERHANG_SENSOR_M
    if not last < over < tube.length_m:
        over = 0.5 * (last + tube.length_m)
    return dataclasses.replace(rig, sensor_positions_m=(tube.length_m, over))


@dataclass(frozen=True)
class Description:
    """The whole physical description: tube, rotor, damping, the test rig (optional) and supports.

    ``supports`` holds the ``[[supports]]`` entries as given (empty: the tube rests on the pinned
    sleeves of ``tube.sleeve_positions_m``); :attr:`support_list` is what a model reads.
    """

    tube: TubeSpec
    rotor: RotorSpec
    damping: DampingSpec
    rig: RigSpec = RigSpec()
    supports: tuple[SupportSpec, ...] = ()

    def __post_init__(self) -> None:
        if isinstance(self.supports, list):
            object.__setattr__(self, "supports", tuple(self.supports))

    @property
    def support_list(self) -> tuple[SupportSpec, ...]:
        """The effective supports sorted by x: ``[[supports]]`` if given, else one pinned per sleeve."""
        if self.supports:
            return tuple(sorted(self.supports, key=lambda s: s.x_m))
        return tuple(SupportSpec(x_m=x, kind="pinned") for x in self.tube.sleeve_positions_m)

    @property
    def has_elastic_supports(self) -> bool:
        """True when a support is elastic (springs and dashpots to ground)."""
        return any(s.is_elastic for s in self.support_list)

    @property
    def held_positions_m(self) -> tuple[float, ...]:
        """Positions where the lateral displacement is held (pinned and clamped supports), m."""
        return tuple(s.x_m for s in self.support_list if s.holds_translation)

    @property
    def span_ends_m(self) -> tuple[float, ...]:
        """Sorted unique positions that bound spans: 0, section ends, supports, length_m, m.

        ``tube.elements_per_span`` elements are put between neighbouring positions. Equals
        ``tube.span_ends_m`` for a description without sections and ``[[supports]]``.
        """
        t = self.tube
        pts = sorted(set((0.0, *(sec.x_end_m for sec in t.sections), *(s.x_m for s in self.support_list),
                          t.length_m)))
        return tuple(pts)

    def with_damping_ratio(self, zeta: float) -> "Description":
        """Return a copy with another modal damping ratio (validated)."""
        d = dataclasses.replace(self, damping=DampingSpec(float(zeta)))
        return _validated(d)

    def with_asymmetry_factor(self, factor: float) -> "Description":
        """Return a copy with dJ scaled by ``factor`` (the paper's f_dJ), J_m kept."""
        r = dataclasses.replace(
            self.rotor, inertia_asymmetry_kg_m2=self.rotor.inertia_asymmetry_kg_m2 * float(factor)
        )
        return _validated(dataclasses.replace(self, rotor=r))

    def with_tube(self, **changes: Any) -> "Description":
        """Return a copy with tube fields changed (validated)."""
        return _validated(dataclasses.replace(self, tube=dataclasses.replace(self.tube, **changes)))

    def with_rotor(self, **changes: Any) -> "Description":
        """Return a copy with rotor fields changed (validated)."""
        return _validated(dataclasses.replace(self, rotor=dataclasses.replace(self.rotor, **changes)))

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict with the TOML key names (tuples become lists).

        The keys of the generalised structures are written only when they say something:
        ``tube.sections`` when the tube has sections (each without the keys left to the tube's
        values), ``supports`` (a list of tables, after ``tube``) when given, ``tube.sleeve_positions_m``
        unless it is empty (it then comes with ``supports``), ``rotor.offset_m`` when not 0. A
        description of one uniform tube on sleeves therefore writes exactly the keys it always did.
        """
        out: dict[str, Any] = {}
        for section in ("tube", "rotor", "damping", "rig"):
            obj = getattr(self, section)
            out[section] = {
                f.name: (list(v) if isinstance(v, tuple) else v)
                for f in dataclasses.fields(obj)
                for v in [getattr(obj, f.name)]
            }
        tube = out["tube"]
        if self.tube.sections:
            tube["sections"] = [{f.name: getattr(sec, f.name) for f in dataclasses.fields(sec)
                                 if getattr(sec, f.name) is not None} for sec in self.tube.sections]
        else:
            del tube["sections"]
        if not self.tube.sleeve_positions_m:
            del tube["sleeve_positions_m"]
        if self.rotor.offset_m == 0.0:
            del out["rotor"]["offset_m"]
        if self.supports:
            out = {"tube": out["tube"], "supports": [s.to_dict() for s in self.supports],
                   **{k: v for k, v in out.items() if k != "tube"}}
        return out


_SECTIONS: dict[str, type] = {"tube": TubeSpec, "rotor": RotorSpec, "damping": DampingSpec, "rig": RigSpec}
#: Sections that may be absent (every key has a default).
_OPTIONAL_SECTIONS = ("rig",)


def _fmt(value: Any) -> str:
    return repr(value)


def _number(key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        hint = ""
        if isinstance(value, str):
            hint = " (give a bare number in the unit named by the key, e.g. 0.08 for 80 mm)"
        raise DescriptionError(
            f"{key} = {_fmt(value)}: expected a number{hint}", key, value
        )
    v = float(value)
    if not math.isfinite(v):
        raise DescriptionError(f"{key} = {_fmt(value)}: must be finite", key, value)
    return v


def _check_window(key: str, v: float, *, strictly_positive: bool, window: str | None = None) -> None:
    """Refuse ``v`` outside the plausible window of ``window`` (default: ``key`` itself), naming ``key``."""
    lo, hi, unit = _PLAUSIBLE[window or key]
    if strictly_positive and v <= 0.0:
        raise DescriptionError(f"{key} = {v!r}: must be > 0 (unit: {unit})", key, v)
    if v < 0.0:
        raise DescriptionError(f"{key} = {v!r}: must be >= 0 (unit: {unit})", key, v)
    if (strictly_positive and v < lo) or v > hi:
        raise DescriptionError(
            f"{key} = {v!r}: outside the plausible range [{lo:g}, {hi:g}]; expected unit {unit}",
            key,
            v,
        )


#: The tube's (and a section's) values that must be > 0; the added mass may be 0.
_STRICTLY_POSITIVE_TUBE = frozenset({"youngs_modulus_pa", "density_kg_m3", "outer_diameter_m", "wall_thickness_m",
                                     "length_m", "stiffness_factor_z"})


def _validated(d: Description) -> Description:
    """Check physical consistency of an assembled description; return it unchanged."""
    t, r, dmp = d.tube, d.rotor, d.damping
    for name in ("youngs_modulus_pa", "density_kg_m3", "outer_diameter_m", "wall_thickness_m",
                 "added_mass_kg_per_m", "length_m", "stiffness_factor_z"):
        key = f"tube.{name}"
        _check_window(key, _number(key, getattr(t, name)), strictly_positive=name in _STRICTLY_POSITIVE_TUBE)
    if t.wall_thickness_m > 0.5 * t.outer_diameter_m:
        raise DescriptionError(
            f"tube.wall_thickness_m = {t.wall_thickness_m!r}: thicker than the outer radius "
            f"{0.5 * t.outer_diameter_m!r} m",
            "tube.wall_thickness_m",
            t.wall_thickness_m,
        )
    if isinstance(t.elements_per_span, bool) or not isinstance(t.elements_per_span, int):
        raise DescriptionError(
            f"tube.elements_per_span = {t.elements_per_span!r}: expected a whole number",
            "tube.elements_per_span", t.elements_per_span,
        )
    if not 1 <= t.elements_per_span <= 200:
        raise DescriptionError(
            f"tube.elements_per_span = {t.elements_per_span!r}: must be in 1..200",
            "tube.elements_per_span", t.elements_per_span,
        )
    _validate_sections(t)
    sp = t.sleeve_positions_m
    if not isinstance(d.supports, tuple):
        raise DescriptionError(f"supports = {d.supports!r}: expected a list of [[supports]] tables", "supports",
                               d.supports)
    if d.supports:
        if sp:
            raise DescriptionError(
                f"tube.sleeve_positions_m = {list(sp) if isinstance(sp, tuple) else sp!r}: give either "
                "tube.sleeve_positions_m (pinned sleeves) or [[supports]], not both",
                "tube.sleeve_positions_m", sp)
        _validate_supports(d.supports, t)
    elif not isinstance(sp, tuple) or len(sp) < 2:
        raise DescriptionError(
            f"tube.sleeve_positions_m = {list(sp) if isinstance(sp, tuple) else sp!r}: "
            "need at least two sleeves (fewer leave a rigid-body mode)",
            "tube.sleeve_positions_m", sp,
        )
    for i, s in enumerate(sp):
        _number(f"tube.sleeve_positions_m[{i}]", s)
        if s < 0.0 or s >= t.length_m:
            raise DescriptionError(
                f"tube.sleeve_positions_m[{i}] = {s!r}: outside the tube [0, length_m = {t.length_m!r})"
                " (the rotor end must be free)",
                f"tube.sleeve_positions_m[{i}]", s,
            )
    if any(b <= a for a, b in zip(sp, sp[1:])):
        raise DescriptionError(
            f"tube.sleeve_positions_m = {list(sp)!r}: must be strictly increasing",
            "tube.sleeve_positions_m", list(sp),
        )
    _validate_span_lengths(d)
    for name in ("mass_kg", "polar_inertia_kg_m2", "mean_tilt_inertia_kg_m2", "offset_m"):
        key = f"rotor.{name}"
        _check_window(key, _number(key, getattr(r, name)), strictly_positive=name not in ("mass_kg", "offset_m"))
    dj = _number("rotor.inertia_asymmetry_kg_m2", r.inertia_asymmetry_kg_m2)
    j1, j2 = r.tilt_inertias_kg_m2
    if min(j1, j2) <= 0.0:
        raise DescriptionError(
            f"rotor.inertia_asymmetry_kg_m2 = {dj!r}: with mean_tilt_inertia_kg_m2 = "
            f"{r.mean_tilt_inertia_kg_m2!r} a principal tilt inertia J_m - |dJ| = {min(j1, j2)!r} <= 0, "
            "so M + dM(t) is indefinite at some rotor angle",
            "rotor.inertia_asymmetry_kg_m2", dj,
        )
    je = r.polar_inertia_kg_m2
    # Principal moments of any rigid body obey the triangle inequalities.
    tol = 1e-12 * (je + j1 + j2)
    if je > j1 + j2 + tol or j1 > je + j2 + tol or j2 > je + j1 + tol:
        raise DescriptionError(
            f"rotor.polar_inertia_kg_m2 = {je!r}: principal inertias (J_e, J1, J2) = "
            f"({je!r}, {j1!r}, {j2!r}) violate the rigid-body triangle inequality",
            "rotor.polar_inertia_kg_m2", je,
        )
    key = "damping.modal_damping_ratio"
    z = _number(key, dmp.modal_damping_ratio)
    if not 0.0 <= z < 1.0:
        raise DescriptionError(
            f"{key} = {z!r}: must be in [0, 1) (a fraction: 0.02 means 2 %)", key, z
        )
    rig = _rig_defaults(d.rig, d)
    _validate_rig(rig, d)
    return d if rig is d.rig else dataclasses.replace(d, rig=rig)


def _validate_sections(t: TubeSpec) -> None:
    """Check ``tube.sections``: in order, inside the tube, covering it exactly, every value plausible."""
    secs = t.sections
    if not isinstance(secs, tuple):
        raise DescriptionError(f"tube.sections = {secs!r}: expected a list of [[tube.sections]] tables",
                               "tube.sections", secs)
    prev = 0.0
    for i, sec in enumerate(secs):
        if not isinstance(sec, TubeSectionSpec):
            raise DescriptionError(f"tube.sections[{i}] = {sec!r}: expected a table with x_end_m",
                                   f"tube.sections[{i}]", sec)
        key = f"tube.sections[{i}].x_end_m"
        x = _number(key, sec.x_end_m)
        if not x > prev:
            where = "0 (the tube's root)" if i == 0 else f"tube.sections[{i - 1}].x_end_m = {prev!r}"
            raise DescriptionError(f"{key} = {x!r}: must be greater than {where}", key, x)
        if x > t.length_m:
            raise DescriptionError(f"{key} = {x!r}: beyond the tube's end tube.length_m = {t.length_m!r}", key, x)
        prev = x
        for name in SECTION_PROPERTIES:
            v = getattr(sec, name)
            if v is not None:
                k = f"tube.sections[{i}].{name}"
                _check_window(k, _number(k, v), strictly_positive=name in _STRICTLY_POSITIVE_TUBE,
                              window=f"tube.{name}")
    if secs and secs[-1].x_end_m != t.length_m:
        key = f"tube.sections[{len(secs) - 1}].x_end_m"
        raise DescriptionError(
            f"{key} = {secs[-1].x_end_m!r}: the sections must cover the tube exactly, the last one ending at "
            f"tube.length_m = {t.length_m!r}", key, secs[-1].x_end_m)
    for i, (sec, seg) in enumerate(zip(secs, t.segments)):
        if seg.wall_thickness_m > 0.5 * seg.outer_diameter_m:
            name = "wall_thickness_m" if sec.wall_thickness_m is not None else "outer_diameter_m"
            k = f"tube.sections[{i}].{name}"
            raise DescriptionError(
                f"{k} = {getattr(seg, name)!r}: the section's wall {seg.wall_thickness_m!r} m is thicker than its "
                f"outer radius {0.5 * seg.outer_diameter_m!r} m", k, getattr(seg, name))


#: Shortest span between neighbouring span ends (root, section ends, supports or sleeves, tip), as a
#: fraction of tube.length_m. An element's stiffness grows as EI / l^3: a span of 1e-4 L is 1e12
#: times stiffer than one element over the whole tube, which leaves K about 4 of a double's 16
#: digits for the beam (a 1e-10 m span leaves none: its eigenvalues come out at 1e8 rad/s and more).
#: Points at exactly the same x are one node and allowed.
MIN_SPAN_FRACTION = 1.0e-4


def _validate_span_lengths(d: "Description") -> None:
    """Refuse neighbouring span ends closer than :data:`MIN_SPAN_FRACTION` times the length, naming the
    later point's key (the earlier one's when the later is the tube's end, which stays where it is)."""
    t = d.tube
    points = [(0.0, "the tube's root x")]
    points += [(sec.x_end_m, f"tube.sections[{i}].x_end_m") for i, sec in enumerate(t.sections)]
    points += [(sp.x_m, f"supports[{i}].x_m") for i, sp in enumerate(d.supports)]
    points += [(x, f"tube.sleeve_positions_m[{i}]") for i, x in enumerate(t.sleeve_positions_m)]
    points.append((t.length_m, "tube.length_m"))
    points.sort(key=lambda p: p[0])
    shortest = MIN_SPAN_FRACTION * t.length_m
    for (xa, ka), (xb, kb) in zip(points, points[1:]):
        if 0.0 < xb - xa < shortest:
            at_end = xb == t.length_m  # the later point is the tube's end (the last section's end with it)
            (x, key), (x_other, other) = ((xa, ka), (xb, "tube.length_m")) if at_end else ((xb, kb), (xa, ka))
            raise DescriptionError(
                f"{key} = {x!r}: {xb - xa:.3g} m from {other} = {x_other!r}; spans shorter than {shortest:.3g} m "
                f"({MIN_SPAN_FRACTION:g} of tube.length_m) make K ill-conditioned (put the two at the same x, "
                "or further apart)", key, x)


#: Largest spring a support may have, N/m and N m/rad: 1e10 times the glider's bending stiffness
#: scale EI/L^3 ~ 1e4 N/m, so a support meant rigid is expressible (1e12 is used as "rigid" in the
#: tests) while K stays far from losing every digit of the beam to rounding (cond(K) < 1e16).
MAX_SUPPORT_STIFFNESS = 1.0e14
#: Largest support dashpot, N s/m (a 1 kg mass on it would have a decay rate of 1e9 1/s).
MAX_SUPPORT_DAMPING_N_S_M = 1.0e9


#: A support spring holds its coordinate only above this fraction of the tube's bending scale (EI/L^3
#: for a translation, EI/L for a slope, the softest section's EI): below it, its eigenvalue is buried in
#: the bending matrix's round-off (~1e-16 of its largest entries, which exceed EI/L^3 by the mesh's
#: (L/l)^3), so the "held" mode is a rigid-body mode in all but name (1e-300 N/m was accepted).
SPRING_FLOOR_FRACTION = 1.0e-12


def _validate_supports(supports: tuple, t: TubeSpec) -> None:
    """Check ``[[supports]]``: positions on the tube and distinct, known kinds, springs only where
    elastic, none negative, and no rigid-body mode left (per plane: the translation held at two
    positions, or the translation and the slope)."""
    seen: dict[float, int] = {}
    translation_at: list[float] = []
    slope_held = False
    ei = min(min(g.bending_stiffness_y_n_m2, g.bending_stiffness_z_n_m2) for g in t.segments)
    k_floor = SPRING_FLOOR_FRACTION * ei / t.length_m**3  # the tube's bending scales, N/m and N m/rad
    r_floor = SPRING_FLOOR_FRACTION * ei / t.length_m
    for i, sp in enumerate(supports):
        if not isinstance(sp, SupportSpec):
            raise DescriptionError(f"supports[{i}] = {sp!r}: expected a table with x_m and kind", f"supports[{i}]", sp)
        key = f"supports[{i}].x_m"
        x = _number(key, sp.x_m)
        if not 0.0 <= x <= t.length_m:
            raise DescriptionError(f"{key} = {x!r}: outside the tube [0, {t.length_m!r}]", key, x)
        if x in seen:
            raise DescriptionError(f"{key} = {x!r}: the same position as supports[{seen[x]}]", key, x)
        seen[x] = i
        kind_key = f"supports[{i}].kind"
        if not isinstance(sp.kind, str) or sp.kind not in SUPPORT_KINDS:
            raise DescriptionError(f"{kind_key} = {sp.kind!r}: unknown kind; known: {', '.join(SUPPORT_KINDS)}",
                                   kind_key, sp.kind)
        if sp.holds_translation and x >= t.length_m:  # the rotor's tip displacements must stay free DOFs
            raise DescriptionError(
                f"{key} = {x!r}: a {sp.kind} support at the rotor end, which must be free (use kind = "
                "'elastic' for a spring there)", key, x)
        for name in ELASTIC_KEYS:
            key = f"supports[{i}].{name}"
            v = _number(key, getattr(sp, name))
            if not sp.is_elastic and v != 0.0:
                raise DescriptionError(
                    f"{key} = {v!r}: only an elastic support has springs and dashpots (this one is "
                    f"kind = {sp.kind!r})", key, v)
            if v < 0.0:
                raise DescriptionError(f"{key} = {v!r}: must be >= 0", key, v)
            top = MAX_SUPPORT_DAMPING_N_S_M if name == "damping_n_s_m" else MAX_SUPPORT_STIFFNESS
            if v > top:
                raise DescriptionError(f"{key} = {v!r}: above {top:g} (a rigid support is kind = 'pinned' "
                                       "or 'clamped')", key, v)
        if sp.holds_translation or sp.stiffness_n_m > k_floor:
            translation_at.append(x)
        if sp.holds_slope or sp.rotational_stiffness_n_m_rad > r_floor:
            slope_held = True
    if not translation_at:
        raise DescriptionError(
            "[[supports]]: no support holds the lateral translation (pinned, clamped, or elastic with "
            f"stiffness_n_m > {k_floor:.3g} N/m, {SPRING_FLOOR_FRACTION:g} EI/L^3; a softer spring is a rigid-body "
            "mode to round-off): the tube has a rigid-body translation mode", "supports", None)
    if len(translation_at) == 1 and not slope_held:
        raise DescriptionError(
            f"[[supports]]: only the translation at x = {translation_at[0]!r} m is held and no slope: the tube has "
            "a rigid-body rotation mode about that point (add a second support, or make one clamped or elastic "
            f"with rotational_stiffness_n_m_rad > {r_floor:.3g} N m/rad, {SPRING_FLOOR_FRACTION:g} EI/L)",
            "supports", None)


# A sensor closer than this to a sleeve (m) counts as "at the sleeve": its lateral
# displacement is held there, so it would read zero.
_SLEEVE_CLEARANCE_M = 1.0e-6


def _validate_rig(rig: RigSpec, d: "Description") -> None:
    """Check the [rig] table against the tube; raise :class:`DescriptionError` naming the key."""
    t = d.tube
    names, xs = rig.sensor_names, rig.sensor_positions_m
    if not isinstance(names, tuple) or not names:
        raise DescriptionError(f"rig.sensor_names = {names!r}: need at least one sensor", "rig.sensor_names", names)
    for i, n in enumerate(names):
        if not isinstance(n, str) or not n.strip():
            raise DescriptionError(f"rig.sensor_names[{i}] = {n!r}: expected a non-empty string",
                                   f"rig.sensor_names[{i}]", n)
    if len(set(names)) != len(names):
        raise DescriptionError(f"rig.sensor_names = {list(names)!r}: names must be unique", "rig.sensor_names",
                               list(names))
    if not isinstance(xs, tuple) or len(xs) != len(names):
        raise DescriptionError(
            f"rig.sensor_positions_m = {list(xs) if isinstance(xs, tuple) else xs!r}: need one position per "
            f"name in rig.sensor_names ({len(names)})", "rig.sensor_positions_m", xs)
    for i, x in enumerate(xs):
        key = f"rig.sensor_positions_m[{i}]"
        x = _number(key, x)
        if not 0.0 <= x <= t.length_m:
            raise DescriptionError(f"{key} = {x!r}: outside the tube [0, length_m = {t.length_m!r}] m", key, x)
        if x in xs[:i]:
            raise DescriptionError(f"{key} = {x!r}: the same position as rig.sensor_positions_m[{xs.index(x)}] "
                                   "(two channels would read one point)", key, x)
        near = [s for s in d.held_positions_m if abs(x - s) <= _SLEEVE_CLEARANCE_M]
        if near:
            where = "sleeve" if not d.supports else "support"
            raise DescriptionError(
                f"{key} = {x!r}: at the {where} at {near[0]!r} m, where the lateral displacement is held "
                "(the sensor would read zero)", key, x)
    fs = _number("rig.sample_rate_hz", rig.sample_rate_hz)
    if not 1.0 <= fs <= 1.0e7:
        raise DescriptionError(f"rig.sample_rate_hz = {fs!r}: must be in [1, 1e7] Hz", "rig.sample_rate_hz", fs)
    for name in ("unbalance_kg_m", "noise_ratio"):
        key = f"rig.{name}"
        v = _number(key, getattr(rig, name))
        if v < 0.0:
            raise DescriptionError(f"{key} = {v!r}: must be >= 0", key, v)
    if rig.unbalance_kg_m > 1.0:
        raise DescriptionError(f"rig.unbalance_kg_m = {rig.unbalance_kg_m!r}: implausibly large; expected unit "
                               "kg m (not g mm: 67 g mm = 6.7e-5 kg m)", "rig.unbalance_kg_m", rig.unbalance_kg_m)
    _number("rig.blade_angle_deg", rig.blade_angle_deg)
    tp = _number("rig.hammer_pulse_s", rig.hammer_pulse_s)
    if not 0.0 < tp <= 1.0:
        raise DescriptionError(f"rig.hammer_pulse_s = {tp!r}: must be in (0, 1] s (not ms)", "rig.hammer_pulse_s", tp)
    if tp * fs < 2.0:
        raise DescriptionError(
            f"rig.hammer_pulse_s = {tp!r}: shorter than two samples at rig.sample_rate_hz = {fs!r} "
            "(the pulse would not be resolved)", "rig.hammer_pulse_s", tp)


def description_from_dict(data: Mapping[str, Any], source: str = "<dict>") -> Description:
    """Build and validate a :class:`Description` from nested mappings (parsed TOML).

    Every key is required except ``tube.elements_per_span``, ``tube.stiffness_factor_z``,
    ``rotor.offset_m``, the whole optional ``[rig]`` table (see :class:`RigSpec`), the optional
    arrays of tables ``[[tube.sections]]`` and ``[[supports]]`` (:class:`TubeSectionSpec`,
    :class:`SupportSpec`), and ``tube.sleeve_positions_m`` when ``[[supports]]`` is given
    (giving both is an error); unknown sections or keys are errors.
    """
    if not isinstance(data, Mapping):
        raise DescriptionError(f"{source}: expected a table of sections, got {type(data).__name__}")
    for sec in data:
        if sec not in _SECTIONS and sec != "supports":
            raise DescriptionError(
                f"unknown section [{sec}] in {source}; known: {', '.join(_SECTIONS)}, [[supports]]", sec, None
            )
    supports = _tables_from_list(data, "supports", "supports", SupportSpec, source) if "supports" in data else ()
    parts: dict[str, Any] = {}
    for sec, cls in _SECTIONS.items():
        table = data.get(sec)
        fields = {f.name: f for f in dataclasses.fields(cls)}
        if table is None and sec in _OPTIONAL_SECTIONS:
            table = {}
        if sec == "tube" and isinstance(table, Mapping) and supports and "sleeve_positions_m" not in table:
            table = {**table, "sleeve_positions_m": []}  # the supports replace the sleeves
        if table is None:
            first = next(iter(fields))
            raise DescriptionError(f"missing key '{sec}.{first}' (section [{sec}] absent) in {source}",
                                   f"{sec}.{first}", None)
        if not isinstance(table, Mapping):
            raise DescriptionError(f"[{sec}] in {source} must be a table, got {table!r}", sec, table)
        for key in table:
            if key not in fields:
                raise DescriptionError(
                    f"unknown key '{sec}.{key}' = {table[key]!r} in {source}; known keys: "
                    f"{', '.join(fields)}",
                    f"{sec}.{key}", table[key],
                )
        kwargs: dict[str, Any] = {}
        for name, f in fields.items():
            dotted = f"{sec}.{name}"
            if name not in table:
                if f.default is not dataclasses.MISSING:
                    kwargs[name] = f.default
                    continue
                hint = " (give it, or at least one [[supports]] table)" if dotted == "tube.sleeve_positions_m" else ""
                raise DescriptionError(f"missing key '{dotted}' in {source}{hint}", dotted, None)
            v = table[name]
            if hasattr(v, "tolist") and hasattr(v, "ndim"):  # a numpy array or scalar from a script
                v = v.tolist()
            if name == "sensor_names":
                if not isinstance(v, (list, tuple)) or not all(isinstance(x, str) for x in v):
                    raise DescriptionError(f"{dotted} = {v!r}: expected a list of strings", dotted, v)
                kwargs[name] = tuple(v)
            elif name in ("sleeve_positions_m", "sensor_positions_m"):
                if not isinstance(v, (list, tuple)):
                    raise DescriptionError(f"{dotted} = {v!r}: expected a list of numbers in m", dotted, v)
                kwargs[name] = tuple(_number(f"{dotted}[{i}]", s) for i, s in enumerate(v))
            elif name == "sections":
                kwargs[name] = _tables_from_list(table, name, dotted, TubeSectionSpec, source)
            elif name == "elements_per_span":
                if isinstance(v, bool) or not isinstance(v, int):
                    raise DescriptionError(f"{dotted} = {v!r}: expected a whole number", dotted, v)
                kwargs[name] = v
            else:
                kwargs[name] = _number(dotted, v)
        parts[sec] = cls(**kwargs)
    return _validated(Description(**parts, supports=supports))


def _tables_from_list(parent: Mapping[str, Any], name: str, dotted: str, cls: type, source: str) -> tuple:
    """``parent[name]``, a TOML array of tables, as a tuple of ``cls`` with every key checked.

    Numbers are checked here (``dotted[i].key``); the kind of a support must be a string; the
    elastic keys are refused on a support of another kind (given at all, even as 0).
    """
    items = parent[name]
    if not isinstance(items, (list, tuple)):
        raise DescriptionError(f"{dotted} = {items!r}: expected a list of tables ([[{dotted}]])", dotted, items)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    out = []
    for i, table in enumerate(items):
        here = f"{dotted}[{i}]"
        if not isinstance(table, Mapping):
            raise DescriptionError(f"{here} = {table!r}: expected a table", here, table)
        for key in table:
            if key not in fields:
                raise DescriptionError(
                    f"unknown key '{here}.{key}' = {table[key]!r} in {source}; known keys: {', '.join(fields)}",
                    f"{here}.{key}", table[key])
        kwargs: dict[str, Any] = {}
        for key, f in fields.items():
            if key not in table:
                if f.default is dataclasses.MISSING:
                    raise DescriptionError(f"missing key '{here}.{key}' in {source}", f"{here}.{key}", None)
                continue
            v = table[key]
            if hasattr(v, "tolist") and hasattr(v, "ndim"):
                v = v.tolist()
            if key == "kind":
                if not isinstance(v, str):
                    raise DescriptionError(f"{here}.kind = {v!r}: expected one of {', '.join(SUPPORT_KINDS)}",
                                           f"{here}.kind", v)
                kwargs[key] = v
            else:
                kwargs[key] = _number(f"{here}.{key}", v)
        if cls is SupportSpec and kwargs["kind"] != "elastic":  # before SupportSpec exists: the raw kind
            for key in ELASTIC_KEYS:
                if key in table:
                    raise DescriptionError(
                        f"{here}.{key} = {table[key]!r}: only an elastic support has springs and dashpots "
                        f"(this one is kind = {kwargs['kind']!r})", f"{here}.{key}", table[key])
        out.append(cls(**kwargs))
    return tuple(out)


def load_description(path: str | Path) -> Description:
    """Load and validate a description from a TOML file.

    Raises
    ------
    DescriptionError
        If the file cannot be read or parsed, or any key is wrong.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise DescriptionError(f"cannot read config {str(p)!r}: {exc.strerror or exc}", "config", str(p)) from exc
    except UnicodeDecodeError as exc:
        raise DescriptionError(f"config {str(p)!r} is not a text (UTF-8) file: {exc.reason} at byte {exc.start}",
                               "config", str(p)) from exc
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DescriptionError(f"config {str(p)!r} is not valid TOML: {exc}", "config", str(p)) from exc
    return description_from_dict(data, source=str(p))


def default_toml_text() -> str:
    """The embedded glider description as commented TOML text."""
    return resources.files(__package__).joinpath("glider.toml").read_text(encoding="utf-8")


#: The example descriptions ``rotorstab init --example NAME`` writes: name -> one line on what it is.
#: ``glider`` is the embedded default itself (``glider.toml``); the others are ``examples/NAME.toml``.
EXAMPLES: dict[str, str] = {
    "glider": "the paper's glider: a 3.8 m tube in three pinned sleeves, the rotor at its free end (the default)",
    "mast": "the glider's tube section, material and rotor on a 1.5 m mast clamped at x = 0, zeta = 0.5 %",
    "stepped": "the glider with a reinforced root section, rubber-mounted (elastic) sleeves and a 0.1 m hub",
}


def example_toml_text(name: str) -> str:
    """The commented TOML text of the example ``name`` (a key of :data:`EXAMPLES`).

    Raises
    ------
    DescriptionError
        For an unknown name (the message lists the known ones).
    """
    if name not in EXAMPLES:
        raise DescriptionError(f"example = {name!r}: unknown; known: {', '.join(EXAMPLES)}", "example", name)
    if name == "glider":
        return default_toml_text()
    return resources.files(__package__).joinpath("examples", f"{name}.toml").read_text(encoding="utf-8")


def example_description(name: str) -> Description:
    """The example ``name`` (a key of :data:`EXAMPLES`), validated."""
    return description_from_dict(tomllib.loads(example_toml_text(name)), source=f"<example {name}>")


def default_description() -> Description:
    """The embedded glider model (validated)."""
    return description_from_dict(tomllib.loads(default_toml_text()), source="<embedded glider>")


def _toml_value(v: Any) -> str:
    """One value as TOML; numpy scalars and arrays are written as the plain numbers they hold
    (``repr`` of a numpy scalar is ``np.float64(...)``, which is not TOML)."""
    if hasattr(v, "tolist") and hasattr(v, "ndim"):
        v = v.tolist()
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, numbers.Integral):
        return str(int(v))
    if isinstance(v, numbers.Real):
        return float.__repr__(float(v))
    if isinstance(v, str):
        return json.dumps(str(v))  # a JSON string is a valid TOML basic string
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} as TOML")


def dumps_description(d: Description, header: str = "") -> str:
    """Write a description as TOML text that :func:`load_description` reads back exactly."""
    lines = [f"# {ln}" if ln else "#" for ln in header.splitlines()]

    def array_of_tables(name: str, tables: list) -> None:
        for table in tables:
            lines.append(f"\n[[{name}]]")
            lines.extend(f"{k} = {_toml_value(v)}" for k, v in table.items())

    for sec, table in d.to_dict().items():
        if sec == "supports":
            array_of_tables(sec, table)
            continue
        lines.append(f"\n[{sec}]")
        for k, v in table.items():
            if k != "sections":
                lines.append(f"{k} = {_toml_value(v)}")
        if "sections" in table:  # after the table's own keys: a [[...]] header ends them
            array_of_tables(f"{sec}.sections", table["sections"])
    return "\n".join(lines).lstrip("\n") + "\n"
