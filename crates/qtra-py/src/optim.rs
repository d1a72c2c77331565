//! `minimize`: M-CBDCS, the standard global-best PSO or restart CMA-ES
//! (`qtra_tune`, `docs/MODEL.md` §8) on a built-in test function, a
//! `BenchmarkFunction` (plain or CEC-style shifted and rotated) or a Python
//! callable, GIL released.
//!
//! A Python callable is evaluated by re-attaching to the interpreter for each
//! call (from whichever rayon worker runs it); results land at their own
//! index, so the answer is the same for any `threads`. The first exception it
//! raises (or the first value that is not a real number) stops the run and is
//! raised to the caller.

use std::ops::ControlFlow;
use std::sync::Mutex;

use numpy::PyArray;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat, PyInt, PyString};

use qtra_tune::functions::{ShiftedRotated, TestFunction};
use qtra_tune::{minimize_observed, Bounds, Budget, FnProblem, Method, Observer, OptResult, Progress};

use crate::args;
use crate::error::{guard, Error};

/// Largest problem dimension accepted.
pub const MAX_DIM: usize = 10_000;
/// Largest evaluation budget accepted.
pub const MAX_EVALUATIONS: u64 = 1_000_000_000;

/// A positive integer ≤ `max` (int or numpy integer; not bool, not float).
pub fn count(arg: &str, obj: &Bound<'_, PyAny>, max: u64) -> Result<u64, Error> {
    let bad = || Error::Arg(format!("{arg} must be an integer in [1, {max}], got {}", args::show(obj)));
    if obj.is_instance_of::<PyBool>() || obj.is_instance_of::<PyFloat>() {
        return Err(bad());
    }
    match obj.extract::<u64>() {
        Ok(n) if (1..=max).contains(&n) => Ok(n),
        _ => Err(bad()),
    }
}

/// `(lo, hi)`: two numbers, or two sequences of `dim` numbers.
fn bounds(obj: &Bound<'_, PyAny>, dim: usize) -> Result<Bounds, Error> {
    let bad = || {
        Error::Arg(format!(
            "bounds must be a pair (lo, hi) of numbers or of length-dim sequences, got {}",
            args::show(obj)
        ))
    };
    if obj.is_instance_of::<PyString>() {
        return Err(bad());
    }
    let items: Vec<Bound<'_, PyAny>> =
        obj.try_iter().map_err(|_| bad())?.collect::<PyResult<_>>().map_err(|_| bad())?;
    if items.len() != 2 {
        return Err(bad());
    }
    let side = |name: &str, o: &Bound<'_, PyAny>| -> Result<Vec<f64>, Error> {
        let (v, _) = args::vector(&format!("bounds {name}"), o)?;
        match v.len() {
            1 => Ok(vec![v[0]; dim]),
            n if n == dim => Ok(v),
            n => Err(Error::Arg(format!("bounds {name} must have 1 or dim={dim} values, got {n}"))),
        }
    };
    let (lo, hi) = (side("lo", &items[0])?, side("hi", &items[1])?);
    let b = Bounds::new(lo, hi)?;
    // A zero-width side leaves nothing to search: refuse it by name.
    if let Some(i) = (0..dim).find(|&i| b.hi()[i] <= b.lo()[i]) {
        return Err(Error::Arg(format!(
            "bounds must have hi > lo in every dimension, got lo[{i}] = hi[{i}] = {} from {}",
            b.lo()[i],
            args::show(obj)
        )));
    }
    Ok(b)
}

/// Stops the run once the Python callable has failed.
struct StopOnError<'a>(&'a Mutex<Option<PyErr>>);

impl Observer for StopOnError<'_> {
    fn observe(&mut self, _: &Progress) -> ControlFlow<()> {
        match self.0.lock() {
            Ok(g) if g.is_some() => ControlFlow::Break(()),
            _ => ControlFlow::Continue(()),
        }
    }
}

/// One minimisation; the arguments are those of `qtra.minimize` (`docs/API.md`).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn minimize<'py>(
    py: Python<'py>,
    function: &Bound<'py, PyAny>,
    dim: &Bound<'py, PyAny>,
    bounds: &Bound<'py, PyAny>,
    evaluations: &Bound<'py, PyAny>,
    method: &Bound<'py, PyAny>,
    seed: &Bound<'py, PyAny>,
    threads: &Bound<'py, PyAny>,
) -> PyResult<MinimizeResult> {
    let mut failure: Option<PyErr> = None;
    let result = guard(|| {
        let dim = count("dim", dim, MAX_DIM as u64)? as usize;
        let bench = function.cast::<BenchmarkFunction>().ok().map(|b| b.get().clone());
        let bounds = match (&bench, bounds.is_none()) {
            (Some(b), true) => b.bounds().clone(),
            (Some(_), false) => {
                return Err(Error::Arg(format!(
                    "bounds must be None for a BenchmarkFunction (it carries its own box), got {}",
                    args::show(bounds)
                )))
            }
            (None, true) => Bounds::uniform(dim, -5.12, 5.12)?,
            (None, false) => self::bounds(bounds, dim)?,
        };
        if let Some(b) = &bench {
            if b.dim() != dim {
                return Err(Error::Arg(format!(
                    "dim must be the BenchmarkFunction's dimension {}, got {dim}",
                    b.dim()
                )));
            }
        }
        let budget = Budget::evaluations(count("evaluations", evaluations, MAX_EVALUATIONS)? as usize);
        let method_name = args::choice("method", method, &METHODS)?;
        let method = Method::from_name(method_name)?;
        let seed = args::seed("seed", seed)?;
        // A dedicated pool per call, never rayon's global one: fork-safe.
        let threads = Some(args::pool_size(args::threads(threads)?));

        let r: OptResult = if let Some(b) = bench {
            match b.0 {
                Bench::Plain(p) => py.detach(|| minimize_observed(&p, method, budget, seed, threads, Vec::new()))?,
                Bench::Shifted(p, _) => {
                    py.detach(|| minimize_observed(&p, method, budget, seed, threads, Vec::new()))?
                }
            }
        } else if let Ok(name) = function.cast::<PyString>() {
            let name = name.to_cow().map_err(|_| Error::Arg("function name must be valid text".into()))?;
            let f = TestFunction::from_name(&name).map_err(|_| {
                Error::Arg(format!(
                    "unknown function {}; expected a callable or one of: sphere, rosenbrock, rastrigin, ackley, griewank",
                    args::repr(function)
                ))
            })?;
            let problem = f.on(bounds);
            py.detach(|| minimize_observed(&problem, method, budget, seed, threads, Vec::new()))?
        } else if function.is_callable() {
            let callable: Py<PyAny> = function.clone().unbind();
            let error: Mutex<Option<PyErr>> = Mutex::new(None);
            let cost = |x: &[f64]| -> f64 {
                Python::attach(|py| {
                    if error.lock().map(|g| g.is_some()).unwrap_or(true) {
                        return f64::NAN;
                    }
                    let arg = PyArray::from_vec(py, x.to_vec());
                    let value = callable.bind(py).call1((arg,)).and_then(|v| {
                        if v.is_instance_of::<PyBool>()
                            || !(v.is_instance_of::<PyFloat>()
                                || v.is_instance_of::<PyInt>()
                                || v.hasattr("__float__").unwrap_or(false))
                        {
                            Err(crate::error::QtraError::new_err(format!(
                                "function must return a real number, got {}",
                                args::show(&v)
                            )))
                        } else {
                            v.extract::<f64>()
                        }
                    });
                    match value {
                        Ok(v) => v,
                        Err(e) => {
                            if let Ok(mut g) = error.lock() {
                                g.get_or_insert(e);
                            }
                            f64::NAN
                        }
                    }
                })
            };
            let problem = FnProblem::new(bounds, cost);
            let observers: Vec<Box<dyn Observer + '_>> = vec![Box::new(StopOnError(&error))];
            let r = py.detach(|| minimize_observed(&problem, method, budget, seed, threads, observers));
            if let Some(e) = error.lock().ok().and_then(|mut g| g.take()) {
                failure = Some(e);
                return Err(Error::Arg(String::new()));
            }
            r?
        } else {
            return Err(Error::Arg(format!(
                "function must be a callable or a test function name (sphere, rosenbrock, rastrigin, ackley, griewank), got {}",
                args::show(function)
            )));
        };
        Ok(MinimizeResult::new(py, r, method_name))
    });
    if let Some(e) = failure {
        return Err(e);
    }
    Ok(result?)
}

/// A (n,) float array handed to Python.
type Vector<'py> = Bound<'py, PyArray<f64, numpy::Ix1>>;

/// The methods `minimize` accepts.
pub const METHODS: [&str; 7] = ["mcbdcs", "pso", "cmaes", "bipop-cmaes", "acmaes", "bipop-acmaes", "acmaes-transform"];

#[derive(Clone)]
enum Bench {
    Plain(qtra_tune::functions::FunctionProblem),
    Shifted(ShiftedRotated, u64),
}

/// A test function as an object: plain on its usual box, or CEC-style
/// shifted and rotated from a seed (`qtra_tune::functions`).
#[pyclass(frozen, module = "qtra", name = "BenchmarkFunction")]
#[derive(Clone)]
pub struct BenchmarkFunction(Bench);

impl BenchmarkFunction {
    fn bounds(&self) -> &Bounds {
        match &self.0 {
            Bench::Plain(p) => &p.bounds,
            Bench::Shifted(p, _) => &p.bounds,
        }
    }
    fn dim(&self) -> usize {
        self.bounds().dim()
    }
    fn function(&self) -> TestFunction {
        match &self.0 {
            Bench::Plain(p) => p.function,
            Bench::Shifted(p, _) => p.function,
        }
    }
}

#[pymethods]
impl BenchmarkFunction {
    #[new]
    #[pyo3(signature = (name, dim, *, seed=None))]
    fn py_new(name: &Bound<'_, PyAny>, dim: &Bound<'_, PyAny>, seed: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        Ok(guard(|| {
            let name = args::choice("name", name, &["sphere", "rosenbrock", "rastrigin", "ackley", "griewank"])?;
            let f = TestFunction::from_name(name)?;
            let dim = count("dim", dim, MAX_DIM as u64)? as usize;
            Ok(BenchmarkFunction(match seed.filter(|s| !s.is_none()) {
                None => Bench::Plain(f.problem(dim)?),
                Some(seed) => {
                    let s = args::seed("seed", seed)?;
                    Bench::Shifted(ShiftedRotated::new(f, dim, s)?, s)
                }
            }))
        })?)
    }

    /// The base function's name.
    #[getter]
    fn name(&self) -> &'static str {
        self.function().name()
    }

    /// The dimension.
    #[getter(dim)]
    fn dim_py(&self) -> usize {
        self.dim()
    }

    /// The shift-and-rotation seed, None for the plain function.
    #[getter]
    fn seed(&self) -> Option<u64> {
        match &self.0 {
            Bench::Plain(_) => None,
            Bench::Shifted(_, s) => Some(*s),
        }
    }

    /// (lo, hi), each (dim,): the function's usual box.
    #[getter(bounds)]
    fn bounds_py<'py>(&self, py: Python<'py>) -> (Vector<'py>, Vector<'py>) {
        let b = self.bounds();
        (PyArray::from_slice(py, b.lo()), PyArray::from_slice(py, b.hi()))
    }

    /// The minimiser (the minimum is 0 there).
    #[getter]
    fn optimum<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray<f64, numpy::Ix1>> {
        match &self.0 {
            Bench::Plain(p) => PyArray::from_vec(py, p.function.optimum(p.bounds.dim())),
            Bench::Shifted(p, _) => PyArray::from_slice(py, p.optimum()),
        }
    }

    /// f(x) for a (dim,) point (any point, inside the box or not).
    fn __call__(&self, x: &Bound<'_, PyAny>) -> PyResult<f64> {
        Ok(guard(|| {
            let (v, _) = args::vector("x", x)?;
            if v.len() != self.dim() {
                return Err(Error::Arg(format!("x must have dim={} values, got {}", self.dim(), v.len())));
            }
            Ok(match &self.0 {
                Bench::Plain(p) => p.function.eval(&v),
                Bench::Shifted(p, _) => p.eval(&v),
            })
        })?)
    }

    fn __repr__(&self) -> String {
        match &self.0 {
            Bench::Plain(_) => format!("BenchmarkFunction({:?}, {})", self.name(), self.dim()),
            Bench::Shifted(_, s) => format!("BenchmarkFunction({:?}, {}, seed={s})", self.name(), self.dim()),
        }
    }
}

/// The outcome of `qtra.minimize`.
#[pyclass(frozen, module = "qtra", name = "MinimizeResult")]
pub struct MinimizeResult {
    /// Best position, (dim,).
    #[pyo3(get)]
    x: Py<PyArray<f64, numpy::Ix1>>,
    /// Its cost.
    #[pyo3(get)]
    fun: f64,
    /// Cost evaluations spent.
    #[pyo3(get)]
    evaluations: usize,
    /// Iterations run.
    #[pyo3(get)]
    iterations: usize,
    /// Best cost after each iteration (index 0: the initial population).
    #[pyo3(get)]
    history: Py<PyArray<f64, numpy::Ix1>>,
    /// Evaluations spent at each history point.
    #[pyo3(get)]
    history_evaluations: Py<PyArray<u64, numpy::Ix1>>,
    /// Why the run ended: "iterations", "evaluations", "stagnation", "target", "stopped".
    #[pyo3(get)]
    termination: &'static str,
    /// "mcbdcs", "pso", "cmaes", "bipop-cmaes", "acmaes", "bipop-acmaes" or "acmaes-transform".
    #[pyo3(get)]
    method: &'static str,
    /// Wall time, s.
    #[pyo3(get)]
    elapsed: f64,
}

impl MinimizeResult {
    fn new(py: Python<'_>, r: OptResult, method: &'static str) -> MinimizeResult {
        use qtra_tune::Termination as T;
        MinimizeResult {
            x: PyArray::from_vec(py, r.x).unbind(),
            fun: r.fun,
            evaluations: r.evaluations,
            iterations: r.iterations,
            history: PyArray::from_vec(py, r.history.iter().map(|h| h.best).collect()).unbind(),
            history_evaluations: PyArray::from_vec(py, r.history.iter().map(|h| h.evaluations as u64).collect())
                .unbind(),
            termination: match r.termination {
                T::Iterations => "iterations",
                T::Evaluations => "evaluations",
                T::Stagnation => "stagnation",
                T::Target => "target",
                T::Stopped => "stopped",
            },
            method,
            elapsed: r.elapsed.as_secs_f64(),
        }
    }
}

#[pymethods]
impl MinimizeResult {
    fn __repr__(&self) -> String {
        format!(
            "MinimizeResult(method={:?}, fun={:e}, evaluations={}, iterations={}, termination={:?})",
            self.method, self.fun, self.evaluations, self.iterations, self.termination
        )
    }
}
