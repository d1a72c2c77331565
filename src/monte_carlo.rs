//! The Monte-Carlo robustness study of issue 9 (`docs/monte_carlo.md`),
//! shared by the example (`cargo run --release --example monte_carlo`), the
//! tests (`tests/reliability_monte_carlo.rs`, `tests/monte_carlo_docs.rs`)
//! and, through the same sampler, `qtra montecarlo --study` in Python.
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

use qtra_core::closed_loop::SimConfig;
use qtra_core::controller::{AnyGains, ControllerKind};
use qtra_core::params::Params;
use qtra_core::plant::{AnyPlant, PlantKind};
use qtra_core::scenario::{Psi, Scenario, ScenarioKind, SensorNoise};
use qtra_sim::sampler::{Dist, Draw, ScenarioSampler, Target};
use qtra_sim::{run_batch, run_nominal_batch, BatchError, RunSpec};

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

/// The study's worlds as a scenario sampler (`qtra_sim::sampler`): the
/// template is Case 1's step with Case 2's noise and Case 3's Ψ, and run
/// `seed` draws, in this order from its own stream (so that the draws do not
/// depend on the noise stream), the inertia scale, the three a and the three
/// b factors, the ω factor and t_b. `qtra.ScenarioSampler` builds the same
/// sampler from Python (`qtra montecarlo --study`).
pub fn sampler() -> ScenarioSampler {
    let mut template = Scenario::new(ScenarioKind::Step);
    template.noise = Some(SensorNoise::CASE2);
    template.disturbance = Psi::CASE3.into();
    let draw =
        |target: Target, lo: f64, hi: f64, relative: bool| Draw { target, dist: Dist::Uniform { lo, hi }, relative };
    let psi = |f: &str| Target::Disturbance(0, f.into());
    let draws = vec![
        draw(Target::InertiaScale, 0.8, 1.2, false),
        draw(psi("a"), 0.5, 1.5, true),
        draw(psi("b"), 0.5, 1.5, true),
        draw(psi("omega"), 0.5, 2.0, true),
        draw(psi("t_b"), 4.0, 7.0, false),
    ];
    ScenarioSampler::new(template, draws).expect("the study's draws fit its template")
}

/// The scenario of run `seed`.
pub fn scenario(seed: u64) -> Scenario<'static> {
    sampler().sample(seed).expect("the study's ranges give valid scenarios")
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
            GainChoice::Shipped => qtra_tune::shipped_gains(controller),
            GainChoice::CoreDefault => AnyGains::default_for(controller),
        }
    }
}

/// The configuration of run `seed`.
fn spec(sampler: &ScenarioSampler, seed: u64) -> RunSpec<'static> {
    let scenario = sampler.sample(seed).expect("the study's ranges give valid scenarios");
    RunSpec { scenario, config: SimConfig { dt: 1e-3, duration: DURATION, seed } }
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
    let sampler = sampler();
    let spec = |i: usize| spec(&sampler, i as u64);
    let gains = gains.of(controller);
    let summaries = match plant {
        // The batch engine's lanes (the scalar loop's bits, run for run).
        PlantKind::Nominal => run_nominal_batch(&gains, &params.inertia, &params, runs as usize, spec, AFTER, threads)?,
        PlantKind::RigidBody => run_batch(
            || gains.build(&params.inertia),
            &params,
            runs as usize,
            spec,
            |p, s| AnyPlant::new(plant, p, s),
            AFTER,
            threads,
        )?,
    };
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

/// The Markdown table of `cells` (one gain set), as `docs/monte_carlo.md`
/// shows it.
pub fn doc_table(cells: &[Cell]) -> String {
    let mut out = String::from(
        "| plant | controller | success (|e| < 0.5° for t ≥ 3 s) | worst-channel error after 3 s: median / p95 / max (°) | mean IAE (sum of channels) |\n|---|---|---|---|---|\n",
    );
    for c in cells {
        out.push_str(&format!(
            "| {} | {} | {}/{} ({:.1} %) | {:.3} / {:.3} / {:.3} | {:.4} |\n",
            c.plant.name(),
            c.controller.name(),
            c.successes,
            c.runs,
            100.0 * c.successes as f64 / c.runs as f64,
            c.error_deg[0],
            c.error_deg[1],
            c.error_deg[2],
            c.mean_iae
        ));
    }
    out
}

/// A success share as the README writes it: one decimal, none when whole.
fn percent(successes: usize, runs: usize) -> String {
    let p = format!("{:.1}", 100.0 * successes as f64 / runs as f64);
    format!("{} %", p.strip_suffix(".0").unwrap_or(&p))
}

/// The README's summary of `cells` (one gain set): per controller, both plants.
pub fn readme_table(cells: &[Cell]) -> String {
    let mut out = String::from(
        "| controller | nominal: success | nominal: worst error after 3 s, median / p95 (°) | rigid body: success | rigid body: median / p95 (°) |\n|---|---|---|---|---|\n",
    );
    for c in ControllerKind::ALL {
        let cell = |p: PlantKind| cells.iter().find(|x| x.plant == p && x.controller == c);
        let (Some(n), Some(r)) = (cell(PlantKind::Nominal), cell(PlantKind::RigidBody)) else { continue };
        out.push_str(&format!(
            "| {} | {} | {:.3} / {:.3} | {} | {:.3} / {:.3} |\n",
            c.name(),
            percent(n.successes, n.runs),
            n.error_deg[0],
            n.error_deg[1],
            percent(r.successes, r.runs),
            r.error_deg[0],
            r.error_deg[1]
        ));
    }
    out
}

/// The marker pair around a generated table (`name`: `monte-carlo-shipped`…).
pub fn markers(name: &str) -> (String, String) {
    (format!("<!-- qtra:{name} -->"), format!("<!-- /qtra:{name} -->"))
}

/// `text` with the text between `name`'s markers replaced by `table`; an
/// error names a missing marker.
pub fn replace_between(text: &str, name: &str, table: &str) -> Result<String, String> {
    let (open, close) = markers(name);
    let start = text.find(&open).ok_or_else(|| format!("no {open}"))? + open.len();
    let end = text[start..].find(&close).ok_or_else(|| format!("no {close}"))? + start;
    let mut out = text.to_string();
    out.replace_range(start..end, &format!("\n{table}"));
    Ok(out)
}

/// Runs per cell of the published study.
pub const PUBLISHED_RUNS: u64 = 1000;
/// Runs per cell of the small table that both Rust and Python regenerate in CI.
pub const CI_RUNS: u64 = 10;

/// `docs/monte_carlo.md` and `README.md` with every generated table of the
/// study fresh: the full study (`runs` per cell, both gain sets) and the
/// CI-size table (shipped gains, [`CI_RUNS`]).
pub fn update_docs(doc: &str, readme: &str, runs: u64) -> Result<(String, String), String> {
    let err = |e: BatchError| e.to_string();
    let shipped = summarise(&study(runs, GainChoice::Shipped).map_err(err)?);
    let default = summarise(&study(runs, GainChoice::CoreDefault).map_err(err)?);
    let small = summarise(&study(CI_RUNS, GainChoice::Shipped).map_err(err)?);
    let doc = replace_between(doc, "monte-carlo-shipped", &doc_table(&shipped))?;
    let doc = replace_between(&doc, "monte-carlo-default", &doc_table(&default))?;
    let doc = replace_between(&doc, "monte-carlo-ci", &doc_table(&small))?;
    let readme = replace_between(readme, "monte-carlo", &readme_table(&shipped))?;
    Ok((doc, readme))
}
