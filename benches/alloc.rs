//! Control allocation latency: the SOCP allocator on clarabel (goal: median
//! ≤ 50 µs, p99 ≤ 150 µs, inside a 1 kHz loop's budget) and the no-heap fast
//! allocator (goal ≤ 200 ns), the quality check that on random wrenches near
//! hover the SOCP answer is never worse than the fast one (a wrench the fast
//! allocator delivers, the SOCP delivers with no more effort; otherwise no
//! worse on the SOCP's stage-1 objective), and what each costs per step of
//! the closed loop on the rigid body.
//!
//! Three parts:
//!
//! 1. A distribution pass: N wrenches near hover (Fz = m·g ± 20 %, |Mx|,
//!    |My| ≤ 6 N·m, |Mz| ≤ 3 N·m, a fixed LCG so every run sees the same
//!    ones), each SOCP solve timed on its own with `Instant` (median, p90,
//!    p99, max, and clarabel's iteration counts and statuses); the fast
//!    allocator timed in batches of 1000 calls (one call is near the timer's
//!    resolution). Also with rotor 0 failed. Writes `alloc.json` to
//!    `$QTRA_BENCH_OUT` (default `target/qtra-bench`).
//! 2. The closed loop: the shipped smc_sat and annsmc gains flying the rigid
//!    body on the step and disturbance scenarios (10 s at 1 kHz), once with
//!    the fast allocator and once with the SOCP, alternated over several
//!    rounds so that both see the same machine load; wall-clock time per
//!    step (median over the rounds), and
//!    the allocation statuses of the SOCP runs.
//! 3. criterion benchmarks of single calls (near hover, saturated, rotor 0
//!    failed), for the usual statistics.
//!
//! `cargo bench --bench alloc` (`-- --quick` for a smoke run). Wall-clock
//! times: on a shared machine the tail includes preemption; the load
//! average at the start is recorded beside the figures.

mod common;

use std::hint::black_box;
use std::time::Instant;

use criterion::Criterion;
use qtra::alloc::{AllocatorKind, SocpAllocator, SocpSettings};
use qtra::core::allocation::{AllocStatus, FastAllocator, Wrench};
use qtra::core::closed_loop::Sample;
use qtra::core::prelude::*;
use serde_json::json;

const HOVER: f64 = 6.25 * 9.81;

fn wrenches(n: usize, seed: u64) -> Vec<Wrench> {
    let mut s = seed;
    let mut next = move || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    (0..n).map(|_| Wrench::new(HOVER * (1.0 + 0.2 * next()), 6.0 * next(), 6.0 * next(), 3.0 * next())).collect()
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// CPU time this process has had (user + system), s, from /proc/self/stat
/// (10 ms ticks): over a whole pass it tells the solver's own cost apart from
/// the time other processes took the core away.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(f64::NAN);
    // Fields 14 and 15 of stat(5), counted from after the command name.
    (ticks(11) + ticks(12)) / 100.0
}

fn distribution(failed: Option<usize>, n: usize) -> serde_json::Value {
    let params = Params::default();
    let mut socp = SocpAllocator::new(&params, failed, SocpSettings::default()).unwrap();
    let fast = *socp.fast();
    let ws = wrenches(n, 7 + failed.map_or(0, |f| f as u64 + 1));
    // Warm-up (page faults, caches).
    for w in ws.iter().take(200) {
        black_box(socp.allocate(w).unwrap());
    }
    let mut times = Vec::with_capacity(n);
    let mut iterations = Vec::with_capacity(n);
    // CPU time of the SOCP solves alone (the comparison below runs apart).
    let mut cpu = 0.0;
    let (mut solved, mut saturated, mut fallback) = (0, 0, 0);
    let (mut worse, mut worst_excess) = (0usize, 0.0f64);
    let mut answers = Vec::with_capacity(n);
    let wall0 = Instant::now();
    let c0 = cpu_seconds();
    for w in &ws {
        let t0 = Instant::now();
        let a = socp.allocate(black_box(w)).unwrap();
        times.push(t0.elapsed().as_secs_f64() * 1e6);
        iterations.push(socp.info().iterations as f64);
        answers.push(a);
    }
    cpu += cpu_seconds() - c0;
    let wall = wall0.elapsed().as_secs_f64();
    for (w, a) in ws.iter().zip(&answers) {
        match a.status {
            AllocStatus::Solved => solved += 1,
            AllocStatus::Saturated => saturated += 1,
            AllocStatus::Fallback => fallback += 1,
        }
        let f = fast.allocate(w).unwrap();
        // Lexicographic, as the SOCP is built: the wrench first, then effort.
        let exact = |x: &Allocation| x.undelivered.amax() <= 1e-9 * (1.0 + w.amax());
        let effort = |x: &Allocation| (x.v - fast.preferred()).norm_squared();
        let excess = match (exact(a), exact(&f)) {
            (true, true) => (effort(a) - effort(&f)) / (1.0 + effort(&f)),
            (true, false) => 0.0,
            (false, true) => f64::INFINITY,
            (false, false) => {
                let (js, jf) = (socp.objective(&a.v, w), socp.objective(&f.v, w));
                (js - jf) / (1.0 + jf)
            }
        };
        if excess > 1e-9 {
            worse += 1;
        }
        worst_excess = worst_excess.max(excess);
    }
    times.sort_by(f64::total_cmp);
    iterations.sort_by(f64::total_cmp);
    // Fast allocator: batches of 1000 calls.
    let batches = (n / 100).max(20);
    let mut fast_ns = Vec::with_capacity(batches);
    for b in 0..batches {
        let t0 = Instant::now();
        for w in ws.iter().cycle().skip(b * 1000 % n).take(1000) {
            black_box(fast.allocate(black_box(w)).unwrap());
        }
        fast_ns.push(t0.elapsed().as_secs_f64() * 1e9 / 1000.0);
    }
    fast_ns.sort_by(f64::total_cmp);
    let label = failed.map_or("all rotors".to_string(), |f| format!("rotor {f} failed"));
    println!(
        "{label}: socp CPU-time mean {:.1} us (wall mean {:.1} us); wall median {:.1} us, p90 {:.1} us, p99 {:.1} us, max {:.1} us; iterations median {}; \
         solved {solved}, saturated {saturated}, fallback {fallback}; socp worse than fast: {worse}/{n} \
         (largest excess {worst_excess:.2e}); fast median {:.0} ns/call (batch p90 {:.0} ns)",
        cpu / n as f64 * 1e6,
        wall / n as f64 * 1e6,
        percentile(&times, 0.5),
        percentile(&times, 0.9),
        percentile(&times, 0.99),
        times[times.len() - 1],
        percentile(&iterations, 0.5),
        percentile(&fast_ns, 0.5),
        percentile(&fast_ns, 0.9),
    );
    json!({
        "failed_rotor": failed,
        "wrenches": n,
        "socp_us": {
            "cpu_mean": cpu / n as f64 * 1e6,
            "wall_mean": wall / n as f64 * 1e6,
            "median": percentile(&times, 0.5),
            "p90": percentile(&times, 0.9),
            "p99": percentile(&times, 0.99),
            "max": times[times.len() - 1],
        },
        "socp_iterations_median": percentile(&iterations, 0.5),
        "socp_iterations_max": iterations[iterations.len() - 1],
        "status": { "solved": solved, "saturated": saturated, "fallback": fallback },
        "socp_worse_than_fast": worse,
        "socp_minus_fast_objective_max": worst_excess,
        "fast_ns_per_call": { "median": percentile(&fast_ns, 0.5), "p90": percentile(&fast_ns, 0.9) },
    })
}

/// Wall-clock seconds of one 10 s closed loop of `controller` on the rigid body in
/// `scenario`, flown by `allocator`, and the count of each allocation status.
fn closed_loop(controller: ControllerKind, scenario: ScenarioKind, allocator: AllocatorKind) -> (f64, [usize; 3]) {
    let params = Params::default();
    let scenario = Scenario::new(scenario);
    let config = SimConfig::default();
    let plant = qtra::alloc::plant(PlantKind::RigidBody, Some(allocator), &params, &scenario).unwrap();
    let gains = qtra::tune::shipped_gains(controller).build(&params.inertia).unwrap();
    let mut sim = Simulation::new(gains, plant, scenario, &params, config).unwrap();
    let mut counts = [0usize; 3];
    let mut sink = |s: &Sample| {
        if let Some(a) = s.actuators {
            counts[a.status as usize] += 1;
        }
    };
    // Wall clock: a fast-allocator run is ~10 ms, the size of one CPU-time tick.
    let t0 = Instant::now();
    sim.run(&mut sink);
    (t0.elapsed().as_secs_f64(), counts)
}

fn closed_loops(rounds: usize) -> serde_json::Value {
    let mut out = vec![];
    for controller in [ControllerKind::SmcSat, ControllerKind::Annsmc] {
        for scenario in [ScenarioKind::Step, ScenarioKind::Disturbance] {
            let (mut fast, mut socp) = (vec![], vec![]);
            let mut counts = [0; 3];
            for _ in 0..rounds {
                fast.push(closed_loop(controller, scenario, AllocatorKind::Fast).0);
                let (t, c) = closed_loop(controller, scenario, AllocatorKind::Socp);
                socp.push(t);
                counts = c;
            }
            fast.sort_by(f64::total_cmp);
            socp.sort_by(f64::total_cmp);
            let steps = SimConfig::default().steps() as f64;
            let (f, s) = (percentile(&fast, 0.5) / steps * 1e6, percentile(&socp, 0.5) / steps * 1e6);
            println!(
                "closed loop {} {} on rigid_body: fast {f:.2} us/step, socp {s:.2} us/step (wall clock, median of {rounds}); \
                 socp statuses solved {}, saturated {}, fallback {}",
                controller.name(),
                scenario.name(),
                counts[0],
                counts[1],
                counts[2]
            );
            out.push(json!({
                "controller": controller.name(),
                "scenario": scenario.name(),
                "rounds": rounds,
                "fast_us_per_step": f,
                "socp_us_per_step": s,
                "socp_status": { "solved": counts[0], "saturated": counts[1], "fallback": counts[2] },
            }));
        }
    }
    json!(out)
}

fn criterion_benches(c: &mut Criterion) {
    let params = Params::default();
    let hover = Wrench::new(HOVER, 1.0, -0.5, 0.3);
    let saturated = Wrench::new(HOVER, 20.0, 0.0, 6.0);
    let mut socp = SocpAllocator::new(&params, None, SocpSettings::default()).unwrap();
    let mut socp0 = SocpAllocator::new(&params, Some(0), SocpSettings::default()).unwrap();
    let fast = FastAllocator::from_params(&params).unwrap();
    let mut fast0 = fast;
    fast0.set_failed(Some(0)).unwrap();
    let mut g = c.benchmark_group("alloc");
    g.bench_function("fast_near_hover", |b| b.iter(|| fast.allocate(black_box(&hover)).unwrap()));
    g.bench_function("fast_saturated", |b| b.iter(|| fast.allocate(black_box(&saturated)).unwrap()));
    g.bench_function("fast_rotor0_failed", |b| b.iter(|| fast0.allocate(black_box(&hover)).unwrap()));
    g.bench_function("socp_near_hover", |b| b.iter(|| socp.allocate(black_box(&hover)).unwrap()));
    g.bench_function("socp_saturated", |b| b.iter(|| socp.allocate(black_box(&saturated)).unwrap()));
    g.bench_function("socp_rotor0_failed", |b| b.iter(|| socp0.allocate(black_box(&hover)).unwrap()));
    g.finish();
}

fn main() {
    let n = if common::quick() { 2_000 } else { 20_000 };
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("load average at start: {}", load.trim());
    let runs: Vec<_> = [None, Some(0)].into_iter().map(|f| distribution(f, n)).collect();
    let loops = closed_loops(if common::quick() { 1 } else { 5 });
    common::write_json("alloc.json", &json!({ "machine": common::machine(), "runs": runs, "closed_loop": loops }));
    let mut c = if common::quick() {
        Criterion::default().sample_size(10).warm_up_time(std::time::Duration::from_millis(200))
    } else {
        Criterion::default()
    }
    .configure_from_args();
    criterion_benches(&mut c);
    c.final_summary();
}
