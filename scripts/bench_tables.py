#!/usr/bin/env python3
"""Markdown tables for BENCHMARKS.md from the bench JSON (the harness-less
benches' output directory, default target/qtra-bench).

    python3 scripts/bench_tables.py [DIR]
"""

import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
D = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("QTRA_BENCH_OUT", os.path.join(ROOT, "target", "qtra-bench"))


def load(name):
    p = os.path.join(D, name)
    return json.load(open(p)) if os.path.exists(p) else None


def latency():
    for pol, label in (("fifo", "FIFO (chrt -f 1 taskset -c 1)"), ("other", "shared (SCHED_OTHER)")):
        d = load(f"latency_{pol}.json")
        if not d:
            continue
        print(f"**{label}**, load average at start {d['machine']['loadavg_at_start'].split()[0]}, "
              f"{d['steps_per_series']:,} steps per row, timer overhead {d['timer_overhead_median_ns']} ns subtracted\n")
        print("| controller | what | p50 | p99 | p99.9 | p99.99 | max (µs) | > 10 µs | > 1 ms | allocations |")
        print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
        for s in d["series"]:
            st = s["stats"]
            print(f"| {s['controller']} | {s['what']} | {st['p50_ns']} | {st['p99_ns']} | {st['p99_9_ns']} | "
                  f"{st['p99_99_ns']} | {st['max_ns'] / 1000:.0f} | {st['over_10us']} | {st['over_budget']} | "
                  f"{st['allocations_in_loop']} |")
        print()


def scaling():
    d = load("scaling.json")
    if not d:
        return
    p = d["primitives"]
    print(f"primitives: libm::exp {p['libm_exp_ns']:.1f} ns, f64::exp {p['std_exp_ns']:.1f} ns, "
          f"division {p['div_ns']:.1f} ns, empty iteration {p['empty_ns']:.1f} ns\n")
    units = {(u["controller"], u["hidden_units"]): u for u in d["units"]}
    print("| H | Rbf forward ×3 | Rbf gradient ×3 | annsmc update | annsmc step | cnnsmc update | cnnsmc step |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for r in d["rbf"]:
        h = r["hidden_units"]
        a, c = units[("annsmc", h)], units[("cnnsmc", h)]
        print(f"| {h} | {r['forward_3ch_ns']:.0f} | {r['gradient_3ch_ns']:.0f} | {a['update_ns']:.0f} | "
              f"{a['step_ns']:.0f} | {c['update_ns']:.0f} | {c['step_ns']:.0f} |")
    print("\n(ns per call)\n")
    rows = {}
    for r in d["duration"]:
        rows.setdefault((r["controller"], r["runner"]), {})[r["duration_s"]] = r
    durs = sorted({r["duration_s"] for r in d["duration"]})
    print("| controller (runner) | " + " | ".join(f"{x:g} s" for x in durs) + " | M steps/s at 1000 s |")
    print("|---|" + "---:|" * (len(durs) + 1))
    for (c, run), pts in sorted(rows.items()):
        cells = " | ".join(f"{pts[x]['ns_per_step']:.0f}" for x in durs)
        print(f"| {c} ({run}) | {cells} | {pts[durs[-1]]['steps_per_s'] / 1e6:.2f} |")
    print("\n(ns per step, Case 4 `tracking`)\n")


def tune():
    d = load("tune_scaling.json")
    if not d:
        return
    print("| particles | communities | threads | ms per iteration | µs per evaluation |")
    print("|---:|---:|---:|---:|---:|")
    for r in d["particles"] + d["communities"]:
        print(f"| {r['particles']} | {r['communities']} | {r['threads']} | {r['s_per_iteration'] * 1e3:.2f} | "
              f"{r['s_per_iteration'] * 1e6 / r['particles']:.1f} |")
    print()
    print("| particles / communities | 1 thread, ms/iter | 2 threads, ms/iter | speed-up | efficiency |")
    print("|---|---:|---:|---:|---:|")
    for r in d["threads"]:
        print(f"| {r['particles']} / {r['communities']} | {r['s_per_iteration_1'] * 1e3:.2f} | "
              f"{r['s_per_iteration_2'] * 1e3:.2f} | {r['speedup']:.2f} | {r['efficiency'] * 100:.0f} % |")
    print()


def python():
    d = load("python_compare.json")
    if not d:
        return
    runs = d["runs"]
    base = runs[d["ratio_base"]]
    print(f"ratios against `{d['ratio_base']}`; load average at start {d['loadavg_at_start'].split()[0]}\n")
    print("| run | median s | × qtra | min s | × qtra | max abs error, angles | rates |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for k, r in runs.items():
        print(f"| {k} | {r['median_s']:.4g} | {r['median_s'] / base['median_s']:.0f} | {r['min_s']:.4g} | "
              f"{r['min_s'] / base['min_s']:.0f} | {r.get('err_angle', float('nan')):.1e} | "
              f"{r.get('err_rate', float('nan')):.1e} |")
    print()


def floor():
    d = load("floor.json")
    if not d:
        return
    rows = {}
    for r in d:
        rows.setdefault((r["controller"], r["scenario"]), {})[r["what"]] = r
    print("| controller | scenario | step: instr | step: flops | update: instr | update: flops | RK4: instr | RK4: flops |")
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    for (c, s), w in rows.items():
        print(f"| {c} | {s} | {w['steps']['per_call']:.0f} | {w['steps']['flops_per_call']:.0f} | "
              f"{w['updates']['per_call']:.0f} | {w['updates']['flops_per_call']:.0f} | "
              f"{w['rk4']['per_call']:.0f} | {w['rk4']['flops_per_call']:.0f} |")
    print()


for f in (latency, scaling, tune, python, floor):
    print(f"<!-- {f.__name__} -->")
    f()
