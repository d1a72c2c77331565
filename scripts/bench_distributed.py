"""Scaling of ``simulate_many`` from 1 to 2 Ray workers on this machine, and
the per-task cost of Ray here (docs/distributed.md).

A Monte-Carlo study (``--runs`` runs of ``--controller`` on Case 2, 10 s at
1 kHz, inertia x U[0.8, 1.2], a noise seed per run) four ways, on one local
Ray cluster of 2 CPUs: the local engine on 1 and on 2 rayon threads (the
baseline), Ray with 1 worker (tasks of 2 CPUs each running 1 thread, so one
task at a time) and with 2 workers (tasks of 1 CPU, one thread each); the
default chunk of 256 runs. The four are timed in interleaved rounds
(``--repeat`` of them, after a warm-up round) so that a machine shared with
other work loads them alike; the table gives each one's best and median.
Every Ray result is checked equal to the local one. Then the cost of a task
itself: ``--tasks`` chunks of one 2 ms run each, wall time per task.

    python scripts/bench_distributed.py [--runs 1024] [--repeat 5] [--tasks 400]
"""

import argparse
import datetime
import os
import time

import numpy as np
import qtra
import ray
from qtra import distributed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=1024)
    ap.add_argument("--controller", default="annsmc", choices=qtra.CONTROLLERS)
    ap.add_argument("--plant", default="nominal", choices=qtra.PLANTS)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--tasks", type=int, default=400)
    args = ap.parse_args()

    rng = np.random.default_rng(0)
    study = dict(plant=args.plant, seeds=rng.integers(0, 2**63, args.runs, dtype=np.uint64),
                 inertia_scale=rng.uniform(0.8, 1.2, args.runs))
    run = lambda **kw: qtra.simulate_many(args.controller, "noise", **study, **kw)  # noqa: E731
    print(f"{datetime.datetime.now(datetime.UTC):%d %b %Y %H:%M} UTC, load average {os.getloadavg()}, "
          f"{os.cpu_count()} CPUs, Ray {ray.__version__}")
    print(f"study: {args.runs} runs of {args.controller} on noise ({args.plant}), 10 s at 1 kHz; "
          f"{args.repeat} interleaved rounds")
    reference = run()
    ray.init(num_cpus=2, include_dashboard=False, logging_level="ERROR")
    one_worker = distributed.RayExecutor(num_cpus=2)  # a task holds both CPUs: one at a time
    configs = {
        "local, 1 rayon thread": lambda: run(threads=1),
        "local, 2 rayon threads": lambda: run(threads=2),
        "Ray, 1 worker (1 thread)": lambda: run(executor=one_worker, threads=1),
        "Ray, 2 workers (1 thread each)": lambda: run(executor="ray"),
    }
    times: dict[str, list[float]] = {name: [] for name in configs}
    for r in range(args.repeat + 1):
        for name, f in configs.items():
            t0 = time.perf_counter()
            res = f()
            if r:  # round 0 warms up (Ray's workers started, code loaded)
                times[name].append(time.perf_counter() - t0)
            assert res == reference, name
    tiny = dict(duration=0.002, after=0.0, seeds=np.arange(args.tasks, dtype=np.uint64))
    qtra.simulate_many(args.controller, "noise", executor="ray", chunk_size=1, **tiny)
    t0 = time.perf_counter()
    qtra.simulate_many(args.controller, "noise", executor="ray", chunk_size=1, **tiny)
    per_task = (time.perf_counter() - t0) / args.tasks
    ray.shutdown()
    base = min(times["local, 1 rayon thread"])
    print("| engine | best wall (s) | median (s) | ms per run (best) | speed-up vs local 1 thread (best) |")
    print("|---|---|---|---|---|")
    for name, ts in times.items():
        t = min(ts)
        print(f"| {name} | {t:.2f} | {np.median(ts):.2f} | {t / args.runs * 1e3:.2f} | {base / t:.2f}x |")
    print(f"Ray task cost here: {per_task * 1e3:.2f} ms wall per task ({args.tasks} one-run chunks, 2 workers)")
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
