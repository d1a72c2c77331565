//! Rotor geometry, the effectiveness matrix and the actuator limits of the
//! tilt-rotor (`docs/MODEL.md` §3).
//!
//! # Rotor geometry (project choice, eq (3) generalised to one tilt per rotor)
//!
//! Body frame X^b forward, Y^b left, Z^b up (`docs/MODEL.md` §1). Rotor i sits in
//! the plane of the centre of mass at
//!
//! ```text
//! (x_i, y_i, 0) = (−σy_i·L_y, σx_i·L_x, 0)
//! σx = [+1, −1, −1, +1]   (roll lever sign: rotors 0, 3 on the left)
//! σy = [+1, +1, −1, −1]   (pitch lever sign: rotors 0, 1 aft)
//! s  = [+1, −1, +1, −1]   (spin: +1 counter-clockwise about the rotor axis)
//! ```
//!
//! so rotor 0 is aft-left, 1 aft-right, 2 forward-right, 3 forward-left, and
//! the diagonal pairs (0, 2) and (1, 3) spin the same way. Tilt γ_i turns
//! rotor i about the body Y axis; γ_i > 0 tilts its thrust aft, axis
//! a_i = (−sin γ_i, 0, cos γ_i). This sign makes eq (3)'s rows hold as printed.
//!
//! # Effectiveness
//!
//! With the per-rotor vertical and horizontal components
//! X_i = T_i cos γ_i, Y_i = T_i sin γ_i, and κ = k_Q/k_T (m) the reaction
//! torque ratio, the wrench is linear in v = [X_0..X_3, Y_0..Y_3]:
//!
//! ```text
//! Fz = Σ X_i
//! Mx = Σ σx_i L_x X_i + s_i κ Y_i        eq (3) row 1, + reaction torque
//! My = Σ σy_i L_y X_i                    eq (3) row 2
//! Mz = Σ σx_i L_z Y_i − s_i κ X_i        eq (3) row 3, + reaction torque
//! Fx = −Σ Y_i  = 0                       net horizontal force, kept at zero
//! ```
//!
//! (the reaction torque −s_i·k_Q·ω_i²·a_i is what the spinning rotor puts on the
//! body; the paper's separate yaw arm L_z is kept, it equals L_x by default,
//! where the row is exactly r_i × F_i). Rotor gyroscopic and spin-up torques
//! are not modelled.
//!
//! # Limits, per rotor
//!
//! ```text
//! ‖(X_i, Y_i)‖ ≤ T_max       second-order cone (T ≤ k_T·ω_max²)
//! X_i ≥ T_min                 (T ≥ k_T·ω_min²)
//! |Y_i| ≤ tan(γ_max)·X_i      (|γ| ≤ γ_max)
//! ```
//!
//! Each rotor's feasible set is convex, so along any line the feasible
//! parameters form an interval with closed-form ends; the allocator is built on
//! that.

use super::{EffMatrix, Vars, Wrench, ROTORS};
use crate::error::Error;
use crate::params::Params;
use crate::Vec3;

/// Roll lever sign σx of each rotor (module docs).
pub const ROLL_SIGN: [f64; ROTORS] = [1.0, -1.0, -1.0, 1.0];
/// Pitch lever sign σy of each rotor.
pub const PITCH_SIGN: [f64; ROTORS] = [1.0, 1.0, -1.0, -1.0];
/// Spin direction s of each rotor, +1 counter-clockwise about its axis.
pub const SPIN: [f64; ROTORS] = [1.0, -1.0, 1.0, -1.0];

/// Index of row Fx (the net horizontal force, always wanted zero).
const FX: usize = 4;

/// Rotor geometry and the effectiveness matrix it gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Effectiveness {
    /// Arms L_x, L_y, L_z of eq (3), m.
    pub arm: Vec3,
    /// κ = k_Q/k_T, the reaction torque per newton of thrust, m.
    pub torque_ratio: f64,
    matrix: EffMatrix,
}

impl Effectiveness {
    /// The geometry of the module docs with arms `arm` (m) and reaction torque
    /// ratio κ = k_Q/k_T (m).
    pub fn new(arm: Vec3, torque_ratio: f64) -> Result<Self, Error> {
        crate::error::positive_all("arm", arm.as_slice())?;
        crate::error::non_negative("torque_ratio", torque_ratio)?;
        let mut b = EffMatrix::zeros();
        for i in 0..ROTORS {
            let (x, y) = (i, ROTORS + i);
            b[(0, x)] = 1.0;
            b[(1, x)] = ROLL_SIGN[i] * arm[0];
            b[(1, y)] = SPIN[i] * torque_ratio;
            b[(2, x)] = PITCH_SIGN[i] * arm[1];
            b[(3, x)] = -SPIN[i] * torque_ratio;
            b[(3, y)] = ROLL_SIGN[i] * arm[2];
            b[(FX, y)] = -1.0;
        }
        Ok(Effectiveness { arm, torque_ratio, matrix: b })
    }

    /// The aircraft of `params`: its arms and k_Q/k_T.
    pub fn from_params(params: &Params) -> Result<Self, Error> {
        params.validate()?;
        Effectiveness::new(params.arm, params.k_torque / params.k_thrust)
    }

    /// B, rows [Fz, Mx, My, Mz, Fx], columns [X_0..X_3, Y_0..Y_3].
    #[inline]
    pub fn matrix(&self) -> &EffMatrix {
        &self.matrix
    }

    /// The wrench [Fz, Mx, My, Mz] of `v` (the Fx row is left out: see
    /// [`Effectiveness::horizontal_force`]).
    #[inline]
    pub fn wrench(&self, v: &Vars) -> Wrench {
        let full = self.matrix * v;
        Wrench::new(full[0], full[1], full[2], full[3])
    }

    /// Fx = −Σ Y_i, N.
    #[inline]
    pub fn horizontal_force(&self, v: &Vars) -> f64 {
        -(v[4] + v[5] + v[6] + v[7])
    }

    /// Rotor i's position in the body frame, m.
    pub fn position(&self, i: usize) -> Vec3 {
        Vec3::new(-PITCH_SIGN[i] * self.arm[1], ROLL_SIGN[i] * self.arm[0], 0.0)
    }
}

/// The actuator limits of every rotor, as thrust components.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Lower bound on X_i (and so on T_i), N.
    pub t_min: f64,
    /// Upper bound on ‖(X_i, Y_i)‖ = T_i, N.
    pub t_max: f64,
    /// Tilt limit γ_max, rad.
    pub tilt_max: f64,
    pub(crate) tan_tilt: f64,
}

impl Limits {
    /// Validated limits: 0 ≤ t_min < t_max finite, 0 < tilt_max < π/2.
    pub fn new(t_min: f64, t_max: f64, tilt_max: f64) -> Result<Self, Error> {
        crate::error::non_negative("limits.t_min", t_min)?;
        crate::error::positive("limits.t_max", t_max)?;
        if t_min >= t_max {
            return Err(Error::invalid("limits.t_min", "< limits.t_max", t_min));
        }
        crate::error::positive("limits.tilt_max", tilt_max)?;
        if tilt_max >= core::f64::consts::FRAC_PI_2 {
            return Err(Error::invalid("limits.tilt_max", "< pi/2 rad", tilt_max));
        }
        Ok(Limits { t_min, t_max, tilt_max, tan_tilt: libm::tan(tilt_max) })
    }

    /// The rotors of `params`: T = k_T·ω² over the speed range, ±γ_max.
    pub fn from_params(params: &Params) -> Result<Self, Error> {
        params.validate()?;
        let k = params.k_thrust;
        Limits::new(
            k * params.rotor_speed_min * params.rotor_speed_min,
            k * params.rotor_speed_max * params.rotor_speed_max,
            params.tilt_max,
        )
    }

    /// tan γ_max.
    #[inline]
    pub fn tan_tilt(&self) -> f64 {
        self.tan_tilt
    }

    /// How far (X, Y) is outside this rotor's limits, N (0 inside).
    #[inline]
    pub fn violation(&self, x: f64, y: f64) -> f64 {
        let a = self.t_min - x;
        let b = libm::fabs(y) - self.tan_tilt * x;
        let c = libm::sqrt(x * x + y * y) - self.t_max;
        a.max(b).max(c).max(0.0)
    }

    /// min(β, the largest step keeping (X, Y) + step·(dX, dY) inside the
    /// limits), for a start inside them (a start outside by rounding gives 0
    /// unless the move heads back in). This runs for every free rotor at
    /// every desaturation step, and most rotors block nothing: when the
    /// point at β is inside every limit, so is the whole step (the set is
    /// convex) and nothing is solved; otherwise a limit is solved for (a
    /// division, a square root for the cone) only when the point at β is
    /// past it.
    #[inline]
    pub(crate) fn step_limit(&self, x: f64, y: f64, dx: f64, dy: f64, beta: f64) -> f64 {
        let t = self.tan_tilt;
        let (ex, ey) = (x + beta * dx, y + beta * dy);
        if ex >= self.t_min && libm::fabs(ey) <= t * ex && ex * ex + ey * ey <= self.t_max * self.t_max {
            return beta;
        }
        let mut beta = beta;
        // g + β·h ≥ 0 for the three half-planes; crossed before β only if
        // heading out (h < 0) and g + β·h < 0.
        for (g, h) in [(x - self.t_min, dx), (t * x - y, t * dx - dy), (t * x + y, t * dx + dy)] {
            if h < 0.0 && g + beta * h < 0.0 {
                beta = beta.min((-g / h).max(0.0));
            }
        }
        // (x + β dx)² + (y + β dy)² ≤ T²: a β² + 2 b β + c ≤ 0, convex in β
        // with c ≤ 0 at the start, so the cone is crossed before β exactly
        // when the point at β is outside it.
        let (px, py) = (x + beta * dx, y + beta * dy);
        let a = dx * dx + dy * dy;
        if px * px + py * py > self.t_max * self.t_max && a > 0.0 {
            let b = x * dx + y * dy;
            let c = x * x + y * y - self.t_max * self.t_max;
            let disc = b * b - a * c;
            let root = if disc < 0.0 {
                0.0
            } else {
                let sq = libm::sqrt(disc);
                // The larger root, in the form that does not cancel.
                if b <= 0.0 {
                    (-b + sq) / a
                } else {
                    -c / (b + sq)
                }
            };
            beta = beta.min(root.max(0.0));
        }
        beta
    }
}
