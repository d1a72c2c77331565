"""Campaigns and tuning past one machine: qtra's batch engine behind an executor.

``simulate_many``, ``tune`` and ``TuningProblem.evaluate`` take
``executor=``:

- ``None``: the local engine (rayon threads inside one call), as before;
- ``"ray"``: the connected Ray cluster (``ray.init()`` is called if there is
  none), one Ray task per chunk; :class:`RayExecutor` sets the task options
  (CPUs per task, retries);
- any :class:`concurrent.futures.Executor`: a ``ProcessPoolExecutor``, a Dask
  ``Client.get_executor()``, ...

This module only cuts the work into chunks and joins the answers: every
chunk is one call of the same Rust engine (``simulate_many`` on a slice of
the seeds and inertia scales, ``TuningProblem.evaluate`` on a block of
points), GIL released, and the answers are joined in run order. A run depends
only on its own seed and scale, a cost only on its point, so the result is
bit-identical to the local call for any executor, worker count and chunk size.

Chunks, not runs, are the tasks: ``simulate_many`` sends
:data:`DEFAULT_CHUNK_RUNS` runs per task and ``evaluate`` (and each batch of
``tune``) :data:`DEFAULT_CHUNK_POINTS` points per task unless ``chunk_size=``
says otherwise. A task computes on as many rayon threads as it was given
CPUs: in Ray the CPUs the scheduler assigned it (``num_cpus`` of
:class:`RayExecutor`, 1 by default; Ray sets ``OMP_NUM_THREADS``, which rayon
ignores, so qtra reads the assignment itself), for a ``concurrent.futures``
executor 1 (a pool is sized one worker per core); ``threads=`` overrides both.

Faults: a Ray task whose worker dies (killed, out of memory, the node lost)
is run again by Ray (``max_retries``) and costs only its chunk; an exception
raised by the engine (bad input) is not retried and is raised as itself,
once. Every argument is checked in the caller before the first chunk leaves
(``simulate_many``'s ``dry_run``, ``evaluate``'s box check), so bad input
fails before any work is sent, naming the argument by its place in the whole
campaign.

Ray is optional: it is imported only when ``executor`` asks for it.
"""

from __future__ import annotations

import concurrent.futures as cf
import importlib
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal, TextIO

import numpy as np
import numpy.typing as npt

from qtra import _qtra
from qtra._qtra import BatchResult, QtraError, TuningProblem

__all__ = ["DEFAULT_CHUNK_POINTS", "DEFAULT_CHUNK_RUNS", "Executor", "RayExecutor"]

#: Runs per task of ``simulate_many``: 256 runs of the paper's 10 s at 1 kHz
#: are about 1.5 s of one core (5.83 ms a run, docs/monte_carlo.md), three
#: orders of magnitude above a Ray task's cost (1.6-1.8 ms measured here, 2.3 ms
#: of a large cluster's scheduling, docs/distributed.md), and still leave 40
#: tasks to balance over the workers in a 10 000-run study.
DEFAULT_CHUNK_RUNS = 256

#: Points per task of ``TuningProblem.evaluate`` and of ``tune``'s batches:
#: each point is one 10 s closed-loop run per scenario, and M-CBDCS's default
#: community (40 particles / 4 communities = 10) fits in one task, so a
#: tuning run sends one task per community and iteration.
DEFAULT_CHUNK_POINTS = 16


@dataclass(frozen=True)
class RayExecutor:
    """``executor="ray"`` with its task options.

    Args:
        num_cpus: CPUs Ray reserves for each task; the task's engine runs on
            that many rayon threads (``threads=`` unset). 1 by default: one
            single-threaded task per core, which Ray packs onto the nodes.
        max_retries: how many times Ray runs a task again after its worker
            process died; an exception the task raises is never retried.
    """

    num_cpus: float = 1.0
    max_retries: int = 3

    def __post_init__(self) -> None:
        if isinstance(self.num_cpus, bool) or not isinstance(self.num_cpus, int | float) or not (
            math.isfinite(self.num_cpus) and self.num_cpus > 0
        ):
            raise QtraError(f"num_cpus must be a number > 0, got {self.num_cpus!r}")
        if isinstance(self.max_retries, bool) or not isinstance(self.max_retries, int) or self.max_retries < 0:
            raise QtraError(f"max_retries must be an int >= 0, got {self.max_retries!r}")


#: What ``executor=`` accepts.
Executor = str | RayExecutor | cf.Executor


def _ray() -> Any:
    """The ``ray`` module, imported on first use (Ray is optional) and typed
    ``Any``: Ray's own annotations are partial, and qtra uses a handful of calls."""
    try:
        return importlib.import_module("ray")
    except ImportError as e:  # pragma: no cover - ray is a test dependency
        raise ImportError("executor='ray' needs Ray: pip install 'ray>=2.9'") from e


def _chunk_size(value: object, default: int) -> int:
    if value is None:
        return default
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise QtraError(f"chunk_size must be None or an int >= 1, got {value!r}")
    return int(value)


def _task_threads(threads: int | None, where: str) -> int | None:
    """The rayon threads of one task: ``threads`` if given, else the CPUs Ray
    assigned the task (rayon ignores the ``OMP_NUM_THREADS`` Ray sets), 1 in
    a ``concurrent.futures`` worker, every core in this process (``None``)."""
    if threads is not None:
        return threads
    if where == "ray":
        cpus = _ray().get_runtime_context().get_assigned_resources().get("CPU", 1.0)
        return max(1, int(cpus))
    return 1 if where == "pool" else None


def _batch_task(shared: dict[str, Any], seeds: Any, scales: Any, threads: int | None, where: str) -> BatchResult:
    """One chunk of ``simulate_many``: the engine on its slice (runs in the worker)."""
    return _qtra.simulate_many(
        shared["controller"], shared["scenario"], shared["plant"], shared["dt"], shared["duration"], seeds, scales,
        shared["gains"], _task_threads(threads, where), shared["after"], shared["allocator"], shared["aircraft"],
        shared["model"],
    )


def _points_task(
    problem: TuningProblem, x: npt.NDArray[np.float64], threads: int | None, where: str
) -> npt.NDArray[np.float64]:
    """One chunk of ``TuningProblem.evaluate``: its block of points (runs in the worker)."""
    return problem.evaluate(x, threads=_task_threads(threads, where))


class _Backend:
    """Submit chunks and take back their answers in order, as they finish."""

    def share(self, obj: Any) -> Any:
        """``obj`` as every task's argument (Ray: put once in the object store)."""
        return obj

    def run(
        self,
        fn: Callable[..., Any],
        shared: Any,
        parts: Sequence[tuple[Any, ...]],
        threads: int | None,
        done: Callable[[int], None] | None = None,
    ) -> list[Any]:
        """``[fn(shared, *part, threads, where) for part in parts]``, in order
        (``where``: "here", "pool" or "ray", for the task's thread count);
        ``done(i)`` after each chunk finishes; the first failure is raised."""
        raise NotImplementedError


class _Inline(_Backend):
    """``executor=None`` with a progress bar: the chunks one after another here."""

    def run(
        self,
        fn: Callable[..., Any],
        shared: Any,
        parts: Sequence[tuple[Any, ...]],
        threads: int | None,
        done: Callable[[int], None] | None = None,
    ) -> list[Any]:
        out = []
        for i, part in enumerate(parts):
            out.append(fn(shared, *part, threads, "here"))
            if done:
                done(i)
        return out


class _Futures(_Backend):
    """A ``concurrent.futures.Executor``."""

    def __init__(self, executor: cf.Executor) -> None:
        self.executor = executor

    def run(
        self,
        fn: Callable[..., Any],
        shared: Any,
        parts: Sequence[tuple[Any, ...]],
        threads: int | None,
        done: Callable[[int], None] | None = None,
    ) -> list[Any]:
        index = {self.executor.submit(fn, shared, *part, threads, "pool"): i for i, part in enumerate(parts)}
        out: list[Any] = [None] * len(parts)
        pending = set(index)
        try:
            while pending:
                finished, pending = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
                for f in finished:
                    out[index[f]] = f.result()
                    if done:
                        done(index[f])
        finally:
            for f in pending:
                f.cancel()
        return out


class _Ray(_Backend):
    """A Ray cluster: one task per chunk, retried by Ray if its worker dies."""

    def __init__(self, options: RayExecutor) -> None:
        ray = _ray()
        if not ray.is_initialized():
            ray.init()
        self.ray = ray
        self.options = options
        self.remotes: dict[Callable[..., Any], Any] = {}

    def share(self, obj: Any) -> Any:
        return self.ray.put(obj)

    def _remote(self, fn: Callable[..., Any]) -> Any:
        """``fn`` as a Ray remote function, made once per backend (``tune``
        submits a batch per community and iteration)."""
        if fn not in self.remotes:
            # retry_exceptions=False: an exception of the engine (bad input) is
            # the same on every attempt, so it is raised at once; max_retries
            # covers a worker process that died (system failures only).
            self.remotes[fn] = self.ray.remote(fn).options(
                num_cpus=self.options.num_cpus, max_retries=self.options.max_retries, retry_exceptions=False
            )
        return self.remotes[fn]

    def run(
        self,
        fn: Callable[..., Any],
        shared: Any,
        parts: Sequence[tuple[Any, ...]],
        threads: int | None,
        done: Callable[[int], None] | None = None,
    ) -> list[Any]:
        ray = self.ray
        remote = self._remote(fn)
        refs = [remote.remote(shared, *part, threads, "ray") for part in parts]
        index = {r: i for i, r in enumerate(refs)}
        out: list[Any] = [None] * len(parts)
        pending = list(refs)
        try:
            while pending:
                finished, pending = ray.wait(pending, num_returns=1)
                for r in finished:
                    try:
                        out[index[r]] = ray.get(r)
                    except ray.exceptions.RayTaskError as e:
                        # The task's own exception, as itself (a QtraError stays one).
                        cause = e.cause if isinstance(getattr(e, "cause", None), BaseException) else e
                        raise cause from None
                    if done:
                        done(index[r])
        finally:
            for r in pending:
                ray.cancel(r)
        return out


def _backend(executor: object, progress: bool = False) -> _Backend | None:
    """The backend of ``executor=``; ``None`` means the plain local call."""
    if executor is None:
        return _Inline() if progress else None
    if isinstance(executor, str):
        if executor != "ray":
            raise QtraError(f"executor must be None, 'ray', a qtra.distributed.RayExecutor or a "
                            f"concurrent.futures.Executor, got the str {executor!r}")
        return _Ray(RayExecutor())
    if isinstance(executor, RayExecutor):
        return _Ray(executor)
    if isinstance(executor, cf.Executor):
        return _Futures(executor)
    raise QtraError(f"executor must be None, 'ray', a qtra.distributed.RayExecutor or a concurrent.futures.Executor, "
                    f"got {executor!r} ({type(executor).__name__})")


class _Bar:
    """The progress line of a campaign: runs done, runs/s and ETA, redrawn as
    chunks finish on any worker (``qtra.report.Progress`` draws it)."""

    def __init__(self, total: int, label: str, stream: TextIO | None = None) -> None:
        from qtra.report import Progress

        self.bar = Progress(total, label, stream or sys.stderr)
        self.t0 = time.perf_counter()

    def update(self, runs: int) -> None:
        done = self.bar.done + runs
        rate = done / max(time.perf_counter() - self.t0, 1e-9)
        eta = (self.bar.total - done) / rate if rate > 0 else math.inf
        self.bar.update(f"{rate:.0f} runs/s, ETA {eta:.0f} s", n=runs)


def _materialise(v: Any) -> Any:
    """A one-shot iterable as a list (the check and the chunks both read it);
    scalars, arrays, strings and non-iterables unchanged (the engine names them)."""
    if v is None or isinstance(v, str | bytes | int | float | np.generic | np.ndarray):
        return v
    try:
        return list(v)
    except TypeError:
        return v


def _length(v: Any) -> int | None:
    """Runs in a seeds / inertia_scale argument: ``None`` for one shared value."""
    if v is None or np.ndim(v) == 0:
        return None
    return len(v)


def simulate_many(
    controller: str,
    scenario: Any,
    *,
    plant: str,
    dt: float,
    duration: float,
    seeds: Any,
    inertia_scale: Any,
    gains: Any,
    threads: int | None,
    after: float,
    allocator: Literal["fast", "socp"] | None,
    aircraft: Any,
    model: Any,
    executor: object,
    chunk_size: object,
    progress: bool,
) -> BatchResult:
    """``qtra.simulate_many`` in chunks through ``executor`` (see the module doc)."""
    if not isinstance(progress, bool):
        raise QtraError(f"progress must be True or False, got {progress!r}")
    size = _chunk_size(chunk_size, DEFAULT_CHUNK_RUNS)
    seeds, inertia_scale = _materialise(seeds), _materialise(inertia_scale)
    # Every argument checked here, on the whole campaign, before a chunk leaves.
    _qtra.simulate_many(controller, scenario, plant, dt, duration, seeds, inertia_scale, gains, threads, after,
                        allocator, aircraft, model, dry_run=True)
    backend = _backend(executor, progress)
    if backend is None:
        return _qtra.simulate_many(controller, scenario, plant, dt, duration, seeds, inertia_scale, gains, threads,
                                   after, allocator, aircraft, model)
    m = max(_length(seeds) or 1, _length(inertia_scale) or 1)

    def cut(v: Any, a: int, b: int) -> Any:
        return v if _length(v) is None else v[a:b]  # a shared value goes to every chunk

    bounds = [(a, min(a + size, m)) for a in range(0, m, size)]
    parts = [(cut(seeds, a, b), cut(inertia_scale, a, b)) for a, b in bounds]
    shared = backend.share({
        "controller": controller, "scenario": scenario, "plant": plant, "dt": dt, "duration": duration,
        "gains": gains, "after": after, "allocator": allocator, "aircraft": aircraft, "model": model,
    })
    done = None
    if progress:
        bar = _Bar(m, "simulate_many")

        def done(i: int) -> None:
            bar.update(bounds[i][1] - bounds[i][0])

    chunks: list[BatchResult] = backend.run(_batch_task, shared, parts, threads, done)
    return _join(chunks)


def _join(chunks: Sequence[BatchResult]) -> BatchResult:
    """The chunks' results as one ``BatchResult``, runs in the chunks' order.

    The arrays are concatenated (one copy, here); controller, scenario, plant
    and ``after`` must agree (a ``QtraError`` otherwise)."""
    if not chunks:
        raise QtraError("chunks must hold at least one BatchResult, got none")
    first = chunks[0]
    for i, c in enumerate(chunks):
        mine = (c.controller, c.scenario, c.plant, c.after)
        if mine != (first.controller, first.scenario, first.plant, first.after):
            raise QtraError(f"chunks[{i}] is a run of {mine}, chunks[0] of "
                            f"{(first.controller, first.scenario, first.plant, first.after)}")
    def cat(field: Callable[[BatchResult], npt.NDArray[Any]]) -> npt.NDArray[Any]:
        return np.concatenate([field(c) for c in chunks])

    return BatchResult._from_state({
        "metrics": {k: np.concatenate([c.metrics[k] for c in chunks]) for k in first.metrics},
        "max_error_after": cat(lambda c: c.max_error_after),
        "seeds": cat(lambda c: c.seeds),
        "inertia_scale": cat(lambda c: c.inertia_scale),
        "after": first.after,
        "controller": first.controller,
        "scenario": first.scenario,
        "plant": first.plant,
    })


def _points_evaluator(
    problem: TuningProblem, executor: object, chunk_size: object, threads: int | None
) -> Callable[[npt.NDArray[np.float64]], npt.NDArray[np.float64]]:
    """``X -> costs`` through ``executor``, in chunks of ``chunk_size`` rows:
    what ``TuningProblem.evaluate(executor=)`` and ``tune(executor=)`` call
    (the latter once per community and iteration, from several threads at
    once: the backends are thread-safe). The problem is shared once."""
    size = _chunk_size(chunk_size, DEFAULT_CHUNK_POINTS)
    backend = _backend(executor)
    if backend is None:
        raise QtraError("executor must not be None here (a bug in qtra)")
    shared = backend.share(problem)

    def evaluate(x: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        n = x.shape[0]
        parts = [(x[a : a + size],) for a in range(0, n, size)]
        costs = backend.run(_points_task, shared, parts, threads)
        return np.concatenate(costs) if costs else np.empty(0)

    return evaluate
