//! Logging while the simulation runs, off the control loop's thread.
//!
//! [`StreamSink`] is a [`Sink`]: the loop hands each [`Sample`] (a `Copy`
//! value of a few hundred bytes) to a bounded channel and returns; a writer
//! thread drains the channel into a [`LogWriter`]. The loop never encodes,
//! compresses or writes, and `record` never allocates (the channel's slots
//! are allocated when the sink is made).
//!
//! When the writer falls behind and the buffer is full, [`Overflow`] decides:
//! `Block` waits for a free slot (no sample lost: right for simulations,
//! whose clock is not a wall clock), `Drop` discards the sample and counts it
//! (right for a real-time loop, which must never wait on the disk). A write
//! failure stops the writer thread's writing, never the loop; it is reported
//! by [`StreamSink::finish`].

use std::fs::File;
use std::io::Write;
use std::path::Path;
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};
use std::thread::JoinHandle;

use qtra_core::closed_loop::{Sample, Sink};
use qtra_core::metrics::Metrics;

use crate::error::LogError;
use crate::info::RunInfo;
use crate::messages::Row;
use crate::writer::{LogWriter, WriteStats, WriterOptions};

/// What [`StreamSink::record`] does when the buffer is full.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Overflow {
    /// Wait for the writer thread (lossless).
    Block,
    /// Drop the sample and count it (never waits).
    Drop,
}

/// A [`Sink`] that logs through a bounded buffer drained by a writer thread.
pub struct StreamSink {
    tx: Option<SyncSender<Sample>>,
    overflow: Overflow,
    dropped: u64,
    thread: Option<JoinHandle<(Option<LogError>, Option<WriterBox>)>>,
}

/// The writer moved into the thread (any `Write + Send` output).
type WriterBox = LogWriter<Box<dyn Write + Send>>;

impl StreamSink {
    /// Creates the log file at `path`, writes its head, and starts the
    /// writer thread with room for `capacity` samples (≥ 1). Every closed
    /// chunk is flushed to the OS (it survives the process being killed);
    /// unlike [`crate::write_run`] the file is not fsynced at the end.
    pub fn create(
        path: impl AsRef<Path>,
        info: &RunInfo,
        capacity: usize,
        overflow: Overflow,
        options: WriterOptions,
    ) -> Result<Self, LogError> {
        let path = path.as_ref();
        let file = File::create(path).map_err(|source| LogError::Create { path: path.to_path_buf(), source })?;
        Self::new(Box::new(file), info, capacity, overflow, options)
    }

    /// As [`create`](Self::create), into any output.
    pub fn new(
        out: Box<dyn Write + Send>,
        info: &RunInfo,
        capacity: usize,
        overflow: Overflow,
        options: WriterOptions,
    ) -> Result<Self, LogError> {
        if capacity == 0 {
            return Err(qtra_core::Error::OutOfRange { arg: "capacity", rule: ">= 1", value: 0 }.into());
        }
        let writer = LogWriter::new(out, info, options)?;
        let (tx, rx) = sync_channel::<Sample>(capacity);
        let thread = std::thread::Builder::new()
            .name("qtra-mcap-writer".into())
            .spawn(move || drain(writer, rx))
            .map_err(|e| LogError::Thread(format!("cannot start the writer thread: {e}")))?;
        Ok(StreamSink { tx: Some(tx), overflow, dropped: 0, thread: Some(thread) })
    }

    /// Samples dropped so far (always 0 with [`Overflow::Block`]).
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Ends the stream: waits for the writer thread to log every buffered
    /// sample, writes `/metrics`, the summary and the footer. Call it after
    /// the run; its error is the log's (the run's results are the caller's).
    pub fn finish(mut self, metrics: Option<&Metrics>) -> Result<WriteStats, LogError> {
        drop(self.tx.take());
        let thread = self.thread.take().ok_or_else(|| LogError::Thread("already finished".into()))?;
        let (error, writer) = thread.join().map_err(|_| LogError::Thread("the writer thread panicked".into()))?;
        if let Some(e) = error {
            return Err(e);
        }
        let writer = writer.ok_or_else(|| LogError::Thread("the writer thread lost its writer".into()))?;
        let (mut stats, mut out) = writer.finish_into_inner(metrics)?;
        out.flush().map_err(|source| LogError::Write { bytes_written: stats.bytes, source })?;
        stats.dropped = self.dropped;
        Ok(stats)
    }
}

impl Sink for StreamSink {
    fn record(&mut self, sample: &Sample) {
        let Some(tx) = &self.tx else { return };
        let sent = match self.overflow {
            Overflow::Block => tx.send(*sample).is_ok(),
            Overflow::Drop => match tx.try_send(*sample) {
                Ok(()) => true,
                Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => false,
            },
        };
        if !sent {
            // Full (Drop policy), or the writer thread has stopped after a
            // write error: `finish` reports the error.
            self.dropped += 1;
        }
    }
}

impl Drop for StreamSink {
    fn drop(&mut self) {
        // Unfinished: stop the thread and leave the file as a crash would.
        drop(self.tx.take());
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn drain(mut writer: WriterBox, rx: Receiver<Sample>) -> (Option<LogError>, Option<WriterBox>) {
    while let Ok(sample) = rx.recv() {
        if let Err(e) = writer.write_row(&Row::from_sample(&sample)) {
            // Stop receiving: the loop's further samples count as dropped
            // and the error goes back through `finish`.
            return (Some(e), None);
        }
    }
    (None, Some(writer))
}
