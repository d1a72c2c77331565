//! # qtra-py — the native module `qtra._qtra`
//!
//! A thin pyo3 + rust-numpy layer over the Rust crates: it converts Python
//! arguments into the core's types, calls the Rust API with the GIL released
//! ([`Python::detach`]) and hands the result vectors to numpy without copying
//! (a `Vec<f64>` becomes the buffer of an `ndarray::Array`, which becomes the
//! numpy array's base object). There is no control or simulation logic here:
//! every number comes from `qtra_core` (closed loop `docs/MODEL.md` §4, metrics §7).
//!
//! Errors: every refusal of the core ([`qtra_core::Error`]) and every bad
//! Python argument becomes `qtra.QtraError` (a `ValueError`), an I/O failure
//! `OSError` and a bug `RuntimeError`, through the one `From<Error> for
//! PyErr` in `error.rs`. Each entry point also runs under a
//! `catch_unwind` guard, as a last line of defence only: inputs are validated
//! before they reach Rust code that could panic, so a `PanicException` is a
//! bug, never an answer.
//!
//! The public, typed surface is `python/qtra/__init__.py`, which re-exports
//! this module (`docs/API.md`).
#![warn(missing_docs)]

use pyo3::prelude::*;

mod aircraft;
mod alloc;
mod args;
mod batch;
mod env;
mod error;
mod faults;
mod optim;
mod pickle;
mod pool;
mod problem;
mod pyctl;
mod remote;
mod scenario;
mod sim;
mod tune;

pub use error::{Error, QtraError};

/// Optional parts of this build, as `qtra.FEATURES`.
pub const FEATURES: &[&str] = &["mcap", "socp", "tune"];

/// The native half of `qtra`; import `qtra`, not this.
#[pymodule]
fn _qtra(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("QtraError", py.get_type::<QtraError>())?;
    m.add("CONTROLLERS", sim::tuple(py, sim::controller_names())?)?;
    m.add("SCENARIOS", sim::tuple(py, sim::scenario_names())?)?;
    m.add("PLANTS", sim::tuple(py, sim::plant_names())?)?;
    m.add("ALLOCATORS", sim::tuple(py, sim::allocator_names())?)?;
    m.add("ALLOC_STATUS", sim::tuple(py, sim::ALLOC_STATUS.iter().map(|s| s.name()).collect())?)?;
    // Optional parts this build has: "mcap" (simulate(log=...)), "socp"
    // (allocate(method="socp")), "tune" (qtra.tune).
    m.add("FEATURES", sim::tuple(py, FEATURES.to_vec())?)?;
    m.add("METRICS", sim::tuple(py, qtra_core::metrics::NAMES.to_vec())?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<sim::SimResult>()?;
    m.add_class::<batch::BatchResult>()?;
    m.add_class::<env::AttitudeBatch>()?;
    m.add_function(wrap_pyfunction!(sim::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sim::default_gains, m)?)?;
    m.add_function(wrap_pyfunction!(sim::shipped_tuning, m)?)?;
    m.add_function(wrap_pyfunction!(sim::gain_parameters, m)?)?;
    m.add_function(wrap_pyfunction!(sim::read_log, m)?)?;
    m.add_function(wrap_pyfunction!(batch::simulate_many, m)?)?;
    m.add_class::<aircraft::Aircraft>()?;
    m.add_class::<alloc::AllocResult>()?;
    m.add_class::<optim::MinimizeResult>()?;
    m.add_class::<optim::BenchmarkFunction>()?;
    m.add_function(wrap_pyfunction!(optim::minimize, m)?)?;
    m.add_class::<tune::TuneResult>()?;
    m.add_class::<problem::TuningProblem>()?;
    m.add_function(wrap_pyfunction!(problem::stability_conditions, m)?)?;
    m.add_function(wrap_pyfunction!(tune::tune, m)?)?;
    m.add_function(wrap_pyfunction!(alloc::allocate, m)?)?;
    m.add_function(wrap_pyfunction!(alloc::effectiveness, m)?)?;
    m.add_function(wrap_pyfunction!(error::guarded_panic, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::check_shape, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::sample_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::spline, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::hermite, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::paper_spec, m)?)?;
    Ok(())
}
