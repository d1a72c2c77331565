"""Scaling of ``simulate_many`` from 1 to 2 Ray workers on this machine, and
the per-task cost of Ray here (docs/distributed.md).

A Monte-Carlo study (``--runs`` runs of ``--controller`` on Case 2, 10 s at
1 kHz, inertia x U[0.8, 1.2], a noise seed per run) four ways: the local
engine on 1 and on 2 rayon threads (the baseline), and Ray clusters of 1 and
of 2 CPUs (one single-threaded task per CPU, the default chunk of 256 runs).
Each figure is the best of ``--repeat`` timed calls after a warm-up call (the
Ray workers started, the code loaded). Every Ray result is checked equal to
the local one. Then the cost of a task itself: ``--tasks`` chunks of one 2 ms
run each on the 2-CPU cluster, wall time per task.

    python scripts/bench_distributed.py [--runs 2048] [--repeat 3] [--tasks 400]
"""

import argparse
import datetime
import os
import time

import numpy as np
import qtra
import ray


def best(f, repeat):
    f()  # warm-up
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        out.append(time.perf_counter() - t0)
    return min(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=2048)
    ap.add_argument("--controller", default="annsmc", choices=qtra.CONTROLLERS)
    ap.add_argument("--plant", default="nominal", choices=qtra.PLANTS)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--tasks", type=int, default=400)
    args = ap.parse_args()

    rng = np.random.default_rng(0)
    study = dict(plant=args.plant, seeds=rng.integers(0, 2**63, args.runs, dtype=np.uint64),
                 inertia_scale=rng.uniform(0.8, 1.2, args.runs))
    run = lambda **kw: qtra.simulate_many(args.controller, "noise", **study, **kw)  # noqa: E731
    print(f"{datetime.datetime.now(datetime.UTC):%d %b %Y %H:%M} UTC, load average {os.getloadavg()}, "
          f"{os.cpu_count()} CPUs, Ray {ray.__version__}")
    print(f"study: {args.runs} runs of {args.controller} on noise ({args.plant}), 10 s at 1 kHz; "
          f"best of {args.repeat}")
    reference = run()
    rows = []
    for threads in (1, 2):
        rows.append((f"local, {threads} rayon thread(s)", best(lambda t=threads: run(threads=t), args.repeat)))
    for cpus in (1, 2):
        ray.init(num_cpus=cpus, include_dashboard=False, logging_level="ERROR")
        assert run(executor="ray") == reference
        rows.append((f"Ray, {cpus} CPU(s) (= workers)", best(lambda: run(executor="ray"), args.repeat)))
        if cpus == 2:
            tiny = dict(duration=0.002, after=0.0, seeds=np.arange(args.tasks, dtype=np.uint64))
            qtra.simulate_many(args.controller, "noise", executor="ray", chunk_size=1, **tiny)
            t0 = time.perf_counter()
            qtra.simulate_many(args.controller, "noise", executor="ray", chunk_size=1, **tiny)
            per_task = (time.perf_counter() - t0) / args.tasks
        ray.shutdown()
    base = rows[0][1]
    print("| engine | wall (s) | ms per run | speed-up vs local 1 thread |")
    print("|---|---|---|---|")
    for name, t in rows:
        print(f"| {name} | {t:.2f} | {t / args.runs * 1e3:.2f} | {base / t:.2f}x |")
    print(f"Ray task cost here: {per_task * 1e3:.2f} ms wall per task ({args.tasks} one-run chunks, 2 CPUs)")
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
