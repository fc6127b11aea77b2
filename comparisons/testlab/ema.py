"""Modal parameters from FRFs with sdypy-EMA: LSCF poles, automatic pole selection, LSFD constants.

Procedure (non-interactive; the steps a test engineer does on a stabilisation chart):

1. ``sdypy.EMA.Model(...).get_poles("lscf")`` computes poles for model orders
   1..``pol_order_high`` on [lower, upper] Hz. ``lscf`` needs lower > 0 (it pads the band
   from 0 Hz itself); ``lower`` is therefore clipped to the first non-zero frequency line.
   (``lsce``, the paper's method, is biased unless the band starts at 0 Hz; not used.)
2. Stabilisation: a pole of order k is *stable* when the previous order has a pole within
   ``freq_rtol`` in frequency and ``damping_rtol`` in damping ratio (the frequency /
   damping consistency of a stabilisation chart). Only poles with 0 < zeta < 1 count.
3. Per requested band [f_lo, f_hi] Hz: among the stable poles inside the band the
   selected pole is the one of the highest order nearest the median stable frequency,
   so a single spurious column does not win. No stable pole -> :class:`EmaError`.
4. Modal constants by ``get_constants("lsfd", f_lower=...)`` with the selected poles
   (``get_constants`` needs f_lower > 0).
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass
from typing import Sequence

import numpy as np

__all__ = ["EmaError", "IdentifiedMode", "identify_modes", "bands_around", "FREQ_RTOL", "DAMPING_RTOL"]

#: Stabilisation: relative change in frequency between successive model orders (0.1 %).
FREQ_RTOL = 1e-3
#: Stabilisation: relative change in damping ratio between successive model orders (5 %).
DAMPING_RTOL = 0.05
#: Default LSCF fit band = (0.25 lo, 4 hi) of the bands' hull. Measured on a noise-free
#: 2-DOF FRF (18.3 / 21.9 Hz, zeta 2 %, 0.125 Hz lines): a fit band of 12-28 Hz left the
#: damping 2-9 % off at every order; 5-60 Hz and 2-200 Hz recovered it to 1e-6.
FIT_BAND_FACTOR = (0.25, 4.0)


class EmaError(ValueError):
    """Modal identification failed (no stable pole in a band, bad band or FRF shape)."""


@dataclass(frozen=True)
class IdentifiedMode:
    """One identified mode.

    Attributes
    ----------
    frequency_hz : undamped natural frequency |p| / 2 pi, Hz.
    damping_ratio : zeta = -Re p / |p|.
    band_hz : the band it was searched in.
    model_order : order of the selected pole.
    n_stable : stable poles found in the band (all orders).
    frequency_spread_hz : standard deviation of the stable poles' frequencies, Hz.
    damping_spread : standard deviation of their damping ratios.
    modal_constants : (n_out,) complex LSFD constants A_r (H ~ A_r / (i w - p) + c.c.).
    plane : optional label (e.g. the hit direction), ``None`` if not given.
    """

    frequency_hz: float
    damping_ratio: float
    band_hz: tuple[float, float]
    model_order: int
    n_stable: int
    frequency_spread_hz: float
    damping_spread: float
    modal_constants: np.ndarray
    plane: str | None = None

    def to_dict(self) -> dict:
        return {
            "plane": self.plane,
            "frequency_hz": self.frequency_hz,
            "damping_ratio": self.damping_ratio,
            "band_hz": list(self.band_hz),
            "model_order": self.model_order,
            "n_stable": self.n_stable,
            "frequency_spread_hz": self.frequency_spread_hz,
            "damping_spread": self.damping_spread,
            "modal_constants_re": self.modal_constants.real.tolist(),
            "modal_constants_im": self.modal_constants.imag.tolist(),
        }


def _sdypy():
    """Import sdypy.EMA quietly (it imports matplotlib.pyplot and tqdm at import time).

    The caller's matplotlib backend is left alone (the CLI sets ``MPLBACKEND=Agg``; without a
    display matplotlib falls back to Agg by itself), and tqdm's bars are disabled only if the
    caller has not said otherwise (``TQDM_DISABLE`` unset); the fits pass ``show_progress=False``.
    """
    os.environ.setdefault("TQDM_DISABLE", "1")
    import sdypy.EMA as ema

    return ema


def _stable_poles(model, freq_rtol: float, damping_rtol: float) -> list[tuple[int, int, float, float]]:
    """(order index, pole index, f, zeta) of every pole stable against the previous order."""
    out = []
    for k in range(1, len(model.all_poles)):
        f_prev = np.asarray(model.pole_freq[k - 1], dtype=float)
        z_prev = np.asarray(model.pole_xi[k - 1], dtype=float)
        for j, (f, z) in enumerate(zip(model.pole_freq[k], model.pole_xi[k])):
            if not (0.0 < z < 1.0) or f_prev.size == 0:
                continue
            ok = (np.abs(f_prev - f) <= freq_rtol * f) & (np.abs(z_prev - z) <= damping_rtol * z)
            if np.any(ok):
                out.append((k, j, float(f), float(z)))
    return out


def _pick(stable, band) -> tuple[int, int, np.ndarray, np.ndarray]:
    lo, hi = band
    inside = [p for p in stable if lo <= p[2] <= hi]
    if not inside:
        raise EmaError(f"no stable pole in the band {lo:g}-{hi:g} Hz (widen the band or raise pol_order_high)")
    fs = np.array([p[2] for p in inside])
    zs = np.array([p[3] for p in inside])
    med = float(np.median(fs))
    top = max(p[0] for p in inside)
    cand = [p for p in inside if p[0] >= top - 2]  # the three highest orders
    best = min(cand, key=lambda p: abs(p[2] - med))
    return best[0], best[1], fs, zs


def bands_around(frequencies_hz: Sequence[float], rel_half_width: float = 0.1) -> list[tuple[float, float]]:
    """Search bands f (1 -+ rel_half_width) around expected frequencies (e.g. the model modes at rest).

    For the tap test: hit horizontally, search the horizontal model mode's band (the vertical
    first mode, ~4 % away at blade angle 0, is barely excited by that hit).
    """
    if not 0 < rel_half_width < 1:
        raise EmaError(f"rel_half_width = {rel_half_width!r}: must be in (0, 1)")
    return [(float(f) * (1 - rel_half_width), float(f) * (1 + rel_half_width)) for f in frequencies_hz]


def identify_modes(freq_hz, frf, bands_hz: Sequence[tuple[float, float]], *, frf_form: str = "receptance",
                   pol_order_high: int = 40, planes: Sequence[str] | None = None,
                   freq_rtol: float = FREQ_RTOL, damping_rtol: float = DAMPING_RTOL,
                   fit_band_hz: tuple[float, float] | None = None) -> list[IdentifiedMode]:
    """Identify one mode per band from FRFs of several outputs to one input.

    Parameters
    ----------
    freq_hz : (m,) equally spaced frequencies, Hz (may start at 0).
    frf : (n_out, m) complex FRFs.
    bands_hz : one (f_lo, f_hi) per mode, Hz.
    fit_band_hz : the LSCF frequency range; default :data:`FIT_BAND_FACTOR` times the bands' hull.
    frf_form : ``"receptance"`` (displacement / force), ``"mobility"`` or ``"accelerance"``.
    pol_order_high : highest LSCF model order.
    planes : optional label per band (copied into :attr:`IdentifiedMode.plane`).
    freq_rtol, damping_rtol : stabilisation criteria.
    """
    f = np.asarray(freq_hz, dtype=float)
    h = np.atleast_2d(np.asarray(frf, dtype=complex))
    if f.ndim != 1 or h.shape[-1] != f.size or f.size < 8:
        raise EmaError(f"freq_hz {f.shape} and frf {h.shape}: expected (m,) and (n_out, m), m >= 8")
    bands = [(float(a), float(b)) for a, b in bands_hz]
    if not bands or any(not 0 < a < b for a, b in bands):
        raise EmaError(f"bands_hz = {bands_hz!r}: need one or more (lo, hi) with 0 < lo < hi")
    if planes is not None and len(planes) != len(bands):
        raise EmaError(f"planes: {len(planes)} labels for {len(bands)} bands")
    lo_all, hi_all = min(a for a, _ in bands), max(b for _, b in bands)
    if fit_band_hz is None:
        fit_band_hz = (FIT_BAND_FACTOR[0] * lo_all, FIT_BAND_FACTOR[1] * hi_all)
    lower = max(float(fit_band_hz[0]), float(f[f > 0][0]))
    upper = min(float(fit_band_hz[1]), float(f[-2]))
    if not lower < lo_all < hi_all <= upper:
        raise EmaError(f"fit_band_hz = {fit_band_hz!r}: must contain every band {bands} within the FRF lines")
    ema = _sdypy()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        model = ema.Model(frf=h, freq=f, lower=lower, upper=upper, pol_order_high=int(pol_order_high),
                          frf_form=frf_form)
        model.get_poles("lscf", show_progress=False)
    stable = _stable_poles(model, freq_rtol, damping_rtol)
    picks = [_pick(stable, b) for b in bands]
    model.pole_ind = np.array([[k, j] for k, j, _, _ in picks], dtype=int)
    _, a = model.get_constants(method="lsfd", f_lower=float(model.freq[model.freq > 0][0]), f_upper=float(model.freq[-1]))
    out = []
    for i, ((k, j, fs, zs), band) in enumerate(zip(picks, bands)):
        p = model.all_poles[k][j]
        out.append(IdentifiedMode(
            frequency_hz=float(abs(p) / (2 * np.pi)), damping_ratio=float(-p.real / abs(p)), band_hz=band,
            model_order=int(k + 1), n_stable=int(fs.size), frequency_spread_hz=float(np.std(fs)),
            damping_spread=float(np.std(zs)), modal_constants=np.asarray(a)[:, i].copy(),
            plane=None if planes is None else str(planes[i]),
        ))
    return out
