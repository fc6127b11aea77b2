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
:func:`linear_models.fem.modes_at_rest`.

Tap tests (:func:`calibrate_from_taptest`) measure the structure at rest with the rotor
standing at a blade angle psi0: its tilt inertia is then J_m + dM(psi0), not J_m, and the first
mode splits per plane. That calibration models the test configuration
(:func:`modes_at_blade_angle`) and fits one stiffness factor per plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from physical_description import Description, DescriptionError

from .fem import PLANES, structure_matrices
from .reduction import plane_modes
from .rotor import glider_at_rest

__all__ = ["CalibrationError", "CalibrationResult", "calibrate", "PARAMETERS", "FREQUENCY_RTOL",
           "RestMode", "modes_at_blade_angle", "TapTestCalibration", "calibrate_from_taptest"]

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


# ---------------------------------------------------------------------------------
# tap test: the structure at rest with the rotor at a blade angle
# ---------------------------------------------------------------------------------
#: Planes of the identified / model modes, in the order of the DOF blocks.
TAPTEST_PLANES = PLANES
#: root() on the log stiffness factors stops at this step size (relative factor precision).
TAPTEST_XTOL = 1e-13


@dataclass(frozen=True)
class RestMode:
    """A damped mode of the glider at rest with the rotor at a blade angle.

    Attributes
    ----------
    plane : ``"horizontal"`` or ``"vertical"``, the plane holding most of the mode's kinetic
        energy (mass-weighted diagonal plane blocks).
    frequency_hz : undamped natural frequency |lambda| / 2 pi, Hz (what LSCF reports).
    damping_ratio : -Re lambda / |lambda|.
    horizontal_fraction : share of the horizontal plane in that energy (1 or 0 at blade angles
        0 and 90 deg, where the planes decouple).
    """

    plane: str
    frequency_hz: float
    damping_ratio: float
    horizontal_fraction: float

    def to_dict(self) -> dict:
        return {"plane": self.plane, "frequency_hz": self.frequency_hz, "damping_ratio": self.damping_ratio,
                "horizontal_fraction": self.horizontal_fraction}


def modes_at_blade_angle(desc: Description, blade_angle_rad: float = 0.0, modes_per_plane: int = 1) -> tuple[RestMode, ...]:
    """The linear model's damped modes at rest (omega = 0) **with** dM(psi0), lowest first per plane.

    At rest the rotor adds J_m + dM(psi0) to the tip slopes (:func:`linear_models.rotor.glider_at_rest`),
    so at psi0 = 0 the horizontal first mode carries J_m + dJ and the vertical J_m - dJ: the
    pair splits although the tube is isotropic. Returned ordered horizontal modes first, then
    vertical, each ascending, ``modes_per_plane`` of each.
    """
    s = structure_matrices(desc)
    m, b, k = glider_at_rest(desc, blade_angle_rad, structure=s)
    n = m.shape[0]
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:, :n] = -np.linalg.solve(m, k)
    a[n:, n:] = -np.linalg.solve(m, b)
    lam, vec = np.linalg.eig(a)
    keep = lam.imag > 0
    lam, y = lam[keep], vec[:n, keep]
    n_h = sum(1 for i in range(2 * s.dofs.n_nodes) if s.dofs.free[i] >= 0)
    h, v = slice(0, n_h), slice(n_h, n)
    e_h = np.real(np.einsum("ij,ik,kj->j", y[h].conj(), m[h, h], y[h]))
    e_v = np.real(np.einsum("ij,ik,kj->j", y[v].conj(), m[v, v], y[v]))
    frac = e_h / (e_h + e_v)
    # the 2k lowest modes, k per plane, assigned to maximise the plane fractions (at 45 deg
    # the first pair is 50/50: the lower one is then called horizontal, by the rank tie-break)
    k_ = int(modes_per_plane)
    cand = np.argsort(np.abs(lam))[: 2 * k_]
    rank = np.arange(cand.size)[:, None] * 1e-9
    cost = np.hstack([np.repeat(-frac[cand][:, None], k_, 1) + rank, np.repeat(frac[cand][:, None] - 1, k_, 1)])
    rows, cols = optimize.linear_sum_assignment(cost)
    out = []
    for p, name in enumerate(TAPTEST_PLANES):
        sel = sorted((cand[r] for r, c in zip(rows, cols) if (c >= k_) == bool(p)), key=lambda i: abs(lam[i]))
        out += [RestMode(name, float(abs(lam[i]) / (2 * np.pi)), float(-lam[i].real / abs(lam[i])), float(frac[i]))
                for i in sel]
    return tuple(out)


@dataclass(frozen=True)
class TapTestCalibration:
    """Outcome of :func:`calibrate_from_taptest`.

    Attributes
    ----------
    description : the calibrated description.
    stiffness_factor_z : EI_z / EI_y of the calibrated description (absolute, the TOML key).
    stiffness_factor_y : factor on EI_y relative to the start description (see :data:`PARAMETERS`).
    horizontal_factor : factor on EI_z relative to the start description.
    blade_angle_deg : blade angle of the test configuration, deg.
    target_modes, model_modes_before, model_modes_after : first mode per calibrated plane.
    """

    description: Description
    stiffness_factor_z: float
    stiffness_factor_y: float
    horizontal_factor: float
    blade_angle_deg: float
    target_modes: tuple
    model_modes_before: tuple[RestMode, ...]
    model_modes_after: tuple[RestMode, ...]

    def to_dict(self) -> dict:
        return {
            "description": self.description.to_dict(),
            "stiffness_factor_z": self.stiffness_factor_z,
            "stiffness_factor_y": self.stiffness_factor_y,
            "horizontal_factor": self.horizontal_factor,
            "blade_angle_deg": self.blade_angle_deg,
            "target_modes": [dict(t) for t in self.target_modes],
            "model_modes_before": [m.to_dict() for m in self.model_modes_before],
            "model_modes_after": [m.to_dict() for m in self.model_modes_after],
        }


def _taptest_targets(modes) -> dict[str, float]:
    """Lowest identified frequency per plane from ``[{"plane", "frequency_hz", ...}]``."""
    targets: dict[str, float] = {}
    for i, md in enumerate(modes):
        try:
            plane, f = md["plane"], md["frequency_hz"]
        except (KeyError, TypeError) as exc:
            raise CalibrationError(f"modes[{i}] = {md!r}: needs keys 'plane' and 'frequency_hz'") from exc
        if plane not in TAPTEST_PLANES:
            raise CalibrationError(f"modes[{i}].plane = {plane!r}: must be one of {', '.join(TAPTEST_PLANES)}")
        if isinstance(f, bool) or not isinstance(f, (int, float)) or not math.isfinite(f) or f <= 0:
            raise CalibrationError(f"modes[{i}].frequency_hz = {f!r}: must be a finite number > 0")
        targets[plane] = min(float(f), targets.get(plane, math.inf))
    if not targets:
        raise CalibrationError("modes = []: no identified mode to calibrate to")
    return targets


def calibrate_from_taptest(desc: Description, modes, blade_angle_deg: float = 0.0) -> TapTestCalibration:
    """Calibrate the bending stiffness per plane to tap-test frequencies, modelling the test configuration.

    The model is the glider at rest with the rotor at the test's blade angle
    (:func:`modes_at_blade_angle`, dM(psi0) included), so the split of the first mode that the
    rotor's tilt inertia J_m -+ dJ causes is reproduced by the model and not read as support
    anisotropy. Unknowns: a factor on EI_z (horizontal) and one on EI_y (vertical, realised as
    for ``stiffness_factor_y``: E -> c E, stiffness_factor_z -> a stiffness_factor_z / c); one
    per plane present in ``modes`` (a missing plane keeps its factor 1). The equations
    f_model,p(a, c) = f_target,p for the lowest mode of each plane are solved by
    :func:`scipy.optimize.root` in the log factors (exact decoupling at 0 and 90 deg, weak
    coupling through dM(psi0) otherwise).

    Parameters
    ----------
    desc : the start description.
    modes : identified modes ``[{"plane", "frequency_hz", "damping_ratio"}, ...]``; per plane the
        lowest frequency is the first-mode target (damping ratios are not calibrated).
    blade_angle_deg : blade angle of the test, deg (0 = blades along horizontal y).

    Raises
    ------
    CalibrationError
        Bad modes, or the target not reached (the message names plane and frequencies).
    """
    if isinstance(blade_angle_deg, bool) or not isinstance(blade_angle_deg, (int, float)) \
            or not math.isfinite(blade_angle_deg):
        raise CalibrationError(f"blade_angle_deg = {blade_angle_deg!r}: must be a finite number")
    targets = _taptest_targets(modes)
    psi0 = math.radians(blade_angle_deg)
    planes = [p for p in TAPTEST_PLANES if p in targets]
    e, sz = desc.tube.youngs_modulus_pa, desc.tube.stiffness_factor_z

    def make(logs: np.ndarray) -> Description:
        fac = dict(zip(planes, np.exp(logs)))
        a, c = fac.get("horizontal", 1.0), fac.get("vertical", 1.0)
        try:
            return desc.with_tube(youngs_modulus_pa=e * c, stiffness_factor_z=sz * a / c)
        except DescriptionError as exc:
            raise CalibrationError(f"tap-test calibration left the valid range: {exc}") from exc

    def first(d: Description) -> dict[str, RestMode]:
        return {m.plane: m for m in modes_at_blade_angle(d, psi0)}

    def resid(logs: np.ndarray) -> np.ndarray:
        got = first(make(logs))
        return np.array([got[p].frequency_hz / targets[p] - 1.0 for p in planes])

    sol = optimize.root(resid, np.zeros(len(planes)), method="hybr", options={"xtol": TAPTEST_XTOL})
    d = make(sol.x)
    after = first(d)
    for p in planes:
        if abs(after[p].frequency_hz - targets[p]) > FREQUENCY_RTOL * targets[p]:
            raise CalibrationError(
                f"tap-test calibration: {p} first mode {after[p].frequency_hz:.9g} Hz, target {targets[p]:.9g} Hz "
                f"not reached ({sol.message})")
    fac = dict(zip(planes, np.exp(sol.x)))
    before = first(desc)
    return TapTestCalibration(
        description=d, stiffness_factor_z=float(d.tube.stiffness_factor_z),
        stiffness_factor_y=float(fac.get("vertical", 1.0)), horizontal_factor=float(fac.get("horizontal", 1.0)),
        blade_angle_deg=float(blade_angle_deg),
        target_modes=tuple({"plane": p, "frequency_hz": targets[p]} for p in planes),
        model_modes_before=tuple(before[p] for p in planes), model_modes_after=tuple(after[p] for p in planes),
    )
