//! Plants the closed loop can fly: the [`Plant`] trait and its two truths,
//!
//! - [`NominalPlant`]: the attitude model of `docs/MODEL.md` §2 (eq (12)), the
//!   torque command acting directly;
//! - [`RigidBodyPlant`]: the rigid body of `docs/MODEL.md` §3 with full Euler
//!   kinematics, four lagged rotors and four tilt servos, the torque command
//!   reaching them through control allocation.
//!
//! [`PlantKind`] names them (`"nominal"`, `"rigid_body"`, as the Python API's
//! `plant=` argument) and [`AnyPlant`] picks one at run time.

mod nominal;
mod rigid_body;

pub use nominal::NominalPlant;
pub use rigid_body::{RigidBodyDynamics, RigidBodyPlant, RigidBodyState};

use crate::allocation::{AllocStatus, Allocator, FastAllocator, ROTORS};
use crate::error::Error;
use crate::params::Params;
use crate::scenario::{Scenario, Stages};
use crate::{Real, State, StateOf, Vec3, Vec3Of};

/// What a plant with actuators reports for one step: the actuator states at
/// the step's start, the commands held over it, and how the allocation of
/// that step's torque command went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuators {
    /// Rotor speeds ω_i at the start of the step, rad/s.
    pub rotor_speed: [f64; ROTORS],
    /// Tilt angles γ_i at the start of the step, rad.
    pub tilt: [f64; ROTORS],
    /// Commanded rotor speeds, held over the step, rad/s.
    pub rotor_speed_cmd: [f64; ROTORS],
    /// Commanded tilts, held over the step, rad.
    pub tilt_cmd: [f64; ROTORS],
    /// The wrench [Fz, Mx, My, Mz] asked of the allocator (N, N·m).
    pub wrench: [f64; 4],
    /// The part of it the allocation could not deliver (wanted − achieved).
    pub undelivered: [f64; 4],
    /// How the allocation ended.
    pub status: AllocStatus,
}

/// A simulated aircraft: takes a torque command held over a step, reports
/// its true attitude state, in the scalar `T` (`f64` unless said otherwise).
pub trait Plant<T: Real = f64> {
    /// True `[φ, φ̇, θ, θ̇, ψ, ψ̇]` (rad, rad/s; Euler rates).
    fn attitude(&self) -> StateOf<T>;
    /// Advances from `t` by `h` with torque command `u` (N·m) held and the
    /// external disturbance ℜ (rad/s²) at the RK4 stage times t, t + h/2,
    /// t + h (`docs/MODEL.md` §4; [`crate::scenario::Disturbance::stages`]
    /// gives a scenario's).
    fn step(&mut self, t: f64, u: &Vec3Of<T>, h: f64, disturbance: &Stages<T>);
    /// Restarts from attitude state `x0`.
    fn reset(&mut self, x0: &StateOf<T>);
    /// The largest step (s) with which RK4 and the discrete controllers stay
    /// inside their stability region on this plant.
    fn max_dt(&self) -> f64;
    /// After [`Plant::step`]: that step's actuator record. `None` for plants
    /// without actuators (the default).
    fn actuators(&self) -> Option<Actuators> {
        None
    }
}

/// The plants, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PlantKind {
    /// [`NominalPlant`], `docs/MODEL.md` §2.
    Nominal,
    /// [`RigidBodyPlant`], `docs/MODEL.md` §3.
    RigidBody,
}

impl PlantKind {
    /// Every plant.
    pub const ALL: [PlantKind; 2] = [PlantKind::Nominal, PlantKind::RigidBody];

    /// The name used by the Python API (`plant=`) and the reports.
    pub const fn name(self) -> &'static str {
        match self {
            PlantKind::Nominal => "nominal",
            PlantKind::RigidBody => "rigid_body",
        }
    }

    /// The plant of a name, if it is one.
    pub fn from_name(name: &str) -> Option<Self> {
        PlantKind::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// ℜ(s) for the dynamics of one RK4 step from `t` of length `h`: the stage
/// of `stages` nearest `s` (the integrator asks at t, t + h/2 twice, t + h;
/// nearest, not equal, so no float comparison decides).
#[inline]
pub(crate) fn stage_picker<T: Real>(t: f64, h: f64, stages: &Stages<T>) -> impl Fn(f64) -> Vec3Of<T> + '_ {
    let (first, second) = (t + 0.25 * h, t + 0.75 * h);
    move |s| {
        if s < first {
            stages[0]
        } else if s < second {
            stages[1]
        } else {
            stages[2]
        }
    }
}

/// Either plant, picked at run time; dispatch is a `match`, no allocation.
/// `A` is the rigid body's allocator (the fast allocator by default).
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
pub enum AnyPlant<A: Allocator = FastAllocator> {
    /// See [`NominalPlant`].
    Nominal(NominalPlant),
    /// See [`RigidBodyPlant`].
    RigidBody(RigidBodyPlant<A>),
}

impl AnyPlant {
    /// The plant `kind` of the aircraft `params` in `scenario` (inertia
    /// scaling, initial state, rotor fault); the rigid body flies the fast
    /// allocator.
    pub fn new(kind: PlantKind, params: &Params, scenario: &Scenario) -> Result<Self, Error> {
        Ok(match kind {
            PlantKind::Nominal => AnyPlant::Nominal(NominalPlant::new(params, scenario)?),
            PlantKind::RigidBody => AnyPlant::RigidBody(RigidBodyPlant::new(params, scenario)?),
        })
    }
}

impl<A: Allocator> AnyPlant<A> {
    /// Which plant this is.
    pub fn kind(&self) -> PlantKind {
        match self {
            AnyPlant::Nominal(_) => PlantKind::Nominal,
            AnyPlant::RigidBody(_) => PlantKind::RigidBody,
        }
    }
}

macro_rules! dispatch {
    ($self:expr, $p:ident => $body:expr) => {
        match $self {
            AnyPlant::Nominal($p) => $body,
            AnyPlant::RigidBody($p) => $body,
        }
    };
}

impl<A: Allocator> Plant for AnyPlant<A> {
    #[inline]
    fn attitude(&self) -> State {
        dispatch!(self, p => p.attitude())
    }
    #[inline]
    fn step(&mut self, t: f64, u: &Vec3, h: f64, disturbance: &Stages) {
        dispatch!(self, p => p.step(t, u, h, disturbance))
    }
    fn reset(&mut self, x0: &State) {
        dispatch!(self, p => p.reset(x0))
    }
    fn max_dt(&self) -> f64 {
        dispatch!(self, p => p.max_dt())
    }
    fn actuators(&self) -> Option<Actuators> {
        dispatch!(self, p => p.actuators())
    }
}
