//! The nominal QTRA attitude model, eq (9)–(13) as corrected by `docs/MODEL.md` §2.
//!
//! ```text
//! ẍ_rates = f(ω) + Γ·u + ℜ(t),   ω = (p, q, r) = (φ̇, θ̇, ψ̇)
//! f(ω)    = −I⁻¹ (ω × I ω)
//! Γ       = I⁻¹                    (eq 13, exactly as printed)
//! ```
//!
//! The paper's eq (9)–(11) have typos, corrected here: eq (10) prints `φ̇φ̇`
//! where `φ̇ψ̇` (p·r) is meant, and eq (9)/(11) swap inertia products in the
//! gyroscopic terms (eq (9) has `Izz(Iyy−Ixx)` where the rigid body gives
//! `Izz(Iyy−Izz) − Ixz²`, eq (11) has `Ixx(Ixx−Iyy)` without the `+Ixz²`).
//! The rotor terms of eq (9)–(11) are the control torques u of eq (12); the
//! small-angle assumption of Section 2 identifies Euler rates with body rates.

use crate::integrate::Dynamics;
use crate::params::Inertia;
use crate::{Mat3Of, Real, StateOf, Vec3, Vec3Of};

/// f and Γ for one inertia tensor, precomputed in `f64` and rounded once to
/// the scalar `T`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NominalModel<T: Real = f64> {
    inertia: Inertia,
    tensor: Mat3Of<T>,
    gamma: Mat3Of<T>,
}

impl<T: Real> NominalModel<T> {
    /// The model of an inertia tensor (validate it first: see [`Inertia::validate`]).
    pub fn new(inertia: Inertia) -> Self {
        NominalModel { inertia, tensor: inertia.matrix().cast(), gamma: inertia.gamma().cast() }
    }

    /// The inertia tensor this model was built from.
    pub fn inertia(&self) -> &Inertia {
        &self.inertia
    }

    /// I, kg·m²; also Γ⁻¹, which turns a wanted angular acceleration into a torque.
    #[inline]
    pub fn tensor(&self) -> &Mat3Of<T> {
        &self.tensor
    }

    /// Γ = I⁻¹ of eq (13).
    #[inline]
    pub fn gamma(&self) -> &Mat3Of<T> {
        &self.gamma
    }

    /// I·v: a torque from an angular acceleration (the controllers' last step).
    #[inline]
    pub fn inertia_times(&self, v: &Vec3Of<T>) -> Vec3Of<T> {
        xz_times(&self.tensor, v)
    }

    /// Γ·v = I⁻¹v: an angular acceleration from a torque.
    #[inline]
    pub fn gamma_times(&self, v: &Vec3Of<T>) -> Vec3Of<T> {
        xz_times(&self.gamma, v)
    }

    /// f(ω) = −I⁻¹(ω × Iω), the gyroscopic coupling of eq (9)–(11), rad/s².
    #[inline]
    pub fn f(&self, omega: &Vec3Of<T>) -> Vec3Of<T> {
        -self.gamma_times(&omega.cross(&self.inertia_times(omega)))
    }

    /// Angular acceleration f(ω) + Γu + ℜ, eq (12).
    #[inline]
    pub fn angular_acceleration(&self, omega: &Vec3Of<T>, u: &Vec3Of<T>, disturbance: &Vec3Of<T>) -> Vec3Of<T> {
        self.f(omega) + self.gamma_times(u) + disturbance
    }

    /// Kinetic energy ½ωᵀIω, J.
    pub fn kinetic_energy(&self, omega: &Vec3Of<T>) -> T {
        T::of(0.5) * omega.dot(&self.inertia_times(omega))
    }

    /// Angular momentum Iω, N·m·s.
    pub fn angular_momentum(&self, omega: &Vec3Of<T>) -> Vec3Of<T> {
        self.inertia_times(omega)
    }
}

/// m·v for a matrix with the inertia tensor's pattern (`docs/MODEL.md` §1:
/// only the xz product off the diagonal, so I and I⁻¹ have 5 non-zeros of 9).
/// The dense product's value in the same order of operations: the skipped
/// terms are exact zeros (x + 0 = x), so only the sign of an all-zero row
/// can differ. Half the flops of the dense product, which was most of RK4's.
#[inline(always)]
fn xz_times<T: Real>(m: &Mat3Of<T>, v: &Vec3Of<T>) -> Vec3Of<T> {
    Vec3Of::new(m[(0, 0)] * v[0] + m[(0, 2)] * v[2], m[(1, 1)] * v[1], m[(2, 0)] * v[0] + m[(2, 2)] * v[2])
}

impl NominalModel {
    /// f(ω) written out with the Stevens & Lewis constants (`docs/MODEL.md` §2);
    /// agrees with [`NominalModel::f`] to rounding. Kept as the readable form
    /// the paper's eq (9)–(11) intend, and as a check on the matrix form.
    pub fn f_written_out(&self, omega: &Vec3) -> Vec3 {
        let Inertia { ixx, iyy, izz, ixz } = self.inertia;
        let (p, q, r) = (omega[0], omega[1], omega[2]);
        let d = self.inertia.delta();
        Vec3::new(
            ((izz * (iyy - izz) - ixz * ixz) * q * r + ixz * (ixx - iyy + izz) * p * q) / d,
            ((izz - ixx) * p * r - ixz * (p * p - r * r)) / iyy,
            ((ixx * (ixx - iyy) + ixz * ixz) * p * q - ixz * (ixx - iyy + izz) * q * r) / d,
        )
    }
}

impl<T: Real> Default for NominalModel<T> {
    fn default() -> Self {
        NominalModel::new(Inertia::TABLE1)
    }
}

/// Angles of the 6-state `[φ, φ̇, θ, θ̇, ψ, ψ̇]`.
#[inline]
pub fn angles<T: Real>(x: &StateOf<T>) -> Vec3Of<T> {
    Vec3Of::new(x[0], x[2], x[4])
}

/// Rates of the 6-state `[φ, φ̇, θ, θ̇, ψ, ψ̇]`.
#[inline]
pub fn rates<T: Real>(x: &StateOf<T>) -> Vec3Of<T> {
    Vec3Of::new(x[1], x[3], x[5])
}

/// The 6-state from angles and rates, interleaved as eq (12) orders it.
#[inline]
pub fn interleave<T: Real>(angles: &Vec3Of<T>, rates: &Vec3Of<T>) -> StateOf<T> {
    StateOf::from([angles[0], rates[0], angles[1], rates[1], angles[2], rates[2]])
}

/// Eq (12) as a [`Dynamics`]: the nominal model driven by a held torque and
/// a time-varying disturbance ℜ(t) (rad/s²).
pub struct AttitudeDynamics<'a, F: Fn(f64) -> Vec3Of<T>, T: Real = f64> {
    /// The (plant's) model.
    pub model: &'a NominalModel<T>,
    /// ℜ(t), evaluated at the RK4 stage times.
    pub disturbance: F,
}

impl<T: Real, F: Fn(f64) -> Vec3Of<T>> Dynamics<6, T> for AttitudeDynamics<'_, F, T> {
    type Input = Vec3Of<T>;

    // Inlined into RK4's four stages, so that Γu (the same in all four) is
    // computed once and the stages' independent work interleaves.
    #[inline(always)]
    fn derivative(&self, t: f64, x: &StateOf<T>, u: &Vec3Of<T>) -> StateOf<T> {
        let acc = self.model.angular_acceleration(&rates(x), u, &(self.disturbance)(t));
        StateOf::from([x[1], acc[0], x[3], acc[1], x[5], acc[2]])
    }
}
