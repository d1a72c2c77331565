//! The one error path from Rust to Python: `qtra.QtraError`, a `ValueError`.
//!
//! Core refusals arrive as [`qtra_core::Error`] (their `Display` names the
//! argument and the value: `dt must be finite and > 0, got -0.001`); the
//! binding adds its own for what only it can see (a wrong Python type, an
//! unknown name, the key of a gains dict). Both leave through the single
//! `From<Error> for PyErr` below.

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::PyErr;

create_exception!(
    qtra,
    QtraError,
    PyValueError,
    "Invalid input to qtra. The message names the argument and the offending value."
);

/// Everything the binding can refuse.
#[derive(Debug)]
pub enum Error {
    /// Refused by the Rust core.
    Core(qtra_core::Error),
    /// Refused by the binding; the message names the argument and value.
    Arg(String),
    /// A Rust panic caught at the boundary: a bug, reported as such.
    Internal(String),
}

impl From<qtra_core::Error> for Error {
    fn from(e: qtra_core::Error) -> Self {
        Error::Core(e)
    }
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::Core(e) => write!(f, "{e}"),
            Error::Arg(m) => f.write_str(m),
            Error::Internal(m) => write!(f, "internal error (please report): {m}"),
        }
    }
}

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        QtraError::new_err(e.to_string())
    }
}

/// Runs an entry point and turns a panic into [`Error::Internal`], so that no
/// input can end in a `PanicException`. A last line of defence: arguments
/// are validated before they reach code that could panic.
pub fn guard<T>(f: impl FnOnce() -> Result<T, Error>) -> Result<T, Error> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a Rust panic".to_string());
            Err(Error::Internal(msg))
        }
    }
}
