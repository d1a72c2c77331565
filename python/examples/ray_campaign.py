"""A Monte-Carlo study and a tuning run on a Ray cluster (docs/distributed.md).

The study of ``monte_carlo.py`` (Case 2, inertia off by U[0.8, 1.2], a noise
seed per run) and an M-CBDCS tuning run, both sent to Ray with
``executor="ray"``: the runs go out in chunks, each chunk one call of the
Rust batch engine on a worker, and the answers come back in run order, the
same bits as the local call (the script checks it on the study).

This script starts a local cluster of two CPUs. On a real one two lines
change: start Ray on the nodes (``ray start --head`` on one,
``ray start --address=HEAD:6379`` on the others), then

    ray.init(num_cpus=2, include_dashboard=False)   ->   ray.init(address="auto")
    RUNS = 2_000                                    ->   RUNS = 1_000_000

(``--address auto`` and ``--runs`` here). Every node needs this qtra
installed (or a ``runtime_env``).

    python python/examples/ray_campaign.py [--runs 2000] [--address auto] [--quick]
"""

import argparse
import time

import numpy as np
import qtra
import ray

RUNS = 2_000
TOLERANCE_DEG, AFTER_S = 0.5, 3.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=RUNS, help=f"runs of the study (default {RUNS})")
    ap.add_argument("--address", default=None, help="a running cluster (e.g. auto); default: a local one of 2 CPUs")
    ap.add_argument("--quick", action="store_true", help="60 runs of 4 s, a 2-iteration tuning run")
    args = ap.parse_args()
    runs, duration = (60, 4.0) if args.quick else (args.runs, 10.0)

    if args.address is None:
        ray.init(num_cpus=2, include_dashboard=False, logging_level="ERROR")
    else:
        ray.init(address=args.address, logging_level="ERROR")
    print(f"Ray cluster: {ray.cluster_resources().get('CPU', 0):g} CPUs")

    # The study: seeds and inertia scales drawn here, once; each Ray task gets its slice.
    rng = np.random.default_rng(0)
    scale = rng.uniform(0.8, 1.2, runs)
    seeds = rng.integers(0, 2**63, runs, dtype=np.uint64)
    study = dict(duration=duration, seeds=seeds, inertia_scale=scale, after=AFTER_S)
    t0 = time.perf_counter()
    on_ray = qtra.simulate_many("annsmc", "noise", executor="ray", chunk_size=max(1, runs // 8), progress=True,
                                **study)
    elapsed = time.perf_counter() - t0
    worst = np.degrees(on_ray.max_error_after).max(axis=1)
    print(f"study: {runs} runs of {duration:g} s on Ray in {elapsed:.2f} s; success (every channel within "
          f"{TOLERANCE_DEG}° for t ≥ {AFTER_S:g} s) {np.mean(worst < TOLERANCE_DEG):.1%}")
    if runs <= 5_000:  # a local check of the promise, while it is cheap
        same = on_ray == qtra.simulate_many("annsmc", "noise", **study)
        print(f"  the same bits as the local call: {same}")
        assert same

    # Tuning: the M-CBDCS loop runs here, each community's batch of an iteration on Ray.
    particles, iterations = (8, 2) if args.quick else (40, 30)
    t0 = time.perf_counter()
    tuned = qtra.tune("smc_sat", ("step", "noise"), particles=particles, communities=4, iterations=iterations,
                      seed=1, executor="ray")
    print(f"tuning: {tuned.evaluations} closed-loop evaluations on Ray in {time.perf_counter() - t0:.2f} s; "
          f"fitness {tuned.default_fitness:.4g} (core defaults) -> {tuned.best_fitness:.4g}")
    ray.shutdown()


if __name__ == "__main__":
    main()
