//! Super-twisting sliding-mode control (the paper's reference [30]):
//!
//! ```text
//! u = Γ⁻¹(−c⊙ė + r̈ − f(y) − k1⊙|s|^½⊙sgn(s) + v),   v̇ = −k2⊙sgn(s)
//! ```
//!
//! The integral term v is advanced by explicit Euler after u is formed, so
//! the output of step k uses v_k (the same zero-order-hold timing as the
//! plant input).

use super::{finite3, inputs_ok, sgn3, Controller, ControllerKind, Output, Status, Surface};
use crate::error::{non_negative_all, positive_all, Error};
use crate::model::NominalModel;
use crate::params::Inertia;
use crate::scenario::RefSample;
use crate::{State, Vec3};

/// Gains of [`Stsmc`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StsmcGains {
    /// Surface slope c > 0, 1/s.
    pub c: Vec3,
    /// Proportional twisting gain k1 ≥ 0.
    pub k1: Vec3,
    /// Integral twisting gain k2 ≥ 0.
    pub k2: Vec3,
}

impl StsmcGains {
    /// c > 0, k1, k2 ≥ 0, all finite.
    pub fn validate(&self) -> Result<(), Error> {
        positive_all("c", self.c.as_slice())?;
        non_negative_all("k1", self.k1.as_slice())?;
        non_negative_all("k2", self.k2.as_slice())
    }
}

impl Default for StsmcGains {
    /// Hand-picked from the usual k1 = 1.5√L, k2 = 1.1·L with L ≈ 2 rad/s³,
    /// the Case 3 disturbance rate (a·π) with margin.
    fn default() -> Self {
        StsmcGains { c: Vec3::repeat(5.0), k1: Vec3::repeat(2.1), k2: Vec3::repeat(2.2) }
    }
}

/// Super-twisting SMC.
#[derive(Debug, Clone)]
pub struct Stsmc {
    gains: StsmcGains,
    model: NominalModel,
    /// The integral term v, rad/s².
    v: Vec3,
    out: Output,
}

impl Stsmc {
    /// A controller on the nominal model of `inertia`, gains validated.
    pub fn new(gains: StsmcGains, inertia: &Inertia) -> Result<Self, Error> {
        gains.validate()?;
        inertia.validate()?;
        Ok(Stsmc { gains, model: NominalModel::new(*inertia), v: Vec3::zeros(), out: Output::START })
    }

    /// The gains.
    pub fn gains(&self) -> &StsmcGains {
        &self.gains
    }
}

impl Controller for Stsmc {
    #[inline]
    fn update(&mut self, y: &State, r: &RefSample, h: f64) -> Vec3 {
        let g = &self.gains;
        let sf = Surface::new(&self.model, &g.c, y, r);
        let sign = sgn3(&sf.s);
        let root = sf.s.map(|s| libm::sqrt(s.abs()));
        let u = self.model.tensor() * (sf.v_eq - g.k1.component_mul(&root).component_mul(&sign) + self.v);
        let v_next = self.v - g.k2.component_mul(&sign) * h;
        let status = Status { sliding: sf.s, integrator: self.v, ..Status::EMPTY };
        let (u, committed) = self.out.commit(inputs_ok(y, r, h) && finite3(&v_next), u, status);
        if committed {
            self.v = v_next;
        }
        u
    }
    fn reset(&mut self) {
        self.v = Vec3::zeros();
        self.out = Output::START;
    }
    fn status(&self) -> Status {
        self.out.status
    }
    fn kind(&self) -> ControllerKind {
        ControllerKind::Stsmc
    }
}
