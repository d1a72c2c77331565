"""Quickstart: one closed-loop simulation and one plot.

The paper's controller (annsmc) on Case 4, the hybrid tracking signal, with
the shipped parameters; prints the metrics and saves roll/pitch/yaw against
the reference.

    python python/examples/quickstart.py [--out DIR] [--quick]
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import qtra


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("results/examples"))
    ap.add_argument("--quick", action="store_true", help="a 2 s run instead of 10 s")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    controller = "annsmc" if "annsmc" in qtra.CONTROLLERS else "smc_sat"
    res = qtra.simulate(controller, "tracking", duration=2.0 if args.quick else 10.0)
    print(res)
    for name in ("rms_error_after_1s", "max_tracking_error_pct", "chattering"):
        roll, pitch, yaw = res.metrics[name]
        print(f"  {name:24s} roll {roll:.4g}  pitch {pitch:.4g}  yaw {yaw:.4g}")

    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 6), layout="constrained")
    for ch, (ax, label) in enumerate(zip(axes, ("roll φ", "pitch θ", "yaw ψ"), strict=True)):
        ax.plot(res.t, np.degrees(res.reference[:, 2 * ch]), "k--", lw=1, label="reference")
        ax.plot(res.t, np.degrees(res.state[:, 2 * ch]), lw=1.3, label=controller)
        ax.set_ylabel(f"{label} (deg)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="lower right")
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"{controller} on Case 4 (hybrid tracking)")
    path = args.out / "quickstart.png"
    fig.savefig(path, dpi=100)
    print(f"saved {path}")


if __name__ == "__main__":
    main()
