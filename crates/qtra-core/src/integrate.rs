//! Fixed-step classical Runge–Kutta 4 (`docs/MODEL.md` §4).
//!
//! The input `u` is held over the step (zero-order hold, as a digital
//! controller does); anything time-varying inside the dynamics (the
//! disturbance ℜ(t)) is evaluated at the stage times t, t+h/2, t+h/2, t+h.
//! Generic over [`Dynamics`] so the nominal model and the rigid-body plant
//! share one integrator. The state is in the core's scalar `T`; time stays
//! `f64`, so that t_k = k·h names the same instants in `f32` runs.

use nalgebra::SVector;

use crate::Real;

/// A continuous-time system ẋ = F(t, x, u) with an `N`-dimensional state.
pub trait Dynamics<const N: usize, T: Real = f64> {
    /// What is held constant over a step (a torque, actuator commands…).
    type Input;
    /// ẋ at time `t` (s).
    fn derivative(&self, t: f64, x: &SVector<T, N>, u: &Self::Input) -> SVector<T, N>;
}

/// One RK4 step of length `h` from `(t, x)` with `u` held.
// Always inlined: left to the compiler, the wheel's closed loop called it
// out of line, 15 % of a `qtra.simulate` (BENCHMARKS.md §4).
#[inline(always)]
pub fn rk4_step<const N: usize, T: Real, D: Dynamics<N, T>>(
    dynamics: &D,
    t: f64,
    x: &SVector<T, N>,
    u: &D::Input,
    h: f64,
) -> SVector<T, N> {
    let half = 0.5 * h;
    let (half_t, h_t) = (T::of(half), T::of(h));
    let k1 = dynamics.derivative(t, x, u);
    let k2 = dynamics.derivative(t + half, &(x + k1 * half_t), u);
    let k3 = dynamics.derivative(t + half, &(x + k2 * half_t), u);
    let k4 = dynamics.derivative(t + h, &(x + k3 * h_t), u);
    x + (k1 + (k2 + k3) * T::of(2.0) + k4) * T::of(h / 6.0)
}
