"""Design variants of a description by dotted key: ``{"tube.stiffness_factor_z": 1.1}``.

A campaign varies a base description one key at a time or many at once. Keys are the
TOML keys of the description, ``section.field`` (``damping.modal_damping_ratio``,
``rotor.inertia_asymmetry_kg_m2``, ``tube.elements_per_span``, ...); one sleeve is
addressed by its index, ``tube.sleeve_positions_m[1]``, one field of a support or of a tube
section by the entry's index, ``supports[1].stiffness_n_m``, ``tube.sections[0].outer_diameter_m``
(the entries must exist in the base description; a support made pinned or clamped drops its
springs and dashpots). Every variant goes through the
same validation as a TOML file (:func:`physical_description.description_from_dict`), so a
variant the loader would reject is rejected here with the key and the value::

    >>> from physical_description import default_description
    >>> d = apply_overrides(default_description(), {"damping.modal_damping_ratio": 0.05})
    >>> d.damping.modal_damping_ratio
    0.05
    >>> apply_overrides(d, {"damping.modal_damping": 0.05})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    physical_description.DescriptionError: variant: key 'damping.modal_damping' = 0.05: unknown key; known keys: ...
"""

from __future__ import annotations

import re
from typing import Any, Mapping

from . import (
    ELASTIC_KEYS,
    SECTION_PROPERTIES,
    Description,
    DescriptionError,
    description_from_dict,
)

__all__ = ["apply_overrides", "known_keys"]

_INDEXED = re.compile(r"^(?P<key>[a-z_0-9]+\.[a-z_0-9]+)\[(?P<index>\d+)\]$")
#: One field of one entry of an array of tables: ``supports[1].stiffness_n_m``, ``tube.sections[0].x_end_m``.
_ENTRY = re.compile(r"^(?P<list>supports|tube\.sections)\[(?P<index>\d+)\]\.(?P<field>[a-z_0-9]+)$")
_ENTRY_FIELDS = {"supports": ("x_m", "kind", *ELASTIC_KEYS), "tube.sections": ("x_end_m", *SECTION_PROPERTIES)}


def known_keys(desc: Description) -> tuple[str, ...]:
    """Every dotted key a variant may set (``section.field``, and ``list[i].field`` per entry)."""
    data = desc.to_dict()
    keys = [f"{sec}.{name}" for sec, table in data.items() if isinstance(table, dict)
            for name in table if name != "sections"]
    if "rotor.offset_m" not in keys:
        keys.append("rotor.offset_m")
    for lst, entries in (("supports", data.get("supports", [])), ("tube.sections", data["tube"].get("sections", []))):
        keys.extend(f"{lst}[{i}].{f}" for i in range(len(entries)) for f in _ENTRY_FIELDS[lst])
    return tuple(keys)


def _set(data: dict[str, Any], key: str, value: Any, keys: tuple[str, ...], source: str) -> None:
    e = _ENTRY.match(key)
    if e is not None:
        if key not in keys:
            raise DescriptionError(f"{source}: key {key!r} = {value!r}: unknown key; known keys: {', '.join(keys)}",
                                   key, value)
        entries = data["supports"] if e.group("list") == "supports" else data["tube"]["sections"]
        entries[int(e.group("index"))][e.group("field")] = value
        return
    m = _INDEXED.match(key)
    base = m.group("key") if m else key
    if base not in keys:
        raise DescriptionError(f"{source}: key {key!r} = {value!r}: unknown key; known keys: {', '.join(keys)}",
                               key, value)
    sec, name = base.split(".")
    if m is None:
        data[sec][name] = list(value) if isinstance(value, tuple) else value
        return
    seq = data[sec][name]
    i = int(m.group("index"))
    if not isinstance(seq, list):
        raise DescriptionError(f"{source}: key {key!r} = {value!r}: {base} is not a list", key, value)
    if i >= len(seq):
        raise DescriptionError(f"{source}: key {key!r} = {value!r}: index {i} out of range ({base} has "
                               f"{len(seq)} entries)", key, value)
    seq[i] = value


def _drop_springs_of_rigid_kinds(data: dict[str, Any], overrides: Mapping[str, Any]) -> None:
    """A support the overrides make pinned or clamped loses the base's spring and dashpot keys.

    The base entry of an elastic support carries all of :data:`~physical_description.ELASTIC_KEYS`,
    which the loader refuses on any other kind; an elastic key the overrides set themselves stays,
    so ``{"supports[0].kind": "pinned", "supports[0].stiffness_n_m": 1e6}`` is still refused.
    """
    for key, value in overrides.items():
        e = _ENTRY.match(str(key))
        if e is None or e.group("list") != "supports" or e.group("field") != "kind" or value == "elastic":
            continue
        i = e.group("index")
        entry = data["supports"][int(i)]
        for name in ELASTIC_KEYS:
            if f"supports[{i}].{name}" not in overrides:
                entry.pop(name, None)


def apply_overrides(desc: Description, overrides: Mapping[str, Any], *, source: str = "variant") -> Description:
    """Return ``desc`` with the dotted-key ``overrides`` applied, validated like a TOML file.

    Parameters
    ----------
    desc : the base description.
    overrides : ``{dotted key: value}``, values in the key's own unit.
    source : names the variant in error messages (e.g. ``"variant 3"``).

    Raises
    ------
    DescriptionError
        For an unknown key, a bad index or a value the description rejects; the message
        names ``source``, the key and the value.
    """
    data = desc.to_dict()
    keys = known_keys(desc)
    for key, value in overrides.items():
        _set(data, str(key), value, keys, source)
    _drop_springs_of_rigid_kinds(data, overrides)
    try:
        return description_from_dict(data, source=source)
    except DescriptionError as exc:
        key = exc.key if exc.key is not None else next(iter(overrides), None)
        raise DescriptionError(f"{source}: {exc}", key, exc.value) from exc
