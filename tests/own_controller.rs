//! A law written outside the core (`examples/laws/`) flies through every
//! part of qtra with no edit to any of them: the closed loop, the metrics,
//! the MCAP writer and reader, and the tuner over its declared ranges.

#[path = "../examples/laws/mod.rs"]
mod laws;

use qtra::core::controller::{Gains, Law, ParamSet};
use qtra::core::prelude::*;
use qtra::core::runner::{run, run_metrics};
use qtra::mcap::{read_run_bytes, write_run, RunInfo};
use qtra::tune::tuning::{tune_with, ClosedLoopCost, GainSpace};
use qtra::tune::{Budget, Method};

struct Check;

impl laws::Visit for Check {
    fn visit<L: Law>(&mut self) {
        let params = Params::default();
        let gains = L::Gains::default();
        gains.validate().unwrap_or_else(|e| panic!("{}: defaults refused: {e}", L::NAME));

        // Every declared key reads and writes through the registry.
        for p in <L::Gains as Gains>::PARAMS {
            let mut g = gains;
            let v: Vec<f64> = (0..p.len()).map(|i| 1.0 + i as f64).collect();
            g.set(p.name, &v).unwrap();
            assert_eq!(g.get(p.name), Some(&v[..]), "{} {}", L::NAME, p.name);
        }

        // The closed loop holds the step of Case 1 on the nominal plant.
        let scenario = Scenario::new(ScenarioKind::Step);
        let config = SimConfig { duration: 3.0, ..SimConfig::default() };
        let plant = NominalPlant::new(&params, &scenario).unwrap();
        let m = run_metrics(L::new(gains, &params.inertia).unwrap(), plant, &scenario, &params, config).unwrap();
        let sse = m.get("steady_state_error").unwrap();
        assert!(sse.iter().all(|e| *e < 1e-3), "{}: steady-state error {sse:?}", L::NAME);

        // MCAP: written with the law's name and gains, read back the same.
        let plant = NominalPlant::new(&params, &scenario).unwrap();
        let traj = run(L::new(gains, &params.inertia).unwrap(), plant, &scenario, &params, config).unwrap();
        let info = RunInfo::new(L::NAME, "step", "nominal", &config).with_gains(&gains);
        let dir = std::env::temp_dir().join(format!("qtra-own-{}-{}", L::NAME, std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("run.mcap");
        write_run(&path, &traj, &info).unwrap();
        let (back, back_info) = read_run_bytes(&std::fs::read(&path).unwrap()).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(back_info.controller, L::NAME);
        for (i, p) in gains.params().iter().enumerate() {
            assert_eq!(back_info.gain(p.name), Some(gains.values(i)), "{} {}", L::NAME, p.name);
        }
        assert_eq!(back.len(), traj.len());

        // The tuner searches the declared ranges and does better than the
        // hand-picked defaults.
        let space = GainSpace::over(gains).unwrap();
        let declared: usize = gains.params().iter().filter(|p| p.search.is_some()).map(|p| p.len()).sum();
        assert_eq!(space.dim(), declared);
        let cost = ClosedLoopCost::new(space, &[ScenarioKind::Step]).unwrap().with_config(config).unwrap();
        let tuned = tune_with(&cost, Method::default(), Budget::evaluations(240), 0, Some(1), Vec::new()).unwrap();
        assert!(tuned.cost.total.is_finite() && tuned.cost.total <= tuned.default_cost.total, "{}", L::NAME);
    }
}

#[test]
fn every_law_written_outside_the_core_flies_through_loop_metrics_mcap_and_tuner() {
    laws::for_each(&mut Check);
}
