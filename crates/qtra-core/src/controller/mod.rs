//! The attitude controllers behind one [`Controller`] trait (`docs/MODEL.md` §5).
//!
//! Every law is the equivalent control of eq (19) plus a law-specific
//! correction, mapped to a torque by Γ⁻¹ (= the nominal inertia tensor):
//!
//! ```text
//! e = y_angle − r,  ė = y_rate − ṙ,  s = c⊙e + ė            eq (15)–(17)
//! u = Γ⁻¹ (−c⊙ė + r̈ − f(y) − correction)                    eq (19)–(23)
//! ```
//!
//! Shape (after PX4's rate controller and rapier's PID): gains are an
//! immutable `Copy` struct fixed at construction and validated there; the
//! mutable state (integrators, adaptive weights) lives beside them; `update`
//! takes `&mut self` because it advances that state, `status` takes `&self`
//! because logging must never change the controller. A non-finite input or
//! result is never committed: the previous output is held and `fault` set.

mod conditions;
mod registry;

pub use conditions::{Assumptions, Condition};
pub use registry::{Field, GainSet, Gains, KeyList, Law, Param, ParamSet, Rule, Scale, Search};

/// The RBF hidden units of the built-in network laws (the paper's H = 4):
/// a parameter of the law type, `Annsmc<H>`, chosen here once.
pub const H: usize = 4;

// The built-in laws, one line each (`Variant(file::Law)`: the file's module
// is declared and its public items re-exported here): everything by name
// (`ControllerKind`, `AnyGains`, `AnyController`, `qtra.CONTROLLERS`, the
// tuner's spaces, the benches) follows from this list. Order =
// `qtra.CONTROLLERS`.
crate::controllers! {
    /// The paper's adaptive RBF-network SMC, eq (22)–(23).
    Annsmc(annsmc::Annsmc<H>),
    /// Classical RBF-network SMC: fixed centres and widths, Ẇ = γ·s·h(X).
    Cnnsmc(cnnsmc::Cnnsmc<H>),
    /// Dynamic inversion with PID on the error (the paper's ref. \[31\]).
    Dipid(dipid::Dipid),
    /// Plain SMC with sgn switching, eq (19)–(21).
    Smc(smc::Smc),
    /// SMC with a boundary layer sat(s/φ).
    SmcSat(smc_sat::SmcSat),
    /// Super-twisting SMC (the paper's ref. \[30\]).
    Stsmc(stsmc::Stsmc),
}

use crate::model::{angles, rates, NominalModel};
use crate::scenario::RefSample;
use crate::{Real, StateOf, Vec3, Vec3Of};

/// What a controller exposes for logging after each `update`.
/// Quantities a controller does not have are NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Status<T: Real = f64> {
    /// Sliding variable s, eq (17).
    pub sliding: Vec3Of<T>,
    /// Estimate of ṡ (adaptive controllers).
    pub sliding_rate: Vec3Of<T>,
    /// Adaptive switching factor μ_N, eq (22).
    pub mu: Vec3Of<T>,
    /// Integrator state (DIPID's ∫e, super-twisting's v; CNNSMC's
    /// disturbance estimate ℜ̂).
    pub integrator: Vec3Of<T>,
    /// The last `update` saw a non-finite input or result and held its output.
    pub fault: bool,
}

impl Status {
    /// Nothing known yet ([`Status::default`] in any scalar).
    pub const EMPTY: Status = Status {
        sliding: Vec3::new(f64::NAN, f64::NAN, f64::NAN),
        sliding_rate: Vec3::new(f64::NAN, f64::NAN, f64::NAN),
        mu: Vec3::new(f64::NAN, f64::NAN, f64::NAN),
        integrator: Vec3::new(f64::NAN, f64::NAN, f64::NAN),
        fault: false,
    };
}

impl<T: Real> Status<T> {
    /// The status in `f64`, for logs and metrics (exact).
    pub fn to_f64(&self) -> Status {
        let w = |v: &Vec3Of<T>| v.map(T::to_f64);
        Status {
            sliding: w(&self.sliding),
            sliding_rate: w(&self.sliding_rate),
            mu: w(&self.mu),
            integrator: w(&self.integrator),
            fault: self.fault,
        }
    }
}

impl<T: Real> Default for Status<T> {
    /// Nothing known yet: every quantity NaN, no fault.
    fn default() -> Self {
        let nan = Vec3Of::repeat(T::of(f64::NAN));
        Status { sliding: nan, sliding_rate: nan, mu: nan, integrator: nan, fault: false }
    }
}

/// One attitude controller: three channels (roll, pitch, yaw) in, three
/// torques (N·m) out, in the scalar `T` (`f64` unless said otherwise).
pub trait Controller<T: Real = f64> {
    /// The torque command for measurement `y = [φ, φ̇, θ, θ̇, ψ, ψ̇]` and
    /// reference `r`, with `h` (s) the time since the previous call. The
    /// caller clamps it to the torque limits (`docs/MODEL.md` §4 step 3).
    fn update(&mut self, y: &StateOf<T>, r: &RefSample<T>, h: T) -> Vec3Of<T>;
    /// Back to the state right after construction.
    fn reset(&mut self);
    /// What the last `update` computed, for logging.
    fn status(&self) -> Status<T>;
    /// The law's name ([`Law::NAME`] for a registered law).
    fn name(&self) -> &'static str;
    /// Anti-windup feedback, after each step (PX4's saturation status): per
    /// channel, the torque that reached the aircraft fell short of the
    /// command upward (`upper`) or downward (`lower`) — what a plant with
    /// actuators reports when its allocation cannot deliver the command
    /// ([`crate::closed_loop::saturation`]; the nominal plant reports nothing,
    /// so its loop stays exactly `docs/MODEL.md` §4–§5, torque clamp
    /// included). Laws with an integrating state stop integrating it in the
    /// direction that would push further into the limit: dipid's I,
    /// stsmc's v, cnnsmc's and annsmc's weights. Default: ignored
    /// (memoryless laws).
    fn set_saturation(&mut self, upper: [bool; 3], lower: [bool; 3]) {
        let _ = (upper, lower);
    }
}

/// The sliding surface of eq (15)–(17) and the equivalent control of eq (19)
/// (as an angular acceleration, with ℜ̂ = 0), shared by every SMC law.
#[derive(Debug, Clone, Copy)]
pub struct Surface<T: Real = f64> {
    /// e = y_angle − r.
    pub e: Vec3Of<T>,
    /// ė = y_rate − ṙ.
    pub e_dot: Vec3Of<T>,
    /// s = c⊙e + ė.
    pub s: Vec3Of<T>,
    /// −c⊙ė + r̈ − f(y): the angular acceleration that holds ṡ = 0.
    pub v_eq: Vec3Of<T>,
}

impl<T: Real> Surface<T> {
    /// Evaluates the surface at measurement `y`.
    #[inline]
    pub fn new(model: &NominalModel<T>, c: &Vec3Of<T>, y: &StateOf<T>, r: &RefSample<T>) -> Surface<T> {
        let rate = rates(y);
        let e = angles(y) - r.r;
        let e_dot = rate - r.rd;
        Surface { e, e_dot, s: c.component_mul(&e) + e_dot, v_eq: r.rdd - c.component_mul(&e_dot) - model.f(&rate) }
    }
}

/// sgn with sgn(0) = 0 (`docs/MODEL.md` §5).
#[inline]
pub fn sgn<T: Real>(x: T) -> T {
    if x > T::zero() {
        T::one()
    } else if x < T::zero() {
        -T::one()
    } else {
        T::zero()
    }
}

/// Element-wise [`sgn`].
#[inline]
pub fn sgn3<T: Real>(v: &Vec3Of<T>) -> Vec3Of<T> {
    v.map(sgn)
}

/// All three components finite.
#[inline]
pub fn finite3<T: Real>(v: &Vec3Of<T>) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// How many consecutive faulty updates hold the last torque before the
/// output drops to zero.
///
/// A brief fault (a dropped sample) is best bridged by the last torque, the
/// best guess of what is still needed. Driving on blind for longer would
/// keep accelerating the body; zero torque instead leaves its rates where
/// they were until the sensor is back. 20 steps = 20 ms at 1 kHz.
pub const HOLD_STEPS: u32 = 20;

/// The last output and status of a controller, with the fault rule every law
/// shares: a non-finite input or result is never committed into state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Output<T: Real = f64> {
    /// Last committed torque, N·m.
    pub u: Vec3Of<T>,
    /// Status of the last update.
    pub status: Status<T>,
    /// Consecutive faulty updates so far.
    pub faulty_steps: u32,
}

impl<T: Real> Default for Output<T> {
    /// Zero torque, empty status.
    fn default() -> Self {
        Output { u: Vec3Of::zeros(), status: Status::default(), faulty_steps: 0 }
    }
}

impl<T: Real> Output<T> {
    /// Commits `u` and `status` when `ok` and `u` is finite and returns `u`;
    /// otherwise flags the fault and returns the held torque (zero after
    /// [`HOLD_STEPS`] faulty updates in a row). The caller commits its own
    /// state (integrators, weights) only when `.1` is `true`, so adaptation
    /// and integration freeze for the length of the fault.
    #[inline]
    pub fn commit(&mut self, ok: bool, u: Vec3Of<T>, status: Status<T>) -> (Vec3Of<T>, bool) {
        if ok && finite3(&u) {
            self.u = u;
            self.status = status;
            self.faulty_steps = 0;
            (u, true)
        } else {
            self.status.fault = true;
            self.faulty_steps = self.faulty_steps.saturating_add(1);
            if self.faulty_steps > HOLD_STEPS {
                self.u = Vec3Of::zeros();
            }
            (self.u, false)
        }
    }
}

/// `y`, `r` and `h` usable by a control law (finite, h > 0).
#[inline]
pub fn inputs_ok<T: Real>(y: &StateOf<T>, r: &RefSample<T>, h: T) -> bool {
    y.iter().all(|v| v.is_finite())
        && finite3(&r.r)
        && finite3(&r.rd)
        && finite3(&r.rdd)
        && h.is_finite()
        && h > T::zero()
}
