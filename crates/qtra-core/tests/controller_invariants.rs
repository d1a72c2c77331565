//! Behaviours of the baseline controllers (`docs/MODEL.md` §5), named as sentences.

use proptest::prelude::*;
use qtra_core::prelude::*;
use qtra_core::runner::run;
use qtra_core::scenario::{Psi, RefSample};

fn step_run(kind_gains: AnyGains, scenario: &Scenario, duration: f64) -> qtra_core::runner::Trajectory {
    let params = Params::default();
    let controller = kind_gains.build(&params.inertia).unwrap();
    let plant = NominalPlant::new(&params, scenario).unwrap();
    run(controller, plant, scenario, &params, SimConfig { duration, ..SimConfig::default() }).unwrap()
}

/// Under a constant disturbance the PID's integrator removes the steady-state error.
#[test]
fn dipid_reaches_zero_steady_state_error_under_constant_disturbance() {
    let mut scenario = Scenario::new(ScenarioKind::Step);
    scenario.disturbance = Psi { a: Vec3::zeros(), omega: 0.0, b: Vec3::new(0.3, -0.3, 0.2), t_b: 0.0 }.into();
    let traj = step_run(AnyGains::default_for(ControllerKind::Dipid), &scenario, 10.0);
    let sse = traj.metrics.unwrap().get("steady_state_error").unwrap();
    assert!(sse.iter().all(|e| *e < 1e-6), "steady-state error {sse:?}");
    // The integrator holds the disturbance: k_i·I = b at rest.
    let g = DipidGains::default();
    let n = traj.len() - 1;
    for ch in 0..3 {
        let i = traj.integrator[3 * n + ch];
        let b = [0.3, -0.3, 0.2][ch];
        assert!((g.ki[ch] * i - b).abs() < 1e-4, "ch {ch}: k_i·I = {}", g.ki[ch] * i);
    }
    // Without the integrator the same case keeps an error: the test can fail.
    let p_only = DipidGains { ki: Vec3::zeros(), ..g };
    let traj = step_run(AnyGains::Dipid(p_only), &scenario, 10.0);
    let sse = traj.metrics.unwrap().get("steady_state_error").unwrap();
    assert!(sse.iter().all(|e| *e > 1e-3), "PD-only error {sse:?}");
}

/// A saturating demand keeps the DIPID integrator inside its anti-windup clamp.
#[test]
fn saturated_roll_keeps_integrator_below_limit() {
    let mut scenario = Scenario::new(ScenarioKind::Step);
    scenario.reference = qtra_core::scenario::Reference::Step { target: Vec3::new(1.5, 0.0, 0.0) };
    let g = DipidGains { i_max: Vec3::repeat(0.05), ..DipidGains::default() };
    let traj = step_run(AnyGains::Dipid(g), &scenario, 3.0);
    assert!(traj.saturated.iter().step_by(3).any(|s| *s), "the demand must saturate roll");
    let worst = traj.integrator.iter().step_by(3).fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(worst <= 0.05 + 1e-15 && worst > 0.049, "|I| peaked at {worst}");
}

/// A non-finite measurement is never committed: the output is held and
/// flagged, in either scalar.
fn non_finite_measurement_is_held<T: Real>() {
    let params = Params::default();
    let r = RefSample { r: Vec3::new(0.05, 0.02, 0.03), ..RefSample::default() }.cast::<T>();
    let h = T::of(1e-3);
    for kind in ControllerKind::ALL {
        let mut c = AnyGains::default_for(kind).build_in::<T>(&params.inertia).unwrap();
        let good: StateOf<T> = State::from([0.01, 0.1, 0.0, 0.0, 0.02, -0.1]).cast();
        let u0 = c.update(&good, &r, h);
        let mut bad = good;
        bad[3] = T::of(f64::NAN);
        let u1 = c.update(&bad, &r, h);
        assert_eq!(u0, u1, "{} did not hold", kind.name());
        assert!(c.status().fault, "{} did not flag", kind.name());
        // Recovers, and its state was not poisoned.
        let u2 = c.update(&good, &r, h);
        assert!(u2.iter().all(|v| v.is_finite()) && !c.status().fault, "{}", kind.name());
    }
}

#[test]
fn non_finite_measurement_holds_output_and_flags_fault() {
    non_finite_measurement_is_held::<f64>();
    non_finite_measurement_is_held::<f32>();
}

fn any_state() -> impl Strategy<Value = State> {
    prop::array::uniform6(-3.0..3.0f64).prop_map(State::from)
}

fn any_ref() -> impl Strategy<Value = RefSample> {
    (prop::array::uniform3(-1.0..1.0f64), prop::array::uniform3(-2.0..2.0f64), prop::array::uniform3(-5.0..5.0f64))
        .prop_map(|(r, rd, rdd)| RefSample { r: r.into(), rd: rd.into(), rdd: rdd.into() })
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![any::<f64>(), Just(f64::NAN), Just(f64::INFINITY), Just(-f64::INFINITY), -1e3..1e3f64]
}

proptest! {
    /// On random finite inputs every controller's output is finite; over a
    /// sequence of updates it stays finite.
    #[test]
    fn controllers_give_finite_torque_on_finite_input(ys in prop::collection::vec(any_state(), 1..20), r in any_ref()) {
        let params = Params::default();
        for kind in ControllerKind::ALL {
            let mut c = AnyGains::default_for(kind).build(&params.inertia).unwrap();
            for y in &ys {
                let u = c.update(y, &r, 1e-3);
                prop_assert!(u.iter().all(|v| v.is_finite()), "{}: {u:?}", kind.name());
                prop_assert!(!c.status().fault);
            }
        }
    }

    /// Arbitrary f64 (NaN, ±inf, huge) never yields a non-finite torque.
    #[test]
    fn controllers_never_output_non_finite(y in prop::array::uniform6(any_f64()), r in prop::array::uniform3(any_f64()), h in any_f64()) {
        let params = Params::default();
        let rs = RefSample { r: r.into(), rd: Vec3::new(r[1], r[2], r[0]), rdd: Vec3::zeros() };
        for kind in ControllerKind::ALL {
            let mut c = AnyGains::default_for(kind).build(&params.inertia).unwrap();
            let u = c.update(&State::from(y), &rs, h);
            prop_assert!(u.iter().all(|v| v.is_finite()), "{}: {u:?}", kind.name());
        }
    }

    /// Whatever the gains (valid ones), the applied torque stays within the limits.
    #[test]
    fn applied_torque_stays_within_limits(c in 0.1..50.0f64, eta in 0.0..50.0f64, seed in 0u64..1000) {
        let params = Params::default();
        let scenario = Scenario::new(ScenarioKind::Noise);
        let gains = AnyGains::Smc(SmcGains { c: Vec3::repeat(c), eta: Vec3::repeat(eta) });
        let controller = gains.build(&params.inertia).unwrap();
        let plant = NominalPlant::new(&params, &scenario).unwrap();
        let mut sim = Simulation::new(controller, plant, scenario, &params, SimConfig { duration: 0.2, seed, ..SimConfig::default() }).unwrap();
        let mut ok = true;
        sim.run(&mut |s: &Sample| ok &= (0..3).all(|i| s.u[i].abs() <= params.u_max[i]));
        prop_assert!(ok);
    }
}

/// Gains are validated: c > 0, η ≥ 0, φ_b > 0, finite.
#[test]
fn invalid_gains_are_typed_errors_naming_the_argument() {
    let i = Inertia::TABLE1;
    let e = Smc::new(SmcGains { c: Vec3::new(1.0, 0.0, 1.0), eta: Vec3::repeat(1.0) }, &i).unwrap_err();
    assert_eq!(e.to_string(), "c[1] must be finite and > 0, got 0");
    let e = Smc::new(SmcGains { c: Vec3::repeat(1.0), eta: Vec3::new(1.0, 1.0, -2.0) }, &i).unwrap_err();
    assert_eq!(e.arg(), "eta");
    let e = SmcSat::new(SmcSatGains { phi: Vec3::new(f64::NAN, 1.0, 1.0), ..SmcSatGains::default() }, &i).unwrap_err();
    assert_eq!(e.arg(), "phi");
    let e = Dipid::new(DipidGains { i_max: Vec3::zeros(), ..DipidGains::default() }, &i).unwrap_err();
    assert_eq!(e.arg(), "i_max");
    let bad = Inertia { ixz: 4.0, ..i };
    assert_eq!(Smc::new(SmcGains::default(), &bad).unwrap_err().arg(), "inertia.ixx*izz-ixz^2");
    let mut g = AnyGains::default_for(ControllerKind::Stsmc);
    assert_eq!(g.set("k3", &[1.0; 3]).unwrap_err().to_string(), "unknown gains key; expected one of: c, k1, k2");
    assert_eq!(g.set("k1", &[1.0; 2]).unwrap_err().to_string(), "k1 must have 3 values, got 2");
}

/// Parameters are validated: mass, inertia (positive definite), torque limits.
#[test]
fn invalid_params_are_typed_errors() {
    let ok = Params::default();
    assert!(ok.validate().is_ok());
    let cases: [(Params, &str); 5] = [
        (Params { mass: 0.0, ..ok }, "mass"),
        (Params { inertia: Inertia { ixx: -1.0, ..ok.inertia }, ..ok }, "inertia.ixx"),
        (Params { inertia: Inertia { ixz: 3.6, ..ok.inertia }, ..ok }, "inertia.ixx*izz-ixz^2"),
        (Params { u_max: Vec3::new(1.0, 0.0, 1.0), ..ok }, "u_max"),
        (Params { g: f64::NAN, ..ok }, "g"),
    ];
    for (p, arg) in cases {
        assert_eq!(p.validate().unwrap_err().arg(), arg);
    }
}

/// dt and duration are validated against the plant's limits.
#[test]
fn invalid_configs_are_typed_errors() {
    let params = Params::default();
    let scenario = Scenario::new(ScenarioKind::Step);
    for (cfg, msg) in [
        (SimConfig { dt: -0.001, ..SimConfig::default() }, "dt must be finite and > 0, got -0.001"),
        (SimConfig { dt: f64::NAN, ..SimConfig::default() }, "dt must be finite and > 0, got NaN"),
        (SimConfig { dt: 0.5, ..SimConfig::default() }, "dt must be <= the plant's RK4 stability limit, got 0.5"),
        (SimConfig { duration: f64::INFINITY, ..SimConfig::default() }, "duration must be finite and > 0, got inf"),
        (SimConfig { duration: 0.0, ..SimConfig::default() }, "duration must be finite and > 0, got 0"),
    ] {
        let controller = AnyGains::default_for(ControllerKind::Smc).build(&params.inertia).unwrap();
        let plant = NominalPlant::new(&params, &scenario).unwrap();
        let err = Simulation::new(controller, plant, scenario, &params, cfg).err().unwrap();
        assert_eq!(err.to_string(), msg);
    }
}
