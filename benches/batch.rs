//! Monte-Carlo throughput of the batch engine (`qtra.simulate_many`'s):
//! 256 runs × 10 s at 1 kHz of the noise case, each with its own seed and
//! inertia scale, on pools of 1 and 2 threads; closed-loop steps per
//! second, best of 3. On the nominal plant every engine of
//! `qtra_sim::lanes` (the scalar loop, lanes on baseline x86-64, lanes on
//! AVX2 where the CPU has it), with each one's ratio to the scalar loop of
//! the same run; the rigid body runs the scalar loop (`run_batch`).
//! Then the scaling sweep (unless filtered): smc_sat and annsmc, 4 … 1024
//! runs × 2 s, 1 and 2 threads, the scalar loop against the best lane
//! engine, written to `target/qtra-bench/batch.json` (plotted by
//! `scripts/bench_plot.py`).
//! `cargo bench --bench batch [-- LAW… PLANT… ENGINE…] [--quick]`; results in `BENCHMARKS.md`.

use std::time::Instant;

use serde_json::json;

use qtra::core::controller::ControllerKind;
use qtra::core::plant::{AnyPlant, PlantKind};
use qtra::core::prelude::*;
use qtra::sim::lanes::{lane_kernel, run_nominal_batch_with, Engine, Isa};
use qtra::sim::{run_batch, RunSpec};

mod common;

const RUNS: usize = 256;

fn main() {
    // Optional filters: law and plant names.
    let args: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with('-')).collect();
    let picked = |name: &str, all: &[&str]| {
        let asked: Vec<&String> = args.iter().filter(|a| all.contains(&a.as_str())).collect();
        asked.is_empty() || asked.iter().any(|a| *a == name)
    };
    let laws: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
    let plants: Vec<&str> = PlantKind::ALL.iter().map(|p| p.name()).collect();
    let params = Params::default();
    let base = Scenario::new(ScenarioKind::Noise);
    let config = SimConfig::default();
    let steps = (RUNS * config.steps()) as f64;
    let spec = |i: usize| RunSpec {
        scenario: Scenario { plant_inertia_scale: 0.8 + 0.4 * (i as f64 / RUNS as f64), ..base },
        config: SimConfig { seed: i as u64, ..config },
    };
    let best_of_3 = |f: &dyn Fn()| {
        (0..3)
            .map(|_| {
                let t = Instant::now();
                f();
                t.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let mut engines = vec![("scalar", Engine::Scalar), ("lanes-sse2", Engine::Lanes(Isa::Baseline))];
    if Isa::detect() == Isa::Avx2 {
        engines.push(("lanes-avx2", Engine::Lanes(Isa::Avx2)));
    }
    let names: Vec<&str> = engines.iter().map(|e| e.0).collect();
    // The scalar loop always runs: the ratios are against it.
    engines.retain(|(name, _)| *name == "scalar" || picked(name, &names));
    println!("{:>10} {:>8} {:>11}  1 thread              2 threads", "plant", "law", "engine");
    for kind in ControllerKind::ALL.into_iter().filter(|k| picked(k.name(), &laws)) {
        let gains = qtra::shipped::shipped_gains(kind);
        for plant in PlantKind::ALL.into_iter().filter(|p| picked(p.name(), &plants)) {
            let nominal = plant == PlantKind::Nominal;
            let mut scalar = [0.0; 2];
            for (name, engine) in &engines {
                if *engine != Engine::Scalar && !(nominal && lane_kernel(kind)) {
                    continue;
                }
                let mut line = format!("{:>10} {:>8} {:>11}", plant.name(), kind.name(), name);
                for (j, threads) in [1, 2].into_iter().enumerate() {
                    let run = || {
                        let r = if nominal {
                            run_nominal_batch_with(
                                *engine,
                                &gains,
                                &params.inertia,
                                &params,
                                RUNS,
                                spec,
                                3.0,
                                Some(threads),
                            )
                        } else {
                            let plant = |p: &Params, s: &Scenario| AnyPlant::new(plant, p, s);
                            run_batch(|| gains.build(&params.inertia), &params, RUNS, spec, plant, 3.0, Some(threads))
                        };
                        std::hint::black_box(r.expect("batch runs"));
                    };
                    let rate = steps / best_of_3(&run) / 1e6;
                    if *engine == Engine::Scalar {
                        scalar[j] = rate;
                        line += &format!("  {rate:6.2} M steps/s       ");
                    } else {
                        line += &format!("  {rate:6.2} M steps/s {:4.1}×", rate / scalar[j]);
                    }
                }
                println!("{line}");
            }
        }
    }
    if !args.is_empty() {
        return;
    }
    // How the throughput grows with runs and threads.
    let mut sweep = Vec::new();
    let runs: &[usize] = if common::quick() { &[4, 64] } else { &[4, 16, 64, 256, 1024] };
    for kind in [ControllerKind::SmcSat, ControllerKind::Annsmc] {
        let gains = qtra::shipped::shipped_gains(kind);
        for &n in runs {
            let config = SimConfig { duration: 2.0, ..config };
            let spec = |i: usize| RunSpec {
                scenario: Scenario { plant_inertia_scale: 0.8 + 0.4 * (i as f64 / n as f64), ..base },
                config: SimConfig { seed: i as u64, ..config },
            };
            for (name, engine) in [("scalar", Engine::Scalar), ("lanes", Engine::best())] {
                for threads in [1, 2] {
                    let run = || {
                        let r = run_nominal_batch_with(
                            engine,
                            &gains,
                            &params.inertia,
                            &params,
                            n,
                            spec,
                            1.0,
                            Some(threads),
                        );
                        std::hint::black_box(r.expect("batch runs"));
                    };
                    let rate = (n * config.steps()) as f64 / best_of_3(&run);
                    println!(
                        "sweep {:>8} {n:>5} runs {name:>7} {threads} thread(s): {:6.2} M steps/s",
                        kind.name(),
                        rate / 1e6
                    );
                    sweep.push(
                        json!({ "controller": kind.name(), "runs": n, "engine": name, "isa": format!("{engine:?}"),
                        "threads": threads, "steps_per_s": rate }),
                    );
                }
            }
        }
    }
    common::write_json(
        "batch.json",
        &json!({ "bench": "batch", "machine": common::machine(), "duration_s": 2.0, "sweep": sweep }),
    );
}
