//! The closed-loop cost of a tuning run with its batches evaluated elsewhere
//! (`qtra.tune(..., executor=...)`, `docs/API.md`): a [`Problem`] whose
//! [`Problem::bulk_cost`] hands the batch to a Python callable (built by
//! `qtra.distributed`), which splits it into chunks, sends each to the
//! executor (Ray, a process pool, a Dask client) as a
//! `TuningProblem.evaluate` and returns the costs in row order.
//!
//! Every solver sees its population only through `bulk_cost`, one call per
//! community and iteration under M-CBDCS (`qtra_tune::mcbdcs`: each community
//! evolves as its own rayon task between synchronisations), and a cost is a
//! pure function of the point, so the run is bit-identical to the local one
//! for any executor, worker count and chunking. The GIL is taken only to
//! submit a batch and to collect its costs; the waiting in between releases it.
//!
//! `bulk_cost` cannot return an error, so the first exception the callable
//! raises (a chunk that failed after its retries, an engine error) is kept, every
//! later batch is skipped (its costs NaN, never used), an observer stops the
//! run at the next iteration boundary, and `tune` raises that exception.

use std::ops::ControlFlow;
use std::sync::{Arc, Mutex};

use numpy::ndarray::Array2;
use numpy::PyArray;
use pyo3::prelude::*;

use qtra_core::controller::AnyGains;
use qtra_tune::tuning::ClosedLoopCost;
use qtra_tune::{Bounds, Observer, Problem, Progress};

/// The first exception of a run's evaluations, shared with its [`StopOnError`].
pub type Failure = Arc<Mutex<Option<PyErr>>>;

/// A closed-loop cost whose batches go to `evaluate` (see the module doc).
pub struct RemoteCost<'a> {
    /// The cost itself: its box, and the local evaluation of a single point.
    pub cost: &'a ClosedLoopCost<AnyGains>,
    /// `evaluate(X: (n, d) float64) -> (n,) costs`.
    pub evaluate: Py<PyAny>,
    /// The first failure, if any.
    pub failure: Failure,
}

impl RemoteCost<'_> {
    fn batch(&self, xs: &[Vec<f64>]) -> PyResult<Vec<f64>> {
        let d = self.cost.bounds().dim();
        Python::attach(|py| {
            let flat: Vec<f64> = xs.iter().flat_map(|x| x.iter().copied()).collect();
            let x = Array2::from_shape_vec((xs.len(), d), flat)
                .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
            let costs = self.evaluate.bind(py).call1((PyArray::from_owned_array(py, x),))?;
            let costs: Vec<f64> = costs.extract()?;
            if costs.len() != xs.len() {
                return Err(pyo3::exceptions::PyRuntimeError::new_err(format!(
                    "the executor returned {} costs for {} points (a bug in qtra.distributed)",
                    costs.len(),
                    xs.len()
                )));
            }
            Ok(costs)
        })
    }
}

impl Problem for RemoteCost<'_> {
    fn bounds(&self) -> &Bounds {
        self.cost.bounds()
    }

    fn cost(&self, x: &[f64]) -> f64 {
        self.cost.cost(x)
    }

    fn bulk_cost(&self, xs: &[Vec<f64>], out: &mut [f64]) {
        let failed = self.failure.lock().map(|f| f.is_some()).unwrap_or(true);
        let result = if failed { None } else { Some(self.batch(xs)) };
        match result {
            Some(Ok(costs)) => out.copy_from_slice(&costs),
            Some(Err(e)) => {
                if let Ok(mut f) = self.failure.lock() {
                    f.get_or_insert(e);
                }
                out.fill(f64::NAN);
            }
            None => out.fill(f64::NAN),
        }
    }
}

/// Stops the run at the first iteration boundary after a failed batch.
pub struct StopOnError(pub Failure);

impl Observer for StopOnError {
    fn observe(&mut self, _progress: &Progress) -> ControlFlow<()> {
        match self.0.lock() {
            Ok(f) if f.is_none() => ControlFlow::Continue(()),
            _ => ControlFlow::Break(()),
        }
    }
}
