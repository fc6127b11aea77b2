"""1x critical speeds of the convergence table: Newton on the damped crossing vs the brentq reference.

The reference is the previous method, brentq on the branch re-solved by shift-invert Arnoldi
(``campbell._damped_crossing_brentq``), and the grid-tracked Campbell diagram (an independent
crossing search); Newton must give the same crossings without falling back.
"""

from __future__ import annotations

import numpy as np
import pytest

from linear_models import campbell as cb
from physical_description import default_description

# brentq stops within CRITICAL_XTOL_RPM (1e-5 rpm) of the crossing, Newton at 1e-10 relative
# (~1e-7 rpm): they agree within twice the brentq tolerance plus margin for its rtol term.
NEWTON_VS_BRENTQ_RPM = 3 * cb.CRITICAL_XTOL_RPM
# Grid-tracked Campbell crossing vs the Hermitian-pencil + Newton one (test_campbell's value:
# both refine to 1e-5 rpm on differently computed branches).
CAMPBELL_AGREE_RPM = 1e-3
# On the order line the damped whirl frequency equals n / 60 up to the Newton tolerance
# (1e-10 relative) and the dense eigen-solver's round-off.
ON_LINE_RTOL = 1e-8

ANISO = 0.95


def _no_fallback(*a, **k):
    raise AssertionError("Newton on the damped crossing fell back to brentq")


@pytest.mark.parametrize("z,e", [(1.0, 16), (ANISO, 16), (ANISO, 2)])
def test_newton_equals_brentq_without_fallback(monkeypatch, z, e):
    d = default_description().with_tube(stiffness_factor_z=z, elements_per_span=e)
    with monkeypatch.context() as mp:
        mp.setattr(cb, "_damped_crossing_brentq", _no_fallback)
        got = cb.critical_speeds(d, order=1, n_modes=2)
    with monkeypatch.context() as mp:
        mp.setattr(cb, "_damped_crossing", lambda *a, **k: None)
        ref = cb.critical_speeds(d, order=1, n_modes=2)
    for fam in ("forward_rpm", "backward_rpm"):
        g, r = getattr(got, fam), getattr(ref, fam)
        assert [len(x) for x in g] == [len(x) for x in r] and all(len(x) for x in r), (g, r)
        np.testing.assert_allclose(np.concatenate(g), np.concatenate(r), rtol=0, atol=NEWTON_VS_BRENTQ_RPM,
                                   err_msg=f"{fam}: Newton vs brentq, EI_z/EI_y = {z}, {e} el/span")


def test_anisotropic_crossings_vs_campbell_and_on_the_line():
    d = default_description().with_tube(stiffness_factor_z=ANISO, elements_per_span=4)
    cs = cb.critical_speeds(d, order=1, n_modes=1)
    camp = cb.campbell(d, np.linspace(0.0, 1500.0, 31), n_modes=1, warn_unconverged=False)
    c = camp.critical_speeds_rpm[0]
    for fam, key in (("forward", "forward_1x"), ("backward", "backward_1x")):
        np.testing.assert_allclose(cs.first(fam, 0), c[key][0], rtol=0, atol=CAMPBELL_AGREE_RPM,
                                   err_msg=f"{fam} 1x: critical_speeds vs tracked Campbell, anisotropic")
        w = cb.whirl_frequencies_hz(d, cs.first(fam, 0))
        f = w.forward_hz[0] if fam == "forward" else w.backward_hz[0]
        np.testing.assert_allclose(f, cs.first(fam, 0) / 60.0, rtol=ON_LINE_RTOL,
                                   err_msg=f"{fam} 1x: whirl frequency on the 1x line, anisotropic")
