"""One versioned results schema for every JSON object rotorstab writes or reads.

Every payload — a command's ``--json`` object, ``results.json``, ``map.json``,
``beam_check.json``, the baselines — carries ``"schema": SCHEMA`` and a ``"kind"``; its shape
is the JSON Schema shipped with the package (``comparisons/results/schemas/rotorstab.schema.json``):
complex numbers as ``[re, im]`` pairs, exponents under one name (``exponents_1_s``),
stability words ``stable`` / ``marginal`` / ``unstable``. :func:`stamp` marks a payload,
:func:`check` validates one against the schema (used by the tests on real outputs, and
when a stored file is read back).
"""

from __future__ import annotations

import copy
import json
from functools import lru_cache
from importlib import resources
from typing import Any

from physical_description.results import RESULTS_SCHEMA_VERSION

__all__ = ["SCHEMA", "SchemaError", "stamp", "check", "schema_document", "old_exponent_names"]

#: Name and version of the results schema (the version is the shared vocabulary's).
SCHEMA = f"rotorstab/{RESULTS_SCHEMA_VERSION}"


class SchemaError(ValueError):
    """A payload does not follow the results schema (the message names the path and the problem)."""


@lru_cache(maxsize=1)
def schema_document() -> dict:
    """The JSON Schema document shipped with the package."""
    text = resources.files(__package__).joinpath("schemas/rotorstab.schema.json").read_text(encoding="utf-8")
    return json.loads(text)


def stamp(payload: dict, kind: str) -> dict:
    """``payload`` with ``schema`` and ``kind`` first (a new dict; the input is not changed)."""
    return {"schema": SCHEMA, "kind": kind, **{k: v for k, v in payload.items() if k not in ("schema", "kind")}}


#: The rule of the shipped schema that :func:`check` enforces with a Python walk instead.
OLD_NAMES_RULE = {"$ref": "#/$defs/no_old_exponent_names"}


def old_exponent_names() -> frozenset[str]:
    """Key names the schema forbids at any depth (read from the schema document, defined there only)."""
    return frozenset(schema_document()["$defs"]["no_old_exponent_names"]["propertyNames"]["not"]["enum"])


@lru_cache(maxsize=1)
def _validator():
    """The schema without its recursive old-name rule.

    That rule descends into every node of a payload through ``anyOf``: measured 2.8 of 3.0 s
    for the main job's 42-speed ``results.json`` (every ``rotorstab report`` paid it). The
    same rule as a Python walk over the keys (:func:`_old_name_path`) takes milliseconds;
    the shipped document keeps the rule for anyone validating with a JSON Schema tool (a test
    checks that both reject the same payloads).
    """
    import jsonschema

    doc = copy.deepcopy(schema_document())
    if OLD_NAMES_RULE not in doc["allOf"]:
        raise RuntimeError("schema document: the top-level old-name rule moved; update comparisons.results.schema")
    doc["allOf"] = [r for r in doc["allOf"] if r != OLD_NAMES_RULE]
    return jsonschema.Draft202012Validator(doc)


def _old_name_path(node: Any, names: frozenset[str], path: tuple = ()) -> tuple | None:
    """Path of the first key in ``names`` anywhere in ``node`` (None if there is none)."""
    if isinstance(node, dict):
        for k, v in node.items():
            if k in names:
                return path + (k,)
            found = _old_name_path(v, names, path + (k,))
            if found is not None:
                return found
    elif isinstance(node, list):
        for i, v in enumerate(node):
            if isinstance(v, (dict, list)):
                found = _old_name_path(v, names, path + (i,))
                if found is not None:
                    return found
    return None


def check(payload: Any, source: str = "payload") -> None:
    """Raise :class:`SchemaError` naming the first violation if ``payload`` does not follow the schema."""
    old = _old_name_path(payload, old_exponent_names())
    if old is not None:
        raise SchemaError(f"{source}: at {'/'.join(str(p) for p in old)}: {old[-1]!r} is an old name "
                          "(exponents are 'exponents_1_s')")
    errors = sorted(_validator().iter_errors(payload), key=lambda e: list(e.absolute_path))
    if errors:
        e = errors[0]
        where = "/".join(str(p) for p in e.absolute_path) or "(top level)"
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        raise SchemaError(f"{source}: at {where}: {e.message[:300]}{more}")
