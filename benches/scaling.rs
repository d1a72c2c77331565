//! How cost grows, written as JSON for `scripts/bench_plot.py`:
//!
//! - `rbf`: the per-step network work of the RBF controllers against the
//!   number of hidden units H = 4, 8, 16, 32, 64 (the const-generic
//!   [`Rbf<H>`] of eq (27)): forward pass h(X), Wᵀh for three channels, and
//!   the full analytic gradient (what tuning by gradient would need);
//! - `duration`: one closed-loop run (construction, N steps into the
//!   streaming metrics, `finish`) against duration 0.1 … 1000 s at 1 kHz,
//!   per controller, plus `runner::run` (which also stores the trajectory,
//!   as the Python binding does) for smc_sat.
//!
//! Timing: each point is the median over `REPS` repetitions of a batch whose
//! length makes one repetition last ≳ 2 ms, divided by the batch length.
//! Inputs change every iteration and go through `black_box`, so nothing is
//! hoisted or folded.
//!
//! `cargo bench --bench scaling` (`-- --quick` for fewer repetitions).

mod common;

use std::hint::black_box;
use std::time::Instant;

use qtra::core::prelude::*;
use qtra::core::rbf::Rbf;
use qtra::core::runner;
use serde_json::{json, Value};

/// Median of `reps` timings of `batch` calls of `f`, ns per call.
fn per_call(reps: usize, batch: usize, mut f: impl FnMut(usize)) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let t0 = Instant::now();
            for i in 0..batch {
                f(i);
            }
            t0.elapsed().as_nanos() as f64 / batch as f64
        })
        .collect();
    t.sort_by(|a, b| a.partial_cmp(b).unwrap());
    t[reps / 2]
}

/// A network of H units laid out on a grid over |s| ≤ 0.1, |ṡ| ≤ 1.
fn network<const H: usize>() -> Rbf<H> {
    let side = (H as f64).sqrt().ceil() as usize;
    let mut centers = [[0.0; 2]; H];
    for (j, c) in centers.iter_mut().enumerate() {
        let (a, b) = ((j % side) as f64 / side as f64, (j / side) as f64 / side as f64);
        *c = [0.2 * a - 0.1, 2.0 * b - 1.0];
    }
    let weights = core::array::from_fn(|j| 0.5 + 0.01 * j as f64);
    Rbf::new(centers, [0.3; H], weights).unwrap()
}

/// Three channels' forward pass and gradient at H units.
fn rbf_point<const H: usize>(reps: usize) -> Value {
    let nets = [network::<H>(), network::<H>(), network::<H>()];
    // Inputs precomputed (a trig call per input would cost as much as a unit).
    let xs: Vec<[f64; 2]> =
        (0..1024).map(|i| [0.05 * (i as f64 * 0.01).sin(), 0.5 * (i as f64 * 0.013).cos()]).collect();
    let x = |i: usize, k: usize| xs[(i + 341 * k) & 1023];
    let batch = (200_000 / H).max(1000);
    let forward = per_call(reps, batch, |i| {
        for (k, net) in nets.iter().enumerate() {
            let hid = net.hidden(black_box(&x(i, k)));
            black_box(net.output_of(&hid));
        }
    });
    let gradient = per_call(reps, batch, |i| {
        for (k, net) in nets.iter().enumerate() {
            black_box(net.gradient(black_box(&x(i, k))));
        }
    });
    println!("H = {H:>2}: forward ×3 {forward:>7.1} ns   gradient ×3 {gradient:>7.1} ns");
    json!({ "hidden_units": H, "forward_3ch_ns": forward, "gradient_3ch_ns": gradient })
}

/// One metrics-only run of `duration` s: construction, N steps, finish.
fn run_once(kind: ControllerKind, scenario: &Scenario, duration: f64) {
    let mut sim = common::simulation(kind, *scenario, duration);
    let mut m = MetricsAccumulator::new(scenario, 1e-3, sim.steps());
    sim.run(&mut m);
    black_box(m.finish());
}

fn duration_points(reps: usize) -> Vec<Value> {
    let scenario = Scenario::new(ScenarioKind::Tracking);
    let durations: [f64; 5] = [0.1, 1.0, 10.0, 100.0, 1000.0];
    let mut out = Vec::new();
    for kind in ControllerKind::ALL {
        for &d in &durations {
            let batch = (10.0 / d).ceil() as usize;
            let ns = per_call(reps, batch, |_| run_once(kind, &scenario, d));
            let steps = (d * 1e3).round();
            println!("{:<8} {d:>7} s: {:>12.0} ns  {:>6.1} ns/step", kind.name(), ns, ns / steps);
            out.push(json!({ "controller": kind.name(), "runner": "metrics", "duration_s": d,
                "steps": steps, "total_ns": ns, "ns_per_step": ns / steps,
                "steps_per_s": steps / ns * 1e9 }));
        }
    }
    // The trajectory-storing runner (what `qtra.simulate` calls).
    let params = Params::default();
    for &d in &durations {
        let batch = (10.0 / d).ceil() as usize;
        let ns = per_call(reps, batch, |_| {
            let c = AnyGains::default_for(ControllerKind::SmcSat).build(&params.inertia).unwrap();
            let p = NominalPlant::new(&params, &scenario).unwrap();
            let cfg = SimConfig { duration: d, ..SimConfig::default() };
            black_box(runner::run(c, p, &scenario, &params, cfg).unwrap());
        });
        let steps = (d * 1e3).round();
        println!("smc_sat  {d:>7} s (runner::run, stores the trajectory): {:>6.1} ns/step", ns / steps);
        out.push(json!({ "controller": "smc_sat", "runner": "trajectory", "duration_s": d,
            "steps": steps, "total_ns": ns, "ns_per_step": ns / steps, "steps_per_s": steps / ns * 1e9 }));
    }
    out
}

fn main() {
    let reps = if common::quick() { 5 } else { 21 };
    let rbf = vec![
        rbf_point::<4>(reps),
        rbf_point::<8>(reps),
        rbf_point::<16>(reps),
        rbf_point::<32>(reps),
        rbf_point::<64>(reps),
    ];
    let duration = duration_points(if common::quick() { 3 } else { 7 });
    common::write_json(
        "scaling.json",
        &json!({ "bench": "scaling", "machine": common::machine(), "rbf": rbf, "duration": duration }),
    );
}
