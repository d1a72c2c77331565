//! A controller written in Python, flown by the Rust loop (`qtra.simulate(
//! controller=obj)`): any object with `update(t, measured, reference)` (and
//! optionally `reset()`), or a plain callable with that signature.
//!
//! The loop calls it once per control step, at step 3 of `docs/MODEL.md` §4,
//! with t = k·h, `measured` the (6,) measurement [φ, φ̇, θ, θ̇, ψ, ψ̇] the
//! built-in controllers see and `reference` the (3, 3) array whose rows are
//! roll, pitch, yaw and columns r, ṙ, r̈; its (3,) torque (N·m) then goes
//! through the same clamp, recording, metrics, allocation and log as a
//! built-in controller's. Both arrays are fresh each call (the controller
//! may keep them). The run holds the GIL: nothing else could run in parallel
//! with a Python callback anyway.
//!
//! An exception raised by the controller stops the run and reaches the
//! caller as itself; a wrong shape or a non-finite torque is a `QtraError`
//! naming the step. Either way the loop sees the held last torque for the
//! step it stopped in, and the run is discarded.

use std::cell::RefCell;

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;

use qtra_core::controller::{Controller, Status};
use qtra_core::scenario::RefSample;
use qtra_core::{State, Vec3};

use crate::args;
use crate::error::Error;

/// The controller's name in `SimResult.controller` and the MCAP log.
pub const NAME: &str = "python";

/// `obj` as a Python controller, if it is one: its `update` method, or
/// `obj` itself when it is a plain callable; and its `reset`, if any. A dict
/// or a set is data, not a controller, whatever its `update` method does.
pub fn resolve<'py>(obj: &Bound<'py, PyAny>) -> Option<(Bound<'py, PyAny>, Option<Bound<'py, PyAny>>)> {
    if obj.is_instance_of::<pyo3::types::PyDict>() || obj.is_instance_of::<pyo3::types::PySet>() {
        return None;
    }
    let reset = obj.getattr("reset").ok().filter(|r| r.is_callable());
    match obj.getattr("update") {
        Ok(update) if update.is_callable() => Some((update, reset)),
        _ if obj.is_callable() => Some((obj.clone(), None)),
        _ => None,
    }
}

/// The [`Controller`] around a Python object.
pub struct PyController<'py> {
    py: Python<'py>,
    update: Bound<'py, PyAny>,
    reset: Option<Bound<'py, PyAny>>,
    /// Control steps so far: t = k·h, as the loop computes it.
    k: u64,
    last: Vec3,
    /// The first failure; the caller checks it after every step.
    error: RefCell<Option<Error>>,
}

impl<'py> PyController<'py> {
    /// `update` (and `reset`) from [`resolve`]; `reset` is called now, before
    /// the first step.
    pub fn new(py: Python<'py>, update: Bound<'py, PyAny>, reset: Option<Bound<'py, PyAny>>) -> Result<Self, Error> {
        let c = PyController { py, update, reset, k: 0, last: Vec3::zeros(), error: RefCell::new(None) };
        if let Some(r) = &c.reset {
            r.call0()?;
        }
        Ok(c)
    }

    /// The failure that stopped the run, if any (taken once).
    pub fn take_error(&self) -> Option<Error> {
        self.error.borrow_mut().take()
    }

    fn call(&self, y: &State, r: &RefSample, t: f64) -> Result<Vec3, Error> {
        let measured = PyArray1::from_slice(self.py, y.as_slice());
        let rows: [[f64; 3]; 3] = core::array::from_fn(|i| [r.r[i], r.rd[i], r.rdd[i]]);
        let reference = PyArray2::from_owned_array(
            self.py,
            numpy::ndarray::Array2::from_shape_vec((3, 3), rows.as_flattened().to_vec())
                .map_err(|e| Error::Internal(e.to_string()))?,
        );
        let out = self.update.call1((t, measured, reference))?;
        let bad = |what: String| {
            Error::Arg(format!(
                "controller: update at step {} (t = {t} s) must return 3 finite torques (N·m), roll, pitch, yaw; got {what}",
                self.k
            ))
        };
        let values: Vec<f64> = if let Ok(a) = out.cast::<PyArray1<f64>>() {
            a.to_vec().map_err(|_| bad(args::show(&out)))?
        } else if let Ok(a) = out.cast::<numpy::PyUntypedArray>() {
            return Err(bad(format!("an array of shape {:?}", a.shape())));
        } else {
            out.extract::<Vec<f64>>().map_err(|_| bad(args::show(&out)))?
        };
        if values.len() != 3 {
            return Err(bad(format!("{} values: {}", values.len(), args::show(&out))));
        }
        if values.iter().any(|v| !v.is_finite()) {
            return Err(bad(args::show(&out)));
        }
        Ok(Vec3::new(values[0], values[1], values[2]))
    }
}

impl Controller for PyController<'_> {
    fn update(&mut self, y: &State, r: &RefSample, h: f64) -> Vec3 {
        let t = self.k as f64 * h;
        if self.error.borrow().is_none() {
            match self.call(y, r, t) {
                Ok(u) => self.last = u,
                Err(e) => *self.error.borrow_mut() = Some(e),
            }
        }
        self.k += 1;
        self.last
    }
    fn reset(&mut self) {
        self.k = 0;
        self.last = Vec3::zeros();
        if let Some(r) = &self.reset {
            if let Err(e) = r.call0() {
                *self.error.borrow_mut() = Some(e.into());
            }
        }
    }
    fn status(&self) -> Status {
        Status::EMPTY
    }
    fn name(&self) -> &'static str {
        NAME
    }
}
