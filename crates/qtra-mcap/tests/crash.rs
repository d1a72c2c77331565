//! A log cut at any byte gives back every sample of its complete chunks, and
//! I/O failures are typed errors, never panics.

mod common;

use std::io::{self, Write};

use common::{assert_same, prefix, real_run};
use proptest::prelude::*;
use qtra_core::prelude::*;
use qtra_mcap::messages::TOPIC_ATTITUDE;
use qtra_mcap::{
    read_run_bytes, recover_run, recover_run_bytes, write_run, write_run_to, LogError, LogWriter, Overflow, StreamSink,
    WriterOptions,
};

struct Fixture {
    traj: qtra_core::runner::Trajectory,
    bytes: Vec<u8>,
    /// (end offset of the chunk, /attitude messages up to and including it).
    chunk_ends: Vec<(usize, usize)>,
}

fn fixture() -> &'static Fixture {
    static F: std::sync::OnceLock<Fixture> = std::sync::OnceLock::new();
    F.get_or_init(|| {
        let (traj, info) = real_run(ControllerKind::Stsmc, ScenarioKind::Noise, 0.6, 11);
        let opts = WriterOptions { chunk_bytes: 8 * 1024, ..WriterOptions::default() };
        let (_, bytes) = write_run_to(Vec::new(), &traj, &info, opts).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let mut total = 0;
        let mut chunk_ends = Vec::new();
        for ci in &summary.chunk_indexes {
            for m in summary.stream_chunk(&bytes, ci).unwrap() {
                if m.unwrap().channel.topic == TOPIC_ATTITUDE {
                    total += 1;
                }
            }
            chunk_ends.push(((ci.chunk_start_offset + ci.chunk_length) as usize, total));
        }
        assert_eq!(total, traj.len());
        assert!(chunk_ends.len() > 10);
        Fixture { traj, bytes, chunk_ends }
    })
}

/// Samples in the chunks that end at or before `cut`.
fn expected(f: &Fixture, cut: usize) -> usize {
    f.chunk_ends.iter().filter(|(end, _)| *end <= cut).map(|(_, n)| *n).max().unwrap_or(0)
}

fn check_cut(cut: usize) {
    let f = fixture();
    let part = &f.bytes[..cut];
    let want = expected(f, cut);
    match recover_run_bytes(part) {
        Ok(r) => {
            assert_eq!(r.trajectory.len(), want, "cut at {cut}");
            assert_same(&prefix(&f.traj, want), &prefix(&r.trajectory, want));
            assert!(!r.complete || cut == f.bytes.len());
        }
        // Before the metadata record nothing is recoverable.
        Err(LogError::NotMcap { .. }) | Err(LogError::Truncated { samples: 0, .. }) => assert_eq!(want, 0),
        Err(e) => panic!("cut at {cut}: {e}"),
    }
    // The strict reader refuses every cut file.
    if cut < f.bytes.len() {
        assert!(read_run_bytes(part).is_err());
    }
    // The mcap crate's own streaming reader agrees: every /attitude message
    // of the complete chunks, then an error or the end.
    if cut >= 8 {
        let mut n = 0;
        if let Ok(stream) = mcap::MessageStream::new_with_options(part, mcap::read::Options::IgnoreEndMagic.into()) {
            for m in stream {
                match m {
                    Ok(m) if m.channel.topic == TOPIC_ATTITUDE => n += 1,
                    Ok(_) => {}
                    Err(_) => break,
                }
            }
        }
        assert_eq!(n, want, "mcap MessageStream, cut at {cut}");
    }
}

#[test]
fn a_cut_at_or_beside_a_chunk_boundary_recovers_every_complete_chunk() {
    let f = fixture();
    for &(end, _) in &f.chunk_ends {
        for cut in [end - 1, end, end + 1] {
            if cut <= f.bytes.len() {
                check_cut(cut);
            }
        }
    }
    check_cut(0);
    check_cut(7);
    check_cut(f.bytes.len());
}

#[test]
fn a_cut_between_summary_records_is_not_complete() {
    // Cut at every top-level record boundary after the data end: no message
    // is lost, but the file is not whole, and `complete` must say so.
    let f = fixture();
    let (mut pos, mut boundaries) = (mcap::MAGIC.len(), Vec::new());
    while pos + 9 <= f.bytes.len() {
        let len = u64::from_le_bytes(f.bytes[pos + 1..pos + 9].try_into().unwrap()) as usize;
        pos += 9 + len;
        boundaries.push(pos);
    }
    let data_end = f.chunk_ends.last().unwrap().0;
    let tail: Vec<usize> = boundaries.into_iter().filter(|&b| b > data_end && b < f.bytes.len()).collect();
    assert!(tail.len() > 10, "summary records expected, got {}", tail.len());
    for cut in tail {
        let r = recover_run_bytes(&f.bytes[..cut]).unwrap();
        assert_eq!(r.trajectory.len(), f.traj.len(), "cut at {cut}");
        assert!(!r.complete, "cut at {cut} of {} reads as complete", f.bytes.len());
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    #[test]
    fn a_cut_at_any_byte_recovers_every_complete_chunk(frac in 0.0f64..1.0) {
        let f = fixture();
        check_cut((frac * f.bytes.len() as f64) as usize);
    }
}

/// Accepts `limit` bytes, then fails like a full disk.
#[derive(Debug)]
struct FailAfter {
    limit: usize,
    written: Vec<u8>,
}

impl Write for FailAfter {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let room = self.limit - self.written.len();
        if room == 0 {
            return Err(io::Error::from_raw_os_error(28)); // ENOSPC
        }
        let n = room.min(buf.len());
        self.written.extend_from_slice(&buf[..n]);
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

#[test]
fn a_writer_that_fails_after_n_bytes_gives_a_clear_error() {
    let (traj, info) = real_run(ControllerKind::SmcSat, ScenarioKind::Step, 1.0, 0);
    let opts = WriterOptions { chunk_bytes: 16 * 1024, ..WriterOptions::default() };
    let full = write_run_to(Vec::new(), &traj, &info, opts).unwrap().1.len();
    for limit in [0, 1, 8, 100, 1000, 4000, 20_000, full / 2, full - 10, full - 1] {
        let out = FailAfter { limit, written: Vec::new() };
        let err = write_run_to(out, &traj, &info, opts).unwrap_err();
        match &err {
            LogError::Write { bytes_written, source } => {
                assert!(*bytes_written <= limit as u64, "{limit}: {err}");
                assert_eq!(source.raw_os_error(), Some(28));
            }
            other => panic!("limit {limit}: unexpected {other:?}"),
        }
        let msg = err.to_string();
        assert!(msg.starts_with("writing the log failed after"), "{msg}");
        assert!(msg.contains("No space left"), "{msg}");
    }
    // The full size fits.
    write_run_to(FailAfter { limit: full, written: Vec::new() }, &traj, &info, opts).unwrap();
}

#[test]
fn what_a_failing_writer_got_is_recoverable() {
    let (traj, info) = real_run(ControllerKind::SmcSat, ScenarioKind::Step, 1.0, 0);
    let opts = WriterOptions { chunk_bytes: 16 * 1024, ..WriterOptions::default() };
    let mut w = LogWriter::new(FailAfter { limit: 60_000, written: Vec::new() }, &info, opts).unwrap();
    let err = w.write_trajectory(&traj).unwrap_err();
    assert!(matches!(err, LogError::Write { .. }), "{err}");
    // Further calls keep failing with the first cause, without panicking.
    let again = w.write_trajectory(&traj).unwrap_err();
    assert!(matches!(again, LogError::AfterFailure { .. }), "{again}");
    assert!(w.finish(None).is_err());
}

#[test]
fn an_unwritable_path_is_a_create_error() {
    let (traj, info) = real_run(ControllerKind::Smc, ScenarioKind::Step, 0.1, 0);
    let missing = std::path::Path::new("/nonexistent-qtra-dir/run.mcap");
    let err = write_run(missing, &traj, &info).unwrap_err();
    assert!(matches!(err, LogError::Create { .. }), "{err}");
    assert!(err.to_string().contains("/nonexistent-qtra-dir/run.mcap"), "{err}");
    let dir = std::env::temp_dir();
    assert!(matches!(write_run(&dir, &traj, &info), Err(LogError::Create { .. })));
    assert!(matches!(
        StreamSink::create(missing, &info, 16, Overflow::Block, WriterOptions::default()),
        Err(LogError::Create { .. })
    ));
}

#[test]
#[cfg(target_os = "linux")]
fn a_full_disk_is_a_write_error() {
    // /dev/full accepts the open and fails every write with ENOSPC.
    let (traj, info) = real_run(ControllerKind::Smc, ScenarioKind::Step, 0.5, 0);
    let err = write_run("/dev/full", &traj, &info).unwrap_err();
    match &err {
        LogError::Write { source, .. } => assert_eq!(source.raw_os_error(), Some(28)),
        other => panic!("unexpected {other:?}"),
    }
}

#[test]
fn a_stream_to_a_failing_writer_reports_at_finish_and_the_run_completes() {
    let (_, info) = real_run(ControllerKind::SmcSat, ScenarioKind::Step, 0.01, 0);
    let params = Params::default();
    let scenario = Scenario::new(ScenarioKind::Step);
    let config = SimConfig { duration: 2.0, ..SimConfig::default() };
    let mut sim = Simulation::new(
        AnyGains::default_for(ControllerKind::SmcSat).build(&params.inertia).unwrap(),
        NominalPlant::new(&params, &scenario).unwrap(),
        scenario,
        &params,
        config,
    )
    .unwrap();
    let out = Box::new(FailAfter { limit: 30_000, written: Vec::new() });
    let mut sink = (
        qtra_core::runner::Trajectory::with_capacity(sim.steps()),
        StreamSink::new(out, &info, 64, Overflow::Block, WriterOptions::default()).unwrap(),
    );
    sim.run(&mut sink);
    let (traj, log) = sink;
    assert_eq!(traj.len(), 2000, "the simulation's results are whole");
    let err = log.finish(None).unwrap_err();
    assert!(matches!(err, LogError::Write { .. }), "{err}");
}

#[test]
fn a_writer_dropped_without_finish_leaves_a_recoverable_file() {
    let (traj, info) = real_run(ControllerKind::Smc, ScenarioKind::Step, 1.0, 0);
    let path = std::env::temp_dir().join(format!("qtra-mcap-drop-{}.mcap", std::process::id()));
    let opts = WriterOptions { chunk_bytes: 16 * 1024, ..WriterOptions::default() };
    {
        let mut w = LogWriter::create(&path, &info, opts).unwrap();
        for k in 0..700 {
            w.write_row(&qtra_mcap::messages::Row::of(&traj, k)).unwrap();
        }
        // dropped here, as if the process died
    }
    let r = recover_run(&path).unwrap();
    assert!(!r.complete);
    let n = r.trajectory.len();
    assert!(n > 0 && n < 700, "{n}");
    assert_same(&prefix(&traj, n), &r.trajectory);
    assert!(matches!(qtra_mcap::read_run(&path), Err(LogError::Truncated { .. })));
    std::fs::remove_file(&path).ok();
}

#[test]
fn non_mcap_input_is_refused() {
    assert!(matches!(read_run_bytes(b""), Err(LogError::NotMcap { len: 0 })));
    assert!(matches!(read_run_bytes(b"hello, world, not an mcap"), Err(LogError::NotMcap { .. })));
    let path = std::env::temp_dir().join(format!("qtra-mcap-not-{}.txt", std::process::id()));
    std::fs::write(&path, "t,phi\n0,0\n").unwrap();
    let err = qtra_mcap::read_run(&path).unwrap_err();
    assert!(err.to_string().starts_with("not an MCAP file"), "{err}");
    std::fs::remove_file(&path).ok();
    assert!(matches!(qtra_mcap::read_run("/nonexistent-qtra-dir/x.mcap"), Err(LogError::Open { .. })));
    // An MCAP file that qtra did not write.
    let mut other = Vec::new();
    {
        let mut w =
            mcap::WriteOptions::new().disable_seeking(true).create(mcap::write::NoSeek::new(&mut other)).unwrap();
        w.finish().unwrap();
    }
    assert!(matches!(read_run_bytes(&other), Err(LogError::Format { .. })));
}
