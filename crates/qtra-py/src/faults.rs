//! `faults=`: fault injection from Python, a list of dicts turned into the
//! core's [`SensorFault`] and [`RotorFault`] of the run's scenario.
//!
//! ```text
//! {"kind": "sensor_nan", "component": 0-5, "start": s, "end": s}   one measured component reads NaN
//! {"kind": "sensor_dropout", "start": s, "steps": N}                the whole measurement is missing
//! {"kind": "rotor_failed", "rotor": 0-3, "start": s}                detected failure (rigid_body)
//! {"kind": "rotor_stuck", "rotor": 0-3, "start": s}                 undetected stuck motor (rigid_body)
//! ```
//!
//! A sensor fault lasts `start ≤ t < end`, or N samples from `start` with
//! `steps` (end = start + N·dt, so `steps=1` is exactly one sample); a rotor
//! fault lasts to the end of the run. Every `start` lies in `[0, duration)`.
//! At most one of each. Every refusal
//! names the entry and its field: `faults[0]["component"] must be in 0..6, got 6`.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use qtra_core::scenario::{RotorFault, RotorFaultKind, Scenario, SensorFault, SensorFaultKind};

use crate::args;
use crate::error::Error;

/// The fault kinds `faults=` accepts.
pub const KINDS: [&str; 4] = ["sensor_nan", "sensor_dropout", "rotor_failed", "rotor_stuck"];

fn field<'py>(d: &Bound<'py, PyDict>, i: usize, name: &str) -> Result<Option<Bound<'py, PyAny>>, Error> {
    d.get_item(name).map_err(|e| Error::Arg(format!("faults[{i}][{name:?}] could not be read: {e}")))
}

fn required<'py>(d: &Bound<'py, PyDict>, i: usize, name: &str) -> Result<Bound<'py, PyAny>, Error> {
    field(d, i, name)?.ok_or_else(|| Error::Arg(format!("faults[{i}] needs a {name:?} entry, got {}", args::show(d))))
}

fn time(d: &Bound<'_, PyDict>, i: usize, name: &str) -> Result<f64, Error> {
    let arg = format!("faults[{i}][{name:?}]");
    let v = args::real(&arg, &required(d, i, name)?)?;
    if !v.is_finite() {
        return Err(Error::Arg(format!("{arg} must be finite (s), got {v}")));
    }
    Ok(v)
}

fn index(d: &Bound<'_, PyDict>, i: usize, name: &str, n: usize) -> Result<usize, Error> {
    let arg = format!("faults[{i}][{name:?}]");
    let obj = required(d, i, name)?;
    let bad = || Error::Arg(format!("{arg} must be an integer in 0..{n}, got {}", args::show(&obj)));
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(bad());
    }
    let v: i64 = obj.extract().map_err(|_| bad())?;
    if v < 0 || v as usize >= n {
        return Err(Error::Arg(format!("{arg} must be in 0..{n}, got {v}")));
    }
    Ok(v as usize)
}

/// Writes the faults of `obj` (None or a list of dicts) into `scenario`;
/// `dt` turns `steps` into an end time; each `start` must lie in
/// `[0, duration)`, or the fault would never meet the run.
pub fn apply(obj: &Bound<'_, PyAny>, dt: f64, duration: f64, scenario: &mut Scenario) -> Result<(), Error> {
    if obj.is_none() {
        return Ok(());
    }
    let not_list =
        || Error::Arg(format!("faults must be None or a list of dicts with a \"kind\", got {}", args::show(obj)));
    if obj.is_instance_of::<PyDict>() || obj.is_instance_of::<PyString>() {
        return Err(not_list());
    }
    let iter = obj.try_iter().map_err(|_| not_list())?;
    for (i, item) in iter.enumerate() {
        let item = item.map_err(|e| Error::Arg(format!("faults could not be read: {e}")))?;
        let Ok(d) = item.cast::<PyDict>() else {
            return Err(Error::Arg(format!("faults[{i}] must be a dict with a \"kind\", got {}", args::show(&item))));
        };
        let kind = args::choice(&format!("faults[{i}][\"kind\"]"), &required(d, i, "kind")?, &KINDS)?;
        let allowed: &[&str] = match kind {
            "sensor_nan" => &["kind", "component", "start", "end", "steps"],
            "sensor_dropout" => &["kind", "start", "end", "steps"],
            _ => &["kind", "rotor", "start"],
        };
        for key in d.keys() {
            let k = key.extract::<String>().unwrap_or_default();
            if !allowed.contains(&k.as_str()) {
                return Err(Error::Arg(format!(
                    "faults[{i}] ({kind}) has an unknown entry {}; expected: {}",
                    args::show(&key),
                    allowed.join(", ")
                )));
            }
        }
        let start = time(d, i, "start")?;
        if !(0.0..duration).contains(&start) {
            return Err(Error::Arg(format!(
                "faults[{i}][\"start\"] must be in [0, duration) = [0, {duration}) s, got {start}"
            )));
        }
        match kind {
            "sensor_nan" | "sensor_dropout" => {
                if scenario.sensor_fault.is_some() {
                    return Err(Error::Arg(format!("faults[{i}]: at most one sensor fault per run, got a second")));
                }
                let end = match (field(d, i, "end")?, field(d, i, "steps")?) {
                    (Some(_), Some(_)) => {
                        return Err(Error::Arg(format!("faults[{i}] takes \"end\" or \"steps\", not both")));
                    }
                    (None, None) => {
                        return Err(Error::Arg(format!("faults[{i}] needs an \"end\" (s) or \"steps\" entry")));
                    }
                    (Some(_), None) => {
                        let end = time(d, i, "end")?;
                        if end <= start {
                            return Err(Error::Arg(format!(
                                "faults[{i}][\"end\"] must be > start ({start}), got {end}"
                            )));
                        }
                        end
                    }
                    (None, Some(n)) => {
                        let arg = format!("faults[{i}][\"steps\"]");
                        let bad = || Error::Arg(format!("{arg} must be an integer >= 1, got {}", args::show(&n)));
                        if n.is_instance_of::<pyo3::types::PyBool>() {
                            return Err(bad());
                        }
                        let steps: i64 = n.extract().map_err(|_| bad())?;
                        if steps < 1 {
                            return Err(Error::Arg(format!("{arg} must be an integer >= 1, got {steps}")));
                        }
                        // Half a step short of N·dt, so that exactly N samples
                        // t_k = k·dt fall into [start, end) for a start on the grid.
                        start + (steps as f64 - 0.5) * dt
                    }
                };
                let kind = if kind == "sensor_nan" {
                    SensorFaultKind::Nan { component: index(d, i, "component", 6)? }
                } else {
                    SensorFaultKind::Dropout
                };
                scenario.sensor_fault = Some(SensorFault { kind, start, end });
            }
            _ => {
                if scenario.rotor_fault.is_some() {
                    return Err(Error::Arg(format!("faults[{i}]: at most one rotor fault per run, got a second")));
                }
                let rotor = index(d, i, "rotor", 4)?;
                let kind = if kind == "rotor_failed" { RotorFaultKind::Failed } else { RotorFaultKind::Stuck };
                scenario.rotor_fault = Some(RotorFault { kind, rotor, start });
            }
        }
    }
    Ok(())
}
