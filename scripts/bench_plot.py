#!/usr/bin/env python3
"""Plots of the bench results (PNG, small) for BENCHMARKS.md.

Reads the JSON the harness-less benches write (latency_*.json, scaling.json,
tune_scaling.json, python_compare.json, floor.json, batch.json) from the input directory
and writes docs/bench/*.png. Missing inputs are skipped.

    python3 scripts/bench_plot.py [--in target/qtra-bench] [--out docs/bench]
"""

import argparse
import glob
import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STYLE = {"figsize": (6.4, 3.6), "dpi": 110}


def load(d, name):
    p = os.path.join(d, name)
    return json.load(open(p)) if os.path.exists(p) else None


def save(fig, out, name):
    fig.tight_layout()
    path = os.path.join(out, name)
    fig.savefig(path)
    plt.close(fig)
    print("wrote", path)


def latency(d, out):
    files = sorted(glob.glob(os.path.join(d, "latency_*.json")))
    if not files:
        return
    fig, axes = plt.subplots(1, 2, sharey=True, figsize=(9, 3.8), dpi=110)
    for f in files:
        data = json.load(open(f))
        dash = "-" if data["sched_policy"] == "fifo" else ":"
        for ax, what in zip(axes, ("update", "step")):
            for i, s in enumerate(x for x in data["series"] if x["what"] == what):
                ccdf = s["stats"]["ccdf"]
                tail = [max(p[0], 1e-7) for p in ccdf]
                ns = [max(p[1], 1) for p in ccdf]
                label = f"{s['controller']} ({data['sched_policy']})"
                ax.loglog(ns, tail, dash, color=f"C{i}", label=label)
                ax.plot([s["stats"]["max_ns"]], [1.0 / s["stats"]["steps"]], "x", color=f"C{i}")
    for ax, what in zip(axes, ("controller update alone", "closed-loop step (update + RK4)")):
        ax.axvline(1e6, color="k", lw=1)
        ax.text(1e6, 0.3, " 1 ms budget", fontsize=7)
        ax.set_title(what, fontsize=9)
        ax.set_xlabel("latency, ns (timer overhead subtracted)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("P(latency > x)")
    axes[0].legend(fontsize=6, ncol=2, loc="lower left")
    save(fig, out, "latency_ccdf.png")


def scaling(d, out):
    data = load(d, "scaling.json")
    if not data:
        return
    fig, ax = plt.subplots(**STYLE)
    h = [p["hidden_units"] for p in data["rbf"]]
    ax.loglog(h, [p["forward_3ch_ns"] for p in data["rbf"]], "o-", label="Rbf<H> forward, 3 channels")
    ax.loglog(h, [p["gradient_3ch_ns"] for p in data["rbf"]], "s-", label="Rbf<H> gradient, 3 channels")
    for name, m in (("annsmc", "^"), ("cnnsmc", "v")):
        pts = [p for p in data.get("units", []) if p["controller"] == name]
        if pts:
            ax.loglog([p["hidden_units"] for p in pts], [p["update_ns"] for p in pts], m + "--", label=f"{name}<H> update")
            ax.loglog([p["hidden_units"] for p in pts], [p["step_ns"] for p in pts], m + "-", label=f"{name}<H> closed-loop step")
    ax.loglog(h, [h0 * 3 * 10 for h0 in h], "k:", lw=0.8, label="∝ H (10 ns per unit per channel)")
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xticks(h, [str(x) for x in h])
    ax.set_xlabel("RBF hidden units H")
    ax.set_ylabel("ns per call")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6)
    save(fig, out, "scaling_rbf.png")

    fig, ax = plt.subplots(**STYLE)
    runs = {}
    for p in data["duration"]:
        runs.setdefault((p["controller"], p["runner"]), []).append(p)
    for i, ((c, r), pts) in enumerate(sorted(runs.items())):
        style = "--" if r == "trajectory" else "-"
        ax.loglog([p["duration_s"] for p in pts], [p["total_ns"] * 1e-9 for p in pts], "o" + style, ms=3,
                  label=f"{c}" + (" (runner::run, stores trajectory)" if r == "trajectory" else ""))
    ax.set_xlabel("simulated duration, s (1 kHz)")
    ax.set_ylabel("wall time of the run, s")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6)
    save(fig, out, "scaling_duration.png")


def tune(d, out):
    data = load(d, "tune_scaling.json")
    if not data:
        return
    fig, axes = plt.subplots(1, 3, figsize=(9.6, 3.2), dpi=110)
    p = data["particles"]
    axes[0].loglog([x["particles"] for x in p], [x["s_per_iteration"] * 1e3 for x in p], "o-")
    axes[0].set_xlabel("particles (4 communities)")
    axes[0].set_ylabel("ms per iteration (1 thread)")
    c = data["communities"]
    axes[1].plot([x["communities"] for x in c], [x["s_per_iteration"] * 1e3 for x in c], "o-")
    axes[1].set_xlabel("communities (40 particles)")
    axes[1].set_ylabel("ms per iteration (1 thread)")
    axes[1].set_ylim(bottom=0)
    t = data["threads"]
    labels = [f"{x['particles']}p/{x['communities']}c" for x in t]
    axes[2].bar(labels, [x["speedup"] for x in t])
    axes[2].axhline(2.0, color="k", lw=0.8, ls=":")
    axes[2].axhline(1.7, color="r", lw=0.8, ls="--")
    axes[2].text(-0.4, 1.72, "85 % efficiency", fontsize=7, color="r")
    axes[2].set_ylabel("speed-up, 2 threads vs 1")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
    save(fig, out, "scaling_tune.png")


def python_compare(d, out):
    data = load(d, "python_compare.json")
    if not data:
        return
    runs = data["runs"]
    names = list(runs)
    fig, ax = plt.subplots(figsize=(6.4, 3.8), dpi=110)
    ax.barh(names, [runs[n]["median_s"] for n in names], color=["C0" if n.startswith("qtra") else "C1" for n in names])
    ax.set_xscale("log")
    for i, n in enumerate(names):
        ax.text(runs[n]["median_s"], i, f" {runs[n]['ratio_vs_qtra']:.3g}×", va="center", fontsize=7)
    ax.set_xlabel(f"wall time of a {data['duration_s']:g} s / 1 kHz smc_sat run, s (median)")
    ax.invert_yaxis()
    ax.tick_params(axis="y", labelsize=7)
    ax.grid(True, axis="x", which="both", alpha=0.3)
    save(fig, out, "python_compare.png")


def batch(d, out):
    data = load(d, "batch.json")
    if not data:
        return
    fig, axes = plt.subplots(1, 2, figsize=(9.6, 3.6), dpi=110, sharey=True)
    for ax, law in zip(axes, ["smc_sat", "annsmc"]):
        rows = [r for r in data["sweep"] if r["controller"] == law]
        for (engine, threads), style in zip(
            [("lanes", 2), ("lanes", 1), ("scalar", 2), ("scalar", 1)], ["o-", "o--", "s-", "s--"]
        ):
            pts = sorted((r["runs"], r["steps_per_s"]) for r in rows if r["engine"] == engine and r["threads"] == threads)
            if pts:
                ax.plot([p[0] for p in pts], [p[1] / 1e6 for p in pts], style, label=f"{engine}, {threads} thread(s)")
        ax.set_xscale("log", base=2)
        ax.set_title(f"{law}, nominal plant, noise case, {data['duration_s']:g} s runs", fontsize=8)
        ax.set_xlabel("runs in the batch")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("closed-loop steps per second, millions")
    axes[0].set_ylim(bottom=0)
    axes[1].legend(fontsize=7)
    save(fig, out, "batch_scaling.png")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--in", dest="inp", default=os.environ.get("QTRA_BENCH_OUT", os.path.join(ROOT, "target", "qtra-bench")))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "bench"))
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    latency(a.inp, a.out)
    scaling(a.inp, a.out)
    tune(a.inp, a.out)
    python_compare(a.inp, a.out)
    batch(a.inp, a.out)


if __name__ == "__main__":
    main()
