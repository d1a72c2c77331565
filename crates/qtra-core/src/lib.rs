//! # qtra-core
//!
//! The real-time core of qtra: everything a flight computer would run, with
//! no heap and no `std` — the QTRA attitude model of eq (9)–(13) (corrected,
//! see `docs/MODEL.md` §2), fixed-step RK4, the scenarios of Section 4, the
//! controllers of Section 3 and its baselines, the closed loop and streaming
//! metrics.
//!
//! `cargo build -p qtra-core --no-default-features` builds it as `#![no_std]`
//! without `alloc`. The `std` feature only adds [`runner`], which collects a
//! run into arrays for Python and the tests, and `std::error::Error`.
//!
//! ```
//! use qtra_core::prelude::*;
//!
//! let params = Params::default();
//! let scenario = Scenario::new(ScenarioKind::Step);
//! let controller = SmcSat::new(SmcSatGains::default(), &params.inertia)?;
//! let plant = NominalPlant::new(&params, &scenario)?;
//! let config = SimConfig::default();
//! let mut sim = Simulation::new(controller, plant, scenario, &params, config)?;
//! let mut metrics = MetricsAccumulator::new(&scenario, config.dt, sim.steps());
//! sim.run(&mut metrics);
//! let sse = metrics.finish().get("steady_state_error").unwrap();
//! assert!(sse.iter().all(|e| *e < 1e-4));
//! # Ok::<(), qtra_core::Error>(())
//! ```
#![no_std]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod allocation;
pub mod closed_loop;
pub mod controller;
pub mod error;
pub mod integrate;
pub mod lanes;
pub mod math;
pub mod metrics;
pub mod model;
pub mod params;
pub mod plant;
pub mod rbf;
pub mod real;
pub mod rng;
#[cfg(feature = "std")]
pub mod runner;
pub mod scenario;

pub use error::Error;
/// The linear-algebra crate of the public types, re-exported so users need no version match.
pub use nalgebra;

pub use real::Real;

/// Per-channel vector (roll, pitch, yaw).
pub type Vec3 = Vec3Of<f64>;
/// 3×3 matrix (inertia, Γ).
pub type Mat3 = Mat3Of<f64>;
/// The attitude state `[φ, φ̇, θ, θ̇, ψ, ψ̇]` of eq (12).
pub type State = StateOf<f64>;
/// [`Vec3`] in the scalar `T` ([`Real`]).
pub type Vec3Of<T> = nalgebra::Vector3<T>;
/// [`Mat3`] in the scalar `T`.
pub type Mat3Of<T> = nalgebra::Matrix3<T>;
/// [`State`] in the scalar `T`.
pub type StateOf<T> = nalgebra::SVector<T, 6>;

/// The names most programs need.
pub mod prelude {
    pub use crate::allocation::{AllocStatus, Allocation, Effectiveness, FastAllocator, Limits, Wrench};
    pub use crate::closed_loop::{Observation, Sample, SimConfig, Simulation, Sink};
    pub use crate::controller::{
        Annsmc, AnnsmcGains, AnyController, AnyGains, Cnnsmc, CnnsmcGains, Controller, ControllerKind, Dipid,
        DipidGains, Gains, Law, ParamSet, Smc, SmcGains, SmcSat, SmcSatGains, Status, Stsmc, StsmcGains,
    };
    pub use crate::error::Error;
    pub use crate::integrate::{rk4_step, Dynamics};
    pub use crate::metrics::{Metrics, MetricsAccumulator};
    pub use crate::model::NominalModel;
    pub use crate::params::{Inertia, Params};
    pub use crate::plant::{Actuators, AnyPlant, NominalPlant, Plant, PlantKind, RigidBodyPlant};
    pub use crate::scenario::{RefSample, Scenario, ScenarioKind};
    pub use crate::{Mat3, Mat3Of, Real, State, StateOf, Vec3, Vec3Of};
}
