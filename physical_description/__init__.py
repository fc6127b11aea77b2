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
import math
import sys
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised only on 3.10
    import tomli as tomllib

__all__ = [
    "DescriptionError",
    "TubeSpec",
    "RotorSpec",
    "DampingSpec",
    "Description",
    "default_description",
    "default_toml_text",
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
    "damping.modal_damping_ratio": (0.0, 1.0, "(a fraction: 0.02 means 2 %, not 2)"),
}


@dataclass(frozen=True)
class TubeSpec:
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

    @property
    def span_ends_m(self) -> tuple[float, ...]:
        """Sorted axial positions that bound spans: tube ends and sleeves, m."""
        pts = sorted(set((0.0, *self.sleeve_positions_m, self.length_m)))
        return tuple(pts)


@dataclass(frozen=True)
class RotorSpec:
    """Rigid two-blade rotor lumped at the tube's free end.

    Attributes
    ----------
    mass_kg : rotor mass, kg (on the tip translations).
    polar_inertia_kg_m2 : J_e, about the spin axis, kg m^2.
    mean_tilt_inertia_kg_m2 : J_m = (J1 + J2) / 2, kg m^2.
    inertia_asymmetry_kg_m2 : dJ = (J2 - J1) / 2, kg m^2 (0 for a disc).
    """

    mass_kg: float
    polar_inertia_kg_m2: float
    mean_tilt_inertia_kg_m2: float
    inertia_asymmetry_kg_m2: float

    @property
    def tilt_inertias_kg_m2(self) -> tuple[float, float]:
        """Principal tilt inertias (J1, J2) = (J_m - dJ, J_m + dJ), kg m^2."""
        jm, dj = self.mean_tilt_inertia_kg_m2, self.inertia_asymmetry_kg_m2
        return (jm - dj, jm + dj)


@dataclass(frozen=True)
class DampingSpec:
    """Modal damping of the non-rotating structure (rotor locked, dJ = 0).

    Attributes
    ----------
    modal_damping_ratio : zeta, the same for every mode, each mode at its own
        natural frequency (paper Eq. (1)).
    """

    modal_damping_ratio: float


@dataclass(frozen=True)
class Description:
    """The whole physical description: tube, rotor, damping."""

    tube: TubeSpec
    rotor: RotorSpec
    damping: DampingSpec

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

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Plain nested dict with the TOML key names (tuples become lists)."""
        out: dict[str, dict[str, Any]] = {}
        for section in ("tube", "rotor", "damping"):
            obj = getattr(self, section)
            out[section] = {
                f.name: (list(v) if isinstance(v, tuple) else v)
                for f in dataclasses.fields(obj)
                for v in [getattr(obj, f.name)]
            }
        return out


_SECTIONS: dict[str, type] = {"tube": TubeSpec, "rotor": RotorSpec, "damping": DampingSpec}


def _fmt(value: Any) -> str:
    return repr(value)


def _number(key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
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


def _check_window(key: str, v: float, *, strictly_positive: bool) -> None:
    lo, hi, unit = _PLAUSIBLE[key]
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


def _validated(d: Description) -> Description:
    """Check physical consistency of an assembled description; return it unchanged."""
    t, r, dmp = d.tube, d.rotor, d.damping
    positive = {
        "youngs_modulus_pa", "density_kg_m3", "outer_diameter_m", "wall_thickness_m",
        "length_m", "stiffness_factor_z",
    }
    for name in ("youngs_modulus_pa", "density_kg_m3", "outer_diameter_m", "wall_thickness_m",
                 "added_mass_kg_per_m", "length_m", "stiffness_factor_z"):
        key = f"tube.{name}"
        _check_window(key, _number(key, getattr(t, name)), strictly_positive=name in positive)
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
    sp = t.sleeve_positions_m
    if not isinstance(sp, tuple) or len(sp) < 2:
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
    for name in ("mass_kg", "polar_inertia_kg_m2", "mean_tilt_inertia_kg_m2"):
        key = f"rotor.{name}"
        _check_window(key, _number(key, getattr(r, name)), strictly_positive=name != "mass_kg")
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
    return d


def description_from_dict(data: Mapping[str, Any], source: str = "<dict>") -> Description:
    """Build and validate a :class:`Description` from nested mappings (parsed TOML).

    Every key is required except ``tube.elements_per_span`` and
    ``tube.stiffness_factor_z``; unknown sections or keys are errors.
    """
    if not isinstance(data, Mapping):
        raise DescriptionError(f"{source}: expected a table of sections, got {type(data).__name__}")
    for sec in data:
        if sec not in _SECTIONS:
            raise DescriptionError(
                f"unknown section [{sec}] in {source}; known: {', '.join(_SECTIONS)}", sec, None
            )
    parts: dict[str, Any] = {}
    for sec, cls in _SECTIONS.items():
        table = data.get(sec)
        fields = {f.name: f for f in dataclasses.fields(cls)}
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
                raise DescriptionError(f"missing key '{dotted}' in {source}", dotted, None)
            v = table[name]
            if name == "sleeve_positions_m":
                if not isinstance(v, (list, tuple)):
                    raise DescriptionError(f"{dotted} = {v!r}: expected a list of numbers in m", dotted, v)
                kwargs[name] = tuple(_number(f"{dotted}[{i}]", s) for i, s in enumerate(v))
            elif name == "elements_per_span":
                if isinstance(v, bool) or not isinstance(v, int):
                    raise DescriptionError(f"{dotted} = {v!r}: expected a whole number", dotted, v)
                kwargs[name] = v
            else:
                kwargs[name] = _number(dotted, v)
        parts[sec] = cls(**kwargs)
    return _validated(Description(**parts))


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


def default_description() -> Description:
    """The embedded glider model (validated)."""
    return description_from_dict(tomllib.loads(default_toml_text()), source="<embedded glider>")


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} as TOML")


def dumps_description(d: Description, header: str = "") -> str:
    """Write a description as TOML text that :func:`load_description` reads back exactly."""
    lines = [f"# {ln}" if ln else "#" for ln in header.splitlines()]
    for sec, table in d.to_dict().items():
        lines.append(f"\n[{sec}]")
        for k, v in table.items():
            lines.append(f"{k} = {_toml_value(v)}")
    return "\n".join(lines).lstrip("\n") + "\n"
