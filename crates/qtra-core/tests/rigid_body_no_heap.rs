//! The real-time path allocates nothing: a counting global allocator in its
//! own test binary watches the fast allocator and a closed loop on the
//! rigid-body plant (allocation inside every step) after start-up.

use qtra_core::allocation::Wrench;
use qtra_core::prelude::*;
use qtra_testkit::{assert_allocates_nothing, CountingAllocator};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn allocation_and_the_rigid_body_loop_allocate_nothing() {
    let params = Params::default();
    let scenario = Scenario::new(ScenarioKind::Disturbance);
    let fast = FastAllocator::from_params(&params).unwrap();
    let plant = AnyPlant::new(PlantKind::RigidBody, &params, &scenario).unwrap();
    let controller = AnyGains::default_for(ControllerKind::Dipid).build(&params.inertia).unwrap();
    let mut sim =
        Simulation::new(controller, plant, scenario, &params, SimConfig { duration: 2.0, ..SimConfig::default() })
            .unwrap();
    let mut undelivered = 0.0f64;
    assert_allocates_nothing("the real-time path", || {
        for k in 0..1000 {
            let r = fast.allocate(&Wrench::new(40.0 + 0.1 * k as f64, 30.0, -20.0, 8.0)).unwrap();
            undelivered += r.undelivered.amax();
        }
        sim.run(&mut |s: &Sample| undelivered += s.actuators.map_or(0.0, |a| a.undelivered[1].abs()));
    });
    assert!(undelivered.is_finite());
}
