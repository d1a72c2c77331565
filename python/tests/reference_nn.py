"""The two network laws of docs/MODEL.md §5 — cnnsmc and annsmc — in numpy,
written from the spec text alone (not from the Rust code), for checking the
Rust controllers step by step and the closed loops they fly.

Each law is a callable ``law(y, r, rd, rdd, h) -> u`` (the unclamped torque)
like the laws of reference_model.py, and exposes ``mu`` (annsmc's μ_N of the
last step) for the checks.
"""

from __future__ import annotations

import numpy as np
from reference_model import Model

H = 4  # the paper's hidden units


def _diagonal(h: int) -> np.ndarray:
    """t_j = 2j/(H−1) − 1: H points evenly over [−1, 1] (docs/MODEL.md §5)."""
    return np.array([2.0 * j / (h - 1) - 1.0 for j in range(h)])


def cnnsmc_defaults() -> dict[str, np.ndarray]:
    """docs/MODEL.md §5's cnnsmc defaults, the same on every channel."""
    t = _diagonal(H)
    eta = np.full(3, 2.0)
    centers = np.stack([0.06 * t, 0.3 * t], axis=-1)  # (H, 2): [e, ė]
    return {
        "c": np.full(3, 5.0),
        "eta": eta,
        "centers": np.broadcast_to(centers, (3, H, 2)).copy(),
        "widths": np.full((3, H), 0.3),
        "weights": np.zeros((3, H)),
        "gamma": np.full(3, 2000.0),
        "w_max": eta / H,
    }


def annsmc_defaults() -> dict[str, np.ndarray]:
    """docs/MODEL.md §5's annsmc defaults, the same on every channel."""
    t = _diagonal(H)
    centers = np.stack([-0.3 * t, 2.0 * t], axis=-1)  # (H, 2): [s, ṡ]
    return {
        "c": np.full(3, 5.0),
        "eta": np.full(3, 2.0),
        "centers": np.broadcast_to(centers, (3, H, 2)).copy(),
        "widths": np.full((3, H), 0.7),
        "weights": np.full((3, H), 1.3),
        "gamma": np.full(3, 50.0),
        "kappa": np.full(3, 0.1),
        "margin": np.full(3, 0.1),
        "lambda": np.full(3, 20.0),
        "w_max": np.full(3, 3.0),
        "mu_max": np.full(3, 3.0),
        "tau_s": np.full(3, 0.05),
        "rho": np.zeros(3),
    }


def hidden(x: np.ndarray, centers: np.ndarray, widths: np.ndarray) -> np.ndarray:
    """eq (27), every channel at once: h_kj = exp(−½‖(X_k − C_kj)/b_kj‖²)
    for x (3, 2), centers (3, H, 2), widths (3, H)."""
    z = (x[:, None, :] - centers) / widths[:, :, None]
    return np.exp(-0.5 * (z**2).sum(axis=2))


def _surface(model: Model, c: np.ndarray, y, r, rd, rdd):
    """e, ė, s = c⊙e + ė (eq 17) and v_eq = −c⊙ė + r̈ − f(y)."""
    e, ed = y[0::2] - r, y[1::2] - rd
    return e, ed, c * e + ed, -c * ed + rdd - model.f(y[1::2])


class Cnnsmc:
    """u = Γ⁻¹(v_eq − ℜ̂ − η⊙sgn(s)), ℜ̂ = Wᵀh([e, ė]); then W ← clamp(W + hγ s h, ±W_max)."""

    def __init__(self, gains: dict) -> None:
        self.g = {k: np.array(v, float) for k, v in gains.items()}
        self.W = self.g["weights"].copy()
        self.m = Model()

    def __call__(self, y, r, rd, rdd, h):
        g = self.g
        e, ed, s, v_eq = _surface(self.m, g["c"], y, r, rd, rdd)
        hk = hidden(np.stack([e, ed], axis=1), g["centers"], g["widths"])
        estimate = (self.W * hk).sum(axis=1)
        w_max = g["w_max"][:, None]
        self.W = np.clip(self.W + (h * g["gamma"] * s)[:, None] * hk, -w_max, w_max)
        return self.m.I @ (v_eq - estimate - g["eta"] * np.sign(s))


class Annsmc:
    """docs/MODEL.md §5, "the implemented step", items 1–5."""

    def __init__(self, gains: dict) -> None:
        self.g = {k: np.array(v, float) for k, v in gains.items()}
        self.W = self.g["weights"].copy()
        self.m = Model()
        self.s_prev: np.ndarray | None = None  # no difference at the first call
        self.s_dot = np.zeros(3)
        self.residual = np.zeros(3)
        self.sigma_prev = np.zeros(3)
        self.mu = np.zeros(3)

    def __call__(self, y, r, rd, rdd, h):
        g = self.g
        _, _, s, v_eq = _surface(self.m, g["c"], y, r, rd, rdd)
        # 1. one first-order filter for ṡ̂ and ℜ̃
        if self.s_prev is not None:
            alpha = h / (g["tau_s"] + h)
            d = (s - self.s_prev) / h
            self.s_dot = self.s_dot + alpha * (d - self.s_dot)
            self.residual = self.residual + alpha * (d + self.sigma_prev - self.residual)
        # 2. μ_N from X = [s_k, ṡ̂] and the previous weights
        hk = hidden(np.stack([s, self.s_dot], axis=1), g["centers"], g["widths"])
        mu = np.clip((self.W * hk).sum(axis=1), 0.0, g["mu_max"])
        self.mu = mu
        # 3. the correction commanded
        sigma = g["rho"] * self.residual + mu * g["eta"] * np.sign(s)
        # 4. the ideal factor and the adaptation, after u
        left = (1.0 - g["rho"]) * np.abs(self.residual)
        ideal = np.minimum((left + g["lambda"] * np.abs(s)) / g["eta"] + g["margin"], g["mu_max"])
        eps = ideal - mu
        dw = h * g["gamma"][:, None] * (eps[:, None] * hk - (g["kappa"] * np.abs(eps))[:, None] * self.W)
        self.W = np.clip(self.W + dw, 0.0, g["w_max"][:, None])
        # 5. memory
        self.s_prev, self.sigma_prev = s, sigma
        return self.m.I @ (v_eq - sigma)


LAWS = {"annsmc": Annsmc, "cnnsmc": Cnnsmc}
DEFAULTS = {"annsmc": annsmc_defaults, "cnnsmc": cnnsmc_defaults}
