//! The streaming sink's `record` — what the control loop calls — allocates
//! nothing after start-up, whether it drops or blocks on a full buffer. A
//! counting global allocator counts the calls made on this test's thread
//! only (the writer thread allocates freely: it encodes JSON).

use qtra_core::prelude::*;
use qtra_mcap::{Overflow, RunInfo, StreamSink, WriterOptions};
use qtra_testkit::{allocations_in, CountingAllocator};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// An output slower than the loop (discarding what it gets), so that the
/// small buffer really fills: the loop then drops, or waits.
struct Slow;

impl std::io::Write for Slow {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        std::thread::sleep(std::time::Duration::from_micros(200));
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn check(overflow: Overflow, capacity: usize) -> qtra_mcap::WriteStats {
    let params = Params::default();
    let scenario = Scenario::new(ScenarioKind::Noise);
    let config = SimConfig { duration: 3.0, ..SimConfig::default() };
    let controller = AnyGains::default_for(ControllerKind::Stsmc).build(&params.inertia).unwrap();
    let plant = AnyPlant::new(PlantKind::RigidBody, &params, &scenario).unwrap();
    let mut sim = Simulation::new(controller, plant, scenario, &params, config).unwrap();
    let info = RunInfo::new("stsmc", "noise", "rigid_body", &config);
    let mut sink = StreamSink::new(Box::new(Slow), &info, capacity, overflow, WriterOptions::default()).unwrap();
    // Start-up: the first sends set up the channel's per-thread state.
    for _ in 0..100 {
        let s = sim.step().unwrap();
        sink.record(&s);
    }
    let ((), n) = allocations_in(|| {
        while let Some(s) = sim.step() {
            sink.record(&s);
        }
    });
    let stats = sink.finish(None).unwrap();
    assert_eq!(n, 0, "{overflow:?}: {n} allocations in the loop");
    assert_eq!(stats.samples + stats.dropped, 3000);
    stats
}

#[test]
fn recording_allocates_nothing_when_dropping() {
    let stats = check(Overflow::Drop, 8);
    assert!(stats.dropped > 0, "the slow output must have made the loop drop");
}

#[test]
fn recording_allocates_nothing_when_blocking() {
    // A small buffer, so that the loop does wait on the writer thread.
    let stats = check(Overflow::Block, 4);
    assert_eq!((stats.samples, stats.dropped), (3000, 0), "blocking drops nothing");
}
