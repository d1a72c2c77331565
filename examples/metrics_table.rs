//! Prints the `docs/MODEL.md` §7 metrics of every controller on every scenario of
//! the nominal plant with the shipped (M-CBDCS-tuned) gains of
//! `crates/qtra-shipped/tuned.json`: `cargo run --release --example metrics_table`.
//!
//! `-- --plant rigid_body` flies the rigid-body plant of `docs/MODEL.md` §3
//! instead (actuators behind control allocation), `-- --plant both` puts the
//! two plants' rows side by side. `-- --allocator socp` flies the rigid body
//! on the SOCP allocator instead of the fast one (`fast`, the default); with
//! `--allocator` the output ends with how many steps of each rigid-body run
//! fell back to the fast allocator. `--markdown` prints instead the README's
//! Results tables (`qtra::results`) with their markers, and
//! `--update-readme` rewrites every generated block of README.md and
//! BENCHMARKS.md (`tests/readme_results.rs` checks that the committed ones
//! are fresh).

use qtra::alloc::AllocatorKind;
use qtra::core::closed_loop::{Sample, Sink};
use qtra::core::prelude::*;

fn main() -> Result<(), Error> {
    let args: Vec<String> = std::env::args().collect();
    if args.iter().any(|a| a == "--update-readme") {
        let fresh = qtra::results::generate()?;
        for (file, blocks) in [("README.md", &fresh.readme), ("BENCHMARKS.md", &fresh.benchmarks)] {
            let path = format!("{}/{file}", env!("CARGO_MANIFEST_DIR"));
            let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read {path}: {e}"));
            let text = qtra::results::apply_blocks(&text, blocks).unwrap_or_else(|e| panic!("{path}: {e}"));
            std::fs::write(&path, text).unwrap_or_else(|e| panic!("cannot write {path}: {e}"));
        }
        return Ok(());
    }
    let plants: Vec<PlantKind> = match args.iter().position(|a| a == "--plant").and_then(|i| args.get(i + 1)) {
        None => vec![PlantKind::Nominal],
        Some(name) if name == "both" => PlantKind::ALL.to_vec(),
        Some(name) => vec![PlantKind::from_name(name)
            .ok_or(Error::UnknownName { arg: "plant", expected: "nominal, rigid_body, both" })?],
    };
    if args.iter().any(|a| a == "--markdown") {
        for &plant in &plants {
            let (open, close) = qtra::results::markers(plant);
            println!("{open}\n{}{close}", qtra::results::readme_table(plant)?);
        }
        return Ok(());
    }
    let allocator = match args.iter().position(|a| a == "--allocator").map(|i| args.get(i + 1)) {
        None => None,
        Some(name) => Some(
            name.and_then(|n| AllocatorKind::from_name(n))
                .ok_or(Error::UnknownName { arg: "allocator", expected: "fast, socp" })?,
        ),
    };
    let params = Params::default();
    let mut fallbacks: Vec<(ControllerKind, ScenarioKind, usize)> = vec![];
    let config = SimConfig::default();
    let shown = [
        "settling_time",
        "overshoot",
        "steady_state_error",
        "iae",
        "rms_error_after_1s",
        "max_tracking_error_pct",
        "chattering",
    ];
    for kind in ScenarioKind::ALL {
        let scenario = Scenario::new(kind);
        println!("\n## {} (values: roll / pitch / yaw)\n", kind.name());
        print!("| controller |{}", if plants.len() > 1 { " plant |" } else { "" });
        for m in shown {
            print!(" {m} |");
        }
        println!();
        println!("|---|{}", "---|".repeat(shown.len() + usize::from(plants.len() > 1)));
        for ck in ControllerKind::ALL {
            for &pk in &plants {
                // The allocator flies the rigid body; the nominal plant has none.
                let which = if pk == PlantKind::RigidBody { allocator } else { None };
                let plant = qtra::alloc::plant(pk, which, &params, &scenario)?;
                let controller = qtra::tune::shipped_gains(ck).build(&params.inertia)?;
                let mut sim = Simulation::new(controller, plant, scenario, &params, config)?;
                let mut sink = (MetricsAccumulator::new(&scenario, config.dt, sim.steps()), Fallbacks(0));
                sim.run(&mut sink);
                let m = sink.0.finish();
                if pk == PlantKind::RigidBody {
                    fallbacks.push((ck, kind, sink.1 .0));
                }
                print!("| {} |", ck.name());
                if plants.len() > 1 {
                    print!(" {} |", pk.name());
                }
                for name in shown {
                    let v = m.get(name).expect("known metric");
                    print!(" {:.3e} / {:.3e} / {:.3e} |", v[0], v[1], v[2]);
                }
                println!();
            }
        }
    }
    // Asked for with --allocator only: without it the output is the table alone.
    if let (Some(allocator), false) = (allocator, fallbacks.is_empty()) {
        let name = allocator.name();
        let total: usize = fallbacks.iter().map(|f| f.2).sum();
        println!("\n## allocation fallbacks on rigid_body ({name}): {total} steps in all\n");
        println!("| controller | scenario | fallback steps |\n|---|---|---|");
        for (ck, sk, n) in fallbacks {
            println!("| {} | {} | {n} |", ck.name(), sk.name());
        }
    }
    Ok(())
}

/// Counts the steps whose allocation fell back to the fast allocator.
struct Fallbacks(usize);

impl Sink for Fallbacks {
    fn record(&mut self, s: &Sample) {
        if s.actuators.is_some_and(|a| a.status == AllocStatus::Fallback) {
            self.0 += 1;
        }
    }
}
