//! Dynamic inversion with PID on the error (the paper's reference [31]):
//!
//! ```text
//! I ← clamp(I + e·h, −I_max, I_max)        (then used in this step)
//! u = Γ⁻¹(r̈ − f(y) − k_p⊙e − k_i⊙I − k_d⊙ė)
//! ```
//!
//! The clamp is the anti-windup: with the defaults it never binds in the four
//! cases (|I| stays below 0.05 rad·s), so it only matters under saturation
//! or faults. Beside it, conditional integration from the actuators'
//! saturation feedback ([`Controller::set_saturation`], reported only by a
//! plant with actuators, so the nominal loop stays exactly `docs/MODEL.md` §5):
//! on a channel whose torque fell short
//! upward, I is not let fall (a smaller I raises u), and on one short
//! downward not let rise. Γ⁻¹ is diagonal up to I_xz, so the channel's sign
//! is what counts.

use super::{finite3, inputs_ok, Assumptions, Condition, Controller, Law, Output, ParamSet, Status};
use crate::error::Error;
use crate::lanes::{self, gather_gains, LaneLaw, Lanes, ModelLanes, OutputLanes, RefLanes, S6, V3};
use crate::model::{angles, rates, NominalModel};
use crate::params::Inertia;
use crate::scenario::RefSample;
use crate::{Real, StateOf, Vec3, Vec3Of};

crate::gains! {
    /// Gains of [`Dipid`].
    pub struct DipidGains for Dipid {
        /// Proportional gain k_p ≥ 0.
        kp: Vec3, "1/s²", NonNegative, log(1.0, 1e4);
        /// Integral gain k_i ≥ 0.
        ki: Vec3, "1/s³", NonNegative, log(1e-3, 1e4);
        /// Derivative gain k_d ≥ 0.
        kd: Vec3, "1/s", NonNegative, log(1.0, 1000.0);
        /// Anti-windup bound I_max > 0 on |∫e|.
        i_max: Vec3, "rad·s", Positive, fixed;
    }
    conditions = hurwitz;
}

/// With the inversion exact, each channel's error obeys
/// e⃛ + k_d ë + k_p ė + k_i e = 0 (the PID on e, differentiated once): its
/// characteristic polynomial λ³ + k_d λ² + k_p λ + k_i is Hurwitz iff every
/// coefficient is > 0 and k_d·k_p > k_i (the Routh–Hurwitz criterion for a
/// cubic). The continuous-time loop: the 1 ms sampling is assumed fast
/// against its poles (with the search ranges' largest k_d = 1000 1/s it is
/// not; the tuner's cost then sees the instability).
fn hurwitz(g: &DipidGains, _: &Assumptions, each: &mut dyn FnMut(Condition)) {
    const SOURCE: &str = "Routh–Hurwitz criterion, cubic λ³ + k_d λ² + k_p λ + k_i";
    for k in 0..3 {
        each(Condition { name: "k_i > 0", source: SOURCE, channel: k, lhs: g.ki[k], rhs: 0.0, strict: true });
        each(Condition { name: "k_d·k_p > k_i", source: SOURCE, channel: k, lhs: g.kd[k] * g.kp[k], rhs: g.ki[k], strict: true });
    }
}

impl Default for DipidGains {
    /// Hand-picked: the error dynamics s³ + k_d s² + k_p s + k_i placed at a
    /// triple pole at −4 rad/s; I_max = 0.5 rad·s (`docs/MODEL.md` §5).
    fn default() -> Self {
        DipidGains { kp: Vec3::repeat(48.0), ki: Vec3::repeat(64.0), kd: Vec3::repeat(12.0), i_max: Vec3::repeat(0.5) }
    }
}

/// Dynamic-inverse PID, computing in `T`.
#[derive(Debug, Clone)]
pub struct Dipid<T: Real = f64> {
    gains: DipidGains,
    /// k_p, k_i, k_d, I_max in `T`.
    k: Pid<T>,
    model: NominalModel<T>,
    /// ∫e dt, rad·s.
    integral: Vec3Of<T>,
    /// Saturation feedback of the last step: (upper, lower) per channel.
    saturation: ([bool; 3], [bool; 3]),
    out: Output<T>,
}

/// [`DipidGains`] in the scalar of the computation.
#[derive(Debug, Clone, Copy)]
struct Pid<T: Real> {
    kp: Vec3Of<T>,
    ki: Vec3Of<T>,
    kd: Vec3Of<T>,
    i_max: Vec3Of<T>,
}

impl<T: Real> Dipid<T> {
    /// The law with `gains` (validated) on the nominal model of `inertia`,
    /// computing in `T` ([`Law::new`] for `f64`).
    pub fn with_gains(gains: DipidGains, inertia: &Inertia) -> Result<Self, Error> {
        gains.validate()?;
        inertia.validate()?;
        let k = Pid { kp: gains.kp.cast(), ki: gains.ki.cast(), kd: gains.kd.cast(), i_max: gains.i_max.cast() };
        Ok(Dipid {
            gains,
            k,
            model: NominalModel::new(*inertia),
            integral: Vec3Of::zeros(),
            saturation: ([false; 3], [false; 3]),
            out: Output::default(),
        })
    }
}

impl Law for Dipid {
    const NAME: &'static str = "dipid";
    type Gains = DipidGains;
    fn new(gains: DipidGains, inertia: &Inertia) -> Result<Self, Error> {
        Self::with_gains(gains, inertia)
    }
    fn gains(&self) -> &DipidGains {
        &self.gains
    }
}

impl<T: Real> Controller<T> for Dipid<T> {
    #[inline(always)]
    fn update(&mut self, y: &StateOf<T>, r: &RefSample<T>, h: T) -> Vec3Of<T> {
        let g = &self.k;
        let zero = T::zero();
        let rate = rates(y);
        let e = angles(y) - r.r;
        let e_dot = rate - r.rd;
        let (upper, lower) = self.saturation;
        let step = Vec3Of::from_fn(|k, _| {
            let di = e[k] * h;
            // u_k grows as I_k falls (u = Γ⁻¹(… − k_i I)).
            if (upper[k] && di < zero) || (lower[k] && di > zero) {
                zero
            } else {
                di
            }
        });
        let integral = (self.integral + step).zip_map(&g.i_max, |i, m| i.clamp(-m, m));
        let v = r.rdd
            - self.model.f(&rate)
            - g.kp.component_mul(&e)
            - g.ki.component_mul(&integral)
            - g.kd.component_mul(&e_dot);
        let u = self.model.inertia_times(&v);
        let status = Status { integrator: integral, ..Status::default() };
        let (u, committed) = self.out.commit(inputs_ok(y, r, h) && finite3(&integral), u, status);
        if committed {
            self.integral = integral;
        }
        u
    }
    fn reset(&mut self) {
        self.integral = Vec3Of::zeros();
        self.saturation = ([false; 3], [false; 3]);
        self.out = Output::default();
    }
    fn status(&self) -> Status<T> {
        self.out.status
    }
    fn name(&self) -> &'static str {
        <Dipid as Law>::NAME
    }
    fn set_saturation(&mut self, upper: [bool; 3], lower: [bool; 3]) {
        self.saturation = (upper, lower);
    }
}
/// [`Dipid`] on `L` lanes (the batch engine's), each lane its own gains,
/// model and integrator. On the nominal plant no actuator saturation is fed
/// back, so the integrator's anti-windup hold never acts here.
#[derive(Debug, Clone)]
pub struct DipidLanes<const L: usize> {
    kp: V3<L>,
    ki: V3<L>,
    kd: V3<L>,
    i_max: V3<L>,
    model: ModelLanes<L>,
    integral: V3<L>,
    out: OutputLanes<L>,
}

impl<const L: usize> LaneLaw<L> for DipidLanes<L> {
    type Scalar = Dipid;
    fn gather(laws: &[&Dipid; L]) -> Self {
        DipidLanes {
            kp: gather_gains(laws, |d| d.k.kp),
            ki: gather_gains(laws, |d| d.k.ki),
            kd: gather_gains(laws, |d| d.k.kd),
            i_max: gather_gains(laws, |d| d.k.i_max),
            model: ModelLanes::gather(|l| laws[l].model),
            integral: gather_gains(laws, |d| d.integral),
            out: OutputLanes::default(),
        }
    }

    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // a channel index into several arrays
    fn update(&mut self, y: &S6<L>, r: &RefLanes<L>, h: f64) -> V3<L> {
        let rate = lanes::rates(y);
        let e = lanes::sub3(&lanes::angles(y), &r.r);
        let e_dot = lanes::sub3(&rate, &r.rd);
        let f = self.model.f(&rate);
        let mut integral = self.integral;
        let mut v = integral;
        for k in 0..3 {
            integral[k] = (self.integral[k] + e[k] * Lanes::splat(h)).clamp(-self.i_max[k], self.i_max[k]);
            v[k] = r.rdd[k] - f[k] - self.kp[k] * e[k] - self.ki[k] * integral[k] - self.kd[k] * e_dot[k];
        }
        let u = self.model.inertia_times(&v);
        let finite = integral[0].finite() & integral[1].finite() & integral[2].finite();
        let (u, committed) = self.out.commit(lanes::inputs_ok(y, r, h) & finite, u);
        for k in 0..3 {
            self.integral[k] = committed.select(integral[k], self.integral[k]);
        }
        u
    }
}
