//! Every controller's parameters under one type, addressable by the key
//! names of the Python API's `gains` dict (`API.md`).
//!
//! A key maps to a flat slice of `f64` (per-channel vectors are 3 values,
//! roll/pitch/yaw; the RBF arrays are flattened row-major). This is the one
//! place that knows the names: the bindings set keys from a dict, the tuner
//! writes particles through the same keys, the reports print them.

use super::{AnyController, ControllerKind, Dipid, DipidGains, Smc, SmcGains, SmcSat, SmcSatGains, Stsmc, StsmcGains};
use crate::error::Error;
use crate::params::Inertia;
use crate::Vec3;

/// The parameters of any controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AnyGains {
    /// [`DipidGains`].
    Dipid(DipidGains),
    /// [`SmcGains`].
    Smc(SmcGains),
    /// [`SmcSatGains`].
    SmcSat(SmcSatGains),
    /// [`StsmcGains`].
    Stsmc(StsmcGains),
}

/// A parameter's name and its number of values.
pub type Key = (&'static str, usize);

impl AnyGains {
    /// The core's hand-picked defaults of `kind` (the shipped, tuned sets
    /// live std-side and override these).
    pub fn default_for(kind: ControllerKind) -> AnyGains {
        match kind {
            ControllerKind::Dipid => AnyGains::Dipid(DipidGains::default()),
            ControllerKind::Smc => AnyGains::Smc(SmcGains::default()),
            ControllerKind::SmcSat => AnyGains::SmcSat(SmcSatGains::default()),
            ControllerKind::Stsmc => AnyGains::Stsmc(StsmcGains::default()),
        }
    }

    /// Which controller these gains are for.
    pub fn kind(&self) -> ControllerKind {
        match self {
            AnyGains::Dipid(_) => ControllerKind::Dipid,
            AnyGains::Smc(_) => ControllerKind::Smc,
            AnyGains::SmcSat(_) => ControllerKind::SmcSat,
            AnyGains::Stsmc(_) => ControllerKind::Stsmc,
        }
    }

    /// The keys of this controller, in a fixed order.
    pub fn keys(&self) -> &'static [Key] {
        keys_of(self.kind())
    }

    /// The keys as one comma-separated string, for error messages.
    pub fn key_list(&self) -> &'static str {
        match self.kind() {
            ControllerKind::Dipid => "kp, ki, kd, i_max",
            ControllerKind::Smc => "c, eta",
            ControllerKind::SmcSat => "c, eta, phi",
            ControllerKind::Stsmc => "c, k1, k2",
        }
    }

    /// The values of `key`, or `None` for a key this controller lacks.
    pub fn get(&self, key: &str) -> Option<&[f64]> {
        let v: &Vec3 = match (self, key) {
            (AnyGains::Dipid(g), "kp") => &g.kp,
            (AnyGains::Dipid(g), "ki") => &g.ki,
            (AnyGains::Dipid(g), "kd") => &g.kd,
            (AnyGains::Dipid(g), "i_max") => &g.i_max,
            (AnyGains::Smc(g), "c") => &g.c,
            (AnyGains::Smc(g), "eta") => &g.eta,
            (AnyGains::SmcSat(g), "c") => &g.c,
            (AnyGains::SmcSat(g), "eta") => &g.eta,
            (AnyGains::SmcSat(g), "phi") => &g.phi,
            (AnyGains::Stsmc(g), "c") => &g.c,
            (AnyGains::Stsmc(g), "k1") => &g.k1,
            (AnyGains::Stsmc(g), "k2") => &g.k2,
            _ => return None,
        };
        Some(v.as_slice())
    }

    /// Overwrites `key` with `values` (checked for length, not for range:
    /// [`AnyGains::validate`] and the controller constructors do that).
    pub fn set(&mut self, key: &str, values: &[f64]) -> Result<(), Error> {
        let list = self.key_list();
        let arg = self.keys().iter().find(|(k, _)| *k == key).map(|(k, _)| *k);
        let Some(arg) = arg else {
            return Err(Error::UnknownName { arg: "gains key", expected: list });
        };
        let v: &mut Vec3 = match (self, key) {
            (AnyGains::Dipid(g), "kp") => &mut g.kp,
            (AnyGains::Dipid(g), "ki") => &mut g.ki,
            (AnyGains::Dipid(g), "kd") => &mut g.kd,
            (AnyGains::Dipid(g), "i_max") => &mut g.i_max,
            (AnyGains::Smc(g), "c") => &mut g.c,
            (AnyGains::Smc(g), "eta") => &mut g.eta,
            (AnyGains::SmcSat(g), "c") => &mut g.c,
            (AnyGains::SmcSat(g), "eta") => &mut g.eta,
            (AnyGains::SmcSat(g), "phi") => &mut g.phi,
            (AnyGains::Stsmc(g), "c") => &mut g.c,
            (AnyGains::Stsmc(g), "k1") => &mut g.k1,
            (AnyGains::Stsmc(g), "k2") => &mut g.k2,
            _ => unreachable!("key list and match agree"),
        };
        if values.len() != 3 {
            return Err(Error::Shape { arg, expected: 3, got: values.len() });
        }
        v.copy_from_slice(values);
        Ok(())
    }

    /// The controller's own validation.
    pub fn validate(&self) -> Result<(), Error> {
        match self {
            AnyGains::Dipid(g) => g.validate(),
            AnyGains::Smc(g) => g.validate(),
            AnyGains::SmcSat(g) => g.validate(),
            AnyGains::Stsmc(g) => g.validate(),
        }
    }

    /// The controller with these gains on the nominal model of `inertia`.
    pub fn build(&self, inertia: &Inertia) -> Result<AnyController, Error> {
        Ok(match *self {
            AnyGains::Dipid(g) => AnyController::Dipid(Dipid::new(g, inertia)?),
            AnyGains::Smc(g) => AnyController::Smc(Smc::new(g, inertia)?),
            AnyGains::SmcSat(g) => AnyController::SmcSat(SmcSat::new(g, inertia)?),
            AnyGains::Stsmc(g) => AnyController::Stsmc(Stsmc::new(g, inertia)?),
        })
    }
}

/// The keys of a controller, in a fixed order.
pub fn keys_of(kind: ControllerKind) -> &'static [Key] {
    match kind {
        ControllerKind::Dipid => &[("kp", 3), ("ki", 3), ("kd", 3), ("i_max", 3)],
        ControllerKind::Smc => &[("c", 3), ("eta", 3)],
        ControllerKind::SmcSat => &[("c", 3), ("eta", 3), ("phi", 3)],
        ControllerKind::Stsmc => &[("c", 3), ("k1", 3), ("k2", 3)],
    }
}
