//! `tune`: M-CBDCS on a controller's gains (`qtra_tune::tuning`, `docs/MODEL.md`
//! §8), GIL released, on a per-call rayon pool (fork-safe).
//!
//! `fitness="closed_loop"`: the closed-loop cost of `qtra_tune::tuning`
//! (ITAE plus chattering and saturation penalties over the scenarios), for
//! any controller. `fitness="eq28"`: the supervised fitness of eq (28) on
//! ANNSMC's networks (`qtra_tune::supervised`), annsmc only.
//!
//! `controller` is a name or a `TuningProblem` (`crate::problem`): the
//! closed-loop run minimises that problem's own cost, and a name gets the
//! cost `TuningProblem(controller, scenarios)` would build — one definition.

use numpy::PyArray;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyString};

use qtra_core::controller::AnyGains;
use qtra_core::params::Params;
use qtra_core::plant::PlantKind;
use qtra_core::scenario::ScenarioKind;
use qtra_tune::{Budget, McbdcsSettings, Method, Observer, OptResult, ProgressLine};

use crate::args;
use crate::error::{guard, Error};
use crate::optim::count;
use crate::problem::TuningProblem;
use crate::sim::{controller_kind, gains_dict, scenario_names, shipped};

/// `scenarios`: a non-empty sequence of scenario names (a bare str is refused).
pub(crate) fn scenarios(obj: &Bound<'_, PyAny>) -> Result<Vec<ScenarioKind>, Error> {
    let list = scenario_names().join(", ");
    let bad = || Error::Arg(format!("scenarios must be a sequence of names from: {list}; got {}", args::show(obj)));
    if obj.is_instance_of::<PyString>() {
        return Err(Error::Arg(format!(
            "scenarios must be a sequence of names, e.g. ({},), got the str {}",
            args::repr(obj),
            args::repr(obj)
        )));
    }
    let mut out = Vec::new();
    for item in obj.try_iter().map_err(|_| bad())? {
        let item = item.map_err(|_| bad())?;
        let name = args::choice("scenario", &item, &scenario_names())?;
        out.push(ScenarioKind::from_name(name).expect("from ScenarioKind::ALL"));
    }
    if out.is_empty() {
        return Err(Error::Arg("scenarios must name at least one scenario, got an empty sequence".into()));
    }
    Ok(out)
}

/// Tunes a controller; the arguments are those of `qtra.tune` (`docs/API.md`).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn tune<'py>(
    py: Python<'py>,
    controller: &Bound<'py, PyAny>,
    scenarios: &Bound<'py, PyAny>,
    particles: &Bound<'py, PyAny>,
    communities: &Bound<'py, PyAny>,
    iterations: &Bound<'py, PyAny>,
    seed: &Bound<'py, PyAny>,
    threads: &Bound<'py, PyAny>,
    fitness: &Bound<'py, PyAny>,
    progress: &Bound<'py, PyAny>,
) -> Result<TuneResult, Error> {
    guard(|| {
        // A TuningProblem brings its own controller, scenarios and plant; a
        // name flies the nominal plant on `scenarios` (default: step).
        let problem = controller.cast::<TuningProblem>().ok().map(|p| p.get());
        let (kind, scenarios) = match problem {
            Some(p) => {
                if !scenarios.is_none() {
                    return Err(Error::Arg(format!(
                        "scenarios must be None when controller is a TuningProblem (it flies its own, {:?}), got {}",
                        p.scenario_names(),
                        args::show(scenarios)
                    )));
                }
                (p.kind, p.scenario_kinds.clone())
            }
            None => {
                if !controller.is_instance_of::<PyString>() {
                    return Err(Error::Arg(format!(
                        "controller must be a name, one of: {}, or a qtra.TuningProblem; got {}",
                        crate::sim::controller_names().join(", "),
                        args::show(controller)
                    )));
                }
                let kind = controller_kind(controller)?;
                let scenarios =
                    if scenarios.is_none() { vec![ScenarioKind::Step] } else { self::scenarios(scenarios)? };
                (kind, scenarios)
            }
        };
        let particles = count("particles", particles, 100_000)? as usize;
        let communities = count("communities", communities, 100_000)? as usize;
        if communities > particles {
            return Err(Error::Arg(format!("communities must be <= particles ({particles}), got {communities}")));
        }
        let iterations = count("iterations", iterations, 1_000_000)? as usize;
        let seed = args::seed("seed", seed)?;
        let threads = Some(args::pool_size(args::threads(threads)?));
        let fitness = args::choice("fitness", fitness, &["closed_loop", "eq28"])?;
        if !progress.is_instance_of::<PyBool>() {
            return Err(Error::Arg(format!("progress must be True or False, got {}", args::show(progress))));
        }
        let progress = progress.is_truthy().unwrap_or(false);
        let settings = McbdcsSettings { particles, communities, ..McbdcsSettings::default() };
        settings.validate()?;
        let method = Method::Mcbdcs(settings);
        // `iterations` swarm iterations' worth of evaluations (the initial
        // population is iteration 0): M-CBDCS's local-search iterations are
        // CMA-ES generations of their own size, so the budget is counted in
        // evaluations, the same number as when every iteration moved the swarm.
        let budget = Budget::evaluations(particles.saturating_mul(iterations));
        let observers = || -> Vec<Box<dyn Observer>> {
            if progress {
                vec![Box::new(ProgressLine::new(format!("tune {}", kind.name())))]
            } else {
                Vec::new()
            }
        };
        let (gains, best, default, run) = match fitness {
            "closed_loop" => {
                // The problem's own cost, or the one `TuningProblem(controller, scenarios)` builds.
                let own;
                let cost = match problem {
                    Some(p) => &p.cost,
                    None => {
                        own =
                            crate::problem::closed_loop_cost(kind, &scenarios, PlantKind::Nominal, Params::default())?;
                        &own
                    }
                };
                let t = py.detach(|| qtra_tune::tuning::tune_with(cost, method, budget, seed, threads, observers()))?;
                (t.gains, t.cost.total, t.default_cost.total, t.run)
            }
            _ => {
                if problem.is_some() {
                    return Err(Error::Arg(
                        "fitness 'eq28' fits ANNSMC's RBF networks to eq (28), not a TuningProblem's cost: \
                         controller must be 'annsmc', got a TuningProblem"
                            .into(),
                    ));
                }
                let AnyGains::Annsmc(base) = shipped(kind) else {
                    return Err(Error::Arg(format!(
                        "fitness 'eq28' fits ANNSMC's RBF networks (eq 28): controller must be 'annsmc', got {}",
                        args::repr(controller)
                    )));
                };
                let f = py.detach(|| {
                    qtra_tune::supervised::tune_eq28(base, &scenarios, method, budget, seed, threads, observers())
                })?;
                (AnyGains::Annsmc(f.gains), f.fitness, f.base_fitness, f.run)
            }
        };
        let gains = gains_dict(py, &gains).map_err(|e| Error::Internal(e.to_string()))?.unbind();
        Ok(TuneResult::new(py, gains, best, default, run, kind.name(), fitness))
    })
}

/// The outcome of `qtra.tune`.
#[pyclass(frozen, module = "qtra", name = "TuneResult")]
pub struct TuneResult {
    /// The best gains, key -> array, ready for `simulate(gains=...)`.
    #[pyo3(get)]
    gains: Py<PyDict>,
    /// Their fitness (lower is better).
    #[pyo3(get)]
    best_fitness: f64,
    /// The fitness of the starting gains under the same function (the core's
    /// defaults for closed_loop, the shipped networks for eq28).
    #[pyo3(get)]
    default_fitness: f64,
    /// The best point of the search space, (d,): for closed_loop a point of
    /// `TuningProblem(controller, scenarios)`, for eq28 of the networks' space.
    #[pyo3(get)]
    x: Py<PyArray<f64, numpy::Ix1>>,
    /// Best fitness after each iteration.
    #[pyo3(get)]
    history: Py<PyArray<f64, numpy::Ix1>>,
    /// Evaluations spent at each history point.
    #[pyo3(get)]
    history_evaluations: Py<PyArray<u64, numpy::Ix1>>,
    /// Fitness evaluations spent.
    #[pyo3(get)]
    evaluations: usize,
    /// Iterations run.
    #[pyo3(get)]
    iterations: usize,
    /// Controller name.
    #[pyo3(get)]
    controller: &'static str,
    /// "closed_loop" or "eq28".
    #[pyo3(get)]
    fitness: &'static str,
    /// Wall time, s.
    #[pyo3(get)]
    elapsed: f64,
}

impl TuneResult {
    fn new(
        py: Python<'_>,
        gains: Py<PyDict>,
        best: f64,
        default: f64,
        run: OptResult,
        controller: &'static str,
        fitness: &'static str,
    ) -> TuneResult {
        TuneResult {
            gains,
            best_fitness: best,
            default_fitness: default,
            history: PyArray::from_vec(py, run.history.iter().map(|h| h.best).collect()).unbind(),
            x: PyArray::from_vec(py, run.x.clone()).unbind(),
            history_evaluations: PyArray::from_vec(py, run.history.iter().map(|h| h.evaluations as u64).collect())
                .unbind(),
            evaluations: run.evaluations,
            iterations: run.iterations,
            controller,
            fitness,
            elapsed: run.elapsed.as_secs_f64(),
        }
    }
}

#[pymethods]
impl TuneResult {
    fn __repr__(&self) -> String {
        format!(
            "TuneResult(controller={:?}, fitness={:?}, best_fitness={:e}, default_fitness={:e}, evaluations={})",
            self.controller, self.fitness, self.best_fitness, self.default_fitness, self.evaluations
        )
    }
}
