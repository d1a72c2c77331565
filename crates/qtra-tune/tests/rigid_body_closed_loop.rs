//! Every controller on the rigid-body plant (`docs/MODEL.md` §3): the `step` case
//! is held, the actuators stay inside their limits, and the actuator record
//! reaches the trajectory.

use qtra_core::prelude::*;
use qtra_core::runner::{run, Trajectory};

const STEP_DEG: [f64; 3] = [3.0, 1.0, 2.0];

fn run_on(plant: PlantKind, kind: ControllerKind, scenario: ScenarioKind) -> Trajectory {
    run_with(plant, AnyGains::default_for(kind), scenario)
}

fn run_with(plant: PlantKind, gains: AnyGains, scenario: ScenarioKind) -> Trajectory {
    let params = Params::default();
    let scenario = Scenario::new(scenario);
    let plant = AnyPlant::new(plant, &params, &scenario).unwrap();
    let controller = gains.build(&params.inertia).unwrap();
    run(controller, plant, &scenario, &params, SimConfig::default()).unwrap()
}

/// max |e| over the last `seconds` of the run, per channel, rad.
fn tail_error(traj: &Trajectory, seconds: f64) -> [f64; 3] {
    let n = traj.len();
    let from = n - (seconds / 1e-3) as usize;
    let mut worst = [0.0f64; 3];
    for k in from..n {
        for ch in 0..3 {
            let e = traj.state[6 * k + 2 * ch] - STEP_DEG[ch].to_radians();
            worst[ch] = worst[ch].max(e.abs());
        }
    }
    worst
}

#[test]
fn every_controller_holds_the_step_case() {
    for kind in ControllerKind::ALL {
        assert_holds_step(kind, &run_on(PlantKind::RigidBody, kind, ScenarioKind::Step));
    }
}

#[test]
fn the_shipped_gains_hold_the_step_case() {
    // What `qtra.simulate(c, "step", plant="rigid_body")` flies: the shipped
    // gains are tuned on both plants inside each law's stability conditions
    // (the cnnsmc tuned on the nominal model alone limit-cycled here).
    for kind in ControllerKind::ALL {
        assert_holds_step(kind, &run_with(PlantKind::RigidBody, qtra_tune::shipped_gains(kind), ScenarioKind::Step));
    }
}

fn assert_holds_step(kind: ControllerKind, traj: &Trajectory) {
    let m = traj.metrics.as_ref().unwrap();
    let sse = m.get("steady_state_error").unwrap();
    let tail = tail_error(traj, 3.0);
    assert!(traj.state.iter().all(|v| v.is_finite()), "{}", kind.name());
    for ch in 0..3 {
        let step = STEP_DEG[ch].to_radians();
        // Held: mean error of the last second within 10 % of the step and
        // never more than 20 % off over the last 3 s. (Plain sgn-SMC
        // limit-cycles in yaw through the 50 ms tilt servos at about
        // ±0.28°, 14 % of the 2° step; the smooth laws settle to < 1e-3°.)
        assert!(sse[ch] < 0.10 * step, "{} ch {ch}: steady-state error {}", kind.name(), sse[ch]);
        assert!(tail[ch] < 0.20 * step, "{} ch {ch}: tail error {}", kind.name(), tail[ch]);
    }
}

#[test]
fn smooth_laws_settle_on_the_rigid_body_as_on_the_nominal_plant() {
    for kind in [ControllerKind::Dipid, ControllerKind::SmcSat, ControllerKind::Stsmc] {
        let traj = run_on(PlantKind::RigidBody, kind, ScenarioKind::Step);
        let settle = traj.metrics.as_ref().unwrap().get("settling_time").unwrap();
        let tail = tail_error(&traj, 3.0);
        for ch in 0..3 {
            assert!(settle[ch] < 5.0, "{} ch {ch}: settling {}", kind.name(), settle[ch]);
            assert!(tail[ch] < 0.01 * STEP_DEG[ch].to_radians(), "{} ch {ch}: tail {}", kind.name(), tail[ch]);
        }
    }
}

#[test]
fn actuators_stay_inside_their_limits_and_are_recorded() {
    let p = Params::default();
    for kind in ControllerKind::ALL {
        for scenario in ScenarioKind::ALL {
            let traj = run_on(PlantKind::RigidBody, kind, scenario);
            let n = traj.len();
            assert_eq!(traj.rotor_speed.len(), 4 * n);
            assert_eq!(traj.tilt_cmd.len(), 4 * n);
            assert_eq!(traj.undelivered.len(), 4 * n);
            assert_eq!(traj.allocation_status.len(), n);
            let eps = 1e-9;
            for (&w, &wc) in traj.rotor_speed.iter().zip(&traj.rotor_speed_cmd) {
                assert!(w >= p.rotor_speed_min - eps && w <= p.rotor_speed_max + eps, "speed {w}");
                assert!(wc >= p.rotor_speed_min - eps && wc <= p.rotor_speed_max + eps, "speed cmd {wc}");
            }
            for (&g, &gc) in traj.tilt.iter().zip(&traj.tilt_cmd) {
                assert!(g.abs() <= p.tilt_max + eps && gc.abs() <= p.tilt_max + eps, "tilt {g} cmd {gc}");
            }
            // The tilt servos' rate limit holds between samples.
            for k in 1..n {
                for i in 0..4 {
                    let rate = (traj.tilt[4 * k + i] - traj.tilt[4 * (k - 1) + i]) / 1e-3;
                    assert!(rate.abs() <= p.tilt_rate_max + 1e-6, "tilt rate {rate}");
                }
            }
        }
    }
}

#[test]
fn nominal_plant_records_no_actuators() {
    let traj = run_on(PlantKind::Nominal, ControllerKind::SmcSat, ScenarioKind::Step);
    assert!(traj.rotor_speed.is_empty() && traj.allocation_status.is_empty());
}

#[test]
fn plant_names_round_trip_and_unknown_is_none() {
    for kind in PlantKind::ALL {
        assert_eq!(PlantKind::from_name(kind.name()), Some(kind));
    }
    assert_eq!(PlantKind::from_name("rigid"), None);
}

#[test]
fn saturation_feedback_stops_dipid_winding_up() {
    // A torque limit far below what the step needs: with the feedback the
    // integrator only moves in the direction that unloads the limit. (The
    // loop feeds back only the actuators' shortfall; here the test plays the
    // actuators and reports the clamp itself.)
    let params = Params { u_max: Vec3::new(0.5, 0.5, 0.2), ..Params::default() };
    let scenario = Scenario::new(ScenarioKind::Step);
    let gains = DipidGains { ki: Vec3::repeat(64.0), i_max: Vec3::repeat(10.0), ..DipidGains::default() };
    let mut free = Dipid::new(gains, &params.inertia).unwrap();
    let mut fed = Dipid::new(gains, &params.inertia).unwrap();
    let y = State::zeros();
    let r = scenario.reference.sample(0.0);
    for _ in 0..1000 {
        let _ = free.update(&y, &r, 1e-3);
        let raw = fed.update(&y, &r, 1e-3);
        let u = raw.zip_map(&params.u_max, |v, m| v.clamp(-m, m));
        let upper = [raw[0] > u[0], raw[1] > u[1], raw[2] > u[2]];
        let lower = [raw[0] < u[0], raw[1] < u[1], raw[2] < u[2]];
        fed.set_saturation(upper, lower);
    }
    // e < 0 on every channel (below the step): ∫e runs negative and u up into
    // the upper limit; with the feedback it stops after the first step.
    for ch in 0..3 {
        let (i_free, i_fed) = (free.status().integrator[ch], fed.status().integrator[ch]);
        assert!(i_free < -0.005, "{i_free}");
        assert!(i_fed.abs() < 1e-4, "ch {ch}: {i_fed}");
    }
}
