//! Injected sensor faults degrade safely (issue 9): the controller holds a
//! safe output, freezes its integrators and adaptation, flags the fault, and
//! no NaN ever reaches an actuator.

use qtra_core::controller::HOLD_STEPS;
use qtra_core::prelude::*;
use qtra_core::runner::{run, Trajectory};
use qtra_core::scenario::{SensorFault, SensorFaultKind};

fn faulty_run(kind: ControllerKind, fault: SensorFault, scenario: ScenarioKind) -> Trajectory {
    let params = Params::default();
    let mut scenario = Scenario::new(scenario);
    scenario.sensor_fault = Some(fault);
    let controller = AnyGains::default_for(kind).build(&params.inertia).unwrap();
    let plant = NominalPlant::new(&params, &scenario).unwrap();
    run(controller, plant, &scenario, &params, SimConfig { duration: 6.0, ..SimConfig::default() }).unwrap()
}

fn check(kind: ControllerKind, fault: SensorFault) {
    let traj = faulty_run(kind, fault, ScenarioKind::Disturbance);
    let h = 1e-3;
    let window: Vec<usize> = (0..traj.len()).filter(|&k| traj.t[k] >= fault.start && traj.t[k] < fault.end).collect();
    assert!(!window.is_empty());
    assert!(traj.control.iter().all(|u| u.is_finite()), "{}: NaN reached the actuators", kind.name());
    for (i, &k) in window.iter().enumerate() {
        assert!(traj.fault[k], "{} at k={k}: fault not flagged", kind.name());
        assert!(traj.measured[6 * k..6 * k + 6].iter().any(|v| v.is_nan()));
        let u = &traj.control[3 * k..3 * k + 3];
        let before = &traj.control[3 * (window[0] - 1)..3 * window[0]];
        if (i as u32) < HOLD_STEPS {
            assert_eq!(u, before, "{}: not held at k={k}", kind.name());
        } else {
            assert!(u.iter().all(|v| *v == 0.0), "{}: not zero after the hold at k={k}", kind.name());
        }
        // Integrators freeze for the length of the fault.
        let (a, b) = (&traj.integrator[3 * k..3 * k + 3], &traj.integrator[3 * (window[0] - 1)..3 * window[0]]);
        for ch in 0..3 {
            assert!(a[ch].is_nan() && b[ch].is_nan() || a[ch] == b[ch], "{}: integrator moved", kind.name());
        }
    }
    // Afterwards the fault clears and the controller recovers.
    let after = window.last().unwrap() + 1;
    assert!(!traj.fault[after]);
    let late = (traj.len() - 500..traj.len())
        .all(|k| (0..3).all(|ch| (traj.state[6 * k + 2 * ch] - traj.reference[6 * k + 2 * ch]).abs() < 0.01));
    assert!(late, "{} did not recover (h = {h})", kind.name());
}

#[test]
fn one_step_sensor_nan_is_bridged_by_every_controller() {
    for kind in ControllerKind::ALL {
        check(kind, SensorFault { kind: SensorFaultKind::Nan { component: 3 }, start: 2.0, end: 2.0005 });
    }
}

#[test]
fn long_dropout_holds_then_drops_to_zero_torque_and_recovers() {
    for kind in ControllerKind::ALL {
        check(kind, SensorFault { kind: SensorFaultKind::Dropout, start: 2.0, end: 2.1 });
    }
}

#[test]
fn sensor_fault_outside_the_measurement_is_a_typed_error() {
    let params = Params::default();
    let mut scenario = Scenario::new(ScenarioKind::Step);
    scenario.sensor_fault = Some(SensorFault { kind: SensorFaultKind::Nan { component: 6 }, start: 0.0, end: 1.0 });
    let err = NominalPlant::<f64>::new(&params, &scenario).unwrap_err();
    assert_eq!(err.to_string(), "sensor_fault.component must be in 0..6, got 6");
}
