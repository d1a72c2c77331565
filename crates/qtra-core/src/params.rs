//! Aircraft parameters: Table 1 of the paper plus the project's documented
//! choices (`docs/MODEL.md` §1).
//!
//! Table 1 gives mass and inertia only. Everything the rigid-body plant and
//! the allocators need beyond that (torque limits, arm lengths, thrust
//! coefficient, actuator ranges and lags) is **not in the paper**: these are
//! the project's choices, marked as such on each field.

use crate::error::{finite, non_negative, positive, positive_all, Error};
use crate::{Mat3, Vec3};

/// Inertia tensor, aircraft convention (symmetric about the x–z plane,
/// `I_xy = I_yz = 0`), kg·m²:
///
/// ```text
/// I = [[ Ixx, 0,  -Ixz],
///      [ 0,   Iyy,  0 ],
///      [-Ixz, 0,   Izz]]
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Roll moment of inertia, kg·m².
    pub ixx: f64,
    /// Pitch moment of inertia, kg·m².
    pub iyy: f64,
    /// Yaw moment of inertia, kg·m².
    pub izz: f64,
    /// Roll–yaw product of inertia, kg·m².
    pub ixz: f64,
}

impl Inertia {
    /// Table 1 of the paper.
    pub const TABLE1: Inertia = Inertia { ixx: 4.568, iyy: 3.109, izz: 2.796, ixz: 0.028 };

    /// Δ = Ixx·Izz − Ixz², the determinant of the x–z block.
    #[inline]
    pub fn delta(&self) -> f64 {
        self.ixx * self.izz - self.ixz * self.ixz
    }

    /// The tensor as a matrix (`docs/MODEL.md` §1).
    #[inline]
    pub fn matrix(&self) -> Mat3 {
        Mat3::new(self.ixx, 0.0, -self.ixz, 0.0, self.iyy, 0.0, -self.ixz, 0.0, self.izz)
    }

    /// Γ = I⁻¹, eq (13): the input matrix of the attitude model. With the
    /// aircraft-convention tensor (−Ixz off the diagonal) the inverse has +Ixz/Δ
    /// off the diagonal, exactly as the paper prints it.
    #[inline]
    pub fn gamma(&self) -> Mat3 {
        let d = self.delta();
        Mat3::new(self.izz / d, 0.0, self.ixz / d, 0.0, 1.0 / self.iyy, 0.0, self.ixz / d, 0.0, self.ixx / d)
    }

    /// Case 3's parameter perturbation: the diagonal scaled by `k`, Ixz kept.
    pub fn scaled_diagonal(&self, k: f64) -> Inertia {
        Inertia { ixx: self.ixx * k, iyy: self.iyy * k, izz: self.izz * k, ixz: self.ixz }
    }

    /// Finite entries, positive diagonal and positive definite (Δ > 0).
    pub fn validate(&self) -> Result<(), Error> {
        finite("inertia.ixz", self.ixz)?;
        positive("inertia.ixx", self.ixx)?;
        positive("inertia.iyy", self.iyy)?;
        positive("inertia.izz", self.izz)?;
        let d = self.delta();
        if d.is_nan() || d <= 0.0 {
            return Err(Error::invalid("inertia.ixx*izz-ixz^2", "> 0 (positive definite)", d));
        }
        Ok(())
    }
}

impl Default for Inertia {
    fn default() -> Self {
        Inertia::TABLE1
    }
}

/// Everything physical about the aircraft.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Mass, kg (Table 1).
    pub mass: f64,
    /// Gravity, m/s².
    pub g: f64,
    /// Inertia tensor (Table 1).
    pub inertia: Inertia,
    /// Torque limits (roll, pitch, yaw), N·m, applied as an element-wise clamp
    /// to every command before it reaches the plant. Project choice.
    pub u_max: Vec3,
    /// Arm lengths L_x, L_y, L_z of eq (3), m. Project choice.
    pub arm: Vec3,
    /// Thrust coefficient k_T in T = k_T·ω², N/(rad/s)². Project choice.
    pub k_thrust: f64,
    /// Reaction-torque coefficient k_Q in Q = k_Q·ω², N·m/(rad/s)². Project
    /// choice (a typical k_Q/k_T ratio of 1/60 m for this rotor size).
    pub k_torque: f64,
    /// Rotor speed range, rad/s. Project choice.
    pub rotor_speed_min: f64,
    /// Upper end of the rotor speed range, rad/s. Project choice.
    pub rotor_speed_max: f64,
    /// Tilt range ±γ_max, rad (±15°). Project choice.
    pub tilt_max: f64,
    /// Tilt servo rate limit, rad/s. Project choice.
    pub tilt_rate_max: f64,
    /// Motor (rotor speed) time constant, s. Project choice.
    pub motor_tau: f64,
    /// Tilt servo time constant, s. Project choice.
    pub servo_tau: f64,
    /// Each rotor's moment of inertia J_r about its spin axis (propeller and
    /// motor bell), kg·m²; its gyroscopic, spin-up and tilt-precession
    /// torques act on the rigid body (`docs/MODEL.md` §3). 0 leaves them out.
    /// Project choice, 2e-4 (`docs/MODEL.md` §1: a 15-inch propeller and
    /// its motor, the size these thrusts need).
    pub rotor_inertia: f64,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            mass: 6.25,
            g: 9.81,
            inertia: Inertia::TABLE1,
            u_max: Vec3::new(12.0, 12.0, 4.0),
            arm: Vec3::new(0.4, 0.4, 0.4),
            k_thrust: 4.0e-5,
            k_torque: 4.0e-5 / 60.0,
            rotor_speed_min: 100.0,
            rotor_speed_max: 900.0,
            tilt_max: 15.0_f64.to_radians(),
            tilt_rate_max: 2.0,
            motor_tau: 0.02,
            servo_tau: 0.05,
            rotor_inertia: 2.0e-4,
        }
    }
}

impl Params {
    /// Checks every field; the first broken rule is returned.
    pub fn validate(&self) -> Result<(), Error> {
        positive("mass", self.mass)?;
        positive("g", self.g)?;
        self.inertia.validate()?;
        positive_all("u_max", self.u_max.as_slice())?;
        positive_all("arm", self.arm.as_slice())?;
        positive("k_thrust", self.k_thrust)?;
        positive("k_torque", self.k_torque)?;
        positive("rotor_speed_min", self.rotor_speed_min)?;
        positive("rotor_speed_max", self.rotor_speed_max)?;
        if self.rotor_speed_min >= self.rotor_speed_max {
            return Err(Error::invalid("rotor_speed_min", "< rotor_speed_max", self.rotor_speed_min));
        }
        positive("tilt_max", self.tilt_max)?;
        if self.tilt_max >= core::f64::consts::FRAC_PI_2 {
            return Err(Error::invalid("tilt_max", "< pi/2 rad", self.tilt_max));
        }
        positive("tilt_rate_max", self.tilt_rate_max)?;
        positive("motor_tau", self.motor_tau)?;
        positive("servo_tau", self.servo_tau)?;
        non_negative("rotor_inertia", self.rotor_inertia)?;
        Ok(())
    }
}
