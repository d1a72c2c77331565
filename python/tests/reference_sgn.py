"""The two remaining laws of docs/MODEL.md §5 — smc and stsmc — in numpy,
written from the spec text alone, like reference_model.py's smc_sat and dipid."""

from __future__ import annotations

import numpy as np
from reference_model import Model


class Smc:
    """u = Γ⁻¹(−c⊙ė + r̈ − f(y) − η⊙sgn(s)), sgn(0) = 0."""

    def __init__(self, gains: dict) -> None:
        self.c, self.eta = (np.asarray(gains[k], float) for k in ("c", "eta"))
        self.m = Model()

    def __call__(self, y, r, rd, rdd, h):
        e, ed = y[0::2] - r, y[1::2] - rd
        s = self.c * e + ed
        return self.m.I @ (-self.c * ed + rdd - self.m.f(y[1::2]) - self.eta * np.sign(s))


class Stsmc:
    """u = Γ⁻¹(−c⊙ė + r̈ − f(y) − k1⊙|s|^½⊙sgn(s) + v), v̇ = −k2⊙sgn(s): v starts at 0,
    u_k uses v_k, then v by explicit Euler."""

    def __init__(self, gains: dict) -> None:
        self.c, self.k1, self.k2 = (np.asarray(gains[k], float) for k in ("c", "k1", "k2"))
        self.m = Model()
        self.v = np.zeros(3)

    def __call__(self, y, r, rd, rdd, h):
        e, ed = y[0::2] - r, y[1::2] - rd
        s = self.c * e + ed
        sign = np.sign(s)
        u = self.m.I @ (-self.c * ed + rdd - self.m.f(y[1::2]) - self.k1 * np.sqrt(np.abs(s)) * sign + self.v)
        self.v = self.v - self.k2 * sign * h
        return u
