//! # qtra-tune
//!
//! The optimizers of qtra and the tuning of its controllers (Section 3.2.1 of
//! the paper, `docs/MODEL.md` §8):
//!
//! - [`problem`] / [`solver`]: a small argmin-shaped framework — a box-bounded
//!   [`Problem`], [`Solver`]s with `init` + `next_iter` on a shared
//!   [`State`], an exact evaluation [`Budget`], a seed, [`Observer`]s for
//!   progress and a history;
//! - [`mcbdcs`]: M-CBDCS, the multi-community bidirectional-drive swarm, each
//!   community a rayon task between synchronisations;
//! - [`pso`]: the standard single-swarm global-best PSO baseline;
//! - [`cmaes`]: CMA-ES with IPOP and BIPOP restarts, the baseline a control
//!   engineer would pick (`docs/optimizers.md`);
//! - [`functions`]: sphere, Rosenbrock, Rastrigin, Ackley, Griewank, plain
//!   and CEC-style shifted and rotated;
//! - [`tuning`]: every controller's gains as a parameter vector by key, the
//!   closed-loop cost, [`tuning::tune`];
//! - [`supervised`]: the eq (28) fitness of ANNSMC's networks on samples
//!   from closed-loop runs;
//! - [`shipped`]: the tuned parameter sets (`qtra-shipped`), the defaults
//!   of every front end.
//!
//! Same seed, same result, whatever the number of threads:
//!
//! ```
//! use qtra_tune::{minimize, functions::TestFunction, Budget, Method};
//!
//! let p = TestFunction::Sphere.problem(5)?;
//! let a = minimize(&p, Method::default(), Budget::evaluations(2000), 7, Some(1))?;
//! let b = minimize(&p, Method::default(), Budget::evaluations(2000), 7, Some(2))?;
//! assert_eq!(a.fun.to_bits(), b.fun.to_bits());
//! assert_eq!(a.evaluations, 2000);
//! # Ok::<(), qtra_core::Error>(())
//! ```
#![warn(missing_docs)]

pub mod cmaes;
pub mod functions;
pub mod mcbdcs;
pub mod problem;
pub mod pso;
pub mod solver;
pub mod supervised;
pub mod swarm;
pub mod tuning;

pub use cmaes::{BoundHandling, Cmaes, CmaesSettings, Restarts};
pub use mcbdcs::{Mcbdcs, McbdcsSettings};
pub use problem::{Bounds, FnProblem, Problem};
pub use pso::{Pso, PsoSettings};
/// The shipped gains (their own crate, so that every crate that needs them packages the file).
pub use qtra_shipped as shipped;
pub use qtra_shipped::shipped_gains;
pub use solver::{Budget, Executor, Observer, OptResult, Progress, ProgressLine, Record, Solver, State, Termination};
pub use swarm::{Boundary, Motion};

use qtra_core::Error;

/// Which optimizer, with its settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// M-CBDCS.
    Mcbdcs(McbdcsSettings),
    /// Global-best PSO.
    Pso(PsoSettings),
    /// CMA-ES with restarts (IPOP by default).
    Cmaes(CmaesSettings),
}

impl Default for Method {
    /// M-CBDCS with its defaults.
    fn default() -> Self {
        Method::Mcbdcs(McbdcsSettings::default())
    }
}

impl Method {
    /// `"mcbdcs"`, `"pso"`, `"pso-absorb"` (the clamping PSO of before),
    /// `"cmaes"` (= `"ipop-cmaes"`), `"bipop-cmaes"`, or either with
    /// pycma's covariance learning ([`CmaesSettings::pycma_like`]: the
    /// active update and its c_μ), `"acmaes"` (= `"ipop-acmaes"`) and
    /// `"bipop-acmaes"`, and `"acmaes-transform"`: `"acmaes"` with pycma's
    /// bound transformation ([`BoundHandling::Transform`]), pycma's
    /// defaults; each with default settings otherwise.
    pub fn from_name(name: &str) -> Result<Self, Error> {
        match name {
            "mcbdcs" => Ok(Method::Mcbdcs(McbdcsSettings::default())),
            "pso" => Ok(Method::Pso(PsoSettings::default())),
            "pso-absorb" => Ok(Method::Pso(PsoSettings { boundary: Boundary::Absorb, ..PsoSettings::default() })),
            "cmaes" | "ipop-cmaes" => Ok(Method::Cmaes(CmaesSettings::default())),
            "bipop-cmaes" => Ok(Method::Cmaes(CmaesSettings { restarts: Restarts::Bipop, ..CmaesSettings::default() })),
            "acmaes" | "ipop-acmaes" => Ok(Method::Cmaes(CmaesSettings::pycma_like(Restarts::Ipop))),
            "bipop-acmaes" => Ok(Method::Cmaes(CmaesSettings::pycma_like(Restarts::Bipop))),
            "acmaes-transform" => Ok(Method::Cmaes(CmaesSettings {
                bounds: BoundHandling::Transform,
                ..CmaesSettings::pycma_like(Restarts::Ipop)
            })),
            _ => Err(Error::UnknownName {
                arg: "method",
                expected: "mcbdcs, pso, pso-absorb, cmaes, bipop-cmaes, acmaes, bipop-acmaes, acmaes-transform",
            }),
        }
    }

    /// The method's name: for CMA-ES the [`Method::from_name`] name of its
    /// restarts, `active` and `bounds` (`acmaes` for any active IPOP run with
    /// the penalty, whatever its `rankmu_offset`; a BIPOP run is named for
    /// its restarts and `active` alone).
    pub fn name(&self) -> &'static str {
        match self {
            Method::Mcbdcs(_) => "mcbdcs",
            Method::Pso(s) if s.boundary == Boundary::Absorb => "pso-absorb",
            Method::Pso(_) => "pso",
            Method::Cmaes(s) => match (s.restarts, s.active, s.bounds) {
                (Restarts::Bipop, false, _) => "bipop-cmaes",
                (Restarts::Bipop, true, _) => "bipop-acmaes",
                (_, false, _) => "cmaes",
                (_, true, BoundHandling::Penalty) => "acmaes",
                (_, true, BoundHandling::Transform) => "acmaes-transform",
            },
        }
    }

    /// Number of particles.
    pub fn particles(&self) -> usize {
        match self {
            Method::Mcbdcs(s) => s.particles,
            Method::Pso(s) => s.particles,
            // λ of the first run (later runs may differ); 0: the default for the dimension.
            Method::Cmaes(s) => s.population.unwrap_or(0),
        }
    }
}

/// Minimises `problem` with `method` under `budget` from `seed`, on a
/// dedicated pool of `threads` threads (`None`: the current rayon pool).
pub fn minimize<P: Problem + ?Sized>(
    problem: &P,
    method: Method,
    budget: Budget,
    seed: u64,
    threads: Option<usize>,
) -> Result<OptResult, Error> {
    minimize_observed(problem, method, budget, seed, threads, Vec::new())
}

/// [`minimize`] with observers.
pub fn minimize_observed<'a, P: Problem + ?Sized>(
    problem: &'a P,
    method: Method,
    budget: Budget,
    seed: u64,
    threads: Option<usize>,
    observers: Vec<Box<dyn Observer + 'a>>,
) -> Result<OptResult, Error> {
    fn go<'a, P: Problem + ?Sized, S: Solver>(
        e: Executor<'a, P, S>,
        observers: Vec<Box<dyn Observer + 'a>>,
    ) -> Result<OptResult, Error> {
        observers.into_iter().fold(e, |e, o| e.observe_boxed(o)).run()
    }
    match method {
        Method::Mcbdcs(s) => {
            go(Executor::new(problem, Mcbdcs::new(s)).budget(budget).seed(seed).threads(threads), observers)
        }
        Method::Pso(s) => go(Executor::new(problem, Pso::new(s)).budget(budget).seed(seed).threads(threads), observers),
        Method::Cmaes(s) => {
            go(Executor::new(problem, Cmaes::new(s)).budget(budget).seed(seed).threads(threads), observers)
        }
    }
}
