//! The binary encoding of a qtra log: ROS 2 messages (`ros2msg` schemas),
//! CDR-encoded — what Foxglove reads natively for ROS 2 bags, and what the
//! Python `mcap-ros2-support` decoder reads without ROS installed.
//!
//! The messages are the ones of [`crate::messages`], field for field and in
//! the same nesting, so a Foxglove plot path such as `/attitude.state.roll`
//! names the same value in both encodings. Differences from JSON:
//!
//! - NaN and ±∞ are stored as they are (CDR `float64` is IEEE 754), so every
//!   field is always present and an infinity reads back as an infinity;
//! - `/tf` is `foxglove_msgs/msg/FrameTransform`, the ROS 2 twin of
//!   `foxglove.FrameTransform` (its timestamp is `builtin_interfaces/Time`
//!   `{sec, nanosec}`), which Foxglove's 3D panel takes as a transform;
//! - `/metrics` has one `Axes` field per metric name instead of a map.
//!
//! Why it exists: a 1 kHz sample is 42 doubles (nominal plant). As JSON
//! text (shortest round-trip digits) that is ≈ 1.3 kB, whose formatting
//! alone costs ~6× the simulation that produced it; as CDR it is 384 bytes
//! copied little-endian (`BENCHMARKS.md` §7).
//!
//! Layout (OMG CDR, plain, little-endian, as ROS 2's Fast-DDS writes it): a
//! 4-byte encapsulation header `00 01 00 00`, then the fields in order, each
//! aligned to its own size relative to the end of the header; a `string` is
//! a `uint32` length counting a terminating NUL, the bytes, and the NUL.

use qtra_core::allocation::AllocStatus;
use qtra_core::metrics::{Metrics, COUNT, NAMES};

use crate::messages::{
    ActuatorsMsg, AttitudeMsg, Axes, ControlMsg, EulerState, Flags, FrameTransform, MetricsMsg, Quaternion, Rotors,
    Status, Time, Vector3, WrenchObj, ALLOC_STATUSES,
};

/// Schema encoding of the binary log (MCAP well-known name).
pub const SCHEMA_ENCODING: &str = "ros2msg";
/// Message encoding of the binary log (MCAP well-known name).
pub const MESSAGE_ENCODING: &str = "cdr";

/// Encapsulation header: representation id CDR_LE (0x0001), options 0.
const CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Writes one CDR message into a buffer.
pub(crate) struct Writer<'a> {
    buf: &'a mut Vec<u8>,
    /// Index of the first byte after the encapsulation header: alignment is
    /// counted from here.
    origin: usize,
}

impl<'a> Writer<'a> {
    /// Appends the encapsulation header to `buf` and starts a message.
    pub(crate) fn new(buf: &'a mut Vec<u8>) -> Self {
        buf.extend_from_slice(&CDR_LE);
        let origin = buf.len();
        Writer { buf, origin }
    }

    fn align(&mut self, n: usize) {
        let pad = (n - (self.buf.len() - self.origin) % n) % n;
        self.buf.extend_from_slice(&[0u8; 8][..pad]);
    }

    fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    fn f64s(&mut self, vs: &[f64]) {
        self.align(8);
        for v in vs {
            self.buf.extend_from_slice(&v.to_le_bytes());
        }
    }

    fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    fn bool(&mut self, v: bool) {
        self.buf.push(u8::from(v));
    }

    fn string(&mut self, s: &str) {
        // Our strings are a handful of ASCII bytes; a length past u32 cannot occur.
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }
}

/// Reads one CDR message; every read is bounds-checked (a damaged message is
/// an error, never a panic).
pub(crate) struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
}

type Result<T> = std::result::Result<T, String>;

impl<'a> Reader<'a> {
    pub(crate) fn new(data: &'a [u8]) -> Result<Self> {
        match data.get(..4) {
            Some(h) if h[..2] == CDR_LE[..2] => Ok(Reader { data: &data[4..], pos: 0 }),
            Some(h) => Err(format!("encapsulation {:02x}{:02x} is not little-endian plain CDR (0001)", h[0], h[1])),
            None => Err(format!("{} bytes: shorter than the CDR header", data.len())),
        }
    }

    fn take(&mut self, align: usize, n: usize) -> Result<&'a [u8]> {
        let start = self.pos.div_ceil(align) * align;
        let bytes = start
            .checked_add(n)
            .and_then(|end| self.data.get(start..end))
            .ok_or_else(|| format!("ends at byte {} of a field needing {}", self.data.len(), start + n))?;
        self.pos = start + n;
        Ok(bytes)
    }

    fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_le_bytes(self.take(8, 8)?.try_into().expect("8 bytes")))
    }

    fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(self.take(4, 4)?.try_into().expect("4 bytes")))
    }

    fn bool(&mut self) -> Result<bool> {
        match self.take(1, 1)?[0] {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(format!("bool byte {b}")),
        }
    }

    fn string(&mut self) -> Result<&'a str> {
        let n = self.u32()? as usize;
        let bytes = self.take(1, n)?;
        match bytes.split_last() {
            Some((0, s)) => std::str::from_utf8(s).map_err(|e| format!("string: {e}")),
            _ => Err("string without its terminating NUL".into()),
        }
    }

    fn array<const N: usize>(&mut self) -> Result<[f64; N]> {
        let mut a = [0.0; N];
        for v in &mut a {
            *v = self.f64()?;
        }
        Ok(a)
    }

    fn done(&self) -> Result<()> {
        // Fast-DDS pads a message to 4 bytes; anything beyond is not ours.
        if self.data.len() - self.pos < 4 {
            Ok(())
        } else {
            Err(format!("{} bytes left after the last field", self.data.len() - self.pos))
        }
    }
}

/// A message with a CDR form.
pub trait Cdr: Sized {
    /// Appends the message (header included) to `buf`.
    fn encode(&self, buf: &mut Vec<u8>);
    /// Decodes one whole message.
    fn decode(data: &[u8]) -> Result<Self>;
}

impl Cdr for AttitudeMsg {
    fn encode(&self, buf: &mut Vec<u8>) {
        let mut w = Writer::new(buf);
        w.f64(self.t);
        w.f64s(&self.state.to_array());
        w.f64s(&self.measured.to_array());
        w.f64s(&self.reference.to_array());
    }

    fn decode(data: &[u8]) -> Result<Self> {
        let mut r = Reader::new(data)?;
        let m = AttitudeMsg {
            t: r.f64()?,
            state: EulerState::from_slice(&r.array::<6>()?),
            measured: EulerState::from_slice(&r.array::<6>()?),
            reference: EulerState::from_slice(&r.array::<6>()?),
        };
        r.done()?;
        Ok(m)
    }
}

impl Cdr for ControlMsg {
    fn encode(&self, buf: &mut Vec<u8>) {
        let mut w = Writer::new(buf);
        w.f64(self.t);
        for a in [&self.u, &self.sliding, &self.sliding_rate, &self.mu, &self.integrator] {
            w.f64s(&a.to_array());
        }
        w.bool(self.fault);
        w.bool(self.saturated.roll);
        w.bool(self.saturated.pitch);
        w.bool(self.saturated.yaw);
    }

    fn decode(data: &[u8]) -> Result<Self> {
        let mut r = Reader::new(data)?;
        let t = r.f64()?;
        let mut axes = [Axes::from_slice(&[0.0; 3]); 5];
        for a in &mut axes {
            *a = Axes::from_slice(&r.array::<3>()?);
        }
        let [u, sliding, sliding_rate, mu, integrator] = axes;
        let fault = r.bool()?;
        let saturated = Flags { roll: r.bool()?, pitch: r.bool()?, yaw: r.bool()? };
        r.done()?;
        Ok(ControlMsg { t, u, sliding, sliding_rate, mu, integrator, fault, saturated })
    }
}

impl Cdr for ActuatorsMsg {
    fn encode(&self, buf: &mut Vec<u8>) {
        let mut w = Writer::new(buf);
        w.f64(self.t);
        for a in [&self.rotor_speed, &self.tilt, &self.rotor_speed_cmd, &self.tilt_cmd] {
            w.f64s(&a.to_array());
        }
        w.f64s(&self.undelivered.to_array());
        w.string(self.status.0.name());
    }

    fn decode(data: &[u8]) -> Result<Self> {
        let mut r = Reader::new(data)?;
        let t = r.f64()?;
        let mut rotors = [Rotors::from_slice(&[0.0; 4]); 4];
        for a in &mut rotors {
            *a = Rotors::from_slice(&r.array::<4>()?);
        }
        let [rotor_speed, tilt, rotor_speed_cmd, tilt_cmd] = rotors;
        let undelivered = WrenchObj::from_slice(&r.array::<4>()?);
        let name = r.string()?;
        let status: AllocStatus = ALLOC_STATUSES
            .into_iter()
            .find(|s| s.name() == name)
            .ok_or_else(|| format!("unknown allocation status {name:?}"))?;
        r.done()?;
        Ok(ActuatorsMsg { t, rotor_speed, tilt, rotor_speed_cmd, tilt_cmd, undelivered, status: Status(status) })
    }
}

impl Cdr for FrameTransform<'static> {
    fn encode(&self, buf: &mut Vec<u8>) {
        let mut w = Writer::new(buf);
        w.u32(self.timestamp.sec);
        w.u32(self.timestamp.nsec);
        w.string(&self.parent_frame_id);
        w.string(&self.child_frame_id);
        let (t, q) = (&self.translation, &self.rotation);
        w.f64s(&[t.x, t.y, t.z, q.x, q.y, q.z, q.w]);
    }

    fn decode(data: &[u8]) -> Result<Self> {
        let mut r = Reader::new(data)?;
        let timestamp = Time { sec: r.u32()?, nsec: r.u32()? };
        let parent = r.string()?.to_string();
        let child = r.string()?.to_string();
        let [x, y, z] = r.array::<3>()?;
        let [qx, qy, qz, qw] = r.array::<4>()?;
        r.done()?;
        Ok(FrameTransform {
            timestamp,
            parent_frame_id: parent.into(),
            child_frame_id: child.into(),
            translation: Vector3 { x, y, z },
            rotation: Quaternion { x: qx, y: qy, z: qz, w: qw },
        })
    }
}

impl Cdr for MetricsMsg {
    fn encode(&self, buf: &mut Vec<u8>) {
        let mut w = Writer::new(buf);
        for v in &self.0.values {
            w.f64s(v);
        }
    }

    fn decode(data: &[u8]) -> Result<Self> {
        let mut r = Reader::new(data)?;
        let mut values = [[0.0; 3]; COUNT];
        for v in &mut values {
            *v = r.array::<3>()?;
        }
        r.done()?;
        Ok(MetricsMsg(Metrics { values }))
    }
}

/// Separator between the definitions of a concatenated ROS 2 schema.
const SEPARATOR: &str = "================================================================================\n";

fn fields<'a>(ty: &str, names: impl IntoIterator<Item = &'a str>) -> String {
    names.into_iter().map(|n| format!("{ty} {n}\n")).collect()
}

fn dependency(name: &str, body: &str) -> String {
    format!("{SEPARATOR}MSG: {name}\n{body}")
}

fn axes() -> String {
    dependency("qtra_msgs/Axes", &fields("float64", Axes::FIELDS.iter().copied()))
}

/// `ros2msg` schema of `/attitude`.
pub fn attitude_schema() -> String {
    let mut s =
        String::from("# True state x_k, measurement y_k, reference [r_k, ṙ_k]; rad, rad/s (MODEL.md §4 step 4)\n");
    s += "float64 t\n";
    s += &fields("qtra_msgs/EulerState", ["state", "measured", "reference"]);
    s + &dependency("qtra_msgs/EulerState", &fields("float64", EulerState::FIELDS.iter().copied()))
}

/// `ros2msg` schema of `/control`.
pub fn control_schema() -> String {
    let mut s = String::from("# Controller output u_k (N·m), sliding variable (eq 17), ṡ, μ_N (eq 22), integrator\n");
    s += "float64 t\n";
    s += &fields("qtra_msgs/Axes", ["u", "sliding", "sliding_rate", "mu", "integrator"]);
    s += "bool fault\nqtra_msgs/Flags saturated\n";
    s += &axes();
    s + &dependency("qtra_msgs/Flags", &fields("bool", ["roll", "pitch", "yaw"]))
}

/// `ros2msg` schema of `/actuators`.
pub fn actuators_schema() -> String {
    let mut s = String::from("# Rotor speeds (rad/s), tilts (rad), undelivered wrench (N, N·m), allocation status\n");
    s += "float64 t\n";
    s += &fields("qtra_msgs/Rotors", ["rotor_speed", "tilt", "rotor_speed_cmd", "tilt_cmd"]);
    s += "qtra_msgs/Wrench undelivered\n";
    s += "# solved, saturated or fallback\nstring status\n";
    s += &dependency("qtra_msgs/Rotors", &fields("float64", Rotors::FIELDS.iter().copied()));
    s + &dependency("qtra_msgs/Wrench", &fields("float64", WrenchObj::FIELDS.iter().copied()))
}

/// `ros2msg` schema of `/tf`: Foxglove's `foxglove_msgs/msg/FrameTransform`.
pub fn frame_transform_schema() -> String {
    let mut s = String::from("builtin_interfaces/Time timestamp\nstring parent_frame_id\nstring child_frame_id\n");
    s += "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n";
    s += &dependency("builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n");
    s += &dependency("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n");
    s + &dependency("geometry_msgs/Quaternion", "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n")
}

/// `ros2msg` schema of `/metrics`.
pub fn metrics_schema() -> String {
    let mut s = String::from("# MODEL.md §7 metrics per channel (NaN where undefined)\n");
    s += &fields("qtra_msgs/Axes", NAMES);
    s + &axes()
}

/// Every topic with its ROS 2 schema name and definition (the order of
/// [`crate::messages::schemas`]).
pub fn schemas() -> Vec<(&'static str, &'static str, String)> {
    use crate::messages::{TOPIC_ACTUATORS, TOPIC_ATTITUDE, TOPIC_CONTROL, TOPIC_METRICS, TOPIC_TF};
    vec![
        (TOPIC_ATTITUDE, "qtra_msgs/msg/Attitude", attitude_schema()),
        (TOPIC_CONTROL, "qtra_msgs/msg/Control", control_schema()),
        (TOPIC_TF, "foxglove_msgs/msg/FrameTransform", frame_transform_schema()),
        (TOPIC_METRICS, "qtra_msgs/msg/Metrics", metrics_schema()),
        (TOPIC_ACTUATORS, "qtra_msgs/msg/Actuators", actuators_schema()),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_transform_layout_is_aligned_cdr() {
        let tf = FrameTransform {
            timestamp: Time { sec: 1, nsec: 250_000_000 },
            parent_frame_id: "world".into(),
            child_frame_id: "body".into(),
            translation: Vector3 { x: 0.0, y: 0.0, z: 0.0 },
            rotation: Quaternion { x: 0.1, y: 0.2, z: 0.3, w: 0.9 },
        };
        let mut buf = Vec::new();
        tf.encode(&mut buf);
        // header 4 | sec 4 | nanosec 4 | len 4 "world\0" 6 | pad 2 | len 4 "body\0" 5 | pad 3 | 7 × 8
        assert_eq!(buf.len(), 4 + 88);
        assert_eq!(&buf[..4], &CDR_LE);
        assert_eq!(&buf[12..16], &6u32.to_le_bytes());
        assert_eq!(&buf[16..22], b"world\0");
        assert_eq!(&buf[24..28], &5u32.to_le_bytes());
        assert_eq!(&buf[28..33], b"body\0");
        assert_eq!(&buf[4 + 80..], &0.9f64.to_le_bytes());
        let back = FrameTransform::decode(&buf).unwrap();
        assert_eq!(back.rotation, tf.rotation);
        assert_eq!(back.timestamp, tf.timestamp);
        assert_eq!(back.child_frame_id, "body");
    }

    #[test]
    fn damaged_messages_are_errors_not_panics() {
        let m = AttitudeMsg {
            t: 0.5,
            state: EulerState::from_slice(&[1.0, f64::NAN, f64::INFINITY, -0.0, 5.0, 6.0]),
            measured: EulerState::from_slice(&[0.0; 6]),
            reference: EulerState::from_slice(&[0.0; 6]),
        };
        let mut buf = Vec::new();
        m.encode(&mut buf);
        let back = AttitudeMsg::decode(&buf).unwrap();
        assert!(back.state.roll_rate.is_nan() && back.state.pitch == f64::INFINITY);
        assert!(back.state.pitch_rate.is_sign_negative());
        for cut in 0..buf.len() {
            assert!(AttitudeMsg::decode(&buf[..cut]).is_err(), "cut at {cut}");
        }
        let mut long = buf.clone();
        long.extend_from_slice(&[0; 8]);
        assert!(AttitudeMsg::decode(&long).is_err());
        let mut big_endian = buf;
        big_endian[1] = 0x00;
        assert!(AttitudeMsg::decode(&big_endian).unwrap_err().contains("little-endian"));
    }

    proptest::proptest! {
        /// A damaged message decodes to an error or to some message, never a panic.
        #[test]
        fn arbitrary_bytes_never_panic(mut data in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..400)) {
            if data.len() >= 2 && data[0] % 2 == 0 {
                data[..2].copy_from_slice(&CDR_LE[..2]);
            }
            let _ = AttitudeMsg::decode(&data);
            let _ = ControlMsg::decode(&data);
            let _ = ActuatorsMsg::decode(&data);
            let _ = FrameTransform::decode(&data);
            let _ = MetricsMsg::decode(&data);
        }
    }

    #[test]
    fn schemas_name_every_field_of_the_json_messages() {
        let control = control_schema();
        for f in ["u", "sliding", "sliding_rate", "mu", "integrator", "fault", "saturated"] {
            assert!(control.lines().any(|l| l.ends_with(&format!(" {f}"))), "{f}");
        }
        let metrics = metrics_schema();
        assert_eq!(metrics.lines().filter(|l| l.starts_with("qtra_msgs/Axes ")).count(), COUNT);
    }
}
