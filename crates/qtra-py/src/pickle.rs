//! Pickling and equality of the result classes (`SimResult`, `BatchResult`,
//! `TuneResult`), so results travel between processes (a Ray task returns
//! its chunk's `BatchResult`, `concurrent.futures` pickles what a worker
//! returns) and a result read back compares equal to the one sent.
//!
//! A result pickles as `(cls._from_state, (state,))`: `state` is a dict of
//! its fields, numpy arrays included as they are, so Ray's serializer
//! (pickle protocol 5, out-of-band buffers) moves them through its object
//! store without a copy, and plain pickle writes each array once. The
//! classes are frozen, so `__setstate__` cannot apply; `_from_state` checks
//! every field's type (a `QtraError` naming the field otherwise, never a
//! panic) and makes the arrays read-only again, as a fresh result's are.
//!
//! Equality is "the same record": the same fields, every array of the same
//! dtype and shape with the same bytes (so NaN equals the NaN it was copied
//! from, and -0.0 differs from 0.0: bit-identical, which is what the
//! distributed engine promises), every float the same bits.

use numpy::{PyArray, PyArrayDescrMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat};

use crate::args;
use crate::error::Error;

/// Field `key` of a pickled state, extracted as `T`; a missing or mistyped
/// field is a `QtraError` naming it (a state is data that could be corrupt).
pub fn take<'py, T>(state: &Bound<'py, PyDict>, key: &str, what: &str) -> Result<T, Error>
where
    T: for<'a> FromPyObject<'a, 'py>,
{
    let v = state
        .get_item(key)
        .map_err(Error::Py)?
        .ok_or_else(|| Error::Arg(format!("state must have the field '{key}' ({what}), it is missing")))?;
    v.extract::<T>().map_err(|_| Error::Arg(format!("state['{key}'] must be {what}, got {}", args::show(&v))))
}

/// An array field, made read-only (a result's arrays are records).
pub fn array<'py, T: numpy::Element + 'static, D: numpy::ndarray::Dimension + 'static>(
    state: &Bound<'py, PyDict>,
    key: &str,
    what: &str,
) -> Result<Py<PyArray<T, D>>, Error> {
    let a: Bound<'py, PyArray<T, D>> = take(state, key, what)?;
    Ok(crate::sim::read_only(a)?.unbind())
}

/// An optional array field (`None` allowed).
pub fn opt_array<'py, T: numpy::Element + 'static, D: numpy::ndarray::Dimension + 'static>(
    state: &Bound<'py, PyDict>,
    key: &str,
    what: &str,
) -> Result<Option<Py<PyArray<T, D>>>, Error> {
    let v: Option<Bound<'py, PyArray<T, D>>> = take(state, key, what)?;
    v.map(|a| Ok(crate::sim::read_only(a)?.unbind())).transpose()
}

/// A dict field whose values are arrays, each made read-only in place.
pub fn array_dict<'py>(state: &Bound<'py, PyDict>, key: &str, what: &str) -> Result<Py<PyDict>, Error> {
    let d: Bound<'py, PyDict> = take(state, key, what)?;
    for (k, v) in d.iter() {
        let a = v.cast::<PyUntypedArray>().map_err(|_| {
            Error::Arg(format!("state['{key}'][{}] must be a numpy array, got {}", args::repr(&k), args::show(&v)))
        })?;
        a.getattr("flags")
            .and_then(|f| f.setattr("writeable", false))
            .map_err(|e| Error::Internal(format!("cannot make a result array read-only: {e}")))?;
    }
    Ok(d.unbind())
}

/// A name field, mapped back to the `&'static str` the result holds; the
/// names are the registry's, so anything else is refused.
pub fn name(state: &Bound<'_, PyDict>, key: &str, choices: &[&'static str]) -> Result<&'static str, Error> {
    let v = state
        .get_item(key)
        .map_err(Error::Py)?
        .ok_or_else(|| Error::Arg(format!("state must have the field '{key}' (a name), it is missing")))?;
    args::choice(&format!("state['{key}']"), &v, choices)
}

/// `a` and `b` hold the same record: arrays of one dtype and shape with the
/// same bytes, dicts with the same keys in the same order and the same
/// values, floats of the same bits, anything else by Python's `==`.
pub fn same(a: &Bound<'_, PyAny>, b: &Bound<'_, PyAny>) -> PyResult<bool> {
    if let (Ok(x), Ok(y)) = (a.cast::<PyUntypedArray>(), b.cast::<PyUntypedArray>()) {
        if !x.dtype().is_equiv_to(&y.dtype()) || x.shape() != y.shape() {
            return Ok(false);
        }
        return a.call_method0("tobytes")?.eq(b.call_method0("tobytes")?);
    }
    if let (Ok(x), Ok(y)) = (a.cast::<PyDict>(), b.cast::<PyDict>()) {
        if x.len() != y.len() {
            return Ok(false);
        }
        for ((ka, va), (kb, vb)) in x.iter().zip(y.iter()) {
            if !ka.eq(&kb)? || !same(&va, &vb)? {
                return Ok(false);
            }
        }
        return Ok(true);
    }
    if let (Ok(x), Ok(y)) = (a.cast::<PyFloat>(), b.cast::<PyFloat>()) {
        return Ok(x.value().to_bits() == y.value().to_bits());
    }
    if a.is_none() || b.is_none() {
        return Ok(a.is_none() && b.is_none());
    }
    a.eq(b)
}

/// Two states, field by field, with [`same`].
pub fn same_state(a: &Bound<'_, PyDict>, b: &Bound<'_, PyDict>) -> PyResult<bool> {
    same(a.as_any(), b.as_any())
}

/// `__eq__`'s answer for `self` against `other`: `NotImplemented` when
/// `other` is not of the class (Python then tries the reflection), else
/// whether the two states are [`same`].
pub fn eq_answer<'py>(
    py: Python<'py>,
    states: Option<(Bound<'py, PyDict>, Bound<'py, PyDict>)>,
) -> PyResult<Py<PyAny>> {
    match states {
        Some((a, b)) => Ok(pyo3::types::PyBool::new(py, same_state(&a, &b)?).to_owned().into_any().unbind()),
        None => Ok(py.NotImplemented()),
    }
}
