//! The real-time path allocates nothing: a counting global allocator in its
//! own test binary watches the fast allocator and a closed loop on the
//! rigid-body plant (allocation inside every step) after start-up.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use qtra_core::allocation::Wrench;
use qtra_core::prelude::*;

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn allocation_and_the_rigid_body_loop_allocate_nothing() {
    let params = Params::default();
    let scenario = Scenario::new(ScenarioKind::Disturbance);
    let fast = FastAllocator::from_params(&params).unwrap();
    let plant = AnyPlant::new(PlantKind::RigidBody, &params, &scenario).unwrap();
    let controller = AnyGains::default_for(ControllerKind::Dipid).build(&params.inertia).unwrap();
    let mut sim =
        Simulation::new(controller, plant, scenario, &params, SimConfig { duration: 2.0, ..SimConfig::default() })
            .unwrap();
    let mut undelivered = 0.0f64;
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for k in 0..1000 {
        let r = fast.allocate(&Wrench::new(40.0 + 0.1 * k as f64, 30.0, -20.0, 8.0)).unwrap();
        undelivered += r.undelivered.amax();
    }
    sim.run(&mut |s: &Sample| undelivered += s.actuators.map_or(0.0, |a| a.undelivered[1].abs()));
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert!(undelivered.is_finite());
    assert_eq!(after - before, 0, "the real-time path allocated");
}
