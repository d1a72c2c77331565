//! Every error from Rust to Python, by what went wrong, so that a user can
//! tell a mistake of theirs from a failure of the machine or of qtra:
//!
//! - bad input — `qtra.QtraError`, a `ValueError`. Core refusals arrive as
//!   [`qtra_core::Error`] (their `Display` names the argument and the value:
//!   `dt must be finite and > 0, got -0.001`); the binding adds its own for
//!   what only it can see (a wrong Python type, an unknown name, the key of a
//!   gains dict, a file that is not a qtra log);
//! - an operating-system failure (creating or reading a file) — `OSError`
//!   with `errno` and `filename`, so Python picks the subclass
//!   (`FileNotFoundError`, `PermissionError`, …);
//! - a bug (a caught panic, a state that cannot happen) — `RuntimeError`;
//! - an exception Python itself raised on the way (a warning turned into an
//!   error by `-W error`, a `MemoryError`) — passed through unchanged.
//!
//! All leave through the single `From<Error> for PyErr` below.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

use pyo3::create_exception;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::PyErr;

create_exception!(
    qtra,
    QtraError,
    PyValueError,
    "Invalid input to qtra. The message names the argument and the offending value."
);

/// Everything the binding can fail with.
#[derive(Debug)]
pub enum Error {
    /// Refused by the Rust core.
    Core(qtra_core::Error),
    /// Refused by the binding; the message names the argument and value.
    Arg(String),
    /// The operating system refused a file operation.
    Io {
        /// What was being done, naming the argument (`log: cannot create the MCAP file`).
        context: String,
        /// The file, when there is one.
        path: Option<PathBuf>,
        /// What the OS said.
        source: std::io::Error,
    },
    /// A Rust panic caught at the boundary, or a state that cannot happen:
    /// a bug, reported as such.
    Internal(String),
    /// An exception raised by Python during the call, passed through.
    Py(PyErr),
}

impl From<qtra_core::Error> for Error {
    fn from(e: qtra_core::Error) -> Self {
        Error::Core(e)
    }
}

impl From<PyErr> for Error {
    fn from(e: PyErr) -> Self {
        Error::Py(e)
    }
}

impl Error {
    /// A failed read or write of an MCAP log, by cause: the OS refusing the
    /// file is an [`Error::Io`], a writer thread that died a bug, and
    /// everything else (not MCAP, truncated, not a qtra log) bad input —
    /// the file given is not what the argument needs.
    pub fn log(arg: &str, shown: &str, e: qtra_mcap::LogError) -> Self {
        use qtra_mcap::LogError;
        match e {
            LogError::Create { path, source } => {
                Error::Io { context: format!("{arg}: cannot create the MCAP file"), path: Some(path), source }
            }
            LogError::Open { path, source } => {
                Error::Io { context: format!("{arg}: cannot read the MCAP file"), path: Some(path), source }
            }
            LogError::Write { bytes_written, source } => Error::Io {
                context: format!("{arg}: writing the MCAP file {shown} failed after {bytes_written} bytes"),
                path: None,
                source,
            },
            LogError::Thread(m) => Error::Internal(format!("{arg}: the MCAP writer thread: {m}")),
            other => Error::Arg(format!("{arg} {shown}: {other}")),
        }
    }
}

/// The OS's message without Rust's " (os error N)" suffix: Python shows the
/// number itself (`[Errno 2] …`).
fn strerror(e: &std::io::Error) -> String {
    let text = e.to_string();
    match e.raw_os_error() {
        Some(n) => text.strip_suffix(&format!(" (os error {n})")).map(str::to_string).unwrap_or(text),
        None => text,
    }
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::Core(e) => write!(f, "{e}"),
            Error::Arg(m) => f.write_str(m),
            Error::Io { context, path: Some(p), source } => {
                write!(f, "{context} {}: {}", p.display(), strerror(source))
            }
            Error::Io { context, path: None, source } => write!(f, "{context}: {}", strerror(source)),
            Error::Internal(m) => write!(f, "internal error (please report): {m}"),
            Error::Py(e) => write!(f, "{e}"),
        }
    }
}

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        match e {
            Error::Core(_) | Error::Arg(_) => QtraError::new_err(e.to_string()),
            Error::Io { ref context, ref path, ref source } => {
                let message = format!("{context}: {}", strerror(source));
                match (source.raw_os_error(), path) {
                    // OSError(errno, strerror, filename): Python maps errno
                    // to the subclass and fills `errno`, `strerror`, `filename`.
                    // `filename` a str, as Python's own `open(str)` gives.
                    (Some(errno), Some(p)) => PyOSError::new_err((errno, message, p.clone().into_os_string())),
                    (Some(errno), None) => PyOSError::new_err((errno, message)),
                    (None, _) => PyOSError::new_err(e.to_string()),
                }
            }
            Error::Internal(_) => PyRuntimeError::new_err(e.to_string()),
            Error::Py(e) => e,
        }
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

/// `qtra._qtra._guarded_panic()`: panics inside [`guard`], so that the test
/// suite can check that a bug reaches Python as a `RuntimeError` and not as
/// `QtraError` or a `PanicException`. No input to the public functions can
/// reach a panic; this is the only way to exercise the guard from Python.
#[pyo3::pyfunction]
#[pyo3(name = "_guarded_panic")]
pub fn guarded_panic() -> Result<(), Error> {
    guard(|| panic!("a deliberate panic (qtra._qtra._guarded_panic)"))
}
