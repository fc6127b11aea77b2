"""One validation point: linear prediction vs exponents identified from the multibody response.

For a speed the linear side gives Hill (robust selection) and Floquet exponents; the
multibody side integrates the Exudyn model from a few tiny random initial states at two
step sizes, identifies the monodromy's eigenvalues from stroboscopic samples (full-state
DMD) at each, and removes the integrator's O(h^2) error by Richardson extrapolation.
The two exponent sets are matched one to one on the multiplier plane and judged with
:class:`Tolerances`. Everything here is pure: results are frozen dataclasses / dicts,
the caller decides what to write.
"""

from __future__ import annotations

import logging
import math
import time
import traceback
import warnings
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from physical_description import Description

from comparisons.harness.verdicts import judge_leading_exponent
from comparisons.results.jsonio import cplx
from comparisons.results.verdict_words import AGREE, DISAGREE, FAILED, NOT_RESOLVED

if TYPE_CHECKING:  # the multibody model is imported where it runs (exudyn loads only then)
    from mbs_models.exudyn_model import ModelLayout, ModelOptions
    from mbs_models.modal_channels import ModalChannels

__all__ = [
    "Tolerances",
    "SimulationSettings",
    "Prediction",
    "Identified",
    "PointComparison",
    "predict",
    "identify_mbs",
    "compare",
    "validate_speed",
    "cplx",
    "align_imag",
    "StepExtrapolation",
    "extrapolate_exponents",
    "n_trajectories",
    "fit_at_steps",
    "predicted_near_boundary",
    "StepPlan",
    "step_plan",
    "numerical_failures",
    "observation_channels",
    "observed_through_channels",
    "multibody_options",
]

SystemBuilder = Callable[[Description, float], Any]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class Tolerances:
    """Acceptance limits for MBS vs linear agreement (all 1/s).

    leading_exponent_1_s : |Re rho_lead(MBS) - Re rho_lead(Floquet)| limit, 1e-3: a hundredth of
        the narrowest unstable band's peak growth (+0.098 1/s) on the default; the identification + extrapolated step error measured here is ~1e-4.
    exponent_1_s : limit for every matched exponent with Re rho > exponent_window_1_s.
    exponent_window_1_s : exponents more damped than this are not judged (they decay to
        round-off within a few periods and carry little information in the response).
    marginal_1_s : the identification's sign resolution, 1/s (the JSON name is kept). The
        stability words of both sides are the one rule,
        :func:`linear_models.stability.classify` at the speed's T_P; but an identified
        leading exponent is only known to about this much (the accepted leading-exponent
        error), so where the *predicted* leading |Re rho| is <= ``marginal_1_s`` the
        identification cannot tell stable from unstable and the two words are not compared
        (``predicted_stable`` is null); the exponents themselves still are. This is not a
        second "marginal" band of the stability rule (whose band is |g| <= MARGINAL_TOL,
        1e-5 .. 1e-4 1/s on the glider); band-edge points are placed farther than it from zero.
    mode_mac_min : minimum modal assurance criterion between the identified monodromy
        eigenvector (DMD mode, full state) and the Floquet eigenvector, for every judged
        exponent. Exponents alone cannot see every model error: leaving dG(t) out changes
        the monodromy by a similarity only (identical multipliers to 1e-12) but turns its
        eigenvectors (measured MAC 0.77-0.9994 over 300-2500 rpm), while the identified
        modes reach MAC > 0.9999999 against the correct model.
    """

    leading_exponent_1_s: float = 1e-3
    exponent_1_s: float = 1e-2
    exponent_window_1_s: float = -3.0
    marginal_1_s: float = 1e-3
    mode_mac_min: float = 0.9999

    def to_dict(self) -> dict:
        return asdict(self)


#: Independent initial states per identified state (automatic trajectory count). Full-state
#: DMD needs the data to span all 2n states, but heavily damped modes vanish within a period
#: or two and are seen only in the first samples of each run, so what matters is the number
#: of independent runs, not their length. Measured on a 48-state tube (sleeves 0.5/2.0 m,
#: 2 elements per span): 2 runs of 30 periods gave a spurious +1.2 1/s where Floquet says
#: -1.64, 5 runs of 30 still failed at 800 rpm, 11 runs of 15 periods agreed to 1e-6 1/s at
#: every speed tried; the 20-state default agrees to 1e-5 1/s with 5 runs of 15 periods.
STATES_PER_TRAJECTORY = 4
#: Snapshot pairs required per identified state (a least-squares fit, over-determined).
MIN_PAIRS_PER_STATE = 2
#: Step screening (1/s). Measured on the glider, 42 sweep speeds, 5 runs x 15 periods, vs
#: Floquet: Richardson from (T_P/100, T_P/200) gives the leading exponent within 2.7e-5 1/s
#: (every window exponent within 1.3e-4) wherever the leading Re rho is below -2 1/s, but
#: 1e-5 to 1.5e-4 at and next to the band (1286-1308 rpm, Re rho from -0.2 to +0.1), where
#: (T_P/200, T_P/400) gives <= 3.2e-5. The error there is not a smooth h^4 remainder: it
#: changes with the set of initial states (3 x 20 and 4 x 14 runs gave -2.8e-4 and -5e-4
#: at 1290 rpm, 5 x 15 gave +6.8e-5) and not with a 1000x tighter Newton tolerance, so
#: only finer steps help. A margin of 1 1/s refines every speed near a stability boundary
#: (12 of the 42 default speeds); a lightly damped tube (all |Re rho| < 1) is refined
#: everywhere (100/600 more steps than the fixed pair, never less accurate). A speed whose
#: *predicted* leading |Re rho| is below the margin skips the screen and runs (n1, n2) at
#: once (:func:`predicted_near_boundary`): the same 12 speeds, the same results, 1/7 fewer
#: of their steps.
SCREEN_MARGIN_1_S = 1.0
#: Steps per cycle of the fastest mode a point must resolve, at the coarse step of its
#: Richardson pair (the floor beside the T_P-based pair). Measured at 300 rpm on the glider
#: with zeta 0.5 % (fastest judged mode 632 rad/s, the second bending pair): at 20 steps per
#: cycle (200 per T_P) the trapezoidal rule's frequency error (~(omega h)^2 / 12, 1.7 rad/s)
#: is of the order of the 3 rad/s between the forward and backward branches of that pair, the
#: identified exponents swap partners and the h^2 pair is outside its asymptotic range
#: (successive step halvings changed Re rho by -9.9e-2 then +1.7e-2, not a factor 4); from
#: 40 steps per cycle on the changes are 1.71e-2, 4.29e-3, 1.07e-3 (ratio 3.99, 4.01), and
#: Richardson from (40, 80) steps per cycle leaves 2e-5 1/s; 25 and 30 steps per cycle still
#: swapped them (-1.3e-1 and -1.5e-1 1/s at 250 and 300 per T_P).
STEPS_PER_MODE_CYCLE = 40
#: Error estimate of an extrapolated mode shape, in 1 - MAC units, as a fraction of its h^2
#: correction 1 - MAC(extrapolated, finer step's shape). Two steps give no better bound than the
#: correction; the fraction is measured (a mode shape has no fit sigma of its own): at 2500 rpm on
#: the lightly damped anisotropic corner design (zeta 0.41 %, stiffness_factor_z 0.77, dJ 0.135
#: kg m^2) the extrapolated shapes' 1 - MAC against Floquet was 0.02-0.26 of their corrections
#: (2.7e-4 of 1.2e-3 for the mode at -2.59 +- 58.8i 1/s, next to a -12.7 1/s neighbour, the
#: campaign's false alarm; 1.1e-5 of 1.2e-4 for the one at -2.43 1/s); 0.5 keeps a factor 2.
MODE_LIMIT_RATIO = 0.5
#: Modes this much (1/s) below the judged window are resolved too: the fit does not know the
#: window, and a judged exponent can swap partners with a close unjudged one (at 300 rpm,
#: zeta 0.5 %, the judged -2.99 1/s branch at 632 rad/s with the -3.18 1/s one at 629 rad/s,
#: 0.19 1/s below the window). Farther modes need not be: there the -3.50 1/s branch at
#: 713 rad/s, left at 36 steps per cycle, did not disturb the judged ones (they agreed to 1e-6).
RESOLVE_MARGIN_1_S = 0.25
#: The Richardson limit's error relative to its h^2 correction |extrapolated - fine|, per
#: (omega h_fine)^2: the trapezoidal rule maps an exponent lambda to
#: lambda + lambda^3 h^2 / 12 + lambda^5 h^4 / 80 + ..., and the (h, h/2) limit keeps
#: -4 lambda^5 h_fine^4 / 80 of it, i.e. 4 (12 / 80) (|lambda| h_fine)^2 = 0.6 (|lambda| h_fine)^2
#: times the correction. With omega the fastest resolved mode this predicted 1.5e-5 1/s for the
#: -2.99 1/s exponent at 300 rpm, zeta 0.5 %, (403, 806) steps; a third step measured 2e-5.
TRAPEZOID_LIMIT_RATIO = 0.6
#: A third step (twice the finer one) checks the pair where a judged exponent's estimated
#: error (the limit's, :data:`TRAPEZOID_LIMIT_RATIO`, plus the fit's sigma) reaches this
#: fraction of its tolerance, or where the extrapolation itself moves a judged exponent by
#: more than the exponent tolerance (the verdict then rests on the h^2 model, which the third
#: step verifies): half the tolerance leaves the estimate a factor 2 of room before a verdict
#: could depend on it.
CHECK_FRACTION = 0.5
#: Three steps h, h/2, h/4 are in the h^2 asymptotic range where the two changes of an
#: exponent have the ratio 4 within this (measured 3.99 and 4.01 in range at 300 rpm, zeta
#: 0.5 %; -5.8 outside it, where the pair had swapped partners).
ASYMPTOTIC_RATIO_TOL = 1.0
#: At most this many third steps (each twice the previous finest): where three steps are not
#: yet in the h^2 range, one more halving tells whether the finer pair is. Measured at 300 rpm,
#: stiffness_factor_z 0.8, zeta 0.5 %: (425, 850, 1700) per T_P were not in range for the
#: second bending pair while (850, 1700) agreed with Floquet to 4e-5 1/s.
MAX_CHECK_STEPS = 2
#: After those, one more halving where an estimate still exceeds its tolerance (the point would be
#: *not resolved*). Measured on a validator-campaign design (zeta 0.32 %, ``stiffness_factor_z``
#: 0.88, dJ 0.086 kg m^2) at 1264.9 rpm, inside an unstable band: the -2.383 +- 93.0i 1/s pair,
#: 3 1/s from a -4.50 +- 96.2i neighbour, came out of the steps (118, 236, 472, 944, 1888) per T_P
#: at -2.956, -2.324, -2.3808, -2.38276 (Floquet -2.38287) with its shape's estimate falling
#: 9.8e-3, 3.6e-3, 1.1e-4, 6.1e-6 (tolerance 1e-4): two checks left it not resolved, the third
#: resolves it. It runs only where an exponent identified in the window (or its shape) still has an
#: estimate above its tolerance after the two checks -- where the verdict would be *not resolved*
#: -- so a point whose every estimate is within its tolerance runs exactly as before.
UNRESOLVED_CHECK_STEPS = 1
#: Changes of an exponent between steps below this (1/s) are identification noise, not a
#: step error, and say nothing about the asymptotic range (a hundredth of the leading tolerance).
STEP_CHANGE_FLOOR_1_S = 1e-5
#: Fine meshes (more DOF than :data:`linear_models.mesh_policy.FINE_MESH_DOF`) are observed
#: through the lowest rest modes per plane of the non-rotating structure
#: (:func:`observation_channels`, :mod:`mbs_models.modal_channels`) instead of every state, so
#: the runs the fit needs do not grow with the mesh. The basis holds every rest mode up to this
#: multiple of the fastest judged mode's frequency (``StepPlan.resolve_rad_s``): a judged
#: whirl mode at speed is a rest mode moved by the rotor's gyroscopic and tilt terms (the
#: glider's first bending pair, 124 rad/s at rest, is 114 / 134 rad/s at 1125 rpm), and a
#: factor 2 holds the rest mode it comes from wherever the split is below 2x.
OBSERVE_FREQUENCY_RATIO = 2.0
#: ... plus this many modes per plane above them: the margin that keeps the unobserved modes,
#: whose start-up transient the rotor's coupling excites and the channels see as a bias, fast and
#: weakly coupled. Measured with the runs' own rule (initial states in the basis, 11 periods kept,
#: the transient left out as :data:`TRANSIENT_NEPERS` says) on the linear monodromy of the
#: 4-per-span glider at 300, 1125, 1299.07, 1308.15, 1969 and 2500 rpm, worst |Re| error of the
#: leading and every window exponent: 1.1e-4 1/s with a margin of 4 (5 modes per plane), 1.7e-5
#: with 6 (7 modes); 6 with nothing left out: 1.4e-3. On 8 per span (1125, 1299.07 rpm): 7.6e-7.
OBSERVE_MARGIN_MODES = 6
#: The first periods of every run are left out of the fit until the slowest unobserved rest
#: mode has decayed by exp(-TRANSIENT_NEPERS) (its modal decay rate at rest), and the runs are
#: that much longer (the fit keeps ``periods`` periods). Measured on the linear monodromy of the
#: 4-per-span glider at 2500 rpm, 8 modes per plane: leading exponent off by 1.2e-3 1/s with every
#: sample, 6e-5 after 1.4 nepers, 9e-9 after 4.3; over the six speeds above with 7 modes per
#: plane the worst error is 5.9e-5 at 3 nepers, 1.7e-5 at 4 (1-4 periods left out).
TRANSIENT_NEPERS = 4.0

@dataclass(frozen=True)
class SimulationSettings:
    """How the multibody response is produced and identified.

    periods : simulated parameter periods T_P per trajectory. Measured over the 42 default
        validate speeds (5 runs each, Richardson as screened), max |leading delta| / max
        window delta vs Floquet: 15 periods 3.2e-5 / 1.3e-4, 11 periods 4.5e-5 / 2.7e-4,
        9 periods 6.7e-5 / 4.3e-4 1/s (all 42 agree; tolerances 1e-3 / 1e-2, the accuracy
        targets 1e-4 / 1e-3 a tenth of those). The default 11 keeps both within half their target and took
        the idle job from 60.8 s (15) to 48.4 s (same invocation of
        ``benchmarks/bench_validate.py --baseline ef34938 --tree-args "--periods 11"``);
        9 is the fewest that keeps 5 runs at MIN_PAIRS_PER_STATE.
    steps_per_period : the two step counts per T_P for Richardson extrapolation (h^2).
    trajectories : independent random initial states per step size; None chooses
        ``n_trajectories(n_states)``: one run per ``STATES_PER_TRAJECTORY`` states (at
        least 2), and at least ``MIN_PAIRS_PER_STATE`` snapshot pairs per state.
    amplitude_m : size of the initial perturbation (keeps the rigid-body kinematics linear).
    seed : base seed of the perturbations.
    screen_margin_1_s : the step pair is chosen per speed (:func:`identify_mbs`): first the
        half-step pair (n1/2, n1); only if its leading exponent is within this of zero (1/s)
        -- close to a stability boundary -- is n2 run and (n1, n2) used. None: always (n1, n2).
        See :data:`SCREEN_MARGIN_1_S`.
    """

    periods: int = 11
    steps_per_period: tuple[int, int] = (200, 400)
    trajectories: int | None = None
    amplitude_m: float = 1e-6
    seed: int = 1
    screen_margin_1_s: float | None = SCREEN_MARGIN_1_S

    def __post_init__(self) -> None:
        if isinstance(self.periods, bool) or not isinstance(self.periods, int) or self.periods < 3:
            raise ValueError(f"periods = {self.periods!r}: need a whole number >= 3 (two snapshot pairs per run)")
        a, b = self.steps_per_period
        if not (0 < a < b):
            raise ValueError(f"steps_per_period = {self.steps_per_period!r}: need 0 < h1-count < h2-count")
        if self.trajectories is not None and self.trajectories < 1:
            raise ValueError(f"trajectories = {self.trajectories!r}: must be >= 1 (or None for automatic)")
        if not (0 < self.amplitude_m < 1e-2):
            raise ValueError(f"amplitude_m = {self.amplitude_m!r}: need 0 < amplitude_m < 1e-2 m")
        if self.screen_margin_1_s is not None and not (self.screen_margin_1_s >= 0 and
                                                       math.isfinite(self.screen_margin_1_s)):
            raise ValueError(f"screen_margin_1_s = {self.screen_margin_1_s!r}: need a finite number >= 0 (1/s) "
                             "or None")

    @property
    def screen_pair(self) -> tuple[int, int] | None:
        """The half-step pair (n1/2, n1) tried first, or None (no screening: n1 odd or < 2, or disabled)."""
        n1 = self.steps_per_period[0]
        if self.screen_margin_1_s is None or n1 % 2 or n1 < 2:
            return None
        return (n1 // 2, n1)

    def n_trajectories(self, n_states: int) -> int:
        """Runs per step size for a fit of ``n_states`` states (see the class docstring).

        Raises
        ------
        ValueError
            If an explicit ``trajectories`` gives fewer than MIN_PAIRS_PER_STATE snapshot
            pairs per state (the fit would be under-determined).
        """
        need = MIN_PAIRS_PER_STATE * n_states
        if self.trajectories is not None:
            have = self.trajectories * (self.periods - 1)
            if have < need:
                raise ValueError(
                    f"trajectories = {self.trajectories} x (periods = {self.periods} - 1) = {have} snapshot pairs "
                    f"for {n_states} states: need >= {need}; raise --trajectories or --periods (or leave "
                    "--trajectories unset)")
            return int(self.trajectories)
        return max(2, math.ceil(n_states / STATES_PER_TRAJECTORY), math.ceil(need / (self.periods - 1)))

    def to_dict(self) -> dict:
        d = asdict(self)
        d["steps_per_period"] = list(self.steps_per_period)
        return d


@dataclass(frozen=True)
class Prediction:
    """Linear prediction at one speed (Floquet is the reference; Hill the fast method)."""

    speed_rpm: float
    period_s: float
    floquet_exponents: np.ndarray
    floquet_multipliers: np.ndarray
    hill_exponents: np.ndarray
    hill_max_real_exponent: float
    hill_edge_weight: float
    floquet_modes: np.ndarray | None = None
    hill_harmonics: int | None = None  # the truncation L the Hill result used
    # a fine mesh (linear_models.mesh_policy): interior modes per plane of the basis solved on,
    # and the basis's error estimate on max Re rho, 1/s (None: the full mesh was solved). Not
    # written by to_dict: the speed point holds them as reduction_modes_per_plane and
    # reduction_error_1_s (validate_speed), only where the mesh is fine.
    modes_per_plane: int | None = None
    reduction_error_1_s: float | None = None

    @property
    def floquet_max_real_exponent(self) -> float:
        return float(np.max(self.floquet_exponents.real))

    def to_dict(self) -> dict:
        return {
            "hill": {
                "exponents_1_s": cplx(_by_real(self.hill_exponents)),
                "max_real_exponent": self.hill_max_real_exponent,
                "max_edge_weight": self.hill_edge_weight,
                "harmonics": self.hill_harmonics,
            },
            "floquet": {
                "exponents_1_s": cplx(_by_real(self.floquet_exponents)),
                "multipliers": cplx(self.floquet_multipliers),
                "max_real_exponent": self.floquet_max_real_exponent,
                "max_multiplier_modulus": float(np.max(np.abs(self.floquet_multipliers))),
            },
        }


class PredictionError(ArithmeticError):
    """The linear model's Floquet solution is not finite at a speed (its monodromy overflows).

    Raised by :func:`predict` for :class:`linear_models.floquet.FloquetOverflowError`: a wildly
    unstable model (a mutation whose tilt inertia changes sign, exponents ~1e3 1/s) grows past
    the float range within one T_P.
    """


def _by_real(e: np.ndarray) -> np.ndarray:
    e = np.asarray(e)
    return e[np.argsort(-e.real, kind="stable")]


def predict(desc: Description, speed_rpm: float, *, harmonics: int | None = None,
            system_builder: SystemBuilder | None = None) -> Prediction:
    """Hill and Floquet exponents of the linear periodic model (or of a mutated copy).

    ``harmonics`` : Hill truncation L, or None to choose it by the edge-weight criterion
    (:func:`linear_models.hill.hill_auto`; a fixed L = 2 is under-resolved on anisotropic
    tubes, which need L ~ 4).

    On a fine mesh (:func:`linear_models.mesh_policy.is_fine`) both methods solve the glider
    on the Craig-Bampton basis the fine-mesh policy converges
    (:func:`linear_models.fine_mesh.converged_basis`); the exponents are the reduced
    system's, the Floquet modes are expanded to the full state [y, y'], and
    ``reduction_error_1_s`` carries the basis's error estimate. A ``system_builder`` (a
    mutated copy) is projected on the glider's own basis at that speed
    (:class:`linear_models.mesh_policy.ProjectedBuilder`): the mutation is judged on the
    system the glider is, and a full-size solve per mutation and speed (minutes and ~2 GB
    per worker on the 64-DOF mast) is avoided.

    Raises
    ------
    PredictionError
        If the Floquet monodromy is not finite (the model grows past the float range in one T_P).
    """
    from linear_models.floquet import FloquetOverflowError, floquet
    from linear_models.hill import hill, hill_auto
    from linear_models.fine_mesh import converged_basis
    from linear_models.mesh_policy import ProjectedBuilder, is_fine
    from linear_models.rotor import glider_system

    basis = None
    if is_fine(desc):
        basis = converged_basis(desc, float(speed_rpm), harmonics=harmonics)
    if system_builder is not None:
        build = system_builder if basis is None else ProjectedBuilder(system_builder, basis.builder.basis)
    else:
        build = basis.builder if basis is not None else glider_system
    s = build(desc, float(speed_rpm))
    try:
        f = floquet(s)
    except FloquetOverflowError as exc:  # the model is not solvable here, a numerical outcome
        raise PredictionError(f"Floquet monodromy not finite at {float(speed_rpm):g} rpm ({exc})") from exc
    h = hill_auto(s) if harmonics is None else hill(s, harmonics=harmonics)
    mu = np.asarray(f.multipliers)
    w, v = np.linalg.eig(np.asarray(f.monodromy))
    from scipy.optimize import linear_sum_assignment

    r, c = linear_sum_assignment(np.abs(mu[:, None] - w[None, :]))
    modes = v[:, c[np.argsort(r)]]
    if basis is not None:
        modes = basis.expand_state(modes)
    ew = getattr(h, "edge_weight", None)
    return Prediction(
        speed_rpm=float(speed_rpm),
        period_s=s.period_s,
        floquet_exponents=np.asarray(f.exponents),
        floquet_multipliers=np.asarray(f.multipliers),
        hill_exponents=np.asarray(h.exponents),
        hill_max_real_exponent=float(h.max_real_exponent),
        hill_edge_weight=float(np.max(ew)) if ew is not None and np.size(ew) else float("nan"),
        floquet_modes=modes,
        hill_harmonics=int(h.harmonics),
        modes_per_plane=None if basis is None else basis.modes_per_plane,
        reduction_error_1_s=None if basis is None else basis.error_estimate_1_s,
    )


@dataclass(frozen=True)
class Identified:
    """Exponents identified from the multibody response, extrapolated to h -> 0.

    exponents : Richardson-extrapolated exponents (1/s), one per identified multiplier.
    exponents_h1, exponents_h2 : identified at the coarse and fine step.
    error_estimate : per exponent, |extrapolated - fine| + the fit's one-sigma error (1/s).
    mode_error_estimate : per exponent, the estimated 1 - MAC of its extrapolated mode shape
        against the h -> 0 shape (:data:`MODE_LIMIT_RATIO` of its h^2 correction; None without modes).
    steps_per_period : the (n1, n2) pair per T_P that was extrapolated (screened: see
        :func:`identify_mbs`).
    leading_by_steps_1_s : identified (not extrapolated) leading Re rho at every step count
        run, 1/s (steps per T_P -> value; the step study reuses them).
    check_steps_per_period : the third step count that checked the pair (None: not needed);
        ``steps_per_period`` is then the finer pair it gave.
    resolve_rad_s : the fastest mode the step was chosen to resolve (rad/s; None: no plan).
    """

    speed_rpm: float
    period_s: float
    exponents: np.ndarray
    exponents_h1: np.ndarray
    exponents_h2: np.ndarray
    error_estimate: np.ndarray
    model_order: int
    residual: float
    settings: SimulationSettings
    step_s: tuple[float, float]
    wall_time_s: float
    max_amplitude_m: float
    modes: np.ndarray | None = None
    steps_per_period: tuple[int, int] | None = None
    leading_by_steps_1_s: dict[int, float] | None = None
    check_steps_per_period: int | None = None
    resolve_rad_s: float | None = None
    mode_error_estimate: np.ndarray | None = None

    @property
    def max_real_exponent(self) -> float:
        return float(np.max(self.exponents.real))

    def to_dict(self) -> dict:
        i = int(np.argmax(self.exponents.real))
        return {
            "modes": [cplx(col) for col in np.asarray(self.modes).T] if self.modes is not None else None,
            "exponents_1_s": cplx(self.exponents),
            "exponents_h1_1_s": cplx(self.exponents_h1),
            "exponents_h2_1_s": cplx(self.exponents_h2),
            "max_real_exponent": self.max_real_exponent,
            "error_estimate": float(self.error_estimate[i]),
            "error_estimates": [float(x) for x in self.error_estimate],
            "mode_error_estimates": ([float(x) for x in self.mode_error_estimate]
                                     if self.mode_error_estimate is not None else None),
            "model_order": self.model_order,
            "residual": self.residual,
            "steps_per_period": list(self.steps_per_period) if self.steps_per_period else None,
            "leading_by_steps_1_s": ({str(k): v for k, v in self.leading_by_steps_1_s.items()}
                                     if self.leading_by_steps_1_s else None),
        }


def n_trajectories(desc: Description, settings: SimulationSettings, channels: ModalChannels | None = None) -> int:
    """Trajectories per step size for ``desc`` (its beam state has 2 n_dof entries), or for the
    observed states of ``channels`` (:func:`observation_channels`) where given."""
    if channels is not None:
        return settings.n_trajectories(channels.n_states)
    from linear_models.fem import build_dof_map

    return settings.n_trajectories(2 * build_dof_map(desc).n_dof)


def _transient_periods(channels: ModalChannels | None, speed_rpm: float) -> int:
    """Periods left out at the start of every run (:data:`TRANSIENT_NEPERS`); 0 without channels."""
    return 0 if channels is None else channels.transient_periods(30.0 / speed_rpm, TRANSIENT_NEPERS)


def _trajectories(desc: Description, speed_rpm: float, steps: int, settings: SimulationSettings, *,
                  options: ModelOptions | None = None, layout: ModelLayout | None = None,
                  channels: ModalChannels | None = None):
    """One run per trajectory at ``steps`` per T_P, all on one model layout (built here if not given).

    With ``channels`` the initial states lie in their span and every run is longer by the
    transient periods the fit leaves out."""
    from mbs_models.exudyn_model import ModelOptions, TimeGrid, default_perturbation, simulate

    omega = speed_rpm * math.pi / 30.0
    tp = math.pi / omega
    opt = ModelOptions() if options is None else options
    layout = opt.layout_for(desc) if layout is None else layout
    # identification reads x(k T_P) only: sensors written once per period (~3 % faster)
    periods = settings.periods if channels is None else settings.periods + _transient_periods(channels, speed_rpm)
    grid = TimeGrid(duration_s=periods * tp, steps_per_period=steps, store_every_step=False)
    runs = []
    for k in range(n_trajectories(desc, settings, channels)):
        if channels is None:
            y0 = default_perturbation(desc, settings.amplitude_m, seed=settings.seed + k, layout=layout)
        else:
            y0 = channels.perturbation(settings.amplitude_m, settings.seed + k)
        runs.append(simulate(desc, speed_rpm, grid, opt, initial_beam_state=y0, layout=layout))
    return runs


def fit_at_steps(desc: Description, speed_rpm: float, steps: int, st: SimulationSettings, *,
                 options: ModelOptions | None = None, layout: ModelLayout | None = None,
                 channels: ModalChannels | None = None):
    """Runs at ``steps`` per T_P and their identification: (identification, runs).

    ``options`` : the multibody model's options (default :class:`~mbs_models.exudyn_model.ModelOptions`);
    ``layout`` : its layout of ``desc`` if the caller built it once (built here otherwise);
    ``channels`` : observe the runs through these modal channels
    (:func:`mbs_models.identification.identify_through_channels`, the transient periods left
    out) instead of every state (None: full-state DMD).
    """
    from mbs_models.identification import identify_from_states, identify_through_channels

    runs = _trajectories(desc, speed_rpm, steps, st, options=options, layout=layout, channels=channels)
    if channels is None:
        return identify_from_states([r.states for r in runs], runs[0].parameter_period_s), runs
    return identify_through_channels([r.states for r in runs], runs[0].parameter_period_s, channels.projector,
                                     channels.shapes, skip_samples=_transient_periods(channels, speed_rpm)), runs


def multibody_options(channels: ModalChannels | None) -> ModelOptions:
    """The multibody model a point runs: the full fem tube, or on a fine mesh the Craig-Bampton tube.

    Where the runs are observed through ``channels`` (:func:`observation_channels`), the tube
    is reduced on its tip and every fixed-interface mode up to
    :data:`mbs_models.tube_reduction.CUTOFF_FREQUENCY_RATIO` times the highest observed rest
    mode (``channels.top_rad_s``; :mod:`mbs_models.tube_reduction`): one Exudyn step then
    costs the same on every mesh, where the full tube's grows as ~n_dof^2 (2.3 ms per step
    on 8 elements per span, 0.12 ms on the paper mesh). Without channels: the full tube
    (the paper mesh runs as it always did).
    """
    from mbs_models.exudyn_model import TUBE_CRAIG_BAMPTON, ModelOptions
    from mbs_models.tube_reduction import CUTOFF_FREQUENCY_RATIO

    if channels is None:
        return ModelOptions()
    return ModelOptions(tube=TUBE_CRAIG_BAMPTON, reduction_cutoff_rad_s=CUTOFF_FREQUENCY_RATIO * channels.top_rad_s)


def observed_through_channels(desc: Description) -> bool:
    """True where :func:`observation_channels` gives a basis: more DOF than
    :data:`linear_models.mesh_policy.FINE_MESH_DOF`."""
    from linear_models.fem import build_dof_map
    from linear_models.mesh_policy import FINE_MESH_DOF

    return build_dof_map(desc).n_dof > FINE_MESH_DOF


def observation_channels(desc: Description, plan: StepPlan) -> ModalChannels | None:
    """The modal channels a point's multibody runs are observed through, or None (every state).

    None up to :data:`linear_models.mesh_policy.FINE_MESH_DOF` DOF (the paper mesh and anything
    up to that size keep the full-state identification; the size alone decides, as the number
    of states the full-state fit needs is what grows). Otherwise the lowest rest modes per
    plane of the non-rotating structure: every mode up to :data:`OBSERVE_FREQUENCY_RATIO` times
    ``plan.resolve_rad_s`` (the fastest mode the verdict judges) in either plane, plus
    :data:`OBSERVE_MARGIN_MODES`, at most a plane's modes.
    """
    if not observed_through_channels(desc):
        return None
    from mbs_models.modal_channels import modal_channels, rest_modes_by_plane

    planes, _ = rest_modes_by_plane(desc)
    limit = OBSERVE_FREQUENCY_RATIO * plan.resolve_rad_s
    held = max(int(np.count_nonzero(pl.frequencies_rad_s <= limit)) for pl in planes)
    return modal_channels(desc, min(held + OBSERVE_MARGIN_MODES, min(pl.n_modes for pl in planes)))


@dataclass(frozen=True)
class StepPlan:
    """How a point's multibody step is chosen from the modes its verdict judges.

    resolve_rad_s : frequency of the fastest mode to resolve (rad/s): the fastest Hill
        exponent |Im rho| with Re rho above the judged window less :data:`RESOLVE_MARGIN_1_S`
        (0: none, the T_P-based pair alone).
    min_coarse_steps : steps per T_P the coarse step of the pair needs for
        :data:`STEPS_PER_MODE_CYCLE` steps per cycle of that mode.
    window_1_s, exponent_tolerance_1_s, leading_tolerance_1_s : what the verdict judges
        (:class:`Tolerances`), for the third-step check (:data:`CHECK_FRACTION`).
    """

    resolve_rad_s: float = 0.0
    min_coarse_steps: int = 0
    window_1_s: float = Tolerances.exponent_window_1_s
    exponent_tolerance_1_s: float = Tolerances.exponent_1_s
    leading_tolerance_1_s: float = Tolerances.leading_exponent_1_s
    mode_tolerance: float = 1.0 - Tolerances.mode_mac_min

    def steps_per_mode_cycle(self, coarse_steps: int, period_s: float) -> float | None:
        """Steps per cycle of the resolved mode at ``coarse_steps`` per T_P (None: no mode to resolve)."""
        if self.resolve_rad_s <= 0:
            return None
        return coarse_steps * 2 * math.pi / (self.resolve_rad_s * period_s)

    def needs_check(self, exponents: np.ndarray, errors: np.ndarray, corrections: np.ndarray,
                    mode_errors: np.ndarray | None = None) -> bool:
        """True if an exponent in the window (the leading one included) has an estimated error of
        at least CHECK_FRACTION of the tolerance it is judged with, or an h^2 correction larger
        than the exponent tolerance (see :data:`CHECK_FRACTION`), or its mode shape's estimated
        1 - MAC (``mode_errors``) exceeds the MAC tolerance (it would not be resolved)."""
        ex = np.asarray(exponents, dtype=complex)
        if mode_errors is not None and ex.size:
            me = np.asarray(mode_errors, dtype=float)
            if np.any(~(me[ex.real > self.window_1_s] <= self.mode_tolerance)):
                return True
        err = np.asarray(errors, dtype=float)
        corr = np.asarray(corrections, dtype=float)
        if ex.size == 0:
            return False
        lead = int(np.argmax(ex.real))
        if not (err[lead] < CHECK_FRACTION * self.leading_tolerance_1_s):
            return True
        judged = ex.real > self.window_1_s
        return bool(np.any(~(err[judged] < CHECK_FRACTION * self.exponent_tolerance_1_s))
                    or np.any(~(corr[judged] <= self.exponent_tolerance_1_s)))

    def unresolved(self, exponents: np.ndarray, errors: np.ndarray, corrections: np.ndarray,
                   mode_errors: np.ndarray | None = None) -> bool:
        """True if a judged exponent's estimated error exceeds the tolerance it is judged with (the
        leading one's: ``leading_tolerance_1_s``), or a judged mode shape's estimated 1 - MAC exceeds
        the MAC tolerance: what :func:`compare` would report *not resolved* (``corrections`` is
        unused; the signature is :meth:`needs_check`'s, so the two rules are interchangeable)."""
        ex = np.asarray(exponents, dtype=complex)
        if ex.size == 0:
            return False
        judged = ex.real > self.window_1_s
        err = np.asarray(errors, dtype=float)
        limit = np.full(ex.size, self.exponent_tolerance_1_s)
        limit[sorted(leading_pair(ex))] = self.leading_tolerance_1_s
        if np.any(~(err[judged] <= limit[judged])):
            return True
        if mode_errors is not None:
            me = np.asarray(mode_errors, dtype=float)
            return bool(np.any(~(me[judged] <= self.mode_tolerance)))
        return False

    def limit_errors(self, corrections: np.ndarray, sigma: np.ndarray, fine_step_s: float) -> np.ndarray:
        """Estimated error of each Richardson limit (1/s) from its h^2 correction and the fit's sigma.

        :data:`TRAPEZOID_LIMIT_RATIO` (omega h)^2 of the correction (at most the correction
        itself), omega the fastest resolved mode; without one, the correction itself.
        """
        ratio = min(1.0, TRAPEZOID_LIMIT_RATIO * (self.resolve_rad_s * fine_step_s) ** 2) if self.resolve_rad_s > 0 \
            else 1.0
        return np.asarray(corrections, dtype=float) * ratio + np.asarray(sigma, dtype=float)


def step_plan(pred: Prediction, tol: Tolerances | None = None) -> StepPlan:
    """The :class:`StepPlan` of a point from its linear prediction and the tolerances it is judged with.

    The fastest mode is read from the Hill exponents, whose imaginary parts are the modes'
    own frequencies (the Floquet exponents' are folded into one parameter frequency).
    """
    t = tol or Tolerances()
    h = np.asarray(pred.hill_exponents, dtype=complex)
    keep = np.isfinite(h) & (h.real > t.exponent_window_1_s - RESOLVE_MARGIN_1_S)
    omega = float(np.max(np.abs(h.imag[keep]))) if np.any(keep) else 0.0
    need = math.ceil(STEPS_PER_MODE_CYCLE * omega * pred.period_s / (2 * math.pi)) if omega > 0 else 0
    return StepPlan(resolve_rad_s=omega, min_coarse_steps=int(need), window_1_s=t.exponent_window_1_s,
                    exponent_tolerance_1_s=t.exponent_1_s, leading_tolerance_1_s=t.leading_exponent_1_s,
                    mode_tolerance=1.0 - t.mode_mac_min)


def predicted_near_boundary(pred: Prediction, st: SimulationSettings) -> bool:
    """True if the linear prediction puts the speed within ``st.screen_margin_1_s`` of a stability
    boundary, where the step screen would refine anyway (:func:`identify_mbs` ``refine``)."""
    return st.screen_margin_1_s is not None and abs(pred.floquet_max_real_exponent) < st.screen_margin_1_s


def identify_mbs(desc: Description, speed_rpm: float, settings: SimulationSettings | None = None, *,
                 refine: bool = False, options: ModelOptions | None = None, layout: ModelLayout | None = None,
                 plan: StepPlan | None = None, channels: ModalChannels | None = None) -> Identified:
    """Simulate at two step sizes (a third where needed), identify, extrapolate (see module docstring).

    With ``settings.screen_pair`` (the default) the half-step pair (n1/2, n1) is run first;
    if its extrapolated leading exponent is within ``screen_margin_1_s`` of zero, n2 is run
    as well and (n1, n2) is used (:data:`SCREEN_MARGIN_1_S` gives the measured reason).
    ``refine=True`` skips the screen and runs (n1, n2) at once: for a speed the caller
    already knows to be near a stability boundary, where the screen's n1/2 runs (1/7 of
    the point's steps) would only be thrown away. It only ever adds accuracy: a point not
    flagged is still screened and refined on its own identified exponent.

    ``plan`` (:func:`step_plan`, from the modes the verdict judges) raises the pair where
    its coarse step would give fewer than :data:`STEPS_PER_MODE_CYCLE` steps per cycle of
    the fastest mode to resolve (the pair keeps its ratio), and runs a third step, twice the
    finer one, where an estimated error reaches :data:`CHECK_FRACTION` of its tolerance (or a
    judged mode shape's estimate, :data:`MODE_LIMIT_RATIO`, exceeds the MAC tolerance):
    the limit is then extrapolated from the two finer steps, and its error estimate is the
    larger of its distance to the finest step's exponent and to the coarser pair's limit.
    Without ``plan`` the steps are the T_P-based pair alone.

    ``options`` : the multibody model's options (default
    :class:`~mbs_models.exudyn_model.ModelOptions`); its layout of ``desc`` (``layout``, if the
    caller built it, else built here) serves every run of the point.

    ``channels`` (:func:`observation_channels`): every run is observed through these modal
    channels (:func:`fit_at_steps`); the exponents are still the full simulation's, the modes
    are expanded to the full state. None: full-state DMD.

    Raises
    ------
    mbs_models.exudyn_model.SimulationError
        If a simulation diverges or the solver fails.
    """
    from mbs_models.exudyn_model import ModelOptions

    st = settings or SimulationSettings()
    t0 = time.perf_counter()
    opt = ModelOptions() if options is None else options
    layout = opt.layout_for(desc) if layout is None else layout
    fits: dict[int, tuple[Any, list]] = {}

    def run(n: int) -> None:
        if n not in fits:
            fits[n] = fit_at_steps(desc, speed_rpm, n, st, options=opt, layout=layout, channels=channels)

    screened = st.screen_pair is not None and not refine
    pair = st.screen_pair if screened else st.steps_per_period
    floor = plan.min_coarse_steps if plan is not None else 0
    if pair[0] < floor:  # the mode criterion, not T_P, sets the step; the pair keeps its ratio
        pair = (floor, math.ceil(floor * pair[1] / pair[0]))
    for n in pair:
        run(n)
    ex = _extrapolate_pair(fits, pair)
    if screened and abs(float(ex.exponents.real[0])) < st.screen_margin_1_s:
        n1, n2 = st.steps_per_period
        pair = (pair[1], max(n2, math.ceil(pair[1] * n2 / n1)))
        run(pair[1])
        ex = _extrapolate_pair(fits, pair)
    err = _pair_error(fits, pair, ex)
    check = None
    if plan is not None:
        tp0 = fits[pair[1]][0].period_s
        corr = _correction(ex)
        err = plan.limit_errors(corr, _fit_sigma(fits, pair, ex), tp0 / pair[1])
        for k in range(MAX_CHECK_STEPS + UNRESOLVED_CHECK_STEPS):
            mode_err = _mode_errors(fits, pair, ex, _extrapolate_modes(fits, pair, ex))
            check_rule = plan.needs_check if k < MAX_CHECK_STEPS else plan.unresolved
            if not check_rule(ex.exponents, err, corr, mode_err):
                break
            check = 2 * pair[1]
            run(check)
            coarse = ex
            pair = (pair[1], check)
            ex = _extrapolate_pair(fits, pair)
            corr = _correction(ex)
            err = (plan.limit_errors(corr, _fit_sigma(fits, pair, ex), tp0 / pair[1])
                   + _order_uncertainty(coarse, ex))
    id2, runs = fits[pair[1]]
    tp = id2.period_s
    modes = _extrapolate_modes(fits, pair, ex)
    return Identified(
        modes=modes, mode_error_estimate=_mode_errors(fits, pair, ex, modes),
        speed_rpm=float(speed_rpm), period_s=tp, exponents=ex.exponents, exponents_h1=ex.exponents_h1,
        exponents_h2=ex.exponents_h2, error_estimate=err, model_order=int(id2.model_order),
        residual=float(id2.residual), settings=st, step_s=(tp / pair[0], tp / pair[1]),
        wall_time_s=time.perf_counter() - t0,
        max_amplitude_m=max(r.max_amplitude for _, rs in fits.values() for r in rs),
        steps_per_period=(int(pair[0]), int(pair[1])),
        leading_by_steps_1_s={int(n): float(f.max_real_exponent) for n, (f, _) in sorted(fits.items())},
        check_steps_per_period=check,
        resolve_rad_s=plan.resolve_rad_s if plan is not None else None,
    )


def _extrapolate_modes(fits: dict, pair: tuple[int, int], ex: "StepExtrapolation") -> np.ndarray:
    """The identified mode shapes (columns, aligned with ``ex.exponents``), Richardson-extrapolated like
    the exponents: the coarse step's shape scaled onto the fine one's (complex least squares), then
    v2 + (v2 - v1) / ((h1 / h2)^2 - 1).

    The trapezoidal rule's O(h^2) error is in the eigenvectors too: measured at 1969 rpm on the
    anisotropic tube (stiffness_factor_z 0.8, zeta 0.5 %) the leading mode's 1 - MAC against
    Floquet was 2.0e-3 at T_P/200, 1.1e-4 at T_P/400 (over the 1e-4 the MAC tolerance allows)
    and 2.1e-6 extrapolated.
    """
    (id1, _), (id2, _) = fits[pair[0]], fits[pair[1]]
    m1, m2 = np.asarray(id1.modes), np.asarray(id2.modes)
    r = (pair[1] / pair[0]) ** 2 - 1.0
    out = np.empty((m2.shape[0], len(ex.pairs)), dtype=complex)
    for k, (i, j) in enumerate(ex.pairs):
        v1, v2 = m1[:, i], m2[:, j]
        n1 = np.vdot(v1, v1)
        v1 = v1 * (np.vdot(v1, v2) / n1) if abs(n1) > 0 else v1
        out[:, k] = v2 + (v2 - v1) / r
    return out


def _mode_errors(fits: dict, pair: tuple[int, int], ex: "StepExtrapolation", modes: np.ndarray) -> np.ndarray:
    """Estimated 1 - MAC of each extrapolated mode shape: :data:`MODE_LIMIT_RATIO` of its h^2
    correction, 1 - MAC between the extrapolated shape and the finer step's."""
    m2 = np.asarray(fits[pair[1]][0].modes)
    corr = np.array([1.0 - mac(modes[:, k], m2[:, j]) for k, (_, j) in enumerate(ex.pairs)])
    return MODE_LIMIT_RATIO * np.clip(corr, 0.0, None)


def _fit_sigma(fits: dict, pair: tuple[int, int], ex: "StepExtrapolation") -> np.ndarray:
    """The finer identification's one-sigma error of each extrapolated exponent (1/s)."""
    return np.asarray(fits[pair[1]][0].exponent_errors)[[j for _, j in ex.pairs]]


def _correction(ex: "StepExtrapolation") -> np.ndarray:
    """|Re(extrapolated - fine)|: how far the h^2 extrapolation moved each exponent (1/s)."""
    return np.abs(np.real(ex.exponents - ex.exponents_h2))


def _pair_error(fits: dict, pair: tuple[int, int], ex: "StepExtrapolation") -> np.ndarray:
    """|Re(extrapolated - fine)| + the fit's sigma: the finer step's error, an upper bound of the
    limit's (1/s); the estimate without a :class:`StepPlan`."""
    return _correction(ex) + _fit_sigma(fits, pair, ex)


def _extrapolate_pair(fits: dict, pair: tuple[int, int]) -> "StepExtrapolation":
    (id1, r1), (id2, r2) = fits[pair[0]], fits[pair[1]]
    return extrapolate_exponents(id1, id2, (r1[0].step_s, r2[0].step_s), id2.period_s)


def _order_uncertainty(coarse: "StepExtrapolation", fine: "StepExtrapolation") -> np.ndarray:
    """Per exponent of ``fine``, what its h^2 limit may be off because the steps h, h/2, h/4 do
    not change it in the ratio 4 of the h^2 range (1/s).

    With the observed ratio r = (e1 - e2) / (e2 - e3) > 1 (the changes shrink) the limit at the
    observed rate, e3 - (e2 - e3) / (r - 1), differs from the h^2 limit e3 - (e2 - e3) / 3 by
    |e2 - e3| |1/3 - 1/(r - 1)|: zero in the h^2 range (taken as r = 4 within
    :data:`ASYMPTOTIC_RATIO_TOL`), small where a pre-asymptotic coarse
    step made r larger (measured 8.0 at 1265 rpm, zeta 0.32 %: 8e-3 1/s where the limit was
    2e-3 from Floquet and the change of the limit 5.6e-2). Where the changes do not shrink
    (r <= 1, or a sign change) the change of the limit from the coarser pair is taken; changes
    below :data:`STEP_CHANGE_FLOOR_1_S` are noise and add nothing; inf where the exponent has no
    coarser partner. The two pairs share the middle identification (the finer of ``coarse``,
    the coarser of ``fine``), so an exponent is followed through its index there.
    """
    by_middle = {j: k for k, (_, j) in enumerate(coarse.pairs)}
    out = np.full(len(fine.exponents), np.inf)
    for m, (i, _) in enumerate(fine.pairs):
        k = by_middle.get(i)
        if k is None:
            continue
        d12 = float(np.real(coarse.exponents_h1[k] - coarse.exponents_h2[k]))
        d23 = float(np.real(fine.exponents_h1[m] - fine.exponents_h2[m]))
        if abs(d23) < STEP_CHANGE_FLOOR_1_S and abs(d12) < 4 * STEP_CHANGE_FLOOR_1_S:
            out[m] = 0.0
        elif d23 != 0 and abs(d12 / d23 - 4.0) <= ASYMPTOTIC_RATIO_TOL:
            out[m] = 0.0
        elif d23 != 0 and d12 / d23 > 1.0:
            out[m] = abs(d23) * abs(1.0 / 3.0 - 1.0 / (d12 / d23 - 1.0))
        else:
            out[m] = abs(float(np.real(fine.exponents[m] - coarse.exponents[k])))
    return out


def align_imag(e1: np.ndarray, e2: np.ndarray, tp: float) -> np.ndarray:
    """Shift Im e1 by multiples of Omega_P onto the branch of e2 (before extrapolating)."""
    om = 2 * math.pi / tp
    k = np.round((e2.imag - e1.imag) / om)
    return e1 + 1j * k * om


@dataclass(frozen=True)
class StepExtrapolation:
    """Exponents identified at two step sizes, paired, aligned and extrapolated to h -> 0.

    All arrays are sorted by descending Re of the extrapolated exponent.

    exponents : Richardson (h^2) limits, 1/s.
    exponents_h1, exponents_h2 : the paired identified exponents at the coarse / fine step
        (h1 shifted onto the branch of h2, :func:`align_imag`).
    pairs : (index in the h1 identification, index in the h2 identification) per exponent.
    """

    exponents: np.ndarray
    exponents_h1: np.ndarray
    exponents_h2: np.ndarray
    pairs: tuple[tuple[int, int], ...]


def extrapolate_exponents(id1: Any, id2: Any, step_s: tuple[float, float], period_s: float, *,
                          max_multiplier_distance: float = np.inf) -> StepExtrapolation:
    """Pair the exponents of two identifications on the multiplier plane, align, Richardson-extrapolate.

    The one identify -> align -> extrapolate pipeline of the harness (GenericODE2 validation
    and the beam-element check). The trapezoidal rule's exponent error is O(h^2), so the
    limit is e2 + (e2 - e1) / ((h1 / h2)^2 - 1).

    Parameters
    ----------
    id1, id2 : :class:`mbs_models.identification.IdentificationResult` at steps h1 > h2.
    step_s : (h1, h2), s.
    period_s : T_P, s.
    max_multiplier_distance : pairs farther apart on the multiplier plane stay unmatched.
    """
    from mbs_models.identification import match_exponents, richardson

    m = match_exponents(id1.exponents, id2.exponents, period_s, max_multiplier_distance=max_multiplier_distance)
    e1 = np.array([id1.exponents[i] for i, _ in m.pairs], dtype=complex)
    e2 = np.array([id2.exponents[j] for _, j in m.pairs], dtype=complex)
    e1 = align_imag(e1, e2, period_s)
    ext = np.asarray(richardson(e1, e2, step_s[0], step_s[1], order=2), dtype=complex).reshape(-1)
    order = np.argsort(-ext.real)
    pairs = tuple((int(m.pairs[k][0]), int(m.pairs[k][1])) for k in order)
    return StepExtrapolation(exponents=ext[order], exponents_h1=e1[order], exponents_h2=e2[order], pairs=pairs)


@dataclass(frozen=True)
class PointComparison:
    """Judgement at one speed."""

    min_mac: float
    leading_delta_re_1_s: float
    max_window_delta_re_1_s: float
    matched: tuple[dict, ...]
    predicted_stable: bool | None
    identified_stable: bool
    verdict: str
    reasons: tuple[str, ...]
    n_judged: int = 0
    n_not_resolved: int = 0

    def to_dict(self) -> dict:
        return {
            "n_judged": self.n_judged,
            "n_not_resolved": self.n_not_resolved,
            "leading_delta_re_1_s": self.leading_delta_re_1_s,
            "max_window_delta_re_1_s": self.max_window_delta_re_1_s,
            "min_mac": self.min_mac,
            "matched": list(self.matched),
            "predicted_stable": self.predicted_stable,
            "identified_stable": self.identified_stable,
            "verdict": self.verdict,
            "reasons": list(self.reasons),
        }


def mac(a: np.ndarray, b: np.ndarray) -> float:
    """Modal assurance criterion |a^H b|^2 / (|a|^2 |b|^2) of two complex vectors."""
    return float(abs(np.vdot(a, b)) ** 2 / (np.vdot(a, a).real * np.vdot(b, b).real))


#: Two identified exponents are one conjugate pair where they differ by this, relative to the
#: exponent (the real fit returns conjugates to round-off, ~1e-15 relative).
CONJUGATE_RTOL = 1e-9


def leading_pair(exponents: np.ndarray) -> set[int]:
    """Indices of the leading exponent (largest real part) and its conjugate twin(s).

    The pair is judged with the leading exponent's tolerance, by :func:`compare` and by
    :meth:`StepPlan.unresolved` alike (one rule, so a step halving runs exactly where the
    verdict would be *not resolved*)."""
    ex = np.asarray(exponents, dtype=complex)
    i = int(np.argmax(ex.real))
    close = np.abs(ex - np.conj(ex[i])) <= CONJUGATE_RTOL * max(1.0, abs(ex[i]))
    return {i} | {int(k) for k in np.flatnonzero(close)}


def compare(pred: Prediction, identified_exponents: np.ndarray, tol: Tolerances | None = None,
            identified_modes: np.ndarray | None = None,
            error_estimates: np.ndarray | None = None,
            mode_error_estimates: np.ndarray | None = None,
            observed_top_rad_s: float | None = None) -> PointComparison:
    """Match identified exponents (1/s) to the Floquet exponents and judge agreement.

    With ``identified_modes`` (columns aligned with the exponents, full state [y, y'])
    the eigenvectors of every judged pair are compared too (``Tolerances.mode_mac_min``).
    With ``error_estimates`` (1/s, aligned with the exponents) a judged exponent whose
    estimate exceeds the tolerance it is judged with (``exponent_1_s``; the leading pair
    ``leading_exponent_1_s``) is *not resolved*: unless its difference exceeds the tolerance
    plus its estimate (more than the identification's error could explain: then it is
    judged, and disagrees), it counts neither as agreeing nor as disagreeing (its delta, mode
    shape and, for the leading pair, the stability words are not judged), and a point where
    nothing judged disagrees but something is not resolved has the verdict
    :data:`~comparisons.results.verdict_words.NOT_RESOLVED`.

    With ``mode_error_estimates`` (1 - MAC units, aligned with the exponents) a judged mode
    shape is held to 1 - MAC <= (1 - ``mode_mac_min``) + its estimate: where the estimate
    exceeds the MAC tolerance and 1 - MAC is within that sum, the mode is *not resolved* (its
    exponent may still agree); beyond the sum it differs (a wrong model's shapes stay rejected).

    With ``observed_top_rad_s`` (the highest rest frequency of the modal channels the runs were
    observed through, :func:`observation_channels`) a predicted exponent in the window whose
    mode lies above the basis (its frequency, the |Im| of the Hill exponent with the nearest
    multiplier, exceeds it) cannot be seen by the identification: it is *not observed*, counted
    among the not resolved (``n_not_resolved``, its row ``resolved`` false, its delta and shape
    not judged; missing from the identification it is not "not identified"), and a reason says
    so. The window is not cut below the basis: a point whose judged modes are not all observed
    is not confirmed.
    """
    from mbs_models.identification import match_exponents

    t = tol or Tolerances()
    ident_exp = np.asarray(identified_exponents, dtype=complex)
    est = (np.zeros(len(ident_exp)) if error_estimates is None
           else np.asarray(error_estimates, dtype=float).reshape(-1))
    m = match_exponents(ident_exp, pred.floquet_exponents, pred.period_s)
    lead_pred = pred.floquet_max_real_exponent
    unseen = _unobserved(pred, t.exponent_window_1_s, observed_top_rad_s)
    i_lead = int(np.argmax(ident_exp.real))
    ident_max = float(ident_exp.real[i_lead])
    lead_delta = float(ident_max - lead_pred)
    lead_limit = t.leading_exponent_1_s
    lead_resolved = bool(est[i_lead] <= lead_limit or abs(lead_delta) > lead_limit + est[i_lead])
    if int(np.argmax(pred.floquet_exponents.real)) in unseen:  # the leading mode is above the basis
        lead_resolved = False
    twins = leading_pair(ident_exp)
    matched = []
    window_delta = 0.0
    min_mac = 1.0
    mac_tol = 1.0 - t.mode_mac_min
    mest = (None if mode_error_estimates is None
            else np.asarray([np.inf if x is None else x for x in mode_error_estimates], dtype=float).reshape(-1))
    reasons = []
    n_judged = n_not_resolved = 0
    lead_counted = False
    if identified_modes is None and t.mode_mac_min > 0:
        reasons.append("no identified mode shapes to compare (the MAC check cannot be skipped)")
    for (i, j), dre in zip(m.pairs, m.real_differences):
        p = pred.floquet_exponents[j]
        row = {"predicted": [float(p.real), float(p.imag)],
               "identified": [float(ident_exp[i].real), float(ident_exp[i].imag)],
               "delta_re_1_s": float(dre), "judged": bool(p.real > t.exponent_window_1_s)}
        if identified_modes is not None and pred.floquet_modes is not None:
            row["mac"] = mac(np.asarray(identified_modes)[:, i], pred.floquet_modes[:, j])
        if error_estimates is not None:
            row["error_estimate_1_s"] = float(est[i])
        if mest is not None and "mac" in row:
            row["mode_error_estimate"] = float(mest[i])
        beyond = False
        if row["judged"] and j in unseen:  # above the observed basis: its partner cannot be its mode
            n_judged += 1
            row["resolved"] = False
            n_not_resolved += 1
            lead_counted = lead_counted or i in twins
        elif row["judged"]:
            n_judged += 1
            limit = lead_limit if i in twins else t.exponent_1_s
            row["resolved"] = bool(est[i] <= limit)
            beyond = abs(float(dre)) > limit + est[i]  # more than the estimate could explain
            if not row["resolved"] and not beyond:
                n_not_resolved += 1
                lead_counted = lead_counted or i in twins
            if "mode_error_estimate" in row and (row["resolved"] or beyond):
                # the shape's own estimate: unresolved unless 1 - MAC exceeds tolerance + estimate
                row["mode_resolved"] = bool(row["mode_error_estimate"] <= mac_tol
                                            or not (1.0 - row["mac"] <= mac_tol + row["mode_error_estimate"]))
                if not row["mode_resolved"]:
                    n_not_resolved += 1
        matched.append(row)
        if row["judged"] and (row["resolved"] or beyond):
            window_delta = max(window_delta, abs(float(dre)))
            if "mac" in row and row.get("mode_resolved", True):
                min_mac = row["mac"] if not np.isfinite(row["mac"]) else min(min_mac, row["mac"])
    extra = [i for i in m.unmatched_identified if ident_exp[i].real > t.exponent_window_1_s]
    if extra:
        reasons.append(f"{len(extra)} identified exponent(s) with Re > {t.exponent_window_1_s} 1/s have no "
                       "predicted partner")
    if not np.isfinite(min_mac) or min_mac < t.mode_mac_min:
        reasons.append(f"a judged mode shape differs: MAC = {min_mac:.6f} (< {t.mode_mac_min})")
    missing = [j for j in m.unmatched_predicted if pred.floquet_exponents[j].real > t.exponent_window_1_s]
    unseen_missing = [j for j in missing if j in unseen]
    n_not_resolved += len(unseen_missing)
    missing = [j for j in missing if j not in unseen]
    if missing:
        reasons.append(f"{len(missing)} predicted exponent(s) with Re > {t.exponent_window_1_s} 1/s not identified")
    if window_delta > t.exponent_1_s:
        reasons.append(f"an exponent with Re > {t.exponent_window_1_s} 1/s differs by {window_delta:.3e} 1/s "
                       f"(> {t.exponent_1_s:g})")
    judged = judge_leading_exponent(lead_pred, ident_max, period_s=pred.period_s,
                                    tolerance_1_s=t.leading_exponent_1_s, sign_resolution_1_s=t.marginal_1_s)
    if lead_resolved:
        reasons.extend(judged.reasons)
    elif not lead_counted:
        n_not_resolved += 1
    verdict = DISAGREE if reasons else NOT_RESOLVED if n_not_resolved else AGREE
    if verdict == NOT_RESOLVED and n_not_resolved > len(unseen):
        reasons.append(f"{n_not_resolved - len(unseen)} judged exponent(s) or mode shape(s) not resolved: the "
                       "identification's error estimate exceeds the tolerance (a finer step or a longer record "
                       "would resolve them)")
    if unseen:
        reasons.append(f"{len(unseen)} predicted exponent(s) with Re > {t.exponent_window_1_s} 1/s not observed: "
                       f"their modes lie above the observed modal basis (top {observed_top_rad_s:.6g} rad/s; a basis "
                       "with more modes per plane would observe them)")
    return PointComparison(
        min_mac=min_mac,
        leading_delta_re_1_s=lead_delta, max_window_delta_re_1_s=window_delta, matched=tuple(matched),
        predicted_stable=judged.predicted_stable if lead_resolved else None,
        identified_stable=judged.identified_stable,
        verdict=verdict, reasons=tuple(reasons), n_judged=n_judged, n_not_resolved=n_not_resolved,
    )


def _unobserved(pred: Prediction, window_1_s: float, top_rad_s: float | None) -> set[int]:
    """Indices of the predicted Floquet exponents in the window whose mode lies above ``top_rad_s``.

    A Floquet exponent's imaginary part is folded into one parameter frequency; its mode's own
    frequency is the |Im| of the Hill exponent with the nearest multiplier exp(rho T_P).
    """
    if top_rad_s is None:
        return set()
    fe = np.asarray(pred.floquet_exponents, dtype=complex)
    he = np.asarray(pred.hill_exponents, dtype=complex)
    he = he[np.isfinite(he)]
    if he.size == 0:
        return set()
    tp = pred.period_s
    dist = np.abs(np.exp(fe[:, None] * tp) - np.exp(he[None, :] * tp))
    freq = np.abs(he.imag[np.argmin(dist, axis=1)])
    return {int(j) for j in np.flatnonzero((fe.real > window_1_s) & (freq > top_rad_s))}


def validate_speed(desc: Description, speed_rpm: float, settings: SimulationSettings | None = None,
                   tolerances: Tolerances | None = None, harmonics: int | None = None) -> dict:
    """Predict, simulate, identify, compare at one speed; never raises for a failed point.

    Returns the JSON-able per-speed entry of ``results.json`` (``status`` "ok" or "failed"
    with ``message``).
    """
    st = settings or SimulationSettings()
    entry: dict[str, Any] = {"speed_rpm": float(speed_rpm), "status": "ok", "message": ""}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        _validate_into(entry, desc, speed_rpm, st, tolerances, harmonics)
    if caught:
        entry["warnings"] = sorted({f"{w.category.__name__}: {w.message}" for w in caught})
    return entry


def numerical_failures() -> tuple[type[BaseException], ...]:
    """The numerical failures a sweep point may end in: the multibody integration
    (:class:`mbs_models.exudyn_model.SimulationError`) and the identification
    (:class:`mbs_models.identification.IdentificationError`) and the linear prediction
    (:class:`PredictionError`, a monodromy that is not finite).

    Such a point is recorded as failed, with its message and traceback (``traceback`` of the
    entry, kept in ``DIR/points/`` and ``results.json``), and the sweep goes on. Anything
    else is a bug and propagates: the command exits 3 with its traceback.
    """
    from mbs_models.exudyn_model import SimulationError
    from mbs_models.identification import IdentificationError

    return (SimulationError, IdentificationError, PredictionError)


def _validate_into(entry: dict, desc: Description, speed_rpm: float, st: SimulationSettings,
                   tolerances: Tolerances | None, harmonics: int | None) -> None:
    try:
        pred = predict(desc, speed_rpm, harmonics=harmonics)
        entry.update(pred.to_dict())
        if pred.modes_per_plane is not None:  # a fine mesh: the linear side solved on a modal basis
            entry["reduction_modes_per_plane"] = pred.modes_per_plane
            entry["reduction_error_1_s"] = pred.reduction_error_1_s
        plan = step_plan(pred, tolerances)
        channels = observation_channels(desc, plan)
        options = multibody_options(channels)
        layout = options.layout_for(desc)
        ident = identify_mbs(desc, speed_rpm, st, refine=predicted_near_boundary(pred, st), plan=plan,
                             channels=channels, options=options, layout=layout)
        entry["identified"] = ident.to_dict()
        t = tolerances or Tolerances()
        cmp_ = compare(pred, ident.exponents, t, ident.modes, ident.error_estimate, ident.mode_error_estimate,
                       observed_top_rad_s=None if channels is None else channels.top_rad_s)
        entry["tolerances"] = t.to_dict()
        entry.update(cmp_.to_dict())
        per_cycle = plan.steps_per_mode_cycle(ident.steps_per_period[0], ident.period_s)
        entry["settings"] = {
            "step_s": list(ident.step_s), "steps_per_period": list(ident.steps_per_period), "periods": st.periods, "duration_s": st.periods * ident.period_s,
            "amplitude_m": st.amplitude_m, "trajectories": n_trajectories(desc, st, channels),
            "max_amplitude_m": ident.max_amplitude_m, "richardson_order": 2,
            "wall_time_s": ident.wall_time_s,
            "resolve_rad_s": plan.resolve_rad_s,
            "steps_per_mode_cycle": per_cycle,
            "check_steps_per_period": ident.check_steps_per_period,
        }
        if channels is not None:  # what the identification could see (absent: every state)
            entry["settings"].update({
                "observed_modes_per_plane": channels.modes_per_plane, "observed_top_rad_s": channels.top_rad_s,
                "transient_periods": _transient_periods(channels, speed_rpm)})
        if options.reduction_cutoff_rad_s is not None:  # the runs' tube (absent: the full fem tube)
            red = layout.geometry.reduction
            entry["settings"].update({"mbs_tube_modes": red.n_modes,
                                      "mbs_tube_cutoff_rad_s": float(options.reduction_cutoff_rad_s)})
    except numerical_failures() as exc:  # a sweep records why a point failed and goes on; a bug propagates
        logger.info("validate point at %g rpm failed", float(speed_rpm), exc_info=True)
        entry["status"] = "failed"
        entry["verdict"] = FAILED
        entry["message"] = f"{type(exc).__name__}: {exc}"
        entry["traceback"] = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
