//! The streaming sink's `record` — what the control loop calls — allocates
//! nothing after start-up, whether it drops or blocks on a full buffer. A
//! counting global allocator counts the calls made on this test's thread
//! only (the writer thread allocates freely: it encodes JSON).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use qtra_core::prelude::*;
use qtra_mcap::{Overflow, RunInfo, StreamSink, WriterOptions};

struct Counting;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if ARMED.with(Cell::get) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        System.alloc(layout)
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if ARMED.with(Cell::get) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_while<F: FnOnce()>(f: F) -> usize {
    COUNT.with(|c| c.set(0));
    ARMED.with(|a| a.set(true));
    f();
    ARMED.with(|a| a.set(false));
    COUNT.with(Cell::get)
}

fn check(overflow: Overflow, capacity: usize) {
    let params = Params::default();
    let scenario = Scenario::new(ScenarioKind::Noise);
    let config = SimConfig { duration: 3.0, ..SimConfig::default() };
    let controller = AnyGains::default_for(ControllerKind::Stsmc).build(&params.inertia).unwrap();
    let plant = AnyPlant::new(PlantKind::RigidBody, &params, &scenario).unwrap();
    let mut sim = Simulation::new(controller, plant, scenario, &params, config).unwrap();
    let info = RunInfo::new("stsmc", "noise", "rigid_body", &config);
    let mut sink =
        StreamSink::new(Box::new(std::io::sink()), &info, capacity, overflow, WriterOptions::default()).unwrap();
    // Start-up: the first sends set up the channel's per-thread state.
    for _ in 0..100 {
        let s = sim.step().unwrap();
        sink.record(&s);
    }
    let n = allocations_while(|| {
        while let Some(s) = sim.step() {
            sink.record(&s);
        }
    });
    let stats = sink.finish(None).unwrap();
    assert_eq!(n, 0, "{overflow:?}: {n} allocations in the loop");
    assert_eq!(stats.samples + stats.dropped, 3000);
}

#[test]
fn recording_allocates_nothing_when_dropping() {
    check(Overflow::Drop, 8);
}

#[test]
fn recording_allocates_nothing_when_blocking() {
    // A small buffer, so that the loop does wait on the writer thread.
    check(Overflow::Block, 4);
}

#[test]
fn the_counter_sees_an_allocation() {
    let n = allocations_while(|| drop(std::hint::black_box(vec![1u8; 64])));
    assert_eq!(n, 1);
}
