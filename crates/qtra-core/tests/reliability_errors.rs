//! The Rust side of the bad-input battery (issue 9): every refusal is a typed
//! [`Error`] naming the argument and the value, never a panic. Each case
//! checks the variant's argument and the exact message users see (it is also
//! the text of `qtra.QtraError`).

use qtra_core::allocation::{check_failed, check_wrench, Effectiveness, FastAllocator, Limits, Wrench};
use qtra_core::prelude::*;
use qtra_core::rbf::Rbf;
use qtra_core::scenario::{Psi, Reference, RotorFault, RotorFaultKind, SensorFault, SensorFaultKind, SensorNoise};

const NAN: f64 = f64::NAN;
const INF: f64 = f64::INFINITY;

/// Asserts the error names `arg` and reads exactly `msg`.
#[track_caller]
fn refused<T: std::fmt::Debug>(r: Result<T, Error>, arg: &str, msg: &str) {
    let e = r.expect_err("accepted a bad input");
    assert_eq!(e.arg(), arg, "{e}");
    assert_eq!(e.to_string(), msg);
}

fn config(dt: f64, duration: f64) -> SimConfig {
    SimConfig { dt, duration, seed: 0 }
}

#[test]
fn a_bad_dt_or_duration_is_refused_naming_it_and_its_value() {
    let cases: &[(f64, f64, &str, &str)] = &[
        (0.0, 1.0, "dt", "dt must be finite and > 0, got 0"),
        (-1e-3, 1.0, "dt", "dt must be finite and > 0, got -0.001"),
        (NAN, 1.0, "dt", "dt must be finite and > 0, got NaN"),
        (INF, 1.0, "dt", "dt must be finite and > 0, got inf"),
        (-INF, 1.0, "dt", "dt must be finite and > 0, got -inf"),
        (0.03, 1.0, "dt", "dt must be <= the plant's RK4 stability limit, got 0.03"),
        (1e-3, 0.0, "duration", "duration must be finite and > 0, got 0"),
        (1e-3, -2.0, "duration", "duration must be finite and > 0, got -2"),
        (1e-3, INF, "duration", "duration must be finite and > 0, got inf"),
        (1e-3, NAN, "duration", "duration must be finite and > 0, got NaN"),
        (1e-3, 1e-4, "duration", "duration must be >= dt/2 (at least one sample), got 0.0001"),
        (1e-3, 1e6, "duration", "duration must be <= 1e8 samples of dt, got 1000000"),
    ];
    let nominal = NominalPlant::<f64>::new(&Params::default(), &Scenario::new(ScenarioKind::Step)).unwrap();
    for &(dt, duration, arg, msg) in cases {
        refused(config(dt, duration).validate(nominal.max_dt()), arg, msg);
    }
}

#[test]
fn dt_above_the_rigid_bodys_stability_limit_is_refused_where_the_nominal_plant_takes_it() {
    let params = Params::default();
    let scenario = Scenario::new(ScenarioKind::Step);
    let ctl = || AnyGains::default_for(ControllerKind::Smc).build(&params.inertia).unwrap();
    let cfg = config(0.015, 1.0);
    assert!(Simulation::new(ctl(), NominalPlant::new(&params, &scenario).unwrap(), scenario, &params, cfg).is_ok());
    let rigid = RigidBodyPlant::new(&params, &scenario).unwrap();
    refused(
        Simulation::new(ctl(), rigid, scenario, &params, cfg).map(|_| ()),
        "dt",
        "dt must be <= the plant's RK4 stability limit, got 0.015",
    );
}

#[test]
fn bad_aircraft_parameters_are_refused_naming_the_field() {
    type Edit = fn(&mut Params);
    let cases: &[(Edit, &str, &str)] = &[
        (|p| p.mass = NAN, "mass", "mass must be finite and > 0, got NaN"),
        (|p| p.mass = -6.25, "mass", "mass must be finite and > 0, got -6.25"),
        (|p| p.g = 0.0, "g", "g must be finite and > 0, got 0"),
        (|p| p.inertia.ixx = -1.0, "inertia.ixx", "inertia.ixx must be finite and > 0, got -1"),
        (|p| p.inertia.iyy = INF, "inertia.iyy", "inertia.iyy must be finite and > 0, got inf"),
        (|p| p.inertia.ixz = NAN, "inertia.ixz", "inertia.ixz must be finite, got NaN"),
        // Positive diagonal, but not positive definite: Ixz² > Ixx·Izz.
        (
            |p| p.inertia = Inertia { ixx: 1.0, iyy: 1.0, izz: 1.0, ixz: 2.0 },
            "inertia.ixx*izz-ixz^2",
            "inertia.ixx*izz-ixz^2 must be > 0 (positive definite), got -3",
        ),
        (|p| p.u_max[2] = 0.0, "u_max", "u_max[2] must be finite and > 0, got 0"),
        (|p| p.u_max[0] = NAN, "u_max", "u_max[0] must be finite and > 0, got NaN"),
        (|p| p.arm[1] = -0.4, "arm", "arm[1] must be finite and > 0, got -0.4"),
        (|p| p.k_thrust = 0.0, "k_thrust", "k_thrust must be finite and > 0, got 0"),
        // Actuator min > max.
        (|p| p.rotor_speed_min = 1000.0, "rotor_speed_min", "rotor_speed_min must be < rotor_speed_max, got 1000"),
        (|p| p.tilt_max = 2.0, "tilt_max", "tilt_max must be < pi/2 rad, got 2"),
        (|p| p.motor_tau = -0.02, "motor_tau", "motor_tau must be finite and > 0, got -0.02"),
        (|p| p.servo_tau = NAN, "servo_tau", "servo_tau must be finite and > 0, got NaN"),
    ];
    let scenario = Scenario::new(ScenarioKind::Step);
    for (edit, arg, msg) in cases {
        let mut p = Params::default();
        edit(&mut p);
        refused(p.validate(), arg, msg);
        // Every consumer refuses it the same way.
        refused(NominalPlant::<f64>::new(&p, &scenario), arg, msg);
        refused(RigidBodyPlant::new(&p, &scenario), arg, msg);
    }
    // A scenario's inertia scale that is not positive.
    let mut s = scenario;
    s.plant_inertia_scale = -1.0;
    refused(
        NominalPlant::<f64>::new(&Params::default(), &s),
        "plant_inertia_scale",
        "plant_inertia_scale must be finite and > 0, got -1",
    );
}

#[test]
fn bad_scenario_states_setpoints_and_faults_are_refused_naming_the_field() {
    type Edit = fn(&mut Scenario);
    let cases: &[(Edit, &str, &str)] = &[
        (|s| s.x0[3] = NAN, "x0", "x0[3] must be finite, got NaN"),
        (|s| s.x0[0] = -INF, "x0", "x0[0] must be finite, got -inf"),
        (
            |s| s.reference = Reference::Step { target: Vec3::new(0.0, INF, 0.0) },
            "reference.target",
            "reference.target[1] must be finite, got inf",
        ),
        (
            |s| {
                s.reference = Reference::Hybrid {
                    a: Vec3::zeros(),
                    b: Vec3::zeros(),
                    c: Vec3::zeros(),
                    w1: 1.0,
                    w2: 1.0,
                    tau: 0.0,
                }
            },
            "reference.tau",
            "reference.tau must be finite and > 0, got 0",
        ),
        (
            |s| s.noise = Some(SensorNoise { sigma: -0.1, clip: 0.01 }),
            "noise.sigma",
            "noise.sigma must be finite and >= 0, got -0.1",
        ),
        (
            |s| s.noise = Some(SensorNoise { sigma: 0.1, clip: NAN }),
            "noise.clip",
            "noise.clip must be finite and >= 0, got NaN",
        ),
        (
            |s| s.disturbance = Psi { a: Vec3::new(NAN, 0.0, 0.0), ..Psi::CASE3 }.into(),
            "disturbance.a",
            "disturbance.a[0] must be finite, got NaN",
        ),
        (
            |s| s.disturbance = Psi { t_b: INF, ..Psi::CASE3 }.into(),
            "disturbance.t_b",
            "disturbance.t_b must be finite, got inf",
        ),
        (
            |s| {
                s.sensor_fault = Some(SensorFault { kind: SensorFaultKind::Nan { component: 9 }, start: 0.0, end: 1.0 })
            },
            "sensor_fault.component",
            "sensor_fault.component must be in 0..6, got 9",
        ),
        (
            |s| s.sensor_fault = Some(SensorFault { kind: SensorFaultKind::Dropout, start: 2.0, end: 1.0 }),
            "sensor_fault.end",
            "sensor_fault.end must be >= sensor_fault.start, got 1",
        ),
        (
            |s| s.sensor_fault = Some(SensorFault { kind: SensorFaultKind::Dropout, start: NAN, end: 1.0 }),
            "sensor_fault.start",
            "sensor_fault.start must be finite, got NaN",
        ),
        (
            |s| s.rotor_fault = Some(RotorFault { kind: RotorFaultKind::Failed, rotor: 4, start: 1.0 }),
            "rotor_fault.rotor",
            "rotor_fault.rotor must be a rotor index 0-3, got 4",
        ),
        (
            |s| s.rotor_fault = Some(RotorFault { kind: RotorFaultKind::Stuck, rotor: 0, start: -INF }),
            "rotor_fault.start",
            "rotor_fault.start must be finite, got -inf",
        ),
    ];
    for (edit, arg, msg) in cases {
        let mut s = Scenario::new(ScenarioKind::Step);
        edit(&mut s);
        refused(s.validate(), arg, msg);
        refused(RigidBodyPlant::new(&Params::default(), &s), arg, msg);
    }
}

#[test]
fn every_gains_key_of_every_controller_refuses_nan_inf_and_negatives() {
    // Unknown key, wrong shape, and for every key of every controller a NaN,
    // an inf and a negative first element.
    let mut total = 0;
    for kind in ControllerKind::ALL {
        let mut g = AnyGains::default_for(kind);
        refused(
            g.set("nope", &[1.0, 2.0, 3.0]),
            "gains key",
            &format!("unknown gains key; expected one of: {}", g.key_list()),
        );
        for (key, n) in g.params().iter().map(|p| (p.name, p.len())) {
            let e = g.set(key, &vec![1.0; n + 1]).unwrap_err();
            assert_eq!(e, Error::Shape { arg: key, expected: n, got: n + 1 });
            for bad in [NAN, INF, -1.0] {
                let mut g = AnyGains::default_for(kind);
                let mut v = g.get(key).unwrap().to_vec();
                v[0] = bad;
                g.set(key, &v).unwrap();
                // Negative is legal only for the RBF centres (and cnnsmc's weights).
                let legal_negative =
                    bad == -1.0 && (key == "centers" || (kind == ControllerKind::Cnnsmc && key == "weights"));
                if legal_negative {
                    // Sign-free, but cnnsmc's weights must stay within ±w_max.
                    if let Err(e) = g.validate() {
                        assert_eq!(e.arg(), key, "{e}");
                    }
                    continue;
                }
                let e = g.validate().expect_err(&format!("{} accepted {key}[0] = {bad}", kind.name()));
                assert_eq!(e.arg(), key, "{e}");
                assert!(e.to_string().starts_with(&format!("{key}[0] must be")), "{e}");
                assert!(e.to_string().ends_with(&format!("got {bad}")), "{e}");
                // The constructor refuses exactly as validate does.
                assert_eq!(g.build(&Inertia::TABLE1).unwrap_err().to_string(), e.to_string());
                total += 1;
            }
        }
    }
    assert_eq!(total, 93, "32 keys × 3 bad values, less the 3 legal negatives");
}

#[test]
fn a_non_positive_boundary_layer_or_rbf_width_is_refused() {
    let mut g = AnyGains::default_for(ControllerKind::SmcSat);
    g.set("phi", &[0.0, 0.02, 0.02]).unwrap();
    refused(g.validate(), "phi", "phi[0] must be finite and > 0, got 0");
    g.set("phi", &[0.02, -0.02, 0.02]).unwrap();
    refused(g.validate(), "phi", "phi[1] must be finite and > 0, got -0.02");
    for kind in [ControllerKind::Annsmc, ControllerKind::Cnnsmc] {
        let mut g = AnyGains::default_for(kind);
        let mut w = g.get("widths").unwrap().to_vec();
        w[7] = 0.0;
        g.set("widths", &w).unwrap();
        refused(g.validate(), "widths", "widths[7] must be finite and > 0, got 0");
    }
    refused(
        Rbf::<4>::new([[0.0; 2]; 4], [1.0, 1.0, -1.0, 1.0], [0.0; 4]),
        "widths",
        "widths[2] must be finite and > 0, got -1",
    );
    refused(
        Rbf::<4>::new([[0.0, NAN], [0.0; 2], [0.0; 2], [0.0; 2]], [1.0; 4], [0.0; 4]),
        "centers",
        "centers[1] must be finite, got NaN",
    );
}

#[test]
fn every_controller_refuses_an_inertia_that_is_not_positive_definite() {
    let bad = Inertia { ixz: 10.0, ..Inertia::TABLE1 };
    for kind in ControllerKind::ALL {
        let e = AnyGains::default_for(kind).build(&bad).unwrap_err();
        assert_eq!(e.arg(), "inertia.ixx*izz-ixz^2", "{}: {e}", kind.name());
    }
}

#[test]
fn non_finite_wrenches_and_bad_rotor_indices_are_refused() {
    refused(check_wrench(&Wrench::new(61.0, NAN, 0.0, 0.0)), "wrench", "wrench[1] must be finite, got NaN");
    refused(check_wrench(&Wrench::new(INF, 0.0, 0.0, 0.0)), "wrench", "wrench[0] must be finite, got inf");
    let fast = FastAllocator::from_params(&Params::default()).unwrap();
    refused(fast.allocate(&Wrench::new(61.0, 0.0, -INF, 0.0)), "wrench", "wrench[2] must be finite, got -inf");
    refused(check_failed(Some(4)), "failed_rotor", "failed_rotor must be a rotor index 0-3, got 4");
    let mut fast2 = fast;
    refused(
        fast2.set_failed(Some(usize::MAX)),
        "failed_rotor",
        &format!("failed_rotor must be a rotor index 0-3, got {}", usize::MAX as i64),
    );
    assert_eq!(fast2, fast, "a refused index changed the allocator");
    let mut plant = RigidBodyPlant::new(&Params::default(), &Scenario::new(ScenarioKind::Step)).unwrap();
    refused(plant.fail_rotor(Some(7)), "failed_rotor", "failed_rotor must be a rotor index 0-3, got 7");
    assert_eq!(plant.failed(), None);
    // Actuator min > max, and the tilt range.
    refused(Limits::new(10.0, 5.0, 0.2), "limits.t_min", "limits.t_min must be < limits.t_max, got 10");
    refused(Limits::new(-1.0, 5.0, 0.2), "limits.t_min", "limits.t_min must be finite and >= 0, got -1");
    refused(Limits::new(0.0, NAN, 0.2), "limits.t_max", "limits.t_max must be finite and > 0, got NaN");
    refused(Limits::new(0.0, 5.0, 1.6), "limits.tilt_max", "limits.tilt_max must be < pi/2 rad, got 1.6");
    refused(Effectiveness::new(Vec3::new(0.4, 0.0, 0.4), 0.01), "arm", "arm[1] must be finite and > 0, got 0");
    refused(
        Effectiveness::new(Vec3::repeat(0.4), -0.01),
        "torque_ratio",
        "torque_ratio must be finite and >= 0, got -0.01",
    );
}

/// A non-finite measurement, setpoint or step is not an error at run time:
/// the controller flags a fault and holds a finite output.
#[test]
fn non_finite_inputs_to_a_running_controller_are_faults_not_panics() {
    let r0 = RefSample::default();
    for kind in ControllerKind::ALL {
        for bad in [NAN, INF, -INF] {
            let mut c = AnyGains::default_for(kind).build(&Inertia::TABLE1).unwrap();
            let mut y = State::zeros();
            y[2] = 0.01;
            let u0 = c.update(&y, &r0, 1e-3);
            assert!(!c.status().fault);
            let mut y_bad = y;
            y_bad[1] = bad;
            let r_bad = RefSample { r: Vec3::new(0.0, bad, 0.0), ..r0 };
            for (y, r, h) in [(&y_bad, &r0, 1e-3), (&y, &r_bad, 1e-3), (&y, &r0, bad), (&y, &r0, 0.0), (&y, &r0, -1e-3)]
            {
                let u = c.update(y, r, h);
                assert!(c.status().fault, "{}: no fault for {bad}", kind.name());
                assert_eq!(u, u0, "{}: output not held", kind.name());
            }
        }
    }
}

#[test]
fn a_fault_that_starts_outside_the_run_is_refused_naming_its_start() {
    // A fault starting at or after the end (or before t = 0) never meets
    // the run as written: refused instead of silently flown fault-free.
    let params = Params::default();
    let ctl = || AnyGains::default_for(ControllerKind::Smc).build(&params.inertia).unwrap();
    let cfg = config(1e-3, 5.0);
    let sensor = |start: f64| SensorFault { kind: SensorFaultKind::Dropout, start, end: start + 1.0 };
    let rotor = |start: f64| RotorFault { kind: RotorFaultKind::Failed, rotor: 1, start };
    for start in [5.0, 7.5, -0.5] {
        let mut s = Scenario::new(ScenarioKind::Step);
        s.sensor_fault = Some(sensor(start));
        let plant = NominalPlant::new(&params, &s).unwrap();
        refused(
            Simulation::new(ctl(), plant, s, &params, cfg).map(|_| ()),
            "sensor_fault.start",
            &format!("sensor_fault.start must be in [0, duration), got {start}"),
        );
        let mut s = Scenario::new(ScenarioKind::Step);
        s.rotor_fault = Some(rotor(start));
        let plant = RigidBodyPlant::new(&params, &s).unwrap();
        refused(
            Simulation::new(ctl(), plant, s, &params, cfg).map(|_| ()),
            "rotor_fault.start",
            &format!("rotor_fault.start must be in [0, duration), got {start}"),
        );
    }
    // Inside the run, both are flown.
    let mut s = Scenario::new(ScenarioKind::Step);
    s.sensor_fault = Some(sensor(4.999));
    s.rotor_fault = Some(rotor(0.0));
    let plant = RigidBodyPlant::new(&params, &s).unwrap();
    assert!(Simulation::new(ctl(), plant, s, &params, cfg).is_ok());
}
