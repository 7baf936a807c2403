"""Type stubs of the Rust extension gaitlab._gaitlab (re-exported by the package gaitlab)."""

from os import PathLike
from typing import Any, Callable, Literal, Optional, Sequence, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

__version__: str
F64 = NDArray[np.float64]
Path = Union[str, PathLike]

class InputError(ValueError):
    """Bad input (the CLI's exit 2): the message names the file or argument, the field, the problem."""

class SolverError(RuntimeError):
    """The planner did not reach a feasible optimum."""
    status: str
    exit_code: int
    plan: Optional["Plan"]

class Robot:
    """A biped: modified-DH chain from the stance (right) foot to the swing (left) foot."""
    @staticmethod
    def spejbl() -> "Robot": ...
    @staticmethod
    def load(path: Path) -> "Robot": ...
    @staticmethod
    def from_toml(text: str, name: str = "<string>") -> "Robot": ...
    @staticmethod
    def from_urdf(path: Path, right_foot: str, left_foot: str, lock: Optional[dict[str, float]] = None,
                  sole: Optional[Sequence[float]] = None,
                  limits: Optional[dict[str, dict[str, float]]] = None, symmetrize: bool = False) -> "Robot": ...
    def to_urdf(self) -> str: ...
    def to_mjcf(self, fixed_base: bool = False, friction: float = 0.7, timestep: float = 5e-5) -> str: ...
    def to_toml(self) -> str: ...
    def summary(self) -> dict[str, Any]: ...
    @property
    def name(self) -> str: ...
    @property
    def mass(self) -> float: ...
    @property
    def weight(self) -> float: ...
    def inverse_dynamics(self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike) -> tuple[F64, F64, F64]:
        """(tau (…×12), wrench (…×6, R0 axes about O0), cop (…×2)) for one state or N×12 arrays."""
    def mass_matrix(self, q: ArrayLike) -> F64:
        """D_s (12×12) or N×12×12 (CRBA)."""
    def impact(self, q: ArrayLike, dq_minus: ArrayLike) -> dict[str, Any]:
        """dq_plus, v0, w0, impulse (6), energy_lost."""
    def frames(self, q: ArrayLike) -> F64:
        """Frames 0..13 in R0, 14×4×4."""

class Plan:
    """A planned gait (gaitlab.optimize or Plan.load)."""
    @staticmethod
    def load(path: Path) -> "Plan": ...
    @staticmethod
    def for_scenario(path: Path) -> "Plan":
        """The plan a validation scenario replays (its gait file, or its [gait] planned)."""
    criterion: float
    step_length: float
    speed: float
    ts: float
    status: str
    exit_code: int
    feasible: bool
    params: F64
    param_names: list[str]
    robot: Robot
    record: dict[str, Any]
    def sample(self, t: Union[float, ArrayLike]) -> dict[str, Any]:
        """t, q, dq, ddq, tau (…×12), wrench (…×6), cop (…×2) at times t."""
    def dense_check(self) -> dict[str, Any]: ...
    def save(self, dir: Path) -> list[Path]: ...

class Replay:
    """A rapier replay and its comparison with the model."""
    metrics: dict[str, Optional[float]]
    fell: bool
    fall_reason: Optional[str]
    half_steps_completed: int
    dt: float
    arrays: dict[str, F64]
    def records(self) -> dict[str, Any]: ...
    def save(self, dir: Path) -> list[Path]: ...

def optimize(robot: Robot, ts: Union[float, Literal["free"], None] = None, speed: Optional[float] = None,
             constraints: Literal["full", "paper"] = "full", start: Optional[ArrayLike] = None,
             refinement_rounds: int = 8, ts_bounds: Optional[tuple[float, float]] = None,
             hip_reach: Optional[float] = None, swing_clearance: Optional[float] = None,
             progress: Optional[Callable[[int, float, float, float], None]] = None,
             check: bool = True) -> Plan:
    """Plans the optimal gait (gaitlab optimize); progress(iteration, J, violation, kkt)."""

def sweep(robot: Robot, speeds: ArrayLike, ts: Union[float, Literal["free"], None] = None,
          ts_bounds: Optional[tuple[float, float]] = None, constraints: str = "full",
          progress: Optional[Callable[[float, float, str], None]] = None) -> dict[str, Any]:
    """Optimal gaits at imposed speeds (gaitlab sweep): sweep.json's content."""

def replay(plan: Plan, half_steps: int = 10, dt: float = 1e-3, friction: Optional[float] = None,
           first_stance: Literal["right", "left"] = "right",
           progress: Optional[Callable[[int, float], None]] = None, progress_every: int = 100) -> Replay:
    """The plan replayed in rapier and compared with the model (gaitlab replay)."""

def validate(paths: Sequence[Path], out: Optional[Path] = None,
             progress: Optional[Callable[[str], None]] = None) -> list[dict[str, Any]]:
    """Validation scenarios (gaitlab validate, the same library call): one dict per scenario;
    with `out`, the CLI's report (a directory per scenario, index.html, summary.md)."""

def metric_table() -> list[dict[str, Any]]:
    """Every metric's facts: name, unit, label, worse, group, floor, k."""

def compare(plan: Plan, records: dict[str, Any], half_steps: int = 10) -> dict[str, Optional[float]]:
    """Any simulator's records judged by gaitlab's comparison: the metrics."""

def harness_settings(plan: Plan, half_steps: int = 10, dt: float = 1e-3,
                     friction: Optional[float] = None) -> dict[str, Any]:
    """The replay harness's settings at time step dt (gains, windows, thresholds)."""

def study_points(study: Path) -> list[dict[str, Any]]: ...
def run_point(study: Path, index: int) -> str:
    """One point, as gaitlab study runs it: a JSON string for study_merge."""
def study_merge(study: Optional[Path] = None, results: Optional[Sequence[str]] = None,
                out: Optional[Path] = None, dirs: Optional[Sequence[Path]] = None) -> list[Path]: ...
def rust_loop_seconds(robot: Robot, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike, repeats: int) -> float: ...
