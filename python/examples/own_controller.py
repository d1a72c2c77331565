"""Your own controller, written in Python, flown by the Rust loop against annsmc.

A feedback-linearising PD law u = J (r̈ − f(y) − k_p e − k_d ė), with J the
nominal inertia tensor and f(y) the coupling term of eq (12), written in
plain numpy from docs/MODEL.md §2, flies the paper's four cases beside the
shipped ANNSMC; the script prints the headline metric of each case and draws
Case 3 (the disturbance) for both.

    python python/examples/own_controller.py [--out DIR] [--quick]

Every built-in measure applies to it unchanged: the torque clamp, the
metrics, the rigid body (`plant="rigid_body"`), MCAP logs (`log=`). A Python
call costs well under a microsecond a step on top of the loop; a law
compiled into Rust (docs/ADDING_A_CONTROLLER.md) is the fast path.
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import qtra

# Table 1 (docs/MODEL.md §1): the controller's nominal model.
IXX, IYY, IZZ, IXZ = 4.568, 3.109, 2.796, 0.028
J = np.array([[IXX, 0.0, -IXZ], [0.0, IYY, 0.0], [-IXZ, 0.0, IZZ]])
J_INV = np.linalg.inv(J)

HEADLINE = {
    "step": ("settling_time", "s"),
    "noise": ("rms_error_after_1s", "rad"),
    "disturbance": ("iae", "rad·s"),
    "tracking": ("max_tracking_error_pct", "%"),
}


class FeedbackLinearisingPd:
    """u = J (r̈ − f(y) − k_p⊙e − k_d⊙ė): PD on the error after cancelling the
    body's gyroscopic coupling (f(y) = J⁻¹(−ω × Jω), ω the Euler rates)."""

    def __init__(self, wn: float = 6.0, zeta: float = 1.0) -> None:
        self.kp = np.full(3, wn * wn)
        self.kd = np.full(3, 2.0 * zeta * wn)

    def reset(self) -> None:
        pass  # memoryless

    def update(self, t: float, measured: np.ndarray, reference: np.ndarray) -> np.ndarray:
        angles, rates = measured[0::2], measured[1::2]
        r, rd, rdd = reference[:, 0], reference[:, 1], reference[:, 2]
        f = J_INV @ (-np.cross(rates, J @ rates))
        return J @ (rdd - f - self.kp * (angles - r) - self.kd * (rates - rd))


def worst(values: np.ndarray) -> float:
    return float("nan") if np.isnan(values).any() else float(np.max(values))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("results/examples"))
    ap.add_argument("--quick", action="store_true", help="3 s runs instead of 10 s")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    duration = 3.0 if args.quick else 10.0

    print(f"{'case':12s} {'metric (worst channel)':28s} {'annsmc':>10s} {'own PD':>10s}")
    runs = {}
    for scenario, (metric, unit) in HEADLINE.items():
        mine = qtra.simulate(FeedbackLinearisingPd(), scenario, duration=duration)
        annsmc = qtra.simulate("annsmc", scenario, duration=duration)
        runs[scenario] = (annsmc, mine)
        a, b = worst(annsmc.metrics[metric]), worst(mine.metrics[metric])
        print(f"{scenario:12s} {metric + ' (' + unit + ')':28s} {a:10.4g} {b:10.4g}")

    annsmc, mine = runs["disturbance"]
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 6), layout="constrained")
    for ch, (ax, label) in enumerate(zip(axes, ("roll φ", "pitch θ", "yaw ψ"), strict=True)):
        ax.plot(annsmc.t, np.degrees(annsmc.reference[:, 2 * ch]), "k--", lw=1, label="reference")
        ax.plot(annsmc.t, np.degrees(annsmc.state[:, 2 * ch]), lw=1.2, label="annsmc")
        ax.plot(mine.t, np.degrees(mine.state[:, 2 * ch]), lw=1.2, label="your PD (Python)")
        ax.set_ylabel(f"{label} (deg)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="lower right")
    axes[-1].set_xlabel("t (s)")
    fig.suptitle("Case 3: sinusoidal + step disturbance, 10 % inertia mismatch")
    path = args.out / "own_controller.png"
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
