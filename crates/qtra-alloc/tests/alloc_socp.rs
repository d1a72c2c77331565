//! The SOCP allocator (`qtra_alloc`): its answers satisfy every limit and
//! match an independent solution of the same convex problem (a log-barrier
//! Newton method written here, on nalgebra's dense matrices) to 1e-6; it is
//! never worse than the fast allocator on its own objective; bad input is a
//! typed error.

use nalgebra::{DMatrix, DVector};
use qtra_alloc::{allocate, allocate_with, effectiveness, Method, SocpAllocator, SocpSettings};
use qtra_core::allocation::{AllocStatus, Vars, Wrench, ROTORS, VARS};
use qtra_core::prelude::*;

const HOVER: f64 = 6.25 * 9.81;

/// The default settings with a time limit no loaded test machine reaches:
/// these tests are about the answers, `benches/alloc.rs` about the time.
fn settings() -> SocpSettings {
    SocpSettings { time_limit: 1.0, ..SocpSettings::default() }
}

/// The SOCP solved by a primal log-barrier method: equality constraints
/// eliminated (v = v_p + Z u), Newton with backtracking on
/// t·f(v) − Σ log(limits), t ×10 until the duality gap m/t is below 1e-13.
fn barrier_reference(socp: &SocpAllocator, w: &Wrench) -> Vars {
    let fast = socp.fast();
    let lim = *fast.limits();
    let tan = lim.tan_tilt();
    let failed = fast.failed();
    let active: Vec<usize> = (0..ROTORS).filter(|&i| Some(i) != failed).collect();
    // Null space of {Σ Y_active = 0, failed = 0}.
    let na = active.len();
    let mut z = DMatrix::<f64>::zeros(VARS, 2 * na - 1);
    for (k, &i) in active.iter().enumerate() {
        z[(i, k)] = 1.0;
    }
    let last = *active.last().unwrap();
    for (k, &i) in active.iter().take(na - 1).enumerate() {
        z[(ROTORS + i, na + k)] = 1.0;
        z[(ROTORS + last, na + k)] = -1.0;
    }
    let b4 = fast.matrix().fixed_rows::<4>(0).into_owned();
    let q = socp.settings().weights;
    let eps = socp.settings().effort;
    let vp = *fast.preferred();
    let vp_d = DVector::from_column_slice(vp.as_slice());
    let b4d = DMatrix::from_fn(4, VARS, |r, c| b4[(r, c)]);
    let qd = DMatrix::from_diagonal(&DVector::from_column_slice(&q));
    let wd = DVector::from_column_slice(w.as_slice());
    // Everything in residual form (r = B₄v − w, v − v_p): expanding vᵀHv + cᵀv
    // would cancel ~1e5 down to ~1e-3 and hide the last digits.
    let hess_f = (b4d.transpose() * &qd * &b4d + DMatrix::identity(VARS, VARS) * eps) * 2.0;
    let grad_f = |v: &DVector<f64>| (b4d.transpose() * (&qd * (&b4d * v - &wd))) * 2.0 + (v - &vp_d) * (2.0 * eps);
    let f = |v: &DVector<f64>| {
        let r = &b4d * v - &wd;
        (0..4).map(|k| q[k] * r[k] * r[k]).sum::<f64>() + eps * (v - &vp_d).norm_squared()
    };
    let to_v = |u: &DVector<f64>| &vp_d + &z * u;
    let slacks = |v: &DVector<f64>| -> Vec<f64> {
        active
            .iter()
            .flat_map(|&i| {
                let (x, y) = (v[i], v[ROTORS + i]);
                [x - lim.t_min, tan * x - y, tan * x + y, lim.t_max * lim.t_max - x * x - y * y]
            })
            .collect()
    };
    // Fraction to the boundary: a step may close at most 99 % of any slack.
    let feasible =
        |from: &DVector<f64>, to: &DVector<f64>| slacks(from).iter().zip(slacks(to)).all(|(s0, s1)| s1 > 0.01 * s0);
    let value = |v: &DVector<f64>, t: f64| {
        let mut phi = 0.0;
        for &i in &active {
            let (x, y) = (v[i], v[ROTORS + i]);
            phi -= (x - lim.t_min).ln()
                + (tan * x - y).ln()
                + (tan * x + y).ln()
                + (lim.t_max * lim.t_max - x * x - y * y).ln();
        }
        t * f(v) + phi
    };
    let m = 4.0 * na as f64;
    let mut u = DVector::<f64>::zeros(2 * na - 1);
    // Start where the barrier and t·f weigh alike, so the first centring
    // step does not press the iterate against a limit.
    let mut t = m / (1.0 + f(&vp_d));
    while m / t > 1e-13 {
        for _ in 0..200 {
            let v = to_v(&u);
            let mut g = grad_f(&v) * t;
            let mut hv = &hess_f * t;
            for &i in &active {
                let (xi, yi) = (i, ROTORS + i);
                let (x, y) = (v[xi], v[yi]);
                for (gval, ax, ay) in [(x - lim.t_min, 1.0, 0.0), (tan * x - y, tan, -1.0), (tan * x + y, tan, 1.0)] {
                    g[xi] -= ax / gval;
                    g[yi] -= ay / gval;
                    hv[(xi, xi)] += ax * ax / (gval * gval);
                    hv[(xi, yi)] += ax * ay / (gval * gval);
                    hv[(yi, xi)] += ax * ay / (gval * gval);
                    hv[(yi, yi)] += ay * ay / (gval * gval);
                }
                let s = lim.t_max * lim.t_max - x * x - y * y;
                g[xi] += 2.0 * x / s;
                g[yi] += 2.0 * y / s;
                hv[(xi, xi)] += 2.0 / s + 4.0 * x * x / (s * s);
                hv[(yi, yi)] += 2.0 / s + 4.0 * y * y / (s * s);
                hv[(xi, yi)] += 4.0 * x * y / (s * s);
                hv[(yi, xi)] += 4.0 * x * y / (s * s);
            }
            let gu = z.transpose() * &g;
            let hu = z.transpose() * &hv * &z;
            // Positive definite in exact arithmetic; at t ~ 1e13 rounding can
            // break Cholesky, LU still solves it.
            let du = match hu.clone().cholesky() {
                Some(ch) => -ch.solve(&gu),
                None => match hu.lu().solve(&gu) {
                    Some(d) if d.iter().all(|x| x.is_finite()) => -d,
                    // At the end of precision: stop here.
                    _ => break,
                },
            };
            let decrement = -gu.dot(&du);
            if decrement < 1e-24 {
                break;
            }
            let f0 = value(&v, t);
            let mut step = 1.0;
            loop {
                let un = &u + &du * step;
                let vn = to_v(&un);
                // Near the centre (decrement < 1e-6) Newton's full step is
                // safe and the value differences drown in rounding: only
                // feasibility is checked there.
                let decrease = decrement < 1e-6 || value(&vn, t) <= f0 - 0.25 * step * decrement;
                if feasible(&v, &vn) && decrease {
                    u = un;
                    break;
                }
                step *= 0.5;
                if step < 1e-12 {
                    break;
                }
            }
            if step < 1e-12 {
                break;
            }
        }
        t *= 10.0;
    }
    Vars::from_column_slice(to_v(&u).as_slice())
}

/// Deterministic pseudo-random wrenches (a tiny LCG, so the test needs no RNG crate).
fn wrenches(n: usize, seed: u64, spread: [f64; 4]) -> Vec<Wrench> {
    let mut s = seed;
    let mut next = move || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    (0..n)
        .map(|_| Wrench::new(HOVER + spread[0] * next(), spread[1] * next(), spread[2] * next(), spread[3] * next()))
        .collect()
}

fn assert_inside_limits(socp: &SocpAllocator, v: &Vars) {
    let viol = socp.fast().violation(v);
    assert!(viol <= 1e-9, "limit violated by {viol}: {v:?}");
}

#[test]
fn hover_is_solved_inside_the_limits() {
    let mut socp = SocpAllocator::new(&Params::default(), None, settings()).unwrap();
    let a = socp.allocate(&Wrench::new(HOVER, 0.0, 0.0, 0.0)).unwrap();
    assert_eq!(a.status, AllocStatus::Solved);
    assert_inside_limits(&socp, &a.v);
    assert!(a.undelivered.amax() < 1e-3, "{:?}", a.undelivered);
    println!("hover: {} iterations, {:.1} us", socp.info().iterations, socp.info().solve_time * 1e6);
}

#[test]
fn socp_matches_an_independent_barrier_solution() {
    // Every rotor configuration: a failed rotor is substituted out of the
    // problem clarabel solves, which must stay the same problem.
    for failed in [None, Some(0), Some(1), Some(2), Some(3)] {
        let mut socp = SocpAllocator::new(&Params::default(), failed, settings()).unwrap();
        // Near hover and far into saturation.
        let mut ws = wrenches(25, 1, [10.0, 3.0, 3.0, 1.5]);
        ws.extend(wrenches(25, 2, [40.0, 20.0, 20.0, 8.0]));
        let (mut worst, mut worst_cmd) = (0.0f64, 0.0f64);
        for w in &ws {
            let a = socp.allocate(w).unwrap();
            assert_ne!(a.status, AllocStatus::Fallback, "{w:?}: {:?}", socp.info());
            assert_inside_limits(&socp, &a.v);
            let reference = barrier_reference(&socp, w);
            // Components (N) and the actuator commands (thrust N, tilt rad).
            let thrust = |v: &Vars, i: usize| v[i].hypot(v[ROTORS + i]);
            let tilt = |v: &Vars, i: usize| v[ROTORS + i].atan2(v[i]);
            let mut cmd = 0.0f64;
            for i in (0..ROTORS).filter(|&i| Some(i) != failed) {
                cmd = cmd.max((thrust(&a.v, i) - thrust(&reference, i)).abs());
                cmd = cmd.max((tilt(&a.v, i) - tilt(&reference, i)).abs());
            }
            let diff = (a.v - reference).amax();
            worst = worst.max(diff);
            worst_cmd = worst_cmd.max(cmd);
            assert!(
                diff < 1e-6 && cmd < 1e-6,
                "failed {failed:?} wrench {w:?}: components differ by {diff:e}, commands by {cmd:e}, objectives {} vs {}, {:?}",
                socp.objective(&a.v, w),
                socp.objective(&reference, w),
                socp.info()
            );
        }
        println!("failed {failed:?}: worst |socp - barrier| components {worst:.2e} N, thrusts/tilts {worst_cmd:.2e}");
    }
}

#[test]
fn socp_is_never_worse_than_the_fast_allocator_near_hover() {
    let params = Params::default();
    for failed in [None, Some(0)] {
        let mut socp = SocpAllocator::new(&params, failed, settings()).unwrap();
        let fast = *socp.fast();
        for w in wrenches(500, 3, [15.0, 6.0, 6.0, 3.0]) {
            let s = socp.allocate(&w).unwrap();
            let f = fast.allocate(&w).unwrap();
            let (js, jf) = (socp.objective(&s.v, &w), socp.objective(&f.v, &w));
            assert!(js <= jf + 1e-7 * (1.0 + jf), "failed {failed:?} {w:?}: socp {js} > fast {jf}, {:?}", socp.info());
        }
    }
}

#[test]
fn with_rotor_0_failed_roll_and_pitch_near_hover_are_still_delivered() {
    // Rotor 0 out leaves Mx + My = −2·L·X_2 (+ tilt reaction terms) ≤ −0.32 N·m:
    // roll and pitch torques in that half-plane are delivered, within 0.05 N·m
    // of the boundary the optimum is on it.
    let mut socp = SocpAllocator::new(&Params::default(), Some(0), settings()).unwrap();
    for (mx, my) in [(-0.5, -0.5), (1.0, -2.0), (-2.0, 1.0), (-1.5, -0.3), (0.5, -1.2)] {
        let w = Wrench::new(HOVER, mx, my, 0.0);
        for (name, a) in [("socp", socp.allocate(&w).unwrap()), ("fast", socp.fast().allocate(&w).unwrap())] {
            assert!(
                a.undelivered[1].abs() < 1e-3 && a.undelivered[2].abs() < 1e-3,
                "{name} ({mx}, {my}): {:?}",
                a.undelivered
            );
            assert_eq!(a.v[0], 0.0, "{name}: the failed rotor gets no thrust");
        }
    }
}

#[test]
fn bad_input_is_a_typed_error_before_the_solver() {
    let e = allocate([HOVER, f64::NAN, 0.0, 0.0], Method::Socp, None).unwrap_err();
    assert!(matches!(e, Error::Invalid { arg: "wrench", index: Some(1), .. }), "{e}");
    let e = allocate([HOVER, 0.0, 0.0, f64::INFINITY], Method::Fast, None).unwrap_err();
    assert!(matches!(e, Error::Invalid { arg: "wrench", index: Some(3), .. }), "{e}");
    for bad in [4, -1, 100] {
        let e = allocate([HOVER, 0.0, 0.0, 0.0], Method::Socp, Some(bad)).unwrap_err();
        assert!(matches!(e, Error::OutOfRange { arg: "failed_rotor", value, .. } if value == bad), "{e}");
    }
    assert!(Method::from_name("lp").is_err());
    let p = Params { rotor_speed_min: 950.0, ..Params::default() };
    let e = allocate_with(&p, [HOVER, 0.0, 0.0, 0.0], Method::Socp, None).unwrap_err();
    assert_eq!(e.arg(), "rotor_speed_min", "{e}");
    let e = SocpAllocator::new(&Params::default(), None, SocpSettings { effort: -1.0, ..SocpSettings::default() })
        .unwrap_err();
    assert_eq!(e.arg(), "effort");
    // After all that, the cached solver still answers.
    let a = allocate([HOVER, 1.0, 0.0, 0.0], Method::Socp, None).unwrap();
    assert_eq!(a.status, AllocStatus::Solved);
}

#[test]
fn python_facing_api_reports_thrusts_tilts_and_status() {
    for method in [Method::Socp, Method::Fast] {
        let a = allocate([HOVER, 2.0, -1.0, 1.0], method, None).unwrap();
        assert_eq!(a.status.name(), "solved");
        let info = effectiveness();
        for i in 0..ROTORS {
            assert!(a.thrusts[i] >= info.thrust_min - 1e-9 && a.thrusts[i] <= info.thrust_max + 1e-9);
            assert!(a.tilts[i].abs() <= info.tilt_max + 1e-9);
        }
        for r in 0..4 {
            assert!((a.achieved[r] + a.undelivered[r] - [HOVER, 2.0, -1.0, 1.0][r]).abs() < 1e-9);
        }
        let a = allocate([HOVER, 30.0, 0.0, 0.0], method, Some(1)).unwrap();
        assert_eq!(a.status.name(), "saturated");
        assert!(a.thrusts[1] == 0.0);
    }
}

#[test]
fn effectiveness_describes_the_geometry() {
    let info = effectiveness();
    assert_eq!(info.rows, ["Fz", "Mx", "My", "Mz", "Fx"]);
    assert!((info.thrust_min - 0.4).abs() < 1e-12 && (info.thrust_max - 32.4).abs() < 1e-9);
    // Each X column's roll and pitch entries are the rotor's lever arms.
    for i in 0..ROTORS {
        assert_eq!(info.matrix[1][i], info.positions[i][1]);
        assert_eq!(info.matrix[2][i], -info.positions[i][0]);
    }
}

#[test]
fn the_time_limit_bounds_each_solve_not_the_setup() {
    // clarabel counts its setup into every solve's time unless told not to:
    // the time a solve reports must fit inside the call that made it.
    let mut socp = SocpAllocator::new(&Params::default(), None, settings()).unwrap();
    for w in wrenches(20, 9, [5.0, 2.0, 2.0, 1.0]) {
        let t0 = std::time::Instant::now();
        socp.allocate(&w).unwrap();
        let wall = t0.elapsed().as_secs_f64();
        // (2 µs for the timers' own jitter; the setup takes tens of µs)
        assert!(socp.info().solve_time <= wall + 2e-6, "{} > {wall}", socp.info().solve_time);
    }
    // And the limit is enforced: 100 ns is never enough, the answer is the
    // fast allocator's, flagged.
    let mut rushed =
        SocpAllocator::new(&Params::default(), None, SocpSettings { time_limit: 1e-7, ..settings() }).unwrap();
    let a = rushed.allocate(&Wrench::new(HOVER, 1.0, 0.0, 0.0)).unwrap();
    assert_eq!(a.status, AllocStatus::Fallback, "{:?}", rushed.info());
}

#[test]
fn the_time_limit_holds_over_many_solves() {
    // clarabel's timers accumulate over solves (~130 ns each): without fresh
    // timers every solve after ~7600 stopped at iteration 0 with MaxTime.
    let mut socp = SocpAllocator::new(&Params::default(), None, SocpSettings::default()).unwrap();
    let ws = wrenches(9000, 11, [10.0, 4.0, 4.0, 2.0]);
    let mut late_solved = 0;
    for (k, w) in ws.iter().enumerate() {
        let a = socp.allocate(w).unwrap();
        if k >= 8000 && a.status == AllocStatus::Solved {
            late_solved += 1;
        }
    }
    // 1 ms per solve: a loaded machine preempts a few past it, not most.
    assert!(late_solved >= 800, "{late_solved}/1000 of the last solves solved");
}
