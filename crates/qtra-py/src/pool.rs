//! Result buffers recycled from run to run.
//!
//! A 10 s run at 1 kHz records 2.7 MB of f64 columns. Handed to numpy and
//! freed, they go back to the C allocator, which returns that much of the
//! heap's top to the kernel — so the next run took ≈ 320 page faults, each
//! zeroing a fresh page: 27 % of the time of repeated
//! `qtra.simulate("smc_sat", "step")` calls (BENCHMARKS.md §4). Here a
//! result's column is owned by a [`ResultBuffer`] base object instead: when
//! numpy frees the last view, the buffer, its pages still mapped, waits in
//! this pool for the next run's recording. At most [`KEEP_BYTES`] wait; the
//! rest are freed as before.

use std::sync::Mutex;

use numpy::ndarray::{ArrayView, Dimension, Ix1, Ix2};
use numpy::{PyArray, PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::error::Error;
use crate::sim::read_only;

/// The most the pool keeps (≈ 24 results of 10 s at 1 kHz).
const KEEP_BYTES: usize = 64 << 20;

/// Smaller buffers come from the allocator's free lists without faults.
const MIN_BYTES: usize = 64 << 10;

/// Freed buffers, each of at least [`MIN_BYTES`] (so at most 1024 of them).
static FREE: Mutex<Vec<Vec<f64>>> = Mutex::new(Vec::new());

fn free_list() -> std::sync::MutexGuard<'static, Vec<Vec<f64>>> {
    // A panic cannot leave the list inconsistent (each change is one push or remove).
    FREE.lock().unwrap_or_else(|e| e.into_inner())
}

/// A buffer with room for `len` values, its contents stale (the caller,
/// `Trajectory::with_buffers`, empties it): the smallest waiting one that
/// holds `len` and is at most twice that, else a new one.
pub fn take(len: usize) -> Vec<f64> {
    if len * 8 >= MIN_BYTES {
        let mut free = free_list();
        let fits = |v: &Vec<f64>| v.capacity() >= len && v.capacity() <= 2 * len;
        let best = free.iter().enumerate().filter(|(_, v)| fits(v)).min_by_key(|(_, v)| v.capacity()).map(|(i, _)| i);
        if let Some(i) = best {
            return free.swap_remove(i);
        }
    }
    Vec::with_capacity(len)
}

fn give(v: Vec<f64>) {
    let bytes = v.capacity() * 8;
    if bytes < MIN_BYTES {
        return;
    }
    let mut free = free_list();
    if free.iter().map(|w| w.capacity() * 8).sum::<usize>() + bytes <= KEEP_BYTES {
        free.push(v);
    }
}

/// The base object of a result column: owns its buffer and, when numpy
/// frees it, hands the buffer back to the pool.
#[pyclass(frozen, module = "qtra")]
pub struct ResultBuffer(Vec<f64>);

impl Drop for ResultBuffer {
    fn drop(&mut self) {
        give(std::mem::take(&mut self.0));
    }
}

/// A read-only `(n, w)` row-major array over `v` (no copy) whose buffer
/// returns to the pool when the array is freed.
pub fn rows(py: Python<'_>, v: Vec<f64>, w: usize) -> Result<Py<PyArray2<f64>>, Error> {
    let n = v.len() / w;
    array(py, v, Ix2(n, w))
}

/// A read-only `(n,)` array over `v`, like [`rows`].
pub fn col(py: Python<'_>, v: Vec<f64>) -> Result<Py<PyArray1<f64>>, Error> {
    let n = v.len();
    array(py, v, Ix1(n))
}

fn array<D: Dimension>(py: Python<'_>, v: Vec<f64>, shape: D) -> Result<Py<PyArray<f64, D>>, Error> {
    let internal = |e: &dyn std::fmt::Display| Error::Internal(format!("cannot hand a result column to numpy: {e}"));
    let owner = Bound::new(py, ResultBuffer(v)).map_err(|e| internal(&e))?;
    let view = ArrayView::from_shape(shape, &owner.get().0[..]).map_err(|e| internal(&e))?;
    // SAFETY: `owner` becomes the array's base and is frozen: its buffer is
    // neither written nor moved until the base (and so the array) is freed.
    let a = unsafe { PyArray::borrow_from_array(&view, owner.clone().into_any()) };
    Ok(read_only(a)?.unbind())
}
