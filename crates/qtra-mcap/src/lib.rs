//! # qtra-mcap
//!
//! MCAP telemetry of qtra runs: files that open in [Foxglove], survive a
//! crash up to the last flushed chunk, and read back into the arrays they
//! were written from. Two encodings of the same messages ([`Encoding`]):
//! JSON with JSON Schemas and a `foxglove.FrameTransform` on `/tf` (the
//! default, [`messages`]), or ROS 2 messages in CDR with a
//! `foxglove_msgs/msg/FrameTransform` ([`cdr`]) — several times faster to
//! write (`BENCHMARKS.md` §7), for long or many runs. The reader takes either.
//!
//! | topic | content | when |
//! |---|---|---|
//! | `/attitude` | t, true state x_k, measurement y_k, reference [r_k, ṙ_k] | every sample |
//! | `/control` | u_k, s_k (eq 17), ṡ estimate, μ_N (eq 22), integrator, fault, saturation | every sample |
//! | `/actuators` | rotor speeds, tilts (actual, commanded), undelivered wrench, allocation status | every sample, on the rigid-body plant |
//! | `/tf` | `world` → `body` rotation, q = qz(ψ)⊗qy(θ)⊗qx(φ) ([`quat`]) | every sample |
//! | `/metrics` | the `docs/MODEL.md` §7 metrics per channel | once, at t = N·h |
//! | metadata `qtra.run` | controller, scenario, plant, dt, duration, seed, gains | at the head |
//!
//! Log time = simulation time, round(t_k·10⁹) ns. The message layout and the
//! JSON encoding of NaN (left out; read back as NaN) are in [`messages`].
//!
//! The control loop never touches the log: [`write_run`] logs a finished
//! [`Trajectory`], and [`StreamSink`] hands samples over a bounded channel
//! to a writer thread.
//!
//! **In Foxglove**: open the file; in a 3D panel set the display frame to
//! `world` (the `body` axes turn with the attitude); in a Plot panel plot
//! e.g. `/attitude.state.roll` against `/attitude.reference.roll`, or
//! `/control.u.yaw`; the run's parameters are under the file's metadata
//! (`qtra.run`).
//!
//! **Crash safety**: chunks close between samples at a bounded size and log
//! time ([`WriterOptions`]) and go to the OS at once; a killed writer leaves
//! a file from which [`recover_run`] (or any streaming MCAP reader) gets
//! every sample of every complete chunk. Errors are [`LogError`]s, never
//! panics; [`LogWriter::finish`] / [`StreamSink::finish`] must be called and
//! report the late ones.
//!
//! ```
//! use qtra_core::prelude::*;
//! use qtra_core::runner;
//!
//! let params = Params::default();
//! let scenario = Scenario::new(ScenarioKind::Step);
//! let config = SimConfig { duration: 0.5, ..SimConfig::default() };
//! let gains = AnyGains::default_for(ControllerKind::SmcSat);
//! let controller = gains.build(&params.inertia)?;
//! let plant = NominalPlant::new(&params, &scenario)?;
//! let traj = runner::run(controller, plant, &scenario, &params, config)?;
//!
//! let info = qtra_mcap::RunInfo::new("smc_sat", "step", "nominal", &config).with_gains(&gains);
//! let path = std::env::temp_dir().join("qtra-mcap-doc.mcap");
//! let stats = qtra_mcap::write_run(&path, &traj, &info)?;
//! assert_eq!(stats.samples, 500);
//!
//! let (back, info_back) = qtra_mcap::read_run(&path)?;
//! assert_eq!(back.state, traj.state);
//! assert_eq!(info_back, info);
//! # std::fs::remove_file(&path).ok();
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! [Foxglove]: https://foxglove.dev
//! [`Trajectory`]: qtra_core::runner::Trajectory
#![warn(missing_docs)]

pub mod cdr;
pub mod error;
mod format;
pub mod info;
pub mod messages;
pub mod quat;
pub mod reader;
pub mod stream;
pub mod writer;

pub use error::LogError;
pub use info::RunInfo;
pub use reader::{read_run, read_run_bytes, recover_run, recover_run_bytes, Recovered};
pub use stream::{Overflow, StreamSink};
pub use writer::{write_run, write_run_to, write_run_with, Encoding, LogWriter, WriteStats, WriterOptions};
