"""A chirp reference given as samples, as a logged or designed signal would come.

A 0.1 → 1 Hz sweep of 2° roll, 1.5° pitch and 1° yaw is sampled at 100 Hz
(numpy, no qtra shape) and handed to qtra.Scenario as (t, r): qtra fits a
not-a-knot cubic spline and gives the loop r, ṙ, r̈ at every 1 kHz step.
The script checks the spline against the analytic chirp (qtra.reference.chirp),
flies the controllers on the sampled reference, prints the tracking-error
table and plots roll.

    python python/examples/chirp_from_samples.py [--out DIR] [--quick]
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import qtra

AMPLITUDE = np.radians([2.0, 1.5, 1.0])  # within the torque limits up to F1
F0, F1 = 0.1, 1.0


def samples(duration: float, rate: float = 100.0) -> tuple[np.ndarray, np.ndarray]:
    """The sweep sampled at ``rate`` Hz over [0, duration] (plain numpy)."""
    t = np.arange(0.0, duration + 0.5 / rate, 1.0 / rate)
    phase = 2 * np.pi * (F0 * t + (F1 - F0) * t * t / (2 * duration))
    return t, AMPLITUDE * np.sin(phase)[:, None]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("."))
    ap.add_argument("--quick", action="store_true", help="a 4 s sweep and three controllers")
    args = ap.parse_args()
    duration = 4.0 if args.quick else 10.0
    t, r = samples(duration)
    sampled = qtra.Scenario((t, r), duration=duration, name="chirp_samples")
    analytic = qtra.Scenario(qtra.reference.chirp(AMPLITUDE, F0, F1, sweep=duration), duration=duration)

    # The spline against the analytic chirp, on the loop's grid.
    a = qtra.simulate("smc_sat", analytic)
    s = qtra.simulate("smc_sat", sampled)
    dr = np.max(np.abs(s.reference[:, 0::2] - a.reference[:, 0::2]), axis=0)
    drd = np.max(np.abs(s.reference[:, 1::2] - a.reference[:, 1::2]), axis=0)
    print(
        f"spline vs analytic chirp: max |Δr| = {np.degrees(dr.max()):.2e}°, max |Δṙ| = {np.degrees(drd.max()):.2e}°/s"
    )

    controllers = ("annsmc", "smc_sat", "dipid") if args.quick else qtra.CONTROLLERS
    runs = {c: qtra.simulate(c, sampled) for c in controllers}
    print("\n| controller | RMS error after 1 s (°) roll / pitch / yaw | max tracking error (% of max |r|) |")
    print("|---|---|---|")
    for c, res in runs.items():
        rms = np.degrees(res.metrics["rms_error_after_1s"])
        pct = res.metrics["max_tracking_error_pct"]
        print(f"| {c} | {rms[0]:.2e} / {rms[1]:.2e} / {rms[2]:.2e} | {pct[0]:.3f} / {pct[1]:.3f} / {pct[2]:.3f} |")

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    top.plot(t, np.degrees(r[:, 0]), "k.", ms=2, label="samples (100 Hz)")
    for c, res in runs.items():
        top.plot(res.t, np.degrees(res.state[:, 0]), lw=1, label=c)
        bottom.plot(res.t, np.degrees(res.state[:, 0] - res.reference[:, 0]), lw=1, label=c)
    top.set_ylabel("roll φ (°)")
    bottom.set_ylabel("roll error (°)")
    bottom.set_xlabel("t (s)")
    top.legend(ncol=4, fontsize=8)
    fig.suptitle(f"A {F0}–{F1} Hz chirp given as samples")
    args.out.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out / "chirp_from_samples.png", dpi=110)
    print(f"\nwrote {args.out / 'chirp_from_samples.png'}")


if __name__ == "__main__":
    main()
