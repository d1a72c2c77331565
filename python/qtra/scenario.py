"""Your own scenario: reference, disturbance, noise, mismatch (docs/API.md, ``qtra.Scenario``).

A :class:`Scenario` is a value: validated at construction, immutable, with
equality, ``repr``, ``to_dict()`` / ``from_dict()`` and pickling. Its
reference and disturbance are built-in shapes (``qtra.reference``,
``qtra.disturbance``: analytic, evaluated inside the Rust loop), Python
callables or samples. Callables and samples are evaluated **once, before
the run**, on every time the loop needs (docs/MODEL.md §4): the reference at
the control steps t_k = k·dt, the disturbance at the RK4 stage times t_k,
t_k + dt/2 and t_k + dt, computed as the loop computes them (``k * dt``,
``t + 0.5 * dt``, ``t + dt``); the tables go to Rust and no Python runs inside
the loop.

A :class:`ScenarioSampler` draws scenarios from a template (a Monte-Carlo
study, domain randomisation): ``simulate_many(scenario=sampler, seeds=...)``
flies run i with the draw for ``seeds[i]``; ``sampler.sample(seed)`` gives
that scenario.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from qtra import _qtra
from qtra._qtra import QtraError

#: δ of the central differences that give ṙ and r̈ of a callable ``t -> r``, s.
DERIVATIVE_STEP = 1e-4

#: Most parts of one disturbance (the core's MAX_PARTS).
MAX_PARTS = 4

_BUILTIN_REFERENCES = ("step", "ramp", "sine", "multisine", "chirp", "hybrid")
_BUILTIN_DISTURBANCES = ("paper", "constant", "sine", "gust", "turbulence")


def _steps(dt: float, duration: float) -> int:
    """N = round(duration/dt), rounding half away from zero as the core's ``libm::round``."""
    x = duration / dt
    n = math.floor(x)
    return int(n + 1 if x - n >= 0.5 else n)


def _real(arg: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise QtraError(f"{arg} must be a real number, got {value!r} ({type(value).__name__})")
    v = float(value)
    if not math.isfinite(v):
        raise QtraError(f"{arg} must be finite, got {v}")
    return v


def _array(arg: str, value: object) -> npt.NDArray[np.float64]:
    try:
        a = np.asarray(value)
    except Exception as e:  # ragged nestings
        raise QtraError(f"{arg} must be an array of real numbers, got {value!r:.80}") from e
    if a.dtype.kind not in "iuf":
        raise QtraError(f"{arg} must be an array of real numbers (int or float dtype), got {value!r:.80}")
    return a.astype(np.float64)


def _plain(value: object) -> object:
    """Numbers and arrays as plain lists (``to_dict`` output, JSON-ready)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def _show(value: object) -> str:
    r = repr(value)
    return r if len(r) <= 80 else r[:77] + "..."


class Reference:
    """An attitude reference r(t), ṙ(t), r̈(t) (rad, rad/s, rad/s²), roll, pitch, yaw.

    Build one with ``qtra.reference``'s constructors (``step``, ``ramp``,
    ``sine``, ``multisine``, ``chirp``, ``hybrid``, ``paper_tracking``,
    ``function``, ``samples``), or pass a callable or samples straight to
    :class:`Scenario`.
    """

    __slots__ = ("_kind", "_params")

    def __init__(self, kind: str, **params: Any) -> None:
        self._params: dict[str, Any]
        if kind in _BUILTIN_REFERENCES:
            spec = {"kind": kind, **{k: _plain(v) for k, v in params.items()}}
            canonical = _qtra._check_shape("reference", spec)
            self._params = {k: v for k, v in canonical.items() if k != "kind"}
        elif kind == "function":
            f = params.get("function")
            if not callable(f) or set(params) != {"function"}:
                raise QtraError(f"reference must be a callable t -> r or t -> (r, ṙ, r̈), got {_show(f)}")
            self._params = {"function": f}
        elif kind == "samples":
            self._params = _check_reference_samples(params)
        else:
            raise QtraError(
                f"unknown reference kind {kind!r}; expected one of: {', '.join(_BUILTIN_REFERENCES)}, function, samples"
            )
        self._kind = kind

    @property
    def kind(self) -> str:
        """``"step"``, ``"chirp"``, …, ``"function"`` or ``"samples"``."""
        return self._kind

    @property
    def params(self) -> dict[str, Any]:
        """The shape's parameters (a copy)."""
        return dict(self._params)

    def to_dict(self) -> dict[str, Any]:
        """``{"kind": ..., parameters}``; samples as lists; a callable as itself."""
        return {"kind": self._kind, **{k: _plain(v) for k, v in self._params.items()}}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Reference:
        """The inverse of :meth:`to_dict`."""
        if not isinstance(d, Mapping) or "kind" not in d:
            raise QtraError(f"reference must be a dict with a 'kind', got {_show(d)}")
        return cls(str(d["kind"]), **{k: v for k, v in d.items() if k != "kind"})

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Reference) and self.to_dict() == other.to_dict()

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={_show(v)}" for k, v in self.to_dict().items() if k != "kind")
        return f"qtra.reference.{self._kind}({args})"

    def __reduce__(self) -> tuple[Any, ...]:
        return (Reference.from_dict, (self.to_dict(),))

    def _spec(self, dt: float, n: int) -> dict[str, Any]:
        """The Rust spec for a run of ``n`` steps of ``dt``: built-ins as they are, else a table."""
        if self._kind in _BUILTIN_REFERENCES:
            return self.to_dict()
        t: npt.NDArray[np.float64] = np.arange(n, dtype=np.float64) * dt
        if self._kind == "function":
            r, rd, rdd = _evaluate_reference(self._params["function"], t)
        else:
            p = self._params
            if "rd" in p:
                r, rd, rdd = (np.asarray(a) for a in _qtra._hermite("reference", p["t"], p["r"], p["rd"], p["rdd"], t))
            else:
                r, rd, rdd = (np.asarray(a) for a in _qtra._spline("reference", p["t"], p["r"], t))
        return {"kind": "table", "dt": dt, "r": r, "rd": rd, "rdd": rdd}


def _check_reference_samples(params: Mapping[str, Any]) -> dict[str, Any]:
    keys = set(params)
    if keys not in ({"t", "r"}, {"t", "r", "rd", "rdd"}):
        raise QtraError(f"reference samples must be (t, r) or (t, r, rd, rdd), got the keys {sorted(keys)}")
    t = _array("reference samples t", params["t"])
    if t.ndim != 1:
        raise QtraError(f"reference samples t must have shape (n,), got {t.shape}")
    out: dict[str, Any] = {"t": t}
    for k in sorted(keys - {"t"}):
        a = _array(f"reference samples {k}", params[k])
        if a.ndim == 1 and t.shape[0] != 3:
            a = np.repeat(a[:, None], 3, axis=1)
        if a.shape != (t.shape[0], 3):
            raise QtraError(
                f"reference samples {k} must have shape ({t.shape[0]}, 3) (one row per time), got {a.shape}"
            )
        out[k] = a
    # The spline's own checks (increasing times, finite values, enough samples).
    probe = np.array([t[0]]) if np.all(np.isfinite(t[:1])) else np.zeros(1)
    if "rd" in out:
        _qtra._hermite("reference", out["t"], out["r"], out["rd"], out["rdd"], probe)
    else:
        _qtra._spline("reference", out["t"], out["r"], probe)
    return out


def _value(
    arg: str, f: Callable[[float], Any], t: float, shapes: tuple[tuple[int, ...], ...]
) -> npt.NDArray[np.float64]:
    """``f(t)`` as a float array of one of ``shapes``, or a QtraError naming ``arg`` and ``t``."""
    out = f(float(t))
    try:
        a = np.asarray(out, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise QtraError(f"{arg} returned {_show(out)} at t = {t} s, not an array of numbers") from e
    if a.shape not in shapes:
        want = " or ".join(str(s) for s in shapes)
        raise QtraError(f"{arg} returned shape {a.shape} at t = {t} s; expected {want}")
    if not np.all(np.isfinite(a)):
        raise QtraError(f"{arg} returned a non-finite value at t = {t} s: {_show(out)}")
    return a


def _evaluate_reference(
    f: Callable[[float], Any], t: npt.NDArray[np.float64]
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """r, ṙ, r̈ at the control steps: f's own (shape (3, 3): rows r, ṙ, r̈), or for
    a ``t -> r`` (shape (3,)) central differences of step δ = DERIVATIVE_STEP:
    ṙ ≈ (r(t+δ) − r(t−δ))/2δ, r̈ ≈ (r(t+δ) − 2r(t) + r(t−δ))/δ² (f is also called
    at t ± δ, t − δ < 0 included)."""
    first = _value("reference", f, float(t[0]), ((3,), (3, 3)))
    n = t.shape[0]
    r, rd, rdd = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    if first.shape == (3, 3):
        for k, tk in enumerate(t):
            v = first if k == 0 else _value("reference", f, float(tk), ((3, 3),))
            r[k], rd[k], rdd[k] = v
        return r, rd, rdd
    d = DERIVATIVE_STEP
    for k, tk in enumerate(t):
        mid = first if k == 0 else _value("reference", f, float(tk), ((3,),))
        lo = _value("reference", f, float(tk) - d, ((3,),))
        hi = _value("reference", f, float(tk) + d, ((3,),))
        r[k], rd[k], rdd[k] = mid, (hi - lo) / (2 * d), (hi - 2 * mid + lo) / (d * d)
    return r, rd, rdd


def stage_times(dt: float, n: int) -> npt.NDArray[np.float64]:
    """The RK4 stage times of n steps of dt, (n, 3): t_k, t_k + dt/2, t_k + dt as the loop computes them."""
    t = np.arange(n) * dt
    return np.stack([t, t + 0.5 * dt, t + dt], axis=1)


class Disturbance:
    """An external disturbance ℜ(t), rad/s² (docs/MODEL.md §2): a sum of up to
    four parts, built with ``qtra.disturbance``'s constructors (``paper``,
    ``constant``, ``sine``, ``gust``, ``turbulence``, ``function``,
    ``samples``) and ``+``."""

    __slots__ = ("_parts",)

    def __init__(self, kind: str, **params: Any) -> None:
        self._parts: tuple[tuple[str, dict[str, Any]], ...] = ((kind, _check_disturbance(kind, params)),)

    @staticmethod
    def _of(parts: Sequence[tuple[str, dict[str, Any]]]) -> Disturbance:
        if len(parts) > MAX_PARTS:
            raise QtraError(f"disturbance must be a sum of at most {MAX_PARTS} parts, got {len(parts)}")
        d = object.__new__(Disturbance)
        d._parts = tuple(parts)
        return d

    def __add__(self, other: Disturbance) -> Disturbance:
        if not isinstance(other, Disturbance):
            return NotImplemented
        return Disturbance._of(self._parts + other._parts)

    @property
    def parts(self) -> list[tuple[str, dict[str, Any]]]:
        """(kind, parameters) of each part, in order."""
        return [(k, dict(p)) for k, p in self._parts]

    def to_dict(self) -> list[dict[str, Any]]:
        """One ``{"kind": ..., parameters}`` per part."""
        return [{"kind": k, **{n: _plain(v) for n, v in p.items()}} for k, p in self._parts]

    @classmethod
    def from_dict(cls, parts: Sequence[Mapping[str, Any]]) -> Disturbance:
        """The inverse of :meth:`to_dict`."""
        if isinstance(parts, Mapping):
            parts = [parts]
        if not isinstance(parts, Sequence) or not parts:
            raise QtraError(f"disturbance must be a non-empty list of parts, got {_show(parts)}")
        out: list[tuple[str, dict[str, Any]]] = []
        for p in parts:
            if not isinstance(p, Mapping) or "kind" not in p:
                raise QtraError(f"disturbance parts must be dicts with a 'kind', got {_show(p)}")
            kind = str(p["kind"])
            out.append((kind, _check_disturbance(kind, {k: v for k, v in p.items() if k != "kind"})))
        return cls._of(out)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Disturbance) and self.to_dict() == other.to_dict()

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        def one(part: dict[str, Any]) -> str:
            args = ", ".join(f"{k}={_show(v)}" for k, v in part.items() if k != "kind")
            return f"qtra.disturbance.{part['kind']}({args})"

        return " + ".join(one(p) for p in self.to_dict())

    def __reduce__(self) -> tuple[Any, ...]:
        return (Disturbance.from_dict, (self.to_dict(),))

    def _spec(self, dt: float, n: int) -> list[dict[str, Any]]:
        """Built-in parts as they are; callables and samples summed into one table at the stage times."""
        out: list[dict[str, Any]] = []
        table: npt.NDArray[np.float64] | None = None
        times: npt.NDArray[np.float64] | None = None
        for kind, p in self._parts:
            if kind in _BUILTIN_DISTURBANCES:
                out.append({"kind": kind, **{k: _plain(v) for k, v in p.items()}})
                continue
            times = stage_times(dt, n) if times is None else times
            if kind == "function":
                f = p["function"]
                values = np.empty((n, 3, 3))
                for k in range(n):
                    for s in range(3):
                        values[k, s] = _value("disturbance", f, float(times[k, s]), ((3,),))
            else:
                flat = times.reshape(-1)
                v, _, _ = _qtra._spline("disturbance", p["t"], p["values"], flat)
                values = np.asarray(v).reshape(n, 3, 3)
            table = values if table is None else table + values
        if table is not None:
            out.append({"kind": "table", "dt": dt, "values": table})
        return out


def _check_disturbance(kind: str, params: Mapping[str, Any]) -> dict[str, Any]:
    if kind in _BUILTIN_DISTURBANCES:
        spec = {"kind": kind, **{k: _plain(v) for k, v in params.items()}}
        canonical = _qtra._check_shape("disturbance", spec)
        return {k: v for k, v in canonical.items() if k != "kind"}
    if kind == "function":
        f = params.get("function")
        if not callable(f) or set(params) != {"function"}:
            raise QtraError(f"disturbance must be a callable t -> (3,) rad/s², got {_show(f)}")
        return {"function": f}
    if kind == "samples":
        if set(params) != {"t", "values"}:
            raise QtraError(f"disturbance samples must be (t, values), got the keys {sorted(params)}")
        t = _array("disturbance samples t", params["t"])
        v = _array("disturbance samples values", params["values"])
        if t.ndim != 1 or v.shape != (t.shape[0], 3):
            raise QtraError(f"disturbance samples must be t (n,) and values (n, 3), got shapes {t.shape} and {v.shape}")
        _qtra._spline("disturbance", t, v, np.array([t[0]]) if np.isfinite(t[0]) else np.zeros(1))
        return {"t": t, "values": v}
    raise QtraError(
        f"unknown disturbance kind {kind!r}; expected one of: {', '.join(_BUILTIN_DISTURBANCES)}, function, samples"
    )


def _as_reference(value: object) -> Reference:
    if isinstance(value, Reference):
        return value
    if callable(value):
        return Reference("function", function=value)
    if isinstance(value, (tuple, list)) and len(value) in (2, 4):
        keys = ("t", "r") if len(value) == 2 else ("t", "r", "rd", "rdd")
        return Reference("samples", **dict(zip(keys, value, strict=True)))
    raise QtraError(
        "reference must be a qtra.reference shape, a callable t -> r or t -> (r, ṙ, r̈), "
        f"or samples (t, r) / (t, r, ṙ, r̈); got {_show(value)}"
    )


def _as_disturbance(value: object) -> Disturbance | None:
    if value is None or isinstance(value, Disturbance):
        return value
    if callable(value):
        return Disturbance("function", function=value)
    if isinstance(value, tuple) and len(value) == 2:
        return Disturbance("samples", t=value[0], values=value[1])
    if isinstance(value, list) and value:
        parts = [_as_disturbance(v) for v in value]
        total = parts[0]
        for p in parts[1:]:
            assert total is not None and p is not None
            total = total + p
        return total
    raise QtraError(
        "disturbance must be None, a qtra.disturbance shape (or a sum of them), a callable t -> (3,) "
        f"or samples (t, values); got {_show(value)}"
    )


class Scenario:
    """One simulated situation (docs/API.md, docs/MODEL.md §6).

    Args:
        reference: a ``qtra.reference`` shape; a callable ``t -> (r, ṙ, r̈)``
            (a (3, 3) array-like, rows r, ṙ, r̈) or ``t -> r`` ((3,); ṙ and
            r̈ by central differences of step :data:`DERIVATIVE_STEP`, error
            δ²·|r⁽³⁾|/6 and δ²·|r⁽⁴⁾|/12 plus rounding ~1e-16·|r|/δ²); or
            samples ``(t, r)`` (a not-a-knot cubic spline) or ``(t, r, ṙ, r̈)``
            (a quintic Hermite interpolant), covering [0, duration).
        disturbance: ``None``, a ``qtra.disturbance`` shape or a sum of up to
            four (``+``), a callable ``t -> (3,)`` rad/s², samples
            ``(t, values)`` (a not-a-knot cubic spline, covering
            [0, duration]), or a list of these (summed).
        noise: σ of the clipped white Gaussian sensor noise on all six
            measured components (rad, rad/s), clipped to ±3σ (Case 2: σ =
            0.01/3 clipped to ±0.01); 0.0 for none. Seeded by the run's seed.
        duration: the run length ``simulate`` uses when given none, s.
        inertia_scale: the plant's inertia diagonal is this × the aircraft's
            (the controller keeps its model: Case 3 uses 1.1).
        initial_state: x_0 = [φ, φ̇, θ, θ̇, ψ, ψ̇] (None: zeros).
        name: shown in results and logs (None: ``"custom"``).
    """

    __slots__ = ("_cache", "_disturbance", "_duration", "_inertia_scale", "_name", "_noise", "_reference", "_x0")

    def __init__(
        self,
        reference: Reference | Callable[[float], Any] | Sequence[Any],
        disturbance: Disturbance | Callable[[float], Any] | Sequence[Any] | None = None,
        noise: float = 0.0,
        duration: float = 10.0,
        inertia_scale: float = 1.0,
        initial_state: Sequence[float] | npt.ArrayLike | None = None,
        name: str | None = None,
    ) -> None:
        self._reference = _as_reference(reference)
        self._disturbance = _as_disturbance(disturbance)
        self._noise = _real("noise", noise)
        if self._noise < 0:
            raise QtraError(f"noise must be >= 0 (σ of the sensor noise), got {self._noise}")
        self._duration = _real("duration", duration)
        if self._duration <= 0:
            raise QtraError(f"duration must be > 0, got {self._duration}")
        self._inertia_scale = _real("inertia_scale", inertia_scale)
        if self._inertia_scale <= 0:
            raise QtraError(f"inertia_scale must be > 0, got {self._inertia_scale}")
        if initial_state is None:
            self._x0: tuple[float, ...] | None = None
        else:
            x0 = _array("initial_state", initial_state).reshape(-1)
            if x0.shape != (6,) or not np.all(np.isfinite(x0)):
                raise QtraError(f"initial_state must be 6 finite values [φ, φ̇, θ, θ̇, ψ, ψ̇], got {_show(initial_state)}")
            self._x0 = tuple(float(v) for v in x0)
        if name is not None and not isinstance(name, str):
            raise QtraError(f"name must be a str or None, got {_show(name)}")
        self._name = name
        self._cache: dict[tuple[float, int], dict[str, Any]] = {}

    @classmethod
    def paper(cls, name: str) -> Scenario:
        """One of the paper's four cases by name (``qtra.SCENARIOS``): the same
        run, bit for bit, as passing the name."""
        spec = _qtra._paper_spec(name)
        return cls._from_spec(spec, duration=10.0)

    @classmethod
    def _from_spec(cls, spec: Mapping[str, Any], duration: float) -> Scenario:
        """A scenario of built-in shapes from the native spec (paper cases, sampler draws)."""
        ref = spec["reference"]
        parts = spec["disturbance"]
        x0 = spec["initial_state"]
        return cls(
            reference=Reference(ref["kind"], **{k: v for k, v in ref.items() if k != "kind"}),
            disturbance=Disturbance.from_dict(parts) if parts else None,
            noise=spec["noise"],
            duration=duration,
            inertia_scale=spec["inertia_scale"],
            initial_state=None if not any(x0) else x0,
            name=spec["name"],
        )

    @property
    def reference(self) -> Reference:
        return self._reference

    @property
    def disturbance(self) -> Disturbance | None:
        return self._disturbance

    @property
    def noise(self) -> float:
        return self._noise

    @property
    def duration(self) -> float:
        return self._duration

    @property
    def inertia_scale(self) -> float:
        return self._inertia_scale

    @property
    def initial_state(self) -> tuple[float, ...] | None:
        return self._x0

    @property
    def name(self) -> str:
        """The name results and logs show (``"custom"`` when none was given)."""
        return self._name if self._name is not None else "custom"

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some constructor arguments changed."""
        args: dict[str, Any] = {
            "reference": self._reference,
            "disturbance": self._disturbance,
            "noise": self._noise,
            "duration": self._duration,
            "inertia_scale": self._inertia_scale,
            "initial_state": self._x0,
            "name": self._name,
        }
        unknown = set(changes) - set(args)
        if unknown:
            raise QtraError(f"Scenario has no argument {sorted(unknown)[0]!r}; expected one of: {', '.join(args)}")
        args.update(changes)
        return Scenario(**args)

    def to_dict(self) -> dict[str, Any]:
        """The constructor's arguments as plain data (JSON-ready for built-in
        shapes and samples; a callable stays the callable itself)."""
        return {
            "reference": self._reference.to_dict(),
            "disturbance": None if self._disturbance is None else self._disturbance.to_dict(),
            "noise": self._noise,
            "duration": self._duration,
            "inertia_scale": self._inertia_scale,
            "initial_state": None if self._x0 is None else list(self._x0),
            "name": self._name,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Scenario:
        """The inverse of :meth:`to_dict`."""
        if not isinstance(d, Mapping) or "reference" not in d:
            raise QtraError(f"Scenario.from_dict needs a dict with a 'reference', got {_show(d)}")
        known = {"reference", "disturbance", "noise", "duration", "inertia_scale", "initial_state", "name"}
        unknown = set(d) - known
        if unknown:
            raise QtraError(
                f"Scenario.from_dict: unknown key {sorted(unknown)[0]!r}; expected: {', '.join(sorted(known))}"
            )
        dist = d.get("disturbance")
        return cls(
            reference=Reference.from_dict(d["reference"]),
            disturbance=None if dist is None else Disturbance.from_dict(dist),
            noise=d.get("noise", 0.0),
            duration=d.get("duration", 10.0),
            inertia_scale=d.get("inertia_scale", 1.0),
            initial_state=d.get("initial_state"),
            name=d.get("name"),
        )

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Scenario) and self.to_dict() == other.to_dict()

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        parts = [f"reference={self._reference!r}"]
        if self._disturbance is not None:
            parts.append(f"disturbance={self._disturbance!r}")
        if self._noise:
            parts.append(f"noise={self._noise!r}")
        parts.append(f"duration={self._duration!r}")
        if self._inertia_scale != 1.0:
            parts.append(f"inertia_scale={self._inertia_scale!r}")
        if self._x0 is not None:
            parts.append(f"initial_state={list(self._x0)!r}")
        if self._name is not None:
            parts.append(f"name={self._name!r}")
        return f"Scenario({', '.join(parts)})"

    def __reduce__(self) -> tuple[Any, ...]:
        return (Scenario.from_dict, (self.to_dict(),))

    def _builtin(self) -> bool:
        """Only built-in shapes (nothing to evaluate on a grid)."""
        parts = self._disturbance.parts if self._disturbance is not None else []
        return self._reference.kind in _BUILTIN_REFERENCES and all(k in _BUILTIN_DISTURBANCES for k, _ in parts)

    def _resolve(self, dt: float, duration: float) -> dict[str, Any]:
        """The native spec for a run of ``duration`` at ``dt``: callables and
        samples evaluated on the run's grid (cached per grid)."""
        n = _steps(dt, duration)
        key = (float(dt), n)
        if key not in self._cache:
            self._cache[key] = {
                "name": self.name,
                "reference": self._reference._spec(dt, n),
                "disturbance": [] if self._disturbance is None else self._disturbance._spec(dt, n),
                "noise": self._noise,
                "inertia_scale": self._inertia_scale,
                "initial_state": None if self._x0 is None else list(self._x0),
            }
        return self._cache[key]


class Draw:
    """A distribution of one parameter of a :class:`ScenarioSampler`
    (``qtra.draw.uniform``, ``normal``, ``loguniform``, ``choice``, ``fixed``).
    ``relative=True`` multiplies the template's value instead of replacing it."""

    __slots__ = ("_kind", "_params", "_relative")

    def __init__(self, kind: str, relative: bool = False, **params: Any) -> None:
        if kind not in ("fixed", "uniform", "normal", "loguniform", "choice"):
            raise QtraError(f"unknown draw kind {kind!r}; expected one of: fixed, uniform, normal, loguniform, choice")
        if not isinstance(relative, bool):
            raise QtraError(f"relative must be a bool, got {_show(relative)}")
        self._kind, self._relative = kind, relative
        self._params = {k: _plain(v) for k, v in params.items()}

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self._kind, **self._params, "relative": self._relative}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Draw:
        return cls(
            str(d["kind"]),
            bool(d.get("relative", False)),
            **{k: v for k, v in d.items() if k not in ("kind", "relative")},
        )

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Draw) and self.to_dict() == other.to_dict()

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        args = [f"{k}={v!r}" for k, v in self._params.items()]
        if self._relative:
            args.append("relative=True")
        return f"qtra.draw.{self._kind}({', '.join(args)})"

    def __reduce__(self) -> tuple[Any, ...]:
        return (Draw.from_dict, (self.to_dict(),))


class ScenarioSampler:
    """Scenarios drawn per run from a template (docs/API.md).

    ``draws`` maps a parameter path to a :class:`Draw`, drawn in the mapping's
    order for each run from the run's seed on a stream of its own (so the
    draws do not depend on the noise): ``"inertia_scale"``, ``"noise"`` (σ,
    clipped to ±3σ), ``"reference.<parameter>"`` and
    ``"disturbance.<parameter>"`` (part 0) or ``"disturbance[i].<parameter>"``,
    with the parameter names of ``qtra.reference`` / ``qtra.disturbance``; a
    per-channel parameter takes three draws (roll, pitch, yaw). Every
    turbulence part gets its own realisation per run. The template must use
    built-in shapes only.
    """

    __slots__ = ("_draws", "_template")

    def __init__(self, template: Scenario | str, draws: Mapping[str, Draw]) -> None:
        if isinstance(template, str):
            template = Scenario.paper(template)
        if not isinstance(template, Scenario):
            raise QtraError(f"template must be a qtra.Scenario or a scenario name, got {_show(template)}")
        if not isinstance(draws, Mapping) or not all(isinstance(v, Draw) for v in draws.values()):
            raise QtraError(f"draws must be a mapping of path -> qtra.draw distribution, got {_show(draws)}")
        self._template = template
        self._draws = dict(draws)
        _qtra._sample_scenario(self._spec(), 0)  # every path and distribution checked now

    @property
    def template(self) -> Scenario:
        return self._template

    @property
    def draws(self) -> dict[str, Draw]:
        return dict(self._draws)

    def sample(self, seed: int) -> Scenario:
        """The scenario run ``seed`` flies (``simulate_many(scenario=self, seeds=[seed, ...])``)."""
        spec = _qtra._sample_scenario(self._spec(), seed)
        return Scenario._from_spec(spec, duration=self._template.duration)

    def _spec(self) -> dict[str, Any]:
        if not self._template._builtin():
            raise QtraError(
                "ScenarioSampler's template must use built-in shapes only (a callable or samples cannot be varied)"
            )
        return {
            "template": self._template._resolve(1e-3, self._template.duration),
            "draws": [(path, d.to_dict()) for path, d in self._draws.items()],
        }

    def to_dict(self) -> dict[str, Any]:
        return {"template": self._template.to_dict(), "draws": {p: d.to_dict() for p, d in self._draws.items()}}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> ScenarioSampler:
        return cls(Scenario.from_dict(d["template"]), {p: Draw.from_dict(v) for p, v in d["draws"].items()})

    def __eq__(self, other: object) -> bool:
        return isinstance(other, ScenarioSampler) and self.to_dict() == other.to_dict()

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        draws = ", ".join(f"{p!r}: {d!r}" for p, d in self._draws.items())
        return f"ScenarioSampler({self._template!r}, {{{draws}}})"

    def __reduce__(self) -> tuple[Any, ...]:
        return (ScenarioSampler.from_dict, (self.to_dict(),))
