"""Readers for typed payloads: each checks one JSON value and names its key path on failure.

The ``from_dict`` of every payload type (:mod:`comparisons.results.validate_results`) reads its
keys with these functions, so a missing or malformed key is a
:class:`~comparisons.results.schema.SchemaError` that says where it is
(``speeds/3/identified/max_real_exponent: missing``), never a ``KeyError`` deep in a figure.

Values are checked, not converted: an ``int`` stays an ``int`` and a list of numbers comes
back as the same list (a copy), so ``to_dict(from_dict(d)) == d`` and the written JSON is
unchanged byte for byte.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from typing import Any

from comparisons.results.schema import SchemaError

__all__ = ["KeyPath", "where", "fail", "mapping", "required", "optional", "ABSENT", "number", "integer", "string",
           "boolean", "numbers", "pairs", "bands", "strings", "held", "held_list"]

#: A key path into a payload (keys and list indices), as :func:`where` prints it.
KeyPath = tuple[Any, ...]


class _Absent:
    """The value of a key that is not in the payload (distinct from a JSON null)."""

    _instance: _Absent | None = None

    def __new__(cls) -> _Absent:
        if cls._instance is None:
            cls._instance = super().__new__(cls)
        return cls._instance

    def __repr__(self) -> str:
        return "ABSENT"

    def __bool__(self) -> bool:
        return False

    def __deepcopy__(self, memo: dict) -> _Absent:
        return self


#: Marks a key the payload does not hold (a field with this value is not written by ``to_dict``).
ABSENT = _Absent()


def where(path: KeyPath) -> str:
    """``('speeds', 3, 'verdict')`` -> ``'speeds/3/verdict'`` (the top level: ``'(top level)'``)."""
    return "/".join(str(p) for p in path) or "(top level)"


def fail(path: KeyPath, problem: str) -> SchemaError:
    """The :class:`SchemaError` for ``problem`` at ``path`` (raise it)."""
    return SchemaError(f"at {where(path)}: {problem}")


def mapping(value: Any, path: KeyPath) -> Mapping[str, Any]:
    """``value`` if it is a JSON object."""
    if not isinstance(value, Mapping):
        raise fail(path, f"expected an object, got {type(value).__name__}")
    return value


def required(d: Mapping[str, Any], key: str, path: KeyPath) -> Any:
    """``d[key]``; a missing key is a :class:`SchemaError` naming ``path/key``."""
    if key not in d:
        raise fail(path + (key,), "missing")
    return d[key]


def optional(d: Mapping[str, Any], key: str) -> Any:
    """``d[key]``, or :data:`ABSENT` when the key is not there."""
    return d[key] if key in d else ABSENT


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def number(v: Any, path: KeyPath, *, null: bool = False) -> int | float | None:
    """A JSON number (``null`` too when ``null``), unchanged."""
    if v is None and null:
        return None
    if not _is_number(v):
        raise fail(path, f"expected a number{' or null' if null else ''}, got {v!r:.60}")
    return v


def integer(v: Any, path: KeyPath, *, null: bool = False) -> int | None:
    """A JSON integer (``null`` too when ``null``)."""
    if v is None and null:
        return None
    if not isinstance(v, int) or isinstance(v, bool):
        raise fail(path, f"expected an integer{' or null' if null else ''}, got {v!r:.60}")
    return v


def string(v: Any, path: KeyPath) -> str:
    """A JSON string."""
    if not isinstance(v, str):
        raise fail(path, f"expected a string, got {v!r:.60}")
    return v


def boolean(v: Any, path: KeyPath, *, null: bool = False) -> bool | None:
    """A JSON boolean (``null`` too when ``null``)."""
    if v is None and null:
        return None
    if not isinstance(v, bool):
        raise fail(path, f"expected true or false{' or null' if null else ''}, got {v!r:.60}")
    return v


def _list(v: Any, path: KeyPath) -> list:
    if not isinstance(v, (list, tuple)):
        raise fail(path, f"expected a list, got {type(v).__name__}")
    return list(v)


def numbers(v: Any, path: KeyPath, *, null: bool = False) -> list:
    """A list of numbers (entries may be null when ``null``), as a new list."""
    return [number(x, path + (i,), null=null) for i, x in enumerate(_list(v, path))]


def strings(v: Any, path: KeyPath) -> list[str]:
    """A list of strings, as a new list."""
    return [string(x, path + (i,)) for i, x in enumerate(_list(v, path))]


def pairs(v: Any, path: KeyPath) -> list[list]:
    """Complex numbers as ``[re, im]`` pairs (the schema's ``complex_list``), as new lists."""
    out = []
    for i, z in enumerate(_list(v, path)):
        z = _list(z, path + (i,))
        if len(z) != 2:
            raise fail(path + (i,), f"expected an [re, im] pair, got {len(z)} entries")
        out.append([number(z[0], path + (i, 0), null=True), number(z[1], path + (i, 1), null=True)])
    return out


def bands(v: Any, path: KeyPath) -> list[list]:
    """Speed bands ``[[lo, hi], ...]`` (rpm), lo <= hi, as new lists."""
    out = []
    for i, b in enumerate(_list(v, path)):
        b = numbers(b, path + (i,))
        if len(b) != 2:
            raise fail(path + (i,), f"expected a [lo, hi] band, got {len(b)} entries")
        if not (math.isnan(b[0]) or math.isnan(b[1])) and b[0] > b[1]:
            raise fail(path + (i,), f"band [{b[0]}, {b[1]}] has lo > hi")
        out.append(b)
    return out


def held(v: Any, path: KeyPath) -> dict:
    """A JSON object kept as data (a deep copy), for parts that are only rendered."""
    return copy.deepcopy(dict(mapping(v, path)))


def held_list(v: Any, path: KeyPath) -> list:
    """A JSON list kept as data (a deep copy)."""
    return copy.deepcopy(_list(v, path))
