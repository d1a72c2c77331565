//! PD with feed-forward of the reference acceleration: the worked example of
//! `docs/ADDING_A_CONTROLLER.md`, a law written outside the core.
//!
//! ```text
//! e = y_angle − r,  ė = y_rate − ṙ
//! u = J (r̈ − k_p⊙e − k_d⊙ė)
//! ```
//!
//! with J the nominal inertia tensor. Unlike the dynamic-inverse PID it does
//! not cancel the coupling term f(y) of eq (12) and has no integrator: the
//! simplest law that tracks the paper's references, and a floor the
//! sliding-mode laws should beat on the disturbance case.

use qtra::core::controller::{inputs_ok, Controller, Law, Output, ParamSet, Status};
use qtra::core::model::{angles, rates};
use qtra::core::params::Inertia;
use qtra::core::scenario::RefSample;
use qtra::core::{Error, Mat3, State, Vec3};

qtra::core::gains! {
    /// Gains of [`PdFf`].
    pub struct PdFfGains for PdFf {
        /// Proportional gain k_p ≥ 0 (ω_n² of each channel's error dynamics).
        kp: Vec3, "1/s²", NonNegative, log(1.0, 1e4);
        /// Derivative gain k_d ≥ 0 (2ζω_n).
        kd: Vec3, "1/s", NonNegative, log(0.1, 1000.0);
    }
}

impl Default for PdFfGains {
    /// ë + k_d ė + k_p e = 0 critically damped at ω_n = 6 rad/s: a 0.8 s
    /// step settling, like the paper's figures.
    fn default() -> Self {
        PdFfGains { kp: Vec3::repeat(36.0), kd: Vec3::repeat(12.0) }
    }
}

/// PD plus reference-acceleration feed-forward.
#[derive(Debug, Clone)]
pub struct PdFf {
    gains: PdFfGains,
    inertia: Mat3,
    out: Output,
}

impl Law for PdFf {
    const NAME: &'static str = "pd_feedforward";
    type Gains = PdFfGains;
    fn new(gains: PdFfGains, inertia: &Inertia) -> Result<Self, Error> {
        gains.validate()?;
        inertia.validate()?;
        Ok(PdFf { gains, inertia: inertia.matrix(), out: Output::default() })
    }
    fn gains(&self) -> &PdFfGains {
        &self.gains
    }
}

impl Controller for PdFf {
    #[inline]
    fn update(&mut self, y: &State, r: &RefSample, h: f64) -> Vec3 {
        let g = &self.gains;
        let e = angles(y) - r.r;
        let e_dot = rates(y) - r.rd;
        let u = self.inertia * (r.rdd - g.kp.component_mul(&e) - g.kd.component_mul(&e_dot));
        // The core's fault rule: a non-finite input or torque is never
        // committed; the last torque is held.
        self.out.commit(inputs_ok(y, r, h), u, Status::EMPTY).0
    }
    fn reset(&mut self) {
        self.out = Output::default();
    }
    fn status(&self) -> Status {
        self.out.status
    }
    fn name(&self) -> &'static str {
        Self::NAME
    }
}
