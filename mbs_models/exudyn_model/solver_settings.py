"""Exudyn's implicit time-integration settings and how this package keeps Exudyn quiet.

:class:`SolverSettings` is written into an ``exu.SimulationSettings`` by
:func:`quiet_settings`, which also turns off every file, image and console output;
:func:`quiet_exudyn` silences the console around any Exudyn call.
"""

from __future__ import annotations

import contextlib
import dataclasses
from dataclasses import dataclass
from typing import Any, Iterator

import exudyn as exu

__all__ = ["SolverSettings", "BEAM_ELEMENT_SOLVER", "quiet_exudyn", "quiet_settings"]


@contextlib.contextmanager
def quiet_exudyn() -> Iterator[None]:
    """Silence Exudyn's console output while it runs (restored afterwards)."""
    cfg = exu.config
    old = cfg.printToConsole
    cfg.printToConsole = False
    try:
        yield
    finally:
        cfg.printToConsole = old


@dataclass(frozen=True)
class SolverSettings:
    """Implicit time-integration settings (Exudyn ``timeIntegration``).

    Attributes
    ----------
    use_newmark : Newmark mode of the generalized-alpha solver.
    newmark_beta, newmark_gamma : 1/4, 1/2 is the trapezoidal rule (no numerical damping).
    use_index2_constraints : velocity-level (index 2) constraints; index 3 with
        spectral radius 1 lost Newton convergence at speed in a prototype.
    spectral_radius : only used without Newmark (generalized alpha).
    use_modified_newton : reuse the Jacobian within a step.
    newton_absolute_tolerance, newton_relative_tolerance : Newton tolerances (None: Exudyn's).
        Measured at 1125 rpm, amplitude 1e-6 m: full Newton with Exudyn's defaults
        (1e-10 / 1e-8) stopped early and added an artificial energy decay of ~1e-5 per
        period; modified Newton with relative 1e-10 agrees with a 1e-13 reference to
        2e-9 (relative state error) and runs ~2x faster.
    max_newton_iterations : per step.
    adaptive_step : False so that a Newton failure is an error instead of a silent step cut.
    sparse_solver : Eigen's sparse LU instead of Exudyn's dense one. Needed for k copies
        in one system (:func:`build_copies`): dense LU grows as (k n)^3, measured (shared
        machine) 10 copies 27 s dense vs 5.5 s sparse for 6000 steps; one copy 0.54 vs 0.47 s.
    """

    use_newmark: bool = True
    newmark_beta: float = 0.25
    newmark_gamma: float = 0.5
    use_index2_constraints: bool = True
    spectral_radius: float = 1.0
    use_modified_newton: bool = True
    newton_absolute_tolerance: float | None = 1e-14
    newton_relative_tolerance: float | None = 1e-10
    max_newton_iterations: int = 25
    adaptive_step: bool = False
    sparse_solver: bool = False

    def apply(self, ss: Any) -> None:
        """Write these settings into an ``exu.SimulationSettings``."""
        ti = ss.timeIntegration
        ga = ti.generalizedAlpha
        ga.useNewmark = bool(self.use_newmark)
        ga.newmarkBeta = float(self.newmark_beta)
        ga.newmarkGamma = float(self.newmark_gamma)
        ga.useIndex2Constraints = bool(self.use_index2_constraints)
        ga.spectralRadius = float(self.spectral_radius)
        ga.computeInitialAccelerations = True
        ti.newton.useModifiedNewton = bool(self.use_modified_newton)
        if self.newton_absolute_tolerance is not None:
            ti.newton.absoluteTolerance = float(self.newton_absolute_tolerance)
        if self.newton_relative_tolerance is not None:
            ti.newton.relativeTolerance = float(self.newton_relative_tolerance)
        ti.newton.maxIterations = int(self.max_newton_iterations)
        ti.adaptiveStep = bool(self.adaptive_step)
        if self.sparse_solver:
            ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
        ti.verboseMode = 0
        ti.verboseModeFile = 0

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


#: What a prototype found for the beam-element tube: the element's residual floor is
#: ~1e-7, so Exudyn's default tolerances cannot be met (it silently cut the step).
#: Here (amplitude 1e-6 m, 24 elements, 1125 rpm) an absolute tolerance of 1e-9 converged
#: without step cuts (adaptive steps are off, so a failure would be an error) and agreed
#: to 1e-6 (relative) with the prototype's 1e-6 at the same speed.
BEAM_ELEMENT_SOLVER = SolverSettings(use_modified_newton=True, newton_absolute_tolerance=1e-9,
                                     newton_relative_tolerance=1e-10)


def quiet_settings(solver: SolverSettings) -> Any:
    """A fresh ``exu.SimulationSettings`` with ``solver`` applied and every output switched off.

    No solution, restart or image files, no sensor file headers, no solver console output:
    what every run and linearisation of this package uses.
    """
    ss = exu.SimulationSettings()
    ss.solution.file.write = False
    ss.solution.restart.write = False
    ss.solution.sensors.writeHeader = False
    ss.solution.recordImagesInterval = -1
    ss.timeIntegration.verboseMode = 0
    ss.timeIntegration.verboseModeFile = 0
    ss.staticSolver.verboseMode = 0
    solver.apply(ss)
    return ss
