#!/usr/bin/env python3
"""Plot of the Monte-Carlo robustness study (issue 9).

    cargo run --release --example monte_carlo -- 1000 docs
    python3 scripts/monte_carlo_plot.py docs/monte_carlo_runs.csv docs/monte_carlo.png "shipped gains"

Left: per controller and plant, the distribution of the worst-channel
attitude error over t >= 3 s (degrees, log scale) with the 0.5 deg success
bound. Right: the success rate.
"""

import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

BOUND_DEG = 0.5


def main(src: str, dst: str, gains: str = "shipped gains") -> None:
    err = defaultdict(list)
    ok = defaultdict(list)
    order = []
    with open(src, newline="") as f:
        for row in csv.DictReader(f):
            key = (row["plant"], row["controller"])
            if key not in err:
                order.append(key)
            e = [float(row[f"max_err_{c}_rad"]) for c in ("roll", "pitch", "yaw")]
            worst = np.degrees(max(e)) if all(np.isfinite(e)) else np.inf
            err[key].append(worst)
            ok[key].append(row["success"] == "1")
    plants = sorted({p for p, _ in order}, key=lambda p: (p != "nominal", p))
    controllers = [c for p, c in order if p == plants[0]]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 4.8), gridspec_kw={"width_ratios": [3, 1.3]})
    width = 0.38
    colors = {"nominal": "tab:blue", "rigid_body": "tab:orange"}
    for j, plant in enumerate(plants):
        pos = np.arange(len(controllers)) + (j - 0.5) * width
        data = [np.clip(err[(plant, c)], 1e-4, 1e3) for c in controllers]
        bp = ax.boxplot(data, positions=pos, widths=width * 0.9, whis=(5, 95), showfliers=True,
                        patch_artist=True, flierprops={"markersize": 2})
        for patch in bp["boxes"]:
            patch.set_facecolor(colors.get(plant, "gray"))
            patch.set_alpha(0.6)
        rate = [100.0 * np.mean(ok[(plant, c)]) for c in controllers]
        bx.barh(np.arange(len(controllers)) + (j - 0.5) * width, rate, height=width, color=colors.get(plant, "gray"),
                alpha=0.8, label=plant)
    n = len(next(iter(err.values())))
    ax.axhline(BOUND_DEG, color="red", ls="--", lw=1, label="0.5° bound")
    ax.set_yscale("log")
    ax.set_xticks(np.arange(len(controllers)), controllers)
    ax.set_ylabel("worst-channel |e| for t ≥ 3 s (°)")
    ax.set_title(f"Monte-Carlo, {gains}: {n} runs per cell, inertia ±20 %, noise and disturbance seeds")
    ax.legend(handles=[plt.Rectangle((0, 0), 1, 1, color=colors[p], alpha=0.6) for p in plants]
              + [ax.get_lines()[-1]], labels=plants + ["0.5° bound"], loc="upper left")
    ax.grid(True, which="both", axis="y", alpha=0.3)
    bx.set_yticks(np.arange(len(controllers)), controllers)
    bx.invert_yaxis()
    bx.set_xlim(0, 100)
    bx.set_xlabel("success rate (%)")
    bx.legend(loc="lower right")
    bx.grid(True, axis="x", alpha=0.3)
    fig.tight_layout()
    fig.savefig(dst, dpi=130)
    print(f"wrote {dst}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "docs/monte_carlo_runs.csv",
         sys.argv[2] if len(sys.argv) > 2 else "docs/monte_carlo.png",
         sys.argv[3] if len(sys.argv) > 3 else "shipped gains")
