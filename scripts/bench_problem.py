"""Throughput of qtra.TuningProblem: single calls against evaluate() on 1 and
2 threads, nominal and rigid body (BENCHMARKS.md §9).

    python3 scripts/bench_problem.py
"""

import time
from collections.abc import Callable

import numpy as np
import qtra


def best_and_median(f: Callable[[], object], reps: int = 5) -> tuple[float, float]:
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return min(ts), float(np.median(ts))


def main() -> None:
    p = qtra.TuningProblem("smc_sat", ["step"])
    lo, hi = p.bounds
    X = lo + np.random.default_rng(0).random((64, p.dim)) * (hi - lo)
    r = qtra.TuningProblem("smc_sat", ["step"], plant="rigid_body")
    cases: list[tuple[str, Callable[[], object]]] = [
        ("64 single calls", lambda: [p(x) for x in X]),
        ("evaluate threads=1", lambda: p.evaluate(X, threads=1)),
        ("evaluate threads=2", lambda: p.evaluate(X, threads=2)),
        ("rigid_body threads=1", lambda: r.evaluate(X, threads=1)),
    ]
    for name, f in cases:
        b, m = best_and_median(f)
        print(f"{name:20s} min {b * 1e3:7.1f} ms  median {m * 1e3:7.1f} ms  ({b / 64 * 1e3:.2f} ms/point at min)")


if __name__ == "__main__":
    main()
