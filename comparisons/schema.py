"""One versioned results schema for every JSON object rotorstab writes or reads.

Every payload — a command's ``--json`` object, ``results.json``, ``map.json``,
``beam_check.json``, the baselines — carries ``"schema": SCHEMA`` and a ``"kind"``; its shape
is the JSON Schema shipped with the package (``comparisons/schemas/rotorstab.schema.json``):
complex numbers as ``[re, im]`` pairs, exponents under one name (``exponents_1_s``),
stability words ``stable`` / ``marginal`` / ``unstable``. :func:`stamp` marks a payload,
:func:`check` validates one against the schema (used by the tests on real outputs, and
when a stored file is read back).
"""

from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources
from typing import Any

from physical_description.results import RESULTS_SCHEMA_VERSION

__all__ = ["SCHEMA", "SchemaError", "stamp", "check", "schema_document"]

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


def check(payload: Any, source: str = "payload") -> None:
    """Raise :class:`SchemaError` naming the first violation if ``payload`` does not follow the schema."""
    import jsonschema

    validator = jsonschema.Draft202012Validator(schema_document())
    errors = sorted(validator.iter_errors(payload), key=lambda e: list(e.absolute_path))
    if errors:
        e = errors[0]
        where = "/".join(str(p) for p in e.absolute_path) or "(top level)"
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        raise SchemaError(f"{source}: at {where}: {e.message[:300]}{more}")
