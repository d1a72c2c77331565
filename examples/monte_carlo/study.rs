//! The Monte-Carlo robustness study of issue 9, shared by the example
//! (`cargo run --release --example monte_carlo`, the full 1 000 runs) and the
//! CI test (`tests/reliability_monte_carlo.rs`, 20 runs).
//!
//! Run `i` of a study flies the step to (3°, 1°, 2°) of Case 1 through the
//! world of Cases 2 and 3 with everything drawn from seed `i`:
//!
//! - the plant's inertia diagonal scaled by U[0.8, 1.2] (the controller keeps
//!   the nominal tensor: a ±20 % model error);
//! - Case 2's clipped Gaussian sensor noise with noise seed `i`;
//! - Case 3's disturbance Ψ(t) = a·sin(ωt) + b·1(t ≥ t_b) with a and b each
//!   scaled per channel by U[0.5, 1.5], ω = π·U[0.5, 2] rad/s and
//!   t_b = U[4, 7] s.
//!
//! The controllers fly one [`GainChoice`]: the shipped (tuned) gains that
//! `qtra.simulate(gains=None)` uses, or the core's hand-picked defaults.
//!
//! Success: every channel's true attitude within 0.5° of the reference for
//! all t ≥ 3 s (the worst |e| over that window is the run's error figure).
//! Runs are independent and seeded, so the result is the same for any
//! number of threads.

use qtra::core::closed_loop::SimConfig;
use qtra::core::controller::{AnyGains, ControllerKind};
use qtra::core::params::Params;
use qtra::core::plant::{AnyPlant, PlantKind};
use qtra::core::rng::Rng;
use qtra::core::scenario::{Disturbance, Scenario, ScenarioKind, SensorNoise};
use qtra::core::Vec3;
use qtra::sim::{run_batch, BatchError, RunSpec};

/// Start of the success window, s.
pub const AFTER: f64 = 3.0;
/// The success bound, rad (0.5°).
pub const BOUND: f64 = 0.5 * core::f64::consts::PI / 180.0;
/// Length of each run, s (past every disturbance step).
pub const DURATION: f64 = 10.0;

/// One run's draw and outcome.
#[derive(Debug, Clone, Copy)]
pub struct Run {
    /// Controller.
    pub controller: ControllerKind,
    /// Plant.
    pub plant: PlantKind,
    /// Run index = seed.
    pub seed: u64,
    /// Plant inertia diagonal scale.
    pub inertia_scale: f64,
    /// max |angle − r| over t ≥ 3 s, per channel, rad (NaN if it diverged).
    pub max_error: [f64; 3],
    /// IAE over the whole run, per channel (`docs/MODEL.md` §7).
    pub iae: [f64; 3],
}

impl Run {
    /// All three channels within 0.5° after 3 s.
    pub fn success(&self) -> bool {
        self.max_error.iter().all(|e| *e < BOUND)
    }

    /// The worst channel's error, rad.
    pub fn worst(&self) -> f64 {
        self.max_error.iter().fold(0.0, |m: f64, e| if e.is_nan() || m.is_nan() { f64::NAN } else { m.max(*e) })
    }
}

/// The scenario of run `seed`.
pub fn scenario(seed: u64) -> Scenario {
    // Its own stream, so that the draws do not depend on the noise stream.
    let mut rng = Rng::stream(seed, 0x4d43);
    let mut s = Scenario::new(ScenarioKind::Step);
    s.noise = Some(SensorNoise::CASE2);
    s.plant_inertia_scale = rng.range(0.8, 1.2);
    let d = Disturbance::CASE3;
    let a = Vec3::new(rng.range(0.5, 1.5), rng.range(0.5, 1.5), rng.range(0.5, 1.5));
    let b = Vec3::new(rng.range(0.5, 1.5), rng.range(0.5, 1.5), rng.range(0.5, 1.5));
    s.disturbance = Some(Disturbance {
        a: d.a.component_mul(&a),
        omega: d.omega * rng.range(0.5, 2.0),
        b: d.b.component_mul(&b),
        t_b: rng.range(4.0, 7.0),
    });
    s
}

/// Which parameters the controllers fly.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GainChoice {
    /// `qtra::tune::shipped_gains`: the M-CBDCS-tuned set of `qtra-shipped`,
    /// what `qtra.simulate(gains=None)` flies.
    Shipped,
    /// `AnyGains::default_for`: the core's hand-picked defaults.
    CoreDefault,
}

impl GainChoice {
    /// `"shipped"` or `"default"`.
    pub fn name(self) -> &'static str {
        match self {
            GainChoice::Shipped => "shipped",
            GainChoice::CoreDefault => "default",
        }
    }

    /// By [`name`](Self::name).
    pub fn from_name(name: &str) -> Option<Self> {
        [GainChoice::Shipped, GainChoice::CoreDefault].into_iter().find(|g| g.name() == name)
    }

    fn of(self, controller: ControllerKind) -> AnyGains {
        match self {
            GainChoice::Shipped => qtra::tune::shipped_gains(controller),
            GainChoice::CoreDefault => AnyGains::default_for(controller),
        }
    }
}

/// The configuration of run `seed`.
fn spec(seed: u64) -> RunSpec {
    RunSpec { scenario: scenario(seed), config: SimConfig { dt: 1e-3, duration: DURATION, seed } }
}

/// `runs` runs (seeds 0..runs) of `controller` with `gains` on `plant`,
/// through the batch engine on `threads` threads (`None`: every core).
pub fn runs_of(
    controller: ControllerKind,
    gains: GainChoice,
    plant: PlantKind,
    runs: u64,
    threads: Option<usize>,
) -> Result<Vec<Run>, BatchError> {
    let params = Params::default();
    let spec = |i: usize| spec(i as u64);
    let gains = gains.of(controller);
    let summaries = run_batch(
        || gains.build(&params.inertia),
        &params,
        runs as usize,
        spec,
        |p, s| AnyPlant::new(plant, p, s),
        AFTER,
        threads,
    )?;
    Ok(summaries
        .into_iter()
        .enumerate()
        .map(|(i, r)| Run {
            controller,
            plant,
            seed: i as u64,
            inertia_scale: spec(i).scenario.plant_inertia_scale,
            max_error: r.max_error_after,
            iae: r.metrics.get("iae").unwrap_or([f64::NAN; 3]),
        })
        .collect())
}

/// `runs` runs of every controller on every plant; ordered by plant,
/// controller, seed.
pub fn study(runs: u64, gains: GainChoice) -> Result<Vec<Run>, BatchError> {
    let mut all = Vec::new();
    for p in PlantKind::ALL {
        for c in ControllerKind::ALL {
            all.extend(runs_of(c, gains, p, runs, None)?);
        }
    }
    Ok(all)
}

/// The q-quantile (0..1) of finite-or-not values, NaN sorted last (as +inf).
pub fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap_or_else(|| a.is_nan().cmp(&b.is_nan())));
    if v.is_empty() {
        return f64::NAN;
    }
    let k = ((v.len() - 1) as f64 * q).round() as usize;
    v[k]
}

/// Summary of one (plant, controller) cell.
#[derive(Debug, Clone, Copy)]
pub struct Cell {
    /// Plant.
    pub plant: PlantKind,
    /// Controller.
    pub controller: ControllerKind,
    /// Runs.
    pub runs: usize,
    /// Runs that succeeded.
    pub successes: usize,
    /// Median, 95th percentile and maximum of the worst-channel error after 3 s, degrees.
    pub error_deg: [f64; 3],
    /// Mean IAE summed over the channels.
    pub mean_iae: f64,
}

/// One [`Cell`] per (plant, controller), in study order.
pub fn summarise(runs: &[Run]) -> Vec<Cell> {
    let mut cells = Vec::new();
    for p in PlantKind::ALL {
        for c in ControllerKind::ALL {
            let mine: Vec<&Run> = runs.iter().filter(|r| r.plant == p && r.controller == c).collect();
            if mine.is_empty() {
                continue;
            }
            let mut worst: Vec<f64> = mine.iter().map(|r| r.worst().to_degrees()).collect();
            let error_deg = [quantile(&mut worst, 0.5), quantile(&mut worst, 0.95), quantile(&mut worst, 1.0)];
            let mean_iae = mine.iter().map(|r| r.iae.iter().sum::<f64>()).sum::<f64>() / mine.len() as f64;
            cells.push(Cell {
                plant: p,
                controller: c,
                runs: mine.len(),
                successes: mine.iter().filter(|r| r.success()).count(),
                error_deg,
                mean_iae,
            });
        }
    }
    cells
}
