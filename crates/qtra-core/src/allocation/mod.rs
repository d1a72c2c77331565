//! Control allocation of the tilt-rotor: from a wanted wrench to four thrusts
//! and four tilts (`docs/MODEL.md` §3), and the real-time allocator.
//!
//! - [`effectiveness`]: rotor geometry, the effectiveness matrix B and the
//!   limits of each rotor;
//! - [`Allocator`]: what every allocator does (the shape of PX4's
//!   `ControlAllocation`): take the effectiveness and limits (and the failed
//!   rotor), allocate a wrench, report how it ended and what was not delivered;
//! - [`fast`]: [`FastAllocator`], the no-heap real-time allocator every plant
//!   flies by default. The constrained SOCP (`qtra-alloc`) implements the same
//!   trait.

pub mod effectiveness;
pub mod fast;

pub use effectiveness::{Effectiveness, Limits, PITCH_SIGN, ROLL_SIGN, SPIN};
pub use fast::{FastAllocator, TILT_WEIGHT};

use nalgebra::{SMatrix, SVector, Vector4};

use crate::error::{finite_all, Error};

/// Number of rotors (and of tilt servos).
pub const ROTORS: usize = 4;
/// Allocation variables v = [X_0..X_3, Y_0..Y_3].
pub const VARS: usize = 2 * ROTORS;
/// Wrench rows of the effectiveness: [Fz, Mx, My, Mz, Fx].
pub const ROWS: usize = 5;

/// A wanted or achieved wrench [Fz, Mx, My, Mz] (N, N·m, N·m, N·m).
pub type Wrench = Vector4<f64>;
/// The allocation variables [X_0..X_3, Y_0..Y_3], N.
pub type Vars = SVector<f64, VARS>;
/// The effectiveness matrix B, rows [Fz, Mx, My, Mz, Fx], columns [X, Y].
pub type EffMatrix = SMatrix<f64, ROWS, VARS>;

/// How an allocation ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AllocStatus {
    /// The wanted wrench is delivered, to 1e-6 of its size (1 + max |w|);
    /// the SOCP delivers it to rounding.
    Solved,
    /// A limit stopped part of the wrench: see the undelivered wrench.
    Saturated,
    /// The constrained solver failed, or its answer was refused (outside the
    /// limits, or worse than the fast allocator's); the fast allocator's
    /// answer is returned instead.
    Fallback,
}

impl AllocStatus {
    /// The name used by the Python API and the logs.
    pub const fn name(self) -> &'static str {
        match self {
            AllocStatus::Solved => "solved",
            AllocStatus::Saturated => "saturated",
            AllocStatus::Fallback => "fallback",
        }
    }
}

/// The outcome of one allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Allocation {
    /// The allocation variables [X_0..X_3, Y_0..Y_3], N.
    pub v: Vars,
    /// Wrench [Fz, Mx, My, Mz] produced by `v`.
    pub achieved: Wrench,
    /// Wanted minus achieved.
    pub undelivered: Wrench,
    /// How it ended.
    pub status: AllocStatus,
}

impl Allocation {
    /// Thrust T_i = ‖(X_i, Y_i)‖ of each rotor, N.
    pub fn thrusts(&self) -> [f64; ROTORS] {
        core::array::from_fn(|i| libm::hypot(self.v[i], self.v[ROTORS + i]))
    }

    /// Tilt γ_i = atan2(Y_i, X_i) of each rotor, rad (0 for a stopped rotor).
    pub fn tilts(&self) -> [f64; ROTORS] {
        core::array::from_fn(|i| {
            let (x, y) = (self.v[i], self.v[ROTORS + i]);
            if x == 0.0 && y == 0.0 {
                0.0
            } else {
                libm::atan2(y, x)
            }
        })
    }
}

/// Checks a wanted wrench: four finite numbers.
pub fn check_wrench(wrench: &Wrench) -> Result<(), Error> {
    finite_all("wrench", wrench.as_slice())
}

/// Checks a failed-rotor index.
pub fn check_failed(failed: Option<usize>) -> Result<(), Error> {
    match failed {
        Some(i) if i >= ROTORS => {
            Err(Error::OutOfRange { arg: "failed_rotor", rule: "a rotor index 0-3", value: i as i64 })
        }
        _ => Ok(()),
    }
}

/// Commanded rotor speeds (rad/s) and tilts (rad) of an allocation, for
/// thrust coefficient `k_thrust`; the speeds are clamped to `[w_min, w_max]`
/// (they are inside already unless the rotor is failed, which gets 0).
pub fn actuator_commands(
    alloc: &Allocation,
    k_thrust: f64,
    speed_range: (f64, f64),
    failed: Option<usize>,
) -> ([f64; ROTORS], [f64; ROTORS]) {
    let t = alloc.thrusts();
    let g = alloc.tilts();
    let speeds = core::array::from_fn(|i| {
        if Some(i) == failed {
            0.0
        } else {
            libm::sqrt(t[i] / k_thrust).clamp(speed_range.0, speed_range.1)
        }
    });
    (speeds, g)
}

/// What every allocator does, in the shape of PX4's `ControlAllocation`:
/// it is given the effectiveness and the actuator limits (and told which
/// rotor has failed), allocates a wanted wrench [Fz, Mx, My, Mz], and reports
/// in the [`Allocation`] how that ended ([`AllocStatus`]) and the wrench it
/// could not deliver.
///
/// A plant owns the truth: [`crate::plant::RigidBodyPlant`] sets the
/// effectiveness and limits of its aircraft and the failed rotor, and calls
/// [`Allocator::allocate`] once a step. An allocator never returns a point
/// outside the limits.
pub trait Allocator {
    /// Replaces the effectiveness and limits (the failed rotor is kept).
    /// May precompute or set up a solver: it is not meant for the control
    /// loop.
    fn set_effectiveness(&mut self, eff: Effectiveness, limits: Limits) -> Result<(), Error>;
    /// Removes rotor `failed` (0–3) from the effectiveness, or with `None`
    /// restores all four.
    fn set_failed(&mut self, failed: Option<usize>) -> Result<(), Error>;
    /// The effectiveness (all rotors).
    fn effectiveness(&self) -> &Effectiveness;
    /// The limits.
    fn limits(&self) -> &Limits;
    /// The failed rotor, if any.
    fn failed(&self) -> Option<usize>;
    /// Allocates `wrench`; fails only on bad input (a non-finite wrench).
    fn allocate(&mut self, wrench: &Wrench) -> Result<Allocation, Error>;
}
