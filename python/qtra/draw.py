"""Distributions of a :class:`qtra.ScenarioSampler`'s parameters (docs/API.md).

``relative=True`` multiplies the template's value by the draw (a ±20 %
inertia error is ``uniform(0.8, 1.2, relative=True)`` on any template).
"""

from __future__ import annotations

from collections.abc import Sequence

from qtra.scenario import Draw

__all__ = ["choice", "fixed", "loguniform", "normal", "uniform"]


def uniform(lo: float, hi: float, *, relative: bool = False) -> Draw:
    """Uniform on [lo, hi)."""
    return Draw("uniform", relative, lo=lo, hi=hi)


def normal(mean: float, std: float, *, relative: bool = False) -> Draw:
    """Normal N(mean, std²)."""
    return Draw("normal", relative, mean=mean, std=std)


def loguniform(lo: float, hi: float, *, relative: bool = False) -> Draw:
    """log-uniform on [lo, hi), 0 < lo."""
    return Draw("loguniform", relative, lo=lo, hi=hi)


def choice(values: Sequence[float], *, relative: bool = False) -> Draw:
    """One of ``values``, each as likely."""
    return Draw("choice", relative, values=list(values))


def fixed(value: float, *, relative: bool = False) -> Draw:
    """Always ``value`` (it takes nothing from the stream)."""
    return Draw("fixed", relative, value=value)
