"""The shared results vocabulary: how complex exponents and multipliers are written to JSON.

Stdlib only, at the bottom of the import graph, so that every side (``linear_models``,
``mbs_models``, ``comparisons``) writes and reads complex numbers the same way without
importing each other. JSON has no complex type: a complex number z is the pair
``[z.real, z.imag]`` and an array of them a flat list of pairs (row-major, as
``numpy.ravel``), e.g. ``[[-0.5, 12.0], [-0.5, -12.0]]``.

>>> complex_pairs([1 + 2j, -3.0])
[[1.0, 2.0], [-3.0, 0.0]]
>>> pairs_to_complex([[1.0, 2.0], [-3.0, 0.0]])
[(1+2j), (-3+0j)]
"""

from __future__ import annotations

import numbers
from collections.abc import Iterable, Mapping
from typing import Any

__all__ = ["RESULTS_SCHEMA_VERSION", "ResultsError", "complex_pairs", "pairs_to_complex"]

# Version of the results vocabulary (comparisons.results.schema names it 'rotorstab/<version>' and ships
# its JSON Schema) written by this module (the [re, im] pair encoding and
# the stability words); bump it when a payload's meaning changes, so readers can refuse
# files they would misread.
RESULTS_SCHEMA_VERSION = 2


class ResultsError(ValueError):
    """A payload field cannot be read back as [re, im] pairs (bad input file)."""


def _flatten_into(values: Any, out: list[list[float]], where: str) -> None:
    # numbers.Number covers numpy scalars (numpy registers them); ndim == 0 is a 0-d array,
    # iterable by type but not by value
    if isinstance(values, numbers.Number) or getattr(values, "ndim", None) == 0:
        z = complex(values)
        out.append([z.real, z.imag])
        return
    if isinstance(values, (str, bytes, Mapping)) or not isinstance(values, Iterable):
        raise TypeError(f"{where}: {type(values).__name__} {values!r:.60} is not a number or an array of numbers")
    for i, v in enumerate(values):
        _flatten_into(v, out, f"{where}[{i}]")


def complex_pairs(values: Any) -> list[list[float]]:
    """A complex number or (nested) array of them -> flat list of ``[re, im]`` float pairs.

    Parameters
    ----------
    values : a number, or any nesting of iterables of numbers (lists, numpy arrays of any
        shape; flattened row-major like ``numpy.ravel``). Non-finite parts stay
        non-finite floats (the JSON writer decides how to encode them).

    Raises
    ------
    TypeError
        If an element is not a number (a string, a dict, ...): a programming error, not
        bad user input; the message names its index.
    """
    out: list[list[float]] = []
    _flatten_into(values, out, "values")
    return out


def pairs_to_complex(pairs: Any, *, field: str = "pairs") -> list[complex]:
    """Read back :func:`complex_pairs`: a list of ``[re, im]`` -> list of complex.

    Parameters
    ----------
    pairs : list of two-element sequences of real numbers (as read from JSON).
    field : name of the payload field, used in error messages.

    Raises
    ------
    ResultsError
        If ``pairs`` is not a list of [re, im] pairs of real numbers (JSON null, a bare
        number, a pair of the wrong length); the message names ``field`` and the index.
    """
    if isinstance(pairs, (str, bytes, Mapping)) or not isinstance(pairs, Iterable):
        raise ResultsError(f"{field} = {pairs!r:.60}: expected a list of [re, im] pairs")
    out = []
    for i, p in enumerate(pairs):
        ok = (
            not isinstance(p, (str, bytes, Mapping))
            and isinstance(p, Iterable)
            and len(p := list(p)) == 2
            and all(isinstance(x, numbers.Real) and not isinstance(x, bool) for x in p)
        )
        if not ok:
            raise ResultsError(f"{field}[{i}] = {p!r:.60}: expected [re, im], two real numbers")
        out.append(complex(float(p[0]), float(p[1])))
    return out
