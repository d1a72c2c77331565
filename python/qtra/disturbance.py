"""Built-in external disturbances ℜ(t), rad/s² (docs/MODEL.md §2, §6), for :class:`qtra.Scenario`.

A per-channel parameter is one number (every channel) or three (roll,
pitch, yaw). Parts add up with ``+`` (at most four).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy.typing as npt

from qtra.scenario import Disturbance

__all__ = ["constant", "function", "gust", "paper", "samples", "sine", "turbulence"]

Channels = float | Sequence[float] | npt.ArrayLike


def paper(
    a: Channels = (0.5, 0.5, 0.3), omega: float = math.pi, b: Channels = (0.3, 0.3, 0.2), t_b: float = 5.0
) -> Disturbance:
    """The paper's Ψ(t) = a·sin(ω t) + b·1(t ≥ t_b) (Case 3's values by default)."""
    return Disturbance("paper", a=a, omega=omega, b=b, t_b=t_b)


def constant(value: Channels) -> Disturbance:
    """A constant."""
    return Disturbance("constant", value=value)


def sine(amplitude: Channels, omega: Channels, phase: Channels = 0.0) -> Disturbance:
    """amplitude·sin(ω t + phase), per channel (ω in rad/s)."""
    return Disturbance("sine", amplitude=amplitude, omega=omega, phase=phase)


def gust(start: float, duration: float, amplitude: Channels) -> Disturbance:
    """A 1 − cos gust: (amplitude/2)(1 − cos(2π(t − start)/duration)) for
    start ≤ t ≤ start + duration, else 0 (the peak, ``amplitude``, mid-gust)."""
    return Disturbance("gust", start=start, duration=duration, amplitude=amplitude)


def turbulence(sigma: Channels, tau: float, seed: int = 0, cutoff: float | None = None) -> Disturbance:
    """Dryden-type turbulence torque: per channel standard deviation ``sigma``
    (rad/s²) and correlation time ``tau`` (s), a sum of 16 cosines per channel
    whose frequencies are stratified over the first-order spectrum
    S(ω) ∝ 1/(1 + ω²τ²), cut at ``cutoff`` rad/s (None: 100/τ), with phases
    from ``seed`` (docs/MODEL.md §6). Keep the cutoff well under π/dt."""
    if cutoff is None:
        # 100/τ; an invalid τ is then refused by name (τ first), not as a cutoff.
        ok = isinstance(tau, (int, float)) and not isinstance(tau, bool) and tau > 0
        cutoff = 100.0 / tau if ok else float("nan")
    return Disturbance("turbulence", sigma=sigma, tau=tau, cutoff=cutoff, seed=seed)


def function(f: Callable[[float], Any]) -> Disturbance:
    """Your own ``f(t) -> (3,)`` rad/s², evaluated once before the run at every RK4 stage time."""
    return Disturbance("function", function=f)


def samples(t: npt.ArrayLike, values: npt.ArrayLike) -> Disturbance:
    """Samples (n,), (n, 3), a not-a-knot cubic spline onto the stage times (they must cover the run)."""
    return Disturbance("samples", t=t, values=values)
