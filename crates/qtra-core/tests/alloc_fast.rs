//! The fast allocator (`qtra_core::allocation`, the real-time path): never
//! exceeds a limit, exact whenever its pseudo-inverse solution is inside the
//! limits (and so on a whole box around hover), priorities as documented, and
//! no heap.

use proptest::prelude::*;
use qtra_core::allocation::{AllocStatus, FastAllocator, Wrench, ROTORS, TILT_WEIGHT};
use qtra_core::prelude::*;

const HOVER: f64 = 6.25 * 9.81;

fn fast(failed: Option<usize>) -> FastAllocator {
    let mut a = FastAllocator::from_params(&Params::default()).unwrap();
    a.set_failed(failed).unwrap();
    a
}

fn failed_rotor() -> impl Strategy<Value = Option<usize>> {
    prop_oneof![Just(None), (0usize..ROTORS).prop_map(Some)]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(4000))]

    #[test]
    fn never_exceeds_a_limit(
        fz in -50.0f64..200.0, mx in -60.0f64..60.0, my in -60.0f64..60.0, mz in -30.0f64..30.0,
        failed in failed_rotor(),
    ) {
        let a = fast(failed);
        let r = a.allocate(&Wrench::new(fz, mx, my, mz)).unwrap();
        // Limits to rounding (1e-9 N); the failed rotor exactly zero; Fx = 0.
        prop_assert!(a.violation(&r.v) <= 1e-9, "violation {} at {:?}", a.violation(&r.v), r.v);
        if let Some(f) = failed {
            prop_assert_eq!(r.v[f], 0.0);
            prop_assert_eq!(r.v[ROTORS + f], 0.0);
        }
        // What is reported as undelivered is exactly what is missing.
        let achieved = a.effectiveness().wrench(&r.v);
        prop_assert!((achieved + r.undelivered - Wrench::new(fz, mx, my, mz)).amax() < 1e-9);
    }

    #[test]
    fn exact_whenever_its_pseudo_inverse_solution_is_inside_the_limits(
        fz in 0.0f64..130.0, mx in -20.0f64..20.0, my in -20.0f64..20.0, mz in -8.0f64..8.0,
        failed in failed_rotor(),
    ) {
        let a = fast(failed);
        let w = Wrench::new(fz, mx, my, mz);
        let r = a.allocate(&w).unwrap();
        // The weighted pseudo-inverse solution v_p + W⁻¹Bᵀ(BW⁻¹Bᵀ)⁻¹(w − Bv_p),
        // computed here independently with nalgebra's LU.
        let b = *a.matrix();
        let winv = nalgebra::SMatrix::<f64, 8, 8>::from_diagonal(&nalgebra::SVector::<f64, 8>::from_fn(|k, _| {
            if k < ROTORS { 1.0 } else { 1.0 / TILT_WEIGHT }
        }));
        let m = b * winv * b.transpose();
        let want = nalgebra::SVector::<f64, 5>::new(fz, mx, my, mz, 0.0);
        let pref = *a.preferred();
        let lambda = m.lu().solve(&(want - b * pref)).unwrap();
        let v = pref + winv * b.transpose() * lambda;
        if a.violation(&v) == 0.0 {
            prop_assert_eq!(r.status, AllocStatus::Solved);
            prop_assert!(r.undelivered.amax() < 1e-9, "{:?}", r.undelivered);
            prop_assert!((r.v - v).amax() < 1e-9);
        } else {
            // Otherwise it desaturated; "solved" then still means delivered.
            prop_assert!(r.status != AllocStatus::Solved || r.undelivered.amax() < 1e-6 * (1.0 + w.amax()));
        }
    }
}

#[test]
fn exact_on_a_box_around_hover() {
    // Fz within ±30 % of hover, |Mx|, |My| ≤ 6 N·m, |Mz| ≤ 2 N·m: every grid
    // point delivered to rounding (the box is inside what the pseudo-inverse
    // reaches without touching a limit).
    let a = fast(None);
    let mut n = 0;
    for fz in [0.7, 0.85, 1.0, 1.15, 1.3] {
        for mx in [-6.0, -3.0, 0.0, 3.0, 6.0] {
            for my in [-6.0, -3.0, 0.0, 3.0, 6.0] {
                for mz in [-2.0, -1.0, 0.0, 1.0, 2.0] {
                    let r = a.allocate(&Wrench::new(fz * HOVER, mx, my, mz)).unwrap();
                    assert_eq!(r.status, AllocStatus::Solved, "{fz} {mx} {my} {mz}: {:?}", r.undelivered);
                    assert!(r.undelivered.amax() < 1e-9);
                    n += 1;
                }
            }
        }
    }
    assert_eq!(n, 625);
}

#[test]
fn roll_and_pitch_come_before_yaw_and_thrust() {
    let a = fast(None);
    // More roll than the rotors give at this thrust together with full yaw:
    // roll is delivered in full, yaw gives way.
    let r = a.allocate(&Wrench::new(HOVER, 20.0, 0.0, 6.0)).unwrap();
    assert_eq!(r.status, AllocStatus::Saturated);
    assert!(r.undelivered[1].abs() < 1e-9, "{:?}", r.undelivered);
    assert!(r.undelivered[3] > 0.1, "{:?}", r.undelivered);
    // Roll and pitch that fit only below the wanted thrust: thrust gives way.
    let r = a.allocate(&Wrench::new(110.0, 10.0, 10.0, 0.0)).unwrap();
    assert!(r.undelivered[1].abs() < 1e-9 && r.undelivered[2].abs() < 1e-9, "{:?}", r.undelivered);
    assert!(r.undelivered[0] > 1.0, "{:?}", r.undelivered);
}

#[test]
fn with_rotor_0_failed_roll_and_pitch_near_hover_are_still_delivered() {
    // Rotor 0 out: Mx + My ≤ ≈ −0.32 N·m is what three rotors reach; inside
    // it, roll and pitch are delivered (Fz and Mz take what is left).
    let a = fast(Some(0));
    for mx in [-3.0, -2.0, -1.0, -0.5, 0.0, 1.0] {
        for my in [-3.0, -2.0, -1.0, -0.5, 0.0, 1.0] {
            if mx + my > -0.35 {
                continue;
            }
            let r = a.allocate(&Wrench::new(HOVER, mx, my, 0.0)).unwrap();
            assert!(
                r.undelivered[1].abs() < 1e-9 && r.undelivered[2].abs() < 1e-9,
                "({mx}, {my}): {:?}",
                r.undelivered
            );
        }
    }
}
