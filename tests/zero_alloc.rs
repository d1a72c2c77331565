//! The control loop allocates nothing after start-up: a counting global
//! allocator in its own test binary, over 10⁵ closed-loop steps of every
//! controller on every scenario.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use qtra::core::prelude::*;

struct Counting;

thread_local! {
    // Per thread, so the test harness's other threads do not count; `const`
    // initialisation, so reading it never allocates.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

fn count() {
    // `try_with`: during thread teardown the slot may be gone.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn closed_loop_allocates_nothing_after_start_up() {
    let params = Params::default();
    let config = SimConfig { duration: 100.0, ..SimConfig::default() }; // 10⁵ steps
    for kind in ControllerKind::ALL {
        for scenario_kind in ScenarioKind::ALL {
            let scenario = Scenario::new(scenario_kind);
            let controller = AnyGains::default_for(kind).build(&params.inertia).unwrap();
            let plant = NominalPlant::new(&params, &scenario).unwrap();
            let mut sim = Simulation::new(controller, plant, scenario, &params, config).unwrap();
            let mut metrics = MetricsAccumulator::new(&scenario, config.dt, sim.steps());
            assert_eq!(sim.steps(), 100_000);
            let before = allocations();
            sim.run(&mut metrics);
            let m = metrics.finish();
            let after = allocations();
            assert_eq!(after - before, 0, "{} on {} allocated", kind.name(), scenario_kind.name());
            assert!(m.get("iae").unwrap().iter().all(|v| v.is_finite()));
        }
    }
}

/// The counter does count: a Vec allocates.
#[test]
fn counter_sees_allocations() {
    let before = allocations();
    let v: Vec<u64> = std::hint::black_box(Vec::with_capacity(16));
    drop(v);
    assert!(allocations() > before);
}
