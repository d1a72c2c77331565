#!/usr/bin/env python3
"""qtra against what a user would otherwise write, timed in one run.

The closed loop of docs/MODEL.md §4 — smc_sat (c = 5, η = 2, φ_b = 0.02, the
shipped gains) on Case 1 (`step`: x0 = 0, reference (3°, 1°, 2°)) with the
nominal model of docs/MODEL.md §2, u clamped to (12, 12, 4) N·m, h = 1 ms,
10 s — written three ways:

* qtra: `qtra.simulate("smc_sat", "step")` when the Python package is
  importable, and always the Rust `runner::run` through the
  `reference_run` bench binary (timed inside Rust, started from here);
* a plain numpy loop: the same equations with numpy 3-vectors and 3×3
  matrices, classical RK4, zero-order hold — what one writes by hand;
* `scipy.integrate.solve_ivp`: the controller sampled at 1 kHz, the plant
  integrated over each 1 ms interval with u held (the same ZOH system),
  one `solve_ivp` call per step, RK45 at several tolerances.

Accuracy: every trajectory is compared with a tight reference (DOP853,
rtol = 1e-12, atol = 1e-14, per interval with u held): max |Δ| over the
run of the angles and of the rates. The numpy loop is also compared with
qtra's own trajectory sample by sample (it should agree to rounding).

Prints a table and writes `python_compare.json` to the output directory
(default target/qtra-bench, or $QTRA_BENCH_OUT).

    python3 scripts/bench_python.py [--duration 10] [--reps 3] [--no-cargo]
"""

import argparse
import json
import os
import platform
import subprocess
import sys
import time

import numpy as np
import scipy
from scipy.integrate import solve_ivp

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# docs/MODEL.md §1 Table 1 and the project's torque limits.
IXX, IYY, IZZ, IXZ = 4.568, 3.109, 2.796, 0.028
INERTIA = np.array([[IXX, 0.0, -IXZ], [0.0, IYY, 0.0], [-IXZ, 0.0, IZZ]])
DELTA = IXX * IZZ - IXZ * IXZ
GAMMA = np.array([[IZZ / DELTA, 0.0, IXZ / DELTA], [0.0, 1.0 / IYY, 0.0], [IXZ / DELTA, 0.0, IXX / DELTA]])
U_MAX = np.array([12.0, 12.0, 4.0])
C = np.full(3, 5.0)
ETA = np.full(3, 2.0)
PHI = np.full(3, 0.02)
TARGET = np.deg2rad([3.0, 1.0, 2.0])
H = 1e-3


def f_gyro(w):
    """f(ω) = −I⁻¹(ω × Iω), docs/MODEL.md §2."""
    return -(GAMMA @ np.cross(w, INERTIA @ w))


def smc_sat(x):
    """u = Γ⁻¹(−c⊙ė + r̈ − f(y) − η⊙sat(s/φ_b)), then the clamp of §4 step 3."""
    ang, rate = x[0::2], x[1::2]
    e = ang - TARGET
    e_dot = rate  # ṙ = 0
    s = C * e + e_dot
    v_eq = -C * e_dot - f_gyro(rate)  # r̈ = 0
    u = INERTIA @ (v_eq - ETA * np.clip(s / PHI, -1.0, 1.0))
    return np.clip(u, -U_MAX, U_MAX)


def deriv(x, u):
    """Eq (12): [φ̇, φ̈, θ̇, θ̈, ψ̇, ψ̈] with ℜ = 0 (Case 1)."""
    acc = f_gyro(x[1::2]) + GAMMA @ u
    dx = np.empty(6)
    dx[0::2] = x[1::2]
    dx[1::2] = acc
    return dx


def numpy_loop(n):
    """The plain loop: §4 steps 1-5 with classical RK4."""
    xs = np.empty((n, 6))
    us = np.empty((n, 3))
    x = np.zeros(6)
    for k in range(n):
        u = smc_sat(x)
        xs[k] = x
        us[k] = u
        k1 = deriv(x, u)
        k2 = deriv(x + 0.5 * H * k1, u)
        k3 = deriv(x + 0.5 * H * k2, u)
        k4 = deriv(x + H * k3, u)
        x = x + (k1 + 2.0 * (k2 + k3) + k4) * (H / 6.0)
    return xs, us


def ivp_loop(n, method, rtol, atol):
    """One solve_ivp per control interval, u held over it."""
    xs = np.empty((n, 6))
    x = np.zeros(6)
    nfev = 0
    for k in range(n):
        u = smc_sat(x)
        xs[k] = x
        t = k * H
        sol = solve_ivp(lambda _t, y: deriv(y, u), (t, t + H), x, method=method, rtol=rtol, atol=atol)
        nfev += sol.nfev
        x = sol.y[:, -1]
    return xs, nfev


def timed(reps, f):
    """Median and min wall time of `reps` calls, and the last result."""
    ts = []
    out = None
    for _ in range(reps):
        t0 = time.perf_counter()
        out = f()
        ts.append(time.perf_counter() - t0)
    ts.sort()
    return ts[len(ts) // 2], ts[0], out


def err(xs, ref):
    d = np.abs(xs - ref)
    return float(d[:, 0::2].max()), float(d[:, 1::2].max())


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--reps", type=int, default=3, help="repetitions of the numpy / solve_ivp loops")
    ap.add_argument("--no-cargo", action="store_true", help="skip the Rust reference_run binary")
    args = ap.parse_args()
    out_dir = os.environ.get("QTRA_BENCH_OUT", os.path.join(ROOT, "target", "qtra-bench"))
    os.makedirs(out_dir, exist_ok=True)
    n = int(round(args.duration / H))
    result = {
        "bench": "python_compare", "controller": "smc_sat", "scenario": "step", "dt": H,
        "duration_s": args.duration, "steps": n,
        "versions": {"python": platform.python_version(), "numpy": np.__version__, "scipy": scipy.__version__},
        "loadavg_at_start": open("/proc/loadavg").read().strip(),
        "runs": {},
    }
    runs = result["runs"]

    # qtra through Rust, timed inside the binary; its trajectory for the checks.
    qtra_xs = None
    if not args.no_cargo:
        env = dict(os.environ, QTRA_BENCH_OUT=out_dir)
        subprocess.run(["cargo", "bench", "-q", "--bench", "reference_run", "--", "--duration", str(args.duration)],
                       cwd=ROOT, env=env, check=True)
        rr = json.load(open(os.path.join(out_dir, "reference_run.json")))
        runs["qtra_rust_runner"] = {"median_s": rr["trajectory_run_median_s"], "min_s": rr["trajectory_run_min_s"]}
        runs["qtra_rust_metrics_only"] = {"median_s": rr["metrics_run_median_s"], "min_s": rr["metrics_run_min_s"]}
        qtra_xs = np.loadtxt(os.path.join(out_dir, "reference_run.csv"), delimiter=",", skiprows=1)[:, 1:7]

    # qtra through Python, when the binding is installed.
    try:
        import qtra  # noqa: PLC0415

        if hasattr(qtra, "simulate"):
            med, mn, res = timed(max(args.reps, 11),
                                 lambda: qtra.simulate("smc_sat", "step", duration=args.duration))
            runs["qtra_python_simulate"] = {"median_s": med, "min_s": mn}
            py_xs = np.asarray(res.state)
            if qtra_xs is None:
                qtra_xs = py_xs
            else:
                runs["qtra_python_simulate"]["max_abs_diff_vs_rust"] = float(np.abs(py_xs - qtra_xs).max())
    except ImportError:
        print("qtra Python package not importable: comparing against the Rust binary only", file=sys.stderr)

    # Tight reference for accuracy (not timed against anything).
    t0 = time.perf_counter()
    ref_xs, _ = ivp_loop(n, "DOP853", 1e-12, 1e-14)
    result["reference"] = {"method": "DOP853 per interval", "rtol": 1e-12, "atol": 1e-14,
                           "time_s": time.perf_counter() - t0}

    med, mn, (np_xs, _) = timed(args.reps, lambda: numpy_loop(n))
    runs["numpy_loop"] = {"median_s": med, "min_s": mn}
    runs["numpy_loop"]["err_angle"], runs["numpy_loop"]["err_rate"] = err(np_xs, ref_xs)
    if qtra_xs is not None:
        runs["numpy_loop"]["max_abs_diff_vs_qtra"] = float(np.abs(np_xs - qtra_xs).max())
        ea, er = err(qtra_xs, ref_xs)
        for key in ("qtra_rust_runner", "qtra_rust_metrics_only", "qtra_python_simulate"):
            if key in runs:
                runs[key]["err_angle"], runs[key]["err_rate"] = ea, er

    for rtol, atol in [(1e-3, 1e-6), (1e-6, 1e-9), (1e-9, 1e-12), (1e-12, 1e-14)]:
        med, mn, (xs, nfev) = timed(args.reps if rtol > 1e-10 else 1, lambda: ivp_loop(n, "RK45", rtol, atol))
        key = f"solve_ivp_RK45_rtol{rtol:g}"
        runs[key] = {"median_s": med, "min_s": mn, "rtol": rtol, "atol": atol, "nfev": nfev}
        runs[key]["err_angle"], runs[key]["err_rate"] = err(xs, ref_xs)

    base = runs.get("qtra_python_simulate", runs.get("qtra_rust_runner"))
    print(f"\nsmc_sat / step / nominal, {args.duration} s at 1 kHz ({n} steps); load {result['loadavg_at_start']}")
    print(f"{'run':<30} {'median s':>10} {'× qtra':>9} {'min s':>10} {'× qtra':>9} {'max|Δangle|':>12} {'max|Δrate|':>12}")
    for key, r in runs.items():
        ratio = r["median_s"] / base["median_s"] if base else float("nan")
        ratio_min = r["min_s"] / base["min_s"] if base else float("nan")
        r["ratio_vs_qtra"] = ratio
        r["ratio_vs_qtra_min"] = ratio_min
        print(f"{key:<30} {r['median_s']:>10.4g} {ratio:>9.0f} {r['min_s']:>10.4g} {ratio_min:>9.0f} "
              f"{r.get('err_angle', float('nan')):>12.2e} {r.get('err_rate', float('nan')):>12.2e}")
    if "numpy_loop" in runs and "max_abs_diff_vs_qtra" in runs["numpy_loop"]:
        print(f"numpy loop vs qtra trajectory: max |Δx| = {runs['numpy_loop']['max_abs_diff_vs_qtra']:.2e}")
    result["ratio_base"] = "qtra_python_simulate" if "qtra_python_simulate" in runs else "qtra_rust_runner"
    path = os.path.join(out_dir, "python_compare.json")
    with open(path, "w") as f:
        json.dump(result, f, indent=2)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
