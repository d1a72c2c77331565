//! The one error type of the telemetry crate.
//!
//! Writing never panics: every I/O failure (an unwritable path, a full disk,
//! a writer that fails part-way) comes back as a [`LogError`] that says what
//! was being done, where, and how many bytes had reached the output by then.
//! The simulation results never depend on the log: the callers log a finished
//! [`Trajectory`](qtra_core::runner::Trajectory) they already hold.

use std::fmt;
use std::io;
use std::path::PathBuf;

/// Everything that can go wrong writing or reading a qtra MCAP log.
#[derive(Debug)]
pub enum LogError {
    /// The log file could not be created (missing directory, no permission…).
    Create {
        /// The path given.
        path: PathBuf,
        /// What the OS said.
        source: io::Error,
    },
    /// A file to read could not be opened or read.
    Open {
        /// The path given.
        path: PathBuf,
        /// What the OS said.
        source: io::Error,
    },
    /// Writing to the output failed (a full disk, a closed pipe…); the log
    /// is readable up to the last chunk flushed before `bytes_written`.
    Write {
        /// Bytes the output accepted before the failure.
        bytes_written: u64,
        /// What the output said.
        source: io::Error,
    },
    /// A second write was attempted after one failed; carries the first
    /// failure's message so that it is never lost.
    AfterFailure {
        /// The first failure, as text.
        first: String,
    },
    /// The MCAP library refused a record (never expected for qtra's own
    /// records; kept typed rather than unwrapped).
    Mcap(mcap::McapError),
    /// The trajectory or run info handed to the writer is inconsistent.
    Invalid(qtra_core::Error),
    /// The bytes are not an MCAP file (wrong magic).
    NotMcap {
        /// Length of the input, bytes.
        len: usize,
    },
    /// The MCAP file ends or breaks before its end (a killed writer, a cut
    /// copy). [`crate::recover_run`] returns what precedes the break.
    Truncated {
        /// Samples read intact before the break.
        samples: usize,
        /// What the MCAP reader said at the break.
        reason: String,
    },
    /// An MCAP file that is not a well-formed qtra log.
    Format {
        /// Where (a topic, `"metadata"`…).
        what: String,
        /// Which rule it broke.
        reason: String,
    },
    /// The streaming writer thread could not be started or ended abnormally.
    Thread(String),
}

impl LogError {
    pub(crate) fn format(what: impl Into<String>, reason: impl Into<String>) -> Self {
        LogError::Format { what: what.into(), reason: reason.into() }
    }

    /// The I/O error underneath, if there is one.
    pub fn io_error(&self) -> Option<&io::Error> {
        match self {
            LogError::Create { source, .. } | LogError::Open { source, .. } | LogError::Write { source, .. } => {
                Some(source)
            }
            _ => None,
        }
    }
}

impl fmt::Display for LogError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LogError::Create { path, source } => {
                write!(f, "cannot create log file {}: {source}", path.display())
            }
            LogError::Open { path, source } => write!(f, "cannot read log file {}: {source}", path.display()),
            LogError::Write { bytes_written, source } => {
                write!(f, "writing the log failed after {bytes_written} bytes: {source}")
            }
            LogError::AfterFailure { first } => write!(f, "the log writer already failed: {first}"),
            LogError::Mcap(e) => write!(f, "MCAP error: {e}"),
            LogError::Invalid(e) => write!(f, "cannot log this run: {e}"),
            LogError::NotMcap { len } => write!(f, "not an MCAP file (no MCAP magic in {len} bytes)"),
            LogError::Truncated { samples, reason } => {
                write!(f, "the MCAP log is truncated or damaged after {samples} samples: {reason}")
            }
            LogError::Format { what, reason } => write!(f, "not a qtra log: {what}: {reason}"),
            LogError::Thread(m) => write!(f, "log writer thread: {m}"),
        }
    }
}

impl std::error::Error for LogError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            LogError::Create { source, .. } | LogError::Open { source, .. } | LogError::Write { source, .. } => {
                Some(source)
            }
            LogError::Mcap(e) => Some(e),
            LogError::Invalid(e) => Some(e),
            _ => None,
        }
    }
}

impl From<qtra_core::Error> for LogError {
    fn from(e: qtra_core::Error) -> Self {
        LogError::Invalid(e)
    }
}
