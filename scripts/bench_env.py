"""Env-steps per second of qtra's native vector env (issue 17), against

- a numpy batch of the bare nominal model (docs/MODEL.md §2: RK4 of
  ẍ = f(ω) + Γu, no controller, no reference, no reward) stepping the same N,
  one RK4 step per env-step (h = 1 ms), vectorised over the N envs (the
  issue's baseline: ``np.cross`` and matrix products on (N, 3) arrays);
- the same model hand-tuned in numpy: structure of arrays (6, N), the
  inertia's five non-zeros written out, no ``np.cross``;
- gymnasium's SyncVectorEnv of N single ``qtra/Attitude-v0`` envs.

The native env is measured at sim_substeps = 1 (one RK4 step per env-step,
control_dt = h = 1 ms: the numpy batch's work, plus observation, reward and
termination) and at the defaults (control_dt = 10 ms, 10 substeps).

    python scripts/bench_env.py [--n 1024] [--seconds 3]

Prints a markdown table with the date and the load average.
"""

from __future__ import annotations

import argparse
import datetime
import os
import time

import gymnasium
import numpy as np
import qtra  # noqa: F401  (registers qtra/Attitude-v0)
from qtra.gym import AttitudeEnv, AttitudeVectorEnv

IXX, IYY, IZZ, IXZ = 4.568, 3.109, 2.796, 0.028  # Table 1, kg m^2


def numpy_batch(n: int, seconds: float) -> float:
    inertia = np.array([[IXX, 0.0, -IXZ], [0.0, IYY, 0.0], [-IXZ, 0.0, IZZ]])
    gamma = np.linalg.inv(inertia)
    h = 1e-3
    x = np.zeros((n, 6))
    u = np.random.default_rng(0).uniform(-1, 1, (n, 3)) * np.array([12.0, 12.0, 4.0])
    gu = u @ gamma.T

    def deriv(x: np.ndarray) -> np.ndarray:
        w = x[:, 1::2]
        acc = -np.cross(w, w @ inertia.T) @ gamma.T + gu
        d = np.empty_like(x)
        d[:, 0::2] = w
        d[:, 1::2] = acc
        return d

    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(100):
            k1 = deriv(x)
            k2 = deriv(x + 0.5 * h * k1)
            k3 = deriv(x + 0.5 * h * k2)
            k4 = deriv(x + h * k3)
            x = x + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        steps += 100
    assert np.all(np.isfinite(x))
    return steps * n / (time.perf_counter() - start)


def numpy_tuned(n: int, seconds: float) -> float:
    inertia = np.array([[IXX, 0.0, -IXZ], [0.0, IYY, 0.0], [-IXZ, 0.0, IZZ]])
    g = np.linalg.inv(inertia)
    h = 1e-3
    x = np.zeros((6, n))
    u = np.random.default_rng(0).uniform(-1, 1, (n, 3)) * np.array([12.0, 12.0, 4.0])
    gu = (u @ g.T).T.copy()

    def deriv(x: np.ndarray, out: np.ndarray) -> np.ndarray:
        p, q, r = x[1], x[3], x[5]
        a, b, c = IXX * p - IXZ * r, IYY * q, IZZ * r - IXZ * p  # I·ω
        cx, cy, cz = q * c - r * b, r * a - p * c, p * b - q * a  # ω × Iω
        out[0], out[2], out[4] = p, q, r
        out[1] = gu[0] - (g[0, 0] * cx + g[0, 2] * cz)
        out[3] = gu[1] - g[1, 1] * cy
        out[5] = gu[2] - (g[2, 0] * cx + g[2, 2] * cz)
        return out

    k1, k2, k3, k4 = (np.empty((6, n)) for _ in range(4))
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(100):
            deriv(x, k1)
            deriv(x + 0.5 * h * k1, k2)
            deriv(x + 0.5 * h * k2, k3)
            deriv(x + h * k3, k4)
            x += (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        steps += 100
    assert np.all(np.isfinite(x))
    return steps * n / (time.perf_counter() - start)


def run(env: gymnasium.vector.VectorEnv, n: int, seconds: float, chunk: int) -> float:
    actions = np.random.default_rng(0).uniform(-0.1, 0.1, (n, 3)).astype(np.float32)
    env.reset(seed=0)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(chunk):
            env.step(actions)
        steps += chunk
    return steps * n / (time.perf_counter() - start)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--n", type=int, default=1024)
    p.add_argument("--seconds", type=float, default=3.0)
    a = p.parse_args()
    n = a.n
    rows = []
    base = numpy_batch(n, a.seconds)
    rows.append(("numpy batch, bare nominal model (RK4 only, h = 1 ms)", base))
    tuned = numpy_tuned(n, a.seconds)
    rows.append(("numpy batch, the same hand-tuned (structure of arrays)", tuned))
    fast = AttitudeVectorEnv(n, control_dt=1e-3, sim_substeps=1, duration=10.0, copy=False)
    rows.append(("qtra native vector env, control_dt = h = 1 ms, 1 substep", run(fast, n, a.seconds, 100)))
    default = AttitudeVectorEnv(n, copy=False)
    rows.append(("qtra native vector env, defaults (10 ms, 10 substeps)", run(default, n, a.seconds, 20)))
    one = AttitudeVectorEnv(n, control_dt=1e-3, sim_substeps=1, duration=10.0, copy=False, threads=1)
    rows.append(("qtra native vector env, 1 ms, 1 substep, threads = 1", run(one, n, a.seconds, 100)))
    scalar = AttitudeVectorEnv(n, control_dt=1e-3, sim_substeps=1, duration=10.0, copy=False, engine="scalar")
    rows.append(("qtra native vector env, 1 ms, 1 substep, engine = scalar", run(scalar, n, a.seconds, 100)))
    sync = gymnasium.vector.SyncVectorEnv(
        [lambda: AttitudeEnv(control_dt=1e-3, sim_substeps=1, duration=10.0) for _ in range(n)]
    )
    rows.append(("SyncVectorEnv of single envs, 1 ms, 1 substep", run(sync, n, a.seconds, 1)))
    now = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    print(f"N = {n}, {now}, load average {os.getloadavg()[0]:.1f} (1 min) on {os.cpu_count()} cores\n")
    print("| what | env-steps/s | × numpy batch | × hand-tuned numpy |")
    print("|---|---:|---:|---:|")
    for name, v in rows:
        print(f"| {name} | {v:,.0f} | {v / base:.3g} | {v / tuned:.3g} |")


if __name__ == "__main__":
    main()
