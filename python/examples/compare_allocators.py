"""Comparing the control allocators of the tilt-rotor (docs/MODEL.md §3).

For a grid of wanted roll and pitch moments (Mx, My) at hover thrust
(Fz = m·g) and a small yaw moment, every available allocation method —
``"fast"`` (the core's no-alloc pseudo-inverse with priority
desaturation, the real-time fallback) and ``"socp"`` (the constrained
optimum on clarabel, where built) — is asked for the wrench, with all four
rotors and with rotor 0 failed. Reported: which wrenches each delivers
exactly, how much it leaves undelivered, and its time per call.

    python python/examples/compare_allocators.py [--grid 41] [--out DIR] [--quick]
"""

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import qtra

HOVER = 6.25 * 9.81  # N


def available_methods() -> list[str]:
    out = []
    for m in ("fast", "socp"):
        try:
            qtra.allocate([HOVER, 0.0, 0.0, 0.0], method=m)
            out.append(m)
        except qtra.QtraError as e:
            print(f"(method {m!r} not available: {e})")
    return out


def sweep(method: str, mx: np.ndarray, my: np.ndarray, mz: float, failed):
    short = np.empty((len(my), len(mx)))
    solved = np.zeros_like(short, dtype=bool)
    t0 = time.perf_counter()
    for i, y in enumerate(my):
        for j, x in enumerate(mx):
            r = qtra.allocate([HOVER, x, y, mz], method=method, failed_rotor=failed)
            short[i, j] = np.linalg.norm(r.undelivered[1:])  # moment not delivered, N·m
            solved[i, j] = r.status == "solved"
    per_call = (time.perf_counter() - t0) / short.size
    return short, solved, per_call


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--grid", type=int, default=41, help="grid points per axis (default 41)")
    ap.add_argument("--mz", type=float, default=0.5, help="wanted yaw moment, N·m (default 0.5)")
    ap.add_argument("--out", type=Path, default=Path("results/examples"))
    ap.add_argument("--quick", action="store_true", help="a 9×9 grid")
    args = ap.parse_args()
    n = 9 if args.quick else args.grid
    args.out.mkdir(parents=True, exist_ok=True)

    eff = qtra.effectiveness()
    reach = 2 * eff["thrust_max"] * eff["arm"][0]  # more than any rotor set can give
    mx = np.linspace(-reach, reach, n)
    my = np.linspace(-reach, reach, n)
    methods = available_methods()
    cases = [(m, f) for m in methods for f in (None, 0)]
    fig, axes = plt.subplots(1, len(cases), figsize=(4.6 * len(cases), 4.4), layout="constrained", squeeze=False)
    vmax = None
    results = {}
    for m, f in cases:
        results[(m, f)] = sweep(m, mx, my, args.mz, f)
        vmax = max(vmax or 0.0, float(results[(m, f)][0].max()))
    for ax, (m, f) in zip(axes[0], cases, strict=True):
        short, solved, per_call = results[(m, f)]
        label = f"{m}, {'all rotors' if f is None else f'rotor {f} failed'}"
        print(f"{label:28s} delivered exactly: {solved.mean():6.1%} of the grid, "
              f"mean undelivered moment {short.mean():.3f} N·m, "
              f"{per_call * 1e6:.1f} µs per call (with the Python round trip)")
        im = ax.pcolormesh(mx, my, short, vmin=0, vmax=vmax, cmap="magma_r", shading="nearest")
        ax.contour(mx, my, solved.astype(float), levels=[0.5], colors="cyan", linewidths=1.2)
        ax.set_title(f"{label}\nexact in {solved.mean():.0%} (cyan border)", fontsize=10)
        ax.set_xlabel("wanted Mx (N·m)")
        ax.set_aspect("equal")
    axes[0, 0].set_ylabel("wanted My (N·m)")
    fig.colorbar(im, ax=axes[0, -1], label="|undelivered moment| (N·m)")
    fig.suptitle(f"Control allocation at hover thrust (Fz = {HOVER:.1f} N), Mz = {args.mz} N·m")
    path = args.out / "compare_allocators.png"
    fig.savefig(path, dpi=90)
    print(f"saved {path}")


if __name__ == "__main__":
    main()
