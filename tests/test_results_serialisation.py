"""The one complex <-> [re, im] serialisation (physical_description.results) and its users.

References: numpy's own real/imag/ravel (independent of the stdlib implementation), exact
float round trips through JSON (repr of a float is exact), and the result objects' arrays.
"""

from __future__ import annotations

import ast
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import physical_description.results as results_mod
from comparisons.results import jsonio
from comparisons.results.schema import SCHEMA, schema_document, stamp
from linear_models.floquet import floquet
from linear_models.reduction import reduction_effect
from linear_models.rotating_frame import rotating_frame_exponents
from linear_models.rotor import glider_system
from physical_description import default_description
from physical_description.results import (
    RESULTS_SCHEMA_VERSION,
    ResultsError,
    complex_pairs,
    pairs_to_complex,
)

# Floats survive json.dumps / json.loads exactly (shortest repr round trip): no tolerance.
EXACT = 0.0

finite = st.floats(allow_nan=False, allow_infinity=False)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.complex_numbers(allow_nan=False, allow_infinity=False), max_size=30))
def test_round_trip_through_json_is_exact(values):
    back = pairs_to_complex(json.loads(json.dumps(complex_pairs(values))), field="exponents")
    assert back == [complex(v) for v in values]


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(finite, finite), min_size=1, max_size=12))
def test_arrays_flatten_row_major_like_numpy(parts):
    z = np.array([complex(a, b) for a, b in parts])
    z = z.reshape(2, -1) if z.size % 2 == 0 else z.reshape(1, -1, 1)  # 2-D / 3-D
    pairs = complex_pairs(z)
    np.testing.assert_array_equal(np.array(pairs).reshape(-1, 2),
                                  np.stack([z.ravel().real, z.ravel().imag], axis=-1),
                                  err_msg="pairs must be numpy's ravel order of (real, imag)")
    assert all(type(x) is float for p in pairs for x in p), "plain floats, JSON-able without a default hook"


def test_scalars_reals_and_non_finite_parts():
    assert complex_pairs(np.complex128(1 - 2j)) == [[1.0, -2.0]]
    assert complex_pairs(np.array(3.5)) == [[3.5, 0.0]]  # 0-d array
    assert complex_pairs([1, np.float32(0.5)]) == [[1.0, 0.0], [0.5, 0.0]]
    assert complex_pairs([]) == []
    (p,) = complex_pairs([complex(math.inf, math.nan)])
    assert p[0] == math.inf and math.isnan(p[1]), "non-finite parts are kept for the writer to encode"
    out = json.loads(json.dumps(jsonio.finite_json({"e": complex_pairs([complex(math.nan, 1.0)])})))
    assert out == {"e": [[None, 1.0]]}, "the JSON writer turns NaN into null"


@pytest.mark.parametrize("bad, where", [(None, "values"), ("1+2j", "values"), ([1.0, "x"], r"values\[1\]"),
                                        ({"re": 1}, "values"), ([[1.0], [object()]], r"values\[1\]\[0\]")])
def test_non_numbers_are_a_type_error_naming_the_index(bad, where):
    with pytest.raises(TypeError, match=where):
        complex_pairs(bad)


@pytest.mark.parametrize("bad, where", [(None, "exponents = None"), (3.0, "exponents = 3.0"),
                                        ([[1.0, 2.0], [1.0]], r"exponents\[1\]"),
                                        ([[1.0, 2.0, 3.0]], r"exponents\[0\]"), ([["1", 2.0]], r"exponents\[0\]"),
                                        ([[True, 0.0]], r"exponents\[0\]"), ([None], r"exponents\[0\]"),
                                        ({"a": [1, 2]}, "exponents")])
def test_bad_payload_is_a_results_error_naming_field_and_index(bad, where):
    with pytest.raises(ResultsError, match=where):
        pairs_to_complex(bad, field="exponents")


def test_one_implementation_and_one_schema_version():
    assert jsonio.cplx is complex_pairs, "comparisons.results.jsonio.cplx must be the shared function, not a copy"
    # the shared vocabulary's version is the one every payload is stamped with and the one the
    # shipped schema document accepts (a bump on one side only would reject every stored file)
    doc = schema_document()
    assert SCHEMA == f"rotorstab/{RESULTS_SCHEMA_VERSION}"
    assert doc["properties"]["schema"] == {"const": SCHEMA}
    assert doc["$id"] == f"urn:rotorstab:results:{RESULTS_SCHEMA_VERSION}"
    assert stamp({"x": 1}, "map") == {"schema": SCHEMA, "kind": "map", "x": 1}


def test_results_module_imports_stdlib_only():
    tree = ast.parse(Path(results_mod.__file__).read_text(encoding="utf-8"))
    names = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    names |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.level == 0}
    assert names and names <= set(sys.stdlib_module_names), names - set(sys.stdlib_module_names)


def _back(d, key):
    return np.array(pairs_to_complex(json.loads(json.dumps(d))[key], field=key))


def test_result_payloads_round_trip():
    d = default_description()
    fl = floquet(glider_system(d, 1300.0))
    fd = fl.to_dict()
    np.testing.assert_allclose(_back(fd, "exponents_1_s"), fl.exponents, rtol=EXACT, atol=EXACT,
                               err_msg="FloquetResult exponents_1_s round trip")
    np.testing.assert_allclose(_back(fd, "multipliers"), fl.multipliers, rtol=EXACT, atol=EXACT,
                               err_msg="FloquetResult multipliers round trip")
    assert fd["stability"] == "unstable"  # 1300 rpm: inside the glider's band (rotating-frame Re > 0.05 1/s)
    rf = rotating_frame_exponents(d, 1300.0)
    rd = rf.to_dict()
    np.testing.assert_allclose(_back(rd, "exponents_1_s"), rf.exponents, rtol=EXACT, atol=EXACT,
                               err_msg="RotatingFrameResult exponents round trip")
    assert rd["stability"] == fd["stability"], "exact solution and Floquet give the same word"
    ef = reduction_effect(d, 1300.0, 1)
    ed = ef.to_dict()
    np.testing.assert_allclose(_back(ed, "reduced_exponents_1_s"), ef.reduced_exponents, rtol=EXACT, atol=EXACT,
                               err_msg="ReductionEffect reduced_exponents round trip")
    assert ed["full_stability"] == fd["stability"]
