//! Faults injected into scenarios degrade safely on both plants (issue 9):
//! sensor NaN and dropout (one step, N steps) on the rigid-body plant, a
//! rotor that fails or sticks mid-flight, and a demand far beyond the torque
//! limits. Every run is seeded and deterministic.
//!
//! What "safely" means here: no NaN or inf ever reaches an actuator (torque
//! command, rotor speed or tilt command), the fault is flagged while it lasts,
//! the controller's integrators and adaptive state stay bounded, and where
//! the aircraft can still fly the attitude comes back to the reference.

use qtra_core::allocation::ROTORS;
use qtra_core::controller::HOLD_STEPS;
use qtra_core::prelude::*;
use qtra_core::runner::{run, Trajectory};
use qtra_core::scenario::{Reference, RotorFault, RotorFaultKind, SensorFault, SensorFaultKind};

fn fly(kind: ControllerKind, plant: PlantKind, scenario: &Scenario, duration: f64) -> Trajectory {
    let params = Params::default();
    let controller = AnyGains::default_for(kind).build(&params.inertia).unwrap();
    let plant = AnyPlant::new(plant, &params, scenario).unwrap();
    run(controller, plant, scenario, &params, SimConfig { duration, seed: 5, ..SimConfig::default() }).unwrap()
}

/// Nothing non-finite in what reaches the actuators, at any sample.
fn actuators_finite(traj: &Trajectory) -> bool {
    traj.control.iter().all(|v| v.is_finite())
        && traj.rotor_speed_cmd.iter().all(|v| v.is_finite())
        && traj.tilt_cmd.iter().all(|v| v.is_finite())
        && traj.state.iter().all(|v| v.is_finite())
}

/// max |angle − r| over the last `tail` samples, rad.
fn late_error(traj: &Trajectory, tail: usize) -> f64 {
    let n = traj.len();
    (n - tail..n)
        .flat_map(|k| (0..3).map(move |ch| (k, ch)))
        .map(|(k, ch)| (traj.state[6 * k + 2 * ch] - traj.reference[6 * k + 2 * ch]).abs())
        .fold(0.0, f64::max)
}

fn sensor_fault_on_rigid_body(fault: SensorFault) {
    let mut scenario = Scenario::new(ScenarioKind::Disturbance);
    scenario.sensor_fault = Some(fault);
    for kind in ControllerKind::ALL {
        let traj = fly(kind, PlantKind::RigidBody, &scenario, 6.0);
        let name = kind.name();
        assert!(actuators_finite(&traj), "{name}: a non-finite value reached the actuators");
        let window: Vec<usize> =
            (0..traj.len()).filter(|&k| traj.t[k] >= fault.start && traj.t[k] < fault.end).collect();
        assert!(!window.is_empty());
        let before = window[0] - 1;
        for (i, &k) in window.iter().enumerate() {
            assert!(traj.fault[k], "{name} at k={k}: fault not flagged");
            let u = &traj.control[3 * k..3 * k + 3];
            if (i as u32) < HOLD_STEPS {
                assert_eq!(u, &traj.control[3 * before..3 * before + 3], "{name}: not held at k={k}");
            } else {
                assert!(u.iter().all(|v| *v == 0.0), "{name}: not zero after the hold at k={k}");
            }
            for ch in 0..3 {
                let (a, b) = (traj.integrator[3 * k + ch], traj.integrator[3 * before + ch]);
                assert!(a.is_nan() && b.is_nan() || a == b, "{name}: integrator moved during the fault");
                let (a, b) = (traj.mu[3 * k + ch], traj.mu[3 * before + ch]);
                assert!(a.is_nan() && b.is_nan() || a == b, "{name}: mu adapted during the fault");
            }
        }
        assert!(!traj.fault[window.last().unwrap() + 1], "{name}: fault flag stuck after the sensor came back");
        let e = late_error(&traj, 500);
        assert!(e < 0.01, "{name} did not recover on the rigid body: {e} rad");
    }
}

#[test]
fn one_step_sensor_nan_on_the_rigid_body_is_bridged_by_every_controller() {
    sensor_fault_on_rigid_body(SensorFault { kind: SensorFaultKind::Nan { component: 1 }, start: 2.0, end: 2.0005 });
}

#[test]
fn fifty_step_sensor_nan_on_the_rigid_body_holds_then_zeroes_and_recovers() {
    sensor_fault_on_rigid_body(SensorFault { kind: SensorFaultKind::Nan { component: 4 }, start: 2.0, end: 2.05 });
}

#[test]
fn hundred_step_dropout_on_the_rigid_body_holds_then_zeroes_and_recovers() {
    sensor_fault_on_rigid_body(SensorFault { kind: SensorFaultKind::Dropout, start: 2.0, end: 2.1 });
}

fn rotor_fault(kind: RotorFaultKind, rotor: usize) -> Scenario<'static> {
    let mut scenario = Scenario::new(ScenarioKind::Step);
    scenario.rotor_fault = Some(RotorFault { kind, rotor, start: 2.0 });
    scenario
}

/// A detected rotor failure mid-flight. The failed rotor is commanded to
/// zero and spins down, nothing non-finite reaches an actuator, and the
/// allocation flags what it cannot deliver. It cannot deliver much: with one
/// corner of the square gone, roll and pitch balance ask the opposite rotor
/// for zero thrust, below its minimum speed, so a residual torque remains and
/// no controller holds the attitude: 16–33° off on the worst axis 3 s after
/// the failure with the core defaults flown here (checked below; 16–32° with
/// the rotors' inertia left out). The safe-degradation claim is about the signals, not
/// the flight.
#[test]
fn a_failed_rotor_mid_flight_stops_is_flagged_and_nothing_goes_non_finite() {
    let params = Params::default();
    let (mut least, mut most) = (f64::INFINITY, 0.0f64);
    for rotor in 0..ROTORS {
        let scenario = rotor_fault(RotorFaultKind::Failed, rotor);
        for kind in ControllerKind::ALL {
            let name = kind.name();
            let traj = fly(kind, PlantKind::RigidBody, &scenario, 5.0);
            assert!(actuators_finite(&traj), "{name}, rotor {rotor}: non-finite actuator value");
            let (mut flagged, mut after) = (0, 0);
            for k in 0..traj.len() {
                let cmd = traj.rotor_speed_cmd[4 * k + rotor];
                if traj.t[k] < 2.0 {
                    assert!(cmd > 0.0, "{name}: rotor {rotor} off before the fault");
                } else {
                    assert_eq!(cmd, 0.0, "{name}: failed rotor {rotor} still commanded at t={}", traj.t[k]);
                    after += 1;
                    flagged += (traj.allocation_status[k] == AllocStatus::Saturated) as usize;
                }
                for i in 0..ROTORS {
                    let w = traj.rotor_speed_cmd[4 * k + i];
                    assert!(w == 0.0 || (params.rotor_speed_min..=params.rotor_speed_max).contains(&w));
                    assert!(traj.tilt_cmd[4 * k + i].abs() <= params.tilt_max + 1e-12);
                }
            }
            assert!(flagged * 10 >= after * 9, "{name}, rotor {rotor}: only {flagged}/{after} steps flagged");
            // The rotor spins down with the motor lag (20 ms): after 3 s it is gone.
            let k = traj.len() - 1;
            assert!(traj.rotor_speed[4 * k + rotor] < 1e-6, "{name}: rotor {rotor} still turning");
            // Anti-windup keeps the integrators bounded while the torque is short.
            let worst = traj.integrator.iter().filter(|v| v.is_finite()).fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(worst < 100.0, "{name}: integrator wound up to {worst}");
            let off = (0..3).map(|a| (traj.state[6 * k + 2 * a] - traj.reference[6 * k + 2 * a]).abs());
            let off = off.fold(0.0, f64::max).to_degrees();
            (least, most) = (least.min(off), most.max(off));
        }
    }
    assert!(least.round() == 16.0 && most.round() == 33.0, "worst-axis error after 3 s: {least:.1}–{most:.1}°");
}

#[test]
fn a_stuck_rotor_keeps_its_speed_while_the_allocation_still_counts_on_it() {
    let scenario = rotor_fault(RotorFaultKind::Stuck, 2);
    for kind in ControllerKind::ALL {
        let name = kind.name();
        let traj = fly(kind, PlantKind::RigidBody, &scenario, 5.0);
        assert!(actuators_finite(&traj), "{name}: non-finite actuator value");
        let k0 = traj.t.iter().position(|&t| t >= 2.0).unwrap();
        let stuck_at = traj.rotor_speed[4 * k0 + 2];
        for k in k0 + 1..traj.len() {
            assert!((traj.rotor_speed[4 * k + 2] - stuck_at).abs() < 1e-9, "{name}: stuck rotor moved");
        }
        // Undetected, but the stuck speed is close to hover trim: the other
        // three absorb it through the attitude feedback.
        let e = late_error(&traj, 500);
        assert!(e < 0.5f64.to_radians(), "{name}, rotor stuck: error {e} rad at the end");
    }
}

#[test]
fn reset_after_a_rotor_fault_flies_healthy_again() {
    let params = Params::default();
    let scenario = rotor_fault(RotorFaultKind::Failed, 0);
    let mut plant = RigidBodyPlant::new(&params, &scenario).unwrap();
    for k in 0..3000 {
        plant.step(k as f64 * 1e-3, &Vec3::zeros(), 1e-3, &qtra_core::scenario::CALM);
    }
    assert_eq!(plant.failed(), Some(0));
    plant.reset(&State::zeros());
    assert_eq!(plant.failed(), None);
    assert!(plant.rotor_speeds()[0] > 0.0);
}

#[test]
fn a_rotor_fault_on_the_nominal_plant_is_refused_not_ignored() {
    let err = NominalPlant::<f64>::new(&Params::default(), &rotor_fault(RotorFaultKind::Failed, 1)).unwrap_err();
    assert_eq!(err.arg(), "rotor_fault.rotor");
    assert!(err.to_string().contains("rigid_body"), "{err}");
}

/// A 40° step from a fast spin: every controller's demand is far beyond the
/// torque limits at first. The applied torque stays inside them, the saturation is flagged,
/// the integrators stay bounded (anti-windup) and nothing goes non-finite.
#[test]
fn a_saturating_demand_is_clamped_flagged_and_does_not_wind_up() {
    let params = Params::default();
    let mut scenario = Scenario::new(ScenarioKind::Step);
    scenario.reference =
        Reference::Step { target: Vec3::new(40f64.to_radians(), -40f64.to_radians(), 40f64.to_radians()) };
    // Starting at 3 rad/s the wrong way: the equivalent control alone asks
    // for ~I·c·ė ≈ 60 N·m, five times the limit.
    scenario.x0 = State::from([0.0, -3.0, 0.0, 3.0, 0.0, -3.0]);
    for plant in PlantKind::ALL {
        for kind in ControllerKind::ALL {
            let name = kind.name();
            let traj = fly(kind, plant, &scenario, 4.0);
            assert!(actuators_finite(&traj), "{name} on {}: non-finite", plant.name());
            for k in 0..traj.len() {
                for ch in 0..3 {
                    assert!(traj.control[3 * k + ch].abs() <= params.u_max[ch], "{name}: torque beyond the limit");
                }
            }
            let saturated = traj.saturated.iter().filter(|s| **s).count();
            assert!(saturated > 0, "{name} on {}: a 40° step never saturated", plant.name());
            // The true integrators (DIPID's ∫e, super-twisting's v) must not
            // wind up; the NN laws log a residual filter in that slot, which
            // legitimately follows the undelivered torque (finite is the rule).
            let worst_integrator = traj.integrator.iter().filter(|v| v.is_finite()).fold(0.0f64, |m, v| m.max(v.abs()));
            if matches!(kind, ControllerKind::Dipid | ControllerKind::Stsmc) {
                assert!(
                    worst_integrator < 100.0,
                    "{name} on {}: integrator wound up to {worst_integrator}",
                    plant.name()
                );
            }
            let worst_mu = traj.mu.iter().filter(|v| v.is_finite()).fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(worst_mu < 1e3, "{name}: mu grew to {worst_mu}");
        }
    }
}

/// The same seed and faults give bit-identical runs (faults are scriptable
/// and reproducible).
#[test]
fn faulty_runs_are_deterministic() {
    let mut scenario = Scenario::new(ScenarioKind::Noise);
    scenario.sensor_fault = Some(SensorFault { kind: SensorFaultKind::Dropout, start: 1.0, end: 1.03 });
    scenario.rotor_fault = Some(RotorFault { kind: RotorFaultKind::Failed, rotor: 3, start: 1.5 });
    let a = fly(ControllerKind::Annsmc, PlantKind::RigidBody, &scenario, 2.5);
    let b = fly(ControllerKind::Annsmc, PlantKind::RigidBody, &scenario, 2.5);
    // Bit patterns, since the dropout records NaN measurements (NaN != NaN).
    let bits = |t: &Trajectory| -> Vec<u64> {
        [&t.state, &t.measured, &t.control, &t.mu, &t.rotor_speed_cmd]
            .iter()
            .flat_map(|v| v.iter().map(|x| x.to_bits()))
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a.fault, b.fault);
}
