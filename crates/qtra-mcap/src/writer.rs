//! The MCAP writer: one qtra run → one MCAP file that Foxglove opens.
//!
//! Layout of the file, in order:
//!
//! 1. header (profile `""`, library `qtra-mcap`), then the `qtra.run`
//!    metadata record with the run's parameters ([`RunInfo`]);
//! 2. every schema and channel record, flushed at once so that even a log
//!    cut short names its topics;
//! 3. zstd-compressed chunks of messages, log time = simulation time in ns,
//!    each followed by its message indexes (`format.rs`);
//! 4. `/metrics` (one message), then the summary and footer written by
//!    [`LogWriter::finish`].
//!
//! **Crash safety.** Chunks are assembled in memory (the writer never
//! seeks, so any [`Write`] works, pipes included) and closed, written and flushed to
//! the OS as soon as they hold [`WriterOptions::chunk_bytes`] of messages or
//! span [`WriterOptions::chunk_span`] of log time, and only between two
//! samples. A process killed at any point therefore leaves a file whose every
//! complete chunk reads back (see [`crate::recover_run`]); it loses at most
//! the chunk being filled. [`LogWriter::finish`] must be called: its result
//! is the only place a late I/O error (the summary, the final flush) shows.
//! A `LogWriter` dropped without `finish` writes nothing more, so the file
//! is left exactly as a crash would leave it.

use std::fs::File;
use std::io::{self, Write};
use std::path::Path;

use qtra_core::metrics::Metrics;
use qtra_core::runner::Trajectory;
use serde::Serialize;

use crate::cdr::{self, Cdr};
use crate::error::LogError;
use crate::format::{self, op, Put};
use crate::info::{RunInfo, METADATA_NAME};
use crate::messages::{self, log_time_ns, MetricsMsg, Row};

/// How the writer chunks and compresses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WriterOptions {
    /// Close, write and flush a chunk once its uncompressed messages reach
    /// this many bytes (default 256 KiB, ≈ 0.2 s of a 1 kHz run in JSON,
    /// ≈ 0.5 s in CDR). The bound on what a crash can lose.
    pub chunk_bytes: u64,
    /// … or once it spans this much log (simulation) time, s (default 1 s):
    /// a slow run still reaches the disk at least once per simulated second.
    pub chunk_span: f64,
    /// How messages are encoded (default [`Encoding::Json`]).
    pub encoding: Encoding,
    /// zstd level of the chunks: 1 … 22 trade speed for size as usual, and
    /// zstd's fast levels below 1 (−1 … −7 here) go faster still; 0 is
    /// zstd's default (3). Default 1. Measured in `BENCHMARKS.md` §7.
    pub zstd_level: i32,
    /// [`write_run`] only: fsync the file after finishing it (default
    /// `false`). Every chunk reaches the OS as it closes, which is what
    /// survives a killed process; `sync` also survives a power cut, at the
    /// cost of waiting for the disk (≈ 150 ms per file measured here).
    pub sync: bool,
}

impl Default for WriterOptions {
    fn default() -> Self {
        WriterOptions { chunk_bytes: 256 * 1024, chunk_span: 1.0, encoding: Encoding::Json, zstd_level: 1, sync: false }
    }
}

/// The zstd levels [`WriterOptions::zstd_level`] accepts (zstd's own range
/// reaches −131072, where it barely compresses; below −7 is not useful here).
pub const ZSTD_LEVELS: std::ops::RangeInclusive<i32> = -7..=22;

impl WriterOptions {
    /// `chunk_bytes` ≥ 1, `chunk_span` finite and > 0, `zstd_level` in [`ZSTD_LEVELS`].
    pub fn validate(&self) -> Result<(), qtra_core::Error> {
        if self.chunk_bytes == 0 {
            return Err(qtra_core::Error::OutOfRange { arg: "chunk_bytes", rule: ">= 1", value: 0 });
        }
        qtra_core::error::positive("chunk_span", self.chunk_span)?;
        if !ZSTD_LEVELS.contains(&self.zstd_level) {
            return Err(qtra_core::Error::OutOfRange {
                arg: "zstd_level",
                rule: "in -7 ..= 22",
                value: i64::from(self.zstd_level),
            });
        }
        Ok(())
    }
}

/// How a log encodes its messages. Foxglove opens both; they hold the same
/// fields under the same names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Encoding {
    /// JSON text with JSON Schemas ([`crate::messages`]): readable by
    /// anything, `foxglove.FrameTransform` on `/tf`. NaN fields are left out.
    #[default]
    Json,
    /// ROS 2 messages (`ros2msg` schemas), CDR-encoded ([`crate::cdr`]):
    /// several times faster to write than JSON (`BENCHMARKS.md` §7),
    /// smaller files; NaN and ±∞
    /// kept as they are;
    /// `foxglove_msgs/msg/FrameTransform` on `/tf`.
    Cdr,
}

impl Encoding {
    /// Both encodings.
    pub const ALL: [Encoding; 2] = [Encoding::Json, Encoding::Cdr];

    /// `"json"` or `"cdr"`: the MCAP message encoding, and the API's name.
    pub const fn name(self) -> &'static str {
        match self {
            Encoding::Json => "json",
            Encoding::Cdr => cdr::MESSAGE_ENCODING,
        }
    }

    /// The MCAP schema encoding that goes with it.
    pub const fn schema_encoding(self) -> &'static str {
        match self {
            Encoding::Json => "jsonschema",
            Encoding::Cdr => cdr::SCHEMA_ENCODING,
        }
    }

    /// By [`name`](Self::name); anything else is an error naming `log_encoding`.
    pub fn from_name(name: &str) -> Result<Self, qtra_core::Error> {
        Encoding::ALL
            .into_iter()
            .find(|e| e.name() == name)
            .ok_or(qtra_core::Error::UnknownName { arg: "log_encoding", expected: "json, cdr" })
    }
}

/// What a finished log holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct WriteStats {
    /// Samples logged.
    pub samples: u64,
    /// Messages written, all topics.
    pub messages: u64,
    /// Chunks written.
    pub chunks: u64,
    /// Bytes of the file.
    pub bytes: u64,
    /// Samples the streaming sink could not hand over (always 0 for
    /// [`write_run`] and for a blocking [`crate::StreamSink`]).
    pub dropped: u64,
}

/// A [`Write`] that counts the bytes its inner writer accepted (what a
/// failed write leaves on disk).
struct Counted<W> {
    inner: W,
    bytes: u64,
}

impl<W: Write> Counted<W> {
    fn put(&mut self, buf: &[u8]) -> Result<(), LogError> {
        let mut rest = buf;
        while !rest.is_empty() {
            match self.inner.write(rest) {
                Ok(0) => return Err(self.error(io::ErrorKind::WriteZero.into())),
                Ok(n) => {
                    self.bytes += n as u64;
                    rest = &rest[n..];
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(self.error(e)),
            }
        }
        self.inner.flush().map_err(|e| self.error(e))
    }

    fn error(&self, source: io::Error) -> LogError {
        LogError::Write { bytes_written: self.bytes, source }
    }
}

/// Channel ids: fixed, one per topic (`/actuators` is added at its first
/// record).
const ATTITUDE: u16 = 1;
const CONTROL: u16 = 2;
const TF: u16 = 3;
const METRICS: u16 = 4;
const ACTUATORS: u16 = 5;
const CHANNELS: usize = 6;

/// MCAP compression name of every chunk.
const COMPRESSION: &str = "zstd";

/// Writes one run, sample by sample, to any [`Write`].
pub struct LogWriter<W: Write> {
    out: Option<Counted<W>>,
    options: WriterOptions,
    span_ns: u64,
    dt: f64,
    zstd: zstd::bulk::Compressor<'static>,
    schemas: Vec<format::Schema>,
    channels: Vec<format::Channel>,
    /// File offset and length of the metadata record.
    metadata_at: (u64, u64),
    /// Records of the open chunk, uncompressed.
    chunk: Vec<u8>,
    /// (log time, offset in `chunk`) of the open chunk's messages, per channel id.
    index: [Vec<(u64, u64)>; CHANNELS],
    chunk_bounds: Option<(u64, u64)>,
    /// Reused buffers: the compressed chunk, and the chunk record with its
    /// message indexes (written in one call).
    compressed: Vec<u8>,
    record: Vec<u8>,
    chunk_indexes: Vec<format::ChunkIndex>,
    /// Messages written per channel id (the statistics record's counts).
    counts: [u64; CHANNELS],
    samples: u64,
    last_ns: Option<u64>,
    failed: Option<String>,
}

impl LogWriter<File> {
    /// Creates (truncates) the file at `path` and writes the head of the log.
    pub fn create(path: impl AsRef<Path>, info: &RunInfo, options: WriterOptions) -> Result<Self, LogError> {
        let path = path.as_ref();
        let file = File::create(path).map_err(|source| LogError::Create { path: path.to_path_buf(), source })?;
        LogWriter::new(file, info, options)
    }
}

impl<W: Write> LogWriter<W> {
    /// Writes the header, the run's metadata, the schemas and the channels
    /// to `out`, and flushes them.
    pub fn new(out: W, info: &RunInfo, options: WriterOptions) -> Result<Self, LogError> {
        options.validate()?;
        qtra_core::error::positive("dt", info.dt)?;
        qtra_core::error::positive("duration", info.duration)?;
        let zstd = zstd::bulk::Compressor::new(options.zstd_level).map_err(|e| zstd_error(0, e))?;
        let defs: Vec<(&'static str, &'static str, Vec<u8>)> = match options.encoding {
            Encoding::Json => messages::schemas()
                .into_iter()
                .map(|(topic, name, schema)| Ok((topic, name, serde_json::to_vec(&schema)?)))
                .collect::<Result<_, serde_json::Error>>()
                .map_err(|e| LogError::format("schema", e.to_string()))?,
            Encoding::Cdr => {
                cdr::schemas().into_iter().map(|(topic, name, text)| (topic, name, text.into_bytes())).collect()
            }
        };
        // Schema id = channel id = the topic's fixed id.
        let id_of = |topic: &str| match topic {
            messages::TOPIC_ATTITUDE => ATTITUDE,
            messages::TOPIC_CONTROL => CONTROL,
            messages::TOPIC_TF => TF,
            messages::TOPIC_METRICS => METRICS,
            _ => ACTUATORS,
        };
        let schemas: Vec<format::Schema> = defs
            .into_iter()
            .map(|(topic, name, data)| format::Schema {
                id: id_of(topic),
                name: name.to_string(),
                encoding: options.encoding.schema_encoding(),
                data,
            })
            .collect();
        let mut head = Vec::with_capacity(16 * 1024);
        head.extend_from_slice(mcap::MAGIC);
        format::header(&mut head, "", &format!("qtra-mcap {}", env!("CARGO_PKG_VERSION")));
        let metadata_offset = head.len() as u64;
        format::metadata(&mut head, METADATA_NAME, &info.to_metadata(info.config().steps()));
        let metadata_at = (metadata_offset, head.len() as u64 - metadata_offset);
        let mut channels = Vec::new();
        for s in &schemas {
            format::schema(&mut head, s);
        }
        for (topic, id) in [
            (messages::TOPIC_ATTITUDE, ATTITUDE),
            (messages::TOPIC_CONTROL, CONTROL),
            (messages::TOPIC_TF, TF),
            (messages::TOPIC_METRICS, METRICS),
        ] {
            // A plant without actuators gets no empty topic: that channel is
            // added with the first actuator record.
            let c = format::Channel { id, schema_id: id, topic, encoding: options.encoding.name() };
            format::channel(&mut head, &c);
            channels.push(c);
        }
        // Put the head on disk now: a log cut short later still says what
        // its topics are.
        let mut out = Counted { inner: out, bytes: 0 };
        out.put(&head)?;
        // Room for a whole chunk (and the sample that closes it) up to 1 MiB; larger ones grow.
        let chunk_cap = options.chunk_bytes.min(1 << 20) as usize + 4096;
        Ok(LogWriter {
            out: Some(out),
            span_ns: log_time_ns(options.chunk_span.min(4.0e9)),
            options,
            dt: info.dt,
            zstd,
            schemas,
            channels,
            metadata_at,
            chunk: Vec::with_capacity(chunk_cap),
            index: Default::default(),
            chunk_bounds: None,
            compressed: Vec::new(),
            record: Vec::new(),
            chunk_indexes: Vec::new(),
            counts: [0; CHANNELS],
            samples: 0,
            last_ns: None,
            failed: None,
        })
    }

    /// Bytes the output has accepted so far.
    pub fn bytes_written(&self) -> u64 {
        self.out.as_ref().map_or(0, |o| o.bytes)
    }

    /// Counts so far (bytes: accepted by the output so far).
    pub fn stats(&self) -> WriteStats {
        WriteStats {
            samples: self.samples,
            messages: self.counts.iter().sum(),
            chunks: self.chunk_indexes.len() as u64,
            bytes: self.bytes_written(),
            dropped: 0,
        }
    }

    /// Logs sample `row`: `/attitude`, `/control`, `/actuators` (when the
    /// row has them) and `/tf` at log time
    /// round(t·10⁹) ns. After a failure every call returns
    /// [`LogError::AfterFailure`].
    pub fn write_row(&mut self, row: &Row) -> Result<(), LogError> {
        if let Some(first) = &self.failed {
            return Err(LogError::AfterFailure { first: first.clone() });
        }
        if !(row.t.is_finite() && row.t >= 0.0 && row.t < 4.0e9) {
            return Err(qtra_core::Error::invalid("t", "finite, >= 0 and < 4e9 s", row.t).into());
        }
        let r = self.write_row_inner(row);
        self.check(r)
    }

    fn write_row_inner(&mut self, row: &Row) -> Result<(), LogError> {
        let ns = log_time_ns(row.t);
        let seq = row.k as u32;
        self.put(ATTITUDE, seq, ns, &row.attitude())?;
        self.put(CONTROL, seq, ns, &row.control())?;
        if let Some(a) = row.actuators() {
            if !self.channels.iter().any(|c| c.id == ACTUATORS) {
                let c = format::Channel {
                    id: ACTUATORS,
                    schema_id: ACTUATORS,
                    topic: messages::TOPIC_ACTUATORS,
                    encoding: self.options.encoding.name(),
                };
                format::channel(&mut self.chunk, &c);
                self.channels.push(c);
            }
            self.put(ACTUATORS, seq, ns, &a)?;
        }
        if let Some(tf) = row.frame_transform(ns) {
            self.put(TF, seq, ns, &tf)?;
        }
        self.samples += 1;
        self.last_ns = Some(ns);
        // Close the chunk between samples, never inside one, so that a
        // recovered prefix always holds whole samples.
        let start = self.chunk_bounds.map_or(ns, |(s, _)| s);
        if self.chunk.len() as u64 >= self.options.chunk_bytes || ns.saturating_sub(start) >= self.span_ns {
            self.flush_chunk()?;
        }
        Ok(())
    }

    /// Logs every sample of `traj` (its metrics are written by [`finish`](Self::finish)).
    pub fn write_trajectory(&mut self, traj: &Trajectory) -> Result<(), LogError> {
        messages::check_lengths(traj)?;
        for k in 0..traj.len() {
            self.write_row(&Row::of(traj, k))?;
        }
        Ok(())
    }

    /// Appends one message record to the open chunk, encoding `msg` in place.
    fn put<M: Serialize + Cdr>(&mut self, channel: u16, sequence: u32, log_time: u64, msg: &M) -> Result<(), LogError> {
        let at = format::begin_message(&mut self.chunk, channel, sequence, log_time);
        match self.options.encoding {
            Encoding::Json => serde_json::to_writer(&mut self.chunk, msg).map_err(|e| {
                self.chunk.truncate(at);
                LogError::format("message", e.to_string())
            })?,
            Encoding::Cdr => msg.encode(&mut self.chunk),
        }
        format::end_message(&mut self.chunk, at);
        self.index[usize::from(channel)].push((log_time, at as u64));
        self.counts[usize::from(channel)] += 1;
        self.chunk_bounds =
            Some(self.chunk_bounds.map_or((log_time, log_time), |(s, e)| (s.min(log_time), e.max(log_time))));
        Ok(())
    }

    /// Closes the current chunk (if it has messages): compresses it, writes
    /// it with its message indexes and flushes the output.
    pub fn flush_chunk(&mut self) -> Result<(), LogError> {
        let Some((start_time, end_time)) = self.chunk_bounds else { return Ok(()) };
        let r = self.write_chunk(start_time, end_time);
        self.chunk.clear();
        self.chunk_bounds = None;
        for i in &mut self.index {
            i.clear();
        }
        self.check(r)
    }

    fn write_chunk(&mut self, start_time: u64, end_time: u64) -> Result<(), LogError> {
        let out = self.out.as_mut().ok_or_else(|| LogError::Thread("writer already finished".into()))?;
        self.compressed.clear();
        self.compressed.reserve(zstd::zstd_safe::compress_bound(self.chunk.len()));
        self.zstd.compress_to_buffer(&self.chunk, &mut self.compressed).map_err(|e| zstd_error(out.bytes, e))?;
        let offset = out.bytes;
        self.record.clear();
        format::chunk(
            &mut self.record,
            &format::Chunk {
                start_time,
                end_time,
                uncompressed_size: self.chunk.len() as u64,
                uncompressed_crc: crc32fast::hash(&self.chunk),
                compression: COMPRESSION,
                records: &self.compressed,
            },
        );
        let length = self.record.len() as u64;
        let mut message_index_offsets = Vec::new();
        for (id, entries) in self.index.iter().enumerate().filter(|(_, e)| !e.is_empty()) {
            message_index_offsets.push((id as u16, offset + self.record.len() as u64));
            format::message_index(&mut self.record, id as u16, entries);
        }
        out.put(&self.record)?;
        self.chunk_indexes.push(format::ChunkIndex {
            start_time,
            end_time,
            offset,
            length,
            message_index_offsets,
            message_index_length: self.record.len() as u64 - length,
            compression: COMPRESSION,
            compressed_size: self.compressed.len() as u64,
            uncompressed_size: self.chunk.len() as u64,
        });
        Ok(())
    }

    fn check(&mut self, r: Result<(), LogError>) -> Result<(), LogError> {
        if let Err(e) = &r {
            if self.failed.is_none() && !matches!(e, LogError::Invalid(_)) {
                self.failed = Some(e.to_string());
            }
        }
        r
    }

    /// Writes `/metrics` (if given) at the end of the run (t_last + h), the
    /// last chunk, the summary and the footer, flushes, and hands the output
    /// back. Call it: its error is the only report of a late write failure.
    pub fn finish_into_inner(mut self, metrics: Option<&Metrics>) -> Result<(WriteStats, W), LogError> {
        if let Some(first) = self.failed.take() {
            return Err(LogError::AfterFailure { first });
        }
        if let Some(m) = metrics {
            let ns = match self.last_ns {
                Some(last) => last + log_time_ns(self.dt),
                None => 0,
            };
            self.put(METRICS, 0, ns, &MetricsMsg(*m))?;
        }
        self.flush_chunk()?;
        let mut out = self.out.take().ok_or_else(|| LogError::Thread("writer already finished".into()))?;
        let tail = self.summary(out.bytes);
        out.put(&tail)?;
        Ok((WriteStats { bytes: out.bytes, ..self.stats() }, out.inner))
    }

    /// The data end, summary, summary offsets, footer and closing magic of a
    /// file whose data section ends at byte `data_len`.
    fn summary(&self, data_len: u64) -> Vec<u8> {
        let mut b = Vec::with_capacity(4096 + 100 * self.chunk_indexes.len());
        // 0: the data section's CRC is not computed (the chunks carry theirs).
        format::data_end(&mut b, 0);
        let summary_start = data_len + b.len() as u64;
        let mut groups: Vec<(u8, u64, u64)> = Vec::new();
        let mut group = |b: &mut Vec<u8>, opcode: u8, write: &dyn Fn(&mut Vec<u8>)| {
            let start = b.len();
            write(b);
            groups.push((opcode, data_len + start as u64, (b.len() - start) as u64));
        };
        group(&mut b, op::SCHEMA, &|b| self.schemas.iter().for_each(|s| format::schema(b, s)));
        group(&mut b, op::CHANNEL, &|b| self.channels.iter().for_each(|c| format::channel(b, c)));
        let counts: Vec<(u16, u64)> =
            self.counts.iter().enumerate().filter(|(_, &n)| n > 0).map(|(id, &n)| (id as u16, n)).collect();
        // Every message is in a chunk: the log's time span is the chunks'.
        let start_time = self.chunk_indexes.iter().map(|c| c.start_time).min().unwrap_or(0);
        let end_time = self.chunk_indexes.iter().map(|c| c.end_time).max().unwrap_or(0);
        let stats = format::Statistics {
            schemas: self.schemas.len() as u16,
            channels: self.channels.len() as u32,
            chunks: self.chunk_indexes.len() as u32,
            start_time,
            end_time,
            counts: &counts,
        };
        group(&mut b, op::STATISTICS, &|b| format::statistics(b, &stats));
        if !self.chunk_indexes.is_empty() {
            group(&mut b, op::CHUNK_INDEX, &|b| self.chunk_indexes.iter().for_each(|c| format::chunk_index(b, c)));
        }
        let (offset, length) = self.metadata_at;
        group(&mut b, op::METADATA_INDEX, &|b| format::metadata_index(b, offset, length, METADATA_NAME));
        let summary_offset_start = data_len + b.len() as u64;
        for (opcode, start, length) in groups {
            format::summary_offset(&mut b, opcode, start, length);
        }
        // The footer's CRC covers the summary up to and including the
        // footer's own first two fields.
        let crc_from = (summary_start - data_len) as usize;
        b.push(op::FOOTER);
        b.u64(8 + 8 + 4);
        b.u64(summary_start);
        b.u64(summary_offset_start);
        let crc = crc32fast::hash(&b[crc_from..]);
        b.u32(crc);
        b.extend_from_slice(mcap::MAGIC);
        b
    }

    /// [`finish_into_inner`](Self::finish_into_inner) without the output.
    pub fn finish(self, metrics: Option<&Metrics>) -> Result<WriteStats, LogError> {
        self.finish_into_inner(metrics).map(|(s, _)| s)
    }
}

/// A zstd failure, reported as a write failure after `bytes_written` bytes.
fn zstd_error(bytes_written: u64, e: io::Error) -> LogError {
    LogError::Write { bytes_written, source: io::Error::other(format!("zstd: {e}")) }
}

// Dropped without `finish`, a writer writes nothing more: the open chunk is
// lost and the file is left exactly as a crash leaves it.

/// Logs a finished run to `path` (created or truncated) with the default
/// [`WriterOptions`] and finishes the file.
///
/// `traj` must hold N = round(duration/dt) samples of `info`'s run; its
/// metrics, if any, become `/metrics`. The trajectory is only read: on any
/// error the caller still has the simulation's results.
pub fn write_run(path: impl AsRef<Path>, traj: &Trajectory, info: &RunInfo) -> Result<WriteStats, LogError> {
    write_run_with(path, traj, info, WriterOptions::default())
}

/// [`write_run`] with explicit options.
pub fn write_run_with(
    path: impl AsRef<Path>,
    traj: &Trajectory,
    info: &RunInfo,
    options: WriterOptions,
) -> Result<WriteStats, LogError> {
    check_run(traj, info)?;
    let w = LogWriter::create(path, info, options)?;
    let (stats, file) = log_trajectory(w, traj)?;
    if options.sync {
        file.sync_all().map_err(|source| LogError::Write { bytes_written: stats.bytes, source })?;
    }
    Ok(stats)
}

/// [`write_run`] into any [`Write`] (a `Vec<u8>`, a socket…); returns it.
pub fn write_run_to<W: Write>(
    out: W,
    traj: &Trajectory,
    info: &RunInfo,
    options: WriterOptions,
) -> Result<(WriteStats, W), LogError> {
    check_run(traj, info)?;
    log_trajectory(LogWriter::new(out, info, options)?, traj)
}

fn log_trajectory<W: Write>(mut w: LogWriter<W>, traj: &Trajectory) -> Result<(WriteStats, W), LogError> {
    w.write_trajectory(traj)?;
    w.finish_into_inner(traj.metrics.as_ref())
}

fn check_run(traj: &Trajectory, info: &RunInfo) -> Result<(), LogError> {
    messages::check_lengths(traj)?;
    qtra_core::error::positive("dt", info.dt)?;
    qtra_core::error::positive("duration", info.duration)?;
    let n = info.config().steps();
    if traj.len() != n {
        return Err(qtra_core::Error::Shape {
            arg: "trajectory.t (N = round(duration/dt))",
            expected: n,
            got: traj.len(),
        }
        .into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zstd_levels_are_checked_and_the_fast_ones_work() {
        for bad in [-8, 23, i32::MIN] {
            let o = WriterOptions { zstd_level: bad, ..WriterOptions::default() };
            let e = o.validate().unwrap_err().to_string();
            assert!(e.contains("zstd_level") && e.contains(&bad.to_string()), "{e}");
        }
        let info = RunInfo::new("smc", "step", "nominal", &qtra_core::closed_loop::SimConfig::default());
        for level in [-7, -1, 0, 1, 22] {
            let o = WriterOptions { zstd_level: level, encoding: Encoding::Cdr, ..WriterOptions::default() };
            let mut w = LogWriter::new(Vec::new(), &info, o).unwrap();
            for k in 0..50 {
                let t = k as f64 * 1e-3;
                w.write_row(&Row::with_state(k, t, [t.sin(), 0.0, 0.1, 0.0, -0.2, 0.0])).unwrap();
            }
            let (stats, bytes) = w.finish_into_inner(None).unwrap();
            assert_eq!((stats.samples, stats.chunks, stats.bytes), (50, 1, bytes.len() as u64));
            let r = crate::recover_run_bytes(&bytes).unwrap();
            assert!(r.complete && r.trajectory.len() == 50, "level {level}");
        }
    }
}
