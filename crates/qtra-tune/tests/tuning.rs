//! Controller tuning with tiny budgets (real tuning never runs in CI):
//! every point of every controller's box is a valid controller, the same
//! seed tunes to the same gains on 1 and 2 threads, and tuning beats a
//! deliberately bad start.

use proptest::prelude::*;
use qtra_core::closed_loop::SimConfig;
use qtra_core::controller::{AnyGains, ControllerKind, ParamSet};
use qtra_core::plant::PlantKind;
use qtra_core::scenario::ScenarioKind;
use qtra_tune::tuning::{tune_with, ClosedLoopCost, GainSpace};
use qtra_tune::{Budget, McbdcsSettings, Method, Problem};

fn short(kind: ControllerKind, scenarios: &[ScenarioKind]) -> ClosedLoopCost {
    let cfg = SimConfig { duration: 1.0, ..SimConfig::default() };
    ClosedLoopCost::new(GainSpace::new(kind).unwrap(), scenarios).unwrap().with_config(cfg).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn every_point_of_every_box_is_a_valid_controller(u in prop::collection::vec(0.0..=1.0f64, 54), k in 0usize..6) {
        let kind = ControllerKind::ALL[k];
        let s = GainSpace::new(kind).unwrap();
        let b = s.bounds();
        let x: Vec<f64> = (0..s.dim()).map(|i| b.lo()[i] + u[i] * (b.hi()[i] - b.lo()[i])).collect();
        let g = s.decode(&x).unwrap();
        prop_assert!(g.validate().is_ok(), "{}: {:?}", kind.name(), g.validate());
        prop_assert!(g.build(&qtra_core::params::Params::default().inertia).is_ok());
        let back = s.encode(&g);
        for (a, b) in x.iter().zip(&back) {
            prop_assert!((a - b).abs() < 1e-9);
        }
    }
}

#[test]
fn the_same_seed_tunes_to_the_same_gains_on_1_and_2_threads() {
    for kind in [ControllerKind::SmcSat, ControllerKind::Annsmc] {
        let cost = short(kind, &[ScenarioKind::Step, ScenarioKind::Noise]);
        let method = Method::Mcbdcs(McbdcsSettings { particles: 8, communities: 4, ..McbdcsSettings::default() });
        let a = tune_with(&cost, method, Budget::evaluations(48), 3, Some(1), Vec::new()).unwrap();
        let b = tune_with(&cost, method, Budget::evaluations(48), 3, Some(2), Vec::new()).unwrap();
        assert_eq!(a.gains, b.gains, "{}", kind.name());
        assert_eq!(a.cost.total.to_bits(), b.cost.total.to_bits());
        assert_eq!(a.run.evaluations, 48);
        // The reported cost is the problem's cost at the reported point.
        assert_eq!(cost.cost(&a.run.x).to_bits(), a.run.fun.to_bits());
    }
}

#[test]
fn a_small_tuning_improves_on_a_bad_start() {
    // SMC with a huge switching gain chatters and saturates; a 120-evaluation
    // search over the box finds something much cheaper.
    let cost = short(ControllerKind::Smc, &[ScenarioKind::Step]);
    let mut bad = AnyGains::default_for(ControllerKind::Smc);
    bad.set("eta", &[20.0, 20.0, 20.0]).unwrap();
    let bad_cost = cost.breakdown(&bad).total;
    let t = tune_with(&cost, Method::default(), Budget::evaluations(120), 0, Some(1), Vec::new()).unwrap();
    assert!(t.cost.total < 0.5 * bad_cost, "tuned {} vs bad {bad_cost}", t.cost.total);
    assert!(t.gains.validate().is_ok());
}

#[test]
fn the_recorded_costs_are_what_the_cost_function_gives_today_and_tuned_beats_defaults() {
    // Guards against shipping numbers the code no longer reproduces: a
    // change to a control law or the loop (the anti-windup feedback once)
    // must be followed by re-tuning, for every controller.
    let f = qtra_tune::shipped::shipped();
    let scenarios: Vec<ScenarioKind> =
        f.scenarios.iter().map(|s| ScenarioKind::from_name(s).expect("scenario name")).collect();
    let plants: Vec<PlantKind> = f.plants.iter().map(|p| PlantKind::from_name(p).expect("plant name")).collect();
    let mut stale = Vec::new();
    for kind in ControllerKind::ALL {
        let cost =
            ClosedLoopCost::new(GainSpace::new(kind).unwrap(), &scenarios).unwrap().with_plants(&plants).unwrap();
        let e = &f.controllers[kind.name()];
        let j = cost.breakdown(&qtra_tune::shipped_gains(kind)).total;
        // Both sides computed, not read: the file's two numbers could agree
        // with each other and with nothing the code does.
        let j0 = cost.breakdown(&AnyGains::default_for(kind)).total;
        if (j - e.cost).abs() > 1e-9 * e.cost || (j0 - e.default_cost).abs() > 1e-9 * e.default_cost {
            stale.push(format!(
                "{}: cost {j:?} (file {:?}), default_cost {j0:?} (file {:?})",
                kind.name(),
                e.cost,
                e.default_cost
            ));
        }
        assert!(j <= j0, "{}: tuned {j} vs defaults {j0}", kind.name());
    }
    assert!(stale.is_empty(), "tuned.json's costs are not what the code gives:\n{}", stale.join("\n"));
}
