//! The streaming sink logs exactly what the post-run writer logs.

mod common;

use common::{assert_same, real_run};
use qtra_core::prelude::*;
use qtra_core::runner::Trajectory;
use qtra_mcap::{read_run_bytes, write_run_to, Encoding, Overflow, RunInfo, StreamSink, WriterOptions};

fn simulate_into<S: Sink>(kind: ControllerKind, sc: ScenarioKind, duration: f64, sink: &mut S) {
    let params = Params::default();
    let scenario = Scenario::new(sc);
    let config = SimConfig { duration, seed: 5, ..SimConfig::default() };
    let mut sim = Simulation::new(
        AnyGains::default_for(kind).build(&params.inertia).unwrap(),
        NominalPlant::new(&params, &scenario).unwrap(),
        scenario,
        &params,
        config,
    )
    .unwrap();
    sim.run(sink);
}

/// A `Write` shared with the test, to look at the bytes after `finish`.
#[derive(Clone, Default)]
struct Shared(std::sync::Arc<std::sync::Mutex<Vec<u8>>>);

impl std::io::Write for Shared {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn a_blocking_stream_writes_the_same_bytes_as_the_post_run_writer() {
    let (traj, info): (Trajectory, RunInfo) = real_run(ControllerKind::Stsmc, ScenarioKind::Noise, 3.0, 5);
    for encoding in Encoding::ALL {
        let options = WriterOptions { encoding, ..WriterOptions::default() };
        let (_, after) = write_run_to(Vec::new(), &traj, &info, options).unwrap();

        let shared = Shared::default();
        let scenario = Scenario::new(ScenarioKind::Noise);
        let mut sink = (
            MetricsAccumulator::new(&scenario, 1e-3, 3000),
            StreamSink::new(Box::new(shared.clone()), &info, 8, Overflow::Block, options).unwrap(),
        );
        simulate_into(ControllerKind::Stsmc, ScenarioKind::Noise, 3.0, &mut sink);
        let (metrics, log) = sink;
        let stats = log.finish(Some(&metrics.finish())).unwrap();
        assert_eq!(stats.dropped, 0);
        assert_eq!(stats.samples, 3000);
        let streamed = shared.0.lock().unwrap().clone();
        assert_eq!(streamed.len() as u64, stats.bytes);
        assert!(streamed == after, "streamed and post-run {} logs differ", encoding.name());
        let (back, _) = read_run_bytes(&streamed).unwrap();
        assert_same(&traj, &back);
    }
}

/// A `Write` that is slow, so that a one-slot buffer overflows.
struct Slow(Vec<u8>);

impl std::io::Write for Slow {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        std::thread::sleep(std::time::Duration::from_micros(200));
        self.0.extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn a_dropping_stream_never_waits_and_counts_what_it_dropped() {
    let (_, info) = real_run(ControllerKind::Smc, ScenarioKind::Step, 2.0, 0);
    let opts = WriterOptions { chunk_bytes: 4096, ..WriterOptions::default() };
    let mut log = StreamSink::new(Box::new(Slow(Vec::new())), &info, 1, Overflow::Drop, opts).unwrap();
    simulate_into(ControllerKind::Smc, ScenarioKind::Step, 2.0, &mut log);
    let dropped = log.dropped();
    let stats = log.finish(None).unwrap();
    assert_eq!(stats.samples + stats.dropped, 2000);
    assert_eq!(stats.dropped, dropped);
    assert!(stats.dropped > 0, "a slow writer with one slot must drop");
}

#[test]
fn zero_capacity_is_refused_naming_capacity() {
    let (_, info) = real_run(ControllerKind::Smc, ScenarioKind::Step, 0.01, 0);
    let r = StreamSink::new(Box::new(Vec::new()), &info, 0, Overflow::Block, WriterOptions::default());
    let e = r.err().expect("capacity 0 accepted");
    assert!(
        matches!(e, qtra_mcap::LogError::Invalid(qtra_core::Error::OutOfRange { arg: "capacity", value: 0, .. })),
        "{e:?}"
    );
    assert_eq!(e.to_string(), "cannot log this run: capacity must be >= 1, got 0");
}
