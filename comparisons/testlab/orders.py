"""Order analysis of a run-up / run-down: waterfall, speed from the tachometer, order cuts, 1x peak.

* Waterfall: :class:`scipy.signal.ShortTimeFFT` with a Hann window, ``scale_to="magnitude"``
  and the one-sided doubled spectrum, so a sinusoid of amplitude A shows as a peak of height
  A (to the window's scalloping loss, <= 15 % for Hann between bins).
* Speed per window: the tachometer angle psi(t) (unwrapped, rad) differentiated and averaged
  over the window with the window's own weights, omega_p = sum w psi' / sum w -- the speed the
  spectrum of that window sees, never a single pulse.
* Order cuts: amplitude of order k in window p by angle-synchronous demodulation with the same
  window, A_k,p = |2 sum w x e^{-i k psi} / sum w|. Unlike reading the waterfall at k f_rot,
  this has no scalloping loss and follows the speed change inside the window (the order
  keeps its phase in psi, not in t).
* 1x peak: the largest 1x cut value per sensor and direction, its speed refined by a
  parabola through the three neighbouring windows.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy import signal

from linear_models.fem import PLANES as DIRECTIONS

__all__ = ["OrderError", "OrderAnalysis", "order_analysis", "order_amplitude", "acceleration_to_displacement",
           "DIRECTIONS"]



class OrderError(ValueError):
    """Bad input to the order analysis (shapes, window longer than the record, orders)."""


@dataclass(frozen=True)
class OrderAnalysis:
    """Waterfall and order cuts of a run-up.

    Attributes
    ----------
    sensors : ``({"name", "x_m"}, ...)``, order of the first signal axis.
    directions : ``("horizontal", "vertical")``, order of the second axis.
    times_s : (p,) window centres, s.
    speeds_rpm : (p,) window-averaged speed from the tachometer, rpm.
    freq_hz : (f,) waterfall frequencies, Hz.
    waterfall : (s, d, f, p) amplitude spectra, signal unit.
    orders : (k,) analysed orders (1, 2, ...).
    order_cuts : (k, s, d, p) order amplitudes, signal unit.
    order1_peaks : list of ``{"sensor", "direction", "speed_rpm", "amplitude_m"}``.
    window_s : window length, s.
    """

    sensors: tuple
    directions: tuple
    times_s: np.ndarray
    speeds_rpm: np.ndarray
    freq_hz: np.ndarray
    waterfall: np.ndarray
    orders: tuple
    order_cuts: np.ndarray
    order1_peaks: tuple
    window_s: float

    def to_dict(self, include_waterfall: bool = True) -> dict:
        d = {
            "sensors": list(self.sensors), "directions": list(self.directions),
            "times_s": self.times_s.tolist(), "speeds_rpm": self.speeds_rpm.tolist(),
            "orders": list(self.orders), "order_cuts": self.order_cuts.tolist(),
            "order1_peaks": [dict(p) for p in self.order1_peaks], "window_s": self.window_s,
        }
        if include_waterfall:
            d["freq_hz"] = self.freq_hz.tolist()
            d["waterfall"] = self.waterfall.tolist()
        return d


def _peak(speeds: np.ndarray, amps: np.ndarray) -> tuple[float, float]:
    i = int(np.argmax(amps))
    if 0 < i < amps.size - 1:
        y0, y1, y2 = amps[i - 1: i + 2]
        den = y0 - 2 * y1 + y2
        if den < 0:
            d = 0.5 * (y0 - y2) / den  # vertex offset in windows, |d| <= 0.5 at a local max
            return float(speeds[i] + d * (speeds[i + 1] - speeds[i - 1]) / 2), float(y1 - 0.25 * (y0 - y2) * d)
    return float(speeds[i]), float(amps[i])


def _demodulate(x: np.ndarray, psi: np.ndarray, order: int, weights: np.ndarray) -> np.ndarray:
    """Complex order amplitude 2 sum w x e^{-i k psi} / sum w over the last axis."""
    return 2.0 * np.sum(x * (weights * np.exp(-1j * order * psi)), axis=-1) / np.sum(weights)


def order_amplitude(x, psi_rad, order: int = 1, psi0_rad: float = 0.0) -> np.ndarray:
    """Complex amplitude A of order k in a steady record: x(t) ~ Re(A e^{i k (psi(t) - psi0)}).

    For comparing a constant-speed multibody run with
    :func:`linear_models.forced.unbalance_response` (same convention with psi0 the rotor angle
    at t = 0 there): pass a steady record of a whole number of revolutions at constant speed,
    uniformly sampled, without the closing sample (psi[-1] + dpsi = psi[0] + 2 pi N); the
    rectangular window is then exact for every order (no leakage between orders).

    Parameters
    ----------
    x : (..., n) samples.
    psi_rad : (n,) rotor angle (tachometer), rad.
    order : k >= 1.
    psi0_rad : reference angle, rad.
    """
    x = np.asarray(x, dtype=float)
    psi = np.unwrap(np.asarray(psi_rad, dtype=float))
    if psi.shape != x.shape[-1:]:
        raise OrderError(f"psi_rad {psi.shape}: must match the last axis of x {x.shape}")
    revs = abs(psi[-1] - psi[0]) / (2 * np.pi)
    if revs < 1:
        raise OrderError(f"record spans {revs:.3g} revolutions: need at least one")
    if int(order) != order or order < 1:
        raise OrderError(f"order = {order!r}: must be an integer >= 1")
    return _demodulate(x, psi - psi0_rad, int(order), np.ones(psi.size))


def acceleration_to_displacement(acc, sample_rate_hz: float, highpass_hz: float) -> np.ndarray:
    """Double integration in the frequency domain, X = -A / (2 pi f)^2, lines below ``highpass_hz`` zeroed.

    What the paper did with its accelerometers; the high-pass removes the integration drift
    (choose it below the lowest order of interest, e.g. half the lowest 1x frequency). Exact
    for components periodic in the record; others leak (window the record if needed).
    """
    a = np.asarray(acc, dtype=float)
    if not np.isfinite(highpass_hz) or highpass_hz <= 0:
        raise OrderError(f"highpass_hz = {highpass_hz!r}: must be > 0 Hz")
    n = a.shape[-1]
    f = np.fft.rfftfreq(n, 1.0 / sample_rate_hz)
    spec = np.fft.rfft(a, axis=-1)
    gain = np.zeros_like(f)
    keep = f >= highpass_hz
    gain[keep] = -1.0 / (2 * np.pi * f[keep]) ** 2
    return np.fft.irfft(spec * gain, n=n, axis=-1)


def order_analysis(signals, tacho_angle_rad, sample_rate_hz: float, *, sensors: Sequence[dict],
                   window_s: float = 1.0, overlap: float = 0.75, orders: Sequence[int] = (1, 2)) -> OrderAnalysis:
    """Waterfall, window speeds, order cuts and 1x peaks of a run-up or run-down.

    Parameters
    ----------
    signals : (n_sensors, 2, n_samples) displacements (horizontal, vertical), m.
    tacho_angle_rad : (n_samples,) rotor angle psi(t), rad (unwrapped or wrapped; it is unwrapped).
    sample_rate_hz : Hz.
    sensors : ``[{"name", "x_m"}, ...]`` in the order of the first axis.
    window_s : window length, s (the frequency resolution is 1 / window_s).
    overlap : fraction of window overlap in [0, 1).
    orders : positive orders to cut.
    """
    x = np.asarray(signals, dtype=float)
    psi = np.unwrap(np.asarray(tacho_angle_rad, dtype=float))
    fs = float(sample_rate_hz)
    if x.ndim != 3 or x.shape[1] != 2 or psi.shape != (x.shape[2],):
        raise OrderError(f"signals {x.shape} / tacho {psi.shape}: expected (sensors, 2, n) and (n,)")
    if len(sensors) != x.shape[0]:
        raise OrderError(f"sensors: {len(sensors)} entries for {x.shape[0]} signal rows")
    nwin = int(round(window_s * fs))
    if nwin < 8 or nwin > x.shape[2]:
        raise OrderError(f"window_s = {window_s!r}: must span 8 samples .. the record ({x.shape[2] / fs:g} s)")
    if not 0 <= overlap < 1:
        raise OrderError(f"overlap = {overlap!r}: must be in [0, 1)")
    if not orders or any(int(k) != k or k <= 0 for k in orders):
        raise OrderError(f"orders = {orders!r}: positive integers expected")
    hop = max(1, int(round(nwin * (1 - overlap))))
    win = signal.windows.hann(nwin, sym=False)
    sft = signal.ShortTimeFFT(win, hop, fs, fft_mode="onesided2X", scale_to="magnitude")
    n = x.shape[2]
    p0, p1 = sft.lower_border_end[1], sft.upper_border_begin(n)[1]  # windows fully inside
    if p1 <= p0:
        raise OrderError(f"window_s = {window_s!r}: no complete window in the record")
    spec = np.abs(sft.stft(x, p0=p0, p1=p1, axis=-1))  # (s, 2, f, p)
    starts = np.arange(p0, p1) * hop - sft.m_num_mid
    idx = starts[:, None] + np.arange(nwin)[None, :]  # (p, nwin)
    dpsi = np.gradient(psi) * fs
    wsum = win.sum()
    speeds = (dpsi[idx] @ win) / wsum
    cuts = np.empty((len(orders), x.shape[0], 2, idx.shape[0]))
    for a, k in enumerate(orders):
        cuts[a] = np.abs(_demodulate(x[:, :, idx], psi[idx], k, win))
    rpm = speeds * 60 / (2 * np.pi)
    peaks = []
    if 1 in orders:
        c1 = cuts[list(orders).index(1)]
        for s, sen in enumerate(sensors):
            for d, dname in enumerate(DIRECTIONS):
                sp, amp = _peak(rpm, c1[s, d])
                peaks.append({"sensor": str(sen["name"]), "direction": dname, "speed_rpm": sp, "amplitude_m": amp})
    return OrderAnalysis(
        sensors=tuple({"name": str(s["name"]), "x_m": float(s["x_m"])} for s in sensors), directions=DIRECTIONS,
        times_s=(starts + sft.m_num_mid) / fs, speeds_rpm=rpm, freq_hz=sft.f, waterfall=spec,
        orders=tuple(int(k) for k in orders), order_cuts=cuts, order1_peaks=tuple(peaks), window_s=nwin / fs,
    )
