use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicUsize, Ordering::SeqCst};
use std::time::Duration;

use qtra_sim::crew::Crew;
use qtra_testkit::allocations_in;

/// Every item of every call done exactly once, whoever takes it, for 1
/// and 3 helpers; and the caller's call allocates nothing.
#[test]
fn every_item_is_done_once_per_call() {
    for helpers in [1, 3] {
        let mut crew = Crew::new(helpers).unwrap();
        assert_eq!(crew.size(), helpers + 1);
        let mut by_helpers = 0;
        // 2000 calls, and on until a helper took an item (back to back
        // they are awake; a loaded machine may starve them a while).
        for call in 0usize.. {
            if call >= 2000 && by_helpers > 0 {
                break;
            }
            assert!(call < 1_000_000, "{helpers} helpers never took an item");
            let items = 1 + call % 97;
            // Stack data the helpers write: gone when the call returns.
            let done: [AtomicUsize; 97] = core::array::from_fn(|_| AtomicUsize::new(0));
            let next = AtomicUsize::new(0);
            let helped = AtomicUsize::new(0);
            let job = |w: usize| loop {
                let i = next.fetch_add(1, SeqCst);
                if i >= items {
                    break;
                }
                done[i].fetch_add(call + 1, SeqCst);
                // An item's work (about a µs), so that a call outlasts a helper's start.
                for _ in 0..100 {
                    std::hint::spin_loop();
                }
                if w > 0 {
                    helped.fetch_add(1, SeqCst);
                }
            };
            let (r, n) = allocations_in(|| crew.run(&job));
            r.unwrap();
            assert_eq!(n, 0, "call {call} allocated");
            for (i, d) in done.iter().enumerate() {
                assert_eq!(d.load(SeqCst), if i < items { call + 1 } else { 0 }, "call {call} item {i}");
            }
            by_helpers += helped.load(SeqCst);
        }
    }
}

/// A helper's panic is an `Err`, the caller's propagates once the
/// helpers are out; either way the crew keeps working.
#[test]
fn panics_are_contained() {
    let mut crew = Crew::new(1).unwrap();
    // Until a helper panicked (it may be late for a call: try again).
    let mut caught = false;
    for _ in 0..10_000 {
        let r = crew.run(&|w| {
            if w == 1 {
                panic!("helper");
            }
            std::thread::sleep(Duration::from_micros(50));
        });
        if r.is_err() {
            caught = true;
            break;
        }
    }
    assert!(caught, "the helper's panic was never reported");
    let caller = catch_unwind(AssertUnwindSafe(|| crew.run(&|w| assert!(w != 0, "caller"))));
    assert!(caller.is_err());
    let count = AtomicUsize::new(0);
    crew.run(&|_| {
        count.fetch_add(1, SeqCst);
    })
    .unwrap();
    assert!(count.load(SeqCst) >= 1);
}
