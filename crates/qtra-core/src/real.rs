//! The scalar of the real-time core: `f64` (the default, every published
//! figure) or `f32` (flight computers whose FPU is single precision, as PX4
//! flies its rate loop).
//!
//! The model, RK4, the RBF network, the six control laws, the nominal plant
//! and the closed loop are generic over [`Real`]; parameters (inertia, gains,
//! scenarios, time) stay `f64` and are rounded once, at construction or at
//! the loop's edge, to the run's scalar. With `T = f64` every conversion is
//! the identity and every operation the one the `f64`-only core did, so the
//! results are unchanged bit for bit.
//!
//! Transcendental functions go through [`exp`] and [`sqrt`], never
//! nalgebra's own (which switches between `std` and `libm` with the features
//! the workspace enables): the MCU build must compute what the host
//! computes. [`sqrt`] is `libm`'s (correctly rounded) in both widths; [`exp`]
//! is [`math::exp`](crate::math::exp) in `f64` and `libm`'s `expf` in `f32`.
//!
//! ```
//! use qtra_core::prelude::*;
//! let params = Params::default();
//! let scenario = Scenario::new(ScenarioKind::Step);
//! let controller = AnyGains::default_for(ControllerKind::Annsmc).build_in::<f32>(&params.inertia)?;
//! let plant = NominalPlant::<f32>::new(&params, &scenario)?;
//! let mut sim = Simulation::new(controller, plant, scenario, &params, SimConfig::default())?;
//! while let Some(sample) = sim.step() {
//!     let _roll: f32 = sample.x[0];
//! }
//! # assert_eq!(sim.done(), 10_000);
//! # Ok::<(), qtra_core::Error>(())
//! ```
//!
//! A law alone, as a flight computer runs it: [`Annsmc::with_gains`](crate::controller::Annsmc::with_gains)
//! (each built-in law has one) builds it in any scalar, and
//! [`Controller::update`](crate::controller::Controller::update) takes and returns that scalar.

use nalgebra::RealField;

/// A floating-point scalar of the real-time core (`f32` or `f64`).
pub trait Real: RealField + Copy + Default + core::iter::Sum + 'static {
    /// The nearest value to `x`.
    fn of(x: f64) -> Self;
    /// The value as `f64` (exact).
    fn to_f64(self) -> f64;
    /// eˣ as the core computes it (use [`exp`]).
    fn core_exp(self) -> Self;
    /// √x by `libm`, correctly rounded (use [`sqrt`]).
    fn libm_sqrt(self) -> Self;
    /// [`core_exp`](Real::core_exp) of each entry (use [`exp_each`]): a
    /// network layer's units at once.
    #[inline]
    fn core_exp_each<const N: usize>(x: [Self; N]) -> [Self; N] {
        x.map(Self::core_exp)
    }
}

impl Real for f64 {
    #[inline]
    fn of(x: f64) -> Self {
        x
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline]
    fn core_exp(self) -> Self {
        crate::math::exp(self)
    }
    #[inline]
    fn libm_sqrt(self) -> Self {
        libm::sqrt(self)
    }
    /// On lanes ([`lanes::exp`](crate::lanes::exp)): the same bits as one by
    /// one, and the layer's exps share each instruction (two a register on
    /// baseline x86-64).
    #[inline]
    fn core_exp_each<const N: usize>(x: [Self; N]) -> [Self; N] {
        crate::lanes::exp(crate::lanes::Lanes(x)).0
    }
}

impl Real for f32 {
    #[inline]
    fn of(x: f64) -> Self {
        x as f32
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline]
    fn core_exp(self) -> Self {
        libm::expf(self)
    }
    #[inline]
    fn libm_sqrt(self) -> Self {
        libm::sqrtf(self)
    }
}

/// eˣ ([`math::exp`](crate::math::exp) in `f64`, `libm`'s `expf` in `f32`).
#[inline]
pub fn exp<T: Real>(x: T) -> T {
    x.core_exp()
}

/// eˣ of each entry, the bits of [`exp`] on each.
#[inline]
pub fn exp_each<T: Real, const N: usize>(x: [T; N]) -> [T; N] {
    T::core_exp_each(x)
}

/// √x (`libm`'s `sqrt` or `sqrtf`).
#[inline]
pub fn sqrt<T: Real>(x: T) -> T {
    x.libm_sqrt()
}
