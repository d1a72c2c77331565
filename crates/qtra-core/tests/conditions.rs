//! Each law's declared stability conditions (`docs/MODEL.md` §5): what they
//! say at gain sets on either side of them, and the assumptions of the
//! paper's cases worked by hand.

use qtra_core::controller::{Assumptions, Condition, ParamSet};
use qtra_core::prelude::*;

fn conditions(g: &impl ParamSet, a: &Assumptions) -> Vec<Condition> {
    let mut v = Vec::new();
    g.conditions(a, &mut |c| v.push(c));
    v
}

fn paper() -> Assumptions {
    Assumptions::paper_cases(&Params::default())
}

#[test]
fn the_paper_cases_bounds_are_case_3s_disturbance_and_mismatch() {
    let a = paper();
    // |a| + |b| of Ψ, plus (1 − 1/1.1) of the torque-limited acceleration
    // u_max/I of Table 1 (12/4.568, 12/3.109, 4/2.796 rad/s²).
    let mismatch = 0.1 / 1.1;
    let want = [0.8 + mismatch * 12.0 / 4.568, 0.8 + mismatch * 12.0 / 3.109, 0.5 + mismatch * 4.0 / 2.796];
    for (got, want) in a.disturbance.iter().zip(want) {
        assert!((got - want).abs() < 1e-12, "{:?}", a.disturbance);
    }
    // L = |a|·ω = (0.5, 0.5, 0.3)·π.
    let pi = std::f64::consts::PI;
    assert!((a.disturbance_rate - Vec3::new(0.5 * pi, 0.5 * pi, 0.3 * pi)).amax() < 1e-12);
}

#[test]
fn smc_and_smc_sat_need_eta_above_the_disturbance_bound() {
    let a = paper();
    let d = a.disturbance;
    let above = SmcGains { c: Vec3::repeat(5.0), eta: d * 1.01 };
    assert!(above.conformance(&a).0);
    let mut below = above;
    below.eta[2] = 0.99 * d[2];
    let cs = conditions(&below, &a);
    assert_eq!(cs.len(), 3);
    assert_eq!(cs.iter().filter(|c| !c.holds()).map(|c| c.channel).collect::<Vec<_>>(), vec![2]);
    assert!((below.conformance(&a).1 - 0.01).abs() < 1e-12);
    let sat = SmcSatGains { c: Vec3::repeat(5.0), eta: d * 0.5, phi: Vec3::repeat(0.01) };
    assert_eq!(conditions(&sat, &a).iter().filter(|c| !c.holds()).count(), 3);
    // On the surface exactly at the bound: strict, so it fails.
    assert!(!SmcGains { c: Vec3::repeat(5.0), eta: d }.conformance(&a).0);
}

#[test]
fn stsmc_follows_levants_conditions() {
    let a = Assumptions { disturbance: Vec3::zeros(), disturbance_rate: Vec3::repeat(1.0) };
    // L = 1, k2 = 3: k1² ≥ 4·1·4/2 = 8.
    let ok = StsmcGains { c: Vec3::repeat(5.0), k1: Vec3::repeat(8f64.sqrt() + 1e-9), k2: Vec3::repeat(3.0) };
    assert!(ok.conformance(&a).0);
    let at = StsmcGains { k1: Vec3::repeat(8f64.sqrt()), ..ok };
    let cs = conditions(&at, &a);
    assert!(cs.iter().all(|c| c.holds() || (c.lhs - c.rhs).abs() < 1e-12), "non-strict at the boundary");
    // k1² ≥ …, not >: on the boundary itself (lhs = rhs = 8) it holds, where
    // a strict condition would not.
    let k1 = cs.into_iter().find(|c| c.name.starts_with("k1")).unwrap();
    assert_eq!(k1.rhs, 8.0);
    let boundary = qtra_core::controller::Condition { lhs: k1.rhs, ..k1 };
    assert!(!boundary.strict && boundary.holds() && boundary.violation() == 0.0);
    assert!(!qtra_core::controller::Condition { strict: true, ..boundary }.holds());
    let low = StsmcGains { k1: Vec3::repeat(2.0), ..ok };
    assert_eq!(conditions(&low, &a).iter().filter(|c| !c.holds()).count(), 3);
    // k2 ≤ L: no k1 is enough.
    let weak = StsmcGains { k1: Vec3::repeat(1e6), k2: Vec3::repeat(1.0), ..ok };
    let cs = conditions(&weak, &a);
    assert!(cs.iter().filter(|c| c.name.starts_with("k1")).all(|c| c.rhs.is_infinite() && !c.holds()));
    assert!(weak.conformance(&a).1.is_infinite());
}

#[test]
fn dipid_needs_a_hurwitz_cubic() {
    let a = paper();
    let g = DipidGains {
        kp: Vec3::repeat(100.0),
        ki: Vec3::repeat(50.0),
        kd: Vec3::repeat(20.0),
        i_max: Vec3::repeat(0.5),
    };
    assert!(g.conformance(&a).0);
    // kd·kp = 2000 < ki = 3000: the cubic has roots in the right half plane.
    let unstable = DipidGains { ki: Vec3::new(3000.0, 50.0, 50.0), ..g };
    let failed: Vec<_> = conditions(&unstable, &a).into_iter().filter(|c| !c.holds()).collect();
    assert_eq!(failed.len(), 1);
    assert_eq!((failed[0].name, failed[0].channel), ("k_d·k_p > k_i", 0));
    // …which the linear loop shows: λ³ + 20λ² + 100λ + 3000 has the roots
    // −21.746 and 0.8728 ± 11.713i (numpy.roots), a growing oscillation.
    let cubic = |re: f64, im: f64| {
        let (mut r, mut i) = (1.0, 0.0); // Horner in complex arithmetic
        for c in [20.0, 100.0, 3000.0] {
            (r, i) = (r * re - i * im + c, r * im + i * re);
        }
        (r * r + i * i).sqrt()
    };
    assert!(cubic(0.872_797_05, 11.713_121_11) < 1e-5);
    assert!(cubic(-21.745_594_1, 0.0) < 1e-5);
    let no_integral = DipidGains { ki: Vec3::zeros(), ..g };
    assert_eq!(conditions(&no_integral, &a).iter().filter(|c| !c.holds()).count(), 3);
}

#[test]
fn cnnsmc_keeps_its_network_below_the_switching_gain() {
    let a = paper();
    let d = CnnsmcGains::<4>::default(); // W_max = η/H exactly
    assert!(d.conformance(&a).0);
    let big = CnnsmcGains::<4> { w_max: Vec3::new(1.0, 0.5, 0.5), ..d };
    let cs = conditions(&big, &a);
    assert_eq!(cs.iter().filter(|c| !c.holds()).map(|c| c.channel).collect::<Vec<_>>(), vec![0]);
    assert_eq!(cs[0].rhs, 4.0);
    // An 8-unit network counts 8 units.
    let wide = CnnsmcGains::<8>::default();
    assert!(conditions(&wide, &a).iter().all(|c| c.rhs == 8.0 * wide.w_max[c.channel] && c.holds()));
}

#[test]
fn annsmc_bounds_must_let_the_switching_term_dominate() {
    let a = paper();
    let d = AnnsmcGains::<4>::default();
    assert!(d.conformance(&a).0);
    let timid = AnnsmcGains::<4> { mu_max: Vec3::repeat(0.32), ..d }; // 0.64: below roll's and pitch's D
    let failed: Vec<_> = conditions(&timid, &a).into_iter().filter(|c| !c.holds()).collect();
    assert!(failed.iter().all(|c| c.name == "μ_max·η > D"));
    assert_eq!(failed.iter().map(|c| c.channel).collect::<Vec<_>>(), vec![0, 1], "yaw's D is 0.630 < 0.64");
    let small_net = AnnsmcGains::<4> { w_max: Vec3::repeat(0.1), weights: [[0.1; 4]; 3], ..d }; // 4·0.1·2 = 0.8
    let failed: Vec<_> = conditions(&small_net, &a).into_iter().filter(|c| !c.holds()).collect();
    assert_eq!(failed.iter().map(|c| c.channel).collect::<Vec<_>>(), vec![0, 1]);
}

#[test]
fn any_gains_forward_their_laws_conditions() {
    let a = paper();
    for kind in ControllerKind::ALL {
        let g = AnyGains::default_for(kind);
        let direct = conditions(&g, &a);
        assert!(!direct.is_empty(), "{} declares none", kind.name());
        let names: Vec<_> = direct.iter().map(|c| c.source).collect();
        assert!(names.iter().all(|s| !s.is_empty()));
    }
    let nan = AnyGains::Smc(SmcGains { c: Vec3::repeat(5.0), eta: Vec3::new(f64::NAN, 2.0, 2.0) });
    assert_eq!(nan.conformance(&a), (false, f64::INFINITY));
}
