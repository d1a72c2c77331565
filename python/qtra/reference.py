"""Built-in attitude references for :class:`qtra.Scenario` (docs/API.md).

Angles in radians, rates in rad/s; a per-channel parameter is one number
(every channel) or three (roll, pitch, yaw). Each shape is analytic in t, so
ṙ and r̈ are exact, and is evaluated inside the Rust loop.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from qtra import _qtra
from qtra.scenario import Reference

__all__ = ["chirp", "function", "hybrid", "multisine", "paper_tracking", "ramp", "samples", "sine", "step"]

#: One number, or three (roll, pitch, yaw).
Channels = float | Sequence[float] | npt.ArrayLike


def step(target: Channels) -> Reference:
    """A step to ``target`` (rad) at t = 0; ṙ = r̈ = 0 (the paper's Cases 1–3)."""
    return Reference("step", target=target)


def ramp(rate: Channels, start: float = 0.0, hold: Channels | None = None) -> Reference:
    """r = rate·(t − start) from ``start`` on (0 before), per channel, until
    |r| reaches |hold| (rad, the sign of ``rate``), then held; ``hold=None``
    ramps forever. ṙ = rate while ramping, r̈ = 0."""
    return Reference("ramp", rate=rate, start=start, hold=hold)


def sine(amplitude: Channels, omega: Channels, phase: Channels = 0.0, offset: Channels = 0.0) -> Reference:
    """r = offset + amplitude·sin(ω t + phase), per channel (ω in rad/s)."""
    return Reference("sine", amplitude=amplitude, omega=omega, phase=phase, offset=offset)


def multisine(
    amplitude: npt.ArrayLike, omega: npt.ArrayLike, phase: npt.ArrayLike = 0.0, offset: Channels = 0.0
) -> Reference:
    """r = offset + Σ_j amplitude_j·sin(ω_j t + phase_j): up to 8 components,
    each row (3,) per channel or a number for every channel; ``amplitude``,
    ``omega`` and ``phase`` have one row per component (phase may be one number)."""
    a = np.asarray(amplitude, dtype=float)
    a = np.repeat(a[:, None], 3, axis=1) if a.ndim == 1 else a
    w = np.asarray(omega, dtype=float)
    w = np.repeat(w[:, None], 3, axis=1) if w.ndim == 1 else w
    p = np.broadcast_to(np.asarray(phase, dtype=float), a.shape) if np.ndim(phase) == 0 else np.asarray(phase, float)
    p = np.repeat(p[:, None], 3, axis=1) if p.ndim == 1 else p
    return Reference("multisine", amplitude=a, omega=w, phase=p, offset=offset)


def chirp(amplitude: Channels, f0: float, f1: float, sweep: float, offset: Channels = 0.0) -> Reference:
    """A linear sweep from ``f0`` to ``f1`` Hz over ``sweep`` s:
    r = offset + amplitude·sin φ(t), φ = 2π(f0 t + (f1 − f0) t²/(2·sweep));
    after the sweep the frequency stays at f1. ṙ, r̈ analytic."""
    return Reference("chirp", amplitude=amplitude, f0=f0, f1=f1, sweep=sweep, offset=offset)


def hybrid(a: Channels, b: Channels, c: Channels, w1: float, w2: float, tau: float) -> Reference:
    """r = a(1 − e^{−t/τ}) + b sin(ω1 t) + c sin(ω2 t), per channel (the paper's Case 4 form)."""
    return Reference("hybrid", a=a, b=b, c=c, w1=w1, w2=w2, tau=tau)


def paper_tracking() -> Reference:
    """Case 4's hybrid signal with the paper's values (docs/MODEL.md §6), bit for bit."""
    spec = _qtra._paper_spec("tracking")["reference"]
    return Reference("hybrid", **{k: v for k, v in spec.items() if k != "kind"})


def function(f: Callable[[float], Any]) -> Reference:
    """Your own reference: ``f(t)`` returns r (3,) — ṙ, r̈ by central
    differences, see ``qtra.scenario.DERIVATIVE_STEP`` — or (r, ṙ, r̈) (3, 3).
    Evaluated once before the run at every control step."""
    return Reference("function", function=f)


def samples(
    t: npt.ArrayLike, r: npt.ArrayLike, rd: npt.ArrayLike | None = None, rdd: npt.ArrayLike | None = None
) -> Reference:
    """Samples at increasing times ``t`` (n,), ``r`` (n, 3): a not-a-knot cubic
    spline (at least 4 samples; ṙ, r̈ its derivatives); with ``rd`` and ``rdd``
    a quintic Hermite interpolant matching all three. They must cover the run."""
    if (rd is None) != (rdd is None):
        raise _qtra.QtraError("reference samples need both rd and rdd, or neither")
    if rd is None:
        return Reference("samples", t=t, r=r)
    return Reference("samples", t=t, r=r, rd=rd, rdd=rdd)
