//! How cost grows, written as JSON for `scripts/bench_plot.py`:
//!
//! - `rbf`: the per-step network work of the RBF controllers against the
//!   number of hidden units H = 4, 8, 16, 32, 64 (the const-generic
//!   [`Rbf<H>`] of eq (27)): forward pass h(X), Wᵀh for three channels, and
//!   the full analytic gradient (what tuning by gradient would need);
//! - `units`: the const-generic controllers themselves, `Annsmc<H>` and
//!   `Cnnsmc<H>` with their default layouts, at the same H: `update` alone
//!   (fed a recorded closed loop of the same controller) and the whole
//!   closed-loop step (a 10 s Case 3 run divided by its 10⁴ steps);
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

/// `update` and closed-loop step of one controller type, ns.
fn controller_point<C: Controller + Clone>(name: &str, units: usize, controller: C, reps: usize) -> Value {
    let params = Params::default();
    let scenario = Scenario::new(ScenarioKind::Disturbance);
    let config = SimConfig::default();
    let fresh = || {
        let plant = NominalPlant::new(&params, &scenario).unwrap();
        Simulation::new(controller.clone(), plant, scenario, &params, config).unwrap()
    };
    let steps = config.steps();
    // The closed loop's own inputs, so that `update` sees real data.
    let mut inputs = Vec::with_capacity(steps);
    let mut recording = fresh();
    while let Some(s) = recording.step() {
        inputs.push((s.y, s.reference));
    }
    let mut c = controller.clone();
    let update = per_call(reps, steps, |i| {
        if i == 0 {
            c.reset();
        }
        let (y, r) = &inputs[i];
        black_box(c.update(black_box(y), r, config.dt));
    });
    let step = per_call(reps, 1, |_| {
        let mut sim = fresh();
        while let Some(s) = sim.step() {
            black_box(s);
        }
    }) / steps as f64;
    println!("{name:<7} H = {units:>2}: update {update:>7.1} ns   closed-loop step {step:>7.1} ns");
    json!({ "controller": name, "hidden_units": units, "update_ns": update, "step_ns": step })
}

fn units_point<const H: usize>(reps: usize) -> Vec<Value> {
    let inertia = Params::default().inertia;
    vec![
        controller_point("annsmc", H, Annsmc::new(AnnsmcGains::<H>::default(), &inertia).unwrap(), reps),
        controller_point("cnnsmc", H, Cnnsmc::new(CnnsmcGains::<H>::default(), &inertia).unwrap(), reps),
    ]
}

/// The primitives the RBF units and the sensor noise are made of, ns per
/// call (throughput: 1024 independent inputs; latency: each call's input is
/// the last one's output): the core's `math::exp` (what the Gaussian units
/// use), `libm::exp`, std's `f64::exp` (the platform libm), one division,
/// and a pair of Gaussian draws (`Rng::normal_pair`, what the sensor noise
/// draws, against two `Rng::normal`, libm's Box–Muller).
fn primitives(reps: usize) -> Value {
    let xs: Vec<f64> = (0..1024).map(|i| -0.02 * i as f64).collect();
    let n = xs.len();
    let core_exp = per_call(reps, 100_000, |i| {
        black_box(qtra::core::math::exp(black_box(xs[i % n])));
    });
    let libm_exp = per_call(reps, 100_000, |i| {
        black_box(libm::exp(black_box(xs[i % n])));
    });
    let chain = |f: fn(f64) -> f64| {
        let mut a = -0.5;
        per_call(reps, 100_000, move |_| {
            a = -0.5 * f(black_box(a));
        })
    };
    let (core_exp_latency, libm_exp_latency) = (chain(qtra::core::math::exp), chain(libm::exp));
    let mut rng = qtra::core::rng::Rng::new(1);
    let pair = per_call(reps, 100_000, |_| {
        black_box(rng.normal_pair());
    });
    let two_normals = per_call(reps, 100_000, |_| {
        black_box((rng.normal(), rng.normal()));
    });
    let std_exp = per_call(reps, 100_000, |i| {
        black_box(black_box(xs[i % n]).exp());
    });
    let div = per_call(reps, 100_000, |i| {
        black_box(black_box(xs[i % n]) / black_box(0.7));
    });
    let empty = per_call(reps, 100_000, |i| {
        black_box(black_box(xs[i % n]));
    });
    println!(
        "math::exp {core_exp:.1} ns (latency {core_exp_latency:.1}), libm::exp {libm_exp:.1} ns (latency \
         {libm_exp_latency:.1}), f64::exp {std_exp:.1} ns, division {div:.1} ns, empty loop {empty:.1} ns; \
         normal_pair {pair:.1} ns, two normal() {two_normals:.1} ns"
    );
    json!({ "core_exp_ns": core_exp, "core_exp_latency_ns": core_exp_latency, "libm_exp_ns": libm_exp,
            "libm_exp_latency_ns": libm_exp_latency, "std_exp_ns": std_exp, "div_ns": div, "empty_ns": empty,
            "normal_pair_ns": pair, "two_normals_ns": two_normals })
}

/// The forward pass of three H = 4 networks as the core computes it, and
/// with the two changes `BENCHMARKS.md` proposes, written out here (the
/// core is not changed): multiplying by precomputed inverse widths instead
/// of dividing, and std's `f64::exp` instead of `libm::exp`. The outputs are
/// checked to agree to 1e-12 first.
fn forward_variants(reps: usize) -> Value {
    let nets = [network::<4>(), network::<4>(), network::<4>()];
    let inv: Vec<[f64; 4]> = nets.iter().map(|n| n.widths.map(|b| 1.0 / b)).collect();
    let xs: Vec<[f64; 2]> =
        (0..1024).map(|i| [0.05 * (i as f64 * 0.01).sin(), 0.5 * (i as f64 * 0.013).cos()]).collect();
    let variant = |net: &Rbf<4>, inv: &[f64; 4], x: &[f64; 2], exp: fn(f64) -> f64| -> f64 {
        let mut y = 0.0;
        for ((c, ib), w) in net.centers.iter().zip(inv).zip(&net.weights) {
            let z0 = (x[0] - c[0]) * ib;
            let z1 = (x[1] - c[1]) * ib;
            y += w * exp(-0.5 * (z0 * z0 + z1 * z1));
        }
        y
    };
    let std_exp: fn(f64) -> f64 = f64::exp;
    let libm_exp: fn(f64) -> f64 = libm::exp;
    for x in &xs {
        for k in 0..3 {
            let core = nets[k].output(x);
            assert!((variant(&nets[k], &inv[k], x, libm_exp) - core).abs() < 1e-12);
            assert!((variant(&nets[k], &inv[k], x, std_exp) - core).abs() < 1e-12);
        }
    }
    let batch = 50_000;
    let core = per_call(reps, batch, |i| {
        for (k, net) in nets.iter().enumerate() {
            black_box(net.output(black_box(&xs[(i + 341 * k) & 1023])));
        }
    });
    let inverse = per_call(reps, batch, |i| {
        for (k, net) in nets.iter().enumerate() {
            black_box(variant(net, &inv[k], black_box(&xs[(i + 341 * k) & 1023]), libm_exp));
        }
    });
    let inverse_std = per_call(reps, batch, |i| {
        for (k, net) in nets.iter().enumerate() {
            black_box(variant(net, &inv[k], black_box(&xs[(i + 341 * k) & 1023]), std_exp));
        }
    });
    println!("H = 4 forward ×3: core {core:.1} ns, inverse widths {inverse:.1} ns, inverse widths + std exp {inverse_std:.1} ns");
    json!({ "core_ns": core, "inverse_widths_ns": inverse, "inverse_widths_std_exp_ns": inverse_std })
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
    let primitives = primitives(reps);
    let variants = forward_variants(reps);
    let rbf = vec![
        rbf_point::<4>(reps),
        rbf_point::<8>(reps),
        rbf_point::<16>(reps),
        rbf_point::<32>(reps),
        rbf_point::<64>(reps),
    ];
    let units: Vec<Value> = [
        units_point::<4>(reps),
        units_point::<8>(reps),
        units_point::<16>(reps),
        units_point::<32>(reps),
        units_point::<64>(reps),
    ]
    .concat();
    let duration = duration_points(if common::quick() { 3 } else { 7 });
    common::write_json(
        "scaling.json",
        &json!({ "bench": "scaling", "machine": common::machine(), "primitives": primitives, "forward_variants": variants, "rbf": rbf, "units": units, "duration": duration }),
    );
}
