"""A Monte-Carlo robustness study, run inside Rust in parallel.

Every controller flies Case 2 (the step seen through sensor noise) on a
plant whose inertia diagonal is off by a uniform factor in [0.8, 1.2] (±20 %,
the controller keeps the nominal model), each run with its own noise seed.
``qtra.simulate_many`` runs the batch on rayon with the GIL released and
keeps only metrics, so hundreds of 10 s runs take seconds.

Success: every channel within 0.5° of the reference for all t ≥ 3 s
(true attitude). Prints the success rate per controller and saves the
distributions of the worst late error and of the IAE.

    python python/examples/monte_carlo.py [--runs 500] [--scenario noise] [--out DIR] [--quick]
"""

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import qtra
from matplotlib.ticker import NullFormatter
from qtra.plot import COLORS

TOLERANCE_DEG = 0.5
AFTER_S = 3.0


def study(scenario: str, runs: int, duration: float, spread: float, seed: int) -> dict:
    """Every controller on ``scenario``, ``runs`` times; per-run worst late
    error (deg), IAE (deg·s) and the success rate."""
    rng = np.random.default_rng(seed)
    scale = rng.uniform(1 - spread, 1 + spread, runs)
    seeds = rng.integers(0, 2**63, runs, dtype=np.uint64)
    out = {"scale": scale, "late": {}, "iae": {}, "rate": {}}
    for c in qtra.CONTROLLERS:
        b = qtra.simulate_many(c, scenario, duration=duration, seeds=seeds, inertia_scale=scale, after=AFTER_S)
        worst = np.degrees(b.max_error_after).max(axis=1)  # worst channel of each run
        out["late"][c] = worst
        out["iae"][c] = np.degrees(b.metrics["iae"]).sum(axis=1)
        out["rate"][c] = float(np.mean(worst < TOLERANCE_DEG))  # NaN (diverged) counts as failure
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=500, help="runs per controller and scenario (default 500)")
    ap.add_argument("--scenario", nargs="+", default=["noise", "disturbance"], choices=qtra.SCENARIOS)
    ap.add_argument("--spread", type=float, default=0.2, help="inertia uncertainty, ± fraction (default 0.2)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("results/examples"))
    ap.add_argument("--quick", action="store_true", help="20 runs of 4 s")
    args = ap.parse_args()
    runs, duration = (20, 4.0) if args.quick else (args.runs, 10.0)
    args.out.mkdir(parents=True, exist_ok=True)

    results = {}
    for sc in args.scenario:
        t0 = time.perf_counter()
        results[sc] = r = study(sc, runs, duration, args.spread, args.seed)
        elapsed = time.perf_counter() - t0
        n = runs * len(qtra.CONTROLLERS)
        print(f"{sc}: {n} runs of {duration:g} s, inertia ±{args.spread:.0%}, in {elapsed:.2f} s "
              f"({elapsed / n * 1e3:.2f} ms per run, all cores)")
        print(f"  success = every channel within {TOLERANCE_DEG}° of the reference for t ≥ {AFTER_S:g} s")
        for c in qtra.CONTROLLERS:
            e = r["late"][c]
            print(f"  {c:8s} success {r['rate'][c]:6.1%}   worst late error: median {np.median(e):.4f}°, "
                  f"95th pct {np.percentile(e, 95):.4f}°, max {np.max(e):.4f}°")

    rows = len(results)
    fig, axes = plt.subplots(rows, 3, figsize=(16, 4.6 * rows), layout="constrained", squeeze=False)
    for (sc, r), (a1, a2, a3) in zip(results.items(), axes, strict=True):
        allv = np.concatenate(list(r["late"].values()))
        allv = allv[np.isfinite(allv) & (allv > 0)]
        lo = max(float(allv.min()) * 0.8, 1e-6) if len(allv) else 1e-3
        hi = max(float(allv.max()) * 1.2, TOLERANCE_DEG * 1.5) if len(allv) else 1.0
        bins = np.geomspace(lo, hi, 50)
        for c in qtra.CONTROLLERS:
            a1.hist(np.clip(r["late"][c], lo, hi), bins=bins, histtype="step", lw=1.5, color=COLORS.get(c),
                    label=f"{c} ({r['rate'][c]:.0%})")
        a1.axvline(TOLERANCE_DEG, color="k", ls="--", lw=1)
        a1.text(TOLERANCE_DEG, a1.get_ylim()[1] * 0.95, f" {TOLERANCE_DEG}°", va="top", fontsize=8)
        a1.set_xscale("log")
        a1.xaxis.set_minor_formatter(NullFormatter())
        a1.set_xlabel(f"worst |attitude − reference| for t ≥ {AFTER_S:g} s (deg)")
        a1.set_ylabel("runs")
        a1.legend(fontsize=8, title="success rate", title_fontsize=8)
        a1.set_title(f"{sc}: late error distribution")
        a2.boxplot([r["iae"][c] for c in qtra.CONTROLLERS], tick_labels=list(qtra.CONTROLLERS), showfliers=False)
        a2.set_ylabel("IAE, roll+pitch+yaw (deg·s)")
        a2.set_yscale("log")
        a2.set_title(f"{sc}: IAE")
        for c in qtra.CONTROLLERS:
            a3.scatter(r["scale"], r["late"][c], s=5, color=COLORS.get(c), label=c, alpha=0.6)
        a3.axhline(TOLERANCE_DEG, color="k", ls="--", lw=1)
        a3.set_xlabel("plant inertia scale (× the scenario's own)")
        a3.set_ylabel("worst late error (deg)")
        a3.set_yscale("log")
        a3.set_title(f"{sc}: error against inertia mismatch")
    fig.suptitle(f"Monte Carlo: {runs} runs per controller and scenario, inertia ±{args.spread:.0%}, "
                 f"noise seeds drawn per run", fontsize=11)
    path = args.out / "monte_carlo.png"
    fig.savefig(path, dpi=90)
    print(f"saved {path}")


if __name__ == "__main__":
    main()
