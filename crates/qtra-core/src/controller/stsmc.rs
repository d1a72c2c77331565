//! Super-twisting sliding-mode control (the paper's reference [30]):
//!
//! ```text
//! u = Γ⁻¹(−c⊙ė + r̈ − f(y) − k1⊙|s|^½⊙sgn(s) + v),   v̇ = −k2⊙sgn(s)
//! ```
//!
//! The integral term v is advanced by explicit Euler after u is formed, so
//! the output of step k uses v_k (the same zero-order-hold timing as the
//! plant input).

use super::{finite3, inputs_ok, sgn3, Controller, Law, Output, ParamSet, Status, Surface};
use crate::error::Error;
use crate::model::NominalModel;
use crate::params::Inertia;
use crate::scenario::RefSample;
use crate::{State, Vec3};

crate::gains! {
    /// Gains of [`Stsmc`].
    pub struct StsmcGains for Stsmc {
        /// Surface slope c > 0.
        c: Vec3, "1/s", Positive, log(0.5, 50.0);
        /// Proportional twisting gain k1 ≥ 0.
        k1: Vec3, "rad^½/s^(3/2)", NonNegative, log(0.01, 50.0);
        /// Integral twisting gain k2 ≥ 0.
        k2: Vec3, "rad/s³", NonNegative, log(0.01, 50.0);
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

impl Law for Stsmc {
    const NAME: &'static str = "stsmc";
    type Gains = StsmcGains;
    fn new(gains: StsmcGains, inertia: &Inertia) -> Result<Self, Error> {
        gains.validate()?;
        inertia.validate()?;
        Ok(Stsmc { gains, model: NominalModel::new(*inertia), v: Vec3::zeros(), out: Output::START })
    }
    fn gains(&self) -> &StsmcGains {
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
    fn name(&self) -> &'static str {
        Self::NAME
    }
}
