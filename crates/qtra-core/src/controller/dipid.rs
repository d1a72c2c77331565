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

use super::{finite3, inputs_ok, Controller, ControllerKind, Output, Status};
use crate::error::{non_negative_all, positive_all, Error};
use crate::model::{angles, rates, NominalModel};
use crate::params::Inertia;
use crate::scenario::RefSample;
use crate::{State, Vec3};

/// Gains of [`Dipid`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DipidGains {
    /// Proportional gain k_p ≥ 0, 1/s².
    pub kp: Vec3,
    /// Integral gain k_i ≥ 0, 1/s³.
    pub ki: Vec3,
    /// Derivative gain k_d ≥ 0, 1/s.
    pub kd: Vec3,
    /// Anti-windup bound I_max > 0 on |∫e|, rad·s.
    pub i_max: Vec3,
}

impl DipidGains {
    /// k ≥ 0, I_max > 0, all finite.
    pub fn validate(&self) -> Result<(), Error> {
        non_negative_all("kp", self.kp.as_slice())?;
        non_negative_all("ki", self.ki.as_slice())?;
        non_negative_all("kd", self.kd.as_slice())?;
        positive_all("i_max", self.i_max.as_slice())
    }
}

impl Default for DipidGains {
    /// Hand-picked: the error dynamics s³ + k_d s² + k_p s + k_i placed at a
    /// triple pole at −4 rad/s; I_max = 0.5 rad·s (`docs/MODEL.md` §5).
    fn default() -> Self {
        DipidGains { kp: Vec3::repeat(48.0), ki: Vec3::repeat(64.0), kd: Vec3::repeat(12.0), i_max: Vec3::repeat(0.5) }
    }
}

/// Dynamic-inverse PID.
#[derive(Debug, Clone)]
pub struct Dipid {
    gains: DipidGains,
    model: NominalModel,
    /// ∫e dt, rad·s.
    integral: Vec3,
    /// Saturation feedback of the last step: (upper, lower) per channel.
    saturation: ([bool; 3], [bool; 3]),
    out: Output,
}

impl Dipid {
    /// A controller on the nominal model of `inertia`, gains validated.
    pub fn new(gains: DipidGains, inertia: &Inertia) -> Result<Self, Error> {
        gains.validate()?;
        inertia.validate()?;
        Ok(Dipid {
            gains,
            model: NominalModel::new(*inertia),
            integral: Vec3::zeros(),
            saturation: ([false; 3], [false; 3]),
            out: Output::START,
        })
    }

    /// The gains.
    pub fn gains(&self) -> &DipidGains {
        &self.gains
    }
}

impl Controller for Dipid {
    #[inline]
    fn update(&mut self, y: &State, r: &RefSample, h: f64) -> Vec3 {
        let g = &self.gains;
        let rate = rates(y);
        let e = angles(y) - r.r;
        let e_dot = rate - r.rd;
        let (upper, lower) = self.saturation;
        let step = Vec3::from_fn(|k, _| {
            let di = e[k] * h;
            // u_k grows as I_k falls (u = Γ⁻¹(… − k_i I)).
            if (upper[k] && di < 0.0) || (lower[k] && di > 0.0) {
                0.0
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
        let u = self.model.tensor() * v;
        let status = Status { integrator: integral, ..Status::EMPTY };
        let (u, committed) = self.out.commit(inputs_ok(y, r, h) && finite3(&integral), u, status);
        if committed {
            self.integral = integral;
        }
        u
    }
    fn reset(&mut self) {
        self.integral = Vec3::zeros();
        self.saturation = ([false; 3], [false; 3]);
        self.out = Output::START;
    }
    fn status(&self) -> Status {
        self.out.status
    }
    fn kind(&self) -> ControllerKind {
        ControllerKind::Dipid
    }
    fn set_saturation(&mut self, upper: [bool; 3], lower: [bool; 3]) {
        self.saturation = (upper, lower);
    }
}
