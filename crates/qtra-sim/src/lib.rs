//! # qtra-sim
//!
//! The std side of qtra's closed loop, shared by the Python binding
//! (`qtra.simulate_many`), the Monte-Carlo study (`examples/monte_carlo`),
//! and the benches (`benches/batch.rs`): one definition of running many
//! closed loops.
//!
//! - [`run_batch`]: M runs of one controller, each with its own scenario
//!   (inertia scale, disturbance, noise…) and configuration (seed), in
//!   parallel on a rayon pool of its own, every run streaming into the
//!   core's [`MetricsAccumulator`] and a [`MaxErrorAfter`] sink, no arrays
//!   recorded; results in run order, identical for any number of threads.
//! - [`MaxErrorAfter`]: max |angle − r| per channel over t ≥ `after`.
//! - [`lanes`]: the batch engine on SIMD lanes (four runs at a time);
//!   [`driven`]: nominal loops driven from outside on the same lanes, the
//!   engine of the vector env; [`crew`]: the vector env's helper threads.
//! - [`sampler`]: scenarios drawn per run ([`ScenarioSampler`]), what the
//!   Monte-Carlo study flies.
//! - [`owned`]: a scenario that owns its user tables ([`OwnedScenario`]).
//! - [`spline`]: user samples onto the loop's grid.
//!
//! ```
//! use qtra_core::controller::{AnyGains, ControllerKind};
//! use qtra_core::plant::{AnyPlant, PlantKind};
//! use qtra_core::prelude::*;
//! use qtra_sim::{run_batch, RunSpec};
//!
//! let params = Params::default();
//! let gains = AnyGains::default_for(ControllerKind::SmcSat);
//! let spec = |i: usize| RunSpec {
//!     scenario: Scenario { plant_inertia_scale: 0.9 + 0.05 * i as f64, ..Scenario::new(ScenarioKind::Noise) },
//!     config: SimConfig { duration: 1.0, seed: i as u64, ..SimConfig::default() },
//! };
//! let plant = |p: &Params, s: &Scenario| AnyPlant::new(PlantKind::Nominal, p, s);
//! let controller = || gains.build(&params.inertia);
//! let one = run_batch(controller, &params, 4, spec, plant, 0.5, Some(1))?;
//! let two = run_batch(controller, &params, 4, spec, plant, 0.5, Some(2))?;
//! for (a, b) in one.iter().zip(&two) {
//!     assert_eq!(a.max_error_after.map(f64::to_bits), b.max_error_after.map(f64::to_bits));
//!     assert!(a.max_error_after.iter().all(|e| *e < 0.01));
//! }
//! # Ok::<(), qtra_sim::BatchError>(())
//! ```
#![warn(missing_docs)]

pub mod crew;
pub mod driven;
pub mod lanes;
pub mod owned;
pub mod sampler;
pub mod spline;

pub use driven::DrivenLanes;
pub use lanes::{run_nominal_batch, run_nominal_batch_with, Engine, Isa};
pub use owned::OwnedScenario;
pub use sampler::{Dist, Draw, ScenarioSampler, Target};

use qtra_core::closed_loop::{Sample, SimConfig, Simulation, Sink};
use qtra_core::controller::Controller;
use qtra_core::lanes::Lanes;
use qtra_core::metrics::{Metrics, MetricsAccumulator};
use qtra_core::model::angles;
use qtra_core::params::Params;
use qtra_core::plant::Plant;
use qtra_core::scenario::Scenario;
use rayon::prelude::*;

/// max |x_angle − r| per channel over t ≥ `after` (true state): the input of
/// a success criterion such as "within 0.5° after 3 s".
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MaxErrorAfter {
    after: f64,
    h: f64,
    max: [f64; 3],
}

impl MaxErrorAfter {
    /// The window t ≥ `after` of a run with step `h`. A sample counts when
    /// t ≥ after − h/2, so that the grid's rounding (t = k·h) never drops
    /// the sample at `after` itself.
    pub fn new(after: f64, h: f64) -> Self {
        MaxErrorAfter { after, h, max: [0.0; 3] }
    }

    /// The maxima so far, rad (NaN once a channel saw a NaN).
    pub fn max(&self) -> [f64; 3] {
        self.max
    }
}

impl Sink for MaxErrorAfter {
    #[inline]
    fn record(&mut self, s: &Sample) {
        self.push(s.t, &angles(&s.x), &s.reference.r);
    }
}

impl MaxErrorAfter {
    /// The sample at t with true angles `ang` and reference `r`.
    #[inline]
    pub fn push(&mut self, t: f64, ang: &qtra_core::Vec3, r: &qtra_core::Vec3) {
        if t >= self.after - 0.5 * self.h {
            let e = ang - r;
            for (m, v) in self.max.iter_mut().zip(e.iter()) {
                // NaN-propagating max: a diverged run must not look settled.
                *m = if v.is_nan() || m.is_nan() { f64::NAN } else { m.max(v.abs()) };
            }
        }
    }
}

/// [`MaxErrorAfter`] of `L` runs on the same grid, on lanes (the batch
/// engine's); each lane the bits of its run's own.
#[derive(Debug, Clone, Copy)]
pub struct MaxErrorLanes<const L: usize> {
    after: f64,
    h: f64,
    max: qtra_core::lanes::V3<L>,
}

impl<const L: usize> MaxErrorLanes<L> {
    /// [`MaxErrorAfter::new`] in every lane.
    pub fn new(after: f64, h: f64) -> Self {
        MaxErrorLanes { after, h, max: [Lanes::splat(0.0); 3] }
    }

    /// [`MaxErrorAfter::push`] in every lane.
    #[inline(always)]
    pub fn push(&mut self, t: f64, ang: &qtra_core::lanes::V3<L>, r: &qtra_core::lanes::V3<L>) {
        if t >= self.after - 0.5 * self.h {
            for c in 0..3 {
                // MaxErrorAfter's NaN-propagating max; |v| ≥ +0 and m ≥ +0,
                // so `>` picks what f64::max picks.
                let (v, m) = ((ang[c] - r[c]).abs(), self.max[c]);
                let nan = v.is_nan() | m.is_nan();
                self.max[c] = nan.select(Lanes::splat(f64::NAN), v.gt(m).select(v, m));
            }
        }
    }

    /// Each lane's maxima so far, rad.
    pub fn max(&self) -> [[f64; 3]; L] {
        core::array::from_fn(|l| qtra_core::lanes::lane3(&self.max, l))
    }
}

/// One run of a batch; `'a` is its scenario's borrow of any user tables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSpec<'a> {
    /// Its case: reference, inertia scaling, disturbance, noise, faults.
    pub scenario: Scenario<'a>,
    /// Step, duration and noise seed.
    pub config: SimConfig,
}

/// What one run of a batch leaves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSummary {
    /// The run's metrics (`docs/MODEL.md` §7).
    pub metrics: Metrics,
    /// [`MaxErrorAfter`] of the run, rad.
    pub max_error_after: [f64; 3],
}

/// Why a batch did not run.
#[derive(Debug, Clone, PartialEq)]
pub enum BatchError {
    /// A run's input was refused (gains, scenario, configuration, plant).
    Input(qtra_core::Error),
    /// The thread pool could not be started.
    ThreadPool(String),
}

impl From<qtra_core::Error> for BatchError {
    fn from(e: qtra_core::Error) -> Self {
        BatchError::Input(e)
    }
}

impl std::fmt::Display for BatchError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BatchError::Input(e) => write!(f, "{e}"),
            BatchError::ThreadPool(m) => write!(f, "thread pool: {m}"),
        }
    }
}

impl std::error::Error for BatchError {}

/// The number of threads `threads` asks for (`None`: every core).
pub fn pool_size(threads: Option<usize>) -> usize {
    threads.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1))
}

/// One closed-loop run of `controller` on `plant` as `spec` says, streamed
/// into the metrics and a [`MaxErrorAfter`] from `after`, which must lie in
/// `[0, duration)`: an empty window would score the run a perfect 0.
pub fn run_one<C: Controller, P: Plant>(
    controller: C,
    plant: P,
    params: &Params,
    spec: &RunSpec,
    after: f64,
) -> Result<RunSummary, qtra_core::Error> {
    if !(after >= 0.0 && after < spec.config.duration) {
        return Err(qtra_core::Error::invalid("after", "in [0, duration)", after));
    }
    let mut sim = Simulation::new(controller, plant, spec.scenario, params, spec.config)?;
    let mut sink = (
        MetricsAccumulator::new(&spec.scenario, spec.config.dt, sim.steps()),
        MaxErrorAfter::new(after, spec.config.dt),
    );
    sim.run(&mut sink);
    Ok(RunSummary { metrics: sink.0.finish(), max_error_after: sink.1.max() })
}

/// `runs` closed loops of the aircraft `params`, run `i` as `spec(i)` says,
/// each with a fresh `controller()` (e.g. `|| gains.build(&model)`: the
/// controller's model may differ from the aircraft) on the plant
/// `plant(params, scenario)` builds, on `threads` threads (`None`: every
/// core); results in run order.
///
/// Runs are independent and seeded, so the results are the same bits for
/// any `threads`. Each call builds its own rayon pool and drops it on
/// return instead of using rayon's global pool: a global pool started
/// before `os.fork()` would exist in the child only as a stale handle whose
/// worker threads were not copied, and its first job would hang.
pub fn run_batch<'a, C, K, P, S, F>(
    controller: K,
    params: &Params,
    runs: usize,
    spec: S,
    plant: F,
    after: f64,
    threads: Option<usize>,
) -> Result<Vec<RunSummary>, BatchError>
where
    C: Controller,
    K: Fn() -> Result<C, qtra_core::Error> + Sync,
    P: Plant,
    S: Fn(usize) -> RunSpec<'a> + Sync,
    F: Fn(&Params, &Scenario<'a>) -> Result<P, qtra_core::Error> + Sync,
{
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(pool_size(threads))
        .build()
        .map_err(|e| BatchError::ThreadPool(e.to_string()))?;
    let one = |i: usize| {
        let s = spec(i);
        run_one(controller()?, plant(params, &s.scenario)?, params, &s, after)
    };
    Ok(pool.install(|| (0..runs).into_par_iter().map(one).collect::<Result<Vec<_>, _>>())?)
}
