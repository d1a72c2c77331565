"""A learned attitude controller, end to end, with numpy only.

Augmented random search (ARS V1-t, Mania, Guy & Recht 2018: "Simple random
search provides a competitive approach to reinforcement learning") on a
linear policy a = clip(M · (obs / scale), −1, 1) over the 21 observations of
``qtra/Attitude-v0`` (docs: ``qtra.gym``), trained on the native vector env
at 1 kHz (control_dt = h = 1 ms, the rate the built-in controllers run at):
each iteration flies 2·K perturbed policies M ± δ·Δ_j side by side, one env
each, every pair on the same episode (the same seed), over a sampler of the
paper's cases (Case 1's step, inertia drawn 0.8–1.2, sensor noise drawn
0–0.01/3 rad), and steps M along the best b directions.

The policy is then flown through ``qtra.simulate`` as a Python controller on
the paper's four cases beside the shipped annsmc, and the headline metric of
each case is printed as a Markdown table (what README.md shows).

    python python/examples/train_ars.py [--iterations 500] [--seed 0] [--out DIR] [--quick]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import qtra
from qtra.gym import OBS_DIM, AttitudeVectorEnv

HEADLINE = {
    "step": ("settling_time", "settling s (worst axis)", max),
    "noise": ("rms_error_after_1s", "RMS error after 1 s, ° (worst axis)", max),
    "disturbance": ("iae", "IAE, °·s (sum)", sum),
    "tracking": ("max_tracking_error_pct", "max error % (worst axis)", max),
}
DEGREE_METRICS = {"rms_error_after_1s", "iae"}

# Typical magnitudes of the observation fields (y, r, ṙ, r̈, e, ė), so that
# one step size suits every weight.
SCALE = np.array([0.05, 0.5] * 3 + [0.05] * 3 + [0.5] * 3 + [1.0] * 3 + [0.05] * 3 + [0.5] * 3, np.float32)


def sampler() -> qtra.ScenarioSampler:
    return qtra.ScenarioSampler(
        "step",
        {"inertia_scale": qtra.draw.uniform(0.8, 1.2), "noise": qtra.draw.uniform(1e-4, 0.01 / 3)},
    )


def episode_returns(env: AttitudeVectorEnv, policies: np.ndarray, seeds: list[int], steps: int) -> np.ndarray:
    """Undiscounted return of env i flying policies[i] (3 × 21) for one episode of ``steps``."""
    obs, _ = env.reset(seed=seeds)
    total = np.zeros(len(seeds))
    alive = np.ones(len(seeds), bool)
    for _ in range(steps):
        a = np.clip(np.einsum("nij,nj->ni", policies, obs / SCALE), -1.0, 1.0).astype(np.float32)
        obs, r, term, trunc, _ = env.step(a)
        total += np.where(alive, r, 0.0)
        alive &= ~(term | trunc)
        if not alive.any():
            break
    return total


def train(iterations: int, directions: int, best: int, duration: float, seed: int) -> tuple[np.ndarray, list[float]]:
    steps = round(duration / 1e-3)
    env = AttitudeVectorEnv(
        2 * directions, scenario=sampler(), control_dt=1e-3, sim_substeps=1, duration=duration, copy=False
    )
    rng = np.random.default_rng(seed)
    m = np.zeros((3, OBS_DIM))
    alpha, delta = 0.02, 0.05
    history = []
    for it in range(iterations):
        d = rng.standard_normal((directions, 3, OBS_DIM))
        policies = np.concatenate([m + delta * d, m - delta * d])
        episode = [int(s) for s in rng.integers(0, 2**63, directions)]
        ret = episode_returns(env, policies, episode + episode, steps)
        plus, minus = ret[:directions], ret[directions:]
        top = np.argsort(-np.maximum(plus, minus))[:best]
        sigma = np.concatenate([plus[top], minus[top]]).std() + 1e-12
        m += alpha / (best * sigma) * np.einsum("k,kij->ij", plus[top] - minus[top], d[top])
        history.append(float(np.concatenate([plus, minus]).mean()))
        if it % 25 == 0 or it == iterations - 1:
            print(f"iteration {it:4d}: mean return {history[-1]:9.3f}")
    return m, history


class LinearPolicy:
    """The trained policy as a ``qtra.simulate`` controller: the observation
    of ``qtra.gym`` from (measured, reference), torque = u_max ⊙ clip(M·obs/scale)."""

    def __init__(self, m: np.ndarray, u_max: np.ndarray) -> None:
        self.m, self.u_max = m, u_max

    def update(self, t: float, y: np.ndarray, ref: np.ndarray) -> np.ndarray:
        r, rd, rdd = ref[:, 0], ref[:, 1], ref[:, 2]
        obs = np.concatenate([y, r, rd, rdd, y[0::2] - r, y[1::2] - rd]).astype(np.float32)
        return self.u_max * np.clip(self.m @ (obs / SCALE), -1.0, 1.0)


def headline(res: qtra.SimResult, case: str) -> float:
    name, _, fold = HEADLINE[case]
    v = np.asarray(res.metrics[name], float)
    if name in DEGREE_METRICS:
        v = np.degrees(v)
    return float(fold(v))


def table(m: np.ndarray, duration: float) -> str:
    # The torque limits an action of ±1 stands for (Table 1's aircraft).
    u_max = np.array(AttitudeVectorEnv(1).batch.u_max)
    rows = {"ars (linear, learned)": LinearPolicy(m, u_max), "annsmc (shipped)": "annsmc"}
    head = "| controller | " + " | ".join(f"{c}: {HEADLINE[c][1]}" for c in HEADLINE) + " |"
    lines = [head, "|---" * (len(HEADLINE) + 1) + "|"]
    for label, ctl in rows.items():
        cells = []
        for case in HEADLINE:
            res = qtra.simulate(ctl, case, duration=duration)
            v = headline(res, case)
            # NaN: never settled (step), or a window the run does not reach.
            cells.append(("not settled" if case == "step" else "n/a") if np.isnan(v) else f"{v:.3g}")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--iterations", type=int, default=500)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=None, help="also save the policy M there (ars_policy.npy)")
    p.add_argument("--quick", action="store_true", help="a few iterations on short episodes (the test)")
    a = p.parse_args()
    iterations, directions, best, duration = (a.iterations, 16, 8, 2.0) if not a.quick else (3, 4, 2, 0.2)
    start = time.perf_counter()
    m, _ = train(iterations, directions, best, duration, a.seed)
    print(f"trained in {time.perf_counter() - start:.1f} s ({iterations} iterations, {2 * directions} envs)\n")
    if a.out is not None:
        a.out.mkdir(parents=True, exist_ok=True)
        np.save(a.out / "ars_policy.npy", m)
    print(table(m, 1.0 if a.quick else 10.0))


if __name__ == "__main__":
    main()
