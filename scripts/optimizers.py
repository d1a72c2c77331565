"""The optimizer tables of docs/optimizers.md (issue 16), regenerated between
their markers, and the tuning convergence plot.

    python scripts/optimizers.py [--part bench|tuning|all] [--quick] [--seeds N] [--tuning-seeds N]
                                 [--tuning-first-seed K]

bench: medians over seeds 0..N-1 (default 21) at 20 000 evaluations of
M-CBDCS, the standard PSO, IPOP- and BIPOP-CMA-ES (``qtra.minimize``) and
pycma with IPOP restarts (the external reference; plain functions only, it
is the slow column), on the five test functions in 10-D and 30-D: the plain
functions (the test set) and their CEC-style shifted and rotated instances
(``BenchmarkFunction(name, dim, seed=1000 + s)``; the set M-CBDCS's defaults
were chosen on).

tuning: on ``TuningProblem(c, ["step", "disturbance"])`` for smc_sat and
annsmc at 1 200 evaluations, ``qtra.tune`` (M-CBDCS, 40 particles x 30
iterations), qtra's IPOP-CMA-ES and pycma with IPOP restarts, best cost per
seed and medians; plus docs/optimizers_convergence.png (median best cost
against evaluations). With ``--tuning-first-seed K`` the seeds are K..K+N-1
(a set the comparison was not chosen on) and the table is printed, not
written: the document's table is the one of seeds 0..N-1.

pycma is run by the same rules as qtra's CMA-ES: x0 uniform in the box
(seeded), sigma0 = 0.3 of each side (``CMA_stds``), pycma's own bound
handling, default population, and on each stop a restart from a new
uniform point with the population doubled (Auger & Hansen 2005), until the
budget is spent exactly (a generation that does not fit is evaluated in
part and not told).
"""

from __future__ import annotations

import argparse
import datetime
import os
import re
import statistics
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

import cma
import numpy as np
import qtra

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "optimizers.md"
PLOT = ROOT / "docs" / "optimizers_convergence.png"
FUNCTIONS = ["sphere", "rosenbrock", "rastrigin", "ackley", "griewank"]
METHODS = ["mcbdcs", "pso", "cmaes", "bipop-cmaes"]


def pycma_ipop(
    f: Callable[[np.ndarray], np.ndarray], lo: np.ndarray, hi: np.ndarray, budget: int, seed: int
) -> tuple[float, list[tuple[int, float]]]:
    """pycma with IPOP restarts for exactly `budget` evaluations of the batch
    function `f`; the best cost and the (evaluations, best) history."""
    rng = np.random.default_rng(seed)
    best, spent, hist, popsize = np.inf, 0, [], None
    run = 0
    while spent < budget:
        x0 = rng.uniform(lo, hi)
        opts = {"bounds": [lo, hi], "CMA_stds": hi - lo, "seed": seed * 1000 + run + 1, "verbose": -9}
        if popsize is not None:
            opts["popsize"] = popsize
        es = cma.CMAEvolutionStrategy(x0, 0.3, opts)
        while spent < budget and not es.stop():
            X = np.asarray(es.ask())
            X = X[: budget - spent]
            fx = f(X)
            spent += len(X)
            finite = fx[np.isfinite(fx)]
            if finite.size:
                best = min(best, float(finite.min()))
            hist.append((spent, best))
            if len(X) == es.popsize:
                # pycma ranks NaN badly on its own only for some versions: make it explicit.
                es.tell(list(X), np.where(np.isfinite(fx), fx, np.inf).tolist())
        popsize = 2 * es.popsize
        run += 1
    return best, hist


def median(v: list[float]) -> float:
    return float(statistics.median(v))


def fmt(v: float) -> str:
    if v != v:
        return "—"
    return f"{v:.3g}" if v != 0 else "0"


def bench(seeds: int, dims: list[int], evals: int) -> str:
    out = []
    for suite in ["plain", "shifted"]:
        out.append(
            f"\n**{'Plain functions (the test set)' if suite == 'plain' else 'Shifted and rotated (the tuning set)'}**"
            f" — medians over seeds 0–{seeds - 1}, {evals} evaluations:\n"
        )
        out.append(
            "| function | dim | M-CBDCS | PSO | IPOP-CMA-ES | BIPOP-CMA-ES | pycma IPOP "
            "| M-CBDCS ≤ best of PSO, CMA-ES |"
        )
        out.append("|---|---|---|---|---|---|---|---|")
        for dim in dims:
            for name in FUNCTIONS:
                med = {}
                for m in METHODS:
                    v = []
                    for s in range(seeds):
                        f = qtra.BenchmarkFunction(name, dim, seed=None if suite == "plain" else 1000 + s)
                        v.append(qtra.minimize(f, dim, evaluations=evals, method=m, seed=s).fun)
                    med[m] = median(v)
                pv = []
                # pycma is the slow column (Python per generation): on the test set only.
                for s in range(seeds if suite == "plain" else 0):
                    f = qtra.BenchmarkFunction(name, dim, seed=None if suite == "plain" else 1000 + s)
                    lo, hi = f.bounds

                    def batch(X: np.ndarray, f: qtra.BenchmarkFunction = f) -> np.ndarray:
                        return np.array([f(x) for x in X])

                    pv.append(pycma_ipop(batch, lo, hi, evals, s)[0])
                med["pycma"] = median(pv) if pv else float("nan")
                ours, other = med["mcbdcs"], min(med["pso"], med["cmaes"], med["bipop-cmaes"])
                ok = "yes" if ours <= other or (ours <= 1e-8 and other <= 1e-8) else "**no**"
                cells = " | ".join(fmt(med[k]) for k in [*METHODS, "pycma"])
                out.append(f"| {name} | {dim} | {cells} | {ok} |")
                print(out[-1], flush=True)
    return "\n".join(out) + "\n"


Curves = dict[str, dict[str, list[list[tuple[int, float]]]]]


def tuning(seeds: range, evals: int, controllers: list[str]) -> tuple[str, Curves]:
    rows = [
        "| controller | dim | shipped gains' cost | M-CBDCS (`qtra.tune`) median | best "
        "| IPOP-CMA-ES (qtra) median | pycma IPOP median | best | M-CBDCS ≤ pycma median |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    curves: Curves = {}
    for c in controllers:
        p = qtra.TuningProblem(c, ["step", "disturbance"])
        lo, hi = p.bounds
        curves[c] = {"M-CBDCS": [], "IPOP-CMA-ES (qtra)": [], "pycma IPOP": []}
        ours, ours_cma, theirs = [], [], []
        for s in seeds:
            tr = qtra.tune(p, particles=40, iterations=evals // 40, seed=s)
            assert tr.evaluations == evals, tr.evaluations
            ours.append(tr.best_fitness)
            curves[c]["M-CBDCS"].append(list(zip(tr.history_evaluations.tolist(), tr.history.tolist(), strict=True)))
            r = qtra.minimize(p, p.dim, bounds=(lo, hi), evaluations=evals, method="cmaes", seed=s)
            ours_cma.append(r.fun)
            curves[c]["IPOP-CMA-ES (qtra)"].append(
                list(zip(r.history_evaluations.tolist(), r.history.tolist(), strict=True))
            )
            b, h = pycma_ipop(lambda X, p=p: p.evaluate(X), lo, hi, evals, s)
            theirs.append(b)
            curves[c]["pycma IPOP"].append(h)
            print(c, s, ours[-1], ours_cma[-1], theirs[-1], flush=True)
        ok = "yes" if median(ours) <= median(theirs) else "**no**"
        rows.append(
            f"| {c} | {p.dim} | {fmt(p(p.x0))} | {fmt(median(ours))} | {fmt(min(ours))} | {fmt(median(ours_cma))} | "
            f"{fmt(median(theirs))} | {fmt(min(theirs))} | {ok} |"
        )
    return "\n".join(rows) + "\n", curves


def plot(curves: Curves, evals: int) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(curves), figsize=(5.5 * len(curves), 4), squeeze=False)
    grid = np.arange(1, evals + 1)
    for ax, (c, by_method) in zip(axes[0], curves.items(), strict=True):
        tail = []
        for name, runs in by_method.items():
            ys = []
            for h in runs:
                e = np.array([x for x, _ in h], dtype=float)
                b = np.array([y for _, y in h], dtype=float)
                idx = np.searchsorted(e, grid, side="right") - 1
                ys.append(np.where(idx >= 0, b[np.clip(idx, 0, None)], np.nan))
            # From the first evaluation count every run has reached (before it, no median).
            ys_a = np.array(ys)
            have = np.isfinite(ys_a).all(axis=0)
            med = np.median(ys_a[:, have], axis=0)
            ax.plot(grid[have], med, label=name)
            tail.extend(med[grid[have] >= evals // 5])
        # The first evaluations' costs include the stability conditions' penalty
        # (1e6, qtra_tune::tuning::INFEASIBLE): the axis shows the range of the
        # last 80 % of the budget.
        if tail:
            ax.set_ylim(0.8 * min(tail), 1.25 * max(tail))
        ax.set_yscale("log")
        ax.set_xlabel("cost evaluations")
        ax.set_ylabel("best cost so far (median over seeds)")
        ax.set_title(f"{c}, step + disturbance")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(PLOT, dpi=110)


def splice(text: str, tag: str, body: str) -> str:
    start, end = f"<!-- optimizers:{tag}:start -->", f"<!-- optimizers:{tag}:end -->"
    pattern = re.compile(re.escape(start) + ".*?" + re.escape(end), re.S)
    if not pattern.search(text):
        raise SystemExit(f"{DOC}: markers {start} / {end} not found")
    return pattern.sub(lambda _: f"{start}\n{body}{end}", text)


def stamp(command: str) -> str:
    load = os.getloadavg()
    git = ["git", "rev-parse", "--short", "HEAD"]
    rev = subprocess.run(git, cwd=ROOT, capture_output=True, text=True).stdout.strip()
    day = datetime.date.today().isoformat()
    return (
        f"\nGenerated by `{command}` on {day} at commit {rev} (qtra {qtra.__version__}, pycma {cma.__version__}); "
        f"load average at the end {load[0]:.1f} on {os.cpu_count()} cores (costs, not times, are reported).\n"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", choices=["bench", "tuning", "all"], default="all")
    ap.add_argument("--quick", action="store_true", help="tiny sizes; prints, writes nothing")
    ap.add_argument("--seeds", type=int, default=21)
    ap.add_argument("--tuning-seeds", type=int, default=5)
    ap.add_argument("--tuning-first-seed", type=int, default=0, help="K > 0: seeds K.., the table printed only")
    ap.add_argument("--controllers", nargs="+", default=["smc_sat", "annsmc"])
    a = ap.parse_args()
    if a.tuning_first_seed < 0:
        ap.error(f"--tuning-first-seed must be >= 0, got {a.tuning_first_seed}")
    command = "python scripts/optimizers.py " + " ".join(
        x
        for x in [
            f"--part {a.part}",
            f"--seeds {a.seeds}" if a.part != "tuning" else "",
            f"--tuning-seeds {a.tuning_seeds}" if a.part != "bench" else "",
            f"--tuning-first-seed {a.tuning_first_seed}" if a.part != "bench" and a.tuning_first_seed else "",
            "--controllers " + " ".join(a.controllers) if a.part != "bench" else "",
        ]
        if x
    )
    t0 = time.perf_counter()
    parts = {}
    if a.part in ("bench", "all"):
        body = bench(2, [3], 600) if a.quick else bench(a.seeds, [10, 30], 20_000)
        parts["bench"] = body + stamp(command)
    if a.part in ("tuning", "all"):
        evals = 80 if a.quick else 1200
        first = a.tuning_first_seed
        seeds = range(first, first + (1 if a.quick else a.tuning_seeds))
        body, curves = tuning(seeds, evals, ["smc_sat"] if a.quick else a.controllers)
        if first:
            print(body + stamp(command))
        else:
            parts["tuning"] = body + stamp(command)
            if not a.quick:
                plot(curves, evals)
    if not a.quick:
        # Read at the end, so that runs of the two parts side by side keep each other's tables.
        text = DOC.read_text()
        for tag, body in parts.items():
            text = splice(text, tag, body)
        DOC.write_text(text)
    print(f"done in {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
