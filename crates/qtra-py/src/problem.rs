//! `TuningProblem`: the closed-loop cost of `qtra.tune` (`qtra_tune::tuning`)
//! as an object any optimizer can call — coordinate names, the box, the
//! shipped gains as a point, one cost per point or a batch in parallel.
//!
//! Points outside the box are refused, not clipped: a clipped point's cost
//! belongs to another point, and an optimizer that learns the landscape
//! (CMA-ES's covariance, a surrogate) would learn a plateau that is not there.
//! Optimizers keep to a box through their own options (pycma's `bounds`,
//! scipy's `bounds=`).

use numpy::ndarray::Array1;
use numpy::PyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use rayon::prelude::*;

use qtra_core::controller::{AnyGains, Assumptions, ControllerKind, ParamSet};
use qtra_core::params::Params;
use qtra_core::plant::PlantKind;
use qtra_core::scenario::{Scenario, ScenarioKind};
use qtra_sim::OwnedScenario;
use qtra_tune::tuning::{ClosedLoopCost, GainSpace};
use qtra_tune::Problem;

use crate::args;
use crate::error::{guard, Error};
use crate::sim::{controller_kind, gains_dict, plant_kind, shipped};

/// The one closed-loop cost of `qtra.tune` and `qtra.TuningProblem`: the
/// controller's declared search space over its core defaults, `scenarios`,
/// 10 s at 1 kHz, noise seed 0, on each of `plants` of the aircraft `params`.
pub fn closed_loop_cost(
    kind: ControllerKind,
    scenarios: &[ScenarioKind],
    plants: &[PlantKind],
    params: Params,
) -> Result<ClosedLoopCost<AnyGains>, Error> {
    Ok(ClosedLoopCost::new(GainSpace::new(kind)?, scenarios)?.with_plants(plants)?.with_params(params)?)
}

/// `plant=` of a tuning objective: a plant name, or names joined by `+`
/// (`"nominal+rigid_body"`: the cost averaged over both).
fn plants_arg(obj: &Bound<'_, PyAny>) -> Result<Vec<PlantKind>, Error> {
    let text = match obj.extract::<String>() {
        Ok(text) if text.contains('+') => text,
        // One name (or not a str): the message every plant= argument gives.
        _ => return Ok(vec![plant_kind(obj)?]),
    };
    let mut plants = Vec::new();
    for part in text.split('+') {
        let p = PlantKind::from_name(part).ok_or_else(|| {
            Error::Arg(format!(
                "unknown plant {text:?}; expected one of: nominal, rigid_body, or names joined by '+' (nominal+rigid_body)"
            ))
        })?;
        if plants.contains(&p) {
            return Err(Error::Arg(format!("plant {text:?} names {} twice", p.name())));
        }
        plants.push(p);
    }
    Ok(plants)
}

/// The closed-loop cost of a controller's gains over scenarios, as a
/// box-bounded function of a point (`docs/API.md`).
#[pyclass(frozen, module = "qtra", name = "TuningProblem")]
pub struct TuningProblem {
    pub(crate) cost: ClosedLoopCost<AnyGains>,
    pub(crate) kind: ControllerKind,
    /// The scenarios as given (names or `qtra.Scenario`s), for pickling.
    scenario_args: Vec<Py<PyAny>>,
    /// Their names, in order.
    scenario_names: Vec<String>,
    names: Vec<String>,
    x0: Vec<f64>,
}

impl TuningProblem {
    /// The scenarios' names, in order.
    pub(crate) fn scenario_names(&self) -> Vec<String> {
        self.scenario_names.clone()
    }

    fn dim_(&self) -> usize {
        self.cost.space().dim()
    }

    /// Checks one point: finite and inside the box, coordinate by coordinate.
    /// `at(i)` spells the coordinate in the message (`x[2]`, `X[4, 2]`).
    fn check_point(&self, values: &[f64], at: impl Fn(usize) -> String) -> Result<(), Error> {
        let b = self.cost.space().bounds();
        for (i, &v) in values.iter().enumerate() {
            if !v.is_finite() {
                return Err(Error::Arg(format!("{} ({}) must be finite, got {v}", at(i), self.names[i])));
            }
            let (lo, hi) = (b.lo()[i], b.hi()[i]);
            if !(lo..=hi).contains(&v) {
                return Err(Error::Arg(format!(
                    "{} ({}) must be inside the box [{lo}, {hi}] (TuningProblem.bounds), got {v}",
                    at(i),
                    self.names[i]
                )));
            }
        }
        Ok(())
    }

    /// `x` as a checked point of the box.
    fn point(&self, x: &Bound<'_, PyAny>) -> Result<Vec<f64>, Error> {
        let d = self.dim_();
        let (values, shape) = args::vector("x", x)?;
        if shape != [d] {
            return Err(Error::Arg(format!(
                "x must have shape ({d},) (TuningProblem.dim = {d}), got shape {}: {}",
                dims(&shape),
                args::show(x)
            )));
        }
        self.check_point(&values, |i| format!("x[{i}]"))?;
        Ok(values)
    }
}

/// `TuningProblem(controller, scenarios)`'s positional arguments.
type NewArgs = (&'static str, Vec<Py<PyAny>>);

/// `scenarios`: names or `qtra.Scenario`s of built-in shapes (a non-empty
/// sequence; a bare str is refused), flown for the cost's 10 s at 1 kHz.
fn scenario_list(obj: &Bound<'_, PyAny>) -> Result<(Vec<Py<PyAny>>, Vec<OwnedScenario>), Error> {
    if obj.is_instance_of::<pyo3::types::PyString>() {
        return Err(Error::Arg(format!(
            "scenarios must be a sequence of names or qtra.Scenario objects, e.g. ({},), got the str {}",
            args::repr(obj),
            args::repr(obj)
        )));
    }
    let bad = || {
        Error::Arg(format!("scenarios must be a sequence of names or qtra.Scenario objects, got {}", args::show(obj)))
    };
    let (mut given, mut owned) = (Vec::new(), Vec::new());
    for (i, item) in obj.try_iter().map_err(|_| bad())?.enumerate() {
        let item = item.map_err(|_| bad())?;
        // Refused before a callable would be evaluated on a grid.
        let builtin = match item.getattr("_builtin") {
            Ok(f) => f.call0()?.is_truthy()?,
            Err(_) => true,
        };
        let s = if builtin { Some(crate::scenario::scenario_arg(&item, "scenario", 1e-3, 10.0)?) } else { None };
        let Some(s) = s.filter(|s| !s.has_tables()) else {
            return Err(Error::Arg(format!(
                "scenarios[{i}]: a TuningProblem flies scenarios of built-in shapes; a callable or samples \
                 reference or disturbance is not supported here (use simulate or simulate_many)"
            )));
        };
        given.push(item.unbind());
        owned.push(s);
    }
    if owned.is_empty() {
        return Err(Error::Arg("scenarios must name at least one scenario, got an empty sequence".into()));
    }
    Ok((given, owned))
}

/// A numpy shape as Python prints it: `(3,)`, `(2, 6)`, `()`.
fn dims(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        _ => format!("({})", shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

#[pymethods]
impl TuningProblem {
    #[new]
    #[pyo3(signature = (controller, scenarios, *, plant = None, aircraft = None, constrained = None), text_signature = "(controller, scenarios, *, plant='nominal', aircraft=None, constrained=True)")]
    fn new(
        controller: &Bound<'_, PyAny>,
        scenarios: &Bound<'_, PyAny>,
        plant: Option<&Bound<'_, PyAny>>,
        aircraft: Option<&Bound<'_, PyAny>>,
        constrained: Option<&Bound<'_, PyAny>>,
    ) -> Result<Self, Error> {
        guard(|| {
            let kind = controller_kind(controller)?;
            let (scenario_args, owned) = scenario_list(scenarios)?;
            let scenario_names: Vec<String> = owned.iter().map(|s| s.name().to_string()).collect();
            let plants = match plant {
                None => vec![PlantKind::Nominal],
                Some(p) => plants_arg(p)?,
            };
            let params = crate::aircraft::aircraft_arg("aircraft", aircraft, Params::default())?;
            let constrained = match constrained {
                None => true,
                Some(c) => args::boolean("constrained", c)?,
            };
            let base: Vec<Scenario<'static>> = owned.iter().map(|s| *s.base()).collect();
            let mut cost = closed_loop_cost(kind, &[ScenarioKind::Step], &plants, params)?.with_scenarios(base)?;
            if !constrained {
                cost = cost.with_conditions(None);
            }
            let names = cost.space().names();
            let x0 = cost.space().encode(&shipped(kind));
            Ok(TuningProblem { cost, kind, scenario_args, scenario_names, names, x0 })
        })
    }

    /// Number of coordinates d.
    #[getter]
    fn dim(&self) -> usize {
        self.dim_()
    }

    /// The coordinates' names, `key[i]` (log10 units for log-scale keys).
    #[getter]
    fn names(&self) -> Vec<String> {
        self.names.clone()
    }

    /// `(lo, hi)`, each a (d,) array.
    #[getter]
    fn bounds<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyTuple>, Error> {
        let b = self.cost.space().bounds();
        let lo = PyArray::from_owned_array(py, Array1::from_vec(b.lo().to_vec()));
        let hi = PyArray::from_owned_array(py, Array1::from_vec(b.hi().to_vec()));
        Ok(PyTuple::new(py, [lo, hi])?)
    }

    /// The shipped gains as a point (a fresh (d,) array).
    #[getter]
    fn x0<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray<f64, numpy::Ix1>> {
        PyArray::from_owned_array(py, Array1::from_vec(self.x0.clone()))
    }

    /// Controller name.
    #[getter]
    fn controller(&self) -> &'static str {
        self.kind.name()
    }

    /// Scenario names, in order.
    #[getter]
    fn scenarios<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, self.scenario_names.iter())
    }

    /// Plant name.
    #[getter]
    fn plant(&self) -> String {
        plant_name(self.cost.plants())
    }

    /// Whether points outside the controller's stability conditions cost
    /// the penalty instead of being flown (`docs/MODEL.md` §5).
    #[getter]
    fn constrained(&self) -> bool {
        self.cost.conditions().is_some()
    }

    /// The cost of point `x` (NaN for gains the controller refuses or a run
    /// that diverges). GIL released.
    fn __call__(&self, py: Python<'_>, x: &Bound<'_, PyAny>) -> Result<f64, Error> {
        guard(|| {
            let x = self.point(x)?;
            Ok(py.detach(|| self.cost.cost(&x)))
        })
    }

    /// The costs of the rows of `X` (n, d), in parallel on a rayon pool of
    /// `threads` threads (None: every core), GIL released; row i's cost is
    /// the same bits as `self(X[i])`. With `executor` (not None) the rows go
    /// out in chunks of `chunk_size` through `qtra.distributed` (each chunk
    /// this same method on a worker, `threads` there), the same bits again.
    #[pyo3(signature = (X, *, threads = None, executor = None, chunk_size = None))]
    #[allow(non_snake_case)]
    fn evaluate<'py>(
        slf: &Bound<'py, Self>,
        py: Python<'py>,
        X: &Bound<'py, PyAny>,
        threads: Option<&Bound<'py, PyAny>>,
        executor: Option<&Bound<'py, PyAny>>,
        chunk_size: Option<&Bound<'py, PyAny>>,
    ) -> Result<Bound<'py, PyArray<f64, numpy::Ix1>>, Error> {
        let this = slf.get();
        guard(|| {
            let d = this.dim_();
            let threads = match threads {
                None => None,
                Some(t) => args::threads(t)?,
            };
            let (values, shape) = args::vector("X", X)?;
            let n = match shape.as_slice() {
                [n, w] if *w == d => *n,
                _ => {
                    return Err(Error::Arg(format!(
                        "X must have shape (n, {d}) (TuningProblem.dim = {d}), got shape {}: {}",
                        dims(&shape),
                        args::show(X)
                    )))
                }
            };
            for (r, row) in values.chunks(d.max(1)).enumerate().take(n) {
                this.check_point(row, |i| format!("X[{r}, {i}]"))?;
            }
            if let Some(executor) = executor.filter(|e| !e.is_none()) {
                // Checked here, whole: a bad row fails once, before any chunk leaves.
                let x = PyArray::from_owned_array(
                    py,
                    numpy::ndarray::Array2::from_shape_vec((n, d), values)
                        .map_err(|e| Error::Internal(e.to_string()))?,
                );
                let chunk = chunk_size.cloned().unwrap_or_else(|| py.None().into_bound(py));
                let evaluate = py
                    .import("qtra.distributed")?
                    .getattr("_points_evaluator")?
                    .call1((slf, executor, chunk, threads))?;
                let costs: Vec<f64> = evaluate.call1((x,))?.extract()?;
                return Ok(PyArray::from_owned_array(py, Array1::from_vec(costs)));
            }
            if chunk_size.is_some_and(|c| !c.is_none()) {
                return Err(Error::Arg("chunk_size applies with an executor; executor is None".into()));
            }
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(args::pool_size(threads))
                .build()
                .map_err(|e| Error::Internal(format!("thread pool: {e}")))?;
            let costs: Vec<f64> = py.detach(|| {
                pool.install(|| (0..n).into_par_iter().map(|r| this.cost.cost(&values[r * d..(r + 1) * d])).collect())
            });
            Ok(PyArray::from_owned_array(py, Array1::from_vec(costs)))
        })
    }

    /// The gains at point `x`: the dict `simulate(gains=...)` takes, shaped
    /// as `default_gains`.
    fn gains<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> Result<Bound<'py, PyDict>, Error> {
        guard(|| {
            let x = self.point(x)?;
            let g = self.cost.space().decode(&x)?;
            gains_dict(py, &g).map_err(|e| Error::Internal(e.to_string()))
        })
    }

    /// Pickles as its constructor's arguments (the cost is rebuilt, the same bits).
    fn __getnewargs_ex__<'py>(&self, py: Python<'py>) -> PyResult<(NewArgs, Bound<'py, PyDict>)> {
        let kwargs = PyDict::new(py);
        kwargs.set_item("plant", plant_name(self.cost.plants()))?;
        kwargs.set_item("aircraft", crate::aircraft::Aircraft { params: *self.cost.params() })?;
        kwargs.set_item("constrained", self.cost.conditions().is_some())?;
        let given = self.scenario_args.iter().map(|o| o.clone_ref(py)).collect();
        Ok(((self.kind.name(), given), kwargs))
    }

    fn __repr__(&self) -> String {
        let scenarios: Vec<String> = self.scenario_names.iter().map(|k| format!("{k:?}")).collect();
        let comma = if scenarios.len() == 1 { "," } else { "" };
        format!(
            "TuningProblem(controller={:?}, scenarios=({}{comma}), plant={:?}, constrained={}, dim={})",
            self.kind.name(),
            scenarios.join(", "),
            plant_name(self.cost.plants()),
            if self.cost.conditions().is_some() { "True" } else { "False" },
            self.dim_()
        )
        .replace('"', "'")
    }
}

/// The stability conditions of `controller`'s analysis at `gains` (the
/// shipped set when None; a dict overrides keys of it, as in `simulate`),
/// for the bounds of the paper's cases on `aircraft` (`docs/MODEL.md` §5):
/// one dict per condition and channel.
#[pyfunction]
#[pyo3(signature = (controller, gains = None, *, aircraft = None))]
pub fn stability_conditions<'py>(
    py: Python<'py>,
    controller: &Bound<'py, PyAny>,
    gains: Option<&Bound<'py, PyAny>>,
    aircraft: Option<&Bound<'py, PyAny>>,
) -> Result<Bound<'py, PyList>, Error> {
    guard(|| {
        let kind = controller_kind(controller)?;
        let g = match gains {
            None => shipped(kind),
            Some(d) => crate::sim::gains_for(kind, d)?,
        };
        let params = crate::aircraft::aircraft_arg("aircraft", aircraft, Params::default())?;
        let assumptions = Assumptions::paper_cases(&params);
        let mut all = Vec::new();
        g.conditions(&assumptions, &mut |c| all.push(c));
        let out = PyList::empty(py);
        for c in all {
            let d = PyDict::new(py);
            d.set_item("name", c.name)?;
            d.set_item("source", c.source)?;
            d.set_item("channel", ["roll", "pitch", "yaw"][c.channel])?;
            d.set_item("lhs", c.lhs)?;
            d.set_item("rhs", c.rhs)?;
            d.set_item("holds", c.holds())?;
            out.append(d)?;
        }
        Ok(out)
    })
}

/// `plant` as given: one name, or `"nominal+rigid_body"` for an average over
/// several.
fn plant_name(plants: &[PlantKind]) -> String {
    plants.iter().map(|p| p.name()).collect::<Vec<_>>().join("+")
}
