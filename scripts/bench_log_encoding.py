"""JSON against CDR MCAP logs as a Python user meets them: the time a log
adds to ``qtra.simulate`` and the time ``qtra.read_log`` takes, best of N.

    python scripts/bench_log_encoding.py [--reps 15]

smc_sat on ``tracking``, 10 s at 1 kHz, both plants; the ratios are JSON's
time over CDR's (BENCHMARKS.md §7).
"""

import argparse
import functools
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import qtra


def best(f: Callable[[], object], reps: int) -> float:
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reps", type=int, default=15)
    reps = ap.parse_args().reps
    with tempfile.TemporaryDirectory() as d:
        for plant in ("nominal", "rigid_body"):
            run = functools.partial(qtra.simulate, "smc_sat", "tracking", plant=plant)
            sim = best(run, reps)
            write, read = {}, {}
            for enc in ("json", "cdr"):
                path = Path(d) / f"{enc}.mcap"
                logged = best(functools.partial(run, log=path, log_encoding=enc), reps)
                write[enc] = logged - sim
                read[enc] = best(functools.partial(qtra.read_log, path), reps)
            print(f"{plant:10}  simulate {sim * 1e3:6.2f} ms | log adds json {write['json'] * 1e3:6.1f} ms, "
                  f"cdr {write['cdr'] * 1e3:6.1f} ms ({write['json'] / write['cdr']:.1f}x) | read_log json "
                  f"{read['json'] * 1e3:6.1f} ms, cdr {read['cdr'] * 1e3:6.1f} ms ({read['json'] / read['cdr']:.1f}x)")


if __name__ == "__main__":
    main()
