//! Sliding-mode control with the sgn switching law, eq (19)–(21):
//!
//! ```text
//! u = Γ⁻¹(−c⊙ė + r̈ − f(y) − η⊙sgn(s)),        sgn(0) = 0
//! ```
//!
//! ℜ̂ = 0 in eq (19): the controller does not know the disturbance. The law
//! is memoryless, so `update` only records the output for logging.

use super::{inputs_ok, sgn3, Assumptions, Condition, Controller, Law, Output, ParamSet, Status, Surface};
use crate::error::Error;
use crate::lanes::{self, gather_gains, LaneLaw, ModelLanes, OutputLanes, RefLanes, SurfaceLanes, S6, V3};
use crate::model::NominalModel;
use crate::params::Inertia;
use crate::scenario::RefSample;
use crate::{Real, StateOf, Vec3, Vec3Of};
crate::gains! {
    /// Gains of [`Smc`].
    pub struct SmcGains for Smc {
        /// Surface slope c > 0, eq (17).
        c: Vec3, "1/s", Positive, log(0.5, 50.0);
        /// Switching gain η ≥ 0, eq (20).
        eta: Vec3, "rad/s²", NonNegative, log(0.001, 20.0);
    }
    conditions = reaching;
}

/// The reaching (sliding) condition: with |ℜ_k| ≤ D_k, eq (18) under this law
/// gives s·ṡ ≤ −(η − D)|s|, which drives s to 0 in finite time iff η > D
/// (Slotine & Li 1991, *Applied Nonlinear Control*, §7.1, eq 7.5).
fn reaching(g: &SmcGains, a: &Assumptions, each: &mut dyn FnMut(Condition)) {
    for k in 0..3 {
        each(Condition { name: "η > D", source: SLOTINE_LI, channel: k, lhs: g.eta[k], rhs: a.disturbance[k], strict: true });
    }
}

/// The reference for the first-order sliding conditions.
pub(crate) const SLOTINE_LI: &str = "Slotine & Li 1991, Applied Nonlinear Control, §7.1–7.2";

impl Default for SmcGains {
    /// Hand-picked: error time constant 0.2 s, η above the Case 3 disturbance
    /// bound (0.8 rad/s² plus the 10 % inertia mismatch).
    fn default() -> Self {
        SmcGains { c: Vec3::repeat(5.0), eta: Vec3::repeat(2.0) }
    }
}
/// Plain SMC, eq (19)–(21), computing in `T`.
#[derive(Debug, Clone)]
pub struct Smc<T: Real = f64> {
    gains: SmcGains,
    c: Vec3Of<T>,
    eta: Vec3Of<T>,
    model: NominalModel<T>,
    out: Output<T>,
}

impl<T: Real> Smc<T> {
    /// The law with `gains` (validated) on the nominal model of `inertia`,
    /// computing in `T` ([`Law::new`] for `f64`).
    pub fn with_gains(gains: SmcGains, inertia: &Inertia) -> Result<Self, Error> {
        gains.validate()?;
        inertia.validate()?;
        let (c, eta) = (gains.c.cast(), gains.eta.cast());
        Ok(Smc { gains, c, eta, model: NominalModel::new(*inertia), out: Output::default() })
    }
}

impl Law for Smc {
    const NAME: &'static str = "smc";
    type Gains = SmcGains;
    fn new(gains: SmcGains, inertia: &Inertia) -> Result<Self, Error> {
        Self::with_gains(gains, inertia)
    }
    fn gains(&self) -> &SmcGains {
        &self.gains
    }
}

impl<T: Real> Controller<T> for Smc<T> {
    #[inline(always)]
    fn update(&mut self, y: &StateOf<T>, r: &RefSample<T>, h: T) -> Vec3Of<T> {
        let sf = Surface::new(&self.model, &self.c, y, r);
        let u = self.model.inertia_times(&(sf.v_eq - self.eta.component_mul(&sgn3(&sf.s))));
        let status = Status { sliding: sf.s, ..Status::default() };
        self.out.commit(inputs_ok(y, r, h), u, status).0
    }
    fn reset(&mut self) {
        self.out = Output::default();
    }
    fn status(&self) -> Status<T> {
        self.out.status
    }
    fn name(&self) -> &'static str {
        <Smc as Law>::NAME
    }
}
/// [`Smc`] on `L` lanes (the batch engine's), each lane its own gains and model.
#[derive(Debug, Clone)]
pub struct SmcLanes<const L: usize> {
    c: V3<L>,
    eta: V3<L>,
    model: ModelLanes<L>,
    out: OutputLanes<L>,
}

impl<const L: usize> LaneLaw<L> for SmcLanes<L> {
    type Scalar = Smc;
    fn gather(laws: &[&Smc; L]) -> Self {
        SmcLanes {
            c: gather_gains(laws, |s| s.c),
            eta: gather_gains(laws, |s| s.eta),
            model: ModelLanes::gather(|l| laws[l].model),
            out: OutputLanes::default(),
        }
    }

    #[inline(always)]
    fn update(&mut self, y: &S6<L>, r: &RefLanes<L>, h: f64) -> V3<L> {
        let sf = SurfaceLanes::new(&self.model, &self.c, y, r);
        let sign = sf.s.map(lanes::sgn);
        let u = self.model.inertia_times(&lanes::sub3(&sf.v_eq, &lanes::mul3(&self.eta, &sign)));
        self.out.commit(lanes::inputs_ok(y, r, h), u).0
    }
}
