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
use crate::lanes::{gather_gains, inputs_ok as lanes_ok, mul3, sub3, LaneLaw, Lanes, ModelLanes, OutputLanes, RefLanes, SurfaceLanes, S6, V3};
use crate::model::NominalModel;
use crate::params::Inertia;
use crate::scenario::RefSample;
use crate::{Real, StateOf, Vec3, Vec3Of};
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
/// SMC with a boundary layer: sgn(s) replaced by sat(s/φ_b), computing in `T`.
#[derive(Debug, Clone)]
pub struct SmcSat<T: Real = f64> {
    gains: SmcSatGains,
    /// c, η, φ_b in `T`.
    c: Vec3Of<T>,
    eta: Vec3Of<T>,
    phi: Vec3Of<T>,
    model: NominalModel<T>,
    out: Output<T>,
}

impl<T: Real> SmcSat<T> {
    /// The law with `gains` (validated) on the nominal model of `inertia`,
    /// computing in `T` ([`Law::new`] for `f64`).
    pub fn with_gains(gains: SmcSatGains, inertia: &Inertia) -> Result<Self, Error> {
        gains.validate()?;
        inertia.validate()?;
        let (c, eta, phi) = (gains.c.cast(), gains.eta.cast(), gains.phi.cast());
        Ok(SmcSat { gains, c, eta, phi, model: NominalModel::new(*inertia), out: Output::default() })
    }
}

impl Law for SmcSat {
    const NAME: &'static str = "smc_sat";
    type Gains = SmcSatGains;
    fn new(gains: SmcSatGains, inertia: &Inertia) -> Result<Self, Error> {
        Self::with_gains(gains, inertia)
    }
    fn gains(&self) -> &SmcSatGains {
        &self.gains
    }
}

impl<T: Real> Controller<T> for SmcSat<T> {
    #[inline(always)]
    fn update(&mut self, y: &StateOf<T>, r: &RefSample<T>, h: T) -> Vec3Of<T> {
        let sf = Surface::new(&self.model, &self.c, y, r);
        let sat = sf.s.component_div(&self.phi).map(|z| z.clamp(-T::one(), T::one()));
        let u = self.model.inertia_times(&(sf.v_eq - self.eta.component_mul(&sat)));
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
        <SmcSat as Law>::NAME
    }
}

/// [`SmcSat`] on `L` lanes (the batch engine's), each lane its own gains and
/// model.
#[derive(Debug, Clone)]
pub struct SmcSatLanes<const L: usize> {
    c: V3<L>,
    eta: V3<L>,
    phi: V3<L>,
    model: ModelLanes<L>,
    out: OutputLanes<L>,
}

impl<const L: usize> LaneLaw<L> for SmcSatLanes<L> {
    type Scalar = SmcSat;
    fn gather(laws: &[&SmcSat; L]) -> Self {
        SmcSatLanes {
            c: gather_gains(laws, |s| s.c),
            eta: gather_gains(laws, |s| s.eta),
            phi: gather_gains(laws, |s| s.phi),
            model: ModelLanes::gather(|l| laws[l].model),
            out: OutputLanes::default(),
        }
    }

    #[inline(always)]
    fn update(&mut self, y: &S6<L>, r: &RefLanes<L>, h: f64) -> V3<L> {
        let sf = SurfaceLanes::new(&self.model, &self.c, y, r);
        let one = Lanes::splat(1.0);
        let sat: V3<L> = core::array::from_fn(|i| (sf.s[i] / self.phi[i]).clamp(-one, one));
        let u = self.model.inertia_times(&sub3(&sf.v_eq, &mul3(&self.eta, &sat)));
        self.out.commit(lanes_ok(y, r, h), u).0
    }
}
