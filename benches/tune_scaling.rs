//! How M-CBDCS tuning time grows, as JSON for `scripts/bench_plot.py`:
//! time per iteration against particles (10 … 160, 4 communities),
//! against communities (1 … 8, 40 particles), and the speed-up from 1 to 2
//! threads, on the closed-loop problem of `common::tuning_problem`
//! (0.5 s / 1 kHz smc_sat run per cost).
//!
//! Time per iteration is the difference of a 25- and a 5-iteration run
//! divided by 20, which removes the start-up (pool, initial population);
//! each run length's minimum over the repetitions (the least disturbed run
//! of a shared machine); after each run the bench idles as long as the run
//! took (see `run_time`). Parallel efficiency = t₁ / (threads · t_threads).
//!
//! `cargo bench --bench tune_scaling` (`-- --quick`: 1 repetition).

mod common;

use std::time::Instant;

use qtra::tune::{minimize, Budget, McbdcsSettings, Method};
use serde_json::{json, Value};

fn run_time(particles: usize, communities: usize, threads: usize, iterations: usize) -> f64 {
    let problem = common::tuning_problem(0.5);
    let method = Method::Mcbdcs(McbdcsSettings { particles, communities, ..McbdcsSettings::default() });
    let budget = Budget { iterations, evaluations: usize::MAX, ..Budget::default() };
    let t0 = Instant::now();
    let r = minimize(&problem, method, budget, 0, Some(threads)).unwrap();
    std::hint::black_box(r.fun);
    let t = t0.elapsed();
    // Idle as long as the run took: under SCHED_FIFO a busy process would
    // exceed the kernel's real-time budget (95 % of each second) and be
    // stopped for 50 ms in the middle of some run.
    std::thread::sleep(t);
    t.as_secs_f64()
}

/// Seconds per iteration: (min T₂₅ − min T₅) / 20 over `reps` runs of each.
fn per_iteration(particles: usize, communities: usize, threads: usize, reps: usize) -> f64 {
    let best = |iterations| {
        (0..reps).map(|_| run_time(particles, communities, threads, iterations)).fold(f64::INFINITY, f64::min)
    };
    (best(25) - best(5)) / 20.0
}

fn point(particles: usize, communities: usize, threads: usize, reps: usize) -> Value {
    let s = per_iteration(particles, communities, threads, reps);
    println!(
        "particles {particles:>3} communities {communities} threads {threads}: {:>8.2} ms per iteration ({:.1} µs per evaluation)",
        s * 1e3,
        s * 1e6 / particles as f64
    );
    json!({ "particles": particles, "communities": communities, "threads": threads, "s_per_iteration": s })
}

fn main() {
    let reps = if common::quick() { 1 } else { 5 };
    let particles: Vec<Value> = [10, 20, 40, 80, 160].iter().map(|&p| point(p, 4, 1, reps)).collect();
    let communities: Vec<Value> = [1, 2, 4, 8].iter().map(|&q| point(40, q, 1, reps)).collect();
    let mut threads = Vec::new();
    for (p, q) in [(40, 4), (80, 8)] {
        let t1 = per_iteration(p, q, 1, reps);
        let t2 = per_iteration(p, q, 2, reps);
        let (speedup, efficiency) = (t1 / t2, t1 / (2.0 * t2));
        println!("particles {p} communities {q}: 1 thread {:.2} ms, 2 threads {:.2} ms per iteration: speed-up {speedup:.2}, efficiency {:.0} %",
            t1 * 1e3, t2 * 1e3, efficiency * 100.0);
        threads.push(json!({ "particles": p, "communities": q, "s_per_iteration_1": t1, "s_per_iteration_2": t2,
            "speedup": speedup, "efficiency": efficiency }));
    }
    common::write_json(
        "tune_scaling.json",
        &json!({ "bench": "tune_scaling", "cost": "0.5 s smc_sat closed loop, Case 1", "machine": common::machine(),
            "particles": particles, "communities": communities, "threads": threads }),
    );
}
