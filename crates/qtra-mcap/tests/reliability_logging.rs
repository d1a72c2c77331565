//! Logging under failure (issue 9): the process killed with SIGKILL while it
//! streams a run to MCAP, a full disk under a running loop, and the MCAP
//! reader fed damaged and arbitrary bytes.
//!
//! The kill test re-runs this test binary as a child (`as_the_child_process_it_streams_a_long_run_until_killed`, active
//! only with `QTRA_REL_CHILD_LOG` set) that streams a long rigid-body run to
//! a file; the parent kills it mid-log and reads back what is there.

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use proptest::prelude::*;

use qtra_core::prelude::*;
use qtra_core::runner::{run, Trajectory};
use qtra_mcap::{
    read_run_bytes, recover_run, recover_run_bytes, write_run_to, Overflow, RunInfo, StreamSink, WriterOptions,
};

const CHILD_ENV: &str = "QTRA_REL_CHILD_LOG";

fn setup(duration: f64) -> (Params, Scenario<'static>, SimConfig) {
    let mut scenario = Scenario::new(ScenarioKind::Disturbance);
    scenario.noise = Scenario::new(ScenarioKind::Noise).noise;
    (Params::default(), scenario, SimConfig { duration, seed: 21, ..SimConfig::default() })
}

fn simulation(duration: f64) -> Simulation<'static, AnyController, AnyPlant> {
    let (params, scenario, config) = setup(duration);
    let c = AnyGains::default_for(ControllerKind::Annsmc).build(&params.inertia).unwrap();
    let p = AnyPlant::new(PlantKind::RigidBody, &params, &scenario).unwrap();
    Simulation::new(c, p, scenario, &params, config).unwrap()
}

fn info(duration: f64) -> RunInfo {
    let (_, _, config) = setup(duration);
    RunInfo::new("annsmc", "disturbance", "rigid_body", &config)
}

/// The child: streams a 600 s run (far longer than the parent waits) to the
/// file named by the environment, with small chunks so several reach the
/// disk before the kill.
#[test]
fn as_the_child_process_it_streams_a_long_run_until_killed() {
    let Ok(path) = std::env::var(CHILD_ENV) else { return };
    let options = WriterOptions { chunk_bytes: 32 * 1024, ..WriterOptions::default() };
    let mut sink = StreamSink::create(&path, &info(600.0), 1024, Overflow::Block, options).unwrap();
    let mut sim = simulation(600.0);
    sim.run(&mut sink);
    sink.finish(None).unwrap();
}

#[test]
fn a_process_killed_while_logging_leaves_every_flushed_sample_readable() {
    let dir = std::env::temp_dir().join(format!("qtra-rel-kill-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path: PathBuf = dir.join("killed.mcap");
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "as_the_child_process_it_streams_a_long_run_until_killed", "--nocapture", "--test-threads=1"])
        .env(CHILD_ENV, &path)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Wait until a few chunks are on disk, then SIGKILL (Child::kill).
    let start = Instant::now();
    while std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0) < 200_000 {
        assert!(start.elapsed() < Duration::from_secs(120), "the child never wrote 200 kB");
        assert!(child.try_wait().unwrap().is_none(), "the child ended before it was killed");
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success(), "the child was not killed: {status}");

    let bytes = std::fs::read(&path).unwrap();
    assert!(read_run_bytes(&bytes).is_err(), "a killed log must not read as complete");
    let rec = recover_run(&path).unwrap();
    assert!(!rec.complete);
    assert_eq!(rec.info, info(600.0));
    let n = rec.trajectory.len();
    assert!(n >= 100, "only {n} samples recovered from {} bytes", bytes.len());
    // What is there is exactly the start of the run: t_k = k·h, and the same
    // values a fresh run computes (the log is lossless for finite values).
    let mut fresh = simulation(600.0);
    let mut want = Trajectory::with_capacity(n);
    for _ in 0..n {
        let s = fresh.step().unwrap();
        want.record(&s);
    }
    for k in 0..n {
        assert_eq!(rec.trajectory.t[k], want.t[k], "sample {k}: time");
    }
    assert_eq!(rec.trajectory.state, want.state);
    assert_eq!(rec.trajectory.control, want.control);
    assert_eq!(rec.trajectory.rotor_speed, want.rotor_speed);
    eprintln!("killed after {} bytes; {n} samples ({:.3} s of flight) recovered", bytes.len(), n as f64 * 1e-3);
    std::fs::remove_dir_all(&dir).ok();
}

/// A disk that fills up: the first `room` bytes are written, every later
/// write fails with ENOSPC, as on a full file system (and always, unlike
/// `/dev/full`, which not every system has).
struct FillingDisk {
    room: usize,
    written: usize,
}

impl std::io::Write for FillingDisk {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = buf.len().min(self.room - self.written);
        if n == 0 {
            return Err(std::io::Error::from_raw_os_error(ENOSPC));
        }
        self.written += n;
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

const ENOSPC: i32 = 28;

/// A disk that fills up under a running loop: the loop finishes with exactly
/// the values of an unlogged run, and the failure (ENOSPC, with the bytes
/// that made it) is reported at `finish`, never as a panic.
#[test]
fn a_full_disk_fails_the_log_not_the_flight() {
    let disk = FillingDisk { room: 64 * 1024, written: 0 };
    let mut sink = StreamSink::new(Box::new(disk), &info(3.0), 64, Overflow::Drop, WriterOptions::default())
        .expect("the head fits in the room left");
    let mut logged = Trajectory::with_capacity(3000);
    let mut sim = simulation(3.0);
    sim.run(&mut |s: &Sample| {
        sink.record(s);
        logged.record(s);
    });
    let err = sink.finish(None).unwrap_err();
    assert_eq!(err.io_error().and_then(|e| e.raw_os_error()), Some(ENOSPC), "{err}");
    assert!(matches!(err, qtra_mcap::LogError::Write { bytes_written, .. } if bytes_written == 64 * 1024), "{err:?}");

    let (params, scenario, config) = setup(3.0);
    let c = AnyGains::default_for(ControllerKind::Annsmc).build(&params.inertia).unwrap();
    let p = AnyPlant::new(PlantKind::RigidBody, &params, &scenario).unwrap();
    let plain = run(c, p, &scenario, &params, config).unwrap();
    assert_eq!(logged.control, plain.control);
    assert_eq!(logged.state, plain.state);
}

fn small_log() -> Vec<u8> {
    let (params, scenario, _) = setup(0.3);
    let config = SimConfig { duration: 0.3, seed: 21, ..SimConfig::default() };
    let c = AnyGains::default_for(ControllerKind::SmcSat).build(&params.inertia).unwrap();
    let p = AnyPlant::new(PlantKind::RigidBody, &params, &scenario).unwrap();
    let traj = run(c, p, &scenario, &params, config).unwrap();
    let info = RunInfo::new("smc_sat", "disturbance", "rigid_body", &config);
    let options = WriterOptions { chunk_bytes: 8 * 1024, ..WriterOptions::default() };
    write_run_to(Vec::new(), &traj, &info, options).unwrap().1
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, fork: std::env::var("QTRA_FORK").is_ok(), ..ProptestConfig::default() })]

    /// Fuzzing the MCAP reader: arbitrary bytes, with or without the MCAP
    /// magic in front, are refused or recovered, never a panic.
    #[test]
    fn the_reader_never_panics_on_arbitrary_bytes(
        body in prop::collection::vec(any::<u8>(), 0..2048),
        magic in any::<bool>(),
    ) {
        let mut bytes = if magic { b"\x89MCAP0\r\n".to_vec() } else { Vec::new() };
        bytes.extend_from_slice(&body);
        let _ = read_run_bytes(&bytes);
        let _ = recover_run_bytes(&bytes);
    }

    /// … and a real log with bytes flipped, cut or spliced anywhere: refused
    /// or recovered, never a panic, and what is recovered is a prefix of
    /// well-formed samples.
    ///
    /// This test found a process abort: one flipped bit inside a chunk's
    /// zstd payload (flips = [(0.0740394248407272, 1)], cut =
    /// 0.5164895602524399 on this log: byte 15293, inside the chunk at 14327)
    /// decompressed to garbage whose record lengths the mcap crate trusted,
    /// allocating ~4e18 bytes. The reader now inflates and CRC-checks every
    /// chunk before the crate parses it (the regression file keeps the case).
    #[test]
    fn the_reader_never_panics_on_a_damaged_log(
        flips in prop::collection::vec((0.0f64..1.0, any::<u8>()), 0..8),
        cut in 0.0f64..1.0,
        splice in prop::option::of((0.0f64..1.0, prop::collection::vec(any::<u8>(), 0..64))),
    ) {
        let log = small_log_cached();
        let mut bytes = log.to_vec();
        for (at, b) in flips {
            let i = ((bytes.len() - 1) as f64 * at) as usize;
            bytes[i] ^= b;
        }
        if let Some((at, junk)) = splice {
            let i = (bytes.len() as f64 * at) as usize;
            bytes.splice(i..i, junk);
        }
        bytes.truncate(((bytes.len() as f64) * cut) as usize + 1);
        let _ = read_run_bytes(&bytes);
        if let Ok(r) = recover_run_bytes(&bytes) {
            let t = &r.trajectory;
            prop_assert_eq!(t.state.len(), 6 * t.len());
            prop_assert_eq!(t.control.len(), 3 * t.len());
        }
    }
}

fn small_log_cached() -> &'static [u8] {
    static LOG: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    LOG.get_or_init(small_log)
}

/// A chunk header whose uncompressed size is damaged to ~8e18 ends the read
/// with an error (the reader does not reserve what a header claims):
/// `read_run_bytes` refuses, `recover_run_bytes` keeps the chunks before it.
#[test]
fn a_chunk_claiming_exabytes_ends_the_read_instead_of_aborting() {
    let log = small_log_cached();
    let mut bytes = log.to_vec();
    // Walk the records to the last chunk (opcode 0x06) and damage its size.
    let (mut at, mut last) = (8usize, None);
    while at + 9 <= bytes.len() {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        if bytes[at] == 0x06 {
            last = Some(at);
        }
        at += 9 + len;
    }
    let last = last.expect("a log has chunks");
    bytes[last + 25..last + 33].copy_from_slice(&8_080_069_288_560_571_197u64.to_le_bytes());
    assert!(read_run_bytes(&bytes).is_err());
    let rec = recover_run_bytes(&bytes).unwrap();
    assert!(!rec.complete);
    assert!(rec.error.is_some());
    assert!(!rec.trajectory.is_empty(), "the first chunk's samples are lost");
}
