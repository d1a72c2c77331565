//! The SOCP allocator's fallback when clarabel cannot finish (issue 9): the
//! fast allocator's answer, flagged, never a silent failure.

use qtra_alloc::{SocpAllocator, SocpSettings};
use qtra_core::prelude::*;

/// Clarabel failing (an iteration limit of 1 it cannot meet, or a time limit
/// of a nanosecond): the SOCP allocator returns the fast allocator's answer,
/// flagged `Fallback`, finite and inside the limits, for healthy and failed
/// rotors alike; with a sane limit the same wrench is solved.
#[test]
fn clarabel_failing_falls_back_to_the_fast_allocator_and_says_so() {
    let params = Params::default();
    let hover = params.mass * params.g;
    for failed in [None, Some(1)] {
        let fast = FastAllocator::new(
            Effectiveness::from_params(&params).unwrap(),
            Limits::from_params(&params).unwrap(),
            failed,
        )
        .unwrap();
        let crippled = [
            SocpSettings { max_iter: 1, ..SocpSettings::OFFLINE },
            SocpSettings { time_limit: 1e-9, ..SocpSettings::OFFLINE },
        ];
        for settings in crippled {
            let mut socp = SocpAllocator::new(&params, failed, settings).unwrap();
            for w in [Wrench::new(hover, 0.3, -0.2, 0.1), Wrench::new(hover, 5.0, 5.0, 3.0)] {
                let a = socp.allocate(&w).unwrap();
                assert_eq!(a.status, AllocStatus::Fallback, "{settings:?} {w:?}: {:?}", socp.info());
                let f = fast.allocate(&w).unwrap();
                assert_eq!(a.v, f.v, "the fallback is not the fast allocator's answer");
                assert!(a.v.iter().all(|x| x.is_finite()));
                assert!(fast.violation(&a.v) < 1e-9);
            }
        }
        let mut sane = SocpAllocator::new(&params, failed, SocpSettings::OFFLINE).unwrap();
        let a = sane.allocate(&Wrench::new(hover, 0.3, -0.2, 0.1)).unwrap();
        assert_ne!(a.status, AllocStatus::Fallback, "{:?}", sane.info());
    }
    // A zero iteration limit is a setup error, not a silent fallback.
    let e = SocpAllocator::new(&params, None, SocpSettings { max_iter: 0, ..SocpSettings::OFFLINE }).unwrap_err();
    assert_eq!(e.to_string(), "max_iter must be >= 1, got 0");
}
