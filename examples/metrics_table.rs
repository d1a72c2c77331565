//! Prints the `MODEL.md` §7 metrics of every controller on every scenario of
//! the nominal plant with the shipped (M-CBDCS-tuned) gains of
//! `data/tuned.json`: `cargo run --release --example metrics_table`.

use qtra::core::prelude::*;
use qtra::core::runner::run_metrics;

fn main() -> Result<(), Error> {
    let params = Params::default();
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
        print!("| controller |");
        for m in shown {
            print!(" {m} |");
        }
        println!();
        println!("|---|{}", "---|".repeat(shown.len()));
        for ck in ControllerKind::ALL {
            let plant = NominalPlant::new(&params, &scenario)?;
            let m =
                run_metrics(qtra::tune::shipped_gains(ck).build(&params.inertia)?, plant, &scenario, &params, config)?;
            print!("| {} |", ck.name());
            for name in shown {
                let v = m.get(name).expect("known metric");
                print!(" {:.3e} / {:.3e} / {:.3e} |", v[0], v[1], v[2]);
            }
            println!();
        }
    }
    Ok(())
}
