"""Tune smc_sat with CMA-ES (pycma) and with M-CBDCS at the same budget, on
one `qtra.TuningProblem`: the closed-loop cost `qtra.tune` minimises, open to
any optimizer.

    python tune_with_cma.py [--quick] [--scenarios step tracking] [--seed 0]

M-CBDCS runs first (`qtra.tune`); CMA-ES then gets exactly as many cost
evaluations, in generations evaluated in parallel by `TuningProblem.evaluate`.
Both results are re-scored by the same problem and flown on each scenario.
"""

from __future__ import annotations

import argparse
import time

import cma
import numpy as np
import qtra


def run_cma(p: qtra.TuningProblem, budget: int, seed: int) -> tuple[np.ndarray, float, int]:
    """CMA-ES inside the box for `budget` evaluations; the best point it
    evaluated, its cost, and the evaluations spent.

    It starts from the box's centre with a step of a quarter of each side, as
    M-CBDCS starts from a population spread over the box: neither is told
    the shipped gains (themselves an M-CBDCS result)."""
    lo, hi = p.bounds
    opts = {"bounds": [lo, hi], "CMA_stds": hi - lo, "seed": seed + 1, "verbose": -9}
    es = cma.CMAEvolutionStrategy((lo + hi) / 2, 0.25, opts)
    best_x, best_f, spent = (lo + hi) / 2, np.inf, 0
    while spent < budget and not es.stop():
        X = np.asarray(es.ask())
        # The last generation may not fit the budget: evaluate what does, tell nothing.
        X = X[: budget - spent]
        f = p.evaluate(X)
        spent += len(X)
        i = int(np.nanargmin(f)) if np.isfinite(f).any() else -1
        if i >= 0 and f[i] < best_f:
            best_x, best_f = X[i], float(f[i])
        if len(X) == es.popsize:
            es.tell(list(X), f.tolist())
    return best_x, best_f, spent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a tiny budget for the test suite")
    ap.add_argument("--scenarios", nargs="+", default=["step"], choices=qtra.SCENARIOS)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    size = {"particles": 8, "communities": 2, "iterations": 2} if a.quick else {}

    p = qtra.TuningProblem("smc_sat", a.scenarios)
    print(p)
    print(f"shipped gains (for reference): cost {p(p.x0):.6g}")

    t0 = time.perf_counter()
    tr = qtra.tune("smc_sat", a.scenarios, seed=a.seed, **size)
    t_mcbdcs = time.perf_counter() - t0
    assert p(tr.x) == tr.best_fitness  # the same cost, bit for bit

    t0 = time.perf_counter()
    x_cma, f_cma, n_cma = run_cma(p, tr.evaluations, a.seed)
    t_cma = time.perf_counter() - t0

    print(f"M-CBDCS : cost {tr.best_fitness:.6g} in {tr.evaluations} evaluations, {t_mcbdcs:.2f} s")
    print(f"CMA-ES  : cost {f_cma:.6g} in {n_cma} evaluations, {t_cma:.2f} s")
    for name, x in (("M-CBDCS", tr.x), ("CMA-ES", x_cma)):
        gains = p.gains(x)
        itae = {s: float(qtra.simulate("smc_sat", s, gains=gains).metrics["itae"].sum()) for s in a.scenarios}
        shown = ", ".join(f"{s} {v:.4g}" for s, v in itae.items())
        print(f"{name:8s}: ITAE summed over channels: {shown}; c = {np.round(gains['c'], 3).tolist()}")


if __name__ == "__main__":
    main()
