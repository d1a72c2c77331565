//! Fuzzing the core with proptest (issue 9): arbitrary `f64` (NaN, ±inf,
//! subnormals, ±1e308 and ordinary magnitudes) into the controllers' step,
//! the parameter, gains, scenario and configuration validation, the closed
//! loop and the fast allocator. The property is always the same: nothing
//! panics, and what reaches an actuator is finite.
//!
//! Why proptest and not cargo-fuzz: see `fuzz/README.md` (cargo-fuzz's
//! libFuzzer needs a nightly toolchain's sanitizer flags; the proptest
//! targets run on stable in `cargo test`). The case counts are set per
//! target below; `PROPTEST_CASES` overrides them for a longer campaign.

use proptest::prelude::*;
use proptest::test_runner::Config;

use qtra_core::allocation::{FastAllocator, Wrench};
use qtra_core::prelude::*;
use qtra_core::scenario::{Psi, Reference, RotorFault, RotorFaultKind, SensorFault, SensorFaultKind, SensorNoise};

/// Any f64, weighted towards the values that break arithmetic.
fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -2.0f64..2.0,
        2 => any::<f64>(),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => Just(f64::MIN_POSITIVE / 2.0),
        1 => Just(f64::MAX),
        1 => Just(-f64::MAX),
        1 => Just(1e-300),
    ]
}

/// Mostly plausible positive values, sometimes wild.
fn mostly_positive() -> impl Strategy<Value = f64> {
    prop_oneof![4 => 1e-3f64..50.0, 1 => wild()]
}

fn kind() -> impl Strategy<Value = ControllerKind> {
    prop::sample::select(ControllerKind::ALL.to_vec())
}

fn cases(n: u32) -> Config {
    Config {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(n),
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(cases(3000))]

    /// A sequence of updates with arbitrary measurement, reference and step:
    /// every output is finite (held or zero on a fault), `status` never panics.
    #[test]
    fn a_controller_fed_arbitrary_f64_outputs_only_finite_torques(
        kind in kind(),
        steps in prop::collection::vec((prop::array::uniform6(wild()), prop::array::uniform9(wild()), wild()), 1..12),
    ) {
        let mut c = AnyGains::default_for(kind).build(&Inertia::TABLE1).unwrap();
        for (y, r, h) in steps {
            let reference = RefSample {
                r: Vec3::new(r[0], r[1], r[2]),
                rd: Vec3::new(r[3], r[4], r[5]),
                rdd: Vec3::new(r[6], r[7], r[8]),
            };
            let u = c.update(&State::from(y), &reference, h);
            prop_assert!(u.iter().all(|v| v.is_finite()), "{}: {u:?}", kind.name());
            let _ = c.status();
            c.set_saturation([h > 0.0, false, true], [false, y[0] > 0.0, false]);
        }
        c.reset();
        prop_assert!(!c.status().fault);
    }

    /// Arbitrary values for every gains key: `validate` decides without
    /// panicking, and gains it accepts build a controller that never emits a
    /// non-finite torque, whatever it is fed.
    #[test]
    fn gains_validation_decides_arbitrary_f64_and_accepted_gains_give_finite_torques(
        kind in kind(),
        values in prop::collection::vec(mostly_positive(), 72),
        which in prop::collection::vec(any::<bool>(), 12),
        y in prop::array::uniform6(-1.0f64..1.0),
    ) {
        let mut g = AnyGains::default_for(kind);
        let mut at = 0;
        for (i, (key, n)) in g.params().iter().map(|p| (p.name, p.len())).enumerate() {
            if which[i % which.len()] {
                let v: Vec<f64> = (0..n).map(|j| values[(at + j) % values.len()]).collect();
                g.set(key, &v).unwrap();
            }
            at += n;
        }
        let valid = g.validate();
        let built = g.build(&Inertia::TABLE1);
        prop_assert_eq!(valid.is_ok(), built.is_ok());
        if let Ok(mut c) = built {
            let r = RefSample { r: Vec3::new(0.05, 0.02, 0.03), ..RefSample::default() };
            let mut y = State::from(y);
            for _ in 0..50 {
                let u = c.update(&y, &r, 1e-3);
                prop_assert!(u.iter().all(|v| v.is_finite()));
                y[1] += 1e-3 * u[0];
            }
        }
    }

    /// Arbitrary aircraft parameters: validated without a panic; refused ones
    /// are refused by every constructor; accepted ones build the nominal
    /// plant. The rigid body may still refuse absurd but individually valid
    /// values (arms of 1e-4 m with k_Q/k_T = 1e302 give an effectiveness
    /// matrix of numerical rank 1): a typed error, never a panic. A plant it
    /// builds steps with any finite torque without a panic.
    #[test]
    fn params_validation_decides_arbitrary_f64_without_a_panic(
        v in prop::collection::vec(mostly_positive(), 19),
        u in prop::array::uniform3(-20.0f64..20.0),
    ) {
        let p = Params {
            mass: v[0], g: v[1],
            inertia: Inertia { ixx: v[2], iyy: v[3], izz: v[4], ixz: v[5] - 1.0 },
            u_max: Vec3::new(v[6], v[7], v[8]),
            arm: Vec3::new(v[9] / 10.0, v[10] / 10.0, v[11] / 10.0),
            k_thrust: v[12] * 1e-5, k_torque: v[13] * 1e-7,
            rotor_speed_min: v[14] * 10.0, rotor_speed_max: v[15] * 30.0,
            tilt_max: v[16] / 20.0, tilt_rate_max: v[17], motor_tau: v[18] / 100.0, servo_tau: v[18] / 50.0,
            rotor_inertia: 0.0,
        };
        let ok = p.validate().is_ok();
        let scenario = Scenario::new(ScenarioKind::Step);
        prop_assert_eq!(NominalPlant::<f64>::new(&p, &scenario).is_ok(), ok);
        let rigid = RigidBodyPlant::new(&p, &scenario);
        let fast = FastAllocator::from_params(&p);
        prop_assert_eq!(rigid.is_ok(), fast.is_ok());
        if !ok {
            prop_assert!(rigid.is_err());
        }
        if let Ok(mut plant) = rigid {
            // The property is the absence of a panic: with valid but absurd
            // values (an inertia of 1e-300) the state may well overflow.
            let h = plant.max_dt();
            for k in 0..20 {
                plant.step(k as f64 * h, &Vec3::from(u), h, &qtra_core::scenario::CALM);
            }
        }
    }

    /// Arbitrary scenario fields and run configuration: `Simulation::new`
    /// decides without a panic; accepted runs complete with finite torques.
    #[test]
    fn scenario_and_config_validation_decides_arbitrary_f64_and_accepted_runs_complete(
        x0 in prop::array::uniform6(prop_oneof![4 => -0.3f64..0.3, 1 => wild()]),
        target in prop::array::uniform3(prop_oneof![4 => -0.5f64..0.5, 1 => wild()]),
        noise in prop::option::of((wild(), wild())),
        dist in prop::option::of((wild(), wild(), wild())),
        sensor in prop::option::of((0usize..8, wild(), wild())),
        rotor in prop::option::of((0usize..6, wild(), any::<bool>())),
        scale in mostly_positive(),
        dt in prop_oneof![3 => 1e-4f64..0.03, 1 => wild()],
        duration in prop_oneof![3 => 1e-4f64..0.05, 1 => wild()],
        plant in prop::sample::select(PlantKind::ALL.to_vec()),
        kind in kind(),
    ) {
        let mut s = Scenario::new(ScenarioKind::Step);
        s.x0 = State::from(x0);
        s.reference = Reference::Step { target: Vec3::from(target) };
        s.noise = noise.map(|(sigma, clip)| SensorNoise { sigma, clip });
        s.disturbance =
            dist.map(|(a, omega, t_b)| Psi { a: Vec3::repeat(a), omega, b: Vec3::repeat(a), t_b }.into()).unwrap_or_default();
        s.sensor_fault = sensor.map(|(c, start, end)| SensorFault {
            kind: if c >= 6 && c % 2 == 0 { SensorFaultKind::Dropout } else { SensorFaultKind::Nan { component: c } },
            start,
            end,
        });
        s.rotor_fault = rotor.map(|(rotor, start, stuck)| RotorFault {
            kind: if stuck { RotorFaultKind::Stuck } else { RotorFaultKind::Failed },
            rotor,
            start,
        });
        s.plant_inertia_scale = scale;
        let params = Params::default();
        let Ok(p) = AnyPlant::new(plant, &params, &s) else { return Ok(()) };
        let c = AnyGains::default_for(kind).build(&params.inertia).unwrap();
        let config = SimConfig { dt, duration, seed: 1 };
        let Ok(mut sim) = Simulation::new(c, p, s, &params, config) else { return Ok(()) };
        prop_assert!(sim.steps() >= 1);
        // A wild but valid duration can ask for up to 1e8 steps: validation is
        // what is fuzzed here, so such runs are only checked up to the first
        // 2000 steps (the soak tests cover long runs).
        if sim.steps() > 2000 {
            for _ in 0..2000 {
                let smp = sim.step().expect("steps remain");
                prop_assert!(smp.u.iter().all(|v| v.is_finite()), "non-finite torque {:?}", smp.u);
            }
            return Ok(());
        }
        let mut n = 0;
        sim.run(&mut |smp: &Sample| {
            n += 1;
            assert!(smp.u.iter().all(|v| v.is_finite()), "non-finite torque {:?}", smp.u);
            if let Some(a) = &smp.actuators {
                assert!(a.rotor_speed_cmd.iter().chain(a.tilt_cmd.iter()).all(|v| v.is_finite()));
            }
        });
        prop_assert_eq!(n, sim.steps());
    }

    /// The fast allocator with any wrench: refuses non-finite ones, never
    /// panics, and for any finite wrench up to 1e6 gives finite commands
    /// inside the limits.
    #[test]
    fn the_fast_allocator_refuses_non_finite_wrenches_and_keeps_finite_ones_inside_the_limits(
        w in prop::array::uniform4(prop_oneof![3 => -1e3f64..1e3, 1 => -1e6f64..1e6, 1 => wild()]),
        failed in prop::option::of(0usize..6),
    ) {
        let mut a = FastAllocator::from_params(&Params::default()).unwrap();
        if a.set_failed(failed).is_err() {
            prop_assert!(failed.unwrap() >= 4);
            return Ok(());
        }
        let wrench = Wrench::new(w[0], w[1], w[2], w[3]);
        match a.allocate(&wrench) {
            Err(e) => prop_assert!(!w.iter().all(|v| v.is_finite()), "refused a finite wrench: {e}"),
            Ok(alloc) => {
                prop_assert!(w.iter().all(|v| v.is_finite()));
                if w.iter().all(|v| v.abs() <= 1e6) {
                    prop_assert!(alloc.v.iter().all(|v| v.is_finite()), "{:?} -> {:?}", w, alloc.v);
                    prop_assert!(a.violation(&alloc.v) < 1e-6 * (1.0 + w.iter().fold(0.0f64, |m, v| m.max(v.abs()))), "{:?} -> violation {}", w, a.violation(&alloc.v));
                }
            }
        }
    }
}
