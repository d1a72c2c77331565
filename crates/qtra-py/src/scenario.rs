//! `qtra.Scenario`'s native half: scenario specs (plain dicts that the
//! typed front `python/qtra/scenario.py` builds) to the core's
//! [`Scenario`] and back, the sampler, and the splines that put user
//! samples on the loop's grid.
//!
//! A spec is `{"name", "reference", "disturbance", "noise",
//! "inertia_scale", "initial_state"}`; a shape is `{"kind": ..., its
//! parameters}` with the names of `docs/API.md`; a table shape is
//! `{"kind": "table", "dt", "r", "rd", "rdd"}` ((N, 3) each) for the
//! reference and `{"kind": "table", "dt", "values"}` ((N, 3, 3): step,
//! stage t/t+h/2/t+h, channel) for a disturbance part. Callables and
//! samples never reach here: the front evaluates them on the run's grid.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

use qtra_core::scenario::{
    Disturbance, DisturbancePart, Field, Psi, RefSample, Reference, Scenario, ScenarioKind, SensorNoise, Stages,
    Turbulence, MULTISINE_MAX,
};
use qtra_core::{State, Vec3};
use qtra_sim::sampler::{Dist, Draw, ScenarioSampler, Target};
use qtra_sim::spline::{CubicSpline, QuinticHermite};
use qtra_sim::OwnedScenario;

use crate::args;
use crate::error::{guard, Error};

/// How a parameter is read and written.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    /// One number.
    Scalar,
    /// Three numbers (roll, pitch, yaw); a single number is broadcast.
    Channels,
}

/// The built-in reference shapes and their parameters, in the order of
/// `qtra.reference`'s constructors (the multisine's arrays and the ramp's
/// optional hold are handled apart).
const REFERENCE_FIELDS: &[(&str, &[(&str, Kind)])] = &[
    ("step", &[("target", Kind::Channels)]),
    ("ramp", &[("rate", Kind::Channels), ("start", Kind::Scalar)]),
    (
        "sine",
        &[
            ("amplitude", Kind::Channels),
            ("omega", Kind::Channels),
            ("phase", Kind::Channels),
            ("offset", Kind::Channels),
        ],
    ),
    ("multisine", &[("offset", Kind::Channels)]),
    (
        "chirp",
        &[
            ("amplitude", Kind::Channels),
            ("f0", Kind::Scalar),
            ("f1", Kind::Scalar),
            ("sweep", Kind::Scalar),
            ("offset", Kind::Channels),
        ],
    ),
    (
        "hybrid",
        &[
            ("a", Kind::Channels),
            ("b", Kind::Channels),
            ("c", Kind::Channels),
            ("w1", Kind::Scalar),
            ("w2", Kind::Scalar),
            ("tau", Kind::Scalar),
        ],
    ),
];

/// The built-in disturbance parts and their parameters (turbulence apart).
const DISTURBANCE_FIELDS: &[(&str, &[(&str, Kind)])] = &[
    ("paper", &[("a", Kind::Channels), ("omega", Kind::Scalar), ("b", Kind::Channels), ("t_b", Kind::Scalar)]),
    ("constant", &[("value", Kind::Channels)]),
    ("sine", &[("amplitude", Kind::Channels), ("omega", Kind::Channels), ("phase", Kind::Channels)]),
    ("gust", &[("start", Kind::Scalar), ("duration", Kind::Scalar), ("amplitude", Kind::Channels)]),
];

fn fields_of(
    table: &'static [(&'static str, &'static [(&'static str, Kind)])],
    kind: &str,
) -> Option<&'static [(&'static str, Kind)]> {
    table.iter().find(|(k, _)| *k == kind).map(|(_, f)| *f)
}

fn internal(e: PyErr) -> Error {
    Error::Internal(e.to_string())
}

/// `d[key]`, or an error naming `arg.key`.
fn item<'py>(d: &Bound<'py, PyDict>, arg: &str, key: &str) -> Result<Bound<'py, PyAny>, Error> {
    d.get_item(key).map_err(internal)?.ok_or_else(|| Error::Arg(format!("{arg} needs the parameter {key:?}")))
}

fn channels(arg: &str, obj: &Bound<'_, PyAny>) -> Result<Vec3, Error> {
    let (v, _) = args::vector(arg, obj)?;
    match v.len() {
        1 => Ok(Vec3::repeat(v[0])),
        3 => Ok(Vec3::new(v[0], v[1], v[2])),
        n => Err(Error::Arg(format!(
            "{arg} must be a number or 3 values (roll, pitch, yaw), got {n} values: {}",
            args::show(obj)
        ))),
    }
}

/// Checks that `d` has only `allowed` keys (and "kind").
fn only_keys(d: &Bound<'_, PyDict>, arg: &str, allowed: &[&str]) -> Result<(), Error> {
    for k in d.keys() {
        let k: String =
            k.extract().map_err(|_| Error::Arg(format!("{arg}'s keys must be str, got {}", args::show(&k))))?;
        if k != "kind" && !allowed.contains(&k.as_str()) {
            return Err(Error::Arg(format!("{arg} has no parameter {k:?}; expected: {}", allowed.join(", "))));
        }
    }
    Ok(())
}

fn kind_of(d: &Bound<'_, PyDict>, arg: &str) -> Result<String, Error> {
    item(d, arg, "kind")?.extract::<String>().map_err(|_| Error::Arg(format!("{arg}[\"kind\"] must be a str")))
}

fn as_dict<'py>(obj: &Bound<'py, PyAny>, arg: &str) -> Result<Bound<'py, PyDict>, Error> {
    obj.cast::<PyDict>()
        .cloned()
        .map_err(|_| Error::Arg(format!("{arg} must be a dict shape spec, got {}", args::show(obj))))
}

/// An (n, 3) array of rows (a table column, the multisine's components).
fn rows3(arg: &str, obj: &Bound<'_, PyAny>) -> Result<Vec<Vec3>, Error> {
    let (v, shape) = args::vector(arg, obj)?;
    let ok = matches!(shape.as_slice(), [_, 3]) || (shape.len() == 1 && shape[0] == 3);
    if !ok {
        return Err(Error::Arg(format!("{arg} must have shape (n, 3), got shape {shape:?}")));
    }
    Ok(v.chunks(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect())
}

/// A built-in reference shape of a spec.
fn reference_builtin(d: &Bound<'_, PyDict>, kind: &str) -> Result<Reference<'static>, Error> {
    let arg = "reference";
    let z = Vec3::zeros();
    let mut r = match kind {
        "step" => Reference::Step { target: z },
        "ramp" => Reference::Ramp { rate: z, start: 0.0, hold: None },
        "sine" => Reference::Sine { amplitude: z, omega: z, phase: z, offset: z },
        "multisine" => Reference::Multisine {
            count: 0,
            amplitude: [z; MULTISINE_MAX],
            omega: [z; MULTISINE_MAX],
            phase: [z; MULTISINE_MAX],
            offset: z,
        },
        "chirp" => Reference::Chirp { amplitude: z, f0: 0.0, f1: 0.0, sweep: 1.0, offset: z },
        "hybrid" => Reference::Hybrid { a: z, b: z, c: z, w1: 0.0, w2: 0.0, tau: 1.0 },
        other => {
            let names: Vec<&str> = REFERENCE_FIELDS.iter().map(|(k, _)| *k).collect();
            return Err(Error::Arg(format!(
                "unknown reference kind {other:?}; expected one of: {}, table",
                names.join(", ")
            )));
        }
    };
    let fields = fields_of(REFERENCE_FIELDS, kind).unwrap_or(&[]);
    let mut extra: Vec<&str> = fields.iter().map(|(n, _)| *n).collect();
    match kind {
        "ramp" => extra.push("hold"),
        "multisine" => extra.extend(["amplitude", "omega", "phase"]),
        _ => {}
    }
    only_keys(d, arg, &extra)?;
    // A shape's fields live in `r`; set them one by one through `field`.
    for (name, k) in fields {
        let obj = item(d, arg, name)?;
        let path = format!("{arg}.{name}");
        match (k, r.field(name)) {
            (Kind::Scalar, Some(Field::Scalar(v))) => *v = args::real(&path, &obj)?,
            (Kind::Channels, Some(Field::Channels(v))) => *v = channels(&path, &obj)?,
            _ => return Err(Error::Internal(format!("{path}: no such field"))),
        }
    }
    match &mut r {
        Reference::Ramp { hold, .. } => {
            if let Some(h) = d.get_item("hold").map_err(internal)?.filter(|h| !h.is_none()) {
                *hold = Some(channels("reference.hold", &h)?);
            }
        }
        Reference::Multisine { count, amplitude, omega, phase, .. } => {
            let a = rows3("reference.amplitude", &item(d, arg, "amplitude")?)?;
            let w = rows3("reference.omega", &item(d, arg, "omega")?)?;
            let p = rows3("reference.phase", &item(d, arg, "phase")?)?;
            if a.is_empty() || a.len() > MULTISINE_MAX {
                return Err(Error::Arg(format!(
                    "reference.amplitude must have 1 to {MULTISINE_MAX} components (rows), got {}",
                    a.len()
                )));
            }
            if w.len() != a.len() || p.len() != a.len() {
                return Err(Error::Arg(format!(
                    "reference.omega and reference.phase must have as many components as reference.amplitude ({}), got {} and {}",
                    a.len(),
                    w.len(),
                    p.len()
                )));
            }
            *count = a.len();
            amplitude[..a.len()].copy_from_slice(&a);
            omega[..a.len()].copy_from_slice(&w);
            phase[..a.len()].copy_from_slice(&p);
        }
        _ => {}
    }
    r.validate()?;
    Ok(r)
}

/// A built-in disturbance part of a spec (`arg` names it: `disturbance[1]`).
fn disturbance_builtin(d: &Bound<'_, PyDict>, kind: &str, arg: &str) -> Result<DisturbancePart<'static>, Error> {
    let z = Vec3::zeros();
    if kind == "turbulence" {
        only_keys(d, arg, &["sigma", "tau", "cutoff", "seed"])?;
        let sigma = channels(&format!("{arg}.sigma"), &item(d, arg, "sigma")?)?;
        let tau = args::real(&format!("{arg}.tau"), &item(d, arg, "tau")?)?;
        let cutoff = args::real(&format!("{arg}.cutoff"), &item(d, arg, "cutoff")?)?;
        let seed = args::seed(&format!("{arg}.seed"), &item(d, arg, "seed")?)?;
        return Ok(DisturbancePart::Turbulence(Turbulence::new(sigma, tau, cutoff, seed)?));
    }
    let mut p = match kind {
        "paper" => DisturbancePart::Paper(Psi { a: z, omega: 0.0, b: z, t_b: 0.0 }),
        "constant" => DisturbancePart::Constant(z),
        "sine" => DisturbancePart::Sine { amplitude: z, omega: z, phase: z },
        "gust" => DisturbancePart::Gust { start: 0.0, duration: 1.0, amplitude: z },
        other => {
            let names: Vec<&str> = DISTURBANCE_FIELDS.iter().map(|(k, _)| *k).collect();
            return Err(Error::Arg(format!(
                "unknown {arg} kind {other:?}; expected one of: {}, turbulence, table",
                names.join(", ")
            )));
        }
    };
    let fields = fields_of(DISTURBANCE_FIELDS, kind).unwrap_or(&[]);
    only_keys(d, arg, &fields.iter().map(|(n, _)| *n).collect::<Vec<_>>())?;
    for (name, k) in fields {
        let obj = item(d, arg, name)?;
        let path = format!("{arg}.{name}");
        match (k, p.field(name)) {
            (Kind::Scalar, Some(Field::Scalar(v))) => *v = args::real(&path, &obj)?,
            (Kind::Channels, Some(Field::Channels(v))) => *v = channels(&path, &obj)?,
            _ => return Err(Error::Internal(format!("{path}: no such field"))),
        }
    }
    p.validate()?;
    Ok(p)
}

/// A reference table: its control step and one sample per step.
type RefRows = (f64, Vec<RefSample>);

/// A reference of a spec: a built-in shape, or a table `(dt, samples)`.
fn reference_spec(obj: &Bound<'_, PyAny>) -> Result<(Reference<'static>, Option<RefRows>), Error> {
    let d = as_dict(obj, "reference")?;
    let kind = kind_of(&d, "reference")?;
    if kind != "table" {
        return Ok((reference_builtin(&d, &kind)?, None));
    }
    only_keys(&d, "reference", &["dt", "r", "rd", "rdd"])?;
    let dt = args::real("reference.dt", &item(&d, "reference", "dt")?)?;
    let r = rows3("reference.r", &item(&d, "reference", "r")?)?;
    let rd = rows3("reference.rd", &item(&d, "reference", "rd")?)?;
    let rdd = rows3("reference.rdd", &item(&d, "reference", "rdd")?)?;
    if rd.len() != r.len() || rdd.len() != r.len() {
        return Err(Error::Arg(format!(
            "reference table columns must have the same length, got r {}, rd {}, rdd {}",
            r.len(),
            rd.len(),
            rdd.len()
        )));
    }
    let samples = (0..r.len()).map(|k| RefSample { r: r[k], rd: rd[k], rdd: rdd[k] }).collect();
    // The base's own reference is unused under a table.
    Ok((Reference::Step { target: Vec3::zeros() }, Some((dt, samples))))
}

/// The owned scenario of a spec dict.
pub fn from_spec(obj: &Bound<'_, PyAny>) -> Result<OwnedScenario, Error> {
    let d = as_dict(obj, "scenario")?;
    let name = match d.get_item("name").map_err(internal)? {
        Some(n) if !n.is_none() => {
            n.extract::<String>().map_err(|_| Error::Arg(format!("name must be a str, got {}", args::show(&n))))?
        }
        _ => "custom".to_string(),
    };
    let (reference, table) = reference_spec(&item(&d, "scenario", "reference")?)?;
    let mut disturbance = Disturbance::NONE;
    let mut tables: Vec<(f64, Vec<Stages>)> = Vec::new();
    if let Some(parts) = d.get_item("disturbance").map_err(internal)?.filter(|p| !p.is_none()) {
        let list = parts
            .cast::<PyList>()
            .map_err(|_| Error::Arg(format!("disturbance must be a list of parts, got {}", args::show(&parts))))?;
        for (i, part) in list.iter().enumerate() {
            let arg = if list.len() == 1 { "disturbance".to_string() } else { format!("disturbance[{i}]") };
            let pd = as_dict(&part, &arg)?;
            let kind = kind_of(&pd, &arg)?;
            if kind == "table" {
                only_keys(&pd, &arg, &["dt", "values"])?;
                let dt = args::real(&format!("{arg}.dt"), &item(&pd, &arg, "dt")?)?;
                let values = item(&pd, &arg, "values")?;
                let (v, shape) = args::vector(&format!("{arg}.values"), &values)?;
                if !matches!(shape.as_slice(), [_, 3, 3]) {
                    return Err(Error::Arg(format!(
                        "{arg}.values must have shape (N, 3, 3) (step, stage, channel), got {shape:?}"
                    )));
                }
                let stages = v
                    .chunks(9)
                    .map(|c| [Vec3::new(c[0], c[1], c[2]), Vec3::new(c[3], c[4], c[5]), Vec3::new(c[6], c[7], c[8])])
                    .collect();
                tables.push((dt, stages));
            } else {
                disturbance = disturbance.plus(disturbance_builtin(&pd, &kind, &arg)?)?;
            }
        }
    }
    let noise = match d.get_item("noise").map_err(internal)? {
        Some(n) if !n.is_none() => {
            let sigma = args::real("noise", &n)?;
            qtra_core::error::non_negative("noise", sigma)?;
            (sigma > 0.0).then_some(SensorNoise { sigma, clip: 3.0 * sigma })
        }
        _ => None,
    };
    let scale = match d.get_item("inertia_scale").map_err(internal)? {
        Some(s) if !s.is_none() => args::real("inertia_scale", &s)?,
        _ => 1.0,
    };
    qtra_core::error::positive("inertia_scale", scale)?;
    let x0 = match d.get_item("initial_state").map_err(internal)? {
        Some(x) if !x.is_none() => {
            let (v, _) = args::vector("initial_state", &x)?;
            if v.len() != 6 {
                return Err(Error::Arg(format!(
                    "initial_state must have 6 values [φ, φ̇, θ, θ̇, ψ, ψ̇], got {}: {}",
                    v.len(),
                    args::show(&x)
                )));
            }
            qtra_core::error::finite_all("initial_state", &v)?;
            State::from_column_slice(&v)
        }
        _ => State::zeros(),
    };
    let base = Scenario {
        name: "custom",
        reference,
        noise,
        disturbance,
        plant_inertia_scale: scale,
        x0,
        sensor_fault: None,
        rotor_fault: None,
    };
    Ok(OwnedScenario::new(name, base, table, tables)?)
}

fn vec3_list(v: &Vec3) -> Vec<f64> {
    v.iter().copied().collect()
}

fn float_list<'py>(py: Python<'py>, v: Vec<f64>) -> Result<Bound<'py, PyAny>, Error> {
    Ok(v.into_pyobject(py).map_err(internal)?.into_any())
}

fn float<'py>(py: Python<'py>, v: f64) -> Bound<'py, PyAny> {
    pyo3::types::PyFloat::new(py, v).into_any()
}

/// A built-in reference's spec dict (every parameter, per-channel ones as
/// three floats): the canonical form of `qtra.Reference`.
fn reference_dict<'py>(py: Python<'py>, reference: &Reference<'_>) -> Result<Bound<'py, PyDict>, Error> {
    let r = PyDict::new(py);
    let set = |k: &str, v: Bound<'py, PyAny>| r.set_item(k, v).map_err(internal);
    let mut shape = *reference;
    set("kind", PyString::new(py, shape.kind_name()).into_any())?;
    for (name, _) in fields_of(REFERENCE_FIELDS, shape.kind_name()).unwrap_or(&[]) {
        match shape.field(name) {
            Some(Field::Scalar(v)) => set(name, float(py, *v))?,
            Some(Field::Channels(v)) => set(name, float_list(py, vec3_list(v))?)?,
            None => {}
        }
    }
    match shape {
        Reference::Ramp { hold, .. } => match hold {
            Some(h) => set("hold", float_list(py, vec3_list(&h))?)?,
            None => set("hold", py.None().into_bound(py))?,
        },
        Reference::Multisine { count, amplitude, omega, phase, .. } => {
            for (k, a) in [("amplitude", amplitude), ("omega", omega), ("phase", phase)] {
                let rows: Vec<Vec<f64>> = a[..count].iter().map(vec3_list).collect();
                set(k, rows.into_pyobject(py).map_err(internal)?.into_any())?;
            }
        }
        Reference::Table(_) => return Err(Error::Arg("a table reference has no built-in spec".into())),
        _ => {}
    }
    Ok(r)
}

/// A built-in disturbance part's spec dict (canonical, as [`reference_dict`]).
fn part_dict<'py>(py: Python<'py>, part: &DisturbancePart<'_>) -> Result<Bound<'py, PyDict>, Error> {
    let pd = PyDict::new(py);
    let set = |k: &str, v: Bound<'py, PyAny>| pd.set_item(k, v).map_err(internal);
    set("kind", PyString::new(py, part.kind_name()).into_any())?;
    match part {
        DisturbancePart::Turbulence(t) => {
            set("sigma", float_list(py, vec3_list(&t.sigma()))?)?;
            set("tau", float(py, t.tau()))?;
            set("cutoff", float(py, t.cutoff()))?;
            set("seed", pyo3::types::PyInt::new(py, t.seed()).into_any())?;
        }
        DisturbancePart::Table(_) => return Err(Error::Arg("a table disturbance has no built-in spec".into())),
        _ => {
            let mut q = *part;
            for (name, _) in fields_of(DISTURBANCE_FIELDS, part.kind_name()).unwrap_or(&[]) {
                match q.field(name) {
                    Some(Field::Scalar(v)) => set(name, float(py, *v))?,
                    Some(Field::Channels(v)) => set(name, float_list(py, vec3_list(v))?)?,
                    None => {}
                }
            }
        }
    }
    Ok(pd)
}

/// The spec dict of a built-in scenario (no tables): the inverse of
/// [`from_spec`], for sampled scenarios.
pub fn to_spec<'py>(py: Python<'py>, s: &Scenario<'_>) -> Result<Bound<'py, PyDict>, Error> {
    let d = PyDict::new(py);
    let set = |k: &str, v: Bound<'py, PyAny>| d.set_item(k, v).map_err(internal);
    set("name", PyString::new(py, s.name).into_any())?;
    set("reference", reference_dict(py, &s.reference)?.into_any())?;
    let parts = PyList::empty(py);
    for p in s.disturbance.parts() {
        parts.append(part_dict(py, p)?).map_err(internal)?;
    }
    set("disturbance", parts.into_any())?;
    set("noise", float(py, s.noise.map(|n| n.sigma).unwrap_or(0.0)))?;
    set("inertia_scale", float(py, s.plant_inertia_scale))?;
    set("initial_state", float_list(py, s.x0.iter().copied().collect())?)?;
    Ok(d)
}

/// `scenario=` of `simulate`, `simulate_many`, `TuningProblem`: a paper
/// case's name, or a `qtra.Scenario` resolved on the run's grid (`dt`,
/// `duration`).
pub fn scenario_arg(obj: &Bound<'_, PyAny>, arg: &str, dt: f64, duration: f64) -> Result<OwnedScenario, Error> {
    if obj.is_instance_of::<PyString>() {
        let names = crate::sim::scenario_names();
        let name = args::choice(arg, obj, &names)?;
        let kind = ScenarioKind::from_name(name).ok_or_else(|| Error::Internal("scenario name".into()))?;
        return Ok(Scenario::new(kind).into());
    }
    let py = obj.py();
    let class = py.import("qtra").and_then(|m| m.getattr("Scenario")).map_err(internal)?;
    if !obj.is_instance(&class).map_err(internal)? {
        return Err(Error::Arg(format!(
            "{arg} must be a name, one of: {}; or a qtra.Scenario; got {}",
            crate::sim::scenario_names().join(", "),
            args::show(obj)
        )));
    }
    let spec = obj.call_method1("_resolve", (dt, duration))?;
    from_spec(&spec)
}

/// Checks one shape spec (`what` = "reference" or "disturbance"), raising
/// `QtraError` naming the parameter, and returns its canonical form (every
/// parameter, per-channel ones as three floats); the front calls it at
/// construction.
#[pyfunction(name = "_check_shape")]
pub fn check_shape<'py>(py: Python<'py>, what: &str, spec: &Bound<'py, PyAny>) -> Result<Bound<'py, PyDict>, Error> {
    guard(|| {
        let d = as_dict(spec, what)?;
        let kind = kind_of(&d, what)?;
        match what {
            "reference" => reference_dict(py, &reference_builtin(&d, &kind)?),
            _ => part_dict(py, &disturbance_builtin(&d, &kind, what)?),
        }
    })
}

/// A distribution of a sampler spec: `{"kind": "uniform", "lo", "hi"}`…
fn dist_spec(obj: &Bound<'_, PyAny>, arg: &str) -> Result<(Dist, bool), Error> {
    let d = as_dict(obj, arg)?;
    let kind = kind_of(&d, arg)?;
    let real = |k: &str| -> Result<f64, Error> { args::real(&format!("{arg}.{k}"), &item(&d, arg, k)?) };
    let relative = match d.get_item("relative").map_err(internal)? {
        Some(r) => r.extract::<bool>().map_err(|_| Error::Arg(format!("{arg}.relative must be a bool")))?,
        None => false,
    };
    let dist = match kind.as_str() {
        "fixed" => Dist::Fixed(real("value")?),
        "uniform" => Dist::Uniform { lo: real("lo")?, hi: real("hi")? },
        "normal" => Dist::Normal { mean: real("mean")?, std: real("std")? },
        "loguniform" => Dist::LogUniform { lo: real("lo")?, hi: real("hi")? },
        "choice" => Dist::Choice(args::vector(&format!("{arg}.values"), &item(&d, arg, "values")?)?.0),
        other => {
            return Err(Error::Arg(format!(
                "unknown {arg} kind {other:?}; expected one of: fixed, uniform, normal, loguniform, choice"
            )))
        }
    };
    dist.validate("draw").map_err(|e| Error::Arg(format!("{arg}: {e}")))?;
    Ok((dist, relative))
}

/// A draw's path: `inertia_scale`, `noise`, `reference.<p>`,
/// `disturbance.<p>` (part 0) or `disturbance[i].<p>`.
fn target(path: &str) -> Result<Target, Error> {
    let bad = || {
        Error::Arg(format!(
            "unknown sampler path {path:?}; expected inertia_scale, noise, reference.<parameter>, \
         disturbance.<parameter> or disturbance[i].<parameter>"
        ))
    };
    Ok(match path {
        "inertia_scale" => Target::InertiaScale,
        "noise" => Target::Noise,
        _ => {
            if let Some(f) = path.strip_prefix("reference.") {
                Target::Reference(f.to_string())
            } else if let Some(f) = path.strip_prefix("disturbance.") {
                Target::Disturbance(0, f.to_string())
            } else if let Some(rest) = path.strip_prefix("disturbance[") {
                let (i, f) = rest.split_once("].").ok_or_else(bad)?;
                Target::Disturbance(i.parse().map_err(|_| bad())?, f.to_string())
            } else {
                return Err(bad());
            }
        }
    })
}

/// The sampler of a spec `{"template": scenario spec, "draws": [(path, dist), ...]}`
/// and the template's name.
pub fn sampler_spec(obj: &Bound<'_, PyAny>) -> Result<(ScenarioSampler, String), Error> {
    let d = as_dict(obj, "scenario")?;
    let template = from_spec(&item(&d, "scenario", "template")?)?;
    if template.has_tables() {
        return Err(Error::Arg(
            "ScenarioSampler's template must use built-in shapes only (a callable or samples cannot be varied)".into(),
        ));
    }
    let draws_obj = item(&d, "scenario", "draws")?;
    let list = draws_obj.cast::<PyList>().map_err(|_| Error::Arg("draws must be a list".into()))?;
    let mut draws = Vec::new();
    for entry in list.iter() {
        let (path, dist): (String, Bound<'_, PyAny>) = entry
            .extract()
            .map_err(|_| Error::Arg(format!("a draw must be (path, distribution), got {}", args::show(&entry))))?;
        let (dist, relative) = dist_spec(&dist, &format!("draws[{path:?}]"))?;
        draws.push(Draw { target: target(&path)?, dist, relative });
    }
    let name = template.name().to_string();
    let sampler =
        ScenarioSampler::new(*template.base(), draws).map_err(|e| Error::Arg(format!("ScenarioSampler: {e}")))?;
    Ok((sampler, name))
}

/// The scenario spec a sampler spec draws for `seed` (`ScenarioSampler.sample`).
#[pyfunction(name = "_sample_scenario")]
pub fn sample_scenario<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyAny>,
    seed: &Bound<'py, PyAny>,
) -> Result<Bound<'py, PyDict>, Error> {
    guard(|| {
        let (sampler, name) = sampler_spec(spec)?;
        let seed = args::seed("seed", seed)?;
        let mut s = sampler.sample(seed)?;
        s.name = &name;
        to_spec(py, &s)
    })
}

/// The not-a-knot cubic spline of samples `(t, y)` ((n,) and (n, 3)) at
/// `at`: value, first and second derivative, each (m, 3). Errors name `arg`.
#[pyfunction(name = "_spline")]
#[allow(clippy::type_complexity)]
pub fn spline(
    arg: &str,
    t: &Bound<'_, PyAny>,
    y: &Bound<'_, PyAny>,
    at: &Bound<'_, PyAny>,
) -> Result<(Vec<[f64; 3]>, Vec<[f64; 3]>, Vec<[f64; 3]>), Error> {
    guard(|| {
        let (tv, _) = args::vector(&format!("{arg} times"), t)?;
        let ys = rows3(&format!("{arg} values"), y)?;
        let (at, _) = args::vector("times", at)?;
        let mut out = (vec![[0.0; 3]; at.len()], vec![[0.0; 3]; at.len()], vec![[0.0; 3]; at.len()]);
        for ch in 0..3 {
            let col: Vec<f64> = ys.iter().map(|v| v[ch]).collect();
            let s = CubicSpline::new(&tv, &col).map_err(|e| Error::Arg(format!("{arg} samples {e}")))?;
            for (i, &ti) in at.iter().enumerate() {
                let [v, d1, d2] = s.eval(ti).map_err(|e| Error::Arg(format!("{arg}: {e}")))?;
                out.0[i][ch] = v;
                out.1[i][ch] = d1;
                out.2[i][ch] = d2;
            }
        }
        Ok(out)
    })
}

/// The quintic Hermite interpolant of `(t, r, ṙ, r̈)` at `at`, like [`spline`].
#[pyfunction(name = "_hermite")]
#[allow(clippy::type_complexity)]
pub fn hermite(
    arg: &str,
    t: &Bound<'_, PyAny>,
    y: &Bound<'_, PyAny>,
    yd: &Bound<'_, PyAny>,
    ydd: &Bound<'_, PyAny>,
    at: &Bound<'_, PyAny>,
) -> Result<(Vec<[f64; 3]>, Vec<[f64; 3]>, Vec<[f64; 3]>), Error> {
    guard(|| {
        let (tv, _) = args::vector(&format!("{arg} times"), t)?;
        let cols = [rows3(&format!("{arg} r"), y)?, rows3(&format!("{arg} ṙ"), yd)?, rows3(&format!("{arg} r̈"), ydd)?];
        let (at, _) = args::vector("times", at)?;
        let mut out = (vec![[0.0; 3]; at.len()], vec![[0.0; 3]; at.len()], vec![[0.0; 3]; at.len()]);
        for ch in 0..3 {
            let col = |j: usize| cols[j].iter().map(|v| v[ch]).collect::<Vec<f64>>();
            let q = QuinticHermite::new(&tv, &col(0), &col(1), &col(2))
                .map_err(|e| Error::Arg(format!("{arg} samples {e}")))?;
            for (i, &ti) in at.iter().enumerate() {
                let [v, d1, d2] = q.eval(ti).map_err(|e| Error::Arg(format!("{arg}: {e}")))?;
                out.0[i][ch] = v;
                out.1[i][ch] = d1;
                out.2[i][ch] = d2;
            }
        }
        Ok(out)
    })
}

/// The spec of a paper case by name (`qtra.Scenario.paper`): the core's own
/// values, so that the object flies the name's run bit for bit.
#[pyfunction(name = "_paper_spec")]
pub fn paper_spec<'py>(py: Python<'py>, name: &Bound<'py, PyAny>) -> Result<Bound<'py, PyDict>, Error> {
    guard(|| {
        let names = crate::sim::scenario_names();
        let name = args::choice("name", name, &names)?;
        let kind = ScenarioKind::from_name(name).ok_or_else(|| Error::Internal("scenario name".into()))?;
        to_spec(py, &Scenario::new(kind))
    })
}
