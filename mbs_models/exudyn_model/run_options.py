"""What a simulation is asked for besides the physics: how the model is built and the time grid.

:class:`ModelOptions` says which tube, how damped, which solver, which sensors and when a
run diverges; :class:`TimeGrid` says how long, at which step and what is kept. Both are
checked when made, so a bad option fails where it is written, with the option's name.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from physical_description import Description

from .model_inputs import (
    DEFAULT_BEAM_ELEMENTS,
    DEFAULT_GROWTH_LIMIT,
    TUBE_BEAM_ELEMENTS,
    TUBE_CRAIG_BAMPTON,
    TUBE_GENERIC_ODE2,
    TUBE_KINDS,
    ModelInputError,
)
from .model_layout import ModelLayout
from .solver_settings import BEAM_ELEMENT_SOLVER, SolverSettings

__all__ = ["SAMPLE_STROBOSCOPIC", "SAMPLE_EVERY_STEP", "SAMPLES", "ModelOptions", "TimeGrid"]

#: Samples of a run: the states at t = k T_P, or at every step.
SAMPLE_STROBOSCOPIC = "stroboscopic"
SAMPLE_EVERY_STEP = "every_step"
SAMPLES = (SAMPLE_STROBOSCOPIC, SAMPLE_EVERY_STEP)


@dataclass(frozen=True)
class ModelOptions:
    """How the multibody model is built and a run of it judged (the physics is the description).

    Attributes
    ----------
    tube : :data:`~mbs_models.exudyn_model.TUBE_GENERIC_ODE2` (the fem matrices),
        :data:`~mbs_models.exudyn_model.TUBE_BEAM_ELEMENTS` (Exudyn's beams) or
        :data:`~mbs_models.exudyn_model.TUBE_CRAIG_BAMPTON` (the fem tube reduced on its tip).
    n_elements : number of beam elements (beam-element tube only).
    include_damping : GenericODE2 tube: use the modal damping matrix of the description.
    lateral_dashpot_n_s_m : beam-element tube: lumped lateral dashpots to ground at every
        non-sleeve node (N s/m); the element's own section damping is not used.
    solver : integrator settings; None: Newmark/trapezoidal with index-2 constraints, for
        the beam-element tube :data:`~mbs_models.exudyn_model.BEAM_ELEMENT_SOLVER`
        (:meth:`solver_settings`).
    reduction_cutoff_rad_s : Craig-Bampton tube only: keep every fixed-interface mode up to
        this frequency, rad/s (:func:`mbs_models.tube_reduction.craig_bampton_tube`).
    tip_sensors : add tip displacement / acceleration sensors.
    growth_limit : a run whose displacement exceeds ``growth_limit`` times the initial
        amplitude is a divergence.

    Raises
    ------
    ModelInputError
        On construction, for an unknown tube or a bad number (names the option and value).
    """

    tube: str = TUBE_GENERIC_ODE2
    n_elements: int = DEFAULT_BEAM_ELEMENTS
    include_damping: bool = True
    lateral_dashpot_n_s_m: float = 0.0
    solver: SolverSettings | None = None
    tip_sensors: bool = True
    growth_limit: float = DEFAULT_GROWTH_LIMIT
    reduction_cutoff_rad_s: float | None = None

    def __post_init__(self) -> None:
        if self.tube not in TUBE_KINDS:
            raise ModelInputError(f"tube = {self.tube!r}: expected one of {', '.join(TUBE_KINDS)}")
        n = self.n_elements
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ModelInputError(f"n_elements = {n!r}: expected a whole number")
        d = self.lateral_dashpot_n_s_m
        if not (math.isfinite(d) and d >= 0):
            raise ModelInputError(f"lateral_dashpot_n_s_m = {d!r}: must be finite and >= 0")
        if self.solver is not None and not isinstance(self.solver, SolverSettings):
            raise ModelInputError(f"solver = {self.solver!r}: expected SolverSettings or None")
        c = self.reduction_cutoff_rad_s
        if self.tube == TUBE_CRAIG_BAMPTON:
            if isinstance(c, bool) or not isinstance(c, (int, float)) or not (math.isfinite(c) and c > 0):
                raise ModelInputError(f"reduction_cutoff_rad_s = {c!r}: the '{TUBE_CRAIG_BAMPTON}' tube needs a "
                                      "finite cutoff > 0 (rad/s)")
        elif c is not None:
            raise ModelInputError(f"reduction_cutoff_rad_s = {c!r}: only the '{TUBE_CRAIG_BAMPTON}' tube is reduced")
        g = self.growth_limit
        if not (isinstance(g, (int, float)) and math.isfinite(g) and g > 0):
            raise ModelInputError(f"growth_limit = {g!r}: must be a finite number > 0")

    def solver_settings(self) -> SolverSettings:
        """The solver of the run: ``solver``, or the default for the tube."""
        if self.solver is not None:
            return self.solver
        return BEAM_ELEMENT_SOLVER if self.tube == TUBE_BEAM_ELEMENTS else SolverSettings()

    def layout_for(self, desc: Description) -> ModelLayout:
        """The :class:`~mbs_models.exudyn_model.ModelLayout` of ``desc`` for these options (build once, reuse)."""
        return ModelLayout.build(desc, self.tube, self.n_elements, cutoff_rad_s=self.reduction_cutoff_rad_s,
                                 include_damping=self.include_damping)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class TimeGrid:
    """The time steps of a run and which of them are kept.

    Attributes
    ----------
    duration_s : simulated time, s; rounded to a whole number of steps.
    step_s : requested step, s; rounded so that T_P = pi/omega is a whole number of steps.
    steps_per_period : alternatively, steps per T_P (exactly one of the two).
    sample : :data:`SAMPLE_STROBOSCOPIC` (states at t = k T_P) or :data:`SAMPLE_EVERY_STEP`.
    store_every_step : False writes the sensors at t = k T_P only (``sample`` must be
        stroboscopic and the duration a whole number of periods, :meth:`steps`): what
        identification uses; ~3 % faster, and no per-step history is kept in memory
        (:func:`~mbs_models.exudyn_model.solve`). The divergence checks then see the samples
        only (a NaN or a growing response persists, so it is still caught, at the next
        sample), and the tip arrays are stroboscopic.

    Raises
    ------
    ModelInputError
        On construction: not exactly one of ``step_s`` / ``steps_per_period``, a step or
        duration that is not a finite number > 0, an unknown ``sample``, or
        ``store_every_step=False`` with every-step samples.
    """

    duration_s: float
    step_s: float | None = None
    steps_per_period: int | None = None
    sample: str = SAMPLE_STROBOSCOPIC
    store_every_step: bool = True

    def __post_init__(self) -> None:
        if self.sample not in SAMPLES:
            raise ModelInputError(f"sample = {self.sample!r}: expected 'stroboscopic' or 'every_step'")
        if not self.store_every_step and self.sample != SAMPLE_STROBOSCOPIC:
            raise ModelInputError(f"store_every_step = False with sample = {self.sample!r}: only stroboscopic "
                                  "samples are stored then; use sample = 'stroboscopic'")
        step_s, steps_per_period = self.step_s, self.steps_per_period
        if (step_s is None) == (steps_per_period is None):
            raise ModelInputError("give exactly one of step_s and steps_per_period")
        if steps_per_period is not None:
            if (isinstance(steps_per_period, bool) or int(steps_per_period) != steps_per_period
                    or steps_per_period < 1):
                raise ModelInputError(f"steps_per_period = {steps_per_period!r}: expected a whole number >= 1")
        elif not math.isfinite(step_s) or step_s <= 0:
            raise ModelInputError(f"step_s = {step_s!r}: must be a finite number > 0 (s)")
        if not math.isfinite(self.duration_s) or self.duration_s <= 0:
            raise ModelInputError(f"duration_s = {self.duration_s!r}: must be a finite number > 0 (s)")

    def steps(self, period_s: float) -> tuple[int, int]:
        """(steps per T_P, number of steps) for the parameter period ``period_s`` = T_P.

        Raises
        ------
        ModelInputError
            ``store_every_step=False`` and the duration is not a whole number of periods.
        """
        if self.steps_per_period is not None:
            n_per = int(self.steps_per_period)
        else:
            n_per = max(1, int(round(period_s / self.step_s)))
        h = period_s / n_per
        n_steps = max(1, int(round(self.duration_s / h)))
        if not self.store_every_step and n_steps % n_per:
            raise ModelInputError(f"duration_s = {self.duration_s!r} with store_every_step = False: must be a "
                                  f"whole number of parameter periods T_P = {period_s:.6g} s")
        return n_per, n_steps

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)
