"""Type stubs of the compiled extension spw._spw (re-exported by spw).

Units are SI and radians throughout; arrays are float64. A per-state argument
of shape (3,) gives a single result; (N, 3) gives a batch with a leading N.
"""

from collections.abc import Iterable, Sequence
from os import PathLike
from typing import Any, Optional, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]
StrPath = Union[str, "PathLike[str]"]

class SpwError(ValueError):
    """Bad input to spw, with spw's message."""

class UnreachableError(SpwError):
    """A point outside the reach of a leg of the wrist."""

class SingularError(SpwError):
    """A configuration at or too close to a singularity, or degenerate (no defined kinematics)."""

class FisError(SpwError):
    """A MATLAB .fis file spw cannot read (the message names the file and the line)."""

class NumericalError(SpwError):
    """A numerical failure of the model, or a non-finite number where a finite one is needed."""

class FileError(SpwError, OSError):
    """A file spw cannot read or write."""

class Mechanism:
    """The wrist's parameters, validated. Keyword arguments: the [mechanism] keys (SI)."""

    def __init__(
        self,
        *,
        base_radius: float = ...,
        platform_radius: float = ...,
        master_length: float = ...,
        driven_length: float = ...,
        master_mass: float = ...,
        driven_mass: float = ...,
        platform_mass: float = ...,
        motor_inertia: float = ...,
        gravity: float = ...,
        master_link_inertia: float = ...,
        driven_link_inertia: float = ...,
        payload_mass: float = ...,
        payload_offset: ArrayLike = ...,
        payload_inertia: ArrayLike = ...,
    ) -> None: ...
    @property
    def params(self) -> dict[str, Any]:
        """Every parameter, SI, keyed as in [mechanism]."""

def inverse_kinematics(
    mech: Mechanism, p: ArrayLike, knee: Union[str, Sequence[str], None] = None
) -> FloatArray:
    """Joint angles q (rad) for the platform centre p (m); (3,) or (N, 3). knee: "out" (default) or "in"."""

def forward_kinematics(mech: Mechanism, q: ArrayLike) -> FloatArray:
    """Platform centre p (m) at joint angles q (rad); (3,) or (N, 3)."""

def forward_kinematics_pose(mech: Mechanism, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """(p, R): platform centre (m) and rotation platform -> base; (3,), (3, 3) or batched."""

def jacobian(mech: Mechanism, q: ArrayLike) -> FloatArray:
    """J with dp/dt = J dq/dt (m/rad); (3, 3) or (N, 3, 3)."""

class Model:
    """A dynamics model: tau = M(q) qdd + c(q, qd) + g(q) (eq. 7)."""

    @property
    def mechanism(self) -> Mechanism: ...
    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """M(q), kg m^2: (3, 3) or (N, 3, 3)."""
    def velocity_product(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """c(q, qd) = C(q, qd) qd, N m."""
    def gravity(self, q: ArrayLike) -> FloatArray:
        """g(q), N m."""
    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray:
        """tau = M qdd + c + g, N m."""
    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> FloatArray:
        """qdd = M^-1 (tau - c - g), rad/s^2."""
    def energy(self, q: ArrayLike, qd: ArrayLike) -> tuple[Any, Any]:
        """(kinetic, potential), J: floats, or two (N,) arrays for a batch."""
    def _noop(self, q: object, qd: object, tau: object) -> None:
        """Baseline for python/bench.py: a call that does nothing."""
    def _noop_arrays(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> FloatArray:
        """Baseline for python/bench.py: forward_dynamics's conversions, no physics (zeros)."""

class FullModel(Model):
    """The full rigid-body model (the virtual prototype), optionally with a payload."""

    def __init__(
        self,
        mech: Optional[Mechanism] = None,
        *,
        payload_mass: Optional[float] = None,
        payload_offset: Optional[Sequence[float]] = None,
        payload_inertia: Optional[Sequence[Sequence[float]]] = None,
    ) -> None: ...

class LumpedModel(Model):
    """The paper's lumped estimate (eq. 1-14); variant "paper" or "consistent"."""

    def __init__(self, mech: Optional[Mechanism] = None, *, variant: str = "paper") -> None: ...
    @property
    def variant(self) -> str: ...

class FuzzySystem:
    """A Mamdani or Sugeno fuzzy inference system (MATLAB .fis)."""

    @staticmethod
    def load(path: StrPath) -> FuzzySystem: ...
    @staticmethod
    def from_fis(text: str) -> FuzzySystem: ...
    @staticmethod
    def default_self_tuning() -> FuzzySystem: ...
    def save(self, path: StrPath) -> None: ...
    def to_fis(self) -> str: ...
    @property
    def name(self) -> str: ...
    @property
    def kind(self) -> str: ...
    @property
    def inputs(self) -> list[dict[str, Any]]: ...
    @property
    def outputs(self) -> list[dict[str, Any]]: ...
    @property
    def rules(self) -> list[dict[str, Any]]: ...
    @property
    def methods(self) -> dict[str, str]: ...
    def evaluate(self, x: ArrayLike, samples: int = 101) -> FloatArray:
        """(n_in,) -> (n_out,), (N, n_in) -> (N, n_out); samples=0 is exact."""
    def describe(self) -> str: ...

class RunResult:
    """A finished (or stopped) run."""

    @property
    def timeseries(self) -> dict[str, FloatArray]:
        """The columns of timeseries.csv, one value per control step."""
    @property
    def summary(self) -> dict[str, Any]:
        """summary.json: metrics, status, failure, counts."""
    @property
    def controller(self) -> str: ...
    @property
    def completed(self) -> bool: ...

class Scenario:
    """One simulated run (a TOML scenario)."""

    @staticmethod
    def load(path: StrPath) -> Scenario: ...
    @staticmethod
    def default() -> Scenario: ...
    @staticmethod
    def from_toml(text: str, base_dir: StrPath = ...) -> Scenario: ...
    def set(self, path: str, value: Any) -> None: ...
    def get(self, path: str) -> Any: ...
    def to_toml(self) -> str: ...
    def to_dict(self) -> dict[str, Any]: ...
    @property
    def name(self) -> str: ...
    def run(self) -> RunResult: ...
    def warnings(self) -> list[str]:
        """What may make the run's numbers mean less than they seem (e.g. an RK4 step too long for the friction)."""
    def reference(self, t: ArrayLike) -> dict[str, FloatArray]:
        """q, qd, qdd (rad, rad/s, rad/s^2) and p (m) of the reference at times t (s)."""

class Simulation:
    """The steppable closed loop of a scenario."""

    def __init__(self, sc: Scenario) -> None: ...
    @property
    def done(self) -> bool: ...
    def step(self) -> Optional[dict[str, float]]:
        """One control period; the row logged (the timeseries columns), or None when done."""
    @property
    def t(self) -> float: ...
    @property
    def q(self) -> FloatArray: ...
    @property
    def qd(self) -> FloatArray: ...
    @property
    def tau(self) -> Optional[FloatArray]: ...
    @property
    def gains(self) -> Optional[tuple[FloatArray, FloatArray]]: ...
    @property
    def outcome(self) -> Optional[dict[str, Any]]: ...
    def result(self) -> RunResult: ...

class Plant:
    """The scenario's plant and integrator, for a controller written in Python."""

    def __init__(self, sc: Scenario) -> None: ...
    def reset(self, q0: ArrayLike, qd0: Optional[ArrayLike] = None, t0: float = 0.0) -> None: ...
    def advance(
        self, tau: ArrayLike, dt: float, *, t: Optional[float] = None
    ) -> tuple[FloatArray, FloatArray]:
        """Hold tau (N m) for dt (s); returns (q, qd) at t + dt."""
    @property
    def q(self) -> FloatArray: ...
    @property
    def qd(self) -> FloatArray: ...
    @property
    def t(self) -> float: ...
    @property
    def torque_limit(self) -> FloatArray: ...
    @property
    def integrator_steps(self) -> int: ...

def compare(sc: Scenario) -> dict[str, Any]:
    """The four controllers of spw compare: {"rows": [...], "runs": {name: RunResult}}."""

def sweep(
    path: StrPath, runs: Optional[Iterable[int]] = None, threads: Optional[int] = None
) -> dict[str, Any]:
    """A study's runs: {"columns": [...], "rows": [...], "summary": {...}}."""
