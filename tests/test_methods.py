"""The method registry (linear_models.methods) calls the same functions with the same arguments
as the direct calls it replaced, so its results are bit-identical to theirs."""

from __future__ import annotations

import numpy as np
import pytest

from linear_models.floquet import floquet, floquet_many
from linear_models.hill import hill, hill_auto, hill_many
from linear_models.methods import FLOQUET, HILL, METHODS, MethodError, StabilityResult, get_method
from linear_models.periodic import PeriodicSystem
from linear_models.stability_map import MapError, stability_map

# Mathieu a = 1, q = 0.1 (unstable, first tongue) and a damped one (stable): two small systems
# with a known verdict each.
MATHIEU = PeriodicSystem(2.0, {0: np.eye(1)}, {}, {0: [[1.0]], 1: [[-0.1]]})
DAMPED = PeriodicSystem(2.0, {0: np.eye(1)}, {0: [[0.5]]}, {0: [[1.0]], 1: [[-0.1]]})
HARMONICS = 6
# max |mu| and exp(max Re rho T) are the same number through log/exp: a few eps.
MULTIPLIER_RTOL = 1e-12


def test_registry_names_and_capabilities():
    assert sorted(METHODS) == ["floquet", "hill"]
    assert METHODS["floquet"] is FLOQUET and METHODS["hill"] is HILL
    assert (HILL.takes_harmonics, HILL.tracks_over_speed) == (True, True)
    assert (FLOQUET.takes_harmonics, FLOQUET.tracks_over_speed) == (False, False)
    assert get_method(HILL) is HILL


@pytest.mark.parametrize("bad", ["Hill", "newmark", "", None, 3])
def test_unknown_method_names_the_value_and_the_choices(bad):
    with pytest.raises(MethodError, match=r"method = .*expected one of 'floquet', 'hill'"):
        get_method(bad)


def test_unknown_method_in_a_map_is_a_map_error():
    with pytest.raises(MapError, match="expected one of 'floquet', 'hill'"):
        stability_map(None, [0.01], [1.0], [1000.0], method="newmark")


def _same(a, b):
    assert type(a) is type(b)
    np.testing.assert_array_equal(a.exponents, b.exponents, err_msg="exponents differ from the direct call")
    assert a.max_real_exponent == b.max_real_exponent
    assert a.stability is b.stability


def test_solve_is_the_direct_call_bit_for_bit():
    for s in (MATHIEU, DAMPED):
        _same(FLOQUET.solve(s, harmonics=HARMONICS), floquet(s))  # Floquet ignores harmonics
        _same(HILL.solve(s, harmonics=HARMONICS), hill(s, harmonics=HARMONICS))
        _same(HILL.solve(s, harmonics=HARMONICS, diagnostics=False),
              hill_many([s], harmonics=HARMONICS, diagnostics=False)[0])
        _same(HILL.solve(s), hill_auto(s))
        _same(HILL.solve(s, diagnostics=False), hill_auto(s, diagnostics=False))
    assert HILL.solve(MATHIEU, harmonics=HARMONICS, diagnostics=False).residual_eq35 is None
    assert HILL.solve(MATHIEU, harmonics=HARMONICS).residual_eq35 is not None


def test_solve_many_is_the_direct_call_bit_for_bit():
    systems = [MATHIEU, DAMPED]
    for a, b in zip(FLOQUET.solve_many(systems), floquet_many(systems)):
        _same(a, b)
    for a, b in zip(HILL.solve_many(systems, harmonics=HARMONICS, diagnostics=False),
                    hill_many(systems, harmonics=HARMONICS, diagnostics=False)):
        _same(a, b)
    for a, s in zip(HILL.solve_many(systems), systems):
        _same(a, hill_auto(s))


def test_results_satisfy_the_protocol_and_give_the_known_verdicts():
    for m in METHODS.values():
        words = [m.solve(s, harmonics=HARMONICS).stability.value for s in (MATHIEU, DAMPED)]
        assert words == ["unstable", "stable"], m.name
        r = m.solve(MATHIEU, harmonics=HARMONICS)
        assert isinstance(r, StabilityResult), m.name
        # the largest multiplier modulus is exp(max Re rho T) for every method (round-off of exp/log)
        np.testing.assert_allclose(np.max(np.abs(r.multipliers)), np.exp(r.max_real_exponent * r.period_s),
                                   rtol=MULTIPLIER_RTOL, err_msg=f"{m.name}: max |mu| vs exp(max Re rho T)")
