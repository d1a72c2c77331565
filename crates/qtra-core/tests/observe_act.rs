//! `Simulation::observe` + the controller + `Simulation::act` is
//! `Simulation::step`, bit for bit, on both plants and on a noisy,
//! disturbed, faulted case: the externally driven step of `qtra.gym`
//! flies the same loop as every other path.

use qtra_core::controller::{AnyGains, ControllerKind};
use qtra_core::plant::{AnyPlant, PlantKind};
use qtra_core::prelude::*;
use qtra_core::scenario::{SensorFault, SensorFaultKind};

fn bits(s: &Sample) -> Vec<u64> {
    let mut v: Vec<u64> = s.x.iter().chain(s.y.iter()).chain(s.u.iter()).map(|v| v.to_bits()).collect();
    v.extend(s.reference.r.iter().chain(&s.reference.rd).chain(&s.reference.rdd).map(|v| v.to_bits()));
    v.extend(s.status.sliding.iter().chain(&s.status.integrator).map(|v| v.to_bits()));
    v.push(s.t.to_bits());
    v.extend(s.saturated.map(u64::from));
    v
}

fn sim(kind: PlantKind, scenario: Scenario<'static>) -> Simulation<'static, AnyController, AnyPlant> {
    let params = Params::default();
    let controller = AnyGains::default_for(ControllerKind::Annsmc).build(&params.inertia).unwrap();
    let plant = AnyPlant::new(kind, &params, &scenario).unwrap();
    let config = SimConfig { duration: 1.5, seed: 7, ..SimConfig::default() };
    Simulation::new(controller, plant, scenario, &params, config).unwrap()
}

#[test]
fn observe_then_act_is_step_bit_for_bit() {
    let mut noisy = Scenario::new(ScenarioKind::Noise);
    noisy.sensor_fault = Some(SensorFault { kind: SensorFaultKind::Nan { component: 1 }, start: 0.5, end: 0.6 });
    for kind in [PlantKind::Nominal, PlantKind::RigidBody] {
        for scenario in [Scenario::new(ScenarioKind::Disturbance), noisy] {
            let (mut a, mut b) = (sim(kind, scenario), sim(kind, scenario));
            let mut n = 0;
            while let Some(s) = a.step() {
                // Observed twice: the cache must not draw the noise again.
                let first = *b.observe().unwrap();
                let o = *b.observe().unwrap();
                assert_eq!(format!("{first:?}"), format!("{o:?}"), "NaN-safe equality");
                assert_eq!((o.k, o.t.to_bits()), (s.k, s.t.to_bits()));
                let h = b.config().dt;
                let u = b.controller_mut().update(&o.y, &o.reference, h);
                let t = b.act(&u).unwrap();
                assert_eq!(bits(&s), bits(&t), "{kind:?} {} step {}", scenario.name, s.k);
                n += 1;
            }
            assert_eq!(n, a.steps());
            assert!(b.observe().is_none() && b.act(&Vec3::zeros()).is_none(), "the run is over");
        }
    }
}

/// A scenario without a disturbance flies on the zeros the simulation keeps
/// from start-up; the same scenario with a disturbance that is zero goes
/// through the stage carry each step. The two are one loop, bit for bit.
#[test]
fn a_calm_scenario_flies_as_a_zero_disturbance_does() {
    use qtra_core::scenario::{Disturbance, DisturbancePart};
    let calm = Scenario::new(ScenarioKind::Step);
    assert!(calm.disturbance.is_none());
    let zero = Scenario { disturbance: Disturbance::from(DisturbancePart::Constant(Vec3::zeros())), ..calm };
    for kind in [PlantKind::Nominal, PlantKind::RigidBody] {
        let (mut a, mut b) = (sim(kind, calm), sim(kind, zero));
        let mut n = 0;
        while let Some(s) = a.step() {
            assert_eq!(bits(&s), bits(&b.step().unwrap()), "{kind:?} step {}", s.k);
            n += 1;
        }
        assert!(b.step().is_none() && n == a.steps());
    }
}
