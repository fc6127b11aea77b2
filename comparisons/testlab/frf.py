"""H1 frequency-response estimate with coherence from averaged hammer hits.

For each hit r with force f_r(t) and responses x_r(t) (one record each, boxcar window,
the whole record as one segment), the cross and auto spectra are estimated with
:func:`scipy.signal.csd` / :func:`scipy.signal.welch` and averaged over the hits:

    H1 = <S_fx> / <S_ff>,     gamma^2 = |<S_fx>|^2 / (<S_ff> <S_xx>).

H1 is unbiased by output noise (it averages out of S_fx), the test-lab default for
hammer tests. With one hit gamma^2 = 1 identically (no averaging, no information);
coherence says something from two hits on. A boxcar window suits transient records
that have decayed within the record (choose the record length so); a leaking record
biases damping upwards.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

__all__ = ["FrfError", "FrfEstimate", "h1_estimate", "half_sine_pulse", "add_measurement_noise"]


class FrfError(ValueError):
    """Bad input to the FRF estimate (shapes, sample rate, pulse)."""


@dataclass(frozen=True)
class FrfEstimate:
    """Averaged H1 FRFs of several outputs to one input.

    Attributes
    ----------
    freq_hz : (m,) frequencies, Hz (0 .. fs/2).
    h1 : (n_out, m) complex H1, output unit per N.
    coherence : (n_out, m) ordinary coherence gamma^2 in [0, 1].
    n_averages : number of hits averaged.
    sample_rate_hz : Hz.
    outputs : labels of the outputs (e.g. ``"rotor_end/horizontal"``), order of the first axis.
    input_label : label of the input (e.g. ``"tip/horizontal"``).
    """

    freq_hz: np.ndarray
    h1: np.ndarray
    coherence: np.ndarray
    n_averages: int
    sample_rate_hz: float
    outputs: tuple[str, ...]
    input_label: str

    def to_dict(self) -> dict:
        return {
            "freq_hz": self.freq_hz.tolist(),
            "h1_re": self.h1.real.tolist(),
            "h1_im": self.h1.imag.tolist(),
            "coherence": self.coherence.tolist(),
            "n_averages": self.n_averages,
            "sample_rate_hz": self.sample_rate_hz,
            "outputs": list(self.outputs),
            "input_label": self.input_label,
        }


def h1_estimate(force, responses, sample_rate_hz: float, *, outputs=None, input_label: str = "input") -> FrfEstimate:
    """H1 estimate and coherence from hits.

    Parameters
    ----------
    force : (n_hits, n_samples) force records, N.
    responses : (n_hits, n_out, n_samples) response records (any unit).
    sample_rate_hz : Hz.
    outputs : labels of the n_out outputs (default ``"out0"``, ...).
    input_label : label of the input.
    """
    f = np.asarray(force, dtype=float)
    x = np.asarray(responses, dtype=float)
    if f.ndim == 1:  # one hit: responses (n_out, n_samples)
        f, x = f[None], x[None] if x.ndim == 2 else x
    elif x.ndim == 2:  # several hits, one output: (n_hits, n_samples)
        x = x[:, None, :]
    if x.ndim != 3 or f.ndim != 2 or x.shape[0] != f.shape[0] or x.shape[2] != f.shape[1]:
        raise FrfError(f"force {f.shape} and responses {x.shape}: expected (hits, samples) and (hits, outputs, samples)")
    if not np.isfinite(sample_rate_hz) or sample_rate_hz <= 0:
        raise FrfError(f"sample_rate_hz = {sample_rate_hz!r}: must be > 0")
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(x))):
        raise FrfError("force / responses contain non-finite samples")
    n = f.shape[1]
    kw = dict(fs=sample_rate_hz, window="boxcar", nperseg=n, noverlap=0, detrend=False, axis=-1)
    freq, s_ff = signal.welch(f, **kw)
    _, s_xx = signal.welch(x, **kw)
    _, s_fx = signal.csd(f[:, None, :], x, **kw)
    s_ff, s_xx, s_fx = s_ff.mean(axis=0), s_xx.mean(axis=0), s_fx.mean(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        h1 = s_fx / s_ff[None, :]
        coh = np.abs(s_fx) ** 2 / (s_ff[None, :] * s_xx)
    coh = np.clip(np.nan_to_num(coh, nan=0.0), 0.0, 1.0)
    labels = tuple(outputs) if outputs is not None else tuple(f"out{i}" for i in range(x.shape[1]))
    if len(labels) != x.shape[1]:
        raise FrfError(f"outputs: {len(labels)} labels for {x.shape[1]} outputs")
    return FrfEstimate(freq, h1, coh, int(f.shape[0]), float(sample_rate_hz), labels, str(input_label))


def half_sine_pulse(t_s, duration_s: float, peak_n: float = 1.0, start_s: float = 0.0) -> np.ndarray:
    """Half-sine hammer pulse F(t) = peak sin(pi (t - start) / duration) on [start, start + duration].

    Its spectrum is flat within 10 % up to about 0.6 / duration (1 ms: ~600 Hz).
    """
    if not np.isfinite(duration_s) or duration_s <= 0:
        raise FrfError(f"duration_s = {duration_s!r}: must be > 0")
    t = np.asarray(t_s, dtype=float) - start_s
    inside = (t >= 0) & (t <= duration_s)
    return np.where(inside, peak_n * np.sin(np.pi * np.clip(t, 0, duration_s) / duration_s), 0.0)


def add_measurement_noise(x, noise_ratio: float, rng: np.random.Generator) -> np.ndarray:
    """x plus white Gaussian noise of standard deviation ``noise_ratio`` times each channel's RMS.

    The definition of ``rig.noise_ratio`` (:class:`physical_description.RigSpec`): channels are
    the last axis' records; a seeded ``rng`` (``np.random.default_rng(seed)``) makes it repeatable.
    """
    if not np.isfinite(noise_ratio) or noise_ratio < 0:
        raise FrfError(f"noise_ratio = {noise_ratio!r}: must be >= 0")
    a = np.asarray(x, dtype=float)
    rms = np.sqrt(np.mean(a**2, axis=-1, keepdims=True))
    return a + noise_ratio * rms * rng.standard_normal(a.shape)
