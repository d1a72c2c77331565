"""Tuning ANNSMC with M-CBDCS and plotting its convergence.

Section 3.2.1 of the paper: the RBF networks' centres, widths and weights
(and c, η) of ANNSMC searched by M-CBDCS (docs/MODEL.md §8) on the closed-loop
cost of qtra_tune (ITAE with chattering and saturation penalties), then the
supervised eq (28) fit of the networks alone. Plots the best fitness per
iteration of both and compares the tuned controller with the shipped one on
Case 3.

    python python/examples/tune_annsmc.py [--particles 40] [--iterations 60] [--out DIR] [--quick]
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
    ap.add_argument("--particles", type=int, default=40)
    ap.add_argument("--communities", type=int, default=4)
    ap.add_argument("--iterations", type=int, default=60)
    ap.add_argument("--scenarios", nargs="+", default=["step", "disturbance"], choices=qtra.SCENARIOS)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("results/examples"))
    ap.add_argument("--quick", action="store_true", help="6 particles, 3 iterations")
    args = ap.parse_args()
    if args.quick:
        args.particles, args.communities, args.iterations = 6, 2, 3
    args.out.mkdir(parents=True, exist_ok=True)
    kw = dict(particles=args.particles, communities=args.communities, iterations=args.iterations, seed=args.seed)

    closed = qtra.tune("annsmc", tuple(args.scenarios), progress=not args.quick, **kw)
    print(f"\n{closed}\n  {closed.evaluations} closed-loop evaluations in {closed.elapsed:.1f} s")
    eq28 = qtra.tune("annsmc", tuple(args.scenarios), fitness="eq28", **kw)
    print(f"{eq28}\n  eq (28): {eq28.default_fitness:.4g} (shipped networks) -> {eq28.best_fitness:.4g}")

    shipped = qtra.simulate("annsmc", "disturbance")
    tuned = qtra.simulate("annsmc", "disturbance", gains=closed.gains)
    for name, r in (("shipped", shipped), ("tuned", tuned)):
        print(f"  {name:8s} on disturbance: IAE {np.degrees(r.metrics['iae']).sum():.4f} deg·s, "
              f"chattering {r.metrics['chattering'].sum():.1f} N·m/s")

    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(15, 4.2), layout="constrained")
    a1.plot(np.arange(len(closed.history)), closed.history, "o-", ms=3, color="#d62728")
    a1.axhline(closed.default_fitness, color="k", ls="--", lw=1, label="core default gains")
    a1.set_xlabel("iteration")
    a1.set_ylabel("best closed-loop cost J")
    a1.set_yscale("log")
    a1.set_title(f"M-CBDCS on the closed loop ({', '.join(args.scenarios)})")
    a1.legend()
    a2.plot(np.arange(len(eq28.history)), eq28.history, "o-", ms=3, color="#1f77b4")
    a2.axhline(eq28.default_fitness, color="k", ls="--", lw=1, label="shipped networks")
    a2.set_xlabel("iteration")
    a2.set_ylabel("best eq (28) fitness")
    a2.set_yscale("log")
    a2.set_title("M-CBDCS on eq (28), networks only")
    a2.legend()
    for name, r, style in (("shipped", shipped, "-"), ("tuned", tuned, "--")):
        a3.plot(r.t, np.degrees(r.state[:, 0] - r.reference[:, 0]), style, lw=1, label=f"{name} roll error")
    a3.set_xlabel("t (s)")
    a3.set_ylabel("roll error (deg)")
    a3.set_title("Case 3: shipped vs freshly tuned")
    a3.legend()
    path = args.out / "tune_annsmc.png"
    fig.savefig(path, dpi=90)
    print(f"saved {path}")


if __name__ == "__main__":
    main()
