"""Per-step cost of a controller written in Python, flown by the Rust loop.

Times `qtra.simulate` of a trivial Python controller (returns a constant
zero torque) and of a trivial plain function against the built-in smc_sat on
the same case (10 s at 1 kHz, nominal plant, `step`), best of N, and prints
the extra cost per step of the Python call (the baseline: the built-in
controller's whole run). Usage: `python scripts/bench_python_controller.py [N]`.
"""

from __future__ import annotations

import sys
import time

import numpy as np
import qtra

ZERO = np.zeros(3)


class Trivial:
    def update(self, t, measured, reference):
        return ZERO


def best(f, n: int) -> float:
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 7
    steps = 10_000
    builtin = best(lambda: qtra.simulate("smc_sat", "step"), n)
    obj = best(lambda: qtra.simulate(Trivial(), "step"), n)
    fn = best(lambda: qtra.simulate(lambda t, y, r: ZERO, "step"), n)
    print(f"built-in smc_sat run: {builtin * 1e3:.2f} ms ({builtin / steps * 1e9:.0f} ns/step)")
    for name, t in [("object with update()", obj), ("plain function", fn)]:
        extra = (t - builtin) / steps
        per = t / steps * 1e6
        print(f"{name:>22}: {t * 1e3:.2f} ms, {per:.2f} us/step, {extra * 1e6:.2f} us/step over the built-in")


if __name__ == "__main__":
    main()
