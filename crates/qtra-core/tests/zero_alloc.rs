//! The control loop allocates nothing after start-up: a counting global
//! allocator in its own test binary, over 10⁵ closed-loop steps of every
//! controller on every scenario.

use qtra_core::prelude::*;
use qtra_testkit::{assert_allocates_nothing, CountingAllocator};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn closed_loop_allocates_nothing_after_start_up() {
    let params = Params::default();
    let config = SimConfig { duration: 100.0, ..SimConfig::default() }; // 10⁵ steps
    for kind in ControllerKind::ALL {
        for scenario_kind in ScenarioKind::ALL {
            let scenario = Scenario::new(scenario_kind);
            let controller = AnyGains::default_for(kind).build(&params.inertia).unwrap();
            let plant = NominalPlant::new(&params, &scenario).unwrap();
            let mut sim = Simulation::new(controller, plant, scenario, &params, config).unwrap();
            let mut metrics = MetricsAccumulator::new(&scenario, config.dt, sim.steps());
            assert_eq!(sim.steps(), 100_000);
            let what = format!("{} on {}", kind.name(), scenario_kind.name());
            let m = assert_allocates_nothing(&what, || {
                sim.run(&mut metrics);
                metrics.finish()
            });
            assert!(m.get("iae").unwrap().iter().all(|v| v.is_finite()));
        }
    }
}

/// The same proof for the single-precision loop (`f32` controller and plant).
#[test]
fn the_f32_closed_loop_allocates_nothing_after_start_up() {
    let params = Params::default();
    let config = SimConfig { duration: 100.0, ..SimConfig::default() };
    for kind in ControllerKind::ALL {
        for scenario_kind in ScenarioKind::ALL {
            let scenario = Scenario::new(scenario_kind);
            let controller = AnyGains::default_for(kind).build_in::<f32>(&params.inertia).unwrap();
            let plant = NominalPlant::<f32>::new(&params, &scenario).unwrap();
            let mut sim = Simulation::new(controller, plant, scenario, &params, config).unwrap();
            let what = format!("{} on {} in f32", kind.name(), scenario_kind.name());
            let mut worst = 0.0f32;
            assert_allocates_nothing(&what, || {
                sim.run(&mut |s: &Sample<f32>| worst = worst.max(s.x[0].abs()));
            });
            assert!(worst.is_finite() && worst < 1.0, "{what}: |φ| reached {worst}");
        }
    }
}

/// Soak: one simulated hour at 1 kHz (3.6 million steps) per controller on
/// the noisy, disturbed case: states finite, integrators and adaptive
/// quantities bounded, the attitude still held, zero allocations.
#[test]
fn every_controller_holds_the_attitude_for_an_hour_without_allocating() {
    let params = Params::default();
    let mut scenario = Scenario::new(ScenarioKind::Disturbance);
    scenario.noise = Scenario::new(ScenarioKind::Noise).noise;
    let config = SimConfig { duration: 3600.0, seed: 11, ..SimConfig::default() };
    for kind in ControllerKind::ALL {
        let controller = AnyGains::default_for(kind).build(&params.inertia).unwrap();
        let plant = NominalPlant::new(&params, &scenario).unwrap();
        let mut sim = Simulation::new(controller, plant, scenario, &params, config).unwrap();
        assert_eq!(sim.steps(), 3_600_000);
        let (mut finite, mut worst_late_error, mut worst_status) = (true, 0.0f64, 0.0f64);
        let what = format!("{} during the soak", kind.name());
        assert_allocates_nothing(&what, || {
            sim.run(&mut |s: &Sample| {
                finite &= s.x.iter().all(|v| v.is_finite()) && s.u.iter().all(|v| v.is_finite());
                let st = &s.status;
                for v in st.integrator.iter().chain(st.mu.iter()).chain(st.sliding.iter()) {
                    if v.is_finite() {
                        worst_status = worst_status.max(v.abs());
                    }
                }
                if s.t > 10.0 {
                    for ch in 0..3 {
                        worst_late_error = worst_late_error.max((s.x[2 * ch] - s.reference.r[ch]).abs());
                    }
                }
            })
        });
        assert!(finite, "{}: non-finite state or torque", kind.name());
        assert!(worst_status < 1e3, "{}: status grew to {worst_status}", kind.name());
        // Within 1° of the reference for the whole hour after the transient.
        assert!(worst_late_error < 1f64.to_radians(), "{}: error {worst_late_error} rad", kind.name());
    }
}
