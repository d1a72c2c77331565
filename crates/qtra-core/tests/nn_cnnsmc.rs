//! Invariants of the classical RBF-network SMC baseline (`docs/MODEL.md` §5):
//! bounded weights on long noisy, disturbed runs, and a working controller.

use proptest::prelude::*;
use qtra_core::prelude::*;
use qtra_core::runner::run_metrics;
use qtra_core::scenario::{Psi, SensorNoise};

fn params() -> Params {
    Params::default()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// The projection keeps every weight in ±W_max and the disturbance
    /// estimate within H·W_max on every step, over seeds and gains, under
    /// the paper's noise with a doubled Case 3 disturbance and mismatch.
    #[test]
    fn weights_stay_in_the_projection_box_on_every_step(
        seed in any::<u64>(),
        gamma in 0.0f64..20000.0,
        w_max in 0.05f64..2.0,
        width in 0.01f64..1.0,
        scale in 0.0f64..2.0,
    ) {
        let p = params();
        let g = CnnsmcGains::<4> { gamma: Vec3::repeat(gamma), w_max: Vec3::repeat(w_max), widths: [[width; 4]; 3], ..Default::default() };
        let d = Psi::CASE3;
        let scenario = Scenario {
            noise: Some(SensorNoise::CASE2),
            disturbance: Psi { a: d.a * scale, b: d.b * scale, ..d }.into(),
            ..Scenario::new(ScenarioKind::Disturbance)
        };
        let plant = NominalPlant::new(&p, &scenario).unwrap();
        let config = SimConfig { duration: 6.0, seed, ..Default::default() };
        let mut sim = Simulation::new(Cnnsmc::new(g, &p.inertia).unwrap(), plant, scenario, &p, config).unwrap();
        let mut worst = 0.0f64;
        let mut faults = 0;
        while let Some(s) = sim.step() {
            worst = worst.max(s.status.integrator.amax());
            faults += s.status.fault as usize;
            for k in 0..3 {
                prop_assert!(sim.controller().network(k).weights.iter().all(|w| w.is_finite() && w.abs() <= w_max));
            }
        }
        prop_assert!(worst <= 4.0 * w_max + 1e-12, "estimate {worst} above H*w_max");
        prop_assert_eq!(faults, 0);
    }
}

/// A fair baseline: on every case it holds the attitude inside the 2 % band
/// (mean |e| over the last second; within a fifth of it without sensor
/// noise — the sgn-chatter floor, which plain SMC shares).
#[test]
fn cnnsmc_holds_the_attitude_on_every_case() {
    let p = params();
    for kind in ScenarioKind::ALL {
        let scenario = Scenario::new(kind);
        let plant = NominalPlant::new(&p, &scenario).unwrap();
        let g = CnnsmcGains::<4>::default();
        let m = run_metrics(Cnnsmc::new(g, &p.inertia).unwrap(), plant, &scenario, &p, SimConfig::default()).unwrap();
        let sse = m.get("steady_state_error").unwrap();
        let band = scenario.reference.step_size().abs() * 0.02;
        for k in 0..3 {
            let limit = if scenario.noise.is_some() { band[k] } else { 0.2 * band[k] };
            assert!(sse[k] < limit, "{} channel {k}: sse {} vs band {}", kind.name(), sse[k], band[k]);
        }
    }
}

/// The network learns: under a constant matched disturbance its estimate
/// ℜ̂ moves toward the disturbance (the sign of Ẇ = γ·s·h is right).
#[test]
fn estimate_moves_toward_a_constant_matched_disturbance() {
    let p = params();
    let d = Vec3::new(0.3, -0.3, 0.2);
    let scenario = Scenario {
        disturbance: Psi { a: Vec3::zeros(), omega: 0.0, b: d, t_b: 0.0 }.into(),
        ..Scenario::new(ScenarioKind::Step)
    };
    // Start on the reference so that only the disturbance drives s.
    let scenario =
        Scenario { x0: qtra_core::model::interleave(&scenario.reference.step_size(), &Vec3::zeros()), ..scenario };
    let plant = NominalPlant::new(&p, &scenario).unwrap();
    let config = SimConfig { duration: 3.0, ..Default::default() };
    let mut sim =
        Simulation::new(Cnnsmc::new(CnnsmcGains::<4>::default(), &p.inertia).unwrap(), plant, scenario, &p, config)
            .unwrap();
    let mut last = Vec3::zeros();
    sim.run(&mut |s: &Sample| last = s.status.integrator);
    for k in 0..3 {
        assert!(last[k] * d[k] > 0.0, "channel {k}: estimate {} vs disturbance {}", last[k], d[k]);
    }
}
