"""Stubs of the native module ``qtra._qtra`` (crates/qtra-py). Import
``qtra`` instead: its functions give these their docs/API.md defaults."""

import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Literal, NoReturn, final

import numpy as np
import numpy.typing as npt

# pyo3 builds the module's `__all__` from everything it adds.
__all__ = [
    "ALLOCATORS",
    "ALLOC_STATUS",
    "CONTROLLERS",
    "FEATURES",
    "METRICS",
    "PLANTS",
    "SCENARIOS",
    "Aircraft",
    "AllocResult",
    "AttitudeBatch",
    "BatchResult",
    "BenchmarkFunction",
    "MinimizeResult",
    "QtraError",
    "SimResult",
    "TuneResult",
    "TuningProblem",
    "__version__",
    "_check_shape",
    "_guarded_panic",
    "_hermite",
    "_paper_spec",
    "_sample_scenario",
    "_spline",
    "allocate",
    "default_gains",
    "effectiveness",
    "gain_parameters",
    "minimize",
    "read_log",
    "shipped_tuning",
    "simulate",
    "simulate_many",
    "stability_conditions",
    "tune",
]

__version__: str
CONTROLLERS: tuple[str, ...]
SCENARIOS: tuple[str, ...]
PLANTS: tuple[str, ...]
ALLOCATORS: tuple[str, ...]
METRICS: tuple[str, ...]
ALLOC_STATUS: tuple[str, ...]
FEATURES: tuple[str, ...]  # optional parts built in: 'mcap', 'socp', 'tune'

class QtraError(ValueError):
    """Invalid input; the message names the argument and the offending value."""

@final
class SimResult:
    """One closed-loop run, N samples recorded as in docs/MODEL.md §4."""

    @property
    def t(self) -> npt.NDArray[np.float64]: ...  # (N,) s
    @property
    def state(self) -> npt.NDArray[np.float64]: ...  # (N, 6) true [φ, φ̇, θ, θ̇, ψ, ψ̇]: Euler angles and Euler rates
    @property
    def measured(self) -> npt.NDArray[np.float64]: ...  # (N, 6) what the controller saw
    @property
    def reference(self) -> npt.NDArray[np.float64]: ...  # (N, 6) [r, ṙ] interleaved
    @property
    def control(self) -> npt.NDArray[np.float64]: ...  # (N, 3) applied torque, N·m
    @property
    def sliding(self) -> npt.NDArray[np.float64]: ...  # (N, 3) s, NaN without one
    @property
    def sliding_rate(self) -> npt.NDArray[np.float64]: ...  # (N, 3) ṡ estimate, NaN without one
    @property
    def mu(self) -> npt.NDArray[np.float64]: ...  # (N, 3) μ_N, NaN without one
    @property
    def integrator(self) -> npt.NDArray[np.float64]: ...  # (N, 3) integrator state, NaN without one
    @property
    def fault(self) -> npt.NDArray[np.bool_]: ...  # (N,) controller held its output
    @property
    def saturated(self) -> npt.NDArray[np.bool_]: ...  # (N, 3) command hit a torque limit
    @property
    def rotor_speed(self) -> npt.NDArray[np.float64] | None: ...  # (N, 4) rad/s; rigid_body only
    @property
    def tilt(self) -> npt.NDArray[np.float64] | None: ...  # (N, 4) rad; rigid_body only
    @property
    def rotor_speed_cmd(self) -> npt.NDArray[np.float64] | None: ...  # (N, 4) rad/s asked (not what a stuck rotor got)
    @property
    def tilt_cmd(self) -> npt.NDArray[np.float64] | None: ...  # (N, 4) rad asked
    @property
    def undelivered(self) -> npt.NDArray[np.float64] | None: ...  # (N, 4) [Fz, Mx, My, Mz]
    @property
    def allocation_status(self) -> npt.NDArray[np.uint8] | None: ...  # (N,) index into ALLOC_STATUS
    @property
    def metrics(self) -> dict[str, npt.NDArray[np.float64]]: ...  # name -> (3,)
    @property
    def gains(self) -> dict[str, npt.NDArray[np.float64]]: ...  # what the controller ran with
    @property
    def controller(self) -> str: ...
    @property
    def scenario(self) -> str: ...
    @property
    def plant(self) -> str: ...
    @property
    def dt(self) -> float: ...
    @property
    def duration(self) -> float: ...
    @property
    def seed(self) -> int: ...
    def __len__(self) -> int: ...
    @staticmethod
    def _from_state(state: dict[str, Any]) -> SimResult: ...
    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]: ...
    def __eq__(self, value: object, /) -> bool: ...

@final
class BatchResult:
    """M runs of simulate_many; row i is (seeds[i], inertia_scale[i])."""

    @property
    def metrics(self) -> dict[str, npt.NDArray[np.float64]]: ...  # name -> (M, 3)
    @property
    def max_error_after(self) -> npt.NDArray[np.float64]: ...  # (M, 3) rad
    @property
    def seeds(self) -> npt.NDArray[np.uint64]: ...  # (M,)
    @property
    def inertia_scale(self) -> npt.NDArray[np.float64]: ...  # (M,)
    @property
    def after(self) -> float: ...
    @property
    def controller(self) -> str: ...
    @property
    def scenario(self) -> str: ...
    @property
    def plant(self) -> str: ...
    def __len__(self) -> int: ...
    @staticmethod
    def _from_state(state: dict[str, Any]) -> BatchResult: ...
    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]: ...
    def __eq__(self, value: object, /) -> bool: ...

@final
class AttitudeBatch:
    """N attitude loops stepped together (the engine of qtra.gym)."""

    def __new__(
        cls,
        num_envs: int,
        *,
        plant: str,
        aircraft: Aircraft | None,
        scenario: str | object,
        control_dt: float,
        sim_substeps: int,
        duration: float,
        max_angle: float,
        max_rate: float,
        reward_weights: Sequence[float],
        allocator: str | None = None,
        threads: int | None = None,
        log_dir: str | os.PathLike[str] | None = None,
        action: str | None = None,
        engine: str | None = None,
    ) -> AttitudeBatch: ...
    def reset(
        self, seeds: Sequence[int] | None = None, mask: Sequence[bool] | npt.NDArray[np.bool_] | None = None
    ) -> npt.NDArray[np.float32]: ...
    def step(
        self, actions: npt.NDArray[np.float32]
    ) -> tuple[
        npt.NDArray[np.float32], npt.NDArray[np.float32], npt.NDArray[np.bool_], npt.NDArray[np.bool_]
    ]: ...
    @property
    def time(self) -> npt.NDArray[np.float64]: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def horizon(self) -> int: ...
    @property
    def sim_dt(self) -> float: ...
    @property
    def u_max(self) -> tuple[float, float, float]: ...
    @property
    def action(self) -> str: ...
    @property
    def action_dim(self) -> int: ...
    @property
    def scenario(self) -> str: ...
    @property
    def plant(self) -> str: ...
    @property
    def engine(self) -> str: ...

def simulate(
    controller: str | object,
    scenario: str | object,
    plant: str,
    dt: float,
    duration: float,
    seed: int,
    gains: Mapping[str, npt.ArrayLike] | None,
    log: str | os.PathLike[str] | None,
    faults: Sequence[Mapping[str, object]] | None = None,
    log_encoding: Literal["json", "cdr"] | None = None,
    allocator: Literal["fast", "socp"] | None = None,
    aircraft: Aircraft | None = None,
    model: Aircraft | None = None,
) -> SimResult: ...
def simulate_many(
    controller: str,
    scenario: str | object,
    plant: str,
    dt: float,
    duration: float,
    seeds: int | Sequence[int] | npt.ArrayLike,
    inertia_scale: float | Sequence[float] | npt.ArrayLike | None,
    gains: Mapping[str, npt.ArrayLike] | None,
    threads: int | None,
    after: float,
    allocator: Literal["fast", "socp"] | None = None,
    aircraft: Aircraft | None = None,
    model: Aircraft | None = None,
    dry_run: bool = False,
) -> BatchResult: ...
def default_gains(controller: str) -> dict[str, npt.NDArray[np.float64]]: ...
def shipped_tuning() -> dict[str, Any]: ...
def gain_parameters(controller: str) -> list[dict[str, Any]]: ...
def stability_conditions(
    controller: str, gains: Mapping[str, Any] | None = None, *, aircraft: Aircraft | None = None
) -> list[dict[str, Any]]: ...
def read_log(path: str | os.PathLike[str]) -> SimResult: ...

@final
class AllocResult:
    """The outcome of one allocation."""

    @property
    def thrusts(self) -> npt.NDArray[np.float64]: ...  # (4,) N
    @property
    def tilts(self) -> npt.NDArray[np.float64]: ...  # (4,) rad
    @property
    def achieved(self) -> npt.NDArray[np.float64]: ...  # (4,) [Fz, Mx, My, Mz]
    @property
    def undelivered(self) -> npt.NDArray[np.float64]: ...  # (4,) wanted - achieved
    @property
    def status(self) -> str: ...
    @property
    def method(self) -> str: ...
    @property
    def failed_rotor(self) -> int | None: ...

def allocate(
    wrench: npt.ArrayLike, method: str, failed_rotor: int | None, aircraft: Aircraft | None = None
) -> AllocResult: ...
def effectiveness(aircraft: Aircraft | None = None) -> dict[str, object]: ...

@final
class Aircraft:
    """The physical parameters of the aircraft; ``Aircraft()`` is Table 1."""

    def __new__(
        cls,
        *,
        mass: float = 6.25,
        ixx: float = 4.568,
        iyy: float = 3.109,
        izz: float = 2.796,
        ixz: float = 0.028,
        torque_limit: Sequence[float] | npt.ArrayLike = (12.0, 12.0, 4.0),
        arm: Sequence[float] | npt.ArrayLike = (0.4, 0.4, 0.4),
        k_thrust: float = 4e-05,
        k_torque: float = 6.666666666666667e-07,
        rotor_speed_min: float = 100.0,
        rotor_speed_max: float = 900.0,
        tilt_max: float = 0.2617993877991494,
        tilt_rate_max: float = 2.0,
        motor_tau: float = 0.02,
        servo_tau: float = 0.05,
        rotor_inertia: float = 0.0002,
        g: float = 9.81,
    ) -> Aircraft: ...
    def to_dict(self) -> dict[str, float | tuple[float, float, float]]: ...
    @staticmethod
    def from_dict(d: Mapping[str, object]) -> Aircraft: ...
    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]: ...
    def __eq__(self, value: object, /) -> bool: ...
    @property
    def mass(self) -> float: ...
    @property
    def ixx(self) -> float: ...
    @property
    def iyy(self) -> float: ...
    @property
    def izz(self) -> float: ...
    @property
    def ixz(self) -> float: ...
    @property
    def torque_limit(self) -> tuple[float, float, float]: ...
    @property
    def arm(self) -> tuple[float, float, float]: ...
    @property
    def k_thrust(self) -> float: ...
    @property
    def k_torque(self) -> float: ...
    @property
    def rotor_speed_min(self) -> float: ...
    @property
    def rotor_speed_max(self) -> float: ...
    @property
    def tilt_max(self) -> float: ...
    @property
    def tilt_rate_max(self) -> float: ...
    @property
    def motor_tau(self) -> float: ...
    @property
    def servo_tau(self) -> float: ...
    @property
    def rotor_inertia(self) -> float: ...
    @property
    def g(self) -> float: ...

@final
class BenchmarkFunction:
    """A test function, plain or CEC-style shifted and rotated from a seed."""

    def __new__(cls, name: str, dim: int, *, seed: int | None = None) -> BenchmarkFunction: ...
    @property
    def name(self) -> str: ...
    @property
    def dim(self) -> int: ...
    @property
    def seed(self) -> int | None: ...
    @property
    def bounds(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    @property
    def optimum(self) -> npt.NDArray[np.float64]: ...
    def __call__(self, x: npt.ArrayLike) -> float: ...

@final
class MinimizeResult:
    """The outcome of a minimisation."""

    @property
    def x(self) -> npt.NDArray[np.float64]: ...
    @property
    def fun(self) -> float: ...
    @property
    def evaluations(self) -> int: ...
    @property
    def iterations(self) -> int: ...
    @property
    def history(self) -> npt.NDArray[np.float64]: ...  # best cost per iteration
    @property
    def history_evaluations(self) -> npt.NDArray[np.uint64]: ...
    @property
    def termination(self) -> str: ...
    @property
    def method(self) -> str: ...
    @property
    def elapsed(self) -> float: ...

def minimize(
    function: str | BenchmarkFunction | Callable[[npt.NDArray[np.float64]], float],
    dim: int,
    bounds: tuple[float, float] | tuple[npt.ArrayLike, npt.ArrayLike] | None,
    evaluations: int,
    method: str,
    seed: int,
    threads: int | None,
) -> MinimizeResult: ...

@final
class TuneResult:
    """The outcome of a tuning run."""

    @property
    def gains(self) -> dict[str, npt.NDArray[np.float64]]: ...
    @property
    def best_fitness(self) -> float: ...
    @property
    def default_fitness(self) -> float: ...
    @property
    def history(self) -> npt.NDArray[np.float64]: ...
    @property
    def history_evaluations(self) -> npt.NDArray[np.uint64]: ...
    @property
    def x(self) -> npt.NDArray[np.float64]: ...  # the best point of the search space
    @property
    def evaluations(self) -> int: ...
    @property
    def iterations(self) -> int: ...
    @property
    def controller(self) -> str: ...
    @property
    def fitness(self) -> str: ...
    @property
    def elapsed(self) -> float: ...
    @staticmethod
    def _from_state(state: dict[str, Any]) -> TuneResult: ...
    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]: ...
    def __eq__(self, value: object, /) -> bool: ...

def tune(
    controller: str | TuningProblem,
    scenarios: Sequence[str] | None,
    particles: int,
    communities: int,
    iterations: int,
    seed: int,
    threads: int | None,
    fitness: str,
    progress: bool,
    executor: object | None = None,
    chunk_size: int | None = None,
) -> TuneResult: ...

@final
class TuningProblem:
    """The closed-loop cost of qtra.tune as a box-bounded function of a point."""

    def __new__(
        cls,
        controller: str,
        scenarios: Sequence[str | object],
        *,
        plant: str = "nominal",
        aircraft: Aircraft | None = None,
        constrained: bool = True,
    ) -> TuningProblem: ...
    @property
    def dim(self) -> int: ...
    @property
    def names(self) -> list[str]: ...
    @property
    def bounds(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    @property
    def x0(self) -> npt.NDArray[np.float64]: ...
    @property
    def controller(self) -> str: ...
    @property
    def scenarios(self) -> tuple[str, ...]: ...
    @property
    def plant(self) -> str: ...
    @property
    def constrained(self) -> bool: ...
    def __call__(self, x: npt.ArrayLike) -> float: ...
    def evaluate(
        self,
        X: npt.ArrayLike,
        *,
        threads: int | None = None,
        executor: object | None = None,
        chunk_size: int | None = None,
    ) -> npt.NDArray[np.float64]: ...
    def gains(self, x: npt.ArrayLike) -> dict[str, npt.NDArray[np.float64]]: ...
    def __getnewargs_ex__(self) -> tuple[tuple[str, list[object]], dict[str, object]]: ...

def _guarded_panic() -> NoReturn:
    """Panics inside the binding's guard: the test suite's check that a bug
    reaches Python as ``RuntimeError``. Never returns."""

# qtra.Scenario's native half (python/qtra/scenario.py is the typed front).
def _check_shape(what: str, spec: Any) -> dict[str, Any]: ...
def _sample_scenario(spec: Any, seed: int) -> dict[str, Any]: ...
def _paper_spec(name: str) -> dict[str, Any]: ...
def _spline(
    arg: str, t: npt.ArrayLike, y: npt.ArrayLike, at: npt.ArrayLike
) -> tuple[list[list[float]], list[list[float]], list[list[float]]]: ...
def _hermite(
    arg: str, t: npt.ArrayLike, y: npt.ArrayLike, yd: npt.ArrayLike, ydd: npt.ArrayLike, at: npt.ArrayLike
) -> tuple[list[list[float]], list[list[float]], list[list[float]]]: ...
