//! The one error type of the core.
//!
//! Payloads are `&'static str` and plain numbers so that building an error
//! never allocates (the Clarabel.rs habit). The `Display` form is the message
//! users see, in Python as `qtra.QtraError`: it names the argument and the
//! offending value, e.g. `dt must be > 0, got -0.001`.

use core::fmt;

/// Everything the core can refuse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Error {
    /// A numeric argument broke its rule: `{arg}[{index}] must be {rule}, got {value}`.
    Invalid {
        /// The argument's name as the user wrote it (`"dt"`, `"c"`, `"inertia.ixx"`).
        arg: &'static str,
        /// Element index for vector arguments (roll, pitch, yaw = 0, 1, 2).
        index: Option<usize>,
        /// The rule, phrased to follow "must be" (`"> 0"`, `"finite"`).
        rule: &'static str,
        /// The value that broke it.
        value: f64,
    },
    /// An array argument of the wrong length: `{arg} must have {expected} values, got {got}`.
    Shape {
        /// The argument's name.
        arg: &'static str,
        /// The number of values it takes.
        expected: usize,
        /// The number given.
        got: usize,
    },
    /// A name that is not one of the choices (a gains key, a controller…);
    /// the std side, which has the string, adds it to the message.
    UnknownName {
        /// What kind of name it was (`"gains key"`).
        arg: &'static str,
        /// The valid choices, comma-separated.
        expected: &'static str,
    },
    /// A key that is not one of a parameter table's (a gains key).
    UnknownKey {
        /// What kind of key it was (`"gains key"`).
        arg: &'static str,
        /// The valid keys.
        keys: crate::controller::KeyList,
    },
    /// A value outside a finite set of choices (an index or a count).
    OutOfRange {
        /// The argument's name.
        arg: &'static str,
        /// The rule, phrased to follow "must be".
        rule: &'static str,
        /// The value given.
        value: i64,
    },
}

impl Error {
    /// Shorthand for a scalar [`Error::Invalid`].
    pub const fn invalid(arg: &'static str, rule: &'static str, value: f64) -> Self {
        Error::Invalid { arg, index: None, rule, value }
    }

    /// Shorthand for an element of a vector argument.
    pub const fn invalid_at(arg: &'static str, index: usize, rule: &'static str, value: f64) -> Self {
        Error::Invalid { arg, index: Some(index), rule, value }
    }

    /// The argument this error is about.
    pub fn arg(&self) -> &'static str {
        match self {
            Error::Invalid { arg, .. }
            | Error::OutOfRange { arg, .. }
            | Error::Shape { arg, .. }
            | Error::UnknownName { arg, .. }
            | Error::UnknownKey { arg, .. } => arg,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Invalid { arg, index: None, rule, value } => {
                write!(f, "{arg} must be {rule}, got {value}")
            }
            Error::Invalid { arg, index: Some(i), rule, value } => {
                write!(f, "{arg}[{i}] must be {rule}, got {value}")
            }
            Error::OutOfRange { arg, rule, value } => write!(f, "{arg} must be {rule}, got {value}"),
            Error::Shape { arg, expected, got } => write!(f, "{arg} must have {expected} values, got {got}"),
            Error::UnknownName { arg, expected } => write!(f, "unknown {arg}; expected one of: {expected}"),
            Error::UnknownKey { arg, keys } => write!(f, "unknown {arg}; expected one of: {keys}"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for Error {}

/// `Ok(())` if `v` is finite, else an [`Error::Invalid`] naming `arg`.
pub fn finite(arg: &'static str, v: f64) -> Result<(), Error> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Error::invalid(arg, "finite", v))
    }
}

/// `Ok(())` if `v` is finite and `> 0`.
pub fn positive(arg: &'static str, v: f64) -> Result<(), Error> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(arg, "finite and > 0", v))
    }
}

/// `Ok(())` if `v` is finite and `>= 0`.
pub fn non_negative(arg: &'static str, v: f64) -> Result<(), Error> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(arg, "finite and >= 0", v))
    }
}

/// Element-wise [`positive`] over a slice (per-channel gains).
pub fn positive_all(arg: &'static str, v: &[f64]) -> Result<(), Error> {
    for (i, &x) in v.iter().enumerate() {
        if !(x.is_finite() && x > 0.0) {
            return Err(Error::invalid_at(arg, i, "finite and > 0", x));
        }
    }
    Ok(())
}

/// Element-wise [`non_negative`] over a slice.
pub fn non_negative_all(arg: &'static str, v: &[f64]) -> Result<(), Error> {
    for (i, &x) in v.iter().enumerate() {
        if !(x.is_finite() && x >= 0.0) {
            return Err(Error::invalid_at(arg, i, "finite and >= 0", x));
        }
    }
    Ok(())
}

/// Element-wise [`finite`] over a slice.
pub fn finite_all(arg: &'static str, v: &[f64]) -> Result<(), Error> {
    for (i, &x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(Error::invalid_at(arg, i, "finite", x));
        }
    }
    Ok(())
}
