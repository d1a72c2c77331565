//! The MCAP writer: one qtra run → one MCAP file that Foxglove opens.
//!
//! Layout of the file, in order:
//!
//! 1. header (profile `""`, library `qtra-mcap`), then the `qtra.run`
//!    metadata record with the run's parameters ([`RunInfo`]);
//! 2. a first small chunk with every schema and channel record, flushed at
//!    once so that even a log cut short names its topics;
//! 3. zstd-compressed chunks of messages, log time = simulation time in ns;
//! 4. `/metrics` (one message), then the summary and footer written by
//!    [`LogWriter::finish`].
//!
//! **Crash safety.** Chunks are assembled in memory (`disable_seeking`, so
//! any [`Write`] works, pipes included) and closed, written and flushed to
//! the OS as soon as they hold [`WriterOptions::chunk_bytes`] of messages or
//! span [`WriterOptions::chunk_span`] of log time, and only between two
//! samples. A process killed at any point therefore leaves a file whose every
//! complete chunk reads back (see [`crate::recover_run`]); it loses at most
//! the chunk being filled. [`LogWriter::finish`] must be called: its result
//! is the only place a late I/O error (the summary, the final flush) shows.
//! A `LogWriter` dropped without `finish` writes nothing more, so the file
//! is left exactly as a crash would leave it.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use mcap::records::{MessageHeader, Metadata};
use mcap::write::NoSeek;
use mcap::{McapError, WriteOptions};
use qtra_core::metrics::Metrics;
use qtra_core::runner::Trajectory;
use serde::Serialize;

use crate::cdr::{self, Cdr};
use crate::error::LogError;
use crate::info::{RunInfo, METADATA_NAME};
use crate::messages::{self, log_time_ns, MetricsMsg, Row};

/// How the writer chunks and compresses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WriterOptions {
    /// Close, write and flush a chunk once its uncompressed messages reach
    /// this many bytes (default 256 KiB, ≈ 0.1 s of a 1 kHz run). The bound
    /// on what a crash can lose.
    pub chunk_bytes: u64,
    /// … or once it spans this much log (simulation) time, s (default 1 s):
    /// a slow run still reaches the disk at least once per simulated second.
    pub chunk_span: f64,
    /// How messages are encoded (default [`Encoding::Json`]).
    pub encoding: Encoding,
    /// zstd level, 1 (fastest) … 19; 0 is zstd's default (3). Default 1.
    pub zstd_level: u32,
    /// zstd worker threads: 0 compresses on the writing thread (default);
    /// n ≥ 1 hands compression to n zstd workers, overlapping it with the
    /// JSON encoding at the cost of as many more busy threads.
    pub compression_threads: u32,
    /// [`write_run`] only: fsync the file after finishing it (default
    /// `false`). Every chunk reaches the OS as it closes, which is what
    /// survives a killed process; `sync` also survives a power cut, at the
    /// cost of waiting for the disk (≈ 150 ms per file measured here).
    pub sync: bool,
}

impl Default for WriterOptions {
    fn default() -> Self {
        WriterOptions {
            chunk_bytes: 256 * 1024,
            chunk_span: 1.0,
            encoding: Encoding::Json,
            zstd_level: 1,
            compression_threads: 0,
            sync: false,
        }
    }
}

impl WriterOptions {
    /// `chunk_bytes` ≥ 1, `chunk_span` finite and > 0, `zstd_level` ≤ 22.
    pub fn validate(&self) -> Result<(), qtra_core::Error> {
        if self.chunk_bytes == 0 {
            return Err(qtra_core::Error::OutOfRange { arg: "chunk_bytes", rule: ">= 1", value: 0 });
        }
        qtra_core::error::positive("chunk_span", self.chunk_span)?;
        if self.zstd_level > 22 {
            return Err(qtra_core::Error::OutOfRange {
                arg: "zstd_level",
                rule: "<= 22",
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
    /// a third of the bytes and a fraction of the time; NaN kept as NaN;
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
    /// Message chunks (the schema/channel chunk included).
    pub chunks: u64,
    /// Bytes of the file.
    pub bytes: u64,
    /// Samples the streaming sink could not hand over (always 0 for
    /// [`write_run`] and for a blocking [`crate::StreamSink`]).
    pub dropped: u64,
}

/// A [`Write`] that counts the bytes its inner writer accepted.
struct Counted<W> {
    inner: W,
    bytes: Arc<AtomicU64>,
}

impl<W: Write> Write for Counted<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.bytes.fetch_add(n as u64, Ordering::Relaxed);
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

type Inner<W> = NoSeek<BufWriter<Counted<W>>>;

#[derive(Debug, Clone, Copy)]
struct Channels {
    attitude: u16,
    control: u16,
    tf: u16,
    metrics: u16,
    /// Added at the first sample with actuators (0 until then).
    actuators: u16,
    actuators_schema: u16,
}

/// Writes one run, sample by sample, to any [`Write`].
pub struct LogWriter<W: Write> {
    mcap: Option<mcap::Writer<Inner<W>>>,
    bytes: Arc<AtomicU64>,
    channels: Channels,
    options: WriterOptions,
    span_ns: u64,
    dt: f64,
    buf: Vec<u8>,
    chunk_start_ns: Option<u64>,
    chunk_payload: u64,
    last_ns: Option<u64>,
    stats: WriteStats,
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
        let bytes = Arc::new(AtomicU64::new(0));
        let counted = Counted { inner: out, bytes: Arc::clone(&bytes) };
        let sink = NoSeek::new(BufWriter::with_capacity(64 * 1024, counted));
        let opts = WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(options.zstd_level)
            // By default compress on the writing thread: the log must not
            // take cores from the simulations (the streaming sink already
            // runs on its own thread).
            .compression_threads(options.compression_threads)
            .disable_seeking(true)
            .chunk_size(None)
            .library(format!("qtra-mcap {}", env!("CARGO_PKG_VERSION")));
        let mcap_err = |e: McapError| map_mcap(e, &bytes);
        let mut w = opts.create(sink).map_err(mcap_err)?;
        let steps = info.config().steps();
        w.write_metadata(&Metadata { name: METADATA_NAME.into(), metadata: info.to_metadata(steps) })
            .map_err(mcap_err)?;
        let mut ids = [0u16; 5];
        let mut actuators_schema = 0;
        let no_meta = Default::default();
        let schemas: Vec<(&str, &str, Vec<u8>)> = match options.encoding {
            Encoding::Json => messages::schemas()
                .into_iter()
                .map(|(topic, name, schema)| Ok((topic, name, serde_json::to_vec(&schema)?)))
                .collect::<Result<_, serde_json::Error>>()
                .map_err(|e| LogError::format("schema", e.to_string()))?,
            Encoding::Cdr => {
                cdr::schemas().into_iter().map(|(topic, name, text)| (topic, name, text.into_bytes())).collect()
            }
        };
        let encoding = options.encoding.name();
        for (i, (topic, name, data)) in schemas.into_iter().enumerate() {
            let schema_id = w.add_schema(name, options.encoding.schema_encoding(), &data).map_err(mcap_err)?;
            if topic == messages::TOPIC_ACTUATORS {
                // A plant without actuators gets no empty topic: the channel
                // is added with the first actuator record.
                actuators_schema = schema_id;
            } else {
                ids[i] = w.add_channel(schema_id, topic, encoding, &no_meta).map_err(mcap_err)?;
            }
        }
        // Put the schemas and channels on disk now: a log cut short later
        // still says what its topics are.
        w.flush().map_err(mcap_err)?;
        let span_ns = log_time_ns(options.chunk_span.min(4.0e9));
        Ok(LogWriter {
            mcap: Some(w),
            bytes,
            channels: Channels {
                attitude: ids[0],
                control: ids[1],
                tf: ids[2],
                metrics: ids[3],
                actuators: 0,
                actuators_schema,
            },
            options,
            span_ns,
            dt: info.dt,
            buf: Vec::with_capacity(1024),
            chunk_start_ns: None,
            chunk_payload: 0,
            last_ns: None,
            stats: WriteStats { chunks: 1, ..WriteStats::default() },
            failed: None,
        })
    }

    /// Bytes the output has accepted so far.
    pub fn bytes_written(&self) -> u64 {
        self.bytes.load(Ordering::Relaxed)
    }

    /// Counts so far (bytes: accepted by the output so far).
    pub fn stats(&self) -> WriteStats {
        WriteStats { bytes: self.bytes_written(), ..self.stats }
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
        let start = *self.chunk_start_ns.get_or_insert(ns);
        let c = self.channels;
        self.put(c.attitude, seq, ns, &row.attitude())?;
        self.put(c.control, seq, ns, &row.control())?;
        if let Some(a) = row.actuators() {
            if self.channels.actuators == 0 {
                let w = self.mcap.as_mut().ok_or_else(|| LogError::Thread("writer already finished".into()))?;
                self.channels.actuators = w
                    .add_channel(
                        c.actuators_schema,
                        messages::TOPIC_ACTUATORS,
                        self.options.encoding.name(),
                        &Default::default(),
                    )
                    .map_err(|e| map_mcap(e, &self.bytes))?;
            }
            self.put(self.channels.actuators, seq, ns, &a)?;
        }
        if let Some(tf) = row.frame_transform(ns) {
            self.put(c.tf, seq, ns, &tf)?;
        }
        self.stats.samples += 1;
        self.last_ns = Some(ns);
        // Close the chunk between samples, never inside one, so that a
        // recovered prefix always holds whole samples.
        if self.chunk_payload >= self.options.chunk_bytes || ns.saturating_sub(start) >= self.span_ns {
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

    fn put<M: Serialize + Cdr>(
        &mut self,
        channel_id: u16,
        sequence: u32,
        log_time: u64,
        msg: &M,
    ) -> Result<(), LogError> {
        self.buf.clear();
        match self.options.encoding {
            Encoding::Json => {
                serde_json::to_writer(&mut self.buf, msg).map_err(|e| LogError::format("message", e.to_string()))?
            }
            Encoding::Cdr => msg.encode(&mut self.buf),
        }
        let header = MessageHeader { channel_id, sequence, log_time, publish_time: log_time };
        let w = self.mcap.as_mut().ok_or_else(|| LogError::Thread("writer already finished".into()))?;
        w.write_to_known_channel(&header, &self.buf).map_err(|e| map_mcap(e, &self.bytes))?;
        // A message record adds 31 bytes of framing to its data.
        self.chunk_payload += self.buf.len() as u64 + 31;
        self.stats.messages += 1;
        Ok(())
    }

    /// Closes the current chunk (if it has messages), writes it and flushes
    /// the output.
    pub fn flush_chunk(&mut self) -> Result<(), LogError> {
        if self.chunk_payload == 0 {
            return Ok(());
        }
        let w = self.mcap.as_mut().ok_or_else(|| LogError::Thread("writer already finished".into()))?;
        let r = w.flush().map_err(|e| map_mcap(e, &self.bytes));
        let r = self.check(r);
        self.chunk_payload = 0;
        self.chunk_start_ns = None;
        self.stats.chunks += 1;
        r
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
            let id = self.channels.metrics;
            self.put(id, 0, ns, &MetricsMsg(*m))?;
        }
        if self.chunk_payload > 0 {
            self.stats.chunks += 1;
        }
        let mut w = self.mcap.take().ok_or_else(|| LogError::Thread("writer already finished".into()))?;
        w.finish().map_err(|e| map_mcap(e, &self.bytes))?;
        let buffered = w.into_inner().into_inner();
        let counted = buffered.into_inner().map_err(|e| LogError::Write {
            bytes_written: self.bytes.load(Ordering::Relaxed),
            source: e.into_error(),
        })?;
        let mut out = counted.inner;
        out.flush().map_err(|source| LogError::Write { bytes_written: self.bytes_written(), source })?;
        Ok((self.stats(), out))
    }

    /// [`finish_into_inner`](Self::finish_into_inner) without the output.
    pub fn finish(self, metrics: Option<&Metrics>) -> Result<WriteStats, LogError> {
        self.finish_into_inner(metrics).map(|(s, _)| s)
    }
}

impl<W: Write> Drop for LogWriter<W> {
    fn drop(&mut self) {
        // The mcap writer's own Drop would finish the file silently; take it
        // apart instead so that an unfinished log stays as a crash leaves it.
        if let Some(w) = self.mcap.take() {
            drop(w.into_inner());
        }
    }
}

fn map_mcap(e: McapError, bytes: &AtomicU64) -> LogError {
    match e {
        McapError::Io(source) => LogError::Write { bytes_written: bytes.load(Ordering::Relaxed), source },
        McapError::AttemptedWriteAfterFailure => {
            LogError::AfterFailure { first: "an earlier write to the output failed".into() }
        }
        other => LogError::Mcap(other),
    }
}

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
