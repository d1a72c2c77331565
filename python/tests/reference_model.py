"""A straightforward numpy re-implementation of docs/MODEL.md §2, §4, §5 and §6,
written from the spec text alone (not from the Rust code), for checking the
Rust closed loop sample by sample.

Only what the checks need: the nominal plant, the step / disturbance /
tracking references, and the smc_sat and dipid laws.
"""

from __future__ import annotations

import numpy as np

DEG = np.pi / 180.0
IXX, IYY, IZZ, IXZ = 4.568, 3.109, 2.796, 0.028  # Table 1, kg m^2
U_MAX = np.array([12.0, 12.0, 4.0])  # docs/MODEL.md §1, N m


def inertia(scale: float = 1.0) -> np.ndarray:
    """The aircraft-convention tensor, diagonal scaled (Case 3 perturbation)."""
    return np.array([[IXX * scale, 0.0, -IXZ], [0.0, IYY * scale, 0.0], [-IXZ, 0.0, IZZ * scale]])


class Model:
    """ẍ_rates = f(ω) + Γ u + ℜ,  f(ω) = −I⁻¹(ω × Iω),  Γ = I⁻¹ (docs/MODEL.md §2)."""

    def __init__(self, scale: float = 1.0) -> None:
        self.I = inertia(scale)
        self.Gamma = np.linalg.inv(self.I)

    def f(self, w: np.ndarray) -> np.ndarray:
        return -self.Gamma @ np.cross(w, self.I @ w)


def reference(scenario: str, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """r, ṙ, r̈ (rad) of docs/MODEL.md §6."""
    a = np.array([3.0, 1.0, 2.0]) * DEG
    if scenario != "tracking":
        return a, np.zeros(3), np.zeros(3)
    b = np.array([1.0, 0.5, 1.0]) * DEG
    c = np.array([0.3, 0.2, 0.3]) * DEG
    w1, w2, tau = 1.0, 4.0, 0.5
    ex = np.exp(-t / tau)
    r = a * (1 - ex) + b * np.sin(w1 * t) + c * np.sin(w2 * t)
    rd = a * ex / tau + b * w1 * np.cos(w1 * t) + c * w2 * np.cos(w2 * t)
    rdd = -a * ex / tau**2 - b * w1**2 * np.sin(w1 * t) - c * w2**2 * np.sin(w2 * t)
    return r, rd, rdd


def disturbance(scenario: str, t: float) -> np.ndarray:
    """Ψ(t) = a sin(πt) + b·1(t ≥ 5 s), rad/s², Case 3 only."""
    if scenario != "disturbance":
        return np.zeros(3)
    a = np.array([0.5, 0.5, 0.3])
    b = np.array([0.3, 0.3, 0.2])
    return a * np.sin(np.pi * t) + (b if t >= 5.0 else 0.0)


class SmcSat:
    """u = Γ⁻¹(−c⊙ė + r̈ − f(y) − η⊙sat(s/φ)), s = c⊙e + ė (docs/MODEL.md §5)."""

    def __init__(self, gains: dict) -> None:
        self.c, self.eta, self.phi = (np.asarray(gains[k], float) for k in ("c", "eta", "phi"))
        self.m = Model()

    def __call__(self, y, r, rd, rdd, h):
        e, ed = y[0::2] - r, y[1::2] - rd
        s = self.c * e + ed
        v = -self.c * ed + rdd - self.m.f(y[1::2]) - self.eta * np.clip(s / self.phi, -1, 1)
        return self.m.I @ v


class Dipid:
    """I ← clamp(I + e h, ±I_max); u = Γ⁻¹(r̈ − f(y) − kp e − ki I − kd ė).

    ``conditional_integration``: the core's extra anti-windup on plants with
    actuators (crates/qtra-core/src/controller/dipid.rs; the nominal loop,
    which is what docs/MODEL.md §5 defines, never uses it): on a channel whose
    command fell short upward at the previous step, I is not let fall;
    downward, not let rise. Off by default.
    """

    def __init__(self, gains: dict, conditional_integration: bool = False) -> None:
        self.kp, self.ki, self.kd, self.imax = (np.asarray(gains[k], float) for k in ("kp", "ki", "kd", "i_max"))
        self.m = Model()
        self.integral = np.zeros(3)
        self.conditional = conditional_integration
        self.upper = self.lower = np.zeros(3, bool)

    def saturation(self, raw: np.ndarray, u: np.ndarray) -> None:
        self.upper, self.lower = raw > u, raw < u

    def __call__(self, y, r, rd, rdd, h):
        e, ed = y[0::2] - r, y[1::2] - rd
        di = e * h
        if self.conditional:
            di = np.where((self.upper & (di < 0)) | (self.lower & (di > 0)), 0.0, di)
        self.integral = np.clip(self.integral + di, -self.imax, self.imax)
        v = rdd - self.m.f(y[1::2]) - self.kp * e - self.ki * self.integral - self.kd * ed
        return self.m.I @ v


def rk4(deriv, t: float, x: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
    """One classical RK4 step with u held, the stages at t, t + h/2, t + h/2, t + h (docs/MODEL.md §4)."""
    k1 = deriv(t, x, u)
    k2 = deriv(t + h / 2, x + h / 2 * k1, u)
    k3 = deriv(t + h / 2, x + h / 2 * k2, u)
    k4 = deriv(t + h, x + h * k3, u)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def closed_loop(controller, scenario: str, dt: float, duration: float, noise: np.ndarray | None = None):
    """docs/MODEL.md §4: y = x + n; r; u = clamp(ctrl); record; x ← RK4(x, u, t, h).

    ``noise`` (N, 6), if given, is the n_k to add (taken from a Rust run,
    whose generator this file does not re-implement). Returns state (N, 6)
    and control (N, 3).
    """
    plant = Model(1.1 if scenario == "disturbance" else 1.0)
    n = round(duration / dt)
    x = np.zeros(6)
    states, controls = np.empty((n, 6)), np.empty((n, 3))

    def deriv(t, x, u):
        acc = plant.f(x[1::2]) + plant.Gamma @ u + disturbance(scenario, t)
        return np.array([x[1], acc[0], x[3], acc[1], x[5], acc[2]])

    for k in range(n):
        t = k * dt
        y = x + (noise[k] if noise is not None else 0.0)
        r, rd, rdd = reference(scenario, t)
        raw = controller(y, r, rd, rdd, dt)
        u = np.clip(raw, -U_MAX, U_MAX)
        states[k], controls[k] = x, u
        if hasattr(controller, "saturation"):
            controller.saturation(raw, u)
        x = rk4(deriv, t, x, u, dt)
    return states, controls


# --- Your own aircraft, reference and disturbance (docs/MODEL.md §4, §6) ---


def tensor(ixx: float, iyy: float, izz: float, ixz: float, scale: float = 1.0) -> np.ndarray:
    """An aircraft-convention inertia tensor, its diagonal scaled."""
    return np.array([[ixx * scale, 0.0, -ixz], [0.0, iyy * scale, 0.0], [-ixz, 0.0, izz * scale]])


def chirp(amplitude, f0: float, f1: float, sweep: float, offset, t: float):
    """docs/MODEL.md §6 chirp: r = offset + A sin φ, φ = 2π(f0 t + (f1 − f0) t²/(2T)), f1 after T."""
    amplitude, offset = np.asarray(amplitude, float), np.asarray(offset, float)
    k = (f1 - f0) / sweep
    if t <= sweep:
        phi, dphi, ddphi = 2 * np.pi * (f0 * t + k * t * t / 2), 2 * np.pi * (f0 + k * t), 2 * np.pi * k
    else:
        phi = 2 * np.pi * (f0 * sweep + k * sweep * sweep / 2 + f1 * (t - sweep))
        dphi, ddphi = 2 * np.pi * f1, 0.0
    return (
        offset + amplitude * np.sin(phi),
        amplitude * np.cos(phi) * dphi,
        amplitude * (np.cos(phi) * ddphi - np.sin(phi) * dphi**2),
    )


def gust(start: float, duration: float, amplitude, t: float) -> np.ndarray:
    """docs/MODEL.md §6 1 − cos gust."""
    if start <= t <= start + duration:
        return np.asarray(amplitude, float) * 0.5 * (1 - np.cos(2 * np.pi * (t - start) / duration))
    return np.zeros(3)


def closed_loop_world(controller, inertia: np.ndarray, u_max, reference, disturbance, dt: float, duration: float):
    """docs/MODEL.md §4 with any aircraft (the plant's tensor ``inertia``,
    torque limits ``u_max``), ``reference(t) -> (r, ṙ, r̈)`` and
    ``disturbance(t) -> ℜ``; ``controller(t, y, R)`` with R the (3, 3)
    rows-per-channel array [r, ṙ, r̈] a Python controller receives. Returns
    the states (N, 6) and the torques (N, 3)."""
    gamma = np.linalg.inv(inertia)
    u_max = np.asarray(u_max, float)
    n = round(duration / dt)
    x = np.zeros(6)
    states, controls = np.empty((n, 6)), np.empty((n, 3))

    def deriv(t, x, u):
        w = x[1::2]
        acc = -gamma @ np.cross(w, inertia @ w) + gamma @ u + disturbance(t)
        return np.array([x[1], acc[0], x[3], acc[1], x[5], acc[2]])

    for k in range(n):
        t = k * dt
        r, rd, rdd = reference(t)
        u = np.clip(np.asarray(controller(t, x.copy(), np.stack([r, rd, rdd], axis=1)), float), -u_max, u_max)
        states[k], controls[k] = x, u
        x = rk4(deriv, t, x, u, dt)
    return states, controls
