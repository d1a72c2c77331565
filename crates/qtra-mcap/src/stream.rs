//! Logging while the simulation runs, off the control loop's thread.
//!
//! [`StreamSink`] is a [`Sink`]: the loop copies each [`Sample`] (a `Copy`
//! value of a few hundred bytes) into a batch and returns; full batches go
//! to a writer thread that drains them into a [`LogWriter`] and hands the
//! emptied batches back. The loop never encodes, compresses or writes, and
//! `record` never allocates (every batch is allocated when the sink is made).
//! Batches of [`BATCH`] samples keep the two threads from synchronising on
//! every sample, which cost more than the logging itself (measured: a
//! per-sample channel made simulate-and-stream slower than simulating, then
//! logging). A killed process therefore loses the open chunk and at most one
//! batch not yet handed over.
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
use std::sync::mpsc::{channel, sync_channel, Receiver, Sender, SyncSender};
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

/// Samples per hand-over to the writer thread (fewer when the sink's
/// capacity is smaller).
pub const BATCH: usize = 64;

/// A [`Sink`] that logs through a bounded buffer drained by a writer thread.
pub struct StreamSink {
    /// Full batches to the writer thread.
    tx: Option<SyncSender<Vec<Sample>>>,
    /// Emptied batches back from it.
    free: Receiver<Vec<Sample>>,
    /// The batch being filled.
    current: Vec<Sample>,
    batch: usize,
    overflow: Overflow,
    dropped: u64,
    thread: Option<JoinHandle<(Option<LogError>, Option<WriterBox>)>>,
}

/// The writer moved into the thread (any `Write + Send` output).
type WriterBox = LogWriter<Box<dyn Write + Send>>;

impl StreamSink {
    /// Creates the log file at `path`, writes its head, and starts the
    /// writer thread with room for `capacity` samples (≥ 1; rounded up to
    /// whole batches of min([`BATCH`], capacity), two batches at least). Every closed
    /// chunk is flushed to the OS (it survives the process being killed);
    /// [`WriterOptions::sync`] does not apply (the output is a plain `Write`).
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
        let batch = capacity.min(BATCH);
        // Two at least: one filling while the writer drains the other.
        let batches = capacity.div_ceil(batch).max(2);
        // Every batch exists from here on; they only move between the threads.
        let (tx, rx) = sync_channel::<Vec<Sample>>(batches);
        let (free_tx, free) = channel::<Vec<Sample>>();
        for _ in 1..batches {
            free_tx
                .send(Vec::with_capacity(batch))
                .map_err(|_| LogError::Thread("the batch pool closed at start".into()))?;
        }
        let thread = std::thread::Builder::new()
            .name("qtra-mcap-writer".into())
            .spawn(move || drain(writer, rx, free_tx))
            .map_err(|e| LogError::Thread(format!("cannot start the writer thread: {e}")))?;
        Ok(StreamSink {
            tx: Some(tx),
            free,
            current: Vec::with_capacity(batch),
            batch,
            overflow,
            dropped: 0,
            thread: Some(thread),
        })
    }

    /// Samples dropped so far (always 0 with [`Overflow::Block`]).
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Ends the stream: waits for the writer thread to log every buffered
    /// sample, writes `/metrics`, the summary and the footer. Call it after
    /// the run; its error is the log's (the run's results are the caller's).
    pub fn finish(mut self, metrics: Option<&Metrics>) -> Result<WriteStats, LogError> {
        if let Some(tx) = self.tx.take() {
            if !self.current.is_empty() {
                // The writer may have stopped on an error: `join` reports it.
                let _ = tx.send(std::mem::take(&mut self.current));
            }
        }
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

impl StreamSink {
    /// Hands the full current batch to the writer thread and takes an empty
    /// one; `false` when none is free (the `Drop` policy) or the writer has
    /// stopped.
    fn hand_over(&mut self) -> bool {
        let Some(tx) = &self.tx else { return false };
        let next = match self.overflow {
            Overflow::Block => self.free.recv().ok(),
            Overflow::Drop => self.free.try_recv().ok(),
        };
        let Some(next) = next else { return false };
        let full = std::mem::replace(&mut self.current, next);
        // Never blocks: the channel has room for every batch there is.
        tx.send(full).is_ok()
    }
}

impl Sink for StreamSink {
    fn record(&mut self, sample: &Sample) {
        if self.current.len() == self.batch && !self.hand_over() {
            // No free batch (Drop policy), or the writer thread has stopped
            // after a write error: `finish` reports the error.
            self.dropped += 1;
            return;
        }
        self.current.push(*sample);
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

fn drain(
    mut writer: WriterBox,
    rx: Receiver<Vec<Sample>>,
    free: Sender<Vec<Sample>>,
) -> (Option<LogError>, Option<WriterBox>) {
    while let Ok(mut batch) = rx.recv() {
        for sample in &batch {
            if let Err(e) = writer.write_row(&Row::from_sample(sample)) {
                // Stop receiving: the loop's further samples count as dropped
                // and the error goes back through `finish`.
                return (Some(e), None);
            }
        }
        batch.clear();
        // The loop may have finished already: then nobody needs it back.
        let _ = free.send(batch);
    }
    (None, Some(writer))
}
