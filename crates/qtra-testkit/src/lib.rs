//! Helpers shared by the workspace's tests and benches.
//!
//! The one that matters is [`CountingAllocator`]: installed as a binary's
//! `#[global_allocator]`, it counts every allocation and reallocation made on
//! each thread, so a test can state that a closure — a control loop, a
//! `record` call — allocated nothing:
//!
//! ```text
//! use qtra_testkit::{assert_allocates_nothing, CountingAllocator};
//!
//! #[global_allocator]
//! static GLOBAL: CountingAllocator = CountingAllocator;
//!
//! #[test]
//! fn the_loop_allocates_nothing() {
//!     let mut sim = /* built here: start-up may allocate */;
//!     assert_allocates_nothing("the loop", || sim.run(&mut sink));
//! }
//! ```
//!
//! The count is per thread so that the test harness's other threads, and a
//! helper thread that is allowed to allocate (the MCAP writer), do not count.
//! Only one `#[global_allocator]` can exist per binary, which is why each
//! zero-allocation test is its own test binary.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// The system allocator, counting allocations and reallocations per thread.
/// Frees are not counted: a loop that frees without allocating is still
/// allocation-free.
pub struct CountingAllocator;

thread_local! {
    // `const` initialisation, so that reading or bumping it never allocates
    // (which would recurse into the allocator).
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: during thread teardown the slot may already be gone.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: every call is forwarded unchanged to `System`; counting touches
// only a const-initialised thread-local, which never allocates.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Allocations and reallocations made on this thread so far.
pub fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

/// Panics unless [`CountingAllocator`] is this binary's global allocator.
/// Without it every count is zero and a zero-allocation test would pass
/// whatever the code does.
pub fn assert_counting() {
    let before = allocations();
    drop(std::hint::black_box(Box::new(std::hint::black_box(0u64))));
    assert!(
        allocations() > before,
        "qtra_testkit::CountingAllocator is not this binary's #[global_allocator]: \
         add `#[global_allocator] static GLOBAL: CountingAllocator = CountingAllocator;`"
    );
}

/// Runs `f` and returns its result with the number of allocations it made
/// on this thread. Checks first that the counter is installed.
pub fn allocations_in<R>(f: impl FnOnce() -> R) -> (R, usize) {
    assert_counting();
    let before = allocations();
    let r = f();
    let n = allocations() - before;
    (r, n)
}

/// Runs `f` and panics, naming `what`, if it allocated on this thread.
#[track_caller]
pub fn assert_allocates_nothing<R>(what: &str, f: impl FnOnce() -> R) -> R {
    let (r, n) = allocations_in(f);
    assert_eq!(n, 0, "{what} allocated {n} times");
    r
}
