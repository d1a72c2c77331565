//! A control law written outside the core, flown through every part of qtra
//! with no edit to any of them: every law of `examples/laws/` (today the
//! PD + feed-forward law of `docs/ADDING_A_CONTROLLER.md`) on the paper's
//! four cases through `Simulation` and the metrics, logged as MCAP, tuned
//! with M-CBDCS over its declared search ranges, and compared with ANNSMC.
//!
//! ```text
//! cargo run --release --example own_controller -- [OUT_DIR] [EVALUATIONS]
//! ```
//!
//! Defaults: `results/own_controller`, 240 evaluations (the shipped gains
//! used 2400). The control-loop bench times the same laws:
//! `cargo bench --bench control_loop -- pd_feedforward`.

#[path = "laws/mod.rs"]
mod laws;

use std::path::PathBuf;

use qtra::core::controller::{ControllerKind, GainSet, Law};
use qtra::core::metrics::Metrics;
use qtra::core::prelude::*;
use qtra::core::runner::{run, run_metrics};
use qtra::mcap::{write_run, RunInfo};
use qtra::tune::tuning::{tune_with, ClosedLoopCost, GainSpace};
use qtra::tune::{Budget, Method};

/// Headline metric of each case, worst channel (`docs/MODEL.md` §7).
const HEADLINE: [(ScenarioKind, &str); 4] = [
    (ScenarioKind::Step, "settling_time"),
    (ScenarioKind::Noise, "rms_error_after_1s"),
    (ScenarioKind::Disturbance, "iae"),
    (ScenarioKind::Tracking, "max_tracking_error_pct"),
];

fn metrics<G: GainSet>(gains: &G, kind: ScenarioKind) -> Result<Metrics, Error> {
    let params = Params::default();
    let scenario = Scenario::new(kind);
    let plant = NominalPlant::new(&params, &scenario)?;
    run_metrics(gains.build(&params.inertia)?, plant, &scenario, &params, SimConfig::default())
}

fn row<G: GainSet>(name: &str, gains: &G) -> Result<String, Error> {
    let mut cells = vec![name.to_string()];
    for (kind, metric) in HEADLINE {
        let v = metrics(gains, kind)?.get(metric).unwrap_or([f64::NAN; 3]);
        // NaN (never settled) wins over any number.
        let worst = v.iter().fold(0.0f64, |m, x| if x.is_nan() || m.is_nan() { f64::NAN } else { m.max(*x) });
        cells.push(format!("{worst:.4}"));
    }
    Ok(format!("| {} |", cells.join(" | ")))
}

struct Fly {
    out: PathBuf,
    evaluations: usize,
    result: Result<(), Box<dyn std::error::Error>>,
}

impl Fly {
    fn fly<L: Law>(&self) -> Result<(), Box<dyn std::error::Error>> {
        let params = Params::default();
        let defaults = L::Gains::default();

        // Simulation + MCAP log, every case.
        for kind in ScenarioKind::ALL {
            let scenario = Scenario::new(kind);
            let config = SimConfig::default();
            let plant = NominalPlant::new(&params, &scenario)?;
            let traj = run(L::new(defaults, &params.inertia)?, plant, &scenario, &params, config)?;
            let info = RunInfo::new(L::NAME, kind.name(), "nominal", &config).with_gains(&defaults);
            let path = self.out.join(format!("{}_{}.mcap", L::NAME, kind.name()));
            write_run(&path, &traj, &info)?;
        }

        // M-CBDCS over the law's declared search ranges.
        let cases = [ScenarioKind::Step, ScenarioKind::Disturbance];
        let cost = ClosedLoopCost::new(GainSpace::over(defaults)?, &cases)?;
        let tuned = tune_with(&cost, Method::default(), Budget::evaluations(self.evaluations), 0, None, Vec::new())?;
        println!(
            "{}: {} tunable coordinates ({}); cost {:.4} -> {:.4} in {} evaluations",
            L::NAME,
            cost.space().dim(),
            cost.space().names().join(", "),
            tuned.default_cost.total,
            tuned.cost.total,
            tuned.run.evaluations
        );

        println!("\n| controller | step: settling s | noise: RMS after 1 s, rad | disturbance: IAE, rad·s | tracking: max error % |");
        println!("|---|---|---|---|---|");
        println!("{}", row(&format!("{} (defaults)", L::NAME), &defaults)?);
        println!("{}", row(&format!("{} (tuned)", L::NAME), &tuned.gains)?);
        println!("{}", row("annsmc (shipped)", &qtra::tune::shipped_gains(ControllerKind::Annsmc))?);
        println!("\nlogs: {}/{}_*.mcap", self.out.display(), L::NAME);
        Ok(())
    }
}

impl laws::Visit for Fly {
    fn visit<L: Law>(&mut self) {
        if self.result.is_ok() {
            self.result = self.fly::<L>();
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().unwrap_or_else(|| "results/own_controller".into()));
    let evaluations: usize = args.next().map(|a| a.parse()).transpose()?.unwrap_or(240);
    std::fs::create_dir_all(&out)?;
    let mut fly = Fly { out, evaluations, result: Ok(()) };
    laws::for_each(&mut fly);
    fly.result
}
