//! Sliding-mode control with a boundary layer: eq (19)–(21) with sgn(s)
//! replaced by sat(s/φ_b):
//!
//! ```text
//! u = Γ⁻¹(−c⊙ė + r̈ − f(y) − η⊙sat(s/φ_b)),    sat(z) = clamp(z, −1, 1)
//! ```
//!
//! ℜ̂ = 0 in eq (19), memoryless like [`Smc`](super::Smc).

use super::{inputs_ok, Assumptions, Condition, Controller, Law, Output, ParamSet, SmcGains, Status, Surface};
use crate::error::Error;
use crate::model::NominalModel;
use crate::params::Inertia;
use crate::scenario::RefSample;
use crate::{State, Vec3};
crate::gains! {
    /// Gains of [`SmcSat`].
    pub struct SmcSatGains for SmcSat {
        /// Surface slope c > 0, eq (17).
        c: Vec3, "1/s", Positive, log(0.5, 50.0);
        /// Switching gain η ≥ 0.
        eta: Vec3, "rad/s²", NonNegative, log(0.01, 50.0);
        /// Boundary-layer width φ_b > 0 (units of s).
        phi: Vec3, "rad/s", Positive, log(1e-4, 1.0);
    }
    conditions = reaching;
}

/// Outside the boundary layer |s| > φ the law is plain SMC's, so the same
/// η > D makes the layer attractive and invariant; inside it the error is
/// bounded by |s| ≤ φ (Slotine & Li 1991, §7.2).
fn reaching(g: &SmcSatGains, a: &Assumptions, each: &mut dyn FnMut(Condition)) {
    for k in 0..3 {
        each(Condition { name: "η > D", source: super::smc::SLOTINE_LI, channel: k, lhs: g.eta[k], rhs: a.disturbance[k], strict: true });
    }
}

impl Default for SmcSatGains {
    /// [`SmcGains::default`] with a boundary layer of 0.02 rad/s.
    fn default() -> Self {
        let SmcGains { c, eta } = SmcGains::default();
        SmcSatGains { c, eta, phi: Vec3::repeat(0.02) }
    }
}
/// SMC with a boundary layer: sgn(s) replaced by sat(s/φ_b).
#[derive(Debug, Clone)]
pub struct SmcSat {
    gains: SmcSatGains,
    model: NominalModel,
    out: Output,
}

impl Law for SmcSat {
    const NAME: &'static str = "smc_sat";
    type Gains = SmcSatGains;
    fn new(gains: SmcSatGains, inertia: &Inertia) -> Result<Self, Error> {
        gains.validate()?;
        inertia.validate()?;
        Ok(SmcSat { gains, model: NominalModel::new(*inertia), out: Output::START })
    }
    fn gains(&self) -> &SmcSatGains {
        &self.gains
    }
}

impl Controller for SmcSat {
    #[inline]
    fn update(&mut self, y: &State, r: &RefSample, h: f64) -> Vec3 {
        let g = &self.gains;
        let sf = Surface::new(&self.model, &g.c, y, r);
        let sat = sf.s.component_div(&g.phi).map(|z| z.clamp(-1.0, 1.0));
        let u = self.model.tensor() * (sf.v_eq - g.eta.component_mul(&sat));
        let status = Status { sliding: sf.s, ..Status::EMPTY };
        self.out.commit(inputs_ok(y, r, h), u, status).0
    }
    fn reset(&mut self) {
        self.out = Output::START;
    }
    fn status(&self) -> Status {
        self.out.status
    }
    fn name(&self) -> &'static str {
        Self::NAME
    }
}
