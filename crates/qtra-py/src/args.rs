//! Python arguments to Rust values, each refusal a `QtraError` naming the
//! argument and the value (never a `TypeError` from pyo3's extraction, never
//! a silent coercion of a string or a complex number).

use numpy::{PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyString};

use crate::error::Error;

/// `repr(obj)` for a message, cut to a readable length, with its type.
pub fn show(obj: &Bound<'_, PyAny>) -> String {
    let r = obj.repr().map(|s| s.to_string()).unwrap_or_else(|_| "<unrepresentable>".into());
    let r = if r.chars().count() > 80 { format!("{}...", r.chars().take(77).collect::<String>()) } else { r };
    let ty = obj.get_type().name().map(|n| n.to_string()).unwrap_or_default();
    format!("{r} ({ty})")
}

/// `repr(obj)` alone, cut to a readable length.
pub fn repr(obj: &Bound<'_, PyAny>) -> String {
    let r = obj.repr().map(|s| s.to_string()).unwrap_or_else(|_| "<unrepresentable>".into());
    if r.chars().count() > 80 {
        format!("{}...", r.chars().take(77).collect::<String>())
    } else {
        r
    }
}

/// One of `choices`, by name; the message lists them.
pub fn choice(arg: &str, obj: &Bound<'_, PyAny>, choices: &[&'static str]) -> Result<&'static str, Error> {
    let list = choices.join(", ");
    let Ok(s) = obj.cast::<PyString>() else {
        return Err(Error::Arg(format!("{arg} must be a str, one of: {list}; got {}", show(obj))));
    };
    let s = s.to_cow().map_err(|_| Error::Arg(format!("{arg} must be valid text, got {}", show(obj))))?;
    choices
        .iter()
        .find(|c| **c == s)
        .copied()
        .ok_or_else(|| Error::Arg(format!("unknown {arg} {}; expected one of: {list}", repr(obj))))
}

/// A Python bool (not an int or a truthy object: `constrained=0` is refused).
pub fn boolean(arg: &str, obj: &Bound<'_, PyAny>) -> Result<bool, Error> {
    match obj.cast::<pyo3::types::PyBool>() {
        Ok(b) => Ok(b.is_true()),
        Err(_) => Err(Error::Arg(format!("{arg} must be True or False, got {}", show(obj)))),
    }
}

/// A real number (int, float or numpy scalar; not bool, not str).
pub fn real(arg: &str, obj: &Bound<'_, PyAny>) -> Result<f64, Error> {
    let bad = || Error::Arg(format!("{arg} must be a real number, got {}", show(obj)));
    if obj.is_instance_of::<PyBool>() || obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>() {
        return Err(bad());
    }
    obj.extract::<f64>().map_err(|_| bad())
}

/// A non-negative integer below 2⁶⁴ (int or numpy integer; not bool, not float).
pub fn seed(arg: &str, obj: &Bound<'_, PyAny>) -> Result<u64, Error> {
    if obj.is_instance_of::<PyBool>() {
        return Err(Error::Arg(format!("{arg} must be an integer in [0, 2**64), got {}", show(obj))));
    }
    obj.extract::<u64>().map_err(|_| Error::Arg(format!("{arg} must be an integer in [0, 2**64), got {}", show(obj))))
}

/// `None` (all cores) or a positive thread count.
pub fn threads(obj: &Bound<'_, PyAny>) -> Result<Option<usize>, Error> {
    if obj.is_none() {
        return Ok(None);
    }
    let bad = || Error::Arg(format!("threads must be None or an integer >= 1, got {}", show(obj)));
    if obj.is_instance_of::<PyBool>() {
        return Err(bad());
    }
    match obj.extract::<usize>() {
        Ok(n) if (1..=1024).contains(&n) => Ok(Some(n)),
        _ => Err(bad()),
    }
}

/// Any sequence or array of numbers (nested allowed), flattened row-major
/// into `f64`. Integer and float dtypes only: strings, bools, complex
/// numbers and ragged nestings are refused. Also returns the shape.
pub fn vector(arg: &str, obj: &Bound<'_, PyAny>) -> Result<(Vec<f64>, Vec<usize>), Error> {
    let bad = |why: &str| Error::Arg(format!("{arg} must be {why}, got {}", show(obj)));
    if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>() {
        return Err(bad("a sequence of numbers"));
    }
    let py = obj.py();
    let np = py.import("numpy").map_err(|e| Error::Arg(format!("numpy is needed to read {arg}: {e}")))?;
    let arr = np.getattr("asarray").and_then(|f| f.call1((obj,))).map_err(|_| bad("a sequence of numbers"))?;
    let Ok(arr) = arr.cast_into::<numpy::PyUntypedArray>() else {
        return Err(bad("a sequence of numbers"));
    };
    let kind = arr.dtype().kind();
    if !matches!(kind, b'i' | b'u' | b'f') {
        return Err(bad("a sequence of real numbers (int or float dtype)"));
    }
    let shape = arr.shape().to_vec();
    let as_f64 = arr.call_method1("astype", ("float64",)).map_err(|_| bad("a sequence of real numbers"))?;
    let as_f64 = as_f64.cast_into::<PyArrayDyn<f64>>().map_err(|_| bad("a sequence of real numbers"))?;
    let ro = as_f64.readonly();
    let values: Vec<f64> = ro.as_array().iter().copied().collect();
    Ok((values, shape))
}

/// The thread count for a parallel call: the user's, or every core. Always
/// a number, so that each call gets its own rayon pool (see
/// `qtra_sim::run_batch` on fork safety) instead of rayon's global one.
pub use qtra_sim::pool_size;
