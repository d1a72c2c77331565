//! The closed-loop cost keeps the search inside each law's stability
//! conditions (`docs/MODEL.md` §5) unless told not to.

use qtra_core::closed_loop::SimConfig;
use qtra_core::controller::{AnyGains, Assumptions, CnnsmcGains, ControllerKind, ParamSet};
use qtra_core::params::Params;
use qtra_core::scenario::ScenarioKind;
use qtra_core::Vec3;
use qtra_tune::tuning::{tune_with, ClosedLoopCost, GainSpace, INFEASIBLE};
use qtra_tune::{Budget, McbdcsSettings, Method, Problem};

fn short(kind: ControllerKind) -> ClosedLoopCost {
    let cfg = SimConfig { duration: 2.0, ..Default::default() };
    ClosedLoopCost::new(GainSpace::new(kind).unwrap(), &[ScenarioKind::Step]).unwrap().with_config(cfg).unwrap()
}

#[test]
fn a_point_outside_the_conditions_costs_the_penalty_and_is_not_flown() {
    let cost = short(ControllerKind::Cnnsmc);
    let a = Assumptions::paper_cases(&Params::default());
    assert_eq!(cost.conditions(), Some(a));
    // A network that can outweigh η fourfold (the tuned cnnsmc of issue 22
    // did so by 100–7000×): H·W_max = 8 against η = 2, 0.75 per channel.
    let wide = AnyGains::Cnnsmc(CnnsmcGains { w_max: Vec3::repeat(2.0), ..CnnsmcGains::default() });
    let (feasible, violation) = wide.conformance(&a);
    assert!(!feasible && (violation - 2.25).abs() < 1e-12, "{violation}");
    let x = cost.space().encode(&wide);
    assert_eq!(cost.cost(&x), INFEASIBLE * (1.0 + violation));
    // Unconstrained it is flown, and scores an ordinary cost.
    let free = short(ControllerKind::Cnnsmc).with_conditions(None);
    let j = free.cost(&x);
    assert!(j.is_finite() && j < 10.0, "{j}");
    assert_eq!(j, free.breakdown(&free.space().decode(&x).unwrap()).total);
}

#[test]
fn the_paper_bounds_follow_the_aircraft_and_given_bounds_stay() {
    let heavy = Params { u_max: Vec3::new(6.0, 6.0, 2.0), ..Params::default() };
    let cost = short(ControllerKind::Smc).with_params(heavy).unwrap();
    assert_eq!(cost.conditions(), Some(Assumptions::paper_cases(&heavy)));
    assert_ne!(cost.conditions(), Some(Assumptions::paper_cases(&Params::default())));
    let mine = Assumptions { disturbance: Vec3::repeat(0.1), disturbance_rate: Vec3::repeat(0.2) };
    let given = short(ControllerKind::Smc).with_conditions(Some(mine)).with_params(heavy).unwrap();
    assert_eq!(given.conditions(), Some(mine));
    assert_eq!(short(ControllerKind::Smc).with_conditions(None).conditions(), None);
}

#[test]
fn a_point_inside_costs_exactly_its_closed_loop_cost() {
    let cost = short(ControllerKind::Dipid);
    let g = qtra_tune::shipped_gains(ControllerKind::Dipid);
    assert!(g.conformance(&cost.conditions().unwrap()).0);
    let x = cost.space().encode(&g);
    assert_eq!(cost.cost(&x), cost.breakdown(&g).total);
}

#[test]
fn a_constrained_tuning_returns_gains_inside_the_conditions() {
    // smc: the box reaches η = 0.001, far below Case 3's D ≈ 1 rad/s².
    let cost = short(ControllerKind::Smc);
    let method = Method::Mcbdcs(McbdcsSettings { particles: 12, communities: 3, ..Default::default() });
    let t = tune_with(&cost, method, Budget::evaluations(240), 3, Some(1), vec![]).unwrap();
    let a = &cost.conditions().unwrap();
    assert!(t.gains.conformance(a).0, "{:?}", t.gains);
    let AnyGains::Smc(g) = t.gains else { unreachable!() };
    assert!((0..3).all(|k| g.eta[k] > a.disturbance[k]));
    // The penalty ranks by violation: a smaller violation costs less.
    let x_far = cost.space().encode(&AnyGains::Smc(qtra_core::controller::SmcGains { eta: a.disturbance * 0.1, ..g }));
    let x_near = cost.space().encode(&AnyGains::Smc(qtra_core::controller::SmcGains { eta: a.disturbance * 0.9, ..g }));
    assert!(INFEASIBLE < cost.cost(&x_near) && cost.cost(&x_near) < cost.cost(&x_far));
}

/// Issue 22's bar: every shipped gain set lies inside its law's declared
/// conditions (the shipped tuning keeps to them, `qtra-tune tune`).
fn assert_shipped_conform(kind: ControllerKind) {
    let a = Assumptions::paper_cases(&Params::default());
    let g = qtra_tune::shipped_gains(kind);
    let mut failed = Vec::new();
    g.conditions(&a, &mut |c| {
        if !c.holds() {
            failed.push(format!("{} ch{}: {} vs {}", c.name, c.channel, c.lhs, c.rhs));
        }
    });
    assert!(failed.is_empty(), "{}: {failed:?}", kind.name());
}

#[test]
fn the_shipped_annsmc_is_inside_its_conditions() {
    assert_shipped_conform(ControllerKind::Annsmc);
}

#[test]
fn the_shipped_cnnsmc_is_inside_its_conditions() {
    assert_shipped_conform(ControllerKind::Cnnsmc);
}

#[test]
fn the_shipped_dipid_is_inside_its_conditions() {
    assert_shipped_conform(ControllerKind::Dipid);
}

#[test]
fn the_shipped_smc_is_inside_its_conditions() {
    assert_shipped_conform(ControllerKind::Smc);
}

#[test]
fn the_shipped_smc_sat_is_inside_its_conditions() {
    assert_shipped_conform(ControllerKind::SmcSat);
}

#[test]
fn the_shipped_stsmc_is_inside_its_conditions() {
    assert_shipped_conform(ControllerKind::Stsmc);
}
