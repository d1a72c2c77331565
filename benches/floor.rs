//! The floor: a fixed amount of control-loop work for instruction counting
//! under `valgrind --tool=callgrind` (repeatable on a shared machine, where
//! wall time is not), driven by `scripts/bench_floor.sh`.
//!
//! Each kind of work sits in its own `#[inline(never)]` function so that
//! `--toggle-collect=` counts exactly it:
//!
//! - `floor_steps`: N whole `Simulation::step`s (controller + RK4 + §4);
//! - `floor_updates`: N controller updates alone;
//! - `floor_rk4`: N RK4 steps of the nominal plant alone.
//!
//! `floor --controller smc_sat --steps 10000` (defaults) on Case 1 (`step`),
//! or `--scenario disturbance`. Without valgrind it also prints wall-clock
//! ns per call, for the instructions-per-cycle estimate.

mod common;

use std::hint::black_box;
use std::time::Instant;

use qtra::core::prelude::*;

fn arg(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1).cloned())
}

#[inline(never)]
fn floor_steps(sim: &mut Simulation<AnyController, NominalPlant>, n: usize) {
    for _ in 0..n {
        black_box(sim.step());
    }
}

#[inline(never)]
fn floor_updates(c: &mut AnyController, inputs: &[(State, RefSample)]) {
    for (y, r) in inputs {
        black_box(c.update(black_box(y), r, 1e-3));
    }
}

#[inline(never)]
fn floor_rk4(p: &mut NominalPlant, n: usize) {
    let u = Vec3::new(1.0, -0.5, 0.2);
    for k in 0..n {
        p.step(k as f64 * 1e-3, black_box(&u), 1e-3);
    }
    black_box(p.attitude());
}

fn main() {
    let name = arg("--controller").unwrap_or_else(|| "smc_sat".into());
    let kind = ControllerKind::from_name(&name).unwrap_or_else(|| panic!("unknown controller {name}"));
    let scenario_name = arg("--scenario").unwrap_or_else(|| "step".into());
    let scenario = Scenario::by_name(&scenario_name).unwrap_or_else(|| panic!("unknown scenario {scenario_name}"));
    let n: usize = arg("--steps").map(|s| s.parse().expect("--steps N")).unwrap_or(10_000);
    let params = Params::default();

    // The closed loop's own inputs, recorded first (outside every counted function).
    let mut sim = common::simulation(kind, scenario, n as f64 * 1e-3);
    let mut inputs = Vec::with_capacity(n);
    while let Some(s) = sim.step() {
        inputs.push((s.y, s.reference));
    }

    let mut sim = common::simulation(kind, scenario, n as f64 * 1e-3);
    let t0 = Instant::now();
    floor_steps(&mut sim, n);
    let steps_ns = t0.elapsed().as_nanos() as f64 / n as f64;

    let mut c = AnyGains::default_for(kind).build(&params.inertia).unwrap();
    let t0 = Instant::now();
    floor_updates(&mut c, &inputs);
    let updates_ns = t0.elapsed().as_nanos() as f64 / n as f64;

    let mut p = NominalPlant::new(&params, &scenario).unwrap();
    let t0 = Instant::now();
    floor_rk4(&mut p, n);
    let rk4_ns = t0.elapsed().as_nanos() as f64 / n as f64;

    println!(
        "{name} on {scenario_name}, {n} calls each: step {steps_ns:.1} ns, update {updates_ns:.1} ns, rk4 {rk4_ns:.1} ns"
    );
}
