"""Independent check of the tube discretisation: Exudyn beam elements vs a same-mesh linear periodic model.

The GenericODE2 validation (:mod:`comparisons.harness.validation`) shares the Euler-Bernoulli
matrices of :mod:`linear_models.fem` between both sides. Here the tube is Exudyn's own
``ObjectBeamGeometricallyExact`` (``ModelOptions(tube="beam_elements")``): shear-flexible,
linear interpolation, converging to a first frequency ~0.6 % *below* Euler-Bernoulli.
Because the unstable exponent is very sensitive to frequency (1 % -> ~8 %), it is compared
not with the 3-element model but with a linear periodic model built on the *same* mesh and
physics:

* M, K (and D of the lumped lateral dashpots) of the beam tube come from Exudyn's
  linearisation at rest with the rotor locked (:func:`mbs_models.exudyn_model.beam_tube_linearization`)
  on all lateral coordinates (fem ordering: horizontal plane first, per node (disp, slope),
  sleeve displacements removed). Its ``mass`` already contains the rotor mass on the tip
  displacements and J_m on the tip slopes; its slopes are already in beam convention
  (v' = r_z, w' = -r_y), so the rotor terms G, dM_1, dG_1 of
  :func:`linear_models.rotor.rotor_terms` go on ``tip_slopes`` unchanged.
* The element's section damping is zero; both sides share exactly the lumped dashpots
  (N s/m, both lateral directions at every non-sleeve node).

The multibody runs start in a random real combination of the low Floquet modes of the
same-mesh model (monodromy eigenvectors at t = 0, given in the tube's lateral coordinates),
so the ~34 shear-dominated modes per plane above 12 kHz of the linear element (practically
undamped: the dashpots hardly move them) are not excited; ERA is then run with the model
order fixed to the number of excited modes, and the Hankel singular-value gap at that
order is reported (``hankel_gap``: s_r / s_{r+1}; ~1e4 measured, the next singular values
being the model/integration mismatch). Those modes are part of the linear model and have Re rho ~ -1e-3 ..
-0.6 1/s; they are reported (``predicted_max_real_all_1_s``) but the judged leading exponent
is taken over the Floquet modes whose eigenvector lies mainly (> 50 % modal energy) in the
bending modes at rest below ``judged_band_hz``.

The multibody side identifies multipliers with ERA (:func:`mbs_models.identification.identify_from_outputs`)
from the 10 lateral channels at the fem nodes (sleeve slopes, tip displacement and slope per
plane) sampled once per T_P, at two step sizes, and Richardson-extrapolates (h^2).
Everything here is pure: frozen dataclasses with ``to_dict()``.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from typing import Any, Callable, Sequence

import numpy as np
from scipy import linalg

from physical_description import Description

from comparisons.results.jsonio import cplx
from comparisons.harness.validation import extrapolate_exponents
from comparisons.harness.verdicts import judge_leading_exponent

__all__ = [
    "BeamCheckError",
    "DEFAULT_DASHPOT_N_S_M",
    "DEFAULT_STABLE_SPEED_RPM",
    "BeamCheckTolerances",
    "BeamElementConvergenceRow",
    "BeamElementConvergence",
    "UnstableBand",
    "SpeedCheck",
    "SPEED_CHECK_JSON_NAMES",
    "with_current_names",
    "BeamCheckResult",
    "beam_linear_system",
    "first_mode_damping_ratio",
    "beam_convergence",
    "unstable_band",
    "beam_element_check",
]


class BeamCheckError(ValueError):
    """Bad input to the beam-element check (speeds, step counts, no unstable band found)."""


#: Lumped lateral dashpot per non-sleeve node and direction, N s/m. Measured on the
#: 24-element tube: zeta_1 = 2.44e-3 per N s/m, so 6 N s/m gives zeta_1 = 1.47 % (mode 2:
#: 1.8 %) and Re rho_1 ~ -1.8 1/s at stable speeds, while the band stays open
#: (max Re rho ~ 0.70 1/s at 1300 rpm).
DEFAULT_DASHPOT_N_S_M = 6.0
#: A clearly stable speed below the band (the paper's Fig. 7 speed).
DEFAULT_STABLE_SPEED_RPM = 1125.0
#: Window searched for the unstable band of the same-mesh model (the 3-element EB model's
#: band is 1291.6-1306.9 rpm; the shear-flexible tube's lies within a few % of it).
DEFAULT_BAND_SEARCH_RPM = (1200.0, 1400.0)
#: Grid points of the bracketing scan in the search window (10 rpm spacing; the band of the
#: 24-element tube with 6 N s/m is ~45 rpm wide).
DEFAULT_BAND_GRID_POINTS = 21
#: Hill harmonics of the band search (the stability map's robust selection); 2 agrees with
#: a converged Floquet exponent to 1e-8 1/s at 1300 rpm on the 24-element tube (see UnstableBand).
BAND_HILL_HARMONICS = 2
#: Floquet steps per period of the reported prediction: levels 128/256/512, measured
#: multiplier error estimate 7e-11 at 1300 rpm on the 24-element tube (kappa = rho(A) T
#: ~ 2700 from the 18.6 kHz shear modes), leading exponent unchanged to 1e-8 vs 1024.
PREDICTION_FLOQUET_STEPS = 512
#: Bending modes at rest below this frequency are the "low" modes: they are excited in the
#: multibody runs, and Floquet modes mainly in their span are judged. 200 Hz keeps the
#: first four bending modes per plane (19.7, 91, 122, 158 Hz); the next is at 350 Hz.
DEFAULT_JUDGED_BAND_HZ = 200.0
#: Floquet eigenvectors with more than this fraction of modal energy in the low modes
#: count as low modes.
LOW_MODE_ENERGY_FRACTION = 0.5
#: Largest multiplier distance accepted for an identified/predicted pair (ERA noise or
#: integration-error modes farther than this from every prediction stay unmatched).
MATCH_MAX_MULTIPLIER_DISTANCE = 0.05


@dataclass(frozen=True)
class BeamCheckTolerances:
    """Acceptance limits (1/s).

    leading_exponent_1_s : |Re rho_lead(MBS) - Re rho_lead(same-mesh Floquet)|, the same
        limit as ``validate``'s leading exponent (10x the measured identification error).
    marginal_1_s : the identification's sign resolution, 1/s (the JSON name is kept), as
        ``validate``'s (:class:`comparisons.harness.validation.Tolerances`): both stability
        words are :func:`linear_models.stability.classify` at the speed's T_P, and where the
        predicted leading |Re rho| is <= this the identification cannot tell stable from
        unstable, so the words are not compared (``predicted_stable`` None).
    """

    leading_exponent_1_s: float = 1e-3
    marginal_1_s: float = 1e-3

    def to_dict(self) -> dict:
        return asdict(self)


# --------------------------------------------------------------------------- linear side
def _linearization(desc: Description, n_elements: int, dashpot: float):
    from mbs_models.exudyn_model import beam_tube_linearization

    if not (math.isfinite(dashpot) and dashpot >= 0.0):
        raise BeamCheckError(f"dashpot = {dashpot!r} N s/m: must be finite and >= 0")
    return beam_tube_linearization(desc, int(n_elements), lateral_dashpot_n_s_m=float(dashpot))


def _system_from_lin(desc: Description, lin, speed_rpm: float, rotor_angle_rad: float = 0.0):
    from linear_models.periodic import PeriodicSystem
    from linear_models.rotor import rotor_terms, speed_rad_s

    if not (math.isfinite(speed_rpm) and speed_rpm > 0.0):
        raise BeamCheckError(f"speed_rpm = {speed_rpm!r}: must be finite and > 0")
    r = rotor_terms(desc, speed_rad_s(speed_rpm), lin.n_dof, lin.tip_slopes, rotor_angle_rad)
    return PeriodicSystem(
        r.parameter_frequency,
        mass={0: lin.mass, 1: r.mass_1},
        damping={0: lin.damping + r.gyroscopic, 1: r.damping_1},
        stiffness={0: lin.stiffness},
    )


def beam_linear_system(desc: Description, speed_rpm: float, n_elements: int = 24,
                       dashpot: float = DEFAULT_DASHPOT_N_S_M, *, rotor_angle_rad: float = 0.0):
    """Same-mesh linear periodic model of the beam-element tube with the rotor.

    ``(M + dM(t)) y'' + (D + G + dG(t)) y' + K y = 0`` on the lateral coordinates of
    :func:`mbs_models.exudyn_model.beam_tube_linearization` (M includes the rotor mass and
    J_m, D the lumped dashpots), G, dM_1, dG_1 of :func:`linear_models.rotor.rotor_terms` on
    its tip slopes (already beam convention v', w').

    Parameters
    ----------
    desc : physical description.
    speed_rpm : rotor speed, rpm (> 0).
    n_elements : number of ``ObjectBeamGeometricallyExact`` elements.
    dashpot : lumped lateral dashpot per non-sleeve node and direction, N s/m (>= 0).
    rotor_angle_rad : psi_0 (the exponents do not depend on it).

    Returns
    -------
    linear_models.periodic.PeriodicSystem
    """
    return _system_from_lin(desc, _linearization(desc, n_elements, dashpot), speed_rpm, rotor_angle_rad)


def _rest_modes(lin) -> tuple[np.ndarray, np.ndarray]:
    """Undamped modes at rest (rotor locked, dJ = 0): frequencies (Hz), mass-normalised shapes."""
    lam, phi = linalg.eigh(lin.stiffness, lin.mass)
    return np.sqrt(np.clip(lam, 0.0, None)) / (2 * np.pi), phi


def first_mode_damping_ratio(desc: Description, n_elements: int = 24,
                             dashpot: float = DEFAULT_DASHPOT_N_S_M) -> float:
    """Modal damping ratio phi_1^T D phi_1 / (2 omega_1) of the first mode at rest (no rotor spin)."""
    return _first_mode_zeta(_linearization(desc, n_elements, dashpot))


def _first_mode_zeta(lin) -> float:
    f, phi = _rest_modes(lin)
    return float(phi[:, 0] @ lin.damping @ phi[:, 0] / (2 * 2 * np.pi * f[0]))


# --------------------------------------------------------------------------- convergence
@dataclass(frozen=True)
class BeamElementConvergenceRow:
    """First two bending frequencies (horizontal plane) of the beam-element tube at rest, Hz."""

    n_elements: int
    n_dof: int
    f1_hz: float
    f2_hz: float

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class BeamElementConvergence:
    """f1, f2 of the beam-element tube vs n_elements, with the converged Euler-Bernoulli values.

    rows : ascending n_elements.
    euler_bernoulli_f1_hz, euler_bernoulli_f2_hz : :func:`linear_models.fem.modes_at_rest`
        with ``elements_per_span`` = ``euler_bernoulli_elements_per_span``.
    extrapolated_f1_hz : Richardson (h^2) limit from the two finest meshes.
    """

    rows: tuple[BeamElementConvergenceRow, ...]
    euler_bernoulli_elements_per_span: int
    euler_bernoulli_f1_hz: float
    euler_bernoulli_f2_hz: float
    extrapolated_f1_hz: float

    def to_dict(self) -> dict:
        return {
            "rows": [r.to_dict() for r in self.rows],
            "euler_bernoulli_elements_per_span": self.euler_bernoulli_elements_per_span,
            "euler_bernoulli_f1_hz": self.euler_bernoulli_f1_hz,
            "euler_bernoulli_f2_hz": self.euler_bernoulli_f2_hz,
            "extrapolated_f1_hz": self.extrapolated_f1_hz,
        }


def _horizontal_frequencies(lin) -> np.ndarray:
    n_h = len(lin.labels) // 2
    lam = linalg.eigh(lin.stiffness[:n_h, :n_h], lin.mass[:n_h, :n_h], eigvals_only=True)
    return np.sqrt(np.clip(lam, 0.0, None)) / (2 * np.pi)


def beam_convergence(desc: Description, n_elements: Sequence[int] = (6, 12, 24, 48), *,
                     euler_bernoulli_elements_per_span: int = 16) -> BeamElementConvergence:
    """Mesh convergence of f1, f2 of the beam-element tube (rotor locked, dJ = 0, undamped)."""
    from linear_models.fem import modes_at_rest
    from mbs_models.identification import richardson

    ns = sorted(int(n) for n in n_elements)
    if len(ns) < 2:
        raise BeamCheckError(f"n_elements = {n_elements!r}: need at least two meshes")
    rows = []
    for n in ns:
        lin = _linearization(desc, n, 0.0)
        f = _horizontal_frequencies(lin)
        rows.append(BeamElementConvergenceRow(n_elements=n, n_dof=lin.n_dof, f1_hz=float(f[0]), f2_hz=float(f[1])))
    eb = modes_at_rest(desc.with_tube(elements_per_span=int(euler_bernoulli_elements_per_span)))
    f_eb = np.asarray(eb.natural_frequencies_hz)[np.asarray(eb.planes) == 0]
    a, b = rows[-2], rows[-1]
    ext = richardson(a.f1_hz, b.f1_hz, 1.0 / a.n_elements, 1.0 / b.n_elements, order=2)
    return BeamElementConvergence(rows=tuple(rows), euler_bernoulli_elements_per_span=int(euler_bernoulli_elements_per_span),
                            euler_bernoulli_f1_hz=float(f_eb[0]), euler_bernoulli_f2_hz=float(f_eb[1]),
                            extrapolated_f1_hz=float(ext))


# --------------------------------------------------------------------------- band search
@dataclass(frozen=True)
class UnstableBand:
    """Unstable band of the same-mesh linear model, rpm (edges where the map's max Re rho crosses its threshold).

    method, harmonics : the stability-map method used for grid and edges (Hill with the
        map's robust selection; measured on the 24-element tube with 6 N s/m at 1300 rpm:
        Hill (2 harmonics) 0.69675094 1/s vs Floquet at 5120 steps 0.69675094 1/s, in 0.6 s
        instead of 150 s; Floquet at 128 steps, used before, gave 0.69674115).
    """

    lower_rpm: float
    upper_rpm: float
    centre_rpm: float
    search_rpm: tuple[float, float]
    grid_points: int
    method: str
    harmonics: int
    wall_time_s: float

    def to_dict(self) -> dict:
        d = asdict(self)
        d["search_rpm"] = list(self.search_rpm)
        return d


@dataclass(frozen=True)
class _SameMeshBuilder:
    """``system_builder`` for :mod:`linear_models.stability_map`: the same-mesh model at a speed (picklable)."""

    lin: Any

    def __call__(self, desc: Description, speed_rpm: float, **_: Any):
        return _system_from_lin(desc, self.lin, speed_rpm)


def unstable_band(desc: Description, n_elements: int = 24, dashpot: float = DEFAULT_DASHPOT_N_S_M, *,
                  search_rpm: tuple[float, float] = DEFAULT_BAND_SEARCH_RPM,
                  grid_points: int = DEFAULT_BAND_GRID_POINTS, xtol_rpm: float = 0.05,
                  harmonics: int = BAND_HILL_HARMONICS) -> UnstableBand:
    """The first unstable band in ``search_rpm``, by :func:`linear_models.stability_map.stability_map`.

    One map row (the description's own zeta and dJ) on a grid of ``grid_points`` speeds with
    the same-mesh model as ``system_builder``; edges refined by the map (Brent, ``xtol_rpm``).
    Needs dashpots: without damping the stable side is marginal (Re rho = 0 up to round-off)
    and the map's threshold cannot place an edge.
    """
    from linear_models.stability_map import stability_map

    t0 = time.perf_counter()
    if not dashpot > 0:
        raise BeamCheckError(f"dashpot = {dashpot!r} N s/m: the band search needs dashpots > 0 (an undamped "
                             "model is marginal outside the band)")
    lo, hi = (float(x) for x in search_rpm)
    if not (0 < lo < hi) or grid_points < 3:
        raise BeamCheckError(f"search_rpm = {search_rpm!r}, grid_points = {grid_points!r}: need 0 < lo < hi, >= 3 points")
    lin = _linearization(desc, n_elements, dashpot)
    grid = np.linspace(lo, hi, int(grid_points))
    smap = stability_map(desc, damping_ratios=[desc.damping.modal_damping_ratio], asymmetry_factors=[1.0],
                         speeds_rpm=grid, method="hill", harmonics=int(harmonics), refine_edges=True,
                         edge_tol_rpm=float(xtol_rpm), system_builder=_SameMeshBuilder(lin))
    if smap.failures:
        raise BeamCheckError(f"band search failed: {smap.failures[0].to_dict()}")
    bands = smap.unstable_bands_rpm[0][0]
    if not bands:
        raise BeamCheckError(f"no unstable band found in {search_rpm} rpm")
    a, b = bands[0]
    if a <= lo or b >= hi:
        raise BeamCheckError(f"unstable band reaches the edge of the search window {search_rpm} rpm; widen it")
    return UnstableBand(lower_rpm=float(a), upper_rpm=float(b), centre_rpm=0.5 * (a + b), search_rpm=(lo, hi),
                        grid_points=int(grid_points), method="hill", harmonics=int(harmonics),
                        wall_time_s=time.perf_counter() - t0)


# --------------------------------------------------------------------------- one speed
@dataclass(frozen=True)
class SpeedCheck:
    """Same-mesh Floquet prediction vs identified MBS exponents at one speed.

    predicted_leading_1_s : max Re rho over the judged (low-mode) Floquet exponents.
    predicted_max_real_all_1_s : max Re rho over all Floquet exponents (incl. shear modes).
    identified_leading_1_s : max Re of the extrapolated identified exponents matched to
        judged predicted ones; ``identified_max_real_all_1_s`` over every identified exponent.
    leading_difference_1_s : identified_leading - predicted_leading.
    max_matched_difference_1_s : max |Re difference| over the matched judged pairs.
    predicted_stable : the one rule's verdict on predicted_leading at T_P ("stable": not
        unstable), None if |predicted_leading| <= the sign resolution (not compared).
    identified_stable : the same rule on identified_leading (False if it is NaN).
    agree : |leading_difference| <= tolerance, verdicts identical, leading mode matched.
    """

    speed_rpm: float
    role: str
    period_s: float
    predicted_exponents: np.ndarray
    predicted_leading_1_s: float
    predicted_max_real_all_1_s: float
    floquet_error_estimate: float
    floquet_steps: int
    identified_exponents: np.ndarray
    identified_exponents_h1: np.ndarray
    identified_exponents_h2: np.ndarray
    matched_predicted: np.ndarray
    identified_leading_1_s: float
    identified_max_real_all_1_s: float
    leading_difference_1_s: float
    max_matched_difference_1_s: float
    richardson_correction_1_s: float
    predicted_stable: bool | None
    identified_stable: bool
    agree: bool
    reasons: tuple[str, ...]
    steps_per_period: tuple[int, int]
    step_s: tuple[float, float]
    periods: int
    amplitude_m: float
    model_order: tuple[int, int]
    residual: tuple[float, float]
    hankel_gap: tuple[float, float]
    max_amplitude_m: float
    wall_time_mbs_s: float
    wall_time_floquet_s: float
    wall_time_s: float

    def to_dict(self) -> dict:
        out: dict[str, Any] = {}
        for k, v in self.__dict__.items():
            k = SPEED_CHECK_JSON_NAMES.get(k, k)
            if isinstance(v, np.ndarray):
                out[k] = cplx(v)
            elif isinstance(v, tuple):
                out[k] = list(v)
            else:
                out[k] = v
        return out


#: JSON names of :class:`SpeedCheck`'s exponent lists: the results schema's vocabulary (an
#: exponent list is ``..._1_s``; ``identified_exponents`` is one of its forbidden old names).
SPEED_CHECK_JSON_NAMES = {"predicted_exponents": "predicted_exponents_1_s",
                          "identified_exponents": "identified_exponents_1_s",
                          "identified_exponents_h1": "identified_exponents_h1_1_s",
                          "identified_exponents_h2": "identified_exponents_h2_1_s"}


def with_current_names(payload: Any) -> Any:
    """A ``beam_check.json`` payload with the exponent lists of an older file under their JSON names."""
    if not isinstance(payload, dict) or not isinstance(payload.get("speeds"), list):
        return payload
    speeds = [{SPEED_CHECK_JSON_NAMES.get(k, k): v for k, v in s.items()} if isinstance(s, dict) else s
              for s in payload["speeds"]]
    return {**payload, "speeds": speeds}


def _low_mode_mask(lin, monodromy_vectors: np.ndarray, judged_band_hz: float) -> np.ndarray:
    f, phi = _rest_modes(lin)
    n = lin.n_dof
    om = 2 * np.pi * f
    pm = phi.T @ lin.mass  # modal coordinates q = Phi^T M y
    q = pm @ monodromy_vectors[:n]
    qd = pm @ monodromy_vectors[n:]
    energy = np.abs(om[:, None] * q) ** 2 + np.abs(qd) ** 2
    low = f < judged_band_hz
    frac = energy[low].sum(axis=0) / np.maximum(energy.sum(axis=0), np.finfo(float).tiny)
    return frac > LOW_MODE_ENERGY_FRACTION


def _initial_state(lin, vectors: np.ndarray, low: np.ndarray, amplitude_m: float,
                   seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Random real combination of the low Floquet modes (monodromy eigenvectors at t = 0).

    Starting in the low Floquet modes of the same-mesh model (not in modes at rest) keeps
    the practically undamped shear modes out of the response: at speed the gyroscopic
    coupling makes every low motion carry a quasi-static high-mode part, and a start in
    rest modes would set the shear modes ringing (measured: no singular-value gap in ERA).
    """
    from mbs_models.coordinate_map import DOF_DISPLACEMENT

    rng = np.random.default_rng(seed)
    k = int(np.sum(low))
    c = rng.uniform(-1.0, 1.0, k) + 1j * rng.uniform(-1.0, 1.0, k)
    x0 = np.real(vectors[:, low] @ c)
    n = lin.n_dof
    disp = np.array([k == DOF_DISPLACEMENT for k in lin.dof_kinds])
    x0 = x0 * (amplitude_m / float(np.max(np.abs(x0[:n][disp]))))
    return x0[:n], x0[n:]


@dataclass(frozen=True)
class _SameMeshPrediction:
    """Floquet exponents of the same-mesh model at one speed and which of them are judged."""

    floquet: Any
    exponents: np.ndarray
    vectors: np.ndarray
    low: np.ndarray
    wall_time_s: float

    @property
    def leading_1_s(self) -> float:
        return float(np.max(self.exponents.real[self.low]))


def _same_mesh_prediction(desc: Description, lin, speed_rpm: float, judged_band_hz: float) -> _SameMeshPrediction:
    from linear_models.floquet import floquet

    t0 = time.perf_counter()
    fl = floquet(_system_from_lin(desc, lin, speed_rpm), steps_per_period=PREDICTION_FLOQUET_STEPS)
    w, v = np.linalg.eig(np.asarray(fl.monodromy))
    low = _low_mode_mask(lin, v, judged_band_hz)
    if not np.any(low):
        raise BeamCheckError(f"no Floquet mode in the bending modes below {judged_band_hz} Hz")
    return _SameMeshPrediction(floquet=fl, exponents=np.log(w.astype(complex)) / fl.period_s, vectors=v, low=low,
                               wall_time_s=time.perf_counter() - t0)


def _identify_beam_runs(desc: Description, speed_rpm: float, init, n_low: int, period_s: float, *, dashpot: float,
                        n_elements: int, periods: int, steps_per_period: tuple[int, int]):
    """Beam-element runs at the two steps, ERA of order ``n_low`` on the lateral fem-node channels."""
    from mbs_models.exudyn_model import TUBE_BEAM_ELEMENTS, ModelOptions, TimeGrid, simulate
    from mbs_models.identification import identify_from_outputs

    opt = ModelOptions(tube=TUBE_BEAM_ELEMENTS, n_elements=n_elements, lateral_dashpot_n_s_m=dashpot,
                       tip_sensors=False)
    layout = opt.layout_for(desc)  # one beam mesh for both step sizes
    ids, steps, amp = [], [], 0.0
    for n in steps_per_period:
        r = simulate(desc, speed_rpm, TimeGrid(duration_s=periods * period_s, steps_per_period=int(n)), opt,
                     initial_beam_state=init, layout=layout)
        ids.append(identify_from_outputs(r.displacements, r.parameter_period_s, order=n_low))
        steps.append(r.step_s)
        amp = max(amp, r.max_amplitude)
    return ids, (float(steps[0]), float(steps[1])), float(amp)


def _match_judged(ext: np.ndarray, e2: np.ndarray, pred: _SameMeshPrediction) -> dict[str, Any]:
    """Identified vs judged (low-mode) predicted exponents: leading values, differences, reasons."""
    rho_pr, low = pred.exponents, pred.low
    m = _match_to_prediction(ext, rho_pr, pred.floquet.period_s)
    judged = [(i, j) for i, j in m.pairs if low[j]]
    if not judged:
        return {"identified_leading": float("nan"), "max_diff": float("nan"), "matched": np.zeros(0, complex),
                "correction": float("nan"), "reasons": ["no identified exponent matches a judged Floquet exponent"]}
    i_lead = max(judged, key=lambda ij: ext[ij[0]].real)[0]
    lead_j = int(np.flatnonzero(low)[np.argmax(rho_pr.real[low])])
    reasons = [] if lead_j in {j for _, j in judged} else ["the predicted leading exponent has no identified partner"]
    return {"identified_leading": float(ext[i_lead].real),
            "max_diff": float(np.max(np.abs([ext[i].real - rho_pr[j].real for i, j in judged]))),
            "matched": np.array([rho_pr[j] for _, j in judged]),
            "correction": float(abs(ext[i_lead].real - e2[i_lead].real)), "reasons": reasons}


def _match_to_prediction(identified: np.ndarray, predicted: np.ndarray, period_s: float):
    """:func:`mbs_models.identification.match_exponents` with this check's multiplier-distance cut."""
    from mbs_models.identification import match_exponents

    return match_exponents(identified, predicted, period_s, max_multiplier_distance=MATCH_MAX_MULTIPLIER_DISTANCE)


def _speed_check(desc: Description, lin, speed_rpm: float, role: str, *, dashpot: float, n_elements: int,
                 periods: int, steps_per_period: tuple[int, int], amplitude_m: float, seed: int,
                 judged_band_hz: float, tol: BeamCheckTolerances) -> SpeedCheck:
    """Same-mesh Floquet vs extrapolated identified exponents of the beam-element model at one speed."""
    t_start = time.perf_counter()
    pred = _same_mesh_prediction(desc, lin, speed_rpm, judged_band_hz)
    tp, rho_pr, low = pred.floquet.period_s, pred.exponents, pred.low
    t0 = time.perf_counter()
    n_low = int(np.sum(low))
    init = _initial_state(lin, pred.vectors, low, amplitude_m, seed)
    (id1, id2), steps, amp = _identify_beam_runs(desc, speed_rpm, init, n_low, tp, dashpot=dashpot,
                                                 n_elements=n_elements, periods=periods,
                                                 steps_per_period=steps_per_period)
    wall_mbs = time.perf_counter() - t0
    ex = extrapolate_exponents(id1, id2, steps, tp, max_multiplier_distance=MATCH_MAX_MULTIPLIER_DISTANCE)
    mj = _match_judged(ex.exponents, ex.exponents_h2, pred)
    verdict = judge_leading_exponent(pred.leading_1_s, mj["identified_leading"], period_s=tp,
                                     tolerance_1_s=tol.leading_exponent_1_s, sign_resolution_1_s=tol.marginal_1_s)
    reasons = tuple(mj["reasons"]) + verdict.reasons
    return SpeedCheck(
        speed_rpm=float(speed_rpm), role=role, period_s=float(tp),
        predicted_exponents=rho_pr[low][np.argsort(-rho_pr.real[low])],
        predicted_leading_1_s=pred.leading_1_s, predicted_max_real_all_1_s=float(np.max(rho_pr.real)),
        floquet_error_estimate=float(pred.floquet.error_estimate), floquet_steps=int(pred.floquet.steps),
        identified_exponents=ex.exponents, identified_exponents_h1=ex.exponents_h1,
        identified_exponents_h2=ex.exponents_h2, matched_predicted=mj["matched"],
        identified_leading_1_s=mj["identified_leading"],
        identified_max_real_all_1_s=float(np.max(ex.exponents.real)) if ex.exponents.size else float("nan"),
        leading_difference_1_s=float(mj["identified_leading"] - pred.leading_1_s),
        max_matched_difference_1_s=mj["max_diff"], richardson_correction_1_s=mj["correction"],
        predicted_stable=verdict.predicted_stable, identified_stable=verdict.identified_stable,
        agree=not reasons, reasons=reasons,
        steps_per_period=(int(steps_per_period[0]), int(steps_per_period[1])), step_s=steps, periods=int(periods),
        amplitude_m=float(amplitude_m), model_order=(int(id1.model_order), int(id2.model_order)),
        residual=(float(id1.residual), float(id2.residual)),
        hankel_gap=tuple(float(i.singular_values[n_low - 1] / i.singular_values[n_low])
                         if i.singular_values.size > n_low else float("inf") for i in (id1, id2)),
        max_amplitude_m=amp, wall_time_mbs_s=wall_mbs, wall_time_floquet_s=pred.wall_time_s,
        wall_time_s=time.perf_counter() - t_start,
    )


# --------------------------------------------------------------------------- the check
@dataclass(frozen=True)
class BeamCheckResult:
    """Beam-element tube vs same-mesh Floquet at a few speeds, plus mesh convergence."""

    n_elements: int
    dashpot_n_s_m: float
    first_mode_damping_ratio: float
    judged_band_hz: float
    speeds: tuple[SpeedCheck, ...]
    band: UnstableBand | None
    convergence: BeamElementConvergence
    tolerances: BeamCheckTolerances
    all_agree: bool
    max_abs_leading_difference_1_s: float
    wall_time_s: float

    def to_dict(self) -> dict:
        return {
            "n_elements": self.n_elements,
            "dashpot_n_s_m": self.dashpot_n_s_m,
            "first_mode_damping_ratio": self.first_mode_damping_ratio,
            "judged_band_hz": self.judged_band_hz,
            "speeds": [s.to_dict() for s in self.speeds],
            "band": self.band.to_dict() if self.band is not None else None,
            "convergence": self.convergence.to_dict(),
            "tolerances": self.tolerances.to_dict(),
            "all_agree": self.all_agree,
            "max_abs_leading_difference_1_s": self.max_abs_leading_difference_1_s,
            "wall_time_s": self.wall_time_s,
        }


def beam_element_check(desc: Description, speeds_rpm: Sequence[float] | None = None, n_elements: int = 24,
                       dashpot_n_s_m: float = DEFAULT_DASHPOT_N_S_M, periods: int = 60,
                       steps_per_period: tuple[int, int] = (200, 400), *, amplitude_m: float = 1e-6,
                       seed: int = 3, judged_band_hz: float = DEFAULT_JUDGED_BAND_HZ,
                       convergence_elements: Sequence[int] = (6, 12, 24, 48),
                       tolerances: BeamCheckTolerances | None = None,
                       progress: Callable[[int, int], None] | None = None) -> BeamCheckResult:
    """Validate the beam-element tube against its same-mesh linear periodic model.

    Parameters
    ----------
    desc : physical description.
    speeds_rpm : speeds to check; None: :data:`DEFAULT_STABLE_SPEED_RPM` and the centre of
        the unstable band of the same-mesh model (:func:`unstable_band`).
    n_elements : beam elements of the tube.
    dashpot_n_s_m : lumped lateral dashpot per non-sleeve node and direction, N s/m.
    periods : simulated parameter periods T_P per run.
    steps_per_period : the two step counts per T_P (Richardson, h^2).
    amplitude_m : max initial lateral displacement, m (keeps the kinematics linear).
    seed : seed of the random low-mode initial state.
    judged_band_hz : bending modes at rest below this are excited and judged.
    convergence_elements : meshes of the convergence table.
    tolerances : acceptance limits.
    progress : called ``(steps done, steps)`` after each speed and the convergence table.

    Raises
    ------
    BeamCheckError
        Bad options or no band found; :class:`mbs_models.exudyn_model.SimulationError` if a
        run diverges.
    """
    t0 = time.perf_counter()
    tol = tolerances or BeamCheckTolerances()
    a, b = (int(x) for x in steps_per_period)
    if not 0 < a < b:
        raise BeamCheckError(f"steps_per_period = {steps_per_period!r}: need 0 < N1 < N2")
    if int(periods) < 20:
        raise BeamCheckError(f"periods = {periods!r}: need >= 20 stroboscopic samples for ERA")
    lin = _linearization(desc, n_elements, dashpot_n_s_m)
    zeta1 = _first_mode_zeta(lin)
    band = None
    if speeds_rpm is None:
        band = unstable_band(desc, n_elements, dashpot_n_s_m)
        plan = [(DEFAULT_STABLE_SPEED_RPM, "stable"), (band.centre_rpm, "band centre")]
    else:
        plan = [(float(v), "given") for v in speeds_rpm]
        if not plan:
            raise BeamCheckError("speeds_rpm: empty")
    checks = []
    for v, role in plan:
        checks.append(_speed_check(desc, lin, v, role, dashpot=dashpot_n_s_m, n_elements=n_elements,
                                   periods=int(periods), steps_per_period=(a, b), amplitude_m=amplitude_m, seed=seed,
                                   judged_band_hz=judged_band_hz, tol=tol))
        if progress is not None:
            progress(len(checks), len(plan) + 1)
    checks = tuple(checks)
    conv = beam_convergence(desc, convergence_elements)
    if progress is not None:
        progress(len(plan) + 1, len(plan) + 1)
    lead = [abs(c.leading_difference_1_s) for c in checks]
    return BeamCheckResult(
        n_elements=int(n_elements), dashpot_n_s_m=float(dashpot_n_s_m), first_mode_damping_ratio=zeta1,
        judged_band_hz=float(judged_band_hz), speeds=checks, band=band, convergence=conv, tolerances=tol,
        all_agree=all(c.agree for c in checks),
        max_abs_leading_difference_1_s=float(np.max(lead)) if all(np.isfinite(lead)) else float("nan"),
        wall_time_s=time.perf_counter() - t0,
    )
