//! The messages of a qtra log, their JSON encoding and JSON Schemas, and the
//! row type they are built from (their CDR encoding is in [`crate::cdr`]).
//!
//! | topic | schema | one message |
//! |---|---|---|
//! | `/attitude` | `qtra.Attitude` | per sample: t, true state x_k, measurement y_k, reference [r_k, ṙ_k] |
//! | `/control` | `qtra.Control` | per sample: u_k, s_k (eq 17), ṡ estimate, μ_N (eq 22), integrator, fault, saturation |
//! | `/actuators` | `qtra.Actuators` | per sample, on plants with actuators (the rigid body): rotor speeds and tilts (actual and commanded), undelivered wrench, allocation status |
//! | `/tf` | `foxglove.FrameTransform` | per sample: `world` → `body` rotation from (φ, θ, ψ), see [`crate::quat`] |
//! | `/metrics` | `qtra.Metrics` | once, at the end: every `docs/MODEL.md` §7 metric per channel |
//!
//! Angles in rad, rates in rad/s, torques in N·m, t in s; per-channel
//! objects are `{roll, pitch, yaw}`, states
//! `{roll, roll_rate, pitch, pitch_rate, yaw, yaw_rate}` (the order of
//! eq (12)), per-rotor objects `{rotor0 … rotor3}` (the allocation's rotor
//! indices) and wrenches `{fz, mx, my, mz}` (N, N·m).
//!
//! **Non-finite numbers.** JSON has no NaN. A NaN or ±∞ value (the status
//! fields of a controller that lacks them, a metric that is undefined) is
//! *left out* of its object: every number property is optional in the
//! schemas, and a reader takes a missing number (or a `null`) as NaN. This
//! keeps every schema type a plain `"number"`, which Foxglove's JSON-Schema
//! parser and plot panels understand, and every message valid JSON. An
//! infinity therefore reads back as NaN. `/tf` needs all four quaternion
//! components: a sample whose attitude is non-finite gets no `/tf` message.

use qtra_core::allocation::{AllocStatus, ROTORS};
use qtra_core::closed_loop::Sample;
use qtra_core::metrics::{Metrics, COUNT, NAMES};
use qtra_core::runner::Trajectory;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use serde_json::{json, Value};

use crate::quat::Quat;

/// Topic of the state, measurement and reference.
pub const TOPIC_ATTITUDE: &str = "/attitude";
/// Topic of the controller's output and status.
pub const TOPIC_CONTROL: &str = "/control";
/// Topic of the rotors, tilts and allocation (plants with actuators).
pub const TOPIC_ACTUATORS: &str = "/actuators";
/// Topic of the body frame's orientation for Foxglove's 3D panel.
pub const TOPIC_TF: &str = "/tf";
/// Topic of the run's metrics (one message, at the end).
pub const TOPIC_METRICS: &str = "/metrics";

/// Parent frame of `/tf` (inertial, east-north-up).
pub const WORLD_FRAME: &str = "world";
/// Child frame of `/tf` (body: X forward, Z up).
pub const BODY_FRAME: &str = "body";

pub(crate) fn nan() -> f64 {
    f64::NAN
}

pub(crate) fn not_finite(v: &f64) -> bool {
    !v.is_finite()
}

/// A number, or `null` → NaN.
pub(crate) fn number<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

macro_rules! numbers {
    ($(#[$m:meta])* $name:ident { $($(#[$fm:meta])* $f:ident),* $(,)? }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, Serialize, Deserialize)]
        pub struct $name {
            $(
                $(#[$fm])*
                #[serde(default = "nan", skip_serializing_if = "not_finite", deserialize_with = "number")]
                pub $f: f64,
            )*
        }
        impl $name {
            /// Field names, in order.
            pub const FIELDS: &'static [&'static str] = &[$(stringify!($f)),*];
        }
    };
}

numbers! {
    /// A per-channel quantity.
    Axes {
        /// Roll channel (φ, x).
        roll,
        /// Pitch channel (θ, y).
        pitch,
        /// Yaw channel (ψ, z).
        yaw,
    }
}

numbers! {
    /// An attitude state `[φ, φ̇, θ, θ̇, ψ, ψ̇]`, eq (12).
    EulerState {
        /// φ, rad.
        roll,
        /// φ̇, rad/s.
        roll_rate,
        /// θ, rad.
        pitch,
        /// θ̇, rad/s.
        pitch_rate,
        /// ψ, rad.
        yaw,
        /// ψ̇, rad/s.
        yaw_rate,
    }
}

numbers! {
    /// A per-rotor quantity, rotor indices as in the allocation.
    Rotors {
        /// Rotor 0.
        rotor0,
        /// Rotor 1.
        rotor1,
        /// Rotor 2.
        rotor2,
        /// Rotor 3.
        rotor3,
    }
}

numbers! {
    /// A wrench [Fz, Mx, My, Mz], N and N·m.
    WrenchObj {
        /// Collective force F_z, N.
        fz,
        /// Roll moment M_x, N·m.
        mx,
        /// Pitch moment M_y, N·m.
        my,
        /// Yaw moment M_z, N·m.
        mz,
    }
}

impl Rotors {
    /// From four values.
    pub fn from_slice(v: &[f64]) -> Self {
        Rotors { rotor0: v[0], rotor1: v[1], rotor2: v[2], rotor3: v[3] }
    }

    /// The four values.
    pub fn to_array(&self) -> [f64; 4] {
        [self.rotor0, self.rotor1, self.rotor2, self.rotor3]
    }
}

impl WrenchObj {
    /// From [Fz, Mx, My, Mz].
    pub fn from_slice(v: &[f64]) -> Self {
        WrenchObj { fz: v[0], mx: v[1], my: v[2], mz: v[3] }
    }

    /// [Fz, Mx, My, Mz].
    pub fn to_array(&self) -> [f64; 4] {
        [self.fz, self.mx, self.my, self.mz]
    }
}

impl Axes {
    /// From `[roll, pitch, yaw]`.
    pub fn from_slice(v: &[f64]) -> Self {
        Axes { roll: v[0], pitch: v[1], yaw: v[2] }
    }

    /// `[roll, pitch, yaw]`.
    pub fn to_array(&self) -> [f64; 3] {
        [self.roll, self.pitch, self.yaw]
    }
}

impl EulerState {
    /// From the interleaved `[φ, φ̇, θ, θ̇, ψ, ψ̇]`.
    pub fn from_slice(v: &[f64]) -> Self {
        EulerState { roll: v[0], roll_rate: v[1], pitch: v[2], pitch_rate: v[3], yaw: v[4], yaw_rate: v[5] }
    }

    /// The interleaved `[φ, φ̇, θ, θ̇, ψ, ψ̇]`.
    pub fn to_array(&self) -> [f64; 6] {
        [self.roll, self.roll_rate, self.pitch, self.pitch_rate, self.yaw, self.yaw_rate]
    }
}

/// Per-channel flags.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Flags {
    /// Roll channel.
    pub roll: bool,
    /// Pitch channel.
    pub pitch: bool,
    /// Yaw channel.
    pub yaw: bool,
}

/// `/attitude`, schema `qtra.Attitude`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct AttitudeMsg {
    /// t_k = k·h, s (the log time is the same in ns; this keeps every bit).
    pub t: f64,
    /// True state x_k.
    pub state: EulerState,
    /// Measurement y_k the controller saw.
    pub measured: EulerState,
    /// Reference [r_k, ṙ_k], interleaved like the state.
    pub reference: EulerState,
}

/// `/control`, schema `qtra.Control`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct ControlMsg {
    /// t_k, s.
    pub t: f64,
    /// Applied (clamped) torque u_k, N·m.
    pub u: Axes,
    /// Sliding variable s_k, eq (17) (absent without one).
    pub sliding: Axes,
    /// ṡ estimate (absent without one).
    pub sliding_rate: Axes,
    /// Adaptive switching factor μ_N, eq (22) (absent without one).
    pub mu: Axes,
    /// Integrator state (DIPID's ∫e, super-twisting's v; absent without one).
    pub integrator: Axes,
    /// The controller saw a non-finite input or result and held its output.
    pub fault: bool,
    /// The controller asked for more than the torque limit, per channel.
    pub saturated: Flags,
}

/// `/actuators`, schema `qtra.Actuators`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct ActuatorsMsg {
    /// t_k, s.
    pub t: f64,
    /// Rotor speeds ω_i at the step's start, rad/s.
    pub rotor_speed: Rotors,
    /// Tilt angles γ_i at the step's start, rad.
    pub tilt: Rotors,
    /// Commanded rotor speeds, held over the step, rad/s.
    pub rotor_speed_cmd: Rotors,
    /// Commanded tilts, held over the step, rad.
    pub tilt_cmd: Rotors,
    /// Wrench the allocation could not deliver (wanted − achieved).
    pub undelivered: WrenchObj,
    /// `solved`, `saturated` or `fallback`.
    pub status: Status,
}

/// [`AllocStatus`] by its API name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Status(pub AllocStatus);

/// Every allocation status, for the schema's enum and the reader.
pub const ALLOC_STATUSES: [AllocStatus; 3] = [AllocStatus::Solved, AllocStatus::Saturated, AllocStatus::Fallback];

impl Serialize for Status {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.0.name())
    }
}

impl<'de> Deserialize<'de> for Status {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = std::borrow::Cow::<str>::deserialize(d)?;
        ALLOC_STATUSES
            .into_iter()
            .find(|s| s.name() == name)
            .map(Status)
            .ok_or_else(|| serde::de::Error::custom(format!("unknown allocation status {name:?}")))
    }
}

/// The actuator columns of one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorRow {
    /// Rotor speeds, rad/s.
    pub rotor_speed: [f64; ROTORS],
    /// Tilts, rad.
    pub tilt: [f64; ROTORS],
    /// Commanded rotor speeds, rad/s.
    pub rotor_speed_cmd: [f64; ROTORS],
    /// Commanded tilts, rad.
    pub tilt_cmd: [f64; ROTORS],
    /// Undelivered wrench [Fz, Mx, My, Mz].
    pub undelivered: [f64; 4],
    /// Allocation status.
    pub status: AllocStatus,
}

/// `foxglove.Time`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
pub struct Time {
    /// Whole seconds.
    pub sec: u32,
    /// Nanoseconds, 0 … 999 999 999.
    pub nsec: u32,
}

impl Time {
    /// From a log time in ns.
    pub fn from_ns(ns: u64) -> Self {
        Time { sec: (ns / 1_000_000_000) as u32, nsec: (ns % 1_000_000_000) as u32 }
    }

    /// Back to ns.
    pub fn to_ns(self) -> u64 {
        u64::from(self.sec) * 1_000_000_000 + u64::from(self.nsec)
    }
}

/// `foxglove.Vector3`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct Vector3 {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// z, m.
    pub z: f64,
}

/// `foxglove.Quaternion`, fields in Foxglove's order x, y, z, w.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl From<Quat> for Quaternion {
    fn from(q: Quat) -> Self {
        Quaternion { x: q.x, y: q.y, z: q.z, w: q.w }
    }
}

/// `/tf`, schema `foxglove.FrameTransform` (exact field names).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FrameTransform<'a> {
    /// Time of the transform (the sample's log time).
    pub timestamp: Time,
    /// `world`.
    #[serde(borrow)]
    pub parent_frame_id: std::borrow::Cow<'a, str>,
    /// `body`.
    #[serde(borrow)]
    pub child_frame_id: std::borrow::Cow<'a, str>,
    /// Always zero: the attitude model has no position.
    pub translation: Vector3,
    /// Orientation of `body` in `world`, q = qz(ψ) ⊗ qy(θ) ⊗ qx(φ).
    pub rotation: Quaternion,
}

/// `/metrics`, schema `qtra.Metrics`: metric name → per-channel values.
#[derive(Debug, Clone, Copy)]
pub struct MetricsMsg(pub Metrics);

impl Serialize for MetricsMsg {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(COUNT))?;
        for (name, v) in self.0.iter() {
            m.serialize_entry(name, &Axes::from_slice(&v))?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for MetricsMsg {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let map = std::collections::BTreeMap::<String, Axes>::deserialize(d)?;
        let mut values = [[f64::NAN; 3]; COUNT];
        for (i, name) in NAMES.iter().enumerate() {
            if let Some(a) = map.get(*name) {
                values[i] = a.to_array();
            }
        }
        Ok(MetricsMsg(Metrics { values }))
    }
}

/// One sample as logged: a row of a [`Trajectory`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Sample index k.
    pub k: usize,
    /// t_k, s.
    pub t: f64,
    /// x_k.
    pub state: [f64; 6],
    /// y_k.
    pub measured: [f64; 6],
    /// [r_k, ṙ_k] interleaved.
    pub reference: [f64; 6],
    /// u_k, N·m.
    pub control: [f64; 3],
    /// s_k.
    pub sliding: [f64; 3],
    /// ṡ estimate.
    pub sliding_rate: [f64; 3],
    /// μ_N.
    pub mu: [f64; 3],
    /// Integrator state.
    pub integrator: [f64; 3],
    /// Controller fault flag.
    pub fault: bool,
    /// Saturation flags.
    pub saturated: [bool; 3],
    /// Actuator record (plants with actuators only).
    pub actuators: Option<ActuatorRow>,
}

fn arr<const N: usize>(v: &[f64], k: usize) -> [f64; N] {
    let mut a = [0.0; N];
    a.copy_from_slice(&v[N * k..N * (k + 1)]);
    a
}

impl Row {
    /// Sample k of a trajectory whose lengths were checked by [`check_lengths`].
    pub fn of(traj: &Trajectory, k: usize) -> Self {
        Row {
            k,
            t: traj.t[k],
            state: arr(&traj.state, k),
            measured: arr(&traj.measured, k),
            reference: arr(&traj.reference, k),
            control: arr(&traj.control, k),
            sliding: arr(&traj.sliding, k),
            sliding_rate: arr(&traj.sliding_rate, k),
            mu: arr(&traj.mu, k),
            integrator: arr(&traj.integrator, k),
            fault: traj.fault[k],
            saturated: [traj.saturated[3 * k], traj.saturated[3 * k + 1], traj.saturated[3 * k + 2]],
            actuators: (!traj.allocation_status.is_empty()).then(|| ActuatorRow {
                rotor_speed: arr(&traj.rotor_speed, k),
                tilt: arr(&traj.tilt, k),
                rotor_speed_cmd: arr(&traj.rotor_speed_cmd, k),
                tilt_cmd: arr(&traj.tilt_cmd, k),
                undelivered: arr(&traj.undelivered, k),
                status: traj.allocation_status[k],
            }),
        }
    }

    /// A sample straight from the loop, laid out as [`Trajectory`] records it.
    pub fn from_sample(s: &Sample) -> Self {
        let r = &s.reference;
        let v3 = |v: &qtra_core::Vec3| [v[0], v[1], v[2]];
        let mut state = [0.0; 6];
        state.copy_from_slice(s.x.as_slice());
        let mut measured = [0.0; 6];
        measured.copy_from_slice(s.y.as_slice());
        Row {
            k: s.k,
            t: s.t,
            state,
            measured,
            reference: [r.r[0], r.rd[0], r.r[1], r.rd[1], r.r[2], r.rd[2]],
            control: v3(&s.u),
            sliding: v3(&s.status.sliding),
            sliding_rate: v3(&s.status.sliding_rate),
            mu: v3(&s.status.mu),
            integrator: v3(&s.status.integrator),
            fault: s.status.fault,
            saturated: s.saturated,
            actuators: s.actuators.map(|a| ActuatorRow {
                rotor_speed: a.rotor_speed,
                tilt: a.tilt,
                rotor_speed_cmd: a.rotor_speed_cmd,
                tilt_cmd: a.tilt_cmd,
                undelivered: a.undelivered,
                status: a.status,
            }),
        }
    }

    /// A sample of state `state` with every other field zero (for tests).
    #[cfg(test)]
    pub(crate) fn with_state(k: usize, t: f64, state: [f64; 6]) -> Self {
        Row {
            k,
            t,
            state,
            measured: [0.0; 6],
            reference: [0.0; 6],
            control: [0.0; 3],
            sliding: [0.0; 3],
            sliding_rate: [0.0; 3],
            mu: [0.0; 3],
            integrator: [0.0; 3],
            fault: false,
            saturated: [false; 3],
            actuators: None,
        }
    }

    /// The `/attitude` message.
    pub fn attitude(&self) -> AttitudeMsg {
        AttitudeMsg {
            t: self.t,
            state: EulerState::from_slice(&self.state),
            measured: EulerState::from_slice(&self.measured),
            reference: EulerState::from_slice(&self.reference),
        }
    }

    /// The `/control` message.
    pub fn control(&self) -> ControlMsg {
        let [roll, pitch, yaw] = self.saturated;
        ControlMsg {
            t: self.t,
            u: Axes::from_slice(&self.control),
            sliding: Axes::from_slice(&self.sliding),
            sliding_rate: Axes::from_slice(&self.sliding_rate),
            mu: Axes::from_slice(&self.mu),
            integrator: Axes::from_slice(&self.integrator),
            fault: self.fault,
            saturated: Flags { roll, pitch, yaw },
        }
    }

    /// The `/actuators` message, on plants with actuators.
    pub fn actuators(&self) -> Option<ActuatorsMsg> {
        self.actuators.map(|a| ActuatorsMsg {
            t: self.t,
            rotor_speed: Rotors::from_slice(&a.rotor_speed),
            tilt: Rotors::from_slice(&a.tilt),
            rotor_speed_cmd: Rotors::from_slice(&a.rotor_speed_cmd),
            tilt_cmd: Rotors::from_slice(&a.tilt_cmd),
            undelivered: WrenchObj::from_slice(&a.undelivered),
            status: Status(a.status),
        })
    }

    /// The `/tf` message at log time `ns`, or `None` for a non-finite attitude.
    pub fn frame_transform(&self, ns: u64) -> Option<FrameTransform<'static>> {
        let (roll, pitch, yaw) = (self.state[0], self.state[2], self.state[4]);
        if !(roll.is_finite() && pitch.is_finite() && yaw.is_finite()) {
            return None;
        }
        Some(FrameTransform {
            timestamp: Time::from_ns(ns),
            parent_frame_id: WORLD_FRAME.into(),
            child_frame_id: BODY_FRAME.into(),
            translation: Vector3 { x: 0.0, y: 0.0, z: 0.0 },
            rotation: crate::quat::from_euler_zyx(roll, pitch, yaw).into(),
        })
    }
}

/// Checks that every array of `traj` has N rows of its width.
pub fn check_lengths(traj: &Trajectory) -> Result<(), qtra_core::Error> {
    let n = traj.t.len();
    let cols: [(&'static str, usize, usize); 10] = [
        ("trajectory.state", traj.state.len(), 6),
        ("trajectory.measured", traj.measured.len(), 6),
        ("trajectory.reference", traj.reference.len(), 6),
        ("trajectory.control", traj.control.len(), 3),
        ("trajectory.sliding", traj.sliding.len(), 3),
        ("trajectory.sliding_rate", traj.sliding_rate.len(), 3),
        ("trajectory.mu", traj.mu.len(), 3),
        ("trajectory.integrator", traj.integrator.len(), 3),
        ("trajectory.fault", traj.fault.len(), 1),
        ("trajectory.saturated", traj.saturated.len(), 3),
    ];
    for (arg, len, width) in cols {
        if len != width * n {
            return Err(qtra_core::Error::Shape { arg, expected: width * n, got: len });
        }
    }
    // The actuator columns: all empty (no actuators) or all N rows.
    let acts: [(&'static str, usize, usize); 6] = [
        ("trajectory.rotor_speed", traj.rotor_speed.len(), ROTORS),
        ("trajectory.tilt", traj.tilt.len(), ROTORS),
        ("trajectory.rotor_speed_cmd", traj.rotor_speed_cmd.len(), ROTORS),
        ("trajectory.tilt_cmd", traj.tilt_cmd.len(), ROTORS),
        ("trajectory.undelivered", traj.undelivered.len(), 4),
        ("trajectory.allocation_status", traj.allocation_status.len(), 1),
    ];
    let with_actuators = !traj.allocation_status.is_empty();
    for (arg, len, width) in acts {
        let expected = if with_actuators { width * n } else { 0 };
        if len != expected {
            return Err(qtra_core::Error::Shape { arg, expected, got: len });
        }
    }
    for (k, t) in traj.t.iter().enumerate() {
        if !(t.is_finite() && *t >= 0.0 && *t < 4.0e9) {
            return Err(qtra_core::Error::invalid_at("trajectory.t", k, "finite, >= 0 and < 4e9 s", *t));
        }
    }
    Ok(())
}

/// The log time of t seconds, ns (t checked finite, ≥ 0 and < 4e9 s).
pub fn log_time_ns(t: f64) -> u64 {
    (t * 1e9).round() as u64
}

fn number_schema(description: &str) -> Value {
    json!({ "type": "number", "description": description })
}

fn axes_schema(title: &str, unit: &str) -> Value {
    json!({
        "type": "object",
        "description": format!("{title} per channel, {unit}; a channel is absent when its value is NaN"),
        "properties": {
            "roll": number_schema("roll channel"),
            "pitch": number_schema("pitch channel"),
            "yaw": number_schema("yaw channel"),
        },
        "additionalProperties": false,
    })
}

fn state_schema(title: &str) -> Value {
    json!({
        "type": "object",
        "description": format!("{title} [φ, φ̇, θ, θ̇, ψ, ψ̇] of eq (12); angles rad, rates rad/s"),
        "properties": {
            "roll": number_schema("φ, rad"),
            "roll_rate": number_schema("φ̇, rad/s"),
            "pitch": number_schema("θ, rad"),
            "pitch_rate": number_schema("θ̇, rad/s"),
            "yaw": number_schema("ψ, rad"),
            "yaw_rate": number_schema("ψ̇, rad/s"),
        },
        "additionalProperties": false,
    })
}

fn flags_schema() -> Value {
    json!({
        "type": "object",
        "properties": {
            "roll": { "type": "boolean" },
            "pitch": { "type": "boolean" },
            "yaw": { "type": "boolean" },
        },
        "required": ["roll", "pitch", "yaw"],
        "additionalProperties": false,
    })
}

/// JSON Schema of `qtra.Attitude`.
pub fn attitude_schema() -> Value {
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "qtra.Attitude",
        "description": "True state, measurement and reference of one closed-loop sample (MODEL.md §4 step 4)",
        "type": "object",
        "properties": {
            "t": { "type": "number", "description": "t_k = k·h, s" },
            "state": state_schema("True state x_k"),
            "measured": state_schema("Measurement y_k"),
            "reference": state_schema("Reference [r_k, ṙ_k]"),
        },
        "required": ["t", "state", "measured", "reference"],
        "additionalProperties": false,
    })
}

/// JSON Schema of `qtra.Control`.
pub fn control_schema() -> Value {
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "qtra.Control",
        "description": "Controller output and status of one closed-loop sample",
        "type": "object",
        "properties": {
            "t": { "type": "number", "description": "t_k, s" },
            "u": axes_schema("Applied (clamped) torque u_k", "N·m"),
            "sliding": axes_schema("Sliding variable s, eq (17)", "rad/s"),
            "sliding_rate": axes_schema("Estimate of ṡ", "rad/s²"),
            "mu": axes_schema("Adaptive switching factor μ_N, eq (22)", "1"),
            "integrator": axes_schema("Integrator state", "controller units"),
            "fault": { "type": "boolean", "description": "the controller held its output on a non-finite value" },
            "saturated": flags_schema(),
        },
        "required": ["t", "u", "sliding", "sliding_rate", "mu", "integrator", "fault", "saturated"],
        "additionalProperties": false,
    })
}

fn per_rotor_schema(title: &str, unit: &str) -> Value {
    json!({
        "type": "object",
        "description": format!("{title} per rotor, {unit}"),
        "properties": {
            "rotor0": number_schema("rotor 0"),
            "rotor1": number_schema("rotor 1"),
            "rotor2": number_schema("rotor 2"),
            "rotor3": number_schema("rotor 3"),
        },
        "additionalProperties": false,
    })
}

/// JSON Schema of `qtra.Actuators`.
pub fn actuators_schema() -> Value {
    let statuses: Vec<&str> = ALLOC_STATUSES.iter().map(|s| s.name()).collect();
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "qtra.Actuators",
        "description": "Rotors, tilts and control allocation of one step on the rigid-body plant (MODEL.md §3)",
        "type": "object",
        "properties": {
            "t": { "type": "number", "description": "t_k, s" },
            "rotor_speed": per_rotor_schema("Rotor speed ω_i at the step's start", "rad/s"),
            "tilt": per_rotor_schema("Tilt γ_i at the step's start", "rad"),
            "rotor_speed_cmd": per_rotor_schema("Commanded rotor speed", "rad/s"),
            "tilt_cmd": per_rotor_schema("Commanded tilt", "rad"),
            "undelivered": {
                "type": "object",
                "description": "Wrench the allocation could not deliver (wanted − achieved)",
                "properties": {
                    "fz": number_schema("F_z, N"),
                    "mx": number_schema("M_x, N·m"),
                    "my": number_schema("M_y, N·m"),
                    "mz": number_schema("M_z, N·m"),
                },
                "additionalProperties": false,
            },
            "status": { "type": "string", "enum": statuses, "description": "How the allocation ended" },
        },
        "required": ["t", "rotor_speed", "tilt", "rotor_speed_cmd", "tilt_cmd", "undelivered", "status"],
        "additionalProperties": false,
    })
}

/// JSON Schema of `foxglove.FrameTransform`: Foxglove's field names and
/// types (timestamp {sec, nsec}, parent_frame_id, child_frame_id,
/// translation {x, y, z}, rotation {x, y, z, w}).
pub fn frame_transform_schema() -> Value {
    let num = |d: &str| json!({ "type": "number", "description": d });
    json!({
        "title": "foxglove.FrameTransform",
        "description": "Pose of a child frame in its parent frame",
        "type": "object",
        "properties": {
            "timestamp": {
                "type": "object",
                "title": "time",
                "description": "Time of the transform",
                "properties": {
                    "sec": { "type": "integer", "minimum": 0 },
                    "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 },
                },
            },
            "parent_frame_id": { "type": "string", "description": "Parent frame" },
            "child_frame_id": { "type": "string", "description": "Child frame" },
            "translation": {
                "title": "foxglove.Vector3",
                "description": "Origin of the child frame in the parent frame",
                "type": "object",
                "properties": { "x": num("x"), "y": num("y"), "z": num("z") },
                "required": ["x", "y", "z"],
            },
            "rotation": {
                "title": "foxglove.Quaternion",
                "description": "Orientation of the child frame in the parent frame",
                "type": "object",
                "properties": { "x": num("x"), "y": num("y"), "z": num("z"), "w": num("w") },
                "required": ["x", "y", "z", "w"],
            },
        },
        "required": ["timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"],
    })
}

/// JSON Schema of `qtra.Metrics`.
pub fn metrics_schema() -> Value {
    let mut props = serde_json::Map::new();
    for name in NAMES {
        props.insert(name.to_string(), axes_schema(name, "see MODEL.md §7"));
    }
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "qtra.Metrics",
        "description": "MODEL.md §7 metrics of the run, per channel; an undefined (NaN) value is absent",
        "type": "object",
        "properties": Value::Object(props),
        "required": NAMES,
        "additionalProperties": false,
    })
}

/// Every topic with its schema name and JSON Schema.
pub fn schemas() -> Vec<(&'static str, &'static str, Value)> {
    vec![
        (TOPIC_ATTITUDE, "qtra.Attitude", attitude_schema()),
        (TOPIC_CONTROL, "qtra.Control", control_schema()),
        (TOPIC_TF, "foxglove.FrameTransform", frame_transform_schema()),
        (TOPIC_METRICS, "qtra.Metrics", metrics_schema()),
        (TOPIC_ACTUATORS, "qtra.Actuators", actuators_schema()),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_is_left_out_and_reads_back_as_nan() {
        let a = Axes { roll: 1.5, pitch: f64::NAN, yaw: f64::INFINITY };
        let s = serde_json::to_string(&a).unwrap();
        assert_eq!(s, r#"{"roll":1.5}"#);
        let b: Axes = serde_json::from_str(&s).unwrap();
        assert_eq!(b.roll, 1.5);
        assert!(b.pitch.is_nan() && b.yaw.is_nan());
        let c: Axes = serde_json::from_str(r#"{"roll":null,"pitch":2,"yaw":-0.0}"#).unwrap();
        assert!(c.roll.is_nan());
        assert_eq!(c.pitch, 2.0);
        assert!(c.yaw == 0.0 && c.yaw.is_sign_negative());
    }

    #[test]
    fn frame_transform_has_foxglove_field_names() {
        let row = Row::with_state(0, 1.25, [0.1, 0.0, 0.2, 0.0, 0.3, 0.0]);
        let v = serde_json::to_value(row.frame_transform(1_250_000_000).unwrap()).unwrap();
        assert_eq!(v["timestamp"], json!({"sec": 1, "nsec": 250_000_000}));
        assert_eq!(v["parent_frame_id"], "world");
        assert_eq!(v["child_frame_id"], "body");
        assert_eq!(v["translation"], json!({"x": 0.0, "y": 0.0, "z": 0.0}));
        let keys: Vec<&String> = v["rotation"].as_object().unwrap().keys().collect();
        assert_eq!(keys.len(), 4);
        for k in ["x", "y", "z", "w"] {
            assert!(v["rotation"][k].is_f64(), "{k}");
        }
        let mut bad = row;
        bad.state[2] = f64::NAN;
        assert!(bad.frame_transform(0).is_none());
    }

    #[test]
    fn log_time_rounds_to_the_nanosecond() {
        assert_eq!(log_time_ns(0.0), 0);
        assert_eq!(log_time_ns(3.0 * 1e-3), 3_000_000);
        assert_eq!(Time::from_ns(12_000_000_007).to_ns(), 12_000_000_007);
    }
}
