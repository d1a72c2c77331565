//! Monte-Carlo throughput of the batch engine (`qtra_sim::run_batch`, what
//! `qtra.simulate_many` runs): 256 runs × 10 s at 1 kHz of the noise case on
//! the nominal plant, each with its own seed and inertia scale, on pools of
//! 1 and 2 threads; closed-loop steps per second, best of 3.
//! `cargo bench --bench batch`; results in `BENCHMARKS.md`.

use std::time::Instant;

use qtra::core::controller::ControllerKind;
use qtra::core::plant::{AnyPlant, PlantKind};
use qtra::core::prelude::*;
use qtra::sim::{run_batch, RunSpec};

const RUNS: usize = 256;

fn main() {
    let params = Params::default();
    let base = Scenario::new(ScenarioKind::Noise);
    let config = SimConfig::default();
    let steps = (RUNS * config.steps()) as f64;
    let spec = |i: usize| RunSpec {
        scenario: Scenario { plant_inertia_scale: 0.8 + 0.4 * (i as f64 / RUNS as f64), ..base },
        config: SimConfig { seed: i as u64, ..config },
    };
    for plant in PlantKind::ALL {
        for kind in ControllerKind::ALL {
            let gains = qtra::shipped::shipped_gains(kind);
            let mut line = format!("{:>10} {:>8}", plant.name(), kind.name());
            for threads in [1, 2] {
                let best = (0..3)
                    .map(|_| {
                        let t = Instant::now();
                        let r = run_batch(
                            || gains.build(&params.inertia),
                            &params,
                            RUNS,
                            spec,
                            |p, s| AnyPlant::new(plant, p, s),
                            3.0,
                            Some(threads),
                        )
                        .expect("batch runs");
                        std::hint::black_box(r);
                        t.elapsed().as_secs_f64()
                    })
                    .fold(f64::INFINITY, f64::min);
                line += &format!("  {threads} thread(s): {:6.2} M steps/s", steps / best / 1e6);
            }
            println!("{line}");
        }
    }
}
