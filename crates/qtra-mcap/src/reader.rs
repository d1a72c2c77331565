//! Reading a qtra MCAP log back into a [`Trajectory`] and its [`RunInfo`].
//!
//! The reader walks the file from the start (no index needed), decompressing
//! each chunk in turn, so it reads complete logs and logs cut short alike:
//! [`read_run`] insists on a complete file (end magic, summary) and says
//! [`LogError::Truncated`] otherwise; [`recover_run`] returns every sample of
//! the intact chunks before the break, which is what a crash leaves behind.
//! Missing numbers (and `null`) read as NaN (see [`crate::messages`]).

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use mcap::read::{ChunkFlattener, Options};
use mcap::records::Record;
use qtra_core::runner::Trajectory;

use serde::de::DeserializeOwned;

use crate::cdr::Cdr;
use crate::error::LogError;
use crate::info::{RunInfo, METADATA_NAME};
use crate::messages::{
    ActuatorsMsg, AttitudeMsg, ControlMsg, MetricsMsg, TOPIC_ACTUATORS, TOPIC_ATTITUDE, TOPIC_CONTROL, TOPIC_METRICS,
};
use crate::writer::Encoding;

/// A log read as far as it goes.
#[derive(Debug, Clone)]
pub struct Recovered {
    /// Every whole sample read.
    pub trajectory: Trajectory,
    /// The run's parameters (from the `qtra.run` metadata at the head of the file).
    pub info: RunInfo,
    /// The file ended properly (data end, summary, footer and end magic).
    pub complete: bool,
    /// Where and why reading stopped early, if it did.
    pub error: Option<String>,
}

/// Reads a complete qtra log.
pub fn read_run(path: impl AsRef<Path>) -> Result<(Trajectory, RunInfo), LogError> {
    let bytes = read_file(path.as_ref())?;
    read_run_bytes(&bytes)
}

/// [`read_run`] on bytes in memory.
pub fn read_run_bytes(bytes: &[u8]) -> Result<(Trajectory, RunInfo), LogError> {
    let r = read(bytes, false)?;
    match (r.complete, r.error) {
        (true, None) => Ok((r.trajectory, r.info)),
        (_, reason) => Err(LogError::Truncated {
            samples: r.trajectory.len(),
            reason: reason.unwrap_or_else(|| "the file ends before its footer".into()),
        }),
    }
}

/// Reads a log that may have been cut short: every sample up to the first
/// damaged or missing byte.
pub fn recover_run(path: impl AsRef<Path>) -> Result<Recovered, LogError> {
    let bytes = read_file(path.as_ref())?;
    recover_run_bytes(&bytes)
}

/// [`recover_run`] on bytes in memory.
pub fn recover_run_bytes(bytes: &[u8]) -> Result<Recovered, LogError> {
    read(bytes, true)
}

/// The largest chunk a reader will inflate (the writer closes chunks at
/// 256 KiB; anything claiming more than this is damaged, not big).
const MAX_CHUNK_BYTES: u64 = 256 << 20;

/// The offset of the first chunk record that is damaged (its payload does
/// not inflate to its stated size or CRC), with the reason. Top-level
/// records are walked by their lengths; a record running past the end is
/// left to the crate, which reports truncation.
fn first_damaged_chunk(bytes: &[u8]) -> Option<(usize, String)> {
    let u64_at = |b: &[u8], i: usize| b.get(i..i + 8).map(|s| u64::from_le_bytes(s.try_into().expect("8 bytes")));
    let u32_at = |b: &[u8], i: usize| b.get(i..i + 4).map(|s| u32::from_le_bytes(s.try_into().expect("4 bytes")));
    let mut pos = mcap::MAGIC.len();
    while pos + 9 <= bytes.len() {
        let (op, len) = (bytes[pos], u64_at(bytes, pos + 1)?);
        let body_start = pos + 9;
        let body_end = body_start.checked_add(usize::try_from(len).ok()?)?;
        let body = bytes.get(body_start..body_end)?;
        if op == 0x06 {
            if let Err(why) = check_chunk(body, &u64_at, &u32_at) {
                return Some((pos, format!("damaged chunk at byte {pos}: {why}")));
            }
        }
        pos = body_end;
    }
    None
}

type U64At = dyn Fn(&[u8], usize) -> Option<u64>;
type U32At = dyn Fn(&[u8], usize) -> Option<u32>;

/// A chunk body: start, end, uncompressed size, CRC, compression, records.
fn check_chunk(body: &[u8], u64_at: &U64At, u32_at: &U32At) -> Result<(), String> {
    let short = || "header shorter than its fields".to_string();
    let size = u64_at(body, 16).ok_or_else(short)?;
    let crc = u32_at(body, 24).ok_or_else(short)?;
    let name_len = u32_at(body, 28).ok_or_else(short)? as usize;
    let name = body.get(32..32 + name_len).ok_or_else(short)?;
    let at = 32 + name_len;
    let rec_len = u64_at(body, at).ok_or_else(short)?;
    let records = usize::try_from(rec_len).ok().and_then(|n| body.get(at + 8..at + 8 + n)).ok_or_else(short)?;
    if size > MAX_CHUNK_BYTES {
        return Err(format!("claims {size} uncompressed bytes"));
    }
    let inflated;
    let data: &[u8] = match name {
        b"" => records,
        b"zstd" => {
            inflated = zstd::bulk::decompress(records, size as usize).map_err(|e| format!("zstd: {e}"))?;
            &inflated
        }
        // Another compression: left to the crate.
        _ => return Ok(()),
    };
    if data.len() as u64 != size {
        return Err(format!("inflates to {} bytes, header says {size}", data.len()));
    }
    if crc != 0 && crc32fast::hash(data) != crc {
        return Err("CRC mismatch".into());
    }
    Ok(())
}

fn read_file(path: &Path) -> Result<Vec<u8>, LogError> {
    std::fs::read(path).map_err(|source| LogError::Open { path: path.to_path_buf(), source })
}

#[derive(Default)]
struct Columns {
    traj: Trajectory,
    attitude_seq: Vec<u32>,
    control_seq: Vec<u32>,
    actuators_seq: Vec<u32>,
}

fn read(bytes: &[u8], lenient: bool) -> Result<Recovered, LogError> {
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(LogError::NotMcap { len: bytes.len() });
    }
    // Every chunk is decompressed and CRC-checked here first: the mcap crate
    // trusts the record lengths inside a chunk, and a damaged zstd payload
    // that decompresses to garbage once made it allocate ~4e18 bytes and
    // abort the process. The records before the first damaged chunk are read.
    let (bytes, damage) = match first_damaged_chunk(bytes) {
        Some((at, why)) => (&bytes[..at], Some(why)),
        None => (bytes, None),
    };
    let lenient = lenient || damage.is_some();
    let options =
        if lenient { Options::ValidateChunkCrcs | Options::IgnoreEndMagic } else { Options::ValidateChunkCrcs.into() };
    let records = ChunkFlattener::new_with_options(bytes, options).map_err(LogError::Mcap)?;
    let mut topics: HashMap<u16, (String, Option<Encoding>)> = HashMap::new();
    let mut metadata: Option<BTreeMap<String, String>> = None;
    let mut cols = Columns::default();
    let (mut data_end, mut footer) = (false, false);
    let mut error = None;
    for record in records {
        let record = match record {
            Ok(r) => r,
            Err(e) => {
                error = Some(e.to_string());
                break;
            }
        };
        match record {
            Record::Metadata(m) if m.name == METADATA_NAME => metadata = Some(m.metadata),
            Record::Channel(c) => {
                let encoding = Encoding::from_name(&c.message_encoding).ok();
                topics.insert(c.id, (c.topic, encoding));
            }
            Record::Message { header, data } => {
                // Channels of encodings we do not write are someone else's additions.
                if let Some((topic, Some(encoding))) = topics.get(&header.channel_id) {
                    decode(&mut cols, topic, *encoding, header.sequence, &data)?;
                }
            }
            Record::DataEnd(_) => data_end = true,
            Record::Footer(_) => footer = true,
            _ => {}
        }
    }
    if damage.is_some() {
        error = damage;
    }
    // Complete means the whole file: a cut inside the summary section loses
    // no message but is not the file that was written.
    let complete = data_end && footer && bytes.ends_with(mcap::MAGIC) && error.is_none();
    let metadata = metadata.ok_or_else(|| match &error {
        Some(e) if cols.traj.is_empty() => {
            LogError::Truncated { samples: 0, reason: format!("no qtra.run metadata before the break: {e}") }
        }
        _ => LogError::format("metadata", "no qtra.run record: not a log written by qtra"),
    })?;
    let info = RunInfo::from_metadata(&metadata)?;
    let Columns { mut traj, attitude_seq, control_seq, actuators_seq } = cols;
    let has_actuators = !actuators_seq.is_empty();
    let mut n = attitude_seq.len().min(control_seq.len());
    if has_actuators {
        n = n.min(actuators_seq.len());
    }
    let others: [(&str, &[u32]); 2] = [(TOPIC_CONTROL, &control_seq), (TOPIC_ACTUATORS, &actuators_seq)];
    for (topic, seq) in others {
        if topic == TOPIC_ACTUATORS && !has_actuators {
            continue;
        }
        if attitude_seq[..n] != seq[..n] {
            return Err(LogError::format(topic, "sequence numbers differ from /attitude's"));
        }
        if complete && seq.len() != attitude_seq.len() {
            return Err(LogError::format(
                topic,
                format!("{} messages but /attitude has {}", seq.len(), attitude_seq.len()),
            ));
        }
    }
    if traj.len() != n || (has_actuators && actuators_seq.len() != n) || control_seq.len() != n {
        truncate(&mut traj, n, has_actuators);
    }
    Ok(Recovered { trajectory: traj, info, complete, error })
}

/// One message in either encoding.
fn parse<M: DeserializeOwned + Cdr>(encoding: Encoding, data: &[u8]) -> Result<M, String> {
    match encoding {
        Encoding::Json => serde_json::from_slice(data).map_err(|e| e.to_string()),
        Encoding::Cdr => M::decode(data),
    }
}

fn decode(cols: &mut Columns, topic: &str, encoding: Encoding, seq: u32, data: &[u8]) -> Result<(), LogError> {
    let bad = |e: String| LogError::format(topic, format!("message {seq} ({}): {e}", encoding.name()));
    let t = &mut cols.traj;
    match topic {
        TOPIC_ATTITUDE => {
            let m: AttitudeMsg = parse(encoding, data).map_err(bad)?;
            t.t.push(m.t);
            t.state.extend_from_slice(&m.state.to_array());
            t.measured.extend_from_slice(&m.measured.to_array());
            t.reference.extend_from_slice(&m.reference.to_array());
            cols.attitude_seq.push(seq);
        }
        TOPIC_CONTROL => {
            let m: ControlMsg = parse(encoding, data).map_err(bad)?;
            t.control.extend_from_slice(&m.u.to_array());
            t.sliding.extend_from_slice(&m.sliding.to_array());
            t.sliding_rate.extend_from_slice(&m.sliding_rate.to_array());
            t.mu.extend_from_slice(&m.mu.to_array());
            t.integrator.extend_from_slice(&m.integrator.to_array());
            t.fault.push(m.fault);
            t.saturated.extend_from_slice(&[m.saturated.roll, m.saturated.pitch, m.saturated.yaw]);
            cols.control_seq.push(seq);
        }
        TOPIC_ACTUATORS => {
            let m: ActuatorsMsg = parse(encoding, data).map_err(bad)?;
            t.rotor_speed.extend_from_slice(&m.rotor_speed.to_array());
            t.tilt.extend_from_slice(&m.tilt.to_array());
            t.rotor_speed_cmd.extend_from_slice(&m.rotor_speed_cmd.to_array());
            t.tilt_cmd.extend_from_slice(&m.tilt_cmd.to_array());
            t.undelivered.extend_from_slice(&m.undelivered.to_array());
            t.allocation_status.push(m.status.0);
            cols.actuators_seq.push(seq);
        }
        TOPIC_METRICS => {
            let m: MetricsMsg = parse(encoding, data).map_err(bad)?;
            t.metrics = Some(m.0);
        }
        // `/tf` is derived from the state; unknown topics are someone
        // else's additions.
        _ => {}
    }
    Ok(())
}

fn truncate(t: &mut Trajectory, n: usize, has_actuators: bool) {
    if has_actuators {
        t.rotor_speed.truncate(4 * n);
        t.tilt.truncate(4 * n);
        t.rotor_speed_cmd.truncate(4 * n);
        t.tilt_cmd.truncate(4 * n);
        t.undelivered.truncate(4 * n);
        t.allocation_status.truncate(n);
    }
    t.t.truncate(n);
    t.state.truncate(6 * n);
    t.measured.truncate(6 * n);
    t.reference.truncate(6 * n);
    t.control.truncate(3 * n);
    t.sliding.truncate(3 * n);
    t.sliding_rate.truncate(3 * n);
    t.mu.truncate(3 * n);
    t.integrator.truncate(3 * n);
    t.fault.truncate(n);
    t.saturated.truncate(3 * n);
}
