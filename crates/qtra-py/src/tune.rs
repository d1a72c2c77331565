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
use pyo3::types::{PyBool, PyDict, PyString, PyTuple};

use qtra_core::controller::AnyGains;
use qtra_core::params::Params;
use qtra_core::plant::PlantKind;
use qtra_core::scenario::ScenarioKind;
use qtra_tune::{Budget, McbdcsSettings, Method, Observer, OptResult, ProgressLine};

use crate::args;
use crate::error::{guard, Error};
use crate::optim::count;
use crate::problem::TuningProblem;
use crate::remote::{Failure, RemoteCost, StopOnError};
use crate::sim::{controller_kind, gains_dict, scenario_names, shipped};
use qtra_tune::tuning::ClosedLoopCost;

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
/// With `executor` (not None) the closed-loop batches are evaluated through
/// `qtra.distributed` (`crate::remote`); the search itself stays here.
#[pyfunction]
#[pyo3(signature = (controller, scenarios, particles, communities, iterations, seed, threads, fitness, progress, executor=None, chunk_size=None))]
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
    executor: Option<&Bound<'py, PyAny>>,
    chunk_size: Option<&Bound<'py, PyAny>>,
) -> Result<TuneResult, Error> {
    guard(|| {
        // As given: the workers of an executor rebuild the cost from it.
        let scenarios_arg = scenarios;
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
                // The problem's cost flies its scenarios; eq28 is refused below.
                (p.kind, Vec::new())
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
        let task_threads = args::threads(threads)?;
        let threads = Some(args::pool_size(task_threads));
        let executor = executor.filter(|e| !e.is_none());
        if executor.is_none() && chunk_size.is_some_and(|c| !c.is_none()) {
            return Err(Error::Arg("chunk_size applies with an executor; executor is None".into()));
        }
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
                        own = crate::problem::closed_loop_cost(
                            kind,
                            &scenarios,
                            &[PlantKind::Nominal],
                            Params::default(),
                        )?;
                        &own
                    }
                };
                match executor {
                    None => {
                        let t = py.detach(|| {
                            qtra_tune::tuning::tune_with(cost, method, budget, seed, threads, observers())
                        })?;
                        (t.gains, t.run.fun, start_fitness(cost), t.run)
                    }
                    Some(executor) => {
                        // The workers get the problem itself (it pickles as its
                        // constructor's arguments) and rebuild the same cost.
                        let problem_obj = match problem {
                            Some(_) => controller.clone(),
                            // `TuningProblem(controller, scenarios)`, the cost a
                            // name gets, from the scenarios as the caller gave them.
                            None if scenarios_arg.is_none() => py
                                .get_type::<TuningProblem>()
                                .call1((kind.name(), PyTuple::new(py, [ScenarioKind::Step.name()])?))?,
                            None => py.get_type::<TuningProblem>().call1((kind.name(), scenarios_arg))?,
                        };
                        let chunk = chunk_size.cloned().unwrap_or_else(|| py.None().into_bound(py));
                        let evaluate = py.import("qtra.distributed")?.getattr("_points_evaluator")?.call1((
                            problem_obj,
                            executor,
                            chunk,
                            task_threads,
                        ))?;
                        let failure = Failure::default();
                        let remote = RemoteCost { cost, evaluate: evaluate.unbind(), failure: failure.clone() };
                        // Every community's batch in flight at once: the pool's
                        // threads only submit and wait, the executor computes
                        // (capped: beyond 256 the batches queue, same result).
                        let in_flight = Some(communities.clamp(1, 256));
                        let t = py.detach(|| {
                            let mut obs = observers();
                            obs.push(Box::new(StopOnError(failure.clone())));
                            tune_remote(cost, &remote, method, budget, seed, in_flight, obs)
                        });
                        if let Some(e) = failure.lock().ok().and_then(|mut f| f.take()) {
                            return Err(Error::Py(e));
                        }
                        t?
                    }
                }
            }
            _ => {
                if let Some(executor) = executor {
                    return Err(Error::Arg(format!(
                        "executor applies to fitness 'closed_loop' (eq (28) is a cheap supervised fit, \
                         run locally), got executor={} with fitness 'eq28'",
                        args::show(executor)
                    )));
                }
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

/// The cost of the gains a search starts from, as the search counts it (a
/// point outside the law's stability conditions costs the penalty): with
/// `run.fun` as `best_fitness`, `best_fitness == problem(x)` holds.
fn start_fitness(cost: &ClosedLoopCost<AnyGains>) -> f64 {
    qtra_tune::Problem::cost(cost, &cost.space().encode(cost.space().base()))
}

/// `qtra_tune::tuning::tune_with` over a [`RemoteCost`]: the search's
/// batches go to the executor; the starting gains' cost is a single point,
/// evaluated here.
fn tune_remote(
    cost: &ClosedLoopCost<AnyGains>,
    remote: &RemoteCost<'_>,
    method: Method,
    budget: Budget,
    seed: u64,
    threads: Option<usize>,
    observers: Vec<Box<dyn Observer + '_>>,
) -> Result<(AnyGains, f64, f64, OptResult), Error> {
    let run = qtra_tune::minimize_observed(remote, method, budget, seed, threads, observers)?;
    if run.x.is_empty() {
        return Err(qtra_core::Error::invalid("cost", "finite for at least one evaluated point", run.fun).into());
    }
    let gains = cost.space().decode(&run.x)?;
    Ok((gains, run.fun, start_fitness(cost), run))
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

impl TuneResult {
    /// The fields, by name: what pickling sends and `__eq__` compares.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("gains", &self.gains)?;
        d.set_item("best_fitness", self.best_fitness)?;
        d.set_item("default_fitness", self.default_fitness)?;
        d.set_item("x", &self.x)?;
        d.set_item("history", &self.history)?;
        d.set_item("history_evaluations", &self.history_evaluations)?;
        d.set_item("evaluations", self.evaluations)?;
        d.set_item("iterations", self.iterations)?;
        d.set_item("controller", self.controller)?;
        d.set_item("fitness", self.fitness)?;
        d.set_item("elapsed", self.elapsed)?;
        Ok(d)
    }
}

#[pymethods]
impl TuneResult {
    /// The result a pickled state describes (see `crate::pickle`).
    #[staticmethod]
    fn _from_state(state: &Bound<'_, PyDict>) -> Result<TuneResult, Error> {
        guard(|| {
            Ok(TuneResult {
                gains: crate::pickle::array_dict(state, "gains", "a dict of float64 arrays")?,
                best_fitness: crate::pickle::take(state, "best_fitness", "a float")?,
                default_fitness: crate::pickle::take(state, "default_fitness", "a float")?,
                x: crate::pickle::take(state, "x", "a (d,) float64 array")?,
                history: crate::pickle::take(state, "history", "an (iterations,) float64 array")?,
                history_evaluations: crate::pickle::take(
                    state,
                    "history_evaluations",
                    "an (iterations,) uint64 array",
                )?,
                evaluations: crate::pickle::take(state, "evaluations", "an int >= 0")?,
                iterations: crate::pickle::take(state, "iterations", "an int >= 0")?,
                controller: crate::pickle::name(state, "controller", &crate::sim::controller_names())?,
                fitness: crate::pickle::name(state, "fitness", &["closed_loop", "eq28"])?,
                elapsed: crate::pickle::take(state, "elapsed", "a float")?,
            })
        })
    }

    /// Pickles as `(TuneResult._from_state, (fields,))`.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyDict>,))> {
        Ok((slf.get_type().getattr("_from_state")?, (slf.get().state(slf.py())?,)))
    }

    /// The same answer: every field but `elapsed` (a measurement of the run,
    /// not its answer) equal, arrays bit for bit (`crate::pickle::same`); so
    /// `tune(..., executor="ray") == tune(...)` for the same seed.
    fn __eq__<'py>(&self, py: Python<'py>, other: &Bound<'py, PyAny>) -> PyResult<Py<PyAny>> {
        let answer = |r: &TuneResult| -> PyResult<Bound<'py, PyDict>> {
            let d = r.state(py)?;
            d.del_item("elapsed")?;
            Ok(d)
        };
        let states = match other.cast::<TuneResult>() {
            Ok(o) => Some((answer(self)?, answer(o.get())?)),
            Err(_) => None,
        };
        crate::pickle::eq_answer(py, states)
    }

    fn __repr__(&self) -> String {
        format!(
            "TuneResult(controller={:?}, fitness={:?}, best_fitness={:e}, default_fitness={:e}, evaluations={})",
            self.controller, self.fitness, self.best_fitness, self.default_fitness, self.evaluations
        )
    }
}
