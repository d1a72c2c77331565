//! `allocate` and `effectiveness`: control allocation of the tilt-rotor
//! (`docs/MODEL.md` §3), from a wanted wrench [Fz, Mx, My, Mz] to four thrusts and
//! four tilts, through the core's allocators.
//!
//! `method="socp"` is qtra-alloc's [`SocpAllocator`], the constrained
//! optimum on clarabel (falling back to the fast allocator, and saying so, if
//! the solver fails), `method="fast"` the core's no-alloc pseudo-inverse with
//! priority desaturation, the real-time path; both for the default aircraft.

use std::cell::RefCell;

use numpy::ndarray::Array2;
use numpy::PyArray;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyInt, PyTuple};

use qtra_alloc::{AllocatorKind, SocpAllocator, SocpSettings};
use qtra_core::allocation::{
    Allocation, Effectiveness, FastAllocator, Limits, Wrench, PITCH_SIGN, ROLL_SIGN, ROTORS, ROWS, SPIN, VARS,
};
use qtra_core::params::Params;

use crate::args;
use crate::error::{guard, Error};

/// The allocation methods `method=` accepts.
pub const METHODS: [&str; 2] = ["socp", "fast"];

thread_local! {
    /// One SOCP allocator per failed-rotor configuration of the default
    /// aircraft, built on first use: repeated calls reuse the solver.
    static DEFAULT_SOCP: RefCell<[Option<SocpAllocator>; ROTORS + 1]> =
        const { RefCell::new([None, None, None, None, None]) };
}

/// `wrench` allocated by `kind` for the aircraft `params` with rotor
/// `failed` out. The SOCP has the offline settings (a 100 ms time limit:
/// outside a control loop, a busy machine should not turn an answer into a
/// fallback); it is set up once per rotor configuration for the default
/// aircraft, and per call for any other.
fn allocate_for(params: &Params, w: &Wrench, kind: AllocatorKind, failed: Option<usize>) -> Result<Allocation, Error> {
    match kind {
        AllocatorKind::Fast => {
            let fast = FastAllocator::new(Effectiveness::from_params(params)?, Limits::from_params(params)?, failed)?;
            Ok(fast.allocate(w)?)
        }
        AllocatorKind::Socp if *params != Params::default() => {
            Ok(SocpAllocator::new(params, failed, SocpSettings::OFFLINE)?.allocate(w)?)
        }
        AllocatorKind::Socp => DEFAULT_SOCP.with(|cell| {
            let mut cache = cell.borrow_mut();
            let slot = &mut cache[failed.unwrap_or(ROTORS)];
            if slot.is_none() {
                *slot = Some(SocpAllocator::new(params, failed, SocpSettings::OFFLINE)?);
            }
            Ok(slot.as_mut().expect("just built").allocate(w)?)
        }),
    }
}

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
    let (v, shape) = args::vector("wrench", obj)?;
    if shape != [4] {
        return Err(Error::Arg(format!(
            "wrench must have shape (4,): [Fz, Mx, My, Mz] (N, N·m), got {} values in shape {:?}: {}",
            v.len(),
            shape,
            args::show(obj)
        )));
    }
    qtra_core::error::finite_all("wrench", &v)?;
    Ok(Wrench::new(v[0], v[1], v[2], v[3]))
}

/// One allocation; the arguments are those of `qtra.allocate` (`docs/API.md`).
#[pyfunction]
#[pyo3(signature = (wrench, method, failed_rotor, aircraft=None))]
pub fn allocate<'py>(
    py: Python<'py>,
    wrench: &Bound<'py, PyAny>,
    method: &Bound<'py, PyAny>,
    failed_rotor: &Bound<'py, PyAny>,
    aircraft: Option<&Bound<'py, PyAny>>,
) -> Result<AllocResult, Error> {
    guard(|| {
        let w = self::wrench(wrench)?;
        let method = args::choice("method", method, &METHODS)?;
        let failed = self::failed_rotor(failed_rotor)?;
        let params = crate::aircraft::aircraft_arg("aircraft", aircraft, Params::default())?;
        let kind = AllocatorKind::from_name(method).expect("name taken from METHODS");
        let allocation = allocate_for(&params, &w, kind, failed)?;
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
#[pyo3(signature = (aircraft=None))]
pub fn effectiveness<'py>(py: Python<'py>, aircraft: Option<&Bound<'py, PyAny>>) -> Result<Bound<'py, PyDict>, Error> {
    guard(|| {
        let params = crate::aircraft::aircraft_arg("aircraft", aircraft, Params::default())?;
        let eff = Effectiveness::from_params(&params)?;
        let lim = Limits::from_params(&params)?;
        let internal = |e: PyErr| Error::Internal(e.to_string());
        let d = PyDict::new(py);
        let m = eff.matrix();
        let matrix: Vec<f64> = (0..ROWS).flat_map(|r| (0..VARS).map(move |c| m[(r, c)])).collect();
        let matrix = Array2::from_shape_vec((ROWS, VARS), matrix).map_err(|e| Error::Internal(e.to_string()))?;
        let pos: Vec<f64> = (0..ROTORS).flat_map(|i| eff.position(i).iter().copied().collect::<Vec<_>>()).collect();
        let pos = Array2::from_shape_vec((ROTORS, 3), pos).map_err(|e| Error::Internal(e.to_string()))?;
        let set = |k: &str, v: Bound<'py, PyAny>| d.set_item(k, v).map_err(internal);
        set("matrix", PyArray::from_owned_array(py, matrix).into_any())?;
        set("positions", PyArray::from_owned_array(py, pos).into_any())?;
        let vec = |x: &[f64]| PyArray::from_vec(py, x.to_vec()).into_any();
        set("arm", vec(params.arm.as_slice()))?;
        set("spin", vec(&SPIN))?;
        set("roll_sign", vec(&ROLL_SIGN))?;
        set("pitch_sign", vec(&PITCH_SIGN))?;
        set("rotor_speed_range", vec(&[params.rotor_speed_min, params.rotor_speed_max]))?;
        let put = |k: &str, v: f64| d.set_item(k, v).map_err(internal);
        put("torque_ratio", eff.torque_ratio)?;
        put("thrust_min", lim.t_min)?;
        put("thrust_max", lim.t_max)?;
        put("tilt_max", lim.tilt_max)?;
        put("tilt_rate_max", params.tilt_rate_max)?;
        put("k_thrust", params.k_thrust)?;
        put("k_torque", params.k_torque)?;
        let rows = ["Fz", "Mx", "My", "Mz", "Fx"];
        let columns = ["X0", "X1", "X2", "X3", "Y0", "Y1", "Y2", "Y3"];
        d.set_item("rows", PyTuple::new(py, rows).map_err(internal)?).map_err(internal)?;
        d.set_item("columns", PyTuple::new(py, columns).map_err(internal)?).map_err(internal)?;
        let tilt_axis = "each rotor tilts about the body Y axis; gamma > 0 tilts its thrust aft (-X)";
        d.set_item("tilt_axis", tilt_axis).map_err(internal)?;
        Ok(d)
    })
}
