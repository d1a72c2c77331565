"""How fast is qtra against the loop one would write in numpy?

The same closed loop — smc_sat (the shipped gains) on Case 1 (`step`) with
the nominal model of docs/MODEL.md §2, u clamped to (12, 12, 4) N·m, classical
RK4 with the command held, h = 1 ms, 10 s — run three ways:

1. ``qtra.simulate("smc_sat", "step")`` (Rust, every sample recorded, the
   arrays handed to numpy without a copy);
2. the Rust ``runner::run`` timed inside Rust (``--rust``: builds and runs
   ``cargo run --release -p qtra-py --example time_run``): the binding's
   overhead is the ratio of 1 to 2;
3. a straightforward numpy loop of the same equations (numpy 3-vectors and
   3×3 matrices per step), checked against qtra's trajectory.

With ``--annsmc``, also the paper's controller (its shipped gains, the same
case): ``qtra.simulate("annsmc", "step")`` against the smc_sat numpy loop
(issue 15's bar reads it so) and against a numpy loop of annsmc itself
(docs/MODEL.md §5's implemented step on the same plant loop, its three
networks as (3, H) arrays), which is checked step by step: fed qtra's states,
it gives qtra's torques to 1e-12 (whole free-running trajectories are not
compared: the shipped annsmc's loop amplifies rounding, README).

With ``--many``, also ``qtra.simulate_many`` (256 seeded runs of the same
case, every core) for smc_sat and annsmc: its wall time per closed-loop step
against the numpy loop's per step (issue 15's bar: ≥ 5000× for smc_sat,
≥ 3000× for annsmc, both against this smc_sat numpy loop).

Best-of-R wall times (the minimum is the least noisy estimate on a shared
machine), qtra's repetitions interleaved with the numpy loops.

    python python/examples/bench_vs_numpy.py [--reps 20] [--rust] [--annsmc] [--many] [--quick]
"""

import argparse
import re
import subprocess
import time
from pathlib import Path

import numpy as np
import qtra

IXX, IYY, IZZ, IXZ = 4.568, 3.109, 2.796, 0.028
INERTIA = np.array([[IXX, 0.0, -IXZ], [0.0, IYY, 0.0], [-IXZ, 0.0, IZZ]])
GAMMA = np.linalg.inv(INERTIA)
U_MAX = np.array([12.0, 12.0, 4.0])
TARGET = np.radians([3.0, 1.0, 2.0])


def f(w):
    """f(ω) = −Γ(ω × Iω), docs/MODEL.md §2."""
    return -GAMMA @ np.cross(w, INERTIA @ w)


def deriv(x, u):
    acc = f(x[1::2]) + GAMMA @ u
    return np.array([x[1], acc[0], x[3], acc[1], x[5], acc[2]])


def rk4(x, u, h):
    """Classical RK4 with the command held over the step."""
    k1 = deriv(x, u)
    k2 = deriv(x + 0.5 * h * k1, u)
    k3 = deriv(x + 0.5 * h * k2, u)
    k4 = deriv(x + h * k3, u)
    return x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def numpy_loop(c, eta, phi, duration=10.0, h=1e-3):
    """docs/MODEL.md §4 with the smc_sat law of §5, one numpy step at a time."""
    n = round(duration / h)
    x = np.zeros(6)
    states = np.empty((n, 6))
    for k in range(n):
        e, ed = x[0::2] - TARGET, x[1::2]
        s = c * e + ed
        u = INERTIA @ (-c * ed - f(x[1::2]) - eta * np.clip(s / phi, -1.0, 1.0))
        u = np.clip(u, -U_MAX, U_MAX)
        states[k] = x
        x = rk4(x, u, h)
    return states


def numpy_annsmc_loop(g, duration=10.0, h=1e-3, follow=None):
    """The same loop with docs/MODEL.md §5's annsmc (its implemented step,
    items 1–5; ℜ̂ = ρ·ℜ̃) and the gains `g` (qtra.default_gains' arrays). With
    `follow`, the law is fed those states instead of its own (the step-by-step
    check); returns the states and the clamped torques."""
    n = round(duration / h)
    c, eta, rho, lam, margin = g["c"], g["eta"], g["rho"], g["lambda"], g["margin"]
    mu_max, w_max, gamma, kappa = g["mu_max"], g["w_max"][:, None], g["gamma"][:, None], g["kappa"]
    centers, widths, w = g["centers"], g["widths"][:, :, None], g["weights"].copy()
    alpha = h / (g["tau_s"] + h)
    x = np.zeros(6)
    s_prev, s_dot, residual, sigma_prev = None, np.zeros(3), np.zeros(3), np.zeros(3)
    states, torques = np.empty((n, 6)), np.empty((n, 3))
    for k in range(n):
        y = x if follow is None else follow[k]
        e, ed = y[0::2] - TARGET, y[1::2]
        s = c * e + ed
        v_eq = -c * ed - f(y[1::2])
        if s_prev is not None:  # ṡ̂ and ℜ̃ through one first-order filter
            d = (s - s_prev) / h
            s_dot = s_dot + alpha * (d - s_dot)
            residual = residual + alpha * (d + sigma_prev - residual)
        z = (np.stack([s, s_dot], axis=1)[:, None, :] - centers) / widths  # eq (27), (3, H, 2)
        hk = np.exp(-0.5 * (z**2).sum(axis=2))
        mu = np.clip((w * hk).sum(axis=1), 0.0, mu_max)
        sigma = rho * residual + mu * eta * np.sign(s)
        ideal = np.minimum(((1.0 - rho) * np.abs(residual) + lam * np.abs(s)) / eta + margin, mu_max)
        eps = ideal - mu
        w = np.clip(w + h * gamma * (eps[:, None] * hk - (kappa * np.abs(eps))[:, None] * w), 0.0, w_max)
        s_prev, sigma_prev = s, sigma
        u = np.clip(INERTIA @ (v_eq - sigma), -U_MAX, U_MAX)
        states[k], torques[k] = x, u
        x = rk4(x, u, h)
    return states, torques


def best_of(fn, reps):
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), float(np.median(times)), out


def rust_time(reps: int) -> float | None:
    root = Path(__file__).resolve().parents[2]
    cmd = ["cargo", "run", "--quiet", "--release", "-p", "qtra-py", "--example", "time_run", "--",
           "smc_sat", "step", str(reps)]
    try:
        out = subprocess.run(cmd, cwd=root, capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError) as e:
        print(f"(rust timing unavailable: {e})")
        return None
    m = re.search(r"best ([0-9.]+) ms", out)
    return float(m.group(1)) * 1e-3 if m else None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reps", type=int, default=20)
    ap.add_argument("--numpy-reps", type=int, default=2)
    ap.add_argument("--rust", action="store_true", help="also time runner::run inside Rust, interleaved (needs cargo)")
    ap.add_argument("--annsmc", action="store_true",
                    help="also annsmc: qtra.simulate against the smc_sat loop and against an annsmc numpy loop")
    ap.add_argument("--many", action="store_true", help="also simulate_many's per-step time (256 runs)")
    ap.add_argument("--quick", action="store_true", help="1 s runs, few repetitions, every part (a smoke test)")
    args = ap.parse_args()
    duration = 1.0 if args.quick else 10.0
    reps, nreps = (3, 1) if args.quick else (args.reps, args.numpy_reps)

    g = qtra.default_gains("smc_sat")
    c, eta, phi = (np.asarray(g[k], float) for k in ("c", "eta", "phi"))
    qtra.simulate("smc_sat", "step", duration=duration)  # warm-up (page faults, imports)
    # Interleaved, qtra's repetitions spread between the numpy loops: this
    # VM's speed drifts by tens of percent over seconds, and both sides of a
    # ratio should sample the same moments.
    ga = {k: np.asarray(v, float) for k, v in qtra.default_gains("annsmc").items()}
    q_times, n_times, r_times, a_times, an_times = [], [], [], [], []
    for i in range(nreps):
        block = reps // nreps + (i < reps % nreps)
        for _ in range(block):
            t0 = time.perf_counter()
            res = qtra.simulate("smc_sat", "step", duration=duration)
            q_times.append(time.perf_counter() - t0)
        for _ in range(block if args.annsmc or args.quick else 0):
            t0 = time.perf_counter()
            res_a = qtra.simulate("annsmc", "step", duration=duration)
            a_times.append(time.perf_counter() - t0)
        if args.rust and not args.quick:
            r_times.append(rust_time(max(block, 5)))
        t0 = time.perf_counter()
        states = numpy_loop(c, eta, phi, duration)
        n_times.append(time.perf_counter() - t0)
        if a_times:
            t0 = time.perf_counter()
            numpy_annsmc_loop(ga, duration)
            an_times.append(time.perf_counter() - t0)
    q_best, q_med, n_best, n_med = min(q_times), np.median(q_times), min(n_times), np.median(n_times)
    err = float(np.abs(states - res.state).max())
    print(f"closed loop smc_sat/step, {duration:g} s at 1 kHz ({len(res)} steps):")
    print(f"  qtra.simulate : best {q_best * 1e3:8.3f} ms  median {q_med * 1e3:8.3f} ms  ({reps} reps)")
    print(f"  numpy loop    : best {n_best * 1e3:8.1f} ms  median {n_med * 1e3:8.1f} ms  ({nreps} reps)")
    print(f"  speed-up      : {n_best / q_best:8.0f}x   (same trajectory: max |Δx| = {err:.2e})")
    if a_times:
        a_best, an_best = min(a_times), min(an_times)
        _, followed = numpy_annsmc_loop(ga, duration, follow=res_a.state)
        a_err = float(np.abs(followed - res_a.control).max())
        print(f"  annsmc        : best {a_best * 1e3:8.3f} ms: {n_best / a_best:8.0f}x the smc_sat numpy loop")
        print(f"  annsmc numpy  : best {an_best * 1e3:8.1f} ms: {an_best / a_best:8.0f}x   "
              f"(fed qtra's states: max |Δu| = {a_err:.2e} N·m)")
    if args.many or args.quick:
        per_numpy = n_best / len(res)
        runs = 16 if args.quick else 256
        for law in ("smc_sat", "annsmc"):
            def many(law=law):
                return qtra.simulate_many(law, "step", duration=duration, seeds=range(runs), after=0.0)

            many()
            m_best, m_med, _ = best_of(many, 3 if args.quick else 5)
            per = m_best / (runs * len(res))
            print(f"  simulate_many : {law:8s} {runs} runs, best {per * 1e9:6.1f} ns/step  median "
                  f"{m_med / (runs * len(res)) * 1e9:6.1f} ns/step: {per_numpy / per:8.0f}x the numpy loop per step")
    if r_times and None not in r_times:
        r = min(r_times)
        print(f"  rust runner   : best {r * 1e3:8.3f} ms  (examples/time_run, {len(r_times)} blocks between the above)")
        print(f"  python / rust : {q_best / r:8.3f}x  (qtra.simulate best over runner::run best)")
    if err > 1e-9:
        raise SystemExit(f"numpy loop and qtra disagree by {err:.3e} rad")
    if a_times and a_err > 1e-12:
        raise SystemExit(f"annsmc numpy law and qtra disagree by {a_err:.3e} N·m")


if __name__ == "__main__":
    main()
