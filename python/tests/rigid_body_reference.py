"""A numpy re-implementation of the rigid-body plant of docs/MODEL.md §3,
written from the spec text alone (not from the Rust code), with the rotors'
inertia: fed a run's recorded actuator commands, it must reproduce the run's
attitude, rotor speeds and tilts.
"""

from __future__ import annotations

import numpy as np

SIGMA_X = np.array([1.0, -1.0, -1.0, 1.0])  # roll lever sign
SIGMA_Y = np.array([1.0, 1.0, -1.0, -1.0])  # pitch lever sign
SPIN = np.array([1.0, -1.0, 1.0, -1.0])  # +1 counter-clockwise about the rotor axis


def euler_rates(phi: float, theta: float, w: np.ndarray) -> np.ndarray:
    """(φ̇, θ̇, ψ̇) of body rates w = (p, q, r), Z-Y-X Euler kinematics."""
    p, q, r = w
    a = q * np.sin(phi) + r * np.cos(phi)
    return np.array([p + a * np.tan(theta), q * np.cos(phi) - r * np.sin(phi), a / np.cos(theta)])


def body_rates(phi: float, theta: float, rates: np.ndarray) -> np.ndarray:
    """The inverse of :func:`euler_rates`."""
    pd, td, yd = rates
    return np.array(
        [
            pd - yd * np.sin(theta),
            td * np.cos(phi) + yd * np.sin(phi) * np.cos(theta),
            -td * np.sin(phi) + yd * np.cos(phi) * np.cos(theta),
        ]
    )


class RigidBody:
    """State [φ, θ, ψ, p, q, r, ω_1..ω_4, γ_1..γ_4]; ``aircraft`` a qtra.Aircraft."""

    def __init__(self, aircraft, inertia_scale: float = 1.0, disturbance=lambda t: np.zeros(3)) -> None:
        a = aircraft
        s = inertia_scale
        self.I = np.array([[a.ixx * s, 0.0, -a.ixz], [0.0, a.iyy * s, 0.0], [-a.ixz, 0.0, a.izz * s]])
        self.I_inv = np.linalg.inv(self.I)
        self.arm = np.array(a.arm)
        self.k_t, self.kappa = a.k_thrust, a.k_torque / a.k_thrust
        self.tau_m, self.tau_s, self.rate_max = a.motor_tau, a.servo_tau, a.tilt_rate_max
        self.j_r = a.rotor_inertia
        self.d = disturbance

    def deriv(self, t: float, x: np.ndarray, cmd: np.ndarray) -> np.ndarray:
        phi, theta = x[0], x[1]
        w = x[3:6]
        speed, tilt = x[6:10], x[10:14]
        thrust = self.k_t * speed**2
        vert, horiz = thrust * np.cos(tilt), thrust * np.sin(tilt)
        lx, ly, lz = self.arm
        tau = np.array(
            [
                np.sum(SIGMA_X * lx * vert + SPIN * self.kappa * horiz),
                np.sum(SIGMA_Y * ly * vert),
                np.sum(SIGMA_X * lz * horiz - SPIN * self.kappa * vert),
            ]
        )
        speed_dot = (cmd[:4] - speed) / self.tau_m
        tilt_dot = np.clip((cmd[4:] - tilt) / self.tau_s, -self.rate_max, self.rate_max)
        # Rotor angular momentum h_i = J_r s_i ω_i a_i, a_i = (−sin γ, 0, cos γ).
        axis = np.stack([-np.sin(tilt), np.zeros(4), np.cos(tilt)], axis=1)
        turn = np.stack([-np.cos(tilt), np.zeros(4), -np.sin(tilt)], axis=1)
        h = (self.j_r * SPIN * speed) @ axis
        h_dot = (self.j_r * SPIN * speed_dot) @ axis + (self.j_r * SPIN * speed * tilt_dot) @ turn
        w_dot = self.I_inv @ (tau - np.cross(w, self.I @ w + h) - h_dot) + self.d(t)
        return np.concatenate([euler_rates(phi, theta, w), w_dot, speed_dot, tilt_dot])

    def step(self, t: float, x: np.ndarray, cmd: np.ndarray, h: float) -> np.ndarray:
        k1 = self.deriv(t, x, cmd)
        k2 = self.deriv(t + h / 2, x + h / 2 * k1, cmd)
        k3 = self.deriv(t + h / 2, x + h / 2 * k2, cmd)
        k4 = self.deriv(t + h, x + h * k3, cmd)
        return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def replay(res, aircraft, inertia_scale: float = 1.0, disturbance=lambda t: np.zeros(3)):
    """Integrates the plant from the run's first sample with its recorded
    commands; returns (attitude (N, 6) as recorded, rotor speeds (N, 4), tilts (N, 4))."""
    body = RigidBody(aircraft, inertia_scale, disturbance)
    n, h = len(res.t), res.t[1] - res.t[0]
    s0 = res.state[0]
    x = np.concatenate([s0[0::2], body_rates(s0[0], s0[2], s0[1::2]), res.rotor_speed[0], res.tilt[0]])
    att, speed, tilt = np.empty((n, 6)), np.empty((n, 4)), np.empty((n, 4))
    for k in range(n):
        att[k, 0::2] = x[:3]
        att[k, 1::2] = euler_rates(x[0], x[1], x[3:6])
        speed[k], tilt[k] = x[6:10], x[10:14]
        cmd = np.concatenate([res.rotor_speed_cmd[k], res.tilt_cmd[k]])
        x = body.step(k * h, x, cmd, h)
    return att, speed, tilt
