"""Your own aircraft — a heavier one — through a 1 − cos gust and turbulence.

A 9.5 kg variant of the paper's aircraft (inertia +40 %, torque limits
+25 %) holds the step of Case 1 while a roll/pitch gust (1 − cos, 0.8 s,
peak 1.2 rad/s²) strikes at 2 s over Dryden-type turbulence torque
(σ = 0.15 rad/s², τ = 0.4 s, qtra.disturbance.turbulence). Every built-in
controller flies it with its shipped gains on the heavy aircraft's own
model; the script prints the worst attitude error after the gust and the
control effort, and plots roll and pitch.

    python python/examples/own_aircraft_gust.py [--out DIR] [--quick]
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import qtra

HEAVY = qtra.Aircraft(mass=9.5, ixx=6.4, iyy=4.35, izz=3.9, ixz=0.04, torque_limit=(15.0, 15.0, 5.0))


def scenario(duration: float) -> qtra.Scenario:
    gust = qtra.disturbance.gust(start=2.0, duration=0.8, amplitude=[1.2, -0.8, 0.0])
    turbulence = qtra.disturbance.turbulence(sigma=[0.15, 0.15, 0.05], tau=0.4, seed=1)
    target = np.radians([3.0, 1.0, 2.0])
    return qtra.Scenario(
        qtra.reference.step(target), disturbance=gust + turbulence, duration=duration, name="heavy_gust"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("."))
    ap.add_argument("--quick", action="store_true", help="4 s and three controllers (the test suite's size)")
    args = ap.parse_args()
    s = scenario(4.0 if args.quick else 8.0)
    controllers = ("annsmc", "smc_sat", "dipid") if args.quick else qtra.CONTROLLERS
    runs = {c: qtra.simulate(c, s, aircraft=HEAVY) for c in controllers}
    print(f"{s!r}\n")
    print("| controller | worst |e| after the gust onset (°) roll / pitch / yaw | control effort (N²·m²·s) |")
    print("|---|---|---|")
    for c, r in runs.items():
        after = r.t >= 2.0
        err = np.degrees(np.max(np.abs(r.state[after][:, 0::2] - r.reference[after][:, 0::2]), axis=0))
        effort = r.metrics["control_effort"].sum()
        print(f"| {c} | {err[0]:.3f} / {err[1]:.3f} / {err[2]:.3f} | {effort:.1f} |")

    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for c, r in runs.items():
        for ax, ch, name in ((axes[0], 0, "roll φ"), (axes[1], 2, "pitch θ")):
            ax.plot(r.t, np.degrees(r.state[:, ch]), label=c, lw=1)
            ax.set_ylabel(f"{name} (°)")
    first = next(iter(runs.values()))
    for ax, ch in ((axes[0], 0), (axes[1], 2)):
        ax.plot(first.t, np.degrees(first.reference[:, ch]), "k--", lw=0.8, label="reference")
        ax.axvspan(2.0, 2.8, color="orange", alpha=0.15)
    axes[0].legend(ncol=4, fontsize=8)
    axes[1].set_xlabel("t (s)")
    fig.suptitle("9.5 kg aircraft: 1 − cos gust (shaded) over Dryden-type turbulence")
    args.out.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out / "own_aircraft_gust.png", dpi=110)
    print(f"\nwrote {args.out / 'own_aircraft_gust.png'}")


if __name__ == "__main__":
    main()
