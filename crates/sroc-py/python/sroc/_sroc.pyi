"""Type stubs of the extension module ``sroc._sroc`` (import ``sroc``). SI units and radians;
6-vectors ``[v; ω]``; base-frame poses and Jacobians at the robot's control point."""
from os import PathLike
from typing import Any, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
Array = npt.NDArray[np.float64]
Frame = Union[str, int, None]  # "control_point" (default), "base", "flange", or a 1-based link frame number

class SrocError(ValueError):
    """Base class of sroc's errors; the message is the library's."""

class ModelError(SrocError):
    """A model or a joint-space vector is invalid (length, non-finite entry, unknown pose)."""

class OptionsError(SrocError):
    """A controller option is unknown or out of range, or the controller name is unknown."""

class RobotFileError(SrocError):
    """A robot file (TOML, URDF) cannot be read or is invalid; names the file and key."""

class ScenarioError(SrocError):
    """A scenario file cannot be read or is invalid; names the file and key."""

class DynamicsError(SrocError):
    """The dynamics failed (joint-space inertia not positive definite, overflow)."""

def builtin_robots() -> list[str]: ...
def controller_names() -> list[str]: ...
def controller_summary(name: str) -> Tuple[str, str]:
    """``(summary, "torque" | "velocity")``."""
def controller_options(name: str) -> list[Tuple[str, str, str]]:
    """``(key, default, meaning)`` of every option ``name`` uses, defaults read from the core."""

class Limits:
    lower: list[float]
    upper: list[float]
    velocity: list[float]
    torque: list[float]

class SingularityDecl:
    name: str
    type: str
    boundary: bool
    threshold: float
    frame: str
    associated_joint: int
    measure: str
    direction: str

class SingularityEntry:
    name: str
    type: str
    boundary: bool
    measure: float
    threshold: float
    active: bool
    direction: Array
    frame: str
    associated_joint: int
    classified_type: Optional[str]
    escape_rate: Optional[float]
    turn_rate: Optional[float]

class Measures:
    s: float
    manipulability: float
    sigma_min: float
    condition: float
    singular_values: Array
    u: Array
    v: Array
    task_jacobian: Array
    task_rows: list[str]

class Singularities:
    measure_kind: str
    measure: float
    manipulability: float
    sigma_min: float
    condition: float
    singular_values: Array
    rank_loss: int
    lost_directions: Array
    null_motions: Array
    catalog: str
    entries: list[SingularityEntry]
    tol: float
    @property
    def active(self) -> list[str]: ...

class Robot:
    """A serial robot: an immutable, validated model. State functions take ``(n,)`` or a batch
    ``(m, n)`` (parallel, GIL released) and return new float64 arrays, or write into the
    keyword-only ``out=`` array(s) of the result's shape (float64, C-contiguous) and return them.
    ``fk_jacobian`` is the fused ``fk`` + ``jacobian`` (one forward-kinematics pass per state)."""
    @staticmethod
    def load(name_or_path: Union[str, PathLike[str]], tip: Optional[str] = None, base: Optional[str] = None) -> Robot: ...
    @property
    def name(self) -> str: ...
    @property
    def dof(self) -> int: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def joint_kinds(self) -> list[str]: ...
    @property
    def limits(self) -> Limits: ...
    @property
    def armature(self) -> Array: ...
    @property
    def viscous(self) -> Array: ...
    @property
    def gravity_vector(self) -> Array: ...
    @property
    def control_point(self) -> str: ...
    @property
    def task_axes(self) -> list[str]: ...
    @property
    def poses(self) -> dict[str, Array]: ...
    def pose(self, name: str) -> Array: ...
    @property
    def catalog(self) -> list[SingularityDecl]: ...
    def fk(self, q: ArrayLike, frame: Frame = None, *, out: Optional[Array] = None) -> Array:
        """4×4 pose, or (m, 4, 4)."""
    def jacobian(self, q: ArrayLike, frame: Frame = None, local: bool = False, *, out: Optional[Array] = None) -> Array:
        """6×n, or (m, 6, n)."""
    def fk_jacobian(
        self, q: ArrayLike, frame: Frame = None, local: bool = False, *, out: Optional[Tuple[Array, Array]] = None
    ) -> Tuple[Array, Array]:
        """``(fk(q, frame), jacobian(q, frame, local))`` from one FK pass per state: (4×4, 6×n),
        or ((m, 4, 4), (m, 6, n)); ``out=(T, J)`` to write into preallocated arrays."""
    def mass_matrix(self, q: ArrayLike, *, out: Optional[Array] = None) -> Array: ...
    def gravity(self, q: ArrayLike, *, out: Optional[Array] = None) -> Array: ...
    def coriolis(self, q: ArrayLike, qd: ArrayLike, *, out: Optional[Array] = None) -> Array: ...
    def nonlinear_effects(self, q: ArrayLike, qd: ArrayLike, *, out: Optional[Array] = None) -> Array: ...
    def rnea(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, *, out: Optional[Array] = None) -> Array: ...
    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike, *, out: Optional[Array] = None) -> Array: ...
    def measures(self, q: ArrayLike) -> Measures: ...
    def singularities(self, q: ArrayLike, tol: float = 1e-6) -> Singularities: ...
    def to_mjcf(self, timestep: float = 2e-4, integrator: str = "RK4", visual: bool = True) -> str: ...

class Preview:
    def __init__(self, horizon: float, position: ArrayLike, rotation: ArrayLike) -> None: ...
    @property
    def horizon(self) -> float: ...
    @property
    def position(self) -> Array: ...
    @property
    def rotation(self) -> Array: ...

class TaskReference:
    def __init__(
        self,
        position: ArrayLike,
        rotation: ArrayLike,
        velocity: Optional[ArrayLike] = None,
        acceleration: Optional[ArrayLike] = None,
        preview: Optional[Preview] = None,
    ) -> None: ...
    @staticmethod
    def from_pose(
        pose: ArrayLike, velocity: Optional[ArrayLike] = None, acceleration: Optional[ArrayLike] = None, preview: Optional[Preview] = None
    ) -> TaskReference: ...
    @staticmethod
    def hold(robot: Robot, q: ArrayLike) -> TaskReference: ...
    def with_preview(self, preview: Optional[Preview]) -> TaskReference: ...
    @property
    def position(self) -> Array: ...
    @property
    def rotation(self) -> Array: ...
    @property
    def pose(self) -> Array: ...
    @property
    def velocity(self) -> Array: ...
    @property
    def acceleration(self) -> Array: ...
    @property
    def preview(self) -> Optional[Preview]: ...

class Diagnostics:
    @property
    def active(self) -> list[str]: ...
    @property
    def removed(self) -> int: ...
    @property
    def task_rank(self) -> int: ...
    @property
    def null_command(self) -> Array: ...
    @property
    def disturbance(self) -> Array: ...
    @property
    def condition(self) -> float: ...
    @property
    def sigma_min(self) -> float: ...
    @property
    def blend(self) -> float: ...
    @property
    def beyond_fold(self) -> bool: ...
    @property
    def position_error(self) -> Array: ...
    @property
    def orientation_error(self) -> Array: ...
    @property
    def health(self) -> str: ...
    @property
    def kind(self) -> str: ...

class Controller:
    def __new__(cls, robot: Robot, name: str, **options: Any) -> Controller: ...
    def tick(self, q: ArrayLike, qd: ArrayLike, reference: TaskReference) -> Tuple[Array, Diagnostics]:
        """``(command, diagnostics)``; ``q``, ``qd`` fastest as float64 arrays (lists work)."""
    def tick_command(self, q: ArrayLike, qd: ArrayLike, reference: TaskReference) -> Array:
        """The command of ``tick`` alone (no diagnostics object, no tuple): the leanest call."""
    def reset(self) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def kind(self) -> str: ...
    @property
    def robot(self) -> Robot: ...
    @property
    def preview_horizon(self) -> Optional[float]: ...
    @property
    def coulomb_estimate(self) -> Optional[Array]:
        """Coulomb friction (N·m per joint) learnt with ``friction="coulomb"``, else ``None``."""
    @property
    def options(self) -> dict[str, Any]: ...

class Recorder:
    def add(
        self,
        t: float,
        q: ArrayLike,
        qd: ArrayLike,
        tau: ArrayLike,
        reference: TaskReference,
        diagnostics: Diagnostics,
        qdd: Optional[ArrayLike] = None,
        saturated: bool = False,
    ) -> None: ...
    def summary(self, diagnosis: Optional[str] = None) -> dict[str, Any]: ...
    def timeseries(self) -> dict[str, Any]: ...
    def __len__(self) -> int: ...

class Scenario:
    @staticmethod
    def load(path: Union[str, PathLike[str]]) -> Scenario: ...
    name: str
    description: str
    robot: Robot
    plant_robot: Robot
    q0: Array
    duration: float
    control_dt: float
    plant_dt: float
    substeps: int
    ticks: int
    integrator: str
    saturation: str
    noise: Tuple[float, float]
    delay_ticks: int
    coulomb: Array
    controller_name: str
    holds: list[Tuple[float, float]]
    def controller(self, name: Optional[str] = None) -> Controller: ...
    def reference(self, t: float, preview: Optional[float] = None) -> TaskReference: ...
    def recorder(self, controller: Union[Controller, str, None] = None) -> Recorder: ...

def simulate(path: Union[str, PathLike[str]], controller: Optional[str] = None) -> Tuple[dict[str, Any], dict[str, Any]]: ...
