//! `allocate` and `effectiveness`: control allocation of the tilt-rotor
//! (`MODEL.md` §3), from a wanted wrench [Fz, Mx, My, Mz] to four thrusts and
//! four tilts, through the core's allocators.
//!
//! `method="fast"` is the core's no-alloc pseudo-inverse with priority
//! desaturation ([`FastAllocator`]), the real-time fallback. `method="socp"`
//! is the constrained optimum on clarabel, from the `qtra-alloc` crate.

use numpy::ndarray::Array2;
use numpy::PyArray;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyInt};

use qtra_core::allocation::{Allocation, Effectiveness, FastAllocator, Limits, Wrench, ROTORS, ROWS, SPIN, VARS};
use qtra_core::params::Params;

use crate::args;
use crate::error::{guard, Error};

/// The allocation methods `method=` accepts.
pub const METHODS: [&str; 2] = ["socp", "fast"];

/// `None` or a rotor index 0–3.
fn failed_rotor(obj: &Bound<'_, PyAny>) -> Result<Option<usize>, Error> {
    if obj.is_none() {
        return Ok(None);
    }
    let bad = || Error::Arg(format!("failed_rotor must be None or a rotor index 0-3, got {}", args::show(obj)));
    if obj.is_instance_of::<PyBool>() || !(obj.is_instance_of::<PyInt>() || obj.hasattr("__index__").unwrap_or(false)) {
        return Err(bad());
    }
    match obj.extract::<i64>() {
        Ok(i) if (0..ROTORS as i64).contains(&i) => Ok(Some(i as usize)),
        _ => Err(bad()),
    }
}

/// The wanted wrench: four finite numbers [Fz, Mx, My, Mz].
fn wrench(obj: &Bound<'_, PyAny>) -> Result<Wrench, Error> {
    let (v, _) = args::vector("wrench", obj)?;
    if v.len() != 4 {
        return Err(Error::Arg(format!(
            "wrench must have 4 values [Fz, Mx, My, Mz] (N, N·m), got {}: {}",
            v.len(),
            args::show(obj)
        )));
    }
    qtra_core::error::finite_all("wrench", &v)?;
    Ok(Wrench::new(v[0], v[1], v[2], v[3]))
}

/// One allocation; the arguments are those of `qtra.allocate` (`API.md`).
#[pyfunction]
pub fn allocate<'py>(
    py: Python<'py>,
    wrench: &Bound<'py, PyAny>,
    method: &Bound<'py, PyAny>,
    failed_rotor: &Bound<'py, PyAny>,
) -> Result<AllocResult, Error> {
    guard(|| {
        let w = self::wrench(wrench)?;
        let method = args::choice("method", method, &METHODS)?;
        let failed = self::failed_rotor(failed_rotor)?;
        let params = Params::default();
        let allocation: Allocation = match method {
            "fast" => FastAllocator::new(Effectiveness::from_params(&params)?, Limits::from_params(&params)?, failed)?
                .allocate(&w)?,
            _ => {
                return Err(Error::Arg(
                    "method \"socp\" needs the clarabel allocator (crate qtra-alloc), which this build does not \
                     have yet; use method=\"fast\""
                        .into(),
                ))
            }
        };
        Ok(AllocResult::new(py, &allocation, method, failed))
    })
}

/// The outcome of `qtra.allocate`.
#[pyclass(frozen, module = "qtra", name = "AllocResult")]
pub struct AllocResult {
    /// Rotor thrusts T_i, N, (4,).
    #[pyo3(get)]
    thrusts: Py<PyArray<f64, numpy::Ix1>>,
    /// Rotor tilts γ_i, rad, (4,).
    #[pyo3(get)]
    tilts: Py<PyArray<f64, numpy::Ix1>>,
    /// The wrench [Fz, Mx, My, Mz] these produce, (4,).
    #[pyo3(get)]
    achieved: Py<PyArray<f64, numpy::Ix1>>,
    /// Wanted minus achieved, (4,).
    #[pyo3(get)]
    undelivered: Py<PyArray<f64, numpy::Ix1>>,
    /// "solved", "saturated" or "fallback".
    #[pyo3(get)]
    status: &'static str,
    /// The method that produced it.
    #[pyo3(get)]
    method: &'static str,
    /// The failed rotor, if any.
    #[pyo3(get)]
    failed_rotor: Option<usize>,
}

impl AllocResult {
    fn new(py: Python<'_>, a: &Allocation, method: &'static str, failed: Option<usize>) -> AllocResult {
        let v = |x: &[f64]| PyArray::from_vec(py, x.to_vec()).unbind();
        AllocResult {
            thrusts: v(&a.thrusts()),
            tilts: v(&a.tilts()),
            achieved: v(a.achieved.as_slice()),
            undelivered: v(a.undelivered.as_slice()),
            status: a.status.name(),
            method,
            failed_rotor: failed,
        }
    }
}

#[pymethods]
impl AllocResult {
    fn __repr__(&self, py: Python<'_>) -> String {
        let show = |a: &Py<PyArray<f64, numpy::Ix1>>| {
            a.bind(py).repr().map(|s| s.to_string()).unwrap_or_default().replace('\n', "")
        };
        format!(
            "AllocResult(status={:?}, method={:?}, thrusts={}, tilts={})",
            self.status,
            self.method,
            show(&self.thrusts),
            show(&self.tilts)
        )
    }
}

/// The effectiveness matrix, rotor geometry and limits that allocation uses.
#[pyfunction]
pub fn effectiveness<'py>(py: Python<'py>) -> Result<Bound<'py, PyDict>, Error> {
    guard(|| {
        let params = Params::default();
        let eff = Effectiveness::from_params(&params)?;
        let lim = Limits::from_params(&params)?;
        let internal = |e: PyErr| Error::Internal(e.to_string());
        let d = PyDict::new(py);
        let m = eff.matrix();
        let rows: Vec<f64> = (0..ROWS).flat_map(|r| (0..VARS).map(move |c| m[(r, c)])).collect();
        let matrix = Array2::from_shape_vec((ROWS, VARS), rows).map_err(|e| Error::Internal(e.to_string()))?;
        let pos: Vec<f64> = (0..ROTORS).flat_map(|i| eff.position(i).iter().copied().collect::<Vec<_>>()).collect();
        let pos = Array2::from_shape_vec((ROTORS, 3), pos).map_err(|e| Error::Internal(e.to_string()))?;
        let set = |k: &str, v: Bound<'py, PyAny>| d.set_item(k, v).map_err(internal);
        set("matrix", PyArray::from_owned_array(py, matrix).into_any())?;
        set("positions", PyArray::from_owned_array(py, pos).into_any())?;
        set("arm", PyArray::from_vec(py, eff.arm.as_slice().to_vec()).into_any())?;
        set("spin", PyArray::from_vec(py, SPIN.to_vec()).into_any())?;
        let put = |k: &str, v: f64| d.set_item(k, v).map_err(internal);
        put("torque_ratio", eff.torque_ratio)?;
        put("thrust_min", lim.t_min)?;
        put("thrust_max", lim.t_max)?;
        put("tilt_max", lim.tilt_max)?;
        put("k_thrust", params.k_thrust)?;
        put("rotor_speed_min", params.rotor_speed_min)?;
        put("rotor_speed_max", params.rotor_speed_max)?;
        d.set_item("rows", ("Fz", "Mx", "My", "Mz", "Fx")).map_err(internal)?;
        d.set_item("columns", ("X0", "X1", "X2", "X3", "Y0", "Y1", "Y2", "Y3")).map_err(internal)?;
        Ok(d)
    })
}
