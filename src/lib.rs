//! # qtra
//!
//! Design, tune and test attitude controllers of quad tilt-rotor aircraft,
//! after *Adaptive Neural Network Sliding Mode Control for Quad Tilt Rotor
//! Aircraft*. This crate is the std facade over the workspace:
//!
//! - [`core`]: the `no_std`, allocation-free real-time core (model, RK4,
//!   controllers, closed loop, metrics);
//! - [`tune`]: M-CBDCS and PSO on rayon, controller tuning;
//! - [`alloc`]: constrained control allocation on clarabel;
//! - [`mcap`]: telemetry that opens in Foxglove;
//! - [`results`]: the README's Results tables, generated;
//! - [`monte_carlo`]: the Monte-Carlo study of `docs/monte_carlo.md`, its
//!   tables generated.
#![warn(missing_docs)]

pub use qtra_alloc as alloc;
pub use qtra_core as core;
pub use qtra_mcap as mcap;
pub use qtra_shipped as shipped;
pub use qtra_sim as sim;
pub use qtra_tune as tune;

pub mod monte_carlo;
pub mod results;
