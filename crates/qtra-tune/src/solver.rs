//! The solver side of the framework, after argmin's split: a [`Solver`] is
//! `init` + `next_iter` on a shared [`State`]; the [`Executor`] owns the loop,
//! the [`Budget`] (iterations, evaluations, stagnation, target), the thread
//! pool and the [`Observer`]s, and returns an [`OptResult`].
//!
//! Budgets are exact: a solver never spends more evaluations than
//! [`State::remaining_evaluations`] or more iterations than
//! [`State::remaining_iterations`], so two solvers run with the same budget
//! have spent the same number of cost evaluations — the fairness the
//! comparisons rely on.
//!
//! Determinism: every random draw comes from `qtra_core::rng::Rng` streams
//! derived from the seed; parallel work writes its results by index. With
//! [`Executor::threads`] set, the run is installed on a dedicated rayon pool
//! of that size; the result is the same bit for bit for any size.

use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use qtra_core::Error;

use crate::problem::{better, Problem};

/// When a run stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    /// Most solver iterations (one iteration moves every particle once).
    pub iterations: usize,
    /// Most cost evaluations.
    pub evaluations: usize,
    /// Stop after this many iterations without an improvement of the best by
    /// more than [`Budget::tolerance`] (checked when the solver hands control
    /// back, i.e. at each M-CBDCS synchronisation). `None`: never.
    pub stagnation: Option<usize>,
    /// Improvement that counts for [`Budget::stagnation`]: `best` must drop
    /// by more than `tolerance · max(1, |best|)`.
    pub tolerance: f64,
    /// Stop as soon as the best cost is ≤ this. `None`: never.
    pub target: Option<f64>,
}

impl Default for Budget {
    /// 20 000 evaluations, no iteration cap to speak of, no stagnation rule.
    fn default() -> Self {
        Budget { iterations: usize::MAX, evaluations: 20_000, stagnation: None, tolerance: 1e-12, target: None }
    }
}

impl Budget {
    /// `evaluations` cost evaluations and nothing else.
    pub fn evaluations(evaluations: usize) -> Self {
        Budget { evaluations, ..Budget::default() }
    }

    /// iterations ≥ 1, evaluations ≥ 1, stagnation ≥ 1 when set, tolerance
    /// finite and ≥ 0, target not NaN.
    pub fn validate(&self) -> Result<(), Error> {
        if self.iterations == 0 {
            return Err(Error::OutOfRange { arg: "iterations", rule: ">= 1", value: 0 });
        }
        if self.evaluations == 0 {
            return Err(Error::OutOfRange { arg: "evaluations", rule: ">= 1", value: 0 });
        }
        if self.stagnation == Some(0) {
            return Err(Error::OutOfRange { arg: "stagnation", rule: ">= 1 iteration", value: 0 });
        }
        qtra_core::error::non_negative("tolerance", self.tolerance)?;
        if let Some(t) = self.target {
            if t.is_nan() {
                return Err(Error::invalid("target", "a number", t));
            }
        }
        Ok(())
    }
}

/// One point of the history: the best cost after an iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Record {
    /// Iteration (0 = the initial population).
    pub iteration: usize,
    /// Evaluations spent by then.
    pub evaluations: usize,
    /// Best cost by then (+∞ while nothing finite was seen).
    pub best: f64,
}

/// What every solver shares with the executor: counters, the incumbent, the
/// history, and the budget left.
#[derive(Debug, Clone)]
pub struct State {
    /// Iterations done (the initial population is iteration 0).
    pub iteration: usize,
    /// Cost evaluations spent.
    pub evaluations: usize,
    /// Best position found, empty until a finite cost was seen.
    pub best_x: Vec<f64>,
    /// Its cost, +∞ until a finite cost was seen.
    pub best_f: f64,
    /// The best after every iteration.
    pub history: Vec<Record>,
    budget: Budget,
    seed: u64,
    last_improvement: usize,
    reference_best: f64,
}

impl State {
    /// A fresh state for `budget` and `seed`.
    pub fn new(budget: Budget, seed: u64) -> Self {
        State {
            iteration: 0,
            evaluations: 0,
            best_x: Vec::new(),
            best_f: f64::INFINITY,
            history: Vec::new(),
            budget,
            seed,
            last_improvement: 0,
            reference_best: f64::INFINITY,
        }
    }

    /// The run's seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The run's budget.
    pub fn budget(&self) -> &Budget {
        &self.budget
    }

    /// Evaluations the solver may still spend.
    pub fn remaining_evaluations(&self) -> usize {
        self.budget.evaluations.saturating_sub(self.evaluations)
    }

    /// Iterations the solver may still do.
    pub fn remaining_iterations(&self) -> usize {
        self.budget.iterations.saturating_sub(self.iteration)
    }

    /// Fraction of the budget used, in [0, 1]: the larger of the iteration
    /// and the evaluation fractions (drives inertia schedules).
    pub fn progress(&self) -> f64 {
        let e = self.evaluations as f64 / self.budget.evaluations as f64;
        let i = if self.budget.iterations == usize::MAX {
            0.0
        } else {
            self.iteration as f64 / self.budget.iterations as f64
        };
        e.max(i).clamp(0.0, 1.0)
    }

    /// Offers a candidate; it becomes the best only if its cost is finite and
    /// strictly lower. Returns whether it did.
    pub fn offer(&mut self, x: &[f64], f: f64) -> bool {
        if better(f, self.best_f) {
            self.best_f = f;
            self.best_x.clear();
            self.best_x.extend_from_slice(x);
            true
        } else {
            false
        }
    }

    /// Closes one iteration that spent `evaluations` evaluations and whose
    /// best-so-far was `best` (normally [`State::best_f`]; solvers that
    /// merge several iterations at once pass each iteration's value).
    pub fn end_iteration(&mut self, evaluations: usize, best: f64) {
        self.evaluations += evaluations;
        self.history.push(Record { iteration: self.iteration, evaluations: self.evaluations, best });
        let tol = self.budget.tolerance * self.reference_best.abs().max(1.0);
        if best.is_finite() && (!self.reference_best.is_finite() || best < self.reference_best - tol) {
            self.reference_best = best;
            self.last_improvement = self.iteration;
        }
        self.iteration += 1;
    }

    fn stagnated(&self) -> bool {
        match self.budget.stagnation {
            Some(n) => self.iteration.saturating_sub(1).saturating_sub(self.last_improvement) >= n,
            None => false,
        }
    }
}

/// An optimizer.
pub trait Solver: Send {
    /// Name for progress lines and results (`"mcbdcs"`, `"pso"`).
    fn name(&self) -> &'static str;

    /// Checks the settings against the problem, places and evaluates the
    /// initial population (iteration 0, within the evaluation budget).
    fn init<P: Problem + ?Sized>(&mut self, problem: &P, state: &mut State) -> Result<(), Error>;

    /// Advances by at least one and at most `state.remaining_iterations()`
    /// iterations, within `state.remaining_evaluations()`, closing each with
    /// [`State::end_iteration`]. Called only while both are > 0.
    fn next_iter<P: Problem + ?Sized>(&mut self, problem: &P, state: &mut State);
}

/// What observers are told after the initial population and after each
/// `next_iter`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// The solver's name.
    pub solver: &'static str,
    /// Iterations done.
    pub iteration: usize,
    /// Iteration budget.
    pub max_iterations: usize,
    /// Evaluations spent.
    pub evaluations: usize,
    /// Evaluation budget.
    pub max_evaluations: usize,
    /// Best cost so far.
    pub best: f64,
    /// Wall time since the run started.
    pub elapsed: Duration,
    /// Evaluations per second of wall time.
    pub evals_per_sec: f64,
}

/// Watches a run (progress bars, logs, Python callbacks). Object-safe; `Send`
/// so that the executor can move into a dedicated thread pool. Observers are
/// called on the executor's thread, never from inside the parallel work.
pub trait Observer: Send {
    /// Called after iteration 0 and after every `next_iter`;
    /// `ControlFlow::Break(())` stops the run (it ends as
    /// [`Termination::Stopped`]).
    fn observe(&mut self, progress: &Progress) -> ControlFlow<()>;

    /// Called once with the final result.
    fn finish(&mut self, _result: &OptResult) {}
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Termination {
    /// The iteration budget is spent.
    Iterations,
    /// The evaluation budget is spent.
    Evaluations,
    /// No improvement for [`Budget::stagnation`] iterations.
    Stagnation,
    /// [`Budget::target`] reached.
    Target,
    /// An observer asked to stop.
    Stopped,
}

/// The outcome of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct OptResult {
    /// Best position (empty if no finite cost was ever seen).
    pub x: Vec<f64>,
    /// Its cost (+∞ if no finite cost was ever seen).
    pub fun: f64,
    /// Evaluations spent.
    pub evaluations: usize,
    /// Iterations done.
    pub iterations: usize,
    /// Best cost after each iteration.
    pub history: Vec<Record>,
    /// Why it stopped.
    pub termination: Termination,
    /// The solver's name.
    pub solver: &'static str,
    /// Wall time.
    pub elapsed: Duration,
}

/// Runs a solver on a problem under a budget.
pub struct Executor<'a, P: Problem + ?Sized, S: Solver> {
    problem: &'a P,
    solver: S,
    budget: Budget,
    seed: u64,
    threads: Option<usize>,
    observers: Vec<Box<dyn Observer + 'a>>,
}

impl<'a, P: Problem + ?Sized, S: Solver> Executor<'a, P, S> {
    /// `solver` on `problem` with the default budget, seed 0, the ambient
    /// rayon pool.
    pub fn new(problem: &'a P, solver: S) -> Self {
        Executor { problem, solver, budget: Budget::default(), seed: 0, threads: None, observers: Vec::new() }
    }

    /// Sets the budget.
    pub fn budget(mut self, budget: Budget) -> Self {
        self.budget = budget;
        self
    }

    /// Sets the seed.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Runs on a dedicated pool of `n` threads (`None`: the current pool).
    pub fn threads(mut self, n: Option<usize>) -> Self {
        self.threads = n;
        self
    }

    /// Adds an observer.
    pub fn observe(mut self, observer: impl Observer + 'a) -> Self {
        self.observers.push(Box::new(observer));
        self
    }

    /// Adds a boxed observer.
    pub fn observe_boxed(mut self, observer: Box<dyn Observer + 'a>) -> Self {
        self.observers.push(observer);
        self
    }

    /// Runs to termination.
    pub fn run(mut self) -> Result<OptResult, Error> {
        self.budget.validate()?;
        match self.threads {
            None => self.run_here(),
            Some(0) => Err(Error::OutOfRange { arg: "threads", rule: ">= 1", value: 0 }),
            Some(n) => {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(n).build().map_err(|_| Error::OutOfRange {
                    arg: "threads",
                    rule: "a number of threads the OS can start",
                    value: n as i64,
                })?;
                pool.install(move || self.run_here())
            }
        }
    }

    fn run_here(&mut self) -> Result<OptResult, Error> {
        let start = Instant::now();
        let mut state = State::new(self.budget, self.seed);
        self.solver.init(self.problem, &mut state)?;
        let mut termination = None;
        loop {
            let elapsed = start.elapsed();
            let progress = Progress {
                solver: self.solver.name(),
                iteration: state.iteration,
                max_iterations: self.budget.iterations,
                evaluations: state.evaluations,
                max_evaluations: self.budget.evaluations,
                best: state.best_f,
                elapsed,
                evals_per_sec: state.evaluations as f64 / elapsed.as_secs_f64().max(1e-9),
            };
            for o in self.observers.iter_mut() {
                if o.observe(&progress).is_break() {
                    termination = Some(Termination::Stopped);
                }
            }
            if termination.is_some() {
                break;
            }
            if let Some(t) = self.budget.target {
                if state.best_f <= t {
                    termination = Some(Termination::Target);
                    break;
                }
            }
            if state.remaining_evaluations() == 0 {
                termination = Some(Termination::Evaluations);
                break;
            }
            if state.remaining_iterations() == 0 {
                termination = Some(Termination::Iterations);
                break;
            }
            if state.stagnated() {
                termination = Some(Termination::Stagnation);
                break;
            }
            self.solver.next_iter(self.problem, &mut state);
        }
        let result = OptResult {
            x: state.best_x,
            fun: state.best_f,
            evaluations: state.evaluations,
            iterations: state.iteration,
            history: state.history,
            termination: termination.unwrap_or(Termination::Iterations),
            solver: self.solver.name(),
            elapsed: start.elapsed(),
        };
        for o in self.observers.iter_mut() {
            o.finish(&result);
        }
        Ok(result)
    }
}

/// An observer that keeps every [`Progress`] it is shown.
#[derive(Debug, Default, Clone)]
pub struct Recorder {
    /// What was observed, in order.
    pub seen: Vec<Progress>,
}

impl Observer for &mut Recorder {
    fn observe(&mut self, progress: &Progress) -> ControlFlow<()> {
        self.seen.push(*progress);
        ControlFlow::Continue(())
    }
}

/// A one-line progress display on stderr (`\r`-rewritten), at most every
/// `interval`: iteration, best cost, evaluations and evaluations per second.
pub struct ProgressLine {
    label: String,
    interval: Duration,
    last: Option<Instant>,
}

impl ProgressLine {
    /// A line prefixed with `label`, redrawn at most every 200 ms.
    pub fn new(label: impl Into<String>) -> Self {
        ProgressLine { label: label.into(), interval: Duration::from_millis(200), last: None }
    }

    fn line(&self, p: &Progress) -> String {
        let frac = p.evaluations as f64 / p.max_evaluations as f64;
        let width = 24;
        let filled = ((frac * width as f64).round() as usize).min(width);
        format!(
            "{} [{}{}] it {:>5} | best {:>12.6e} | evals {:>7}/{} | {:>8.1} evals/s",
            self.label,
            "#".repeat(filled),
            "-".repeat(width - filled),
            p.iteration,
            p.best,
            p.evaluations,
            p.max_evaluations,
            p.evals_per_sec
        )
    }
}

impl Observer for ProgressLine {
    fn observe(&mut self, p: &Progress) -> ControlFlow<()> {
        let now = Instant::now();
        let due = match self.last {
            None => true,
            Some(t) => now.duration_since(t) >= self.interval,
        };
        if due {
            self.last = Some(now);
            eprint!("\r{}", self.line(p));
        }
        ControlFlow::Continue(())
    }

    fn finish(&mut self, r: &OptResult) {
        let p = Progress {
            solver: r.solver,
            iteration: r.iterations,
            max_iterations: usize::MAX,
            evaluations: r.evaluations,
            max_evaluations: r.evaluations.max(1),
            best: r.fun,
            elapsed: r.elapsed,
            evals_per_sec: r.evaluations as f64 / r.elapsed.as_secs_f64().max(1e-9),
        };
        eprintln!("\r{} ({:?}, {:.1} s)", self.line(&p), r.termination, r.elapsed.as_secs_f64());
    }
}
