"""Test-lab signal processing shared by simulated and measured experiments (paper Sec. 2.2-2.3).

Pure functions on arrays (no plotting; :mod:`comparisons.report.figures` draws the payloads):

* :mod:`.frf` -- H1 FRF estimate with coherence from averaged hammer hits, and the
  half-sine hammer pulse;
* :mod:`.ema` -- modal parameters with sdypy-EMA (LSCF poles, automatic stabilisation-based
  pole selection per frequency band, LSFD constants);
* :mod:`.uff` -- universal file format dataset 58 (FRFs and time series) write / read via pyuff;
* :mod:`.orders` -- run-up order analysis: waterfall (ShortTimeFFT), window-averaged speed
  from the tachometer angle, order cuts, 1x peak; the 1x complex amplitude of a steady record
  (for the forced-response validation) and acceleration -> displacement.

Every payload carries ``sensors`` (``[{"name", "x_m"}]``) and ``directions``
(``["horizontal", "vertical"]``) where it has per-sensor arrays.
"""

from comparisons.testlab.ema import EmaError, IdentifiedMode, bands_around, identify_modes
from comparisons.testlab.frf import FrfError, FrfEstimate, add_measurement_noise, h1_estimate, half_sine_pulse
from comparisons.testlab.orders import OrderAnalysis, OrderError, acceleration_to_displacement, order_amplitude, order_analysis
from comparisons.testlab.uff import UffError, frf_to_records, read_uff58, records_to_frf, write_uff58

__all__ = [
    "EmaError", "IdentifiedMode", "bands_around", "identify_modes",
    "FrfError", "FrfEstimate", "add_measurement_noise", "h1_estimate", "half_sine_pulse",
    "OrderAnalysis", "OrderError", "acceleration_to_displacement", "order_amplitude", "order_analysis",
    "UffError", "frf_to_records", "read_uff58", "records_to_frf", "write_uff58",
]
