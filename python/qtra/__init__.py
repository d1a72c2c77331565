"""qtra — attitude control of quad tilt-rotor aircraft.

The paper *Adaptive Neural Network Sliding Mode Control for Quad Tilt Rotor
Aircraft* as a Rust library with Python bindings: the attitude model, the
controllers (ANNSMC and its baselines), the paper's four scenarios and the
metrics, tuning by M-CBDCS, control allocation and MCAP telemetry.

Every function here is a thin typed front of the native module
``qtra._qtra``: the work happens in Rust, with the GIL released, and the
result arrays are numpy views of Rust's own buffers (no copy). Invalid input
raises :class:`QtraError` (a ``ValueError``) whose message names the argument
and the value; a file the operating system refuses raises ``OSError`` (with
``errno`` and ``filename``), and a bug in qtra ``RuntimeError``. The public
surface is ``docs/API.md``.

>>> import qtra
>>> res = qtra.simulate("smc_sat", "step", duration=1.0)
>>> res.state.shape
(1000, 6)
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Literal, Protocol

import numpy as np
import numpy.typing as npt

from qtra import _qtra, disturbance, draw, reference
from qtra._qtra import (
    ALLOC_STATUS,
    ALLOCATORS,
    CONTROLLERS,
    FEATURES,
    METRICS,
    PLANTS,
    SCENARIOS,
    Aircraft,
    AllocResult,
    AttitudeBatch,
    BatchResult,
    BenchmarkFunction,
    MinimizeResult,
    QtraError,
    SimResult,
    TuneResult,
    TuningProblem,
    __version__,
)
from qtra.distributed import Executor
from qtra.scenario import Disturbance, Draw, Reference, Scenario, ScenarioSampler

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
    "Controller",
    "ControllerFn",
    "Disturbance",
    "Draw",
    "MinimizeResult",
    "QtraError",
    "Reference",
    "Scenario",
    "ScenarioSampler",
    "SimResult",
    "TuneResult",
    "TuningProblem",
    "__version__",
    "allocate",
    "default_gains",
    "disturbance",
    "draw",
    "effectiveness",
    "gain_parameters",
    "minimize",
    "read_log",
    "reference",
    "shipped_tuning",
    "simulate",
    "simulate_many",
    "stability_conditions",
    "tune",
]

#: A gains value: any (nested) sequence or array of real numbers.
GainValue = Sequence[float] | npt.ArrayLike
Gains = Mapping[str, GainValue]


class Controller(Protocol):
    """A controller written in Python, for ``simulate(controller=...)``.

    ``update`` is called once per control step (docs/MODEL.md §4, step 3)
    with ``t`` = k·dt (s), ``measured`` the (6,) measurement [φ, φ̇, θ, θ̇, ψ, ψ̇]
    (rad, rad/s; noise and faults applied, as the built-in controllers see
    it) and ``reference`` the (3, 3) array whose rows are roll, pitch, yaw
    and columns r, ṙ, r̈ (rad, rad/s, rad/s²); it returns the (3,) torque
    command (N·m), which the loop clamps to the torque limits like any
    controller's. Both arrays are fresh each call. An optional ``reset()`` is
    called once before the run. A plain callable with ``update``'s signature
    works too.
    """

    def update(
        self, t: float, measured: npt.NDArray[np.float64], reference: npt.NDArray[np.float64]
    ) -> npt.ArrayLike: ...


#: A controller as a plain function: ``(t, measured, reference) -> torque``.
ControllerFn = Callable[[float, npt.NDArray[np.float64], npt.NDArray[np.float64]], npt.ArrayLike]


def _duration(duration: float | None, scenario: object) -> float:
    """``duration``, or the scenario's when None (a name: 10 s)."""
    if duration is not None:
        return duration
    if isinstance(scenario, Scenario):
        return scenario.duration
    if isinstance(scenario, ScenarioSampler):
        return scenario.template.duration
    return 10.0


def simulate(
    controller: str | Controller | ControllerFn,
    scenario: str | Scenario,
    *,
    plant: str = "nominal",
    dt: float = 1e-3,
    duration: float | None = None,
    seed: int = 0,
    gains: Gains | None = None,
    log: str | os.PathLike[str] | None = None,
    faults: Sequence[Mapping[str, object]] | None = None,
    log_encoding: Literal["json", "cdr"] = "json",
    allocator: Literal["fast", "socp"] | None = None,
    aircraft: Aircraft | None = None,
    model: Aircraft | None = None,
) -> SimResult:
    """Run one closed loop (docs/MODEL.md §4) and return every sample and the metrics.

    Args:
        controller: a name from :data:`CONTROLLERS`, or your own controller
            written in Python (a :class:`Controller`: an object with
            ``update(t, measured, reference)``, or a plain function with that
            signature). The Rust loop calls it once per step and treats its
            torque exactly like a built-in controller's (clamp, recording,
            metrics, allocation on the rigid body, MCAP log);
            ``SimResult.controller`` is then ``"python"``, ``gains`` must be
            ``None``, and ``sliding``/``mu`` are NaN. An exception it raises
            stops the run and propagates as itself; a result that is not 3
            finite numbers raises :class:`QtraError` naming the step. A Rust
            controller compiled in (docs/ADDING_A_CONTROLLER.md) is the fast
            path: a Python call costs about a microsecond per step.
        scenario: a name from :data:`SCENARIOS` (the paper's four cases,
            docs/MODEL.md §6), or your own :class:`Scenario` (reference,
            disturbance, noise, inertia mismatch; its callables and samples
            are evaluated on this run's grid before the run).
        plant: ``"nominal"`` (docs/MODEL.md §2) or ``"rigid_body"`` (§3) where available
            (see :data:`PLANTS`).
        allocator: how the rigid body turns the torque command into rotor
            thrusts and tilts (docs/MODEL.md §3, see :data:`ALLOCATORS`):
            ``"fast"`` (the no-heap real-time allocator) or ``"socp"`` (the
            constrained optimum on clarabel). ``None`` means ``"fast"`` on the
            rigid body; the nominal plant has no rotors, and any allocator
            there raises :class:`QtraError`.
        aircraft: the :class:`Aircraft` flown (``None``: ``Aircraft()``, Table 1).
        model: the aircraft the controller believes it flies (its inertia is
            the controller's nominal model; ``None``: the same as
            ``aircraft``), for model-mismatch studies.
        dt: step h in seconds (default 1 ms, 1 kHz).
        duration: simulated time in seconds; N = round(duration/dt) samples
            (None: the scenario's ``duration``, 10 s for a name).
        seed: seed of every random source (the sensor noise).
        gains: overrides of the controller's shipped parameters, key -> values
            (see :func:`default_gains` for the keys); unknown keys and wrong
            shapes raise :class:`QtraError`.
        log: a path to also write the run as MCAP (Foxglove opens it; read it
            back with :func:`read_log`). The file is created before the run: a
            path the OS refuses raises ``OSError`` (``FileNotFoundError``,
            ``PermissionError``…, with ``filename``). Should writing fail later
            (a full disk), a ``RuntimeWarning`` says so and the results are
            still returned; the file keeps every chunk written before.
        log_encoding: how the log encodes its messages: ``"json"`` (JSON with
            JSON Schemas, readable by anything) or ``"cdr"`` (ROS 2 messages,
            CDR-encoded: the same fields about 3x faster to write (2.5-3.5x,
            BENCHMARKS.md §7), files 15 % smaller, infinities kept; decode it
            outside qtra with
            ``mcap-ros2-support``).
            Foxglove opens both.
        faults: fault injection (beyond the paper), a list of dicts, at most
            one sensor fault and one rotor fault:

            - ``{"kind": "sensor_nan", "component": 0-5, "start": s, "end": s}``:
              one measured component of [φ, φ̇, θ, θ̇, ψ, ψ̇] reads NaN for
              start ≤ t < end;
            - ``{"kind": "sensor_dropout", "start": s, "steps": N}``: the whole
              measurement is missing for N samples (``"end"`` also works);
            - ``{"kind": "rotor_failed", "rotor": 0-3, "start": s}``
              (``plant="rigid_body"``): the rotor stops, the failure is
              detected and the allocator redistributes over the other three;
            - ``{"kind": "rotor_stuck", "rotor": 0-3, "start": s}``
              (``plant="rigid_body"``): the motor freezes at its speed and
              tilt, undetected.

            Every ``start`` must lie in ``[0, duration)`` (a QtraError
            otherwise). While the sensor is faulty the controller holds its last torque
            (zero after 20 faulty samples), freezes its integrators and
            adaptation and sets ``SimResult.fault``; no NaN reaches the plant.

    Returns:
        A :class:`SimResult` with arrays ``t`` (N,), ``state``, ``measured``,
        ``reference`` (N, 6), ``control``, ``sliding``, ``mu`` (N, 3) and
        ``metrics`` (name -> (3,) array, roll/pitch/yaw); every array
        read-only (``.copy()`` one to change it).
    """
    return _qtra.simulate(
        controller, scenario, plant, dt, _duration(duration, scenario), seed, gains, log, faults, log_encoding,
        allocator, aircraft, model,
    )


def simulate_many(
    controller: str,
    scenario: str | Scenario | ScenarioSampler,
    *,
    plant: str = "nominal",
    dt: float = 1e-3,
    duration: float | None = None,
    seeds: int | Sequence[int] | npt.ArrayLike = 0,
    inertia_scale: float | Sequence[float] | npt.ArrayLike | None = None,
    gains: Gains | None = None,
    threads: int | None = None,
    after: float = 3.0,
    allocator: Literal["fast", "socp"] | None = None,
    aircraft: Aircraft | None = None,
    model: Aircraft | None = None,
    executor: Executor | None = None,
    chunk_size: int | None = None,
    progress: bool = False,
) -> BatchResult:
    """Run many closed loops in parallel inside Rust (rayon, GIL released).

    Run i uses noise seed ``seeds[i]`` and scales the plant's inertia
    diagonal by ``inertia_scale[i]`` (on top of the scenario's own scale; the
    controller keeps the nominal model). Either may be a single value, which
    is then shared by every run. Only metrics are kept, no trajectories.
    ``scenario`` is a name, a :class:`Scenario`, or a :class:`ScenarioSampler`:
    then run i flies ``scenario.sample(seeds[i])`` (every draw is checked
    before the first run). ``duration=None`` is the scenario's (the
    sampler template's; 10 s for a name).
    ``allocator``, ``aircraft`` and ``model`` are as in :func:`simulate`
    (the inertia scale multiplies the flown aircraft's, never the model's).

    Returns:
        A :class:`BatchResult`: ``metrics`` name -> (M, 3), and
        ``max_error_after`` (M, 3), the largest |attitude − reference| (rad,
        true state) over t ≥ ``after`` seconds — the input of a success
        criterion such as "within 0.5° after 3 s"; ``after`` must lie in
        ``[0, duration)`` (a QtraError otherwise: an empty window would score
        every run 0). The same inputs give the same results for any
        ``threads``. Every array is read-only.

    Past one machine (:mod:`qtra.distributed`, docs/distributed.md):

    Args:
        executor: ``None`` (here, on ``threads`` rayon threads), ``"ray"``
            (the connected Ray cluster; ``ray.init()`` if none), a
            :class:`qtra.distributed.RayExecutor` (Ray with task options) or
            any ``concurrent.futures.Executor``. The runs go out in chunks,
            each one call of this same engine on its slice of ``seeds`` and
            ``inertia_scale``; ``threads`` is then each task's thread count
            (``None``: the CPUs Ray gave the task, 1 in a
            ``concurrent.futures`` worker). The result is the same, bit for
            bit, for every executor, worker count and chunk size.
        chunk_size: runs per task (``None``:
            :data:`qtra.distributed.DEFAULT_CHUNK_RUNS` = 256).
        progress: a progress line on stderr (runs done, runs/s, ETA), updated
            as chunks finish; with ``executor=None`` the runs are then made
            chunk by chunk here.
    """
    if executor is None and chunk_size is None and progress is False:
        return _qtra.simulate_many(
            controller, scenario, plant, dt, _duration(duration, scenario), seeds, inertia_scale, gains, threads,
            after, allocator, aircraft, model,
        )
    from qtra import distributed

    return distributed.simulate_many(
        controller, scenario, plant=plant, dt=dt, duration=_duration(duration, scenario), seeds=seeds,
        inertia_scale=inertia_scale, gains=gains, threads=threads, after=after, allocator=allocator,
        aircraft=aircraft, model=model, executor=executor, chunk_size=chunk_size, progress=progress,
    )


def read_log(path: str | os.PathLike[str]) -> SimResult:
    """Load a log written by ``simulate(..., log=path)`` back into a :class:`SimResult`.

    The arrays equal the ones the run returned (NaN where the run had NaN);
    controller, scenario, plant, dt, duration, seed and gains come from the
    log's metadata. A file that is not a complete qtra MCAP log raises
    :class:`QtraError`; one the OS cannot read (missing, a directory, no
    permission) raises ``OSError``.
    """
    return _qtra.read_log(path)


def default_gains(controller: str) -> dict[str, np.ndarray]:
    """The shipped parameters of ``controller``, as ``simulate(gains=None)`` uses them."""
    return _qtra.default_gains(controller)


def shipped_tuning() -> dict[str, Any]:
    """How the shipped gains (:func:`default_gains`) were tuned: the header of
    ``crates/qtra-shipped/tuned.json`` — ``command``, ``method``, ``seed``,
    ``evaluations``, ``particles``, ``communities``, ``scenarios`` and
    ``plants``, the run ``qtra reproduce --tune`` repeats."""
    return _qtra.shipped_tuning()


def gain_parameters(controller: str) -> list[dict[str, Any]]:
    """The parameters ``controller`` declares, in key order: each a dict with
    ``name`` (the ``gains`` key), ``shape``, ``unit``, ``rule`` (what every
    value must be), ``search`` (``None`` if the tuner keeps it fixed, else
    ``{"scale": "log" | "linear", "ranges": [(lo, hi), ...]}``, ranges cycled
    over the values) and ``doc``. The registry of docs/MODEL.md §5."""
    return _qtra.gain_parameters(controller)




def stability_conditions(
    controller: str, gains: Gains | None = None, *, aircraft: Aircraft | None = None
) -> list[dict[str, Any]]:
    """The conditions under which ``controller``'s own stability analysis
    holds, at ``gains`` (the shipped set when None; a dict overrides keys of
    it) and for the disturbance bounds of the paper's cases on ``aircraft``
    (docs/MODEL.md §5): one dict per condition and channel with ``name``
    (e.g. ``"η > D"``), ``source``, ``channel``, ``lhs``, ``rhs`` and
    ``holds``. :class:`TuningProblem` (and so :func:`tune`) keeps to them
    unless ``constrained=False``."""
    return _qtra.stability_conditions(controller, gains, aircraft=aircraft)


def allocate(
    wrench: Sequence[float] | npt.ArrayLike,
    *,
    method: str = "socp",
    failed_rotor: int | None = None,
    aircraft: Aircraft | None = None,
) -> AllocResult:
    """Control allocation of the tilt-rotor (docs/MODEL.md §3).

    Args:
        wrench: the desired [Fz, Mx, My, Mz] (N, N·m).
        method: ``"socp"`` (clarabel, the constrained optimum) or ``"fast"``
            (the core's no-alloc pseudo-inverse with priority desaturation,
            the real-time fallback).
        failed_rotor: None or the index 0-3 of a rotor that produces nothing.
        aircraft: whose rotors (``None``: ``Aircraft()``).

    Returns:
        An :class:`AllocResult` with ``thrusts`` (4,) N, ``tilts`` (4,) rad,
        ``achieved`` (4,) the wrench actually produced, ``undelivered`` (4,)
        and ``status`` (one of :data:`ALLOC_STATUS`).
    """
    return _qtra.allocate(wrench, method, failed_rotor, aircraft)


def effectiveness(aircraft: Aircraft | None = None) -> dict[str, object]:
    """The effectiveness matrix (rows Fz, Mx, My, Mz, Fx; columns the rotors'
    vertical and horizontal thrust components), the rotor geometry and the
    limits that allocation uses, for ``aircraft`` (``None``: ``Aircraft()``)."""
    return _qtra.effectiveness(aircraft)


def minimize(
    function: str | BenchmarkFunction | Callable[[np.ndarray], float],
    dim: int,
    *,
    bounds: tuple[float, float] | tuple[npt.ArrayLike, npt.ArrayLike] | None = None,
    evaluations: int = 20000,
    method: str = "mcbdcs",
    seed: int = 0,
    threads: int | None = None,
) -> MinimizeResult:
    """Minimise a function on a box with M-CBDCS (docs/MODEL.md §8), the
    standard global-best PSO or restart CMA-ES (docs/optimizers.md).

    Args:
        function: a built-in test function ("sphere", "rosenbrock",
            "rastrigin", "ackley", "griewank") or a :class:`BenchmarkFunction`
            (plain or shifted and rotated), evaluated in Rust, or a Python
            callable taking a (dim,) array and returning a float.
        dim: the dimension (a BenchmarkFunction's own).
        bounds: (lo, hi), each a number or a length-dim sequence; None:
            (-5.12, 5.12) for a name or a callable, the function's own box for
            a BenchmarkFunction (which refuses any other).
        evaluations: the evaluation budget.
        method: "mcbdcs", "pso" (the standard global-best PSO), "cmaes"
            (IPOP-CMA-ES), "bipop-cmaes", or either with pycma's covariance
            learning (the active update and its c_mu), "acmaes" and
            "bipop-acmaes"; "acmaes-transform" is "acmaes" with pycma's
            bound transformation too (pycma's defaults; for an optimum on
            the box's bounds).
        seed: the same seed gives the same result for any ``threads``.
        threads: worker threads; None uses all cores.

    Returns:
        A :class:`MinimizeResult` with ``.x``, ``.fun``, ``.evaluations`` and
        ``.history`` (the best cost after each iteration).
    """
    return _qtra.minimize(function, dim, bounds, evaluations, method, seed, threads)


def tune(
    controller: str | TuningProblem,
    scenarios: Sequence[str] | None = None,
    *,
    particles: int = 40,
    communities: int = 4,
    iterations: int = 60,
    seed: int = 0,
    threads: int | None = None,
    fitness: str = "closed_loop",
    progress: bool = False,
    executor: Executor | None = None,
    chunk_size: int | None = None,
) -> TuneResult:
    """Tune a controller's gains with M-CBDCS (docs/MODEL.md §8).

    Args:
        controller: a name from :data:`CONTROLLERS`, or a :class:`TuningProblem`,
            whose cost (controller, scenarios, plant) is then the one minimised.
        scenarios: the scenarios the fitness flies (names from :data:`SCENARIOS`);
            None is ``("step",)`` for a name and must stay None for a problem.
        particles, communities: the swarm (n particles in q communities).
        iterations: the budget, in swarm iterations: ``particles * iterations``
            cost evaluations (M-CBDCS's local-search iterations are CMA-ES
            generations of their own size, so ``.iterations`` may differ).
        seed: the same seed gives the same result for any ``threads``.
        threads: worker threads; None uses all cores.
        fitness: ``"closed_loop"`` (ITAE with chattering and saturation
            penalties, every controller) or ``"eq28"`` (the supervised
            fitness of eq (28) on ANNSMC's networks; annsmc only).
        progress: show a progress line on stderr.
        executor: where the closed-loop costs are computed (``fitness=
            "closed_loop"``): ``None`` (here), ``"ray"``, a
            :class:`qtra.distributed.RayExecutor` or a
            ``concurrent.futures.Executor``. The M-CBDCS loop stays in this
            process; each community's batch of an iteration (one
            ``bulk_cost``) goes out as tasks of ``chunk_size`` points, the
            communities' batches in flight at once, and ``threads`` is each
            task's thread count. The result equals the local one, bit for bit
            (``==``).
        chunk_size: points per task (``None``:
            :data:`qtra.distributed.DEFAULT_CHUNK_POINTS` = 16, a default
            community in one task).

    Returns:
        A :class:`TuneResult` with ``.gains`` (for ``simulate(gains=...)``),
        ``.best_fitness`` and ``.history`` (best fitness per iteration).
    """
    return _qtra.tune(
        controller, scenarios, particles, communities, iterations, seed, threads, fitness, progress, executor,
        chunk_size,
    )


def _register_gym() -> None:
    """``qtra/Attitude-v0`` with gymnasium, if it is installed (qtra does not need it)."""
    import importlib.util

    if importlib.util.find_spec("gymnasium") is None:
        return
    from qtra import gym

    gym.register()


_register_gym()
