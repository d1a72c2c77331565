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
//! ns per call, for the instructions-per-cycle estimate; `floor --clock`
//! estimates the core clock from a chain of dependent adds.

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
fn floor_rk4(p: &mut NominalPlant, scenario: &Scenario, n: usize) {
    let u = Vec3::new(1.0, -0.5, 0.2);
    for k in 0..n {
        let t = k as f64 * 1e-3;
        p.step(t, black_box(&u), 1e-3, &scenario.disturbance.stages(k, t, 1e-3));
    }
    black_box(p.attitude());
}

/// The core clock, estimated from a chain of dependent integer adds (one
/// cycle each on every x86 core since the P6): cycles per ns = GHz. There is
/// no cycle counter under this VM (`perf stat` reports "not supported").
#[cfg(target_arch = "x86_64")]
fn clock_ghz() -> f64 {
    let chain = |n: u64| {
        let mut x = 0u64;
        let one = black_box(1u64);
        let t0 = Instant::now();
        for _ in 0..n {
            // 100 register-register adds, each depending on the previous one
            // (an add of an immediate can be folded at rename on recent cores).
            unsafe {
                core::arch::asm!(
                    ".rept 100", "add {x}, {one}", ".endr",
                    x = inout(reg) x,
                    one = in(reg) one,
                    options(nomem, nostack),
                );
            }
        }
        black_box(x);
        t0.elapsed().as_nanos() as f64
    };
    let n = 2_000_000;
    let best = (0..7).map(|_| chain(n)).fold(f64::INFINITY, f64::min);
    (n * 100) as f64 / best
}

#[cfg(not(target_arch = "x86_64"))]
fn clock_ghz() -> f64 {
    f64::NAN
}

fn main() {
    if std::env::args().any(|a| a == "--clock") {
        println!("clock ≈ {:.2} GHz (dependent-add chain, best of 7)", clock_ghz());
        return;
    }
    if std::env::args().any(|a| a == "--list") {
        // For scripts/bench_floor.sh: every registered controller.
        let names: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
        println!("{}", names.join(" "));
        return;
    }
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
    floor_rk4(&mut p, &scenario, n);
    let rk4_ns = t0.elapsed().as_nanos() as f64 / n as f64;

    println!(
        "{name} on {scenario_name}, {n} calls each: step {steps_ns:.1} ns, update {updates_ns:.1} ns, rk4 {rk4_ns:.1} ns"
    );
}
