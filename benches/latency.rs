//! Latency distribution of the control loop: every one of 10⁶ steps timed on
//! its own, against the 1 ms budget of a 1 kHz loop — real-time work is
//! judged by its tail, not its mean.
//!
//! Per controller (every entry of `ControllerKind::ALL`), on Case 3
//! (`disturbance`: the sinusoidal ℜ(t) is evaluated at all four RK4 stages,
//! the most expensive plant of the four cases):
//!
//! - `update`: the controller's `update` alone, fed the measurement and
//!   reference of its own closed loop (so branches see real data);
//! - `step`: one `Simulation::step` — measurement, reference, update, clamp,
//!   sample, RK4 of the nominal plant — the whole of `docs/MODEL.md` §4.
//!
//! Each step is bracketed by two `Instant::now()` reads (clock_gettime on
//! the TSC clocksource, no rdtsc). The timer's own cost is measured in the
//! same run as the median of 10⁶ back-to-back pairs and subtracted from
//! every sample (clamped at 0); raw figures are kept beside the corrected
//! ones. The timings go into a preallocated buffer, and a counting global
//! allocator checks that the timed loop allocated nothing; the histograms
//! (hdrhistogram, 3 significant digits) are filled afterwards. Every 2¹⁶
//! steps the loop sleeps 30 ms, untimed (see [`PAUSE_EVERY`]).
//!
//! `cargo bench --bench latency` (`-- --quick` for 10⁵ steps). Writes
//! `latency_<policy>.json` to `$QTRA_BENCH_OUT` (default
//! `target/qtra-bench`), `<policy>` being the scheduling policy the run had:
//! `other` as started, `fifo` under `chrt -f 1 taskset -c 1 <binary>` —
//! how a flight computer runs its control task, and what separates the
//! code's own tail from preemption by the other processes of the machine.

mod common;

use std::hint::black_box;
use std::time::Instant;

use hdrhistogram::Histogram;
use qtra::core::prelude::*;
use serde_json::{json, Value};

#[global_allocator]
static GLOBAL: qtra_testkit::CountingAllocator = qtra_testkit::CountingAllocator;

/// The period of a 1 kHz loop, ns.
const BUDGET_NS: u64 = 1_000_000;

/// Every this many steps the bench sleeps (untimed) for [`PAUSE`]: a busy
/// loop under SCHED_FIFO would otherwise exceed the kernel's real-time
/// budget (`sched_rt_runtime_us`, 95 % of each second) and be throttled
/// for 50 ms — an artefact a real 1 kHz task, idle between periods, never meets.
const PAUSE_EVERY: usize = 1 << 16;
/// See [`PAUSE_EVERY`].
const PAUSE: std::time::Duration = std::time::Duration::from_millis(30);

/// The untimed pause of [`PAUSE_EVERY`].
#[inline]
fn maybe_pause(k: usize) {
    if k % PAUSE_EVERY == PAUSE_EVERY - 1 {
        std::thread::sleep(PAUSE);
    }
}

/// Median cost of one `Instant::now()` pair, and its minimum, ns.
fn timer_overhead(n: usize, buf: &mut Vec<u64>) -> (u64, u64) {
    buf.clear();
    for _ in 0..n {
        let t0 = Instant::now();
        let t1 = Instant::now();
        buf.push((t1 - t0).as_nanos() as u64);
    }
    let mut sorted = buf.clone();
    sorted.sort_unstable();
    (sorted[n / 2], sorted[0])
}

/// Percentiles of one series of raw timings, with `overhead` subtracted.
fn summarize(name: &str, raw: &[u64], overhead: u64, allocations: usize) -> Value {
    let mut corrected = Histogram::<u64>::new_with_bounds(1, 10_000_000_000, 3).unwrap();
    let mut uncorrected = corrected.clone();
    for &r in raw {
        corrected.saturating_record(r.saturating_sub(overhead));
        uncorrected.saturating_record(r);
    }
    let q = |h: &Histogram<u64>, q: f64| h.value_at_quantile(q);
    // The CCDF for the plot: latency at 1 − 10^(−x), x = 0 … 6 in tenths.
    let ccdf: Vec<Value> = (0..=60)
        .map(|i| {
            let tail = 10f64.powf(-(i as f64) / 10.0);
            json!([tail, q(&corrected, 1.0 - tail)])
        })
        .collect();
    let over = raw.iter().filter(|&&r| r.saturating_sub(overhead) > BUDGET_NS).count();
    let over_10us = raw.iter().filter(|&&r| r.saturating_sub(overhead) > 10_000).count();
    println!(
        "{name:<22} p50 {:>6} ns  p99 {:>6} ns  p99.9 {:>7} ns  max {:>9} ns  (raw p50 {:>4})  >10µs {over_10us:>4}  >1ms {over}",
        q(&corrected, 0.5),
        q(&corrected, 0.99),
        q(&corrected, 0.999),
        corrected.max(),
        q(&uncorrected, 0.5)
    );
    json!({
        "name": name,
        "steps": raw.len(),
        "p50_ns": q(&corrected, 0.5),
        "p90_ns": q(&corrected, 0.9),
        "p99_ns": q(&corrected, 0.99),
        "p99_9_ns": q(&corrected, 0.999),
        "p99_99_ns": q(&corrected, 0.9999),
        "max_ns": corrected.max(),
        "mean_ns": corrected.mean(),
        "raw_p50_ns": q(&uncorrected, 0.5),
        "raw_p99_9_ns": q(&uncorrected, 0.999),
        "raw_max_ns": uncorrected.max(),
        "over_10us": over_10us,
        "over_budget": over,
        "budget_ns": BUDGET_NS,
        "budget_over_p99_9": BUDGET_NS as f64 / q(&corrected, 0.999).max(1) as f64,
        "allocations_in_loop": allocations,
        "ccdf": ccdf,
    })
}

/// Times `update` alone, with the inputs of the closed loop it drives.
fn time_update(kind: ControllerKind, scenario: &Scenario, n: usize, buf: &mut Vec<u64>) -> usize {
    let params = Params::default();
    let mut controller = AnyGains::default_for(kind).build(&params.inertia).unwrap();
    let mut plant = NominalPlant::new(&params, scenario).unwrap();
    let h = 1e-3;
    let warm = n / 100;
    buf.clear();
    let before = qtra_testkit::allocations();
    for k in 0..n + warm {
        let t = k as f64 * h;
        let y = plant.attitude();
        let r = scenario.reference.sample(t);
        black_box(&mut controller);
        let t0 = Instant::now();
        let raw = controller.update(black_box(&y), black_box(&r), h);
        let t1 = Instant::now();
        let u = black_box(raw).zip_map(&params.u_max, |v, m| v.clamp(-m, m));
        plant.step(t, &u, h, &scenario.disturbance.stages(k, t, h));
        if k >= warm {
            buf.push((t1 - t0).as_nanos() as u64);
        }
        maybe_pause(k);
    }
    qtra_testkit::allocations() - before
}

/// Times whole `Simulation::step`s (controller + RK4 + the rest of §4).
fn time_step(kind: ControllerKind, scenario: &Scenario, n: usize, buf: &mut Vec<u64>) -> usize {
    let warm = n / 100;
    let mut sim = common::simulation(kind, *scenario, (n + warm) as f64 * 1e-3);
    buf.clear();
    let before = qtra_testkit::allocations();
    for k in 0..n + warm {
        black_box(&mut sim);
        let t0 = Instant::now();
        let sample = sim.step();
        let t1 = Instant::now();
        black_box(sample);
        if k >= warm {
            buf.push((t1 - t0).as_nanos() as u64);
        }
        maybe_pause(k);
    }
    qtra_testkit::allocations() - before
}

fn main() {
    // A zero in "allocations_in_loop" means something only if the counter counts.
    qtra_testkit::assert_counting();
    let n = if common::quick() { 100_000 } else { 1_000_000 };
    let scenario = Scenario::new(ScenarioKind::Disturbance);
    let mut buf = Vec::with_capacity(n + n / 100);
    let (overhead, overhead_min) = timer_overhead(n, &mut buf);
    println!("{n} steps per series; Instant::now() pair: median {overhead} ns, min {overhead_min} ns (subtracted)");
    let mut series = Vec::new();
    for kind in ControllerKind::ALL {
        let allocs = time_update(kind, &scenario, n, &mut buf);
        series.push(json!({ "controller": kind.name(), "what": "update",
            "stats": summarize(&format!("{}/update", kind.name()), &buf, overhead, allocs) }));
        let allocs = time_step(kind, &scenario, n, &mut buf);
        series.push(json!({ "controller": kind.name(), "what": "step",
            "stats": summarize(&format!("{}/step", kind.name()), &buf, overhead, allocs) }));
    }
    let policy = common::sched_policy();
    common::write_json(
        &format!("latency_{policy}.json"),
        &json!({
            "bench": "latency",
            "scenario": scenario.name,
            "sched_policy": policy,
            "steps_per_series": n,
            "timer_overhead_median_ns": overhead,
            "timer_overhead_min_ns": overhead_min,
            "machine": common::machine(),
            "series": series,
        }),
    );
}
