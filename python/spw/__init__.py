"""spw: the 3-RSR spheroid parallel wrist from Python and NumPy.

Exact kinematics, the full rigid-body model and the paper's lumped estimate,
MATLAB-compatible fuzzy inference, scenarios and their closed-loop runs,
comparisons and studies: a thin layer over the Rust library spw, which does
all the work. Units are SI and radians; arrays are float64. Every per-state
function takes one state, shape (3,), or a batch, shape (N, 3), and runs a
batch without returning to Python per state (large batches release the GIL).

Errors are exceptions that keep spw's messages: ``SpwError`` (a
``ValueError``) for bad input, with the subclasses ``UnreachableError``,
``SingularError``, ``FisError``, ``NumericalError`` and ``FileError`` (also an
``OSError``).
"""

from ._spw import (
    FileError,
    FisError,
    FullModel,
    FuzzySystem,
    LumpedModel,
    Mechanism,
    Model,
    NumericalError,
    Plant,
    RunResult,
    Scenario,
    Simulation,
    SingularError,
    SpwError,
    UnreachableError,
    __version__,
    compare,
    forward_kinematics,
    forward_kinematics_pose,
    inverse_kinematics,
    jacobian,
    sweep,
)

__all__ = [
    "FileError",
    "FisError",
    "FullModel",
    "FuzzySystem",
    "LumpedModel",
    "Mechanism",
    "Model",
    "NumericalError",
    "Plant",
    "RunResult",
    "Scenario",
    "Simulation",
    "SingularError",
    "SpwError",
    "UnreachableError",
    "__version__",
    "compare",
    "forward_kinematics",
    "forward_kinematics_pose",
    "inverse_kinematics",
    "jacobian",
    "sweep",
]
