//! Super-twisting sliding-mode control (the paper's reference [30]):
//!
//! ```text
//! u = Γ⁻¹(−c⊙ė + r̈ − f(y) − k1⊙|s|^½⊙sgn(s) + v),   v̇ = −k2⊙sgn(s)
//! ```
//!
//! The integral term v is advanced by explicit Euler after u is formed, so
//! the output of step k uses v_k (the same zero-order-hold timing as the
//! plant input); v starts at 0, and the logged integrator is the v_k used in
//! u_k. Anti-windup from the actuators' saturation feedback
//! ([`Controller::set_saturation`]): on a channel whose torque fell short
//! upward v is not let rise (a larger v raises u), short downward not let
//! fall.

use super::{finite3, inputs_ok, sgn3, Assumptions, Condition, Controller, Law, Output, ParamSet, Status, Surface};
use crate::error::Error;
use crate::lanes::{self, gather_gains, LaneLaw, Lanes, ModelLanes, OutputLanes, RefLanes, SurfaceLanes, S6, V3};
use crate::model::NominalModel;
use crate::params::Inertia;
use crate::scenario::RefSample;
use crate::real::sqrt;
use crate::{Real, StateOf, Vec3, Vec3Of};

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
    conditions = second_order_sliding;
}

/// With z = v + ℜ the loop is ṡ = −k1|s|^½ sgn(s) + z, ż = −k2 sgn(s) + ℜ̇:
/// the super-twisting algorithm under a perturbation |ℜ̇| ≤ L, which reaches
/// s = ṡ = 0 in finite time when k2 > L and k1² ≥ 4L(k2 + L)/(k2 − L) (Levant
/// 1998, "Robust exact differentiation via sliding mode technique",
/// Automatica 34(3); Moreno & Osorio 2012, IEEE TAC 57(4), prove it with a
/// strict Lyapunov function for conditions of the same form). A step in ℜ
/// (Case 3's Ψ at t_b) has no finite L: see [`Assumptions::paper_cases`].
fn second_order_sliding(g: &StsmcGains, a: &Assumptions, each: &mut dyn FnMut(Condition)) {
    const SOURCE: &str = "Levant 1998, Automatica 34(3); Moreno & Osorio 2012, IEEE TAC 57(4)";
    for k in 0..3 {
        let l = a.disturbance_rate[k];
        each(Condition { name: "k2 > L", source: SOURCE, channel: k, lhs: g.k2[k], rhs: l, strict: true });
        let needed = if g.k2[k] > l { 4.0 * l * (g.k2[k] + l) / (g.k2[k] - l) } else { f64::INFINITY };
        each(Condition {
            name: "k1² ≥ 4L(k2 + L)/(k2 − L)",
            source: SOURCE,
            channel: k,
            lhs: g.k1[k] * g.k1[k],
            rhs: needed,
            strict: false,
        });
    }
}

impl Default for StsmcGains {
    /// Hand-picked from the usual k1 = 1.5√L, k2 = 1.1·L with L ≈ 2 rad/s³,
    /// the Case 3 disturbance rate (a·π) with margin.
    fn default() -> Self {
        StsmcGains { c: Vec3::repeat(5.0), k1: Vec3::repeat(2.1), k2: Vec3::repeat(2.2) }
    }
}

/// Super-twisting SMC, computing in `T`.
#[derive(Debug, Clone)]
pub struct Stsmc<T: Real = f64> {
    gains: StsmcGains,
    /// c, k₁, k₂ in `T`.
    c: Vec3Of<T>,
    k1: Vec3Of<T>,
    k2: Vec3Of<T>,
    model: NominalModel<T>,
    /// The integral term v, rad/s².
    v: Vec3Of<T>,
    /// The last [`Controller::set_saturation`]: (upper, lower) per channel.
    saturation: ([bool; 3], [bool; 3]),
    out: Output<T>,
}

impl<T: Real> Stsmc<T> {
    /// The law with `gains` (validated) on the nominal model of `inertia`,
    /// computing in `T` ([`Law::new`] for `f64`).
    pub fn with_gains(gains: StsmcGains, inertia: &Inertia) -> Result<Self, Error> {
        gains.validate()?;
        inertia.validate()?;
        Ok(Stsmc {
            gains,
            c: gains.c.cast(),
            k1: gains.k1.cast(),
            k2: gains.k2.cast(),
            model: NominalModel::new(*inertia),
            v: Vec3Of::zeros(),
            saturation: ([false; 3], [false; 3]),
            out: Output::default(),
        })
    }
}

impl Law for Stsmc {
    const NAME: &'static str = "stsmc";
    type Gains = StsmcGains;
    fn new(gains: StsmcGains, inertia: &Inertia) -> Result<Self, Error> {
        Self::with_gains(gains, inertia)
    }
    fn gains(&self) -> &StsmcGains {
        &self.gains
    }
}

impl<T: Real> Controller<T> for Stsmc<T> {
    #[inline(always)]
    fn update(&mut self, y: &StateOf<T>, r: &RefSample<T>, h: T) -> Vec3Of<T> {
        let zero = T::zero();
        let sf = Surface::new(&self.model, &self.c, y, r);
        let sign = sgn3(&sf.s);
        let root = sf.s.map(|s| sqrt(s.abs()));
        let u = self.model.inertia_times(&(sf.v_eq - self.k1.component_mul(&root).component_mul(&sign) + self.v));
        let (upper, lower) = self.saturation;
        let dv = Vec3Of::from_fn(|k, _| {
            let dv = -self.k2[k] * sign[k] * h;
            if (upper[k] && dv > zero) || (lower[k] && dv < zero) {
                zero
            } else {
                dv
            }
        });
        let v_next = self.v + dv;
        let status = Status { sliding: sf.s, integrator: self.v, ..Status::default() };
        let (u, committed) = self.out.commit(inputs_ok(y, r, h) && finite3(&v_next), u, status);
        if committed {
            self.v = v_next;
        }
        u
    }
    fn reset(&mut self) {
        self.v = Vec3Of::zeros();
        self.saturation = ([false; 3], [false; 3]);
        self.out = Output::default();
    }
    fn status(&self) -> Status<T> {
        self.out.status
    }
    fn set_saturation(&mut self, upper: [bool; 3], lower: [bool; 3]) {
        self.saturation = (upper, lower);
    }
    fn name(&self) -> &'static str {
        <Stsmc as Law>::NAME
    }
}
/// [`Stsmc`] on `L` lanes (the batch engine's), each lane its own gains,
/// model and integral term. On the nominal plant no actuator saturation is
/// fed back, so the anti-windup hold of v never acts here.
#[derive(Debug, Clone)]
pub struct StsmcLanes<const L: usize> {
    c: V3<L>,
    k1: V3<L>,
    k2: V3<L>,
    model: ModelLanes<L>,
    v: V3<L>,
    out: OutputLanes<L>,
}

impl<const L: usize> LaneLaw<L> for StsmcLanes<L> {
    type Scalar = Stsmc;
    fn gather(laws: &[&Stsmc; L]) -> Self {
        StsmcLanes {
            c: gather_gains(laws, |s| s.c),
            k1: gather_gains(laws, |s| s.k1),
            k2: gather_gains(laws, |s| s.k2),
            model: ModelLanes::gather(|l| laws[l].model),
            v: gather_gains(laws, |s| s.v),
            out: OutputLanes::default(),
        }
    }

    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // a channel index into several arrays
    fn update(&mut self, y: &S6<L>, r: &RefLanes<L>, h: f64) -> V3<L> {
        let sf = SurfaceLanes::new(&self.model, &self.c, y, r);
        let mut w = self.v;
        let mut v_next = self.v;
        for k in 0..3 {
            let sign = lanes::sgn(sf.s[k]);
            // √|s|, correctly rounded as the scalar law's libm::sqrt.
            let root = sf.s[k].abs().sqrt();
            w[k] = sf.v_eq[k] - self.k1[k] * root * sign + self.v[k];
            v_next[k] = self.v[k] + -self.k2[k] * sign * Lanes::splat(h);
        }
        let u = self.model.inertia_times(&w);
        let finite = v_next[0].finite() & v_next[1].finite() & v_next[2].finite();
        let (u, committed) = self.out.commit(lanes::inputs_ok(y, r, h) & finite, u);
        for k in 0..3 {
            self.v[k] = committed.select(v_next[k], self.v[k]);
        }
        u
    }
}
