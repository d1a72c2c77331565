//! `simulate_many`: many closed-loop runs of one controller on one scenario,
//! differing in noise seed and plant inertia scale, through the batch engine
//! of `qtra-sim` (parallel on rayon, GIL released, no arrays recorded, so a
//! Monte-Carlo study of thousands of runs costs memory only for its M×3
//! results). Here: argument conversion and the result's numpy arrays.

use numpy::ndarray::Array1;
use numpy::PyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use qtra_core::metrics::{COUNT, NAMES};
use qtra_core::params::Params;
use qtra_core::plant::{AnyPlant, Plant, PlantKind};
use qtra_core::scenario::{Scenario, ScenarioKind};
use qtra_sim::{run_batch, run_nominal_batch, BatchError, OwnedScenario, RunSpec, RunSummary, ScenarioSampler};

use crate::args;
use crate::error::{guard, Error};
use crate::pickle;
use crate::sim::{allocator_kind, config, controller_kind, gains_for, plant_kind, read_only, rows};

/// What the runs of a batch fly: one scenario, or one drawn per run.
enum World {
    /// The same scenario every run (a name or a `qtra.Scenario`).
    Fixed(OwnedScenario),
    /// `qtra.ScenarioSampler`: run i flies its draw for `seeds[i]`; the name.
    Sampled(ScenarioSampler, String),
}

impl World {
    fn of(obj: &Bound<'_, PyAny>, dt: f64, duration: f64) -> Result<World, Error> {
        let class = obj
            .py()
            .import("qtra")
            .and_then(|m| m.getattr("ScenarioSampler"))
            .map_err(|e| Error::Internal(e.to_string()))?;
        if obj.is_instance(&class).map_err(|e| Error::Internal(e.to_string()))? {
            let spec = obj.call_method0("_spec")?;
            let (sampler, name) = crate::scenario::sampler_spec(&spec)?;
            return Ok(World::Sampled(sampler, name));
        }
        Ok(World::Fixed(crate::scenario::scenario_arg(obj, "scenario", dt, duration)?))
    }

    fn name(&self) -> &str {
        match self {
            World::Fixed(s) => s.name(),
            World::Sampled(_, name) => name,
        }
    }
}

/// Most runs in one call (the results alone are then ~0.5 GB).
pub const MAX_RUNS: usize = 1_000_000;

/// `seeds`: one int or a sequence of ints.
fn seeds(obj: &Bound<'_, PyAny>) -> Result<Vec<u64>, Error> {
    if obj.is_instance_of::<pyo3::types::PyInt>() || obj.extract::<u64>().is_ok() {
        return Ok(vec![args::seed("seeds", obj)?]);
    }
    if obj.is_instance_of::<PyString>() {
        return Err(Error::Arg(format!("seeds must be an int or a sequence of ints, got {}", args::show(obj))));
    }
    let iter = obj
        .try_iter()
        .map_err(|_| Error::Arg(format!("seeds must be an int or a sequence of ints, got {}", args::show(obj))))?;
    let mut out = Vec::new();
    for (i, item) in iter.enumerate() {
        let item = item.map_err(|e| Error::Arg(format!("seeds could not be read: {e}")))?;
        out.push(args::seed(&format!("seeds[{i}]"), &item)?);
        if out.len() > MAX_RUNS {
            return Err(Error::Arg(format!("seeds must have at most {MAX_RUNS} entries")));
        }
    }
    Ok(out)
}

/// Runs `controller` on `scenario` once per (seed, inertia scale) pair; see
/// `qtra.simulate_many`.
#[pyfunction]
#[pyo3(signature = (controller, scenario, plant, dt, duration, seeds, inertia_scale, gains, threads, after, allocator=None, aircraft=None, model=None, dry_run=false))]
#[allow(clippy::too_many_arguments)]
pub fn simulate_many<'py>(
    py: Python<'py>,
    controller: &Bound<'py, PyAny>,
    scenario: &Bound<'py, PyAny>,
    plant: &Bound<'py, PyAny>,
    dt: &Bound<'py, PyAny>,
    duration: &Bound<'py, PyAny>,
    seeds: &Bound<'py, PyAny>,
    inertia_scale: &Bound<'py, PyAny>,
    gains: &Bound<'py, PyAny>,
    threads: &Bound<'py, PyAny>,
    after: &Bound<'py, PyAny>,
    allocator: Option<&Bound<'py, PyAny>>,
    aircraft: Option<&Bound<'py, PyAny>>,
    model: Option<&Bound<'py, PyAny>>,
    dry_run: bool,
) -> Result<BatchResult, Error> {
    guard(|| {
        let kind = controller_kind(controller)?;
        let plant = plant_kind(plant)?;
        let allocator = allocator_kind(allocator, plant)?;
        let zero = 0u64.into_pyobject(py).map_err(|e| Error::Internal(e.to_string()))?;
        let cfg = config(dt, duration, &zero.into_any())?;
        let seeds = self::seeds(seeds)?;
        let scales = if inertia_scale.is_none() {
            vec![1.0]
        } else {
            let (v, _) = args::vector("inertia_scale", inertia_scale)?;
            qtra_core::error::positive_all("inertia_scale", &v)?;
            v
        };
        let m = seeds.len().max(scales.len());
        for (name, len) in [("seeds", seeds.len()), ("inertia_scale", scales.len())] {
            if len == 0 {
                return Err(Error::Arg(format!("{name} must not be empty")));
            }
            if len != 1 && len != m {
                return Err(Error::Arg(format!(
                    "seeds and inertia_scale must have the same length (or length 1), got {} and {}",
                    seeds.len(),
                    scales.len()
                )));
            }
        }
        if m > MAX_RUNS {
            return Err(Error::Arg(format!("at most {MAX_RUNS} runs per call, got {m}")));
        }
        let after = args::real("after", after)?;
        qtra_core::error::non_negative("after", after)?;
        let threads = args::threads(threads)?;
        let gains = gains_for(kind, gains)?;
        let params = crate::aircraft::aircraft_arg("aircraft", aircraft, Params::default())?;
        let model = crate::aircraft::aircraft_arg("model", model, params)?.inertia;
        // The grid first, against this plant's dt limit (the aircraft's):
        // a qtra.Scenario's callables are evaluated on it.
        cfg.validate(AnyPlant::new(plant, &params, &Scenario::new(ScenarioKind::Step))?.max_dt())?;
        let world = World::of(scenario, cfg.dt, cfg.duration)?;
        let fixed = match &world {
            World::Fixed(s) => Some(s.get()),
            World::Sampled(..) => None,
        };
        let template = match (&world, &fixed) {
            (_, Some(s)) => *s,
            (World::Sampled(sampler, name), None) => Scenario { name, ..*sampler.template() },
            _ => return Err(Error::Internal("scenario".into())),
        };
        cfg.validate(AnyPlant::new(plant, &params, &template)?.max_dt())?;
        let seed_of = |i: usize| if seeds.len() == 1 { seeds[0] } else { seeds[i] };
        if let World::Sampled(sampler, _) = &world {
            // Every run's draw is checked here, so that the batch never meets
            // a refused one (a draw costs microseconds).
            for i in 0..m {
                sampler
                    .sample(seed_of(i))
                    .map_err(|e| Error::Arg(format!("scenario: the draw of seed {}: {e}", seed_of(i))))?;
            }
        }
        let scenario_of = |i: usize| -> Scenario<'_> {
            match &world {
                World::Sampled(sampler, name) => {
                    Scenario { name, ..sampler.sample(seed_of(i)).unwrap_or(*sampler.template()) }
                }
                World::Fixed(_) => template,
            }
        };
        if after >= cfg.duration {
            // An empty window would score every run a perfect 0.
            return Err(Error::Arg(format!("after must be < duration ({}), got {after}", cfg.duration)));
        }

        // `dry_run`: every argument checked as above, no run made — what the
        // distributed front (python/qtra/distributed.py) calls before it
        // dispatches a single chunk, so bad input fails once, here, naming
        // the argument by its index in the whole campaign.
        let m = if dry_run { 0 } else { m };
        let pick = |v: &[f64], i: usize| if v.len() == 1 { v[0] } else { v[i] };
        let spec = |i: usize| {
            let base = scenario_of(i);
            RunSpec {
                scenario: Scenario { plant_inertia_scale: base.plant_inertia_scale * pick(&scales, i), ..base },
                config: qtra_core::closed_loop::SimConfig { seed: seed_of(i), ..cfg },
            }
        };
        let results: Vec<RunSummary> = py
            .detach(|| match (plant, allocator) {
                // The batch engine's lanes (the scalar loop's bits, run for run).
                (PlantKind::Nominal, None) => run_nominal_batch(&gains, &model, &params, m, spec, after, threads),
                _ => run_batch(
                    || gains.build(&model),
                    &params,
                    m,
                    spec,
                    |p, s| qtra_alloc::plant(plant, allocator, p, s),
                    after,
                    threads,
                ),
            })
            .map_err(|e| match e {
                BatchError::Input(e) => Error::Core(e),
                BatchError::ThreadPool(m) => Error::Internal(format!("thread pool: {m}")),
            })?;

        let internal = |e: PyErr| Error::Internal(e.to_string());
        let metrics = PyDict::new(py);
        for (j, name) in NAMES.iter().enumerate().take(COUNT) {
            let flat: Vec<f64> = results.iter().flat_map(|r| r.metrics.values[j]).collect();
            metrics.set_item(*name, rows(py, flat, 3)?).map_err(internal)?;
        }
        let max_err: Vec<f64> = results.iter().flat_map(|r| r.max_error_after).collect();
        let seeds_full: Vec<u64> = (0..m).map(|i| if seeds.len() == 1 { seeds[0] } else { seeds[i] }).collect();
        let scales_full: Vec<f64> = (0..m).map(|i| pick(&scales, i)).collect();
        Ok(BatchResult {
            metrics: metrics.unbind(),
            max_error_after: rows(py, max_err, 3)?,
            seeds: read_only(PyArray::from_owned_array(py, Array1::from_vec(seeds_full)))?.unbind(),
            inertia_scale: read_only(PyArray::from_owned_array(py, Array1::from_vec(scales_full)))?.unbind(),
            after,
            controller: kind.name(),
            scenario: world.name().to_string(),
            plant: plant.name(),
        })
    })
}

/// M runs' results, row i for (seeds[i], inertia_scale[i]); every array
/// read-only.
#[pyclass(frozen, module = "qtra", name = "BatchResult")]
pub struct BatchResult {
    /// Metric name -> (M, 3) array.
    #[pyo3(get)]
    metrics: Py<PyDict>,
    /// max |e| over t ≥ `after`, rad, (M, 3), true state.
    #[pyo3(get)]
    max_error_after: Py<PyArray<f64, numpy::Ix2>>,
    /// Noise seed of each run, (M,).
    #[pyo3(get)]
    seeds: Py<PyArray<u64, numpy::Ix1>>,
    /// Plant inertia scale of each run (times the scenario's own), (M,).
    #[pyo3(get)]
    inertia_scale: Py<PyArray<f64, numpy::Ix1>>,
    /// Start of the window of `max_error_after`, s.
    #[pyo3(get)]
    after: f64,
    /// Controller name.
    #[pyo3(get)]
    controller: &'static str,
    /// Scenario name (a paper case's, a qtra.Scenario's or a sampler template's).
    #[pyo3(get)]
    scenario: String,
    /// Plant name.
    #[pyo3(get)]
    plant: &'static str,
}

impl BatchResult {
    /// The fields, by name: what pickling sends and `__eq__` compares.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("metrics", &self.metrics)?;
        d.set_item("max_error_after", &self.max_error_after)?;
        d.set_item("seeds", &self.seeds)?;
        d.set_item("inertia_scale", &self.inertia_scale)?;
        d.set_item("after", self.after)?;
        d.set_item("controller", self.controller)?;
        d.set_item("scenario", &self.scenario)?;
        d.set_item("plant", self.plant)?;
        Ok(d)
    }
}

#[pymethods]
impl BatchResult {
    /// The result a pickled state describes (see `crate::pickle`); also how
    /// `qtra.distributed` joins its chunks' results in run order. Every
    /// per-run array must have the same number of rows M.
    #[staticmethod]
    fn _from_state(state: &Bound<'_, PyDict>) -> Result<BatchResult, Error> {
        guard(|| {
            let py = state.py();
            let r = BatchResult {
                metrics: pickle::array_dict(state, "metrics", "a dict of (M, 3) float64 arrays")?,
                max_error_after: pickle::array(state, "max_error_after", "an (M, 3) float64 array")?,
                seeds: pickle::array(state, "seeds", "an (M,) uint64 array")?,
                inertia_scale: pickle::array(state, "inertia_scale", "an (M,) float64 array")?,
                after: pickle::take(state, "after", "a float")?,
                controller: pickle::name(state, "controller", &crate::sim::controller_names())?,
                scenario: pickle::take(state, "scenario", "a str")?,
                plant: pickle::name(state, "plant", &crate::sim::plant_names())?,
            };
            let m = r.__len__(py);
            let rows = |a: &Bound<'_, PyAny>| {
                a.cast::<numpy::PyUntypedArray>().ok().map(|a| numpy::PyUntypedArrayMethods::shape(a).to_vec())
            };
            let mut shapes = vec![("['max_error_after']".to_string(), rows(r.max_error_after.bind(py).as_any()))];
            shapes.push(("['inertia_scale']".to_string(), rows(r.inertia_scale.bind(py).as_any())));
            for (k, v) in r.metrics.bind(py).iter() {
                shapes.push((format!("['metrics'][{}]", args::repr(&k)), rows(&v)));
            }
            for (what, shape) in shapes {
                let ok = match shape.as_deref() {
                    Some([n]) => what == "['inertia_scale']" && *n == m,
                    Some([n, 3]) => what != "['inertia_scale']" && *n == m,
                    _ => false,
                };
                if !ok {
                    return Err(Error::Arg(format!(
                        "state{what} must have {m} rows (one per seed) and the shape of its field, got shape {shape:?}"
                    )));
                }
            }
            Ok(r)
        })
    }

    /// Pickles as `(BatchResult._from_state, (fields,))`; the arrays travel as
    /// numpy arrays (out-of-band under protocol 5, as Ray sends them).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyDict>,))> {
        Ok((slf.get_type().getattr("_from_state")?, (slf.get().state(slf.py())?,)))
    }

    /// The same record: every field equal, arrays bit for bit (`crate::pickle::same`).
    fn __eq__<'py>(&self, py: Python<'py>, other: &Bound<'py, PyAny>) -> PyResult<Py<PyAny>> {
        let states = match other.cast::<BatchResult>() {
            Ok(o) => Some((self.state(py)?, o.get().state(py)?)),
            Err(_) => None,
        };
        pickle::eq_answer(py, states)
    }

    /// Number of runs M.
    fn __len__(&self, py: Python<'_>) -> usize {
        numpy::PyUntypedArrayMethods::len(self.seeds.bind(py))
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "BatchResult(controller={:?}, scenario={:?}, plant={:?}, runs={}, after={})",
            self.controller,
            self.scenario,
            self.plant,
            self.__len__(py),
            self.after
        )
    }
}
