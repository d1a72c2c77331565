//! The closed-loop step of `docs/MODEL.md` §4, in exactly this order:
//!
//! 1. measurement y_k = x_k + n_k (then any injected sensor fault);
//! 2. reference r_k, ṙ_k, r̈_k = ref(t_k), analytic (a table: its k-th row);
//! 3. u_k = clamp(controller(y_k, r_k, ṙ_k, r̈_k, h), −u_max, u_max);
//! 4. record t_k, x_k, y_k, (r_k, ṙ_k), u_k, s_k;
//! 5. x_{k+1} = RK4(x_k, u_k, t_k, h), ℜ at t_k, t_k + h/2, t_k + h
//!    (a table: its k-th row) handed to the plant.
//!
//! [`Simulation::step`] is [`Simulation::observe`] (steps 1–2), the
//! controller's update, then [`Simulation::act`] (steps 3–5): a caller
//! with its own policy (a learner) calls the two halves itself.
//!
//! t_k = k·h for k = 0 … N−1, N = round(duration/h). Every sample goes to a
//! caller-provided [`Sink`]: nothing is stored or allocated here.
//!
//! After step 5 a plant with actuators (the rigid body) reports that step's
//! allocation; its record goes into the sample, and the channels where the
//! allocation did not deliver the torque are fed back to the
//! controller's anti-windup ([`Controller::set_saturation`], PX4's
//! saturation-status feedback), which acts from the next update.
//!
//! The loop runs in the scalar `T` of its controller and plant ([`Real`]:
//! `f64`, or `f32` as on a single-precision flight computer). The scenario
//! stays `f64` — it is the world, not the flight software — and its
//! reference, noise and disturbance are rounded to `T` where they enter the
//! loop; time t_k = k·h is `f64` in both.

use crate::controller::{finite3, Controller, Status};
use crate::error::{positive, Error};
use crate::params::Params;
use crate::plant::{Actuators, Plant};
use crate::rng::Rng;
use crate::scenario::{Disturbance, RefSample, Scenario, Stages};
use crate::{Real, StateOf, Vec3, Vec3Of};

/// Step, duration and seed of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// Step h, s (default 1 ms, 1 kHz).
    pub dt: f64,
    /// Duration, s (default 10 s).
    pub duration: f64,
    /// Seed of every random source of the run (sensor noise).
    pub seed: u64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig { dt: 1e-3, duration: 10.0, seed: 0 }
    }
}

/// Longest run accepted, in samples (a simulated day at 1 kHz would be 8.6e7).
pub const MAX_STEPS: usize = 100_000_000;

impl SimConfig {
    /// dt finite, > 0 and ≤ `max_dt`; duration finite and > 0; at least one
    /// and at most [`MAX_STEPS`] samples.
    pub fn validate(&self, max_dt: f64) -> Result<(), Error> {
        positive("dt", self.dt)?;
        if self.dt > max_dt {
            return Err(Error::invalid("dt", "<= the plant's RK4 stability limit", self.dt));
        }
        positive("duration", self.duration)?;
        let n = libm::round(self.duration / self.dt);
        if n < 1.0 {
            return Err(Error::invalid("duration", ">= dt/2 (at least one sample)", self.duration));
        }
        if n > MAX_STEPS as f64 {
            return Err(Error::invalid("duration", "<= 1e8 samples of dt", self.duration));
        }
        Ok(())
    }

    /// N = round(duration / dt).
    pub fn steps(&self) -> usize {
        libm::round(self.duration / self.dt) as usize
    }
}

/// One recorded sample, step 4 of the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample<T: Real = f64> {
    /// k.
    pub k: usize,
    /// t_k = k·h, s.
    pub t: f64,
    /// True state x_k.
    pub x: StateOf<T>,
    /// Measurement y_k the controller saw.
    pub y: StateOf<T>,
    /// Reference r_k, ṙ_k, r̈_k.
    pub reference: RefSample<T>,
    /// Applied (clamped) torque u_k, N·m.
    pub u: Vec3Of<T>,
    /// The controller's status after computing u_k.
    pub status: Status<T>,
    /// Per channel: the controller asked for more than the torque limit.
    pub saturated: [bool; 3],
    /// The plant's actuator record of this step (rotor speeds, tilts,
    /// allocation status, undelivered wrench); `None` for the nominal plant.
    pub actuators: Option<Actuators>,
}

/// Steps 1–2 of one loop step: what a controller (or an external policy)
/// sees at t_k.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation<T: Real = f64> {
    /// k.
    pub k: usize,
    /// t_k = k·h, s.
    pub t: f64,
    /// True state x_k.
    pub x: StateOf<T>,
    /// Measurement y_k (noise and any sensor fault applied).
    pub y: StateOf<T>,
    /// Reference r_k, ṙ_k, r̈_k.
    pub reference: RefSample<T>,
}

/// Per channel, whether the actuators fell short of the torque command
/// upward (`.0`) or downward (`.1`): the allocation could not deliver it
/// (undelivered beyond 1e-6 of the wrench).
///
/// The torque clamp of step 3 is deliberately not fed back: on the nominal
/// plant the loop must stay exactly `docs/MODEL.md` §4–§5 (DIPID's anti-windup is
/// its |I| ≤ I_max clamp there), so that an independent implementation of
/// the spec reproduces it to rounding. Real actuators are where integrators
/// wind up, and that is what this reports.
#[inline]
pub fn saturation(actuators: Option<&Actuators>) -> ([bool; 3], [bool; 3]) {
    let (mut upper, mut lower) = ([false; 3], [false; 3]);
    if let Some(a) = actuators {
        let scale = a.wrench.iter().fold(1.0_f64, |m, w| m.max(w.abs()));
        for k in 0..3 {
            let short = a.undelivered[k + 1];
            upper[k] = short > 1e-6 * scale;
            lower[k] = short < -1e-6 * scale;
        }
    }
    (upper, lower)
}

/// ℜ at the stage times t_k, t_k + h/2, t_k + h of each step, in step
/// order: the last stage of step k is carried over as step k + 1's first
/// when t_k + h = t_{k+1} bit for bit (⅔ of steps at 1 ms), one evaluation
/// of three saved.
#[derive(Debug, Clone, Copy)]
pub struct StageCarry {
    /// ℜ at t_k + h from step k, with that time.
    carry: Option<(f64, Vec3)>,
    /// No disturbance at all (ℜ = 0 without asking the scenario each step).
    calm: bool,
}

impl StageCarry {
    /// Before step 0 of a run flying `disturbance`.
    pub fn new(disturbance: &Disturbance) -> Self {
        StageCarry { carry: None, calm: disturbance.is_none() }
    }

    /// No disturbance: every stage is ℜ = 0.
    pub fn is_calm(&self) -> bool {
        self.calm
    }

    /// [`Disturbance::stages`] of step `k` (t = k·h): call once per step, in order.
    #[inline(always)]
    pub fn next(&mut self, d: &Disturbance, k: usize, t: f64, h: f64) -> Stages {
        let stages = match self.carry {
            Some((at, first)) if at == t => d.stages_from(first, k, t, h),
            _ if self.calm => [Vec3::zeros(); 3],
            _ => d.stages(k, t, h),
        };
        // A table's rows are not carried: `stages_from` looks them up.
        if !self.calm {
            self.carry = Some((t + h, stages[2]));
        }
        stages
    }
}

/// Where samples go.
pub trait Sink<T: Real = f64> {
    /// Called once per step, in order.
    fn record(&mut self, sample: &Sample<T>);
}

impl<T: Real, F: FnMut(&Sample<T>)> Sink<T> for F {
    #[inline]
    fn record(&mut self, sample: &Sample<T>) {
        self(sample)
    }
}

impl<T: Real, A: Sink<T>, B: Sink<T>> Sink<T> for (A, B) {
    #[inline]
    fn record(&mut self, sample: &Sample<T>) {
        self.0.record(sample);
        self.1.record(sample);
    }
}

/// A controller flying a plant through a scenario, one step at a time, in
/// the scalar `T` of both; `'a` is the scenario's borrow of any user tables.
pub struct Simulation<'a, C: Controller<T>, P: Plant<T>, T: Real = f64> {
    controller: C,
    plant: P,
    scenario: Scenario<'a>,
    config: SimConfig,
    u_max: Vec3Of<T>,
    noise: Rng,
    steps: usize,
    k: usize,
    /// Steps 1–2 of step k, once observed and until acted on.
    pending: Option<Observation<T>>,
    stages: StageCarry,
    /// ℜ = 0 at every stage, for a scenario without a disturbance: read in
    /// place, not rebuilt each step (see [`Simulation::apply`]).
    calm: Stages<T>,
}

impl<'a, T: Real, C: Controller<T>, P: Plant<T>> Simulation<'a, C, P, T> {
    /// Checks everything once, so the loop itself never fails; a sensor or
    /// rotor fault must start in `[0, duration)`, and a table must hold one
    /// row per step of this run's dt.
    pub fn new(
        controller: C,
        mut plant: P,
        scenario: Scenario<'a>,
        params: &Params,
        config: SimConfig,
    ) -> Result<Self, Error> {
        params.validate()?;
        scenario.validate()?;
        config.validate(plant.max_dt())?;
        scenario.validate_for(&config)?;
        // A fault that starts outside the run would be flown as no fault.
        let in_run = |start: f64| start >= 0.0 && start < config.duration;
        if let Some(f) = scenario.sensor_fault.filter(|f| !in_run(f.start)) {
            return Err(Error::invalid("sensor_fault.start", "in [0, duration)", f.start));
        }
        if let Some(f) = scenario.rotor_fault.filter(|f| !in_run(f.start)) {
            return Err(Error::invalid("rotor_fault.start", "in [0, duration)", f.start));
        }
        plant.reset(&scenario.x0.cast());
        Ok(Simulation {
            controller,
            plant,
            scenario,
            config,
            u_max: params.u_max.cast(),
            noise: Rng::new(config.seed),
            steps: config.steps(),
            k: 0,
            pending: None,
            stages: StageCarry::new(&scenario.disturbance),
            calm: [Vec3Of::zeros(); 3],
        })
    }

    /// N, the number of samples of the run.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Samples produced so far.
    pub fn done(&self) -> usize {
        self.k
    }

    /// The controller.
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// The controller, to drive it from outside between
    /// [`Simulation::observe`] and [`Simulation::act`].
    pub fn controller_mut(&mut self) -> &mut C {
        &mut self.controller
    }

    /// The plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// The plant, to set what it flies from outside between
    /// [`Simulation::observe`] and [`Simulation::act`] (a learner's actuator
    /// commands).
    pub fn plant_mut(&mut self) -> &mut P {
        &mut self.plant
    }

    /// The run's configuration.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The scenario flown.
    pub fn scenario(&self) -> &Scenario<'a> {
        &self.scenario
    }

    /// Steps 1–2 of the loop for t_k: the measurement y_k (noise, then any
    /// sensor fault) and the reference r_k, ṙ_k, r̈_k; `None` once all N
    /// samples are out. Cached until [`Simulation::act`] consumes it, so
    /// calling it twice draws the noise once: an external policy (a
    /// learner, `qtra.gym`) may look as often as it likes.
    #[inline]
    pub fn observe(&mut self) -> Option<&Observation<T>> {
        if self.pending.is_none() {
            self.pending = Some(self.measure()?);
        }
        self.pending.as_ref()
    }

    /// Steps 1–2 for the current k (noise drawn), without caching.
    #[inline]
    fn measure(&mut self) -> Option<Observation<T>> {
        if self.k >= self.steps {
            return None;
        }
        let t = self.k as f64 * self.config.dt;
        // 1. measurement
        let x = self.plant.attitude();
        let mut y = match &self.scenario.noise {
            Some(n) => x + n.draw(&mut self.noise).cast(),
            None => x,
        };
        if let Some(fault) = &self.scenario.sensor_fault {
            fault.apply(t, &mut y);
        }
        // 2. reference
        let reference = self.scenario.reference.sample_at(self.k, t).cast();
        Some(Observation { k: self.k, t, x, y, reference })
    }

    /// Steps 3 (clamp) to 5 for the torque command `raw`, N·m, whoever
    /// computed it: clamps it to ±u_max, records, integrates, and feeds the
    /// plant's saturation back to the controller; observes first if
    /// [`Simulation::observe`] was not called. `None` once all N samples are
    /// out. The sample's `status` is the controller's (what its last
    /// `update` computed).
    #[inline]
    pub fn act(&mut self, raw: &Vec3Of<T>) -> Option<Sample<T>> {
        self.observe()?;
        let o = self.pending.take()?;
        Some(self.apply(o, raw))
    }

    /// Steps 3–5 for observation `o` of the current k.
    #[inline]
    fn apply(&mut self, o: Observation<T>, raw: &Vec3Of<T>) -> Sample<T> {
        let Observation { k, t, x, y, reference } = o;
        let h = self.config.dt;
        // A controller never returns a non-finite torque (it holds its last
        // output instead); zero is the safe value should one ever slip through
        // (or an external policy send one).
        let raw = if finite3(raw) { *raw } else { Vec3Of::zeros() };
        let u = raw.zip_map(&self.u_max, |v, m| v.clamp(-m, m));
        let saturated = [raw[0] != u[0], raw[1] != u[1], raw[2] != u[2]];
        let status = self.controller.status();
        // 5. integrate
        // Without a disturbance the plant reads zeros stored at start-up:
        // zeros built each step and copied on in 16-byte pieces across their
        // 8-byte stores stalled store forwarding (perf: 7 % of a step).
        let stages;
        let disturbance = if self.stages.is_calm() {
            &self.calm
        } else {
            stages = self.stages.next(&self.scenario.disturbance, k, t, h).map(|d| d.cast());
            &stages
        };
        self.plant.step(t, &u, h, disturbance);
        let actuators = self.plant.actuators();
        let (upper, lower) = saturation(actuators.as_ref());
        self.controller.set_saturation(upper, lower);
        self.k += 1;
        // 4. record (the caller's sink), built in place: a sample is half a
        // kilobyte, and moving it cost a tenth of a step.
        Sample { k, t, x, y, reference, u, status, saturated, actuators }
    }

    /// One loop step: [`Simulation::observe`], the controller's update,
    /// [`Simulation::act`]; `None` once all N samples are out.
    #[inline]
    pub fn step(&mut self) -> Option<Sample<T>> {
        // A pending observation (observe() called from outside) is this
        // step's; otherwise measure without the cache's round trip.
        let o = match self.pending.take() {
            Some(o) => o,
            None => self.measure()?,
        };
        let raw = self.controller.update(&o.y, &o.reference, T::of(self.config.dt));
        Some(self.apply(o, &raw))
    }

    /// Runs the remaining steps into `sink`.
    pub fn run<S: Sink<T>>(&mut self, sink: &mut S) {
        // Recorded where it lies, not moved out of the Option.
        while let Some(sample) = &self.step() {
            sink.record(sample);
        }
    }
}
