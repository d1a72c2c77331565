//! The counter counts: it is what every zero-allocation test relies on.

use qtra_testkit::{allocations_in, assert_allocates_nothing, CountingAllocator};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn a_vec_counts_as_one_allocation_and_its_growth_as_a_reallocation() {
    let (_, n) = allocations_in(|| {
        let mut v: Vec<u8> = std::hint::black_box(Vec::with_capacity(1));
        v.extend_from_slice(std::hint::black_box(&[0u8; 64]));
        v
    });
    assert_eq!(n, 2);
}

#[test]
fn arithmetic_on_the_stack_allocates_nothing() {
    let x = assert_allocates_nothing("stack arithmetic", || (0..1000u64).map(std::hint::black_box).sum::<u64>());
    assert_eq!(x, 499_500);
}

#[test]
#[should_panic(expected = "a boxed value allocated 1 times")]
fn an_allocation_inside_the_closure_fails_the_assertion() {
    assert_allocates_nothing("a boxed value", || drop(std::hint::black_box(Box::new(1u64))));
}

#[test]
fn another_threads_allocations_do_not_count() {
    let spawn = || std::thread::scope(|s| drop(s.spawn(|| drop(std::hint::black_box(vec![0u8; 256])))));
    let spawn_idle = || std::thread::scope(|s| drop(s.spawn(|| ())));
    // The first spawn of a process may set up state once (the minimum stack
    // size is read from the environment and cached).
    spawn_idle();
    let (_, with_vec) = allocations_in(spawn);
    let (_, idle) = allocations_in(spawn_idle);
    // Spawning allocates here (the thread's handle and packet); the vector
    // is allocated on the other thread and must not add to this count.
    assert!(idle > 0);
    assert_eq!(with_vec, idle);
}
