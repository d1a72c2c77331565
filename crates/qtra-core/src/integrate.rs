//! Fixed-step classical Runge–Kutta 4 (`docs/MODEL.md` §4).
//!
//! The input `u` is held over the step (zero-order hold, as a digital
//! controller does); anything time-varying inside the dynamics (the
//! disturbance ℜ(t)) is evaluated at the stage times t, t+h/2, t+h/2, t+h.
//! Generic over [`Dynamics`] so the nominal model and the rigid-body plant
//! share one integrator.

use nalgebra::SVector;

/// A continuous-time system ẋ = F(t, x, u) with an `N`-dimensional state.
pub trait Dynamics<const N: usize> {
    /// What is held constant over a step (a torque, actuator commands…).
    type Input;
    /// ẋ at time `t` (s).
    fn derivative(&self, t: f64, x: &SVector<f64, N>, u: &Self::Input) -> SVector<f64, N>;
}

/// One RK4 step of length `h` from `(t, x)` with `u` held.
#[inline]
pub fn rk4_step<const N: usize, D: Dynamics<N>>(
    dynamics: &D,
    t: f64,
    x: &SVector<f64, N>,
    u: &D::Input,
    h: f64,
) -> SVector<f64, N> {
    let half = 0.5 * h;
    let k1 = dynamics.derivative(t, x, u);
    let k2 = dynamics.derivative(t + half, &(x + k1 * half), u);
    let k3 = dynamics.derivative(t + half, &(x + k2 * half), u);
    let k4 = dynamics.derivative(t + h, &(x + k3 * h), u);
    x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
}
