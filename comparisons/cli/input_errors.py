"""The typed errors that mean "the input was wrong": the command line maps them to exit status 2.

Each message names the field or option and its value. The registry is a tuple of the classes
themselves, imported from the modules that define them: a class renamed or moved fails when
this module is imported (``tests/test_input_errors.py`` imports it), not as a bad input that a
user then sees reported as a bug. Every other typed error of the code base is listed in
:data:`NOT_INPUT_ERRORS` with the reason it is not the user's (the same test holds the two
lists to the classes the packages define).

The command line imports this module only when an exception reaches it (the modules below
import scipy, matplotlib and exudyn; a command that never fails does not pay for them).
"""

from __future__ import annotations

from comparisons.campaign.export import ExportError
from comparisons.campaign.plan import PlanError
from comparisons.campaign.store import StoreError
from comparisons.harness.baseline import BaselineError
from comparisons.harness.beam_check import BeamCheckError
from comparisons.harness.executor import ExecutorError
from comparisons.harness.rig_tests import ExperimentError
from comparisons.harness.spin_test import SpinTestError
from comparisons.harness.validate import StoredResultsError
from comparisons.report.figures.style import PlotError
from comparisons.report.html import ReportError
from comparisons.results.dir_lock import DirectoryLockedError
from comparisons.results.limits import UsageError
from comparisons.results.schema import SchemaError
from comparisons.testlab.ema import EmaError
from comparisons.testlab.frf import FrfError
from comparisons.testlab.orders import OrderError
from comparisons.testlab.periodic_id import PeriodicIdError
from comparisons.testlab.uff import UffError
from linear_models.calibration import CalibrationError
from linear_models.campbell import CampbellError
from linear_models.forced import ForcedResponseError
from linear_models.ramp import RampError
from linear_models.reduction import ReductionError
from mbs_models.coordinate_map import CoordinateMapError
from mbs_models.experiments import ExperimentInputError
from mbs_models.exudyn_model.model_inputs import ModelInputError, SimulationError
from physical_description import DescriptionError
from physical_description.results import ResultsError

__all__ = ["INPUT_ERRORS", "NOT_INPUT_ERRORS"]

#: Exception classes of bad input (exit 2, one line). ``OSError`` (a file-system refusal, its
#: message names the path) is bad input too and is tested for by the command line itself.
INPUT_ERRORS: tuple[type[Exception], ...] = (
    DescriptionError,
    ResultsError,
    SchemaError,
    ExecutorError,
    PlanError,
    StoreError,
    ExportError,
    ExperimentError,
    SpinTestError,
    FrfError,
    UffError,
    EmaError,
    OrderError,
    PeriodicIdError,
    ForcedResponseError,
    RampError,
    UsageError,
    StoredResultsError,
    BaselineError,
    BeamCheckError,
    PlotError,
    ReportError,
    DirectoryLockedError,
    # raised on a value the user chose that only the numerics can judge (modes beyond the
    # mesh, an unreachable calibration target); the numerics' other argument errors would
    # mean the CLI passed something it did not check: a bug, exit 3
    CampbellError,
    CalibrationError,
    ReductionError,
    # a diverging or unidentifiable multibody run at the requested settings (names speed and time)
    SimulationError,
    ModelInputError,
    CoordinateMapError,
    ExperimentInputError,
)

#: The typed errors that are not the user's, by class name, with the reason: reaching the
#: command line they are a bug in rotorstab (exit 3 with the traceback in a log).
NOT_INPUT_ERRORS: dict[str, str] = {
    "BandOriginError": "arguments the band-origin code gets from the map, never from the user",
    "MapError": "arguments the CLI checks before the map (speeds, grids, methods)",
    "StabilityError": "a non-finite exponent given to the one stability rule: a numerics bug",
    "NotIsotropicError": "the rotating-frame reference is only called on isotropic tubes",
    "HillError": "Hill truncation and sizes are checked by the CLI's limits first",
    "PeriodicSystemError": "malformed periodic matrices, built by the code, never by the user",
    "MethodError": "a method name from the CLI's choices (a plan's is re-raised as PlanError)",
    "FloquetError": "Floquet sizes and steps are checked by the CLI's limits first",
    "FineMeshError": "tolerances and start sizes the command sets, the mesh size checked by its limit",
    "MeshPolicyError": "mode counts from the fine-mesh policy's own basis ladder, never the user's",
    "IdentificationError": "an unidentifiable response; validate records it as a failed point",
    "FloquetOverflowError": "a system that overflows within one period; validate turns it into a PredictionError",
    "PredictionError": "a linear model whose monodromy overflows; validate records a failed point or a rejected mutation",
    "ModelStructureError": "the Exudyn model built wrongly: a bug in the model builder",
    "TubeReductionError": "the Craig-Bampton cutoff the harness sets; a model option's is re-raised as ModelInputError",
}
