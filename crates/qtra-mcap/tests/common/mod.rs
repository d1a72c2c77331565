//! Shared by the integration tests: short real runs and NaN-aware equality.
#![allow(dead_code)]

use qtra_core::prelude::*;
use qtra_core::runner::{run, Trajectory};
use qtra_mcap::RunInfo;

/// A run of `controller` on `scenario` (nominal plant) with its info.
pub fn real_run(kind: ControllerKind, scenario: ScenarioKind, duration: f64, seed: u64) -> (Trajectory, RunInfo) {
    run_on(PlantKind::Nominal, kind, scenario, duration, seed)
}

/// A run on either plant.
pub fn run_on(
    plant: PlantKind,
    kind: ControllerKind,
    scenario: ScenarioKind,
    duration: f64,
    seed: u64,
) -> (Trajectory, RunInfo) {
    let params = Params::default();
    let sc = Scenario::new(scenario);
    let config = SimConfig { duration, seed, ..SimConfig::default() };
    let gains = AnyGains::default_for(kind);
    let controller = gains.build(&params.inertia).unwrap();
    let traj = run(controller, AnyPlant::new(plant, &params, &sc).unwrap(), &sc, &params, config).unwrap();
    let info = RunInfo::new(kind.name(), scenario.name(), plant.name(), &config).with_gains(&gains);
    (traj, info)
}

/// Same bits, or both NaN (JSON keeps -0.0 and every finite bit; NaN has no payload in the log).
pub fn same(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
}

/// Every array of two trajectories agrees (see [`same`]); metrics too.
pub fn assert_same(a: &Trajectory, b: &Trajectory) {
    let cols: [(&str, &Vec<f64>, &Vec<f64>); 14] = [
        ("rotor_speed", &a.rotor_speed, &b.rotor_speed),
        ("tilt", &a.tilt, &b.tilt),
        ("rotor_speed_cmd", &a.rotor_speed_cmd, &b.rotor_speed_cmd),
        ("tilt_cmd", &a.tilt_cmd, &b.tilt_cmd),
        ("undelivered", &a.undelivered, &b.undelivered),
        ("t", &a.t, &b.t),
        ("state", &a.state, &b.state),
        ("measured", &a.measured, &b.measured),
        ("reference", &a.reference, &b.reference),
        ("control", &a.control, &b.control),
        ("sliding", &a.sliding, &b.sliding),
        ("sliding_rate", &a.sliding_rate, &b.sliding_rate),
        ("mu", &a.mu, &b.mu),
        ("integrator", &a.integrator, &b.integrator),
    ];
    for (name, x, y) in cols {
        assert!(same(x, y), "{name} differs");
    }
    assert_eq!(a.fault, b.fault, "fault differs");
    assert_eq!(a.saturated, b.saturated, "saturated differs");
    assert_eq!(a.allocation_status, b.allocation_status, "allocation_status differs");
    match (&a.metrics, &b.metrics) {
        (Some(m), Some(n)) => {
            for (i, (x, y)) in m.values.iter().zip(n.values.iter()).enumerate() {
                assert!(same(x, y), "metric {} differs: {x:?} vs {y:?}", qtra_core::metrics::NAMES[i]);
            }
        }
        (None, None) => {}
        _ => panic!("metrics present in one trajectory only"),
    }
}

/// The first `n` samples of a trajectory (no metrics).
pub fn prefix(t: &Trajectory, n: usize) -> Trajectory {
    Trajectory {
        t: t.t[..n].to_vec(),
        state: t.state[..6 * n].to_vec(),
        measured: t.measured[..6 * n].to_vec(),
        reference: t.reference[..6 * n].to_vec(),
        control: t.control[..3 * n].to_vec(),
        sliding: t.sliding[..3 * n].to_vec(),
        sliding_rate: t.sliding_rate[..3 * n].to_vec(),
        mu: t.mu[..3 * n].to_vec(),
        integrator: t.integrator[..3 * n].to_vec(),
        fault: t.fault[..n].to_vec(),
        saturated: t.saturated[..3 * n].to_vec(),
        rotor_speed: t.rotor_speed[..4 * n.min(t.allocation_status.len())].to_vec(),
        tilt: t.tilt[..4 * n.min(t.allocation_status.len())].to_vec(),
        rotor_speed_cmd: t.rotor_speed_cmd[..4 * n.min(t.allocation_status.len())].to_vec(),
        tilt_cmd: t.tilt_cmd[..4 * n.min(t.allocation_status.len())].to_vec(),
        undelivered: t.undelivered[..4 * n.min(t.allocation_status.len())].to_vec(),
        allocation_status: t.allocation_status[..n.min(t.allocation_status.len())].to_vec(),
        metrics: None,
    }
}
