//! The SOCP allocator (`qtra_alloc`): its answers satisfy every limit and
//! match an independent solution of the same convex problems (a log-barrier
//! Newton method written here, on nalgebra's dense matrices) to 1e-6; it
//! delivers every deliverable wrench exactly; it is never worse than the fast
//! allocator; bad input is a typed error.

use nalgebra::{DMatrix, DVector};
use qtra_alloc::{plant, AllocatorKind, AnyAllocator, SocpAllocator, SocpSettings};
use qtra_core::allocation::{AllocStatus, Allocator, FastAllocator, Vars, Wrench, ROTORS, VARS};
use qtra_core::prelude::*;

const HOVER: f64 = 6.25 * 9.81;

/// The default settings with a time limit no loaded test machine reaches:
/// these tests are about the answers, `benches/alloc.rs` about the time.
fn settings() -> SocpSettings {
    SocpSettings { time_limit: 1.0, ..SocpSettings::default() }
}

/// Which of the SOCP's problems the barrier method solves.
enum Problem<'a> {
    /// Stage 1, the prioritised wrench error plus the effort term, from v_p.
    Penalised,
    /// Stage 2, least effort delivering the wrench exactly, from this point
    /// strictly inside the limits that delivers it.
    Exact(&'a Vars),
}

/// Stage 1 of the SOCP solved by the barrier method.
fn barrier_reference(socp: &SocpAllocator, w: &Wrench) -> Vars {
    barrier(socp, w, Problem::Penalised)
}

/// An orthonormal basis of the null space of `m` (Gram–Schmidt against its
/// rows, then of the unit vectors): the directions that keep `m x` fixed.
fn null_space(m: &DMatrix<f64>) -> DMatrix<f64> {
    let n = m.ncols();
    let mut basis: Vec<DVector<f64>> = vec![];
    let orth = |v: DVector<f64>, basis: &mut Vec<DVector<f64>>| -> Option<DVector<f64>> {
        let mut v = v;
        for _ in 0..2 {
            for b in basis.iter() {
                v -= b * b.dot(&v);
            }
        }
        let norm = v.norm();
        (norm > 1e-8).then(|| v / norm)
    };
    for r in 0..m.nrows() {
        if let Some(b) = orth(m.row(r).transpose(), &mut basis) {
            basis.push(b);
        }
    }
    let rank = basis.len();
    for k in 0..n {
        if let Some(b) = orth(DVector::from_fn(n, |i, _| if i == k { 1.0 } else { 0.0 }), &mut basis) {
            basis.push(b);
        }
    }
    DMatrix::from_columns(&basis[rank..])
}

/// A problem of the SOCP solved by a primal log-barrier method: equality
/// constraints eliminated (v = v_0 + Z u), Newton with backtracking on
/// t·f(v) − Σ log(limits), t ×10 until the duality gap m/t is below 1e-13.
fn barrier(socp: &SocpAllocator, w: &Wrench, problem: Problem<'_>) -> Vars {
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
    let vp = *fast.preferred();
    let vp_d = DVector::from_column_slice(vp.as_slice());
    let b4d = DMatrix::from_fn(4, VARS, |r, c| b4[(r, c)]);
    let wd = DVector::from_column_slice(w.as_slice());
    // Stage 1: its weights; stage 2: no wrench term (it is held exactly,
    // below), unit effort.
    let (q, eps) = match problem {
        Problem::Penalised => (socp.settings().weights, socp.settings().effort),
        Problem::Exact(_) => ([0.0; 4], 1.0),
    };
    let qd = DMatrix::from_diagonal(&DVector::from_column_slice(&q));
    // Everything in residual form (r = B₄v − w, v − v_p): expanding vᵀHv + cᵀv
    // would cancel ~1e5 down to ~1e-3 and hide the last digits.
    let hess_f = (b4d.transpose() * &qd * &b4d + DMatrix::identity(VARS, VARS) * eps) * 2.0;
    let grad_f = |v: &DVector<f64>| (b4d.transpose() * (&qd * (&b4d * v - &wd))) * 2.0 + (v - &vp_d) * (2.0 * eps);
    let f = |v: &DVector<f64>| {
        let r = &b4d * v - &wd;
        (0..4).map(|k| q[k] * r[k] * r[k]).sum::<f64>() + eps * (v - &vp_d).norm_squared()
    };
    // Stage 2 also holds B₄v = w: only the null space of B₄Z is left.
    let (start, z) = match problem {
        Problem::Penalised => (vp_d.clone(), z),
        Problem::Exact(v0) => {
            let n = null_space(&(&b4d * &z));
            (DVector::from_column_slice(v0.as_slice()), &z * n)
        }
    };
    let to_v = |u: &DVector<f64>| &start + &z * u;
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
    let mut u = DVector::<f64>::zeros(z.ncols());
    // Start where the barrier and t·f weigh alike, so the first centring
    // step does not press the iterate against a limit.
    let mut t = m / (1.0 + f(&start));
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

/// 1 + max |w|: the scale the exactness of a delivery is measured against.
fn scale(w: &Wrench) -> f64 {
    1.0 + w.amax()
}

/// Wrenches deliverable by construction: the wrench of a random point inside
/// the limits (Σ Y_i = 0, the failed rotor at zero). With `edges`, some
/// rotors sit exactly on a limit (T_min, the tilt limit, T_max); without, the
/// point is at least 1e-3 N inside every limit (the barrier method starts
/// there). Returns each wrench with the point.
fn deliverable(n: usize, seed: u64, failed: Option<usize>, edges: bool) -> Vec<(Wrench, Vars)> {
    let fast = FastAllocator::new(
        Effectiveness::from_params(&Params::default()).unwrap(),
        Limits::from_params(&Params::default()).unwrap(),
        failed,
    )
    .unwrap();
    let lim = *fast.limits();
    let tan = lim.tan_tilt();
    let mut s = seed;
    let mut next = move || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let working: Vec<usize> = (0..ROTORS).filter(|&i| Some(i) != failed).collect();
    let margin = 1e-3;
    let mut out = vec![];
    while out.len() < n {
        let mut v = Vars::zeros();
        for &i in &working {
            let x = lim.t_min + margin + (lim.t_max - lim.t_min - 2.0 * margin) * next();
            let ymax = (tan * x).min((lim.t_max * lim.t_max - x * x).max(0.0).sqrt()) - margin;
            v[i] = x;
            v[ROTORS + i] = ymax.max(0.0) * (2.0 * next() - 1.0);
            if edges {
                match (next() * 8.0) as u32 {
                    0 => v[i] = lim.t_min,
                    1 => v[ROTORS + i] = tan * v[i],
                    2 => {
                        let r = v[i].hypot(v[ROTORS + i]);
                        v[i] *= lim.t_max / r;
                        v[ROTORS + i] *= lim.t_max / r;
                    }
                    _ => {}
                }
            }
        }
        // Σ Y = 0: the last working rotor takes up the rest, if it can.
        let last = *working.last().unwrap();
        v[ROTORS + last] = -working[..working.len() - 1].iter().map(|&i| v[ROTORS + i]).sum::<f64>();
        let inside = working.iter().all(|&i| {
            let (x, y) = (v[i], v[ROTORS + i]);
            let need = if edges { 0.0 } else { margin };
            x - lim.t_min >= need && tan * x - y.abs() >= need && lim.t_max - x.hypot(y) >= need
        });
        if inside && fast.violation(&v) <= 1e-12 {
            out.push((fast.effectiveness().wrench(&v), v));
        }
    }
    out
}

/// The Q-weighted wrench error of the SOCP's stage 1 and the effort ‖v − v_p‖².
fn error_and_effort(socp: &SocpAllocator, a: &Allocation) -> (f64, f64) {
    let q = socp.settings().weights;
    let e = (0..4).map(|k| q[k] * a.undelivered[k] * a.undelivered[k]).sum();
    (e, (a.v - socp.fast().preferred()).norm_squared())
}

#[test]
fn hover_is_delivered_exactly_inside_the_limits() {
    let mut socp = SocpAllocator::new(&Params::default(), None, settings()).unwrap();
    let w = Wrench::new(HOVER, 0.0, 0.0, 0.0);
    let a = socp.allocate(&w).unwrap();
    assert_eq!(a.status, AllocStatus::Solved);
    assert_inside_limits(&socp, &a.v);
    assert!(a.undelivered.amax() <= 1e-9 * scale(&w), "{:?}", a.undelivered);
}

#[test]
fn every_deliverable_wrench_is_delivered_exactly_with_the_least_effort() {
    for failed in [None, Some(0), Some(1), Some(2), Some(3)] {
        let mut socp = SocpAllocator::new(&Params::default(), failed, settings()).unwrap();
        let fast = *socp.fast();
        let mut worst = 0.0f64;
        // On and near the limits: delivered exactly, never worse than fast.
        for (w, _) in deliverable(300, 17 + failed.map_or(0, |i| i as u64 + 1), failed, true) {
            let a = socp.allocate(&w).unwrap();
            assert_inside_limits(&socp, &a.v);
            let miss = a.undelivered.amax() / scale(&w);
            worst = worst.max(miss);
            assert!(miss <= 1e-9, "failed {failed:?} {w:?}: missed by {miss:e} ({:?}), {:?}", a.status, socp.info());
            assert_eq!(a.status, AllocStatus::Solved, "failed {failed:?} {w:?}");
            let f = fast.allocate(&w).unwrap();
            if f.undelivered.amax() <= 1e-9 * scale(&w) {
                let (ea, ef) = (error_and_effort(&socp, &a).1, error_and_effort(&socp, &f).1);
                assert!(ea <= ef + 1e-9 * (1.0 + ef), "failed {failed:?} {w:?}: effort {ea} > fast's {ef}");
            }
        }
        // Inside: the least effort, as the barrier method finds it.
        for (w, v0) in deliverable(40, 5 + failed.map_or(0, |i| i as u64 + 1), failed, false) {
            let a = socp.allocate(&w).unwrap();
            let reference = barrier(&socp, &w, Problem::Exact(&v0));
            let diff = (a.v - reference).amax();
            assert!(diff < 1e-6, "failed {failed:?} {w:?}: differs from the least-effort point by {diff:e}");
        }
        println!("failed {failed:?}: worst relative miss of a deliverable wrench {worst:.1e}");
    }
}

#[test]
fn where_the_wrench_is_not_deliverable_stage_1_matches_an_independent_barrier_solution() {
    // Every rotor configuration: a failed rotor is substituted out of the
    // problem clarabel solves, which must stay the same problem.
    for failed in [None, Some(0), Some(1), Some(2), Some(3)] {
        let mut socp = SocpAllocator::new(&Params::default(), failed, settings()).unwrap();
        // Near hover and far into saturation.
        let mut ws = wrenches(25, 1, [10.0, 3.0, 3.0, 1.5]);
        ws.extend(wrenches(25, 2, [40.0, 20.0, 20.0, 8.0]));
        let (mut worst, mut worst_cmd, mut compared) = (0.0f64, 0.0f64, 0);
        for w in &ws {
            let a = socp.allocate(w).unwrap();
            assert_ne!(a.status, AllocStatus::Fallback, "{w:?}: {:?}", socp.info());
            assert_inside_limits(&socp, &a.v);
            if a.status == AllocStatus::Solved {
                // Stage 2's answer (checked above): delivered exactly.
                assert!(a.undelivered.amax() <= 1e-9 * scale(w), "{w:?}: {:?}", a.undelivered);
                continue;
            }
            compared += 1;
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
        assert!(compared >= 10, "failed {failed:?}: only {compared} saturated wrenches");
        println!("failed {failed:?}: worst |socp - barrier| components {worst:.2e} N, thrusts/tilts {worst_cmd:.2e}");
    }
}

#[test]
fn socp_is_never_worse_than_the_fast_allocator() {
    let params = Params::default();
    for failed in [None, Some(0)] {
        let mut socp = SocpAllocator::new(&params, failed, settings()).unwrap();
        let fast = *socp.fast();
        let mut ws = wrenches(400, 3, [15.0, 6.0, 6.0, 3.0]);
        ws.extend(wrenches(200, 4, [40.0, 20.0, 20.0, 8.0]));
        for w in ws {
            let s = socp.allocate(&w).unwrap();
            let f = fast.allocate(&w).unwrap();
            let exact = |a: &Allocation| a.undelivered.amax() <= 1e-9 * scale(&w);
            if exact(&s) {
                // Then the SOCP delivers it; where fast does too, with no more effort.
                if exact(&f) {
                    let (es, ef) = (error_and_effort(&socp, &s).1, error_and_effort(&socp, &f).1);
                    assert!(es <= ef + 1e-9 * (1.0 + ef), "failed {failed:?} {w:?}: effort {es} > fast {ef}");
                }
            } else {
                // What the SOCP does not deliver, neither does fast, and on
                // stage 1's objective the SOCP is no worse.
                assert!(!exact(&f), "failed {failed:?} {w:?}: fast delivers what the socp does not");
                let (js, jf) = (socp.objective(&s.v, &w), socp.objective(&f.v, &w));
                assert!(js <= jf + 1e-7 * (1.0 + jf), "failed {failed:?} {w:?}: socp {js} > fast {jf}");
            }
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
    let mut socp = SocpAllocator::new(&Params::default(), None, settings()).unwrap();
    let e = socp.allocate(&Wrench::new(HOVER, f64::NAN, 0.0, 0.0)).unwrap_err();
    assert!(matches!(e, Error::Invalid { arg: "wrench", index: Some(1), .. }), "{e}");
    let mut any = AnyAllocator::new(AllocatorKind::Fast, &Params::default()).unwrap();
    let e = any.allocate(&Wrench::new(HOVER, 0.0, 0.0, f64::INFINITY)).unwrap_err();
    assert!(matches!(e, Error::Invalid { arg: "wrench", index: Some(3), .. }), "{e}");
    for kind in AllocatorKind::ALL {
        let mut a = AnyAllocator::new(kind, &Params::default()).unwrap();
        let e = a.set_failed(Some(4)).unwrap_err();
        assert!(matches!(e, Error::OutOfRange { arg: "failed_rotor", value: 4, .. }), "{kind:?}: {e}");
    }
    let p = Params { rotor_speed_min: 950.0, ..Params::default() };
    let e = SocpAllocator::new(&p, None, settings()).unwrap_err();
    assert_eq!(e.arg(), "rotor_speed_min", "{e}");
    let e = SocpAllocator::new(&Params::default(), None, SocpSettings { effort: -1.0, ..SocpSettings::default() })
        .unwrap_err();
    assert_eq!(e.arg(), "effort");
    // After all that, the solver still answers.
    let a = socp.allocate(&Wrench::new(HOVER, 1.0, 0.0, 0.0)).unwrap();
    assert_eq!(a.status, AllocStatus::Solved);
}

#[test]
fn allocators_are_named_fast_and_socp() {
    for kind in AllocatorKind::ALL {
        assert_eq!(AllocatorKind::from_name(kind.name()), Some(kind));
        assert_eq!(AnyAllocator::new(kind, &Params::default()).unwrap().kind(), kind);
    }
    assert_eq!(AllocatorKind::from_name("lp"), None);
    assert_eq!(AllocatorKind::from_name("Fast"), None);
}

#[test]
fn an_allocator_on_the_nominal_plant_is_an_error_naming_allocator() {
    let (p, s) = (Params::default(), Scenario::new(ScenarioKind::Step));
    for kind in AllocatorKind::ALL {
        let e = plant(PlantKind::Nominal, Some(kind), &p, &s).unwrap_err();
        assert_eq!(e.arg(), "allocator", "{e}");
    }
    assert_eq!(plant(PlantKind::Nominal, None, &p, &s).unwrap().kind(), PlantKind::Nominal);
}

/// A PD attitude law on the plant's true state, towards (0.2, −0.1, 0.1) rad,
/// for `steps` of 1 ms: the plant's attitudes and the allocation statuses.
fn fly<P: Plant>(mut plant: P, steps: usize) -> (Vec<State>, Vec<AllocStatus>) {
    let target = [0.2, -0.1, 0.1];
    let (mut states, mut statuses) = (vec![], vec![]);
    for k in 0..steps {
        let x = plant.attitude();
        let u = Vec3::from_fn(|c, _| 4.0 * (target[c] - x[2 * c]) - 1.5 * x[2 * c + 1]);
        plant.step(k as f64 * 1e-3, &u, 1e-3, &qtra_core::scenario::CALM);
        states.push(plant.attitude());
        statuses.push(plant.actuators().unwrap().status);
    }
    (states, statuses)
}

#[test]
fn the_rigid_body_flies_either_allocator_and_fast_is_the_default() {
    let (p, s) = (Params::default(), Scenario::new(ScenarioKind::Step));
    let (today, _) = fly(AnyPlant::new(PlantKind::RigidBody, &p, &s).unwrap(), 2000);
    for allocator in [None, Some(AllocatorKind::Fast)] {
        let (x, _) = fly(plant(PlantKind::RigidBody, allocator, &p, &s).unwrap(), 2000);
        let bits = |x: &[State]| x.iter().flat_map(|s| s.iter().map(|v| v.to_bits())).collect::<Vec<_>>();
        assert_eq!(bits(&x), bits(&today), "{allocator:?} is not today's fast allocator, bit for bit");
    }
    let (x, statuses) = fly(plant(PlantKind::RigidBody, Some(AllocatorKind::Socp), &p, &s).unwrap(), 2000);
    assert!(!statuses.contains(&AllocStatus::Fallback), "the socp fell back");
    // The same law settles to the same attitude through either allocator.
    let (end, end_fast) = (x.last().unwrap(), today.last().unwrap());
    assert!((end - end_fast).amax() < 1e-3, "{end:?} vs {end_fast:?}");
    assert!((end[0] - 0.2).abs() < 1e-2, "{end:?}");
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
