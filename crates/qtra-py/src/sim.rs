//! `simulate`: one closed-loop run (`docs/MODEL.md` §4) through
//! [`qtra_core::runner::run`], its records handed to numpy without a copy.

use numpy::ndarray::{Array1, Array2};
use numpy::PyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use qtra_alloc::AllocatorKind;
use qtra_core::allocation::AllocStatus;
use qtra_core::closed_loop::{SimConfig, Simulation, Sink};
use qtra_core::controller::{AnyGains, ControllerKind, ParamSet};
use qtra_core::metrics::MetricsAccumulator;
use qtra_core::params::{Inertia, Params};
use qtra_core::plant::{AnyPlant, Plant, PlantKind};
use qtra_core::runner::{run_into, Trajectory};
use qtra_core::scenario::{Scenario, ScenarioKind};
use qtra_sim::OwnedScenario;

use crate::args;
use crate::error::{guard, Error};
use crate::pickle;
use crate::pool;

/// The longest recorded run, in samples: a recorded sample costs about 300
/// bytes, so this caps one `simulate` at ~3 GB instead of letting a long
/// `duration` exhaust memory. `simulate_many` records nothing and has no cap.
pub const MAX_RECORDED_SAMPLES: f64 = 1e7;

/// `ControllerKind::ALL`'s names: the order of `qtra.CONTROLLERS`.
pub fn controller_names() -> Vec<&'static str> {
    ControllerKind::ALL.iter().map(|k| k.name()).collect()
}

/// `ScenarioKind::ALL`'s names: the order of `qtra.SCENARIOS`.
pub fn scenario_names() -> Vec<&'static str> {
    ScenarioKind::ALL.iter().map(|k| k.name()).collect()
}

/// The plants `plant=` accepts.
pub fn plant_names() -> Vec<&'static str> {
    PlantKind::ALL.iter().map(|k| k.name()).collect()
}

/// The allocators `allocator=` accepts.
pub fn allocator_names() -> Vec<&'static str> {
    AllocatorKind::ALL.iter().map(|k| k.name()).collect()
}

/// `AllocStatus` codes of `SimResult.allocation_status`, by index.
pub const ALLOC_STATUS: [AllocStatus; 3] = [AllocStatus::Solved, AllocStatus::Saturated, AllocStatus::Fallback];

pub(crate) fn tuple<'py>(py: Python<'py>, names: Vec<&'static str>) -> PyResult<Bound<'py, PyTuple>> {
    PyTuple::new(py, names)
}

/// The controller of a Python name.
pub fn controller_kind(obj: &Bound<'_, PyAny>) -> Result<ControllerKind, Error> {
    let names = controller_names();
    let name = args::choice("controller", obj, &names)?;
    Ok(ControllerKind::from_name(name).expect("name taken from ControllerKind::ALL"))
}

/// The plant of a Python name.
pub fn plant_kind(obj: &Bound<'_, PyAny>) -> Result<PlantKind, Error> {
    let name = args::choice("plant", obj, &plant_names())?;
    Ok(PlantKind::from_name(name).expect("name taken from PlantKind::ALL"))
}

/// The `allocator=` argument for `plant`: `None` (the rigid body flies the
/// fast allocator) or a name of [`allocator_names`]; the nominal plant has no
/// rotors and takes none.
pub fn allocator_kind(obj: Option<&Bound<'_, PyAny>>, plant: PlantKind) -> Result<Option<AllocatorKind>, Error> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(None) };
    let name = args::choice("allocator", obj, &allocator_names())?;
    if plant == PlantKind::Nominal {
        return Err(Error::Arg(format!(
            "allocator must be None on plant \"nominal\", which has no rotors, got {}; \
             allocators fly plant=\"rigid_body\"",
            args::repr(obj)
        )));
    }
    Ok(AllocatorKind::from_name(name))
}

/// The project's shipped parameter set of `kind` (`gains=None`): the tuned
/// set of `qtra-shipped` where tuning exists, else the core's defaults.
pub fn shipped(kind: ControllerKind) -> AnyGains {
    qtra_tune::shipped_gains(kind)
}

/// The shipped gains of `kind` overridden by the entries of a `gains` dict,
/// then validated; messages name the key and the value.
pub fn gains_for(kind: ControllerKind, gains: &Bound<'_, PyAny>) -> Result<AnyGains, Error> {
    let mut g = shipped(kind);
    if gains.is_none() {
        return Ok(g);
    }
    let Ok(dict) = gains.cast::<PyDict>() else {
        return Err(Error::Arg(format!("gains must be None or a dict of key -> values, got {}", args::show(gains))));
    };
    for (key, value) in dict.iter() {
        let Ok(k) = key.extract::<String>() else {
            return Err(Error::Arg(format!("gains keys must be str, got {}", args::show(&key))));
        };
        let name = format!("gains[{k:?}]");
        let (values, shape) = args::vector(&name, &value)?;
        let Some(param) = g.params().iter().find(|p| p.name == k) else {
            return Err(Error::Arg(format!(
                "unknown gains key {} for {}; expected one of: {}",
                args::repr(&key),
                kind.name(),
                g.key_list()
            )));
        };
        // Flat (n,) or the key's declared shape (the RBF arrays): anything
        // else is a mistake worth a message, even with the right number of
        // values.
        let n = param.len();
        let api = api_shape(param);
        if shape != [n] && shape != api {
            let dims = |d: &[usize]| match d {
                [one] => format!("({one},)"),
                _ => format!("({})", d.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", ")),
            };
            let want = if api.len() > 1 { format!("{} or ({n},)", dims(&api)) } else { format!("({n},)") };
            return Err(Error::Arg(format!(
                "{name} must have shape {want}, got shape {} ({} values): {}",
                dims(&shape),
                values.len(),
                args::show(&value)
            )));
        }
        g.set(&k, &values).map_err(Error::Core)?;
    }
    g.validate().map_err(gains_context)?;
    Ok(g)
}

/// A gains validation error with the dict's spelling of the key.
fn gains_context(e: qtra_core::Error) -> Error {
    match e {
        qtra_core::Error::Invalid { arg, index: Some(i), rule, value } => {
            Error::Arg(format!("gains[{arg:?}][{i}] must be {rule}, got {value}"))
        }
        qtra_core::Error::Invalid { arg, index: None, rule, value } => {
            Error::Arg(format!("gains[{arg:?}] must be {rule}, got {value}"))
        }
        other => Error::Core(other),
    }
}

/// The array shape a gains key is shown with: its declared shape (per-channel
/// vectors (3,), the RBF centres (3, H, 2), widths and weights (3, H)); a
/// scalar parameter as (1,). Any shape with the same number of values is
/// accepted on input.
pub fn api_shape(param: &qtra_core::controller::Param) -> Vec<usize> {
    if param.shape.is_empty() {
        vec![1]
    } else {
        param.shape.to_vec()
    }
}

/// The gains as a dict of key -> numpy array, in their API shapes.
pub fn gains_dict<'py>(py: Python<'py>, g: &AnyGains) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (i, p) in g.params().iter().enumerate() {
        let a = numpy::ndarray::ArrayD::from_shape_vec(api_shape(p), g.values(i).to_vec())
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        d.set_item(p.name, PyArray::from_owned_array(py, a))?;
    }
    Ok(d)
}

/// Run length and step, checked by the core; plus the binding's memory cap.
pub fn config(dt: &Bound<'_, PyAny>, duration: &Bound<'_, PyAny>, seed: &Bound<'_, PyAny>) -> Result<SimConfig, Error> {
    let config = SimConfig {
        dt: args::real("dt", dt)?,
        duration: args::real("duration", duration)?,
        seed: args::seed("seed", seed)?,
    };
    Ok(config)
}

/// Everything one run needs, validated, ready to leave the GIL.
pub struct Job {
    /// The controller's name (`SimResult.controller`, the log).
    pub controller: &'static str,
    /// A built-in controller's parameters; `None` for a Python controller.
    pub gains: Option<AnyGains>,
    /// The case, owning any tables.
    pub scenario: OwnedScenario,
    /// The aircraft flown (the plant).
    pub params: Params,
    /// The inertia the controller believes (`model=`; the aircraft's by default).
    pub model: Inertia,
    /// dt, duration, seed.
    pub config: SimConfig,
    /// Which plant.
    pub plant: PlantKind,
    /// The rigid body's allocator (`None`: the fast allocator).
    pub allocator: Option<AllocatorKind>,
}

/// A path argument (`str` or `os.PathLike`).
fn path_arg(arg: &str, obj: &Bound<'_, PyAny>) -> Result<std::path::PathBuf, Error> {
    obj.extract::<std::path::PathBuf>()
        .map_err(|_| Error::Arg(format!("{arg} must be a path (str or os.PathLike), got {}", args::show(obj))))
}

/// The MCAP log of `simulate(log=...)`: the file is created before the run,
/// so that an unwritable path is refused without simulating.
fn log_file(log: &Bound<'_, PyAny>) -> Result<Option<std::fs::File>, Error> {
    if log.is_none() {
        return Ok(None);
    }
    let path = path_arg("log", log)?;
    let file = std::fs::File::create(&path).map_err(|source| Error::Io {
        context: "log: cannot create the MCAP file".into(),
        path: Some(path.clone()),
        source,
    })?;
    Ok(Some(file))
}

/// `log_encoding`: `"json"` (default) or `"cdr"`.
fn log_encoding_arg(obj: Option<&Bound<'_, PyAny>>) -> Result<qtra_mcap::Encoding, Error> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok(qtra_mcap::Encoding::default()) };
    let bad = || Error::Arg(format!("log_encoding must be one of \"json\", \"cdr\", got {}", args::show(obj)));
    let name: String = obj.extract().map_err(|_| bad())?;
    qtra_mcap::Encoding::from_name(&name).map_err(|_| bad())
}

/// Writes the finished run to `file` (GIL released). A failure here (a full
/// disk…) does not lose the run: it becomes a `RuntimeWarning` and the
/// results are returned; the file keeps every chunk written before it.
fn write_log(
    py: Python<'_>,
    file: std::fs::File,
    traj: &Trajectory,
    job: &Job,
    log: &Bound<'_, PyAny>,
    encoding: qtra_mcap::Encoding,
) -> PyResult<()> {
    let mut info = qtra_mcap::RunInfo::new(job.controller, job_scenario_name(job), job.plant.name(), &job.config);
    if let Some(g) = &job.gains {
        info = info.with_gains(g);
    }
    let options = qtra_mcap::WriterOptions { encoding, ..qtra_mcap::WriterOptions::default() };
    let written = py.detach(|| qtra_mcap::write_run_to(file, traj, &info, options));
    if let Err(e) = written {
        let msg = format!("log: the MCAP log {} was not completed: {e}; the results are returned", args::show(log));
        let msg = std::ffi::CString::new(msg).unwrap_or_default();
        let category = py.get_type::<pyo3::exceptions::PyRuntimeWarning>();
        PyErr::warn(py, category.as_any(), &msg, 1)?;
    }
    Ok(())
}

fn job_scenario_name(job: &Job) -> &str {
    job.scenario.name()
}

/// Reads a log written by `simulate(..., log=path)` back into a
/// `SimResult` (`qtra.read_log`).
#[pyfunction]
pub fn read_log<'py>(py: Python<'py>, path: &Bound<'py, PyAny>) -> Result<SimResult, Error> {
    guard(|| {
        let p = path_arg("path", path)?;
        let (traj, info) =
            py.detach(|| qtra_mcap::read_run(&p)).map_err(|e| Error::log("path", &args::show(path), e))?;
        let bad =
            |what: &str, v: &str| Error::Arg(format!("path {}: unknown {what} {v:?} in the log", args::show(path)));
        // A paper case's name, or a qtra.Scenario's (only the name is kept).
        let scenario = match Scenario::by_name(&info.scenario) {
            Some(s) => OwnedScenario::from(s),
            None => {
                let mut o = OwnedScenario::from(Scenario::new(ScenarioKind::Step));
                o.set_name(info.scenario.clone());
                o
            }
        };
        let plant = PlantKind::from_name(&info.plant).ok_or_else(|| bad("plant", &info.plant))?;
        let (controller, gains) = if info.controller == crate::pyctl::NAME {
            (crate::pyctl::NAME, None)
        } else {
            let kind =
                ControllerKind::from_name(&info.controller).ok_or_else(|| bad("controller", &info.controller))?;
            let mut gains = AnyGains::default_for(kind);
            for (k, v) in &info.gains {
                gains.set(k, v)?;
            }
            (kind.name(), Some(gains))
        };
        let job = Job {
            controller,
            gains,
            scenario,
            params: Params::default(),
            model: Params::default().inertia,
            config: info.config(),
            plant,
            allocator: None,
        };
        SimResult::new(py, traj, &job)
    })
}

/// What `simulate(controller=...)` flies.
enum ControllerArg<'py> {
    /// A built-in controller by name.
    Builtin(ControllerKind),
    /// A Python controller: its `update` and `reset`.
    Python(Bound<'py, PyAny>, Option<Bound<'py, PyAny>>),
}

/// A name from `qtra.CONTROLLERS`, or a Python controller ([`crate::pyctl`]).
fn controller_arg<'py>(obj: &Bound<'py, PyAny>) -> Result<ControllerArg<'py>, Error> {
    if obj.is_instance_of::<pyo3::types::PyString>() {
        return Ok(ControllerArg::Builtin(controller_kind(obj)?));
    }
    match crate::pyctl::resolve(obj) {
        Some((update, reset)) => Ok(ControllerArg::Python(update, reset)),
        None => Err(Error::Arg(format!(
            "controller must be a name, one of: {}; or a Python controller (an object with \
             update(t, measured, reference), or a callable with that signature); got {}",
            controller_names().join(", "),
            args::show(obj)
        ))),
    }
}

/// One closed-loop run; the arguments are those of `qtra.simulate`
/// (`docs/API.md`), all passed explicitly by the typed Python wrapper
/// (`faults`, beyond docs/API.md, see [`crate::faults`]).
#[pyfunction]
#[pyo3(signature = (controller, scenario, plant, dt, duration, seed, gains, log, faults=None, log_encoding=None, allocator=None, aircraft=None, model=None))]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    controller: &Bound<'py, PyAny>,
    scenario: &Bound<'py, PyAny>,
    plant: &Bound<'py, PyAny>,
    dt: &Bound<'py, PyAny>,
    duration: &Bound<'py, PyAny>,
    seed: &Bound<'py, PyAny>,
    gains: &Bound<'py, PyAny>,
    log: &Bound<'py, PyAny>,
    faults: Option<&Bound<'py, PyAny>>,
    log_encoding: Option<&Bound<'py, PyAny>>,
    allocator: Option<&Bound<'py, PyAny>>,
    aircraft: Option<&Bound<'py, PyAny>>,
    model: Option<&Bound<'py, PyAny>>,
) -> Result<SimResult, Error> {
    guard(|| {
        let encoding = log_encoding_arg(log_encoding)?;
        let law = controller_arg(controller)?;
        let plant = plant_kind(plant)?;
        let allocator = allocator_kind(allocator, plant)?;
        let config = config(dt, duration, seed)?;
        let params = crate::aircraft::aircraft_arg("aircraft", aircraft, Params::default())?;
        // The grid first, against this plant's dt limit (which depends on
        // the aircraft only): a qtra.Scenario's callables are evaluated on it.
        config.validate(AnyPlant::new(plant, &params, &Scenario::new(ScenarioKind::Step))?.max_dt())?;
        if (config.duration / config.dt).round() > MAX_RECORDED_SAMPLES {
            return Err(too_long(&config));
        }
        let scenario = crate::scenario::scenario_arg(scenario, "scenario", config.dt, config.duration)?;
        let (name, gains) = match &law {
            ControllerArg::Builtin(kind) => (kind.name(), Some(gains_for(*kind, gains)?)),
            ControllerArg::Python(..) if !gains.is_none() => {
                return Err(Error::Arg(format!(
                    "gains apply to the built-in controllers only; a Python controller keeps its own, got gains={}",
                    args::show(gains)
                )))
            }
            ControllerArg::Python(..) => (crate::pyctl::NAME, None),
        };
        let model = crate::aircraft::aircraft_arg("model", model, params)?.inertia;
        let mut job = Job { controller: name, gains, scenario, params, model, config, plant, allocator };
        if let Some(f) = faults {
            crate::faults::apply(f, job.config.dt, job.config.duration, job.scenario.base_mut())?;
        }
        // Again with the scenario's own plant (its inertia scale), before
        // anything is allocated.
        job.config.validate(AnyPlant::new(plant, &job.params, &job.scenario.get())?.max_dt())?;
        let log_file = log_file(log)?;
        let traj = match law {
            ControllerArg::Builtin(_) => py.detach(|| run_job(&job))?,
            ControllerArg::Python(update, reset) => run_python(py, update, reset, &job)?,
        };
        if let Some(file) = log_file {
            write_log(py, file, &traj, &job, log, encoding)?;
        }
        SimResult::new(py, traj, &job)
    })
}

/// The refusal of a run longer than [`MAX_RECORDED_SAMPLES`].
fn too_long(config: &SimConfig) -> Error {
    let n = (config.duration / config.dt).round();
    Error::Arg(format!(
        "duration/dt must be <= 1e7 recorded samples, got duration={} dt={} ({n:.0} samples); \
         use simulate_many for metrics-only long runs",
        config.duration, config.dt
    ))
}

/// The run of a built-in controller, GIL released.
fn run_job(job: &Job) -> Result<Trajectory, qtra_core::Error> {
    let gains = job.gains.ok_or(qtra_core::Error::UnknownName { arg: "controller", expected: "a built-in" })?;
    let controller = gains.build(&job.model)?;
    let scenario = job.scenario.get();
    let plant = qtra_alloc::plant(job.plant, job.allocator, &job.params, &scenario)?;
    run_into(controller, plant, &scenario, &job.params, job.config, recording)
}

/// An empty trajectory of `n` samples over recycled buffers ([`pool`]).
fn recording(n: usize) -> Trajectory {
    Trajectory::with_buffers(n, pool::take)
}

/// The run of a Python controller, GIL held; stops at the first step whose
/// call failed and returns that failure.
fn run_python<'py>(
    py: Python<'py>,
    update: Bound<'py, PyAny>,
    reset: Option<Bound<'py, PyAny>>,
    job: &Job,
) -> Result<Trajectory, Error> {
    let controller = crate::pyctl::PyController::new(py, update, reset)?;
    let scenario = job.scenario.get();
    let plant = qtra_alloc::plant(job.plant, job.allocator, &job.params, &scenario)?;
    let mut sim = Simulation::new(controller, plant, scenario, &job.params, job.config)?;
    let n = sim.steps();
    let mut sink = (recording(n), MetricsAccumulator::new(&scenario, job.config.dt, n));
    while let Some(sample) = sim.step() {
        if let Some(e) = sim.controller().take_error() {
            return Err(e);
        }
        sink.record(&sample);
    }
    let (mut traj, metrics) = sink;
    traj.metrics = Some(metrics.finish());
    Ok(traj)
}

/// The shipped parameters of a controller, as `simulate(gains=None)` uses
/// them: a dict of key -> numpy array.
#[pyfunction]
pub fn default_gains<'py>(py: Python<'py>, controller: &Bound<'py, PyAny>) -> Result<Bound<'py, PyDict>, Error> {
    guard(|| {
        let kind = controller_kind(controller)?;
        gains_dict(py, &shipped(kind)).map_err(|e| Error::Internal(e.to_string()))
    })
}

/// How the shipped gains were tuned (`crates/qtra-shipped/tuned.json`'s
/// header): `command`, `method`, `seed`, `evaluations`, `particles`,
/// `communities`, `scenarios` and `plants` — what `qtra reproduce --tune`
/// re-runs.
#[pyfunction]
pub fn shipped_tuning<'py>(py: Python<'py>) -> Result<Bound<'py, PyDict>, Error> {
    guard(|| {
        let f = qtra_tune::shipped::shipped();
        let d = PyDict::new(py);
        let internal = |e: PyErr| Error::Internal(e.to_string());
        d.set_item("command", &f.command).map_err(internal)?;
        d.set_item("method", &f.method).map_err(internal)?;
        d.set_item("seed", f.seed).map_err(internal)?;
        d.set_item("evaluations", f.evaluations).map_err(internal)?;
        d.set_item("particles", f.particles).map_err(internal)?;
        d.set_item("communities", f.communities).map_err(internal)?;
        d.set_item("scenarios", PyTuple::new(py, &f.scenarios).map_err(internal)?).map_err(internal)?;
        d.set_item("plants", PyTuple::new(py, &f.plants).map_err(internal)?).map_err(internal)?;
        Ok(d)
    })
}

/// A controller's declared parameters (the registry's table), in key order:
/// a list of dicts with `name`, `shape`, `unit`, `rule`, `search` (`None` or
/// a dict with `scale` and `ranges`) and `doc`.
#[pyfunction]
pub fn gain_parameters<'py>(py: Python<'py>, controller: &Bound<'py, PyAny>) -> Result<Bound<'py, PyList>, Error> {
    guard(|| {
        let kind = controller_kind(controller)?;
        let internal = |e: PyErr| Error::Internal(e.to_string());
        let out = PyList::empty(py);
        for p in kind.params() {
            let d = PyDict::new(py);
            d.set_item("name", p.name).map_err(internal)?;
            d.set_item("shape", PyTuple::new(py, api_shape(p)).map_err(internal)?).map_err(internal)?;
            d.set_item("unit", p.unit).map_err(internal)?;
            d.set_item("rule", p.rule.phrase()).map_err(internal)?;
            match p.search {
                None => d.set_item("search", py.None()).map_err(internal)?,
                Some(s) => {
                    let sd = PyDict::new(py);
                    let scale = match s.scale {
                        qtra_core::controller::Scale::Log => "log",
                        qtra_core::controller::Scale::Linear => "linear",
                    };
                    sd.set_item("scale", scale).map_err(internal)?;
                    sd.set_item("ranges", s.ranges.to_vec()).map_err(internal)?;
                    d.set_item("search", sd).map_err(internal)?;
                }
            }
            d.set_item("doc", p.doc.trim()).map_err(internal)?;
            out.append(d).map_err(internal)?;
        }
        Ok(out)
    })
}

/// `a` made read-only (`flags.writeable = False`): a result is a record of
/// the run, and these arrays are views of its buffers, so an in-place write
/// would silently change what every later reader sees (docs/API.md).
pub fn read_only<'py, T, D>(a: Bound<'py, PyArray<T, D>>) -> Result<Bound<'py, PyArray<T, D>>, Error> {
    a.getattr("flags")
        .and_then(|f| f.setattr("writeable", false))
        .map_err(|e| Error::Internal(format!("cannot make a result array read-only: {e}")))?;
    Ok(a)
}

/// A read-only `(n,)` array over `v` (no copy).
fn col<T: numpy::Element>(py: Python<'_>, v: Vec<T>) -> Result<Py<PyArray<T, numpy::Ix1>>, Error> {
    Ok(read_only(PyArray::from_owned_array(py, Array1::from_vec(v)))?.unbind())
}

/// A read-only `(n, w)` row-major array over `v` (no copy).
pub fn rows<T: numpy::Element>(py: Python<'_>, v: Vec<T>, w: usize) -> Result<Py<PyArray<T, numpy::Ix2>>, Error> {
    let n = v.len() / w;
    let a = Array2::from_shape_vec((n, w), v).map_err(|e| Error::Internal(e.to_string()))?;
    Ok(read_only(PyArray::from_owned_array(py, a))?.unbind())
}

/// `d` with every array value made read-only (the gains a run flew with
/// are part of its record; `default_gains` hands out writable copies).
fn read_only_values<'py>(d: Bound<'py, PyDict>) -> Result<Bound<'py, PyDict>, Error> {
    for v in d.values() {
        v.getattr("flags")
            .and_then(|f| f.setattr("writeable", false))
            .map_err(|e| Error::Internal(format!("cannot make a result array read-only: {e}")))?;
    }
    Ok(d)
}

/// The metrics as a dict name -> read-only (3,) array.
pub fn metrics_dict<'py>(py: Python<'py>, m: &qtra_core::metrics::Metrics) -> Result<Bound<'py, PyDict>, Error> {
    let d = PyDict::new(py);
    for (name, v) in m.iter() {
        d.set_item(name, read_only(PyArray::from_vec(py, v.to_vec()))?).map_err(|e| Error::Internal(e.to_string()))?;
    }
    Ok(d)
}

/// One closed-loop run: numpy arrays of N = round(duration/dt) samples,
/// recorded as in `docs/MODEL.md` §4 step 4, and the §7 metrics.
#[pyclass(frozen, module = "qtra", name = "SimResult")]
pub struct SimResult {
    /// t_k = k·dt, s, (N,).
    #[pyo3(get)]
    t: Py<PyArray<f64, numpy::Ix1>>,
    /// True state [φ, φ̇, θ, θ̇, ψ, ψ̇], (N, 6).
    #[pyo3(get)]
    state: Py<PyArray<f64, numpy::Ix2>>,
    /// What the controller saw (state + sensor noise), (N, 6).
    #[pyo3(get)]
    measured: Py<PyArray<f64, numpy::Ix2>>,
    /// [r, ṙ] interleaved like the state, (N, 6).
    #[pyo3(get)]
    reference: Py<PyArray<f64, numpy::Ix2>>,
    /// Applied (clamped) torque, N·m, (N, 3).
    #[pyo3(get)]
    control: Py<PyArray<f64, numpy::Ix2>>,
    /// Sliding variable s (NaN without one), (N, 3).
    #[pyo3(get)]
    sliding: Py<PyArray<f64, numpy::Ix2>>,
    /// ṡ estimate (NaN without one), (N, 3).
    #[pyo3(get)]
    sliding_rate: Py<PyArray<f64, numpy::Ix2>>,
    /// μ_N (NaN without one), (N, 3).
    #[pyo3(get)]
    mu: Py<PyArray<f64, numpy::Ix2>>,
    /// Integrator state (NaN without one), (N, 3).
    #[pyo3(get)]
    integrator: Py<PyArray<f64, numpy::Ix2>>,
    /// Controller fault flag, (N,).
    #[pyo3(get)]
    fault: Py<PyArray<bool, numpy::Ix1>>,
    /// The command hit a torque limit, per channel, (N, 3).
    #[pyo3(get)]
    saturated: Py<PyArray<bool, numpy::Ix2>>,
    /// Rotor speeds at each step's start, rad/s, (N, 4); None without actuators.
    #[pyo3(get)]
    rotor_speed: Option<Py<PyArray<f64, numpy::Ix2>>>,
    /// Rotor tilts at each step's start, rad, (N, 4); None without actuators.
    #[pyo3(get)]
    tilt: Option<Py<PyArray<f64, numpy::Ix2>>>,
    /// Rotor speeds the allocator asked for over each step, rad/s, (N, 4):
    /// what was asked, not what a stuck or failed rotor got; None without
    /// actuators.
    #[pyo3(get)]
    rotor_speed_cmd: Option<Py<PyArray<f64, numpy::Ix2>>>,
    /// Tilts the allocator asked for over each step, rad, (N, 4) (as
    /// asked, like `rotor_speed_cmd`); None without actuators.
    #[pyo3(get)]
    tilt_cmd: Option<Py<PyArray<f64, numpy::Ix2>>>,
    /// Wrench [Fz, Mx, My, Mz] the allocation could not deliver, (N, 4); None without actuators.
    #[pyo3(get)]
    undelivered: Option<Py<PyArray<f64, numpy::Ix2>>>,
    /// Allocation status per sample as an index into `qtra.ALLOC_STATUS`, (N,); None without actuators.
    #[pyo3(get)]
    allocation_status: Option<Py<PyArray<u8, numpy::Ix1>>>,
    /// Metric name -> (3,) array (roll, pitch, yaw).
    #[pyo3(get)]
    metrics: Py<PyDict>,
    /// The parameters the controller ran with: key -> array.
    #[pyo3(get)]
    gains: Py<PyDict>,
    /// Controller name.
    #[pyo3(get)]
    controller: &'static str,
    /// Scenario name (a paper case's or a qtra.Scenario's `name`).
    #[pyo3(get)]
    scenario: String,
    /// Plant name.
    #[pyo3(get)]
    plant: &'static str,
    /// Step, s.
    #[pyo3(get)]
    dt: f64,
    /// Requested duration, s.
    #[pyo3(get)]
    duration: f64,
    /// Seed of the noise.
    #[pyo3(get)]
    seed: u64,
}

impl SimResult {
    fn new(py: Python<'_>, traj: Trajectory, job: &Job) -> Result<SimResult, Error> {
        let internal = |e: PyErr| Error::Internal(e.to_string());
        let has_actuators = !traj.allocation_status.is_empty();
        let quad = |v: Vec<f64>| -> Result<Option<Py<PyArray<f64, numpy::Ix2>>>, Error> {
            if has_actuators {
                pool::rows(py, v, 4).map(Some)
            } else {
                Ok(None)
            }
        };
        let status: Vec<u8> = traj
            .allocation_status
            .iter()
            .map(|s| ALLOC_STATUS.iter().position(|a| a == s).unwrap_or(u8::MAX as usize) as u8)
            .collect();
        let metrics = traj.metrics.ok_or_else(|| Error::Internal("run returned no metrics".into()))?;
        Ok(SimResult {
            t: pool::col(py, traj.t)?,
            state: pool::rows(py, traj.state, 6)?,
            measured: pool::rows(py, traj.measured, 6)?,
            reference: pool::rows(py, traj.reference, 6)?,
            control: pool::rows(py, traj.control, 3)?,
            sliding: pool::rows(py, traj.sliding, 3)?,
            sliding_rate: pool::rows(py, traj.sliding_rate, 3)?,
            mu: pool::rows(py, traj.mu, 3)?,
            integrator: pool::rows(py, traj.integrator, 3)?,
            fault: col(py, traj.fault)?,
            saturated: rows(py, traj.saturated, 3)?,
            rotor_speed: quad(traj.rotor_speed)?,
            tilt: quad(traj.tilt)?,
            rotor_speed_cmd: quad(traj.rotor_speed_cmd)?,
            tilt_cmd: quad(traj.tilt_cmd)?,
            undelivered: quad(traj.undelivered)?,
            allocation_status: if has_actuators { Some(col(py, status)?) } else { None },
            metrics: metrics_dict(py, &metrics)?.unbind(),
            gains: match &job.gains {
                Some(g) => read_only_values(gains_dict(py, g).map_err(internal)?)?.unbind(),
                None => PyDict::new(py).unbind(),
            },
            controller: job.controller,
            scenario: job.scenario.name().to_string(),
            plant: job.plant.name(),
            dt: job.config.dt,
            duration: job.config.duration,
            seed: job.config.seed,
        })
    }

    /// The fields, by name: what pickling sends and `__eq__` compares.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("t", &self.t)?;
        d.set_item("state", &self.state)?;
        d.set_item("measured", &self.measured)?;
        d.set_item("reference", &self.reference)?;
        d.set_item("control", &self.control)?;
        d.set_item("sliding", &self.sliding)?;
        d.set_item("sliding_rate", &self.sliding_rate)?;
        d.set_item("mu", &self.mu)?;
        d.set_item("integrator", &self.integrator)?;
        d.set_item("fault", &self.fault)?;
        d.set_item("saturated", &self.saturated)?;
        d.set_item("rotor_speed", &self.rotor_speed)?;
        d.set_item("tilt", &self.tilt)?;
        d.set_item("rotor_speed_cmd", &self.rotor_speed_cmd)?;
        d.set_item("tilt_cmd", &self.tilt_cmd)?;
        d.set_item("undelivered", &self.undelivered)?;
        d.set_item("allocation_status", &self.allocation_status)?;
        d.set_item("metrics", &self.metrics)?;
        d.set_item("gains", &self.gains)?;
        d.set_item("controller", self.controller)?;
        d.set_item("scenario", &self.scenario)?;
        d.set_item("plant", self.plant)?;
        d.set_item("dt", self.dt)?;
        d.set_item("duration", self.duration)?;
        d.set_item("seed", self.seed)?;
        Ok(d)
    }
}

#[pymethods]
impl SimResult {
    /// The result a pickled state describes (see `crate::pickle`). Every
    /// per-sample array must have the N rows of `t`.
    #[staticmethod]
    fn _from_state(state: &Bound<'_, PyDict>) -> Result<SimResult, Error> {
        guard(|| {
            let py = state.py();
            let mut controllers = controller_names();
            controllers.push(crate::pyctl::NAME);
            let r = SimResult {
                t: pickle::array(state, "t", "an (N,) float64 array")?,
                state: pickle::array(state, "state", "an (N, 6) float64 array")?,
                measured: pickle::array(state, "measured", "an (N, 6) float64 array")?,
                reference: pickle::array(state, "reference", "an (N, 6) float64 array")?,
                control: pickle::array(state, "control", "an (N, 3) float64 array")?,
                sliding: pickle::array(state, "sliding", "an (N, 3) float64 array")?,
                sliding_rate: pickle::array(state, "sliding_rate", "an (N, 3) float64 array")?,
                mu: pickle::array(state, "mu", "an (N, 3) float64 array")?,
                integrator: pickle::array(state, "integrator", "an (N, 3) float64 array")?,
                fault: pickle::array(state, "fault", "an (N,) bool array")?,
                saturated: pickle::array(state, "saturated", "an (N, 3) bool array")?,
                rotor_speed: pickle::opt_array(state, "rotor_speed", "an (N, 4) float64 array or None")?,
                tilt: pickle::opt_array(state, "tilt", "an (N, 4) float64 array or None")?,
                rotor_speed_cmd: pickle::opt_array(state, "rotor_speed_cmd", "an (N, 4) float64 array or None")?,
                tilt_cmd: pickle::opt_array(state, "tilt_cmd", "an (N, 4) float64 array or None")?,
                undelivered: pickle::opt_array(state, "undelivered", "an (N, 4) float64 array or None")?,
                allocation_status: pickle::opt_array(state, "allocation_status", "an (N,) uint8 array or None")?,
                metrics: pickle::array_dict(state, "metrics", "a dict of (3,) float64 arrays")?,
                gains: pickle::array_dict(state, "gains", "a dict of float64 arrays")?,
                controller: pickle::name(state, "controller", &controllers)?,
                scenario: pickle::take(state, "scenario", "a str")?,
                plant: pickle::name(state, "plant", &plant_names())?,
                dt: pickle::take(state, "dt", "a float")?,
                duration: pickle::take(state, "duration", "a float")?,
                seed: pickle::take(state, "seed", "an int in [0, 2**64)")?,
            };
            let n = r.__len__(py);
            let d = r.state(py).map_err(Error::Py)?;
            for (k, v) in d.iter() {
                if let Ok(a) = v.cast::<numpy::PyUntypedArray>() {
                    let rows = numpy::PyUntypedArrayMethods::shape(a).first().copied();
                    if rows != Some(n) {
                        return Err(Error::Arg(format!(
                            "state[{}] must have N = {n} rows (the length of state['t']), got shape {:?}",
                            args::repr(&k),
                            numpy::PyUntypedArrayMethods::shape(a)
                        )));
                    }
                }
            }
            Ok(r)
        })
    }

    /// Pickles as `(SimResult._from_state, (fields,))`; the arrays travel as
    /// numpy arrays (out-of-band under protocol 5, as Ray sends them).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyDict>,))> {
        Ok((slf.get_type().getattr("_from_state")?, (slf.get().state(slf.py())?,)))
    }

    /// The same record: every field equal, arrays bit for bit (`crate::pickle::same`).
    fn __eq__<'py>(&self, py: Python<'py>, other: &Bound<'py, PyAny>) -> PyResult<Py<PyAny>> {
        let states = match other.cast::<SimResult>() {
            Ok(o) => Some((self.state(py)?, o.get().state(py)?)),
            Err(_) => None,
        };
        crate::pickle::eq_answer(py, states)
    }

    /// Number of samples N.
    fn __len__(&self, py: Python<'_>) -> usize {
        numpy::PyUntypedArrayMethods::len(self.t.bind(py))
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "SimResult(controller={:?}, scenario={:?}, plant={:?}, dt={}, duration={}, seed={}, N={})",
            self.controller,
            self.scenario,
            self.plant,
            self.dt,
            self.duration,
            self.seed,
            self.__len__(py)
        )
    }
}
