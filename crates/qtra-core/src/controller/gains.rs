//! Every controller's parameters under one type, addressable by the key
//! names of the Python API's `gains` dict (`docs/API.md`).
//!
//! A key maps to a flat slice of `f64` (per-channel vectors are 3 values,
//! roll/pitch/yaw; the RBF arrays are flattened row-major). This is the one
//! place that knows the names: the bindings set keys from a dict, the tuner
//! writes particles through the same keys, the reports print them.

use super::{
    Annsmc, AnnsmcGains, AnyController, Cnnsmc, CnnsmcGains, ControllerKind, Dipid, DipidGains, Smc, SmcGains, SmcSat,
    SmcSatGains, Stsmc, StsmcGains,
};
use crate::error::Error;
use crate::params::Inertia;

/// The parameters of any controller.
// The RBF variants are a few hundred bytes; boxing them would allocate,
// which the core never does, and a particle is written into them by value.
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum AnyGains {
    /// [`AnnsmcGains`].
    Annsmc(AnnsmcGains),
    /// [`CnnsmcGains`].
    Cnnsmc(CnnsmcGains),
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
            ControllerKind::Annsmc => AnyGains::Annsmc(AnnsmcGains::default()),
            ControllerKind::Cnnsmc => AnyGains::Cnnsmc(CnnsmcGains::default()),
            ControllerKind::Dipid => AnyGains::Dipid(DipidGains::default()),
            ControllerKind::Smc => AnyGains::Smc(SmcGains::default()),
            ControllerKind::SmcSat => AnyGains::SmcSat(SmcSatGains::default()),
            ControllerKind::Stsmc => AnyGains::Stsmc(StsmcGains::default()),
        }
    }

    /// Which controller these gains are for.
    pub fn kind(&self) -> ControllerKind {
        match self {
            AnyGains::Annsmc(_) => ControllerKind::Annsmc,
            AnyGains::Cnnsmc(_) => ControllerKind::Cnnsmc,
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
            ControllerKind::Annsmc => {
                "c, eta, centers, widths, weights, gamma, kappa, margin, lambda, w_max, mu_max, tau_s, rho"
            }
            ControllerKind::Cnnsmc => "c, eta, centers, widths, weights, gamma, w_max",
            ControllerKind::Dipid => "kp, ki, kd, i_max",
            ControllerKind::Smc => "c, eta",
            ControllerKind::SmcSat => "c, eta, phi",
            ControllerKind::Stsmc => "c, k1, k2",
        }
    }

    /// The values of `key`, or `None` for a key this controller lacks. The
    /// RBF arrays come flattened row-major: `centers` as
    /// `[channel][unit][input]` (3×4×2), `widths` and `weights` as
    /// `[channel][unit]` (3×4).
    pub fn get(&self, key: &str) -> Option<&[f64]> {
        Some(match (self, key) {
            (AnyGains::Annsmc(g), "c") => g.c.as_slice(),
            (AnyGains::Annsmc(g), "eta") => g.eta.as_slice(),
            (AnyGains::Annsmc(g), "centers") => g.centers.as_flattened().as_flattened(),
            (AnyGains::Annsmc(g), "widths") => g.widths.as_flattened(),
            (AnyGains::Annsmc(g), "weights") => g.weights.as_flattened(),
            (AnyGains::Annsmc(g), "gamma") => g.gamma.as_slice(),
            (AnyGains::Annsmc(g), "kappa") => g.kappa.as_slice(),
            (AnyGains::Annsmc(g), "margin") => g.margin.as_slice(),
            (AnyGains::Annsmc(g), "lambda") => g.lambda.as_slice(),
            (AnyGains::Annsmc(g), "w_max") => g.w_max.as_slice(),
            (AnyGains::Annsmc(g), "mu_max") => g.mu_max.as_slice(),
            (AnyGains::Annsmc(g), "tau_s") => g.tau_s.as_slice(),
            (AnyGains::Annsmc(g), "rho") => g.rho.as_slice(),
            (AnyGains::Cnnsmc(g), "c") => g.c.as_slice(),
            (AnyGains::Cnnsmc(g), "eta") => g.eta.as_slice(),
            (AnyGains::Cnnsmc(g), "centers") => g.centers.as_flattened().as_flattened(),
            (AnyGains::Cnnsmc(g), "widths") => g.widths.as_flattened(),
            (AnyGains::Cnnsmc(g), "weights") => g.weights.as_flattened(),
            (AnyGains::Cnnsmc(g), "gamma") => g.gamma.as_slice(),
            (AnyGains::Cnnsmc(g), "w_max") => g.w_max.as_slice(),
            (AnyGains::Dipid(g), "kp") => g.kp.as_slice(),
            (AnyGains::Dipid(g), "ki") => g.ki.as_slice(),
            (AnyGains::Dipid(g), "kd") => g.kd.as_slice(),
            (AnyGains::Dipid(g), "i_max") => g.i_max.as_slice(),
            (AnyGains::Smc(g), "c") => g.c.as_slice(),
            (AnyGains::Smc(g), "eta") => g.eta.as_slice(),
            (AnyGains::SmcSat(g), "c") => g.c.as_slice(),
            (AnyGains::SmcSat(g), "eta") => g.eta.as_slice(),
            (AnyGains::SmcSat(g), "phi") => g.phi.as_slice(),
            (AnyGains::Stsmc(g), "c") => g.c.as_slice(),
            (AnyGains::Stsmc(g), "k1") => g.k1.as_slice(),
            (AnyGains::Stsmc(g), "k2") => g.k2.as_slice(),
            _ => return None,
        })
    }

    /// The values of `key`, writable.
    fn get_mut(&mut self, key: &str) -> Option<&mut [f64]> {
        Some(match (self, key) {
            (AnyGains::Annsmc(g), "c") => g.c.as_mut_slice(),
            (AnyGains::Annsmc(g), "eta") => g.eta.as_mut_slice(),
            (AnyGains::Annsmc(g), "centers") => g.centers.as_flattened_mut().as_flattened_mut(),
            (AnyGains::Annsmc(g), "widths") => g.widths.as_flattened_mut(),
            (AnyGains::Annsmc(g), "weights") => g.weights.as_flattened_mut(),
            (AnyGains::Annsmc(g), "gamma") => g.gamma.as_mut_slice(),
            (AnyGains::Annsmc(g), "kappa") => g.kappa.as_mut_slice(),
            (AnyGains::Annsmc(g), "margin") => g.margin.as_mut_slice(),
            (AnyGains::Annsmc(g), "lambda") => g.lambda.as_mut_slice(),
            (AnyGains::Annsmc(g), "w_max") => g.w_max.as_mut_slice(),
            (AnyGains::Annsmc(g), "mu_max") => g.mu_max.as_mut_slice(),
            (AnyGains::Annsmc(g), "tau_s") => g.tau_s.as_mut_slice(),
            (AnyGains::Annsmc(g), "rho") => g.rho.as_mut_slice(),
            (AnyGains::Cnnsmc(g), "c") => g.c.as_mut_slice(),
            (AnyGains::Cnnsmc(g), "eta") => g.eta.as_mut_slice(),
            (AnyGains::Cnnsmc(g), "centers") => g.centers.as_flattened_mut().as_flattened_mut(),
            (AnyGains::Cnnsmc(g), "widths") => g.widths.as_flattened_mut(),
            (AnyGains::Cnnsmc(g), "weights") => g.weights.as_flattened_mut(),
            (AnyGains::Cnnsmc(g), "gamma") => g.gamma.as_mut_slice(),
            (AnyGains::Cnnsmc(g), "w_max") => g.w_max.as_mut_slice(),
            (AnyGains::Dipid(g), "kp") => g.kp.as_mut_slice(),
            (AnyGains::Dipid(g), "ki") => g.ki.as_mut_slice(),
            (AnyGains::Dipid(g), "kd") => g.kd.as_mut_slice(),
            (AnyGains::Dipid(g), "i_max") => g.i_max.as_mut_slice(),
            (AnyGains::Smc(g), "c") => g.c.as_mut_slice(),
            (AnyGains::Smc(g), "eta") => g.eta.as_mut_slice(),
            (AnyGains::SmcSat(g), "c") => g.c.as_mut_slice(),
            (AnyGains::SmcSat(g), "eta") => g.eta.as_mut_slice(),
            (AnyGains::SmcSat(g), "phi") => g.phi.as_mut_slice(),
            (AnyGains::Stsmc(g), "c") => g.c.as_mut_slice(),
            (AnyGains::Stsmc(g), "k1") => g.k1.as_mut_slice(),
            (AnyGains::Stsmc(g), "k2") => g.k2.as_mut_slice(),
            _ => return None,
        })
    }

    /// Overwrites `key` with `values` (checked for length, not for range:
    /// [`AnyGains::validate`] and the controller constructors do that).
    pub fn set(&mut self, key: &str, values: &[f64]) -> Result<(), Error> {
        let list = self.key_list();
        let Some(&(arg, n)) = self.keys().iter().find(|(k, _)| *k == key) else {
            return Err(Error::UnknownName { arg: "gains key", expected: list });
        };
        if values.len() != n {
            return Err(Error::Shape { arg, expected: n, got: values.len() });
        }
        let slot = self.get_mut(key).expect("key list and match agree");
        slot.copy_from_slice(values);
        Ok(())
    }

    /// The controller's own validation.
    pub fn validate(&self) -> Result<(), Error> {
        match self {
            AnyGains::Annsmc(g) => g.validate(),
            AnyGains::Cnnsmc(g) => g.validate(),
            AnyGains::Dipid(g) => g.validate(),
            AnyGains::Smc(g) => g.validate(),
            AnyGains::SmcSat(g) => g.validate(),
            AnyGains::Stsmc(g) => g.validate(),
        }
    }

    /// The controller with these gains on the nominal model of `inertia`.
    pub fn build(&self, inertia: &Inertia) -> Result<AnyController, Error> {
        Ok(match *self {
            AnyGains::Annsmc(g) => AnyController::Annsmc(Annsmc::new(g, inertia)?),
            AnyGains::Cnnsmc(g) => AnyController::Cnnsmc(Cnnsmc::new(g, inertia)?),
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
        ControllerKind::Annsmc => &[
            ("c", 3),
            ("eta", 3),
            ("centers", 24),
            ("widths", 12),
            ("weights", 12),
            ("gamma", 3),
            ("kappa", 3),
            ("margin", 3),
            ("lambda", 3),
            ("w_max", 3),
            ("mu_max", 3),
            ("tau_s", 3),
            ("rho", 3),
        ],
        ControllerKind::Cnnsmc => {
            &[("c", 3), ("eta", 3), ("centers", 24), ("widths", 12), ("weights", 12), ("gamma", 3), ("w_max", 3)]
        }
        ControllerKind::Dipid => &[("kp", 3), ("ki", 3), ("kd", 3), ("i_max", 3)],
        ControllerKind::Smc => &[("c", 3), ("eta", 3)],
        ControllerKind::SmcSat => &[("c", 3), ("eta", 3), ("phi", 3)],
        ControllerKind::Stsmc => &[("c", 3), ("k1", 3), ("k2", 3)],
    }
}
