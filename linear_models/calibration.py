"""Calibrate one tube parameter so that a natural frequency at rest hits a measured value.

Parameters
----------
``wall_thickness_m``
    The tube wall thickness; the target is the ``mode``-th natural frequency overall
    (both planes, ascending; for the isotropic tube mode 0 and 1 are the degenerate pair).
``stiffness_factor_z``
    EI_z / EI_y: stiffens the horizontal plane only; the target is the ``mode``-th
    horizontal-plane frequency.
``stiffness_factor_y``
    A factor c on EI_y (the vertical plane) relative to ``desc``. The description has no
    such key, so it is realised as E -> c E and stiffness_factor_z -> stiffness_factor_z / c,
    which keeps EI_z = stiffness_factor_z E I (and every horizontal frequency) unchanged.
    The target is the ``mode``-th vertical-plane frequency. The reported value is c.

Frequencies are those of the undamped structure at rest (rotor locked, dJ = 0), i.e. of
:func:`linear_models.fem.modes_at_rest`, the quantity measured in the paper's FRF tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from physical_description import Description, DescriptionError

from .reduction import plane_modes

__all__ = ["CalibrationError", "CalibrationResult", "calibrate", "PARAMETERS", "FREQUENCY_RTOL"]

PARAMETERS = ("wall_thickness_m", "stiffness_factor_z", "stiffness_factor_y")
# brentq stops when the parameter is known to this relative precision; the frequency is
# then within ~1e-13 relative of the target (it depends smoothly, ~sqrt, on the parameter).
PARAMETER_RTOL = 1e-13
# Achieved frequencies further than this from the target (relative) raise: guards a
# non-monotone / discontinuous frequency (mode switching) inside the bracket.
FREQUENCY_RTOL = 1e-9
# Samples of the parameter range (log spaced) used to find a bracket.
_N_SCAN = 41
# Validation windows of the description (physical_description._PLAUSIBLE).
_E_RANGE = (1.0e6, 1.0e13)
_SZ_RANGE = (1.0e-3, 1.0e3)


class CalibrationError(ValueError):
    """The target frequency cannot be reached by the parameter within its valid range."""


@dataclass(frozen=True)
class CalibrationResult:
    """Outcome of :func:`calibrate`.

    Attributes
    ----------
    parameter : the calibrated parameter name.
    value : calibrated value (m for the wall thickness, dimensionless otherwise).
    description : the calibrated :class:`Description`.
    target_frequency_hz, achieved_frequency_hz : Hz.
    mode : mode index (overall for the wall thickness, within the plane otherwise).
    iterations : brentq iterations.
    function_calls : frequency evaluations including the bracket scan.
    """

    parameter: str
    value: float
    description: Description
    target_frequency_hz: float
    achieved_frequency_hz: float
    mode: int
    iterations: int
    function_calls: int

    def to_dict(self) -> dict:
        return {
            "parameter": self.parameter,
            "value": float(self.value),
            "description": self.description.to_dict(),
            "target_frequency_hz": float(self.target_frequency_hz),
            "achieved_frequency_hz": float(self.achieved_frequency_hz),
            "mode": int(self.mode),
            "iterations": int(self.iterations),
            "function_calls": int(self.function_calls),
        }


def _setup(desc: Description, parameter: str):
    t = desc.tube
    if parameter == "wall_thickness_m":
        lo, hi = 1.0e-6, 0.5 * t.outer_diameter_m

        def make(x):
            return desc.with_tube(wall_thickness_m=float(x))

        return lo, hi, make, None
    if parameter == "stiffness_factor_z":

        def make(x):
            return desc.with_tube(stiffness_factor_z=float(x))

        return _SZ_RANGE[0], _SZ_RANGE[1], make, 0
    if parameter == "stiffness_factor_y":
        e, sz = t.youngs_modulus_pa, t.stiffness_factor_z
        lo = max(_E_RANGE[0] / e, sz / _SZ_RANGE[1])
        hi = min(_E_RANGE[1] / e, sz / _SZ_RANGE[0])

        def make(x):
            return desc.with_tube(youngs_modulus_pa=e * float(x), stiffness_factor_z=sz / float(x))

        return lo, hi, make, 1
    raise CalibrationError(f"parameter = {parameter!r}: must be one of {', '.join(PARAMETERS)}")


def _frequency(d: Description, plane: int | None, mode: int) -> float:
    pm = plane_modes(d)
    f = np.sort(np.concatenate(pm.frequencies_hz)) if plane is None else pm.frequencies_hz[plane]
    if mode >= f.size:
        raise CalibrationError(f"mode = {mode}: the mesh has only {f.size} modes")
    return float(f[mode])


def calibrate(desc: Description, parameter: str, target_frequency_hz: float, mode: int = 0,
              bounds: tuple[float, float] | None = None) -> CalibrationResult:
    """Find the parameter value for which the chosen natural frequency equals the target.

    Parameters
    ----------
    desc : physical description (start point; all other values kept).
    parameter : ``"wall_thickness_m"``, ``"stiffness_factor_z"`` or ``"stiffness_factor_y"``.
    target_frequency_hz : target natural frequency at rest, Hz.
    mode : mode index (overall for the wall thickness, per plane for stiffness factors).
    bounds : optional search interval; default the parameter's validation range
        (wall thickness 1e-6 m .. outer radius; factors such that E and
        stiffness_factor_z stay in their plausible windows).

    Raises
    ------
    CalibrationError
        If the target is not bracketed on the range; the message names the parameter,
        the range and the frequencies at its ends.

    Examples
    --------
    >>> from physical_description import default_description
    >>> r = calibrate(default_description(), "wall_thickness_m", 19.75)
    >>> round(r.value * 1e3, 6)
    1.924768
    """
    if not (isinstance(target_frequency_hz, (int, float)) and math.isfinite(target_frequency_hz)
            and target_frequency_hz > 0):
        raise CalibrationError(f"target_frequency_hz = {target_frequency_hz!r}: must be a finite number > 0")
    if isinstance(mode, bool) or not isinstance(mode, (int, np.integer)) or mode < 0:
        raise CalibrationError(f"mode = {mode!r}: must be an integer >= 0")
    lo, hi, make, plane = _setup(desc, parameter)
    if bounds is not None:
        lo, hi = max(lo, float(bounds[0])), min(hi, float(bounds[1]))
    if not lo < hi:
        raise CalibrationError(f"{parameter}: empty search range [{lo:.6g}, {hi:.6g}]")
    calls = 0

    def g(x):
        nonlocal calls
        calls += 1
        try:
            return _frequency(make(x), plane, int(mode)) - target_frequency_hz
        except DescriptionError as exc:
            raise CalibrationError(f"{parameter} = {x!r}: invalid description ({exc})") from exc

    # the outer radius itself is a solid rod, admissible; stay a hair inside for safety
    xs = np.geomspace(lo, hi * (1 - 1e-12), _N_SCAN)
    gs = np.array([g(x) for x in xs])
    brackets = [i for i in range(xs.size - 1) if gs[i] == 0.0 or gs[i] * gs[i + 1] < 0.0]
    if not brackets:
        raise CalibrationError(
            f"{parameter}: target {target_frequency_hz:.6g} Hz (mode {mode}) not bracketed on "
            f"[{xs[0]:.6g}, {xs[-1]:.6g}] (frequencies {gs.min() + target_frequency_hz:.6g} .. "
            f"{gs.max() + target_frequency_hz:.6g} Hz)"
        )
    # several roots (non-monotone): take the one nearest the current value
    cur = {"wall_thickness_m": desc.tube.wall_thickness_m, "stiffness_factor_z": desc.tube.stiffness_factor_z,
           "stiffness_factor_y": 1.0}[parameter]
    i = min(brackets, key=lambda j: abs(math.log(xs[j] * xs[j + 1]) / 2 - math.log(cur)))
    if gs[i] == 0.0:
        x, iters = float(xs[i]), 0
    else:
        x, info = optimize.brentq(g, xs[i], xs[i + 1], xtol=1e-300, rtol=PARAMETER_RTOL, full_output=True)
        iters = info.iterations
    d = make(x)
    f = _frequency(d, plane, int(mode))
    if abs(f - target_frequency_hz) > FREQUENCY_RTOL * target_frequency_hz:
        raise CalibrationError(
            f"{parameter}: brentq ended at {x!r} with {f:.9g} Hz, not the target {target_frequency_hz:.9g} Hz "
            "(frequency discontinuous in the bracket?)"
        )
    return CalibrationResult(parameter, float(x), d, float(target_frequency_hz), f, int(mode), int(iters), calls)
