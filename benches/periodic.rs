//! The loop as a flight computer runs it: one closed-loop step per 1 ms
//! period, the thread sleeping until each period's start — so the figure
//! that matters is whether each step is *done before the next period
//! begins*, wake-up jitter of the OS included.
//!
//! annsmc and smc_sat on Case 3, 10⁴ periods (10 s of wall time) each.
//! Per period: the wake-up lateness (actual start − scheduled start), the
//! step's compute time, and the completion time (lateness + compute)
//! against the 1 ms budget; a period misses when its step completes after
//! the next period's start. Scheduled starts are absolute (t₀ + k·1 ms), so
//! lateness never accumulates.
//!
//! `cargo bench --bench periodic` (shared), or `chrt -f 1 taskset -c 1
//! <binary>`; `-- --quick` for 10³ periods. Writes `periodic_<policy>.json`.

mod common;

use std::hint::black_box;
use std::time::{Duration, Instant};

use hdrhistogram::Histogram;
use qtra::core::prelude::*;
use serde_json::{json, Value};

const PERIOD: Duration = Duration::from_millis(1);

fn quantiles(name: &str, v: &[u64]) -> Value {
    let mut h = Histogram::<u64>::new_with_bounds(1, 10_000_000_000, 3).unwrap();
    for &x in v {
        h.saturating_record(x);
    }
    let q = |p: f64| h.value_at_quantile(p);
    json!({ "what": name, "p50_ns": q(0.5), "p99_ns": q(0.99), "p99_9_ns": q(0.999), "max_ns": h.max() })
}

fn run(kind: ControllerKind, periods: usize) -> Value {
    let mut sim = common::simulation(kind, Scenario::new(ScenarioKind::Disturbance), periods as f64 * 1e-3);
    let (mut late, mut compute, mut done) =
        (Vec::with_capacity(periods), Vec::with_capacity(periods), Vec::with_capacity(periods));
    let mut misses = 0usize;
    let t0 = Instant::now() + PERIOD;
    for k in 0..periods {
        let start = t0 + PERIOD * k as u32;
        let now = Instant::now();
        if start > now {
            std::thread::sleep(start - now);
        }
        let woke = Instant::now();
        black_box(sim.step());
        let end = Instant::now();
        late.push(woke.saturating_duration_since(start).as_nanos() as u64);
        compute.push((end - woke).as_nanos() as u64);
        let completion = end.saturating_duration_since(start);
        done.push(completion.as_nanos() as u64);
        if completion > PERIOD {
            misses += 1;
        }
    }
    let r = json!({
        "controller": kind.name(), "periods": periods, "deadline_misses": misses,
        "lateness": quantiles("wake-up lateness", &late),
        "compute": quantiles("step compute", &compute),
        "completion": quantiles("completion after period start", &done),
    });
    println!(
        "{:<8} {periods} periods: wake-up lateness p50 {} µs p99.9 {} µs max {} µs; compute p50 {} ns; misses {misses}",
        kind.name(),
        r["lateness"]["p50_ns"].as_u64().unwrap() / 1000,
        r["lateness"]["p99_9_ns"].as_u64().unwrap() / 1000,
        r["lateness"]["max_ns"].as_u64().unwrap() / 1000,
        r["compute"]["p50_ns"]
    );
    r
}

fn main() {
    let periods = if common::quick() { 1_000 } else { 10_000 };
    let runs: Vec<Value> =
        [ControllerKind::Annsmc, ControllerKind::SmcSat].into_iter().map(|k| run(k, periods)).collect();
    let policy = common::sched_policy();
    common::write_json(
        &format!("periodic_{policy}.json"),
        &json!({ "bench": "periodic", "period_ns": 1_000_000, "scenario": "disturbance", "sched_policy": policy,
            "machine": common::machine(), "runs": runs }),
    );
}
