//! qtra-sim's tests, a module for each of its modules, in one binary: a
//! unit-test build would compile the crate's lane kernels (every law on every
//! instruction set, each loop inlined whole) a second time, which was the
//! slowest unit of `cargo test --workspace`.

use qtra_testkit::CountingAllocator;

// Counts allocations per thread for the tests that state "none in the loop".
#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

mod batch;
mod crew;
mod driven;
mod lanes;
mod owned;
mod sampler;
mod spline;
