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
        Self::with_buffers(n, Vec::with_capacity)
    }

    /// [`Trajectory::with_capacity`] with the f64 columns from `buffer(len)`
    /// (emptied here, then given room for `len` values): a caller that
    /// recycles the buffers of earlier runs records into memory already
    /// mapped instead of faulting fresh pages in on every run.
    pub fn with_buffers(n: usize, mut buffer: impl FnMut(usize) -> Vec<f64>) -> Self {
        let mut column = |len: usize| {
            let mut v = buffer(len);
            v.clear();
            v.reserve(len);
            v
        };
        Trajectory {
            t: column(n),
            state: column(6 * n),
            measured: column(6 * n),
            reference: column(6 * n),
            control: column(3 * n),
            sliding: column(3 * n),
            sliding_rate: column(3 * n),
            mu: column(3 * n),
            integrator: column(3 * n),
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
    run_into(controller, plant, scenario, params, config, Trajectory::with_capacity)
}

/// [`run`], recording into `empty(n)` for the run's n samples (e.g.
/// [`Trajectory::with_buffers`] over recycled buffers).
pub fn run_into<C: Controller, P: Plant>(
    controller: C,
    plant: P,
    scenario: &Scenario,
    params: &Params,
    config: SimConfig,
    empty: impl FnOnce(usize) -> Trajectory,
) -> Result<Trajectory, Error> {
    let mut sim = Simulation::new(controller, plant, *scenario, params, config)?;
    let n = sim.steps();
    let mut sink = (empty(n), MetricsAccumulator::new(scenario, config.dt, n));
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::{Annsmc, AnnsmcGains, Law};
    use crate::plant::NominalPlant;
    use crate::scenario::ScenarioKind;
    use std::vec;

    #[test]
    fn a_run_into_recycled_buffers_records_what_a_fresh_run_does_in_them() {
        let (params, config) = (Params::default(), SimConfig { duration: 0.5, ..SimConfig::default() });
        let scenario = Scenario::new(ScenarioKind::Noise);
        let law = || Annsmc::new(AnnsmcGains::<4>::default(), &params.inertia).unwrap();
        let plant = || NominalPlant::new(&params, &scenario).unwrap();
        let fresh = run(law(), plant(), &scenario, &params, config).unwrap();
        // Leftovers of an earlier run, all larger than needed.
        let mut old: Vec<Vec<f64>> = (0..9).map(|i| vec![f64::NAN; 1000 + i * 10_000]).collect();
        let ptrs: Vec<*const f64> = old.iter().map(|v| v.as_ptr()).collect();
        let recycled =
            run_into(law(), plant(), &scenario, &params, config, |n| Trajectory::with_buffers(n, |_| old.remove(0)))
                .unwrap();
        // Debug prints each f64 exactly (shortest round trip) and NaN as NaN,
        // which `==` would call unequal (the metrics hold some).
        assert_eq!(std::format!("{recycled:?}"), std::format!("{fresh:?}"));
        let cols = [&recycled.t, &recycled.state, &recycled.measured, &recycled.reference, &recycled.control];
        for (col, ptr) in cols.iter().zip(&ptrs) {
            assert_eq!(col.as_ptr(), *ptr);
        }
    }
}
