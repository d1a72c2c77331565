//! The std-side runner: one closed-loop run collected into flat arrays
//! (row-major, one row per sample) for Python, the tests and the logs.
//!
//! The loop itself is [`Simulation`]; this only owns the memory, allocated
//! once before the first step.

use std::vec::Vec;

use crate::allocation::AllocStatus;
use crate::closed_loop::{Sample, SimConfig, Simulation, Sink};
use crate::controller::Controller;
use crate::error::Error;
use crate::metrics::{Metrics, MetricsAccumulator};
use crate::params::Params;
use crate::plant::Plant;
use crate::scenario::Scenario;

/// A whole run, `docs/MODEL.md` §4 step 4, row-major.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    /// t_k, (N,).
    pub t: Vec<f64>,
    /// True state x_k, (N, 6).
    pub state: Vec<f64>,
    /// Measurement y_k, (N, 6).
    pub measured: Vec<f64>,
    /// [r, ṙ] interleaved like the state, (N, 6).
    pub reference: Vec<f64>,
    /// Applied torque u_k, (N, 3).
    pub control: Vec<f64>,
    /// Sliding variable s_k (NaN without one), (N, 3).
    pub sliding: Vec<f64>,
    /// ṡ estimate (NaN without one), (N, 3).
    pub sliding_rate: Vec<f64>,
    /// μ_N (NaN without one), (N, 3).
    pub mu: Vec<f64>,
    /// Integrator state (NaN without one), (N, 3).
    pub integrator: Vec<f64>,
    /// Controller fault flag per sample, (N,).
    pub fault: Vec<bool>,
    /// Per-channel saturation flags, (N, 3).
    pub saturated: Vec<bool>,
    /// Rotor speeds at each step's start, rad/s, (N, 4); empty for plants
    /// without actuators (also the five fields below).
    pub rotor_speed: Vec<f64>,
    /// Tilts at each step's start, rad, (N, 4).
    pub tilt: Vec<f64>,
    /// Commanded rotor speeds, rad/s, (N, 4).
    pub rotor_speed_cmd: Vec<f64>,
    /// Commanded tilts, rad, (N, 4).
    pub tilt_cmd: Vec<f64>,
    /// Wrench [Fz, Mx, My, Mz] the allocation could not deliver, (N, 4).
    pub undelivered: Vec<f64>,
    /// Allocation status per sample, (N,).
    pub allocation_status: Vec<AllocStatus>,
    /// `docs/MODEL.md` §7 metrics of the run.
    pub metrics: Option<Metrics>,
}

impl Trajectory {
    /// Room for `n` samples, allocated now so that recording never grows.
    pub fn with_capacity(n: usize) -> Self {
        Trajectory {
            t: Vec::with_capacity(n),
            state: Vec::with_capacity(6 * n),
            measured: Vec::with_capacity(6 * n),
            reference: Vec::with_capacity(6 * n),
            control: Vec::with_capacity(3 * n),
            sliding: Vec::with_capacity(3 * n),
            sliding_rate: Vec::with_capacity(3 * n),
            mu: Vec::with_capacity(3 * n),
            integrator: Vec::with_capacity(3 * n),
            fault: Vec::with_capacity(n),
            saturated: Vec::with_capacity(3 * n),
            // Reserved at the first sample that has them.
            rotor_speed: Vec::new(),
            tilt: Vec::new(),
            rotor_speed_cmd: Vec::new(),
            tilt_cmd: Vec::new(),
            undelivered: Vec::new(),
            allocation_status: Vec::new(),
            metrics: None,
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// No samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

impl Sink for Trajectory {
    fn record(&mut self, s: &Sample) {
        self.t.push(s.t);
        self.state.extend_from_slice(s.x.as_slice());
        self.measured.extend_from_slice(s.y.as_slice());
        let r = &s.reference;
        self.reference.extend_from_slice(&[r.r[0], r.rd[0], r.r[1], r.rd[1], r.r[2], r.rd[2]]);
        self.control.extend_from_slice(s.u.as_slice());
        self.sliding.extend_from_slice(s.status.sliding.as_slice());
        self.sliding_rate.extend_from_slice(s.status.sliding_rate.as_slice());
        self.mu.extend_from_slice(s.status.mu.as_slice());
        self.integrator.extend_from_slice(s.status.integrator.as_slice());
        self.fault.push(s.status.fault);
        self.saturated.extend_from_slice(&s.saturated);
        if let Some(a) = &s.actuators {
            if self.allocation_status.capacity() == 0 {
                // Once, at the first actuator sample: room for the whole run.
                let n = self.t.capacity().max(1);
                for v in [
                    &mut self.rotor_speed,
                    &mut self.tilt,
                    &mut self.rotor_speed_cmd,
                    &mut self.tilt_cmd,
                    &mut self.undelivered,
                ] {
                    v.reserve(4 * n);
                }
                self.allocation_status.reserve(n);
            }
            self.rotor_speed.extend_from_slice(&a.rotor_speed);
            self.tilt.extend_from_slice(&a.tilt);
            self.rotor_speed_cmd.extend_from_slice(&a.rotor_speed_cmd);
            self.tilt_cmd.extend_from_slice(&a.tilt_cmd);
            self.undelivered.extend_from_slice(&a.undelivered);
            self.allocation_status.push(a.status);
        }
    }
}

/// Runs `controller` on `plant` through `scenario` and returns every sample
/// and the metrics.
pub fn run<C: Controller, P: Plant>(
    controller: C,
    plant: P,
    scenario: &Scenario,
    params: &Params,
    config: SimConfig,
) -> Result<Trajectory, Error> {
    let mut sim = Simulation::new(controller, plant, *scenario, params, config)?;
    let n = sim.steps();
    let mut sink = (Trajectory::with_capacity(n), MetricsAccumulator::new(scenario, config.dt, n));
    sim.run(&mut sink);
    let (mut traj, metrics) = sink;
    traj.metrics = Some(metrics.finish());
    Ok(traj)
}

/// Only the metrics of a run (no arrays): what tuning evaluates.
pub fn run_metrics<C: Controller, P: Plant>(
    controller: C,
    plant: P,
    scenario: &Scenario,
    params: &Params,
    config: SimConfig,
) -> Result<Metrics, Error> {
    let mut sim = Simulation::new(controller, plant, *scenario, params, config)?;
    let mut acc = MetricsAccumulator::new(scenario, config.dt, sim.steps());
    sim.run(&mut acc);
    Ok(acc.finish())
}
