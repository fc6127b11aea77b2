"""Beam-check band search through the stability map's public functions, checked by Floquet (cross-method)."""

from __future__ import annotations

import pytest

from comparisons.harness.beam_check import BeamCheckError, beam_linear_system, unstable_band
from linear_models.floquet import floquet
from physical_description import default_description

DESC = default_description()
#: Coarse mesh: 6 beam elements (22 DOF), a few seconds.
N_ELEMENTS = 6
#: Distance from each edge at which Floquet must see the other side, rpm: ten times the
#: map's edge tolerance (0.05 rpm); Re rho changes by ~0.02 1/s per rpm near an edge.
EDGE_PROBE_RPM = 0.5


@pytest.fixture(scope="module")
def band():
    return unstable_band(DESC, N_ELEMENTS)


def _floquet_max_re(speed_rpm: float) -> float:
    return floquet(beam_linear_system(DESC, speed_rpm, N_ELEMENTS)).max_real_exponent


def test_band_edges_agree_with_floquet(band):
    """Hill edges (the map) vs an independent Floquet evaluation just inside and outside each edge."""
    assert band.lower_rpm < band.centre_rpm < band.upper_rpm
    assert _floquet_max_re(band.lower_rpm - EDGE_PROBE_RPM) < 0 < _floquet_max_re(band.lower_rpm + EDGE_PROBE_RPM)
    assert _floquet_max_re(band.upper_rpm - EDGE_PROBE_RPM) > 0 > _floquet_max_re(band.upper_rpm + EDGE_PROBE_RPM)


def test_band_search_refuses_bad_input(band):
    with pytest.raises(BeamCheckError, match="dashpot"):
        unstable_band(DESC, N_ELEMENTS, 0.0)
    with pytest.raises(BeamCheckError, match="search_rpm"):
        unstable_band(DESC, N_ELEMENTS, search_rpm=(1400.0, 1200.0))
    with pytest.raises(BeamCheckError, match="edge of the search window"):
        unstable_band(DESC, N_ELEMENTS, search_rpm=(band.centre_rpm, 1400.0))
