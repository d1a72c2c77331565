//! Prints the `MODEL.md` §7 metrics of every controller on every scenario of
//! the nominal plant: `cargo run --release --example metrics_table`.

use qtra::core::controller::AnyController;
use qtra::core::prelude::*;
use qtra::core::runner::run_metrics;

fn controller(kind: ControllerKind, params: &Params) -> Result<AnyController, Error> {
    let i = &params.inertia;
    Ok(match kind {
        ControllerKind::Dipid => AnyController::Dipid(Dipid::new(DipidGains::default(), i)?),
        ControllerKind::Smc => AnyController::Smc(Smc::new(SmcGains::default(), i)?),
        ControllerKind::SmcSat => AnyController::SmcSat(SmcSat::new(SmcSatGains::default(), i)?),
        ControllerKind::Stsmc => AnyController::Stsmc(Stsmc::new(StsmcGains::default(), i)?),
    })
}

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
            let m = run_metrics(controller(ck, &params)?, plant, &scenario, &params, config)?;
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
