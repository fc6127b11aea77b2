"""H1 FRF estimate and sdypy-EMA identification on signals with closed-form modal parameters."""

from __future__ import annotations

import numpy as np
import pytest

from comparisons.testlab import EmaError, FrfError, h1_estimate, half_sine_pulse, identify_modes

FS_HZ = 2048.0
RECORD_S = 8.0           # the slowest mode decays by exp(-18) within the record: no leakage
FN_HZ = np.array([18.3, 21.9])
ZETA = np.array([0.02, 0.015])
PHI = np.array([[1.0, 0.6], [0.5, -0.8]])   # mode shapes at (drive point, cross point)
N_HITS = 5
NOISE_RATIO = 0.01
# Identification from the noisy averaged H1 (1 % output noise, 5 hits): measured errors
# ~1e-5 in frequency and ~0.1 % in damping; accepted: 0.1 % / 5 % of the model (10x / 50x the measured).
FREQ_RTOL = 1e-3
DAMPING_RTOL = 0.05
# LSFD modal constants vs the closed form phi_i phi_j / (2 i omega_d): 2 % (the residue is
# sensitive to noise and the residual terms; measured ~0.1 %).
CONSTANT_RTOL = 0.02
# A noise-free rational SDOF receptance is in LSCF's model class: exact to the solver's
# round-off and the stabilisation tolerance (measured ~1e-7).
SDOF_RTOL = 1e-4
# H1 of noise-free records is the DFT of the sampled impulse response (rectangle-rule
# convolution): against the continuous FRF that adds a nearly constant offset ~ h'(0) / (2 fs^2),
# measured 1.4e-5 of the peak |H|; compared relative to the peak, 1e-3 bounds it.
H1_RTOL = 1e-3
#: Without noise every hit is the same record scaled, so coherence is 1 up to round-off of the
#: averaged cross and auto spectra (~1e-15 relative; 1e-9 leaves room for the FFT sums).
NOISE_FREE_COHERENCE_ATOL = 1e-9


def _hits(noise_ratio=NOISE_RATIO, seed=11):
    t = np.arange(int(FS_HZ * RECORD_S)) / FS_HZ
    wn = 2 * np.pi * FN_HZ
    wd = wn * np.sqrt(1 - ZETA**2)
    h = np.array([sum(PHI[o, r] * PHI[0, r] / wd[r] * np.exp(-ZETA[r] * wn[r] * t) * np.sin(wd[r] * t)
                      for r in range(2)) for o in range(2)])
    rng = np.random.default_rng(seed)
    forces, resp = [], []
    for i in range(N_HITS):
        f = half_sine_pulse(t, 1e-3, 100.0 * (1 + 0.1 * i), start_s=0.01)
        x = np.array([np.convolve(f, h[o])[: t.size] / FS_HZ for o in range(2)])
        x += noise_ratio * x.std(axis=1, keepdims=True) * rng.standard_normal(x.shape)
        forces.append(f)
        resp.append(x)
    return np.array(forces), np.array(resp)


def _closed_form_frf(f_hz):
    w = 2 * np.pi * f_hz
    wn = 2 * np.pi * FN_HZ
    return np.array([sum(PHI[o, r] * PHI[0, r] / (wn[r] ** 2 - w**2 + 2j * ZETA[r] * wn[r] * w) for r in range(2))
                     for o in range(2)])


def test_h1_matches_closed_form_and_coherence_is_one_without_noise():
    f, x = _hits(noise_ratio=0.0)
    e = h1_estimate(f, x, FS_HZ, outputs=["drive", "cross"], input_label="hammer")
    band = (e.freq_hz > 2) & (e.freq_hz < 50)
    ref = _closed_form_frf(e.freq_hz[band])
    np.testing.assert_allclose(e.h1[:, band], ref, rtol=0, atol=H1_RTOL * np.max(np.abs(ref)),
                               err_msg="H1 vs closed-form receptance")
    np.testing.assert_allclose(e.coherence[:, band], 1.0, atol=NOISE_FREE_COHERENCE_ATOL, err_msg="noise-free coherence")
    assert e.n_averages == N_HITS and e.to_dict()["outputs"] == ["drive", "cross"]


def test_noise_lowers_coherence_off_resonance():
    f, x = _hits()
    e = h1_estimate(f, x, FS_HZ)
    i_res = np.argmin(np.abs(e.freq_hz - FN_HZ[0]))
    i_anti = np.argmin(np.abs(e.freq_hz - 300.0))  # far above: tiny response, noise dominates
    assert e.coherence[0, i_res] > 0.99 > e.coherence[0, i_anti]


def test_ema_recovers_frequencies_damping_and_constants():
    f, x = _hits()
    e = h1_estimate(f, x, FS_HZ)
    modes = identify_modes(e.freq_hz, e.h1, [(16.0, 20.0), (20.0, 24.0)], planes=["a", "b"])
    np.testing.assert_allclose([m.frequency_hz for m in modes], FN_HZ, rtol=FREQ_RTOL, err_msg="EMA frequencies")
    np.testing.assert_allclose([m.damping_ratio for m in modes], ZETA, rtol=DAMPING_RTOL, err_msg="EMA damping")
    wd = 2 * np.pi * FN_HZ * np.sqrt(1 - ZETA**2)
    for r, m in enumerate(modes):
        ref = PHI[:, r] * PHI[0, r] / (2j * wd[r])
        np.testing.assert_allclose(m.modal_constants, ref, rtol=CONSTANT_RTOL, atol=CONSTANT_RTOL * abs(ref[0]),
                                   err_msg=f"LSFD constants of mode {r}")
    assert modes[0].to_dict()["plane"] == "a" and modes[0].n_stable > 3


def test_sdof_identified():
    """A single mode (the cross term removed): the identification does not need a second pole."""
    f_hz = np.arange(0, 200, 0.125)
    wn, z = 2 * np.pi * 40.0, 0.03
    w = 2 * np.pi * f_hz
    h = 1.0 / (wn**2 - w**2 + 2j * z * wn * w)
    (m,) = identify_modes(f_hz, h[None], [(35.0, 45.0)])
    np.testing.assert_allclose(m.frequency_hz, 40.0, rtol=SDOF_RTOL, err_msg="noise-free SDOF frequency")
    np.testing.assert_allclose(m.damping_ratio, z, rtol=SDOF_RTOL, err_msg="noise-free SDOF damping")


def test_errors_name_the_problem():
    f_hz = np.arange(0, 200, 0.125)
    h = 1.0 / ((2 * np.pi * 40) ** 2 - (2 * np.pi * f_hz) ** 2 + 2j * 0.03 * (2 * np.pi * 40) * 2 * np.pi * f_hz)
    with pytest.raises(EmaError, match="no stable pole in the band 100-110"):
        identify_modes(f_hz, h[None], [(100.0, 110.0)])
    with pytest.raises(EmaError, match="bands_hz"):
        identify_modes(f_hz, h[None], [(0.0, 10.0)])
    with pytest.raises(FrfError, match="sample_rate_hz"):
        h1_estimate(np.zeros((2, 64)), np.zeros((2, 1, 64)), 0.0)
    with pytest.raises(FrfError, match="expected"):
        h1_estimate(np.zeros((2, 64)), np.zeros((3, 1, 64)), FS_HZ)


# Sample standard deviation of 1e5 Gaussian samples: relative standard error 1/sqrt(2N) = 0.22 %;
# 1 % is > 4 sigma.
NOISE_STD_RTOL = 0.01


def test_measurement_noise_is_relative_to_each_channel_rms_and_seeded():
    from comparisons.testlab import add_measurement_noise

    t = np.arange(100_000) / FS_HZ
    x = np.vstack([1e-3 * np.sin(2 * np.pi * 20 * t), 1e-6 * np.cos(2 * np.pi * 7 * t)])
    y = add_measurement_noise(x, 0.05, np.random.default_rng(5))
    rms = np.sqrt(np.mean(x**2, axis=1))
    np.testing.assert_allclose(np.std(y - x, axis=1), 0.05 * rms, rtol=NOISE_STD_RTOL, err_msg="noise std per channel")
    assert np.array_equal(y, add_measurement_noise(x, 0.05, np.random.default_rng(5)))
    with pytest.raises(FrfError, match="noise_ratio = -0.1"):
        add_measurement_noise(x, -0.1, np.random.default_rng(0))


def test_identification_keeps_the_callers_matplotlib_backend():
    """A library call must not switch the process's backend (sdypy is imported under the caller's)."""
    import subprocess
    import sys

    code = ("import matplotlib; matplotlib.use('svg'); from comparisons.testlab.ema import _sdypy; _sdypy(); "
            "import matplotlib.pyplot as plt; print(matplotlib.get_backend())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         cwd=__import__("pathlib").Path(__file__).resolve().parents[1])
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().lower() == "svg", out.stdout
