"""``rotorstab map`` and ``stability`` report the computed origin of each unstable band.

Reference: the crossing speed from :func:`linear_models.campbell.critical_speeds` (the
Hermitian crossing pencil), independent of the band-origin search.
"""

import json

import numpy as np

from comparisons.cli import main
from linear_models.campbell import critical_speeds
from physical_description import default_description

# Two brentq crossing searches at 1e-5 rpm each.
CROSSING_AGREE_RPM = 1e-3


def _json(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    assert rc == 0, err
    return json.loads(out)


def test_map_json_nests_band_origins_like_the_bands(capsys):
    d = _json(capsys, "map", "--json", "--damping-ratios", "0.02,0.05", "--asymmetry-factors", "1",
              "--speeds-rpm", "1250:1350:21", "--workers", "1")
    bands, origins = d["unstable_bands_rpm"], d["band_origins"]
    assert [[len(c) for c in row] for row in origins] == [[len(c) for c in row] for row in bands] == [[1], [0]]
    o = origins[0][0][0]
    assert o["band_rpm"] == bands[0][0][0]
    assert (o["kind"], o["modes"], o["order"]) == ("forward-critical", [1], 1)
    ref = critical_speeds(default_description(), 1).first("forward", 0)
    np.testing.assert_allclose(o["crossing_rpm"], ref, atol=CROSSING_AGREE_RPM,
                               err_msg="map JSON crossing vs the Hermitian crossing pencil")
    assert o["band_rpm"][0] <= o["crossing_rpm"] <= o["band_rpm"][1]


def test_stability_reports_the_origin_only_when_unstable(capsys):
    d = _json(capsys, "stability", "--json", "--speed-rpm", "1300")
    assert d["stable"] is False and d["origin"]["kind"] == "forward-critical"
    assert d["origin"]["speed_rpm"] == 1300.0
    assert d["origin"]["band_rpm"][0] < 1300.0 < d["origin"]["band_rpm"][1]
    d = _json(capsys, "stability", "--json", "--speed-rpm", "1125")
    assert d["stable"] is True and d["origin"] is None
