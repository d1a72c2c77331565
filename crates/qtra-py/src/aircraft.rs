//! `qtra.Aircraft`: the physical parameters of the aircraft (`docs/MODEL.md`
//! §1 and §3) as one validated, immutable, picklable value; `qtra.Aircraft()`
//! is Table 1 and the project's rigid-body choices.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use qtra_core::params::{Inertia, Params};
use qtra_core::Vec3;

use crate::args;
use crate::error::Error;

/// The fields' Python names, in constructor order (`to_dict`, `from_dict`, repr).
const FIELDS: [&str; 17] = [
    "mass",
    "ixx",
    "iyy",
    "izz",
    "ixz",
    "torque_limit",
    "arm",
    "k_thrust",
    "k_torque",
    "rotor_speed_min",
    "rotor_speed_max",
    "tilt_max",
    "tilt_rate_max",
    "motor_tau",
    "servo_tau",
    "rotor_inertia",
    "g",
];

/// The Python field a core error names (`u_max` is `torque_limit` here).
fn field_of(core_arg: &str) -> &str {
    match core_arg {
        "u_max" => "torque_limit",
        "inertia.ixx" => "ixx",
        "inertia.iyy" => "iyy",
        "inertia.izz" => "izz",
        "inertia.ixz" => "ixz",
        "inertia.ixx*izz-ixz^2" => "ixx*izz - ixz² (the inertia tensor must be positive definite)",
        other => other,
    }
}

/// A core validation error in the Python fields' names.
fn refused(e: qtra_core::Error) -> Error {
    match e {
        qtra_core::Error::Invalid { arg, index, rule, value } => {
            let at = index.map(|i| format!("[{i}]")).unwrap_or_default();
            Error::Arg(format!("Aircraft: {}{at} must be {rule}, got {value}", field_of(arg)))
        }
        other => Error::Core(other),
    }
}

/// The aircraft.
#[pyclass(frozen, eq, module = "qtra", name = "Aircraft")]
#[derive(Debug, Clone, PartialEq)]
pub struct Aircraft {
    /// The core's parameters.
    pub params: Params,
}

fn vec3(arg: &str, obj: &Bound<'_, PyAny>) -> Result<Vec3, Error> {
    let (v, _) = args::vector(arg, obj)?;
    if v.len() != 3 {
        return Err(Error::Arg(format!("Aircraft: {arg} must have 3 values, got {}", v.len())));
    }
    Ok(Vec3::new(v[0], v[1], v[2]))
}

#[pymethods]
impl Aircraft {
    #[new]
    #[pyo3(signature = (*, mass=None, ixx=None, iyy=None, izz=None, ixz=None, torque_limit=None, arm=None,
        k_thrust=None, k_torque=None, rotor_speed_min=None, rotor_speed_max=None, tilt_max=None,
        tilt_rate_max=None, motor_tau=None, servo_tau=None, rotor_inertia=None, g=None),
        text_signature = "(*, mass=6.25, ixx=4.568, iyy=3.109, izz=2.796, ixz=0.028, torque_limit=(12.0, 12.0, 4.0), \
        arm=(0.4, 0.4, 0.4), k_thrust=4e-05, k_torque=6.666666666666667e-07, rotor_speed_min=100.0, \
        rotor_speed_max=900.0, tilt_max=0.2617993877991494, tilt_rate_max=2.0, motor_tau=0.02, servo_tau=0.05, \
        rotor_inertia=0.0002, g=9.81)")]
    #[allow(clippy::too_many_arguments)]
    fn new(
        mass: Option<&Bound<'_, PyAny>>,
        ixx: Option<&Bound<'_, PyAny>>,
        iyy: Option<&Bound<'_, PyAny>>,
        izz: Option<&Bound<'_, PyAny>>,
        ixz: Option<&Bound<'_, PyAny>>,
        torque_limit: Option<&Bound<'_, PyAny>>,
        arm: Option<&Bound<'_, PyAny>>,
        k_thrust: Option<&Bound<'_, PyAny>>,
        k_torque: Option<&Bound<'_, PyAny>>,
        rotor_speed_min: Option<&Bound<'_, PyAny>>,
        rotor_speed_max: Option<&Bound<'_, PyAny>>,
        tilt_max: Option<&Bound<'_, PyAny>>,
        tilt_rate_max: Option<&Bound<'_, PyAny>>,
        motor_tau: Option<&Bound<'_, PyAny>>,
        servo_tau: Option<&Bound<'_, PyAny>>,
        rotor_inertia: Option<&Bound<'_, PyAny>>,
        g: Option<&Bound<'_, PyAny>>,
    ) -> Result<Self, Error> {
        let d = Params::default();
        let real = |name: &str, obj: Option<&Bound<'_, PyAny>>, default: f64| -> Result<f64, Error> {
            match obj {
                None => Ok(default),
                Some(o) => args::real(&format!("Aircraft: {name}"), o),
            }
        };
        let p = Params {
            mass: real("mass", mass, d.mass)?,
            g: real("g", g, d.g)?,
            inertia: Inertia {
                ixx: real("ixx", ixx, d.inertia.ixx)?,
                iyy: real("iyy", iyy, d.inertia.iyy)?,
                izz: real("izz", izz, d.inertia.izz)?,
                ixz: real("ixz", ixz, d.inertia.ixz)?,
            },
            u_max: torque_limit.map(|o| vec3("torque_limit", o)).transpose()?.unwrap_or(d.u_max),
            arm: arm.map(|o| vec3("arm", o)).transpose()?.unwrap_or(d.arm),
            k_thrust: real("k_thrust", k_thrust, d.k_thrust)?,
            k_torque: real("k_torque", k_torque, d.k_torque)?,
            rotor_speed_min: real("rotor_speed_min", rotor_speed_min, d.rotor_speed_min)?,
            rotor_speed_max: real("rotor_speed_max", rotor_speed_max, d.rotor_speed_max)?,
            tilt_max: real("tilt_max", tilt_max, d.tilt_max)?,
            tilt_rate_max: real("tilt_rate_max", tilt_rate_max, d.tilt_rate_max)?,
            motor_tau: real("motor_tau", motor_tau, d.motor_tau)?,
            servo_tau: real("servo_tau", servo_tau, d.servo_tau)?,
            rotor_inertia: real("rotor_inertia", rotor_inertia, d.rotor_inertia)?,
        };
        p.validate().map_err(refused)?;
        qtra_core::allocation::Effectiveness::from_params(&p).map_err(refused)?;
        let limits = qtra_core::allocation::Limits::from_params(&p).map_err(refused)?;
        // The rigid body must be able to hover: four rotors between their
        // least and greatest thrust bracket the weight.
        let weight = p.mass * p.g;
        if !(4.0 * limits.t_min < weight && weight < 4.0 * limits.t_max) {
            return Err(Error::Arg(format!(
                "Aircraft: the rotors cannot hover it: 4 rotors give {:.4} to {:.4} N (k_thrust·rotor_speed²), \
                 the weight mass·g is {weight:.4} N",
                4.0 * limits.t_min,
                4.0 * limits.t_max
            )));
        }
        Ok(Aircraft { params: p })
    }

    /// Every field by name (the constructor's keywords); vectors as tuples.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for name in FIELDS {
            d.set_item(name, self.field(py, name)?)?;
        }
        Ok(d)
    }

    /// The aircraft of a `to_dict()` (missing keys take their defaults;
    /// unknown keys are an error).
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyAny>) -> Result<Self, Error> {
        let Ok(dict) = d.cast::<PyDict>() else {
            return Err(Error::Arg(format!("Aircraft.from_dict takes a dict, got {}", args::show(d))));
        };
        for key in dict.keys() {
            let k: String = key.extract().map_err(|_| Error::Arg(format!("Aircraft keys must be str, got {key}")))?;
            if !FIELDS.contains(&k.as_str()) {
                return Err(Error::Arg(format!(
                    "unknown Aircraft field {k:?}; expected one of: {}",
                    FIELDS.join(", ")
                )));
            }
        }
        let get = |name: &str| dict.get_item(name).ok().flatten();
        Aircraft::new(
            get("mass").as_ref(),
            get("ixx").as_ref(),
            get("iyy").as_ref(),
            get("izz").as_ref(),
            get("ixz").as_ref(),
            get("torque_limit").as_ref(),
            get("arm").as_ref(),
            get("k_thrust").as_ref(),
            get("k_torque").as_ref(),
            get("rotor_speed_min").as_ref(),
            get("rotor_speed_max").as_ref(),
            get("tilt_max").as_ref(),
            get("tilt_rate_max").as_ref(),
            get("motor_tau").as_ref(),
            get("servo_tau").as_ref(),
            get("rotor_inertia").as_ref(),
            get("g").as_ref(),
        )
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let from_dict = slf.get_type().getattr("from_dict")?;
        let state = slf.get().to_dict(py)?;
        Ok((from_dict, PyTuple::new(py, [state])?))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let mut parts = Vec::new();
        for name in FIELDS {
            parts.push(format!("{name}={}", self.field(py, name)?.repr()?));
        }
        Ok(format!("Aircraft({})", parts.join(", ")))
    }

    #[getter]
    fn mass(&self) -> f64 {
        self.params.mass
    }
    #[getter]
    fn ixx(&self) -> f64 {
        self.params.inertia.ixx
    }
    #[getter]
    fn iyy(&self) -> f64 {
        self.params.inertia.iyy
    }
    #[getter]
    fn izz(&self) -> f64 {
        self.params.inertia.izz
    }
    #[getter]
    fn ixz(&self) -> f64 {
        self.params.inertia.ixz
    }
    #[getter]
    fn torque_limit(&self) -> (f64, f64, f64) {
        let u = self.params.u_max;
        (u[0], u[1], u[2])
    }
    #[getter]
    fn arm(&self) -> (f64, f64, f64) {
        let a = self.params.arm;
        (a[0], a[1], a[2])
    }
    #[getter]
    fn k_thrust(&self) -> f64 {
        self.params.k_thrust
    }
    #[getter]
    fn k_torque(&self) -> f64 {
        self.params.k_torque
    }
    #[getter]
    fn rotor_speed_min(&self) -> f64 {
        self.params.rotor_speed_min
    }
    #[getter]
    fn rotor_speed_max(&self) -> f64 {
        self.params.rotor_speed_max
    }
    #[getter]
    fn tilt_max(&self) -> f64 {
        self.params.tilt_max
    }
    #[getter]
    fn tilt_rate_max(&self) -> f64 {
        self.params.tilt_rate_max
    }
    #[getter]
    fn motor_tau(&self) -> f64 {
        self.params.motor_tau
    }
    #[getter]
    fn servo_tau(&self) -> f64 {
        self.params.servo_tau
    }
    #[getter]
    fn rotor_inertia(&self) -> f64 {
        self.params.rotor_inertia
    }
    #[getter]
    fn g(&self) -> f64 {
        self.params.g
    }
}

impl Aircraft {
    fn field<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let p = &self.params;
        let v = match name {
            "torque_limit" => return Ok(self.torque_limit().into_pyobject(py)?.into_any()),
            "arm" => return Ok(self.arm().into_pyobject(py)?.into_any()),
            "mass" => p.mass,
            "ixx" => p.inertia.ixx,
            "iyy" => p.inertia.iyy,
            "izz" => p.inertia.izz,
            "ixz" => p.inertia.ixz,
            "k_thrust" => p.k_thrust,
            "k_torque" => p.k_torque,
            "rotor_speed_min" => p.rotor_speed_min,
            "rotor_speed_max" => p.rotor_speed_max,
            "tilt_max" => p.tilt_max,
            "tilt_rate_max" => p.tilt_rate_max,
            "motor_tau" => p.motor_tau,
            "servo_tau" => p.servo_tau,
            "rotor_inertia" => p.rotor_inertia,
            _ => p.g,
        };
        Ok(v.into_pyobject(py)?.into_any())
    }
}

/// An `aircraft=` / `model=` argument: `None` is `default`.
pub fn aircraft_arg(arg: &str, obj: Option<&Bound<'_, PyAny>>, default: Params) -> Result<Params, Error> {
    match obj {
        None => Ok(default),
        Some(o) if o.is_none() => Ok(default),
        Some(o) => o
            .cast::<Aircraft>()
            .map(|a| a.get().params)
            .map_err(|_| Error::Arg(format!("{arg} must be a qtra.Aircraft or None, got {}", args::show(o)))),
    }
}
