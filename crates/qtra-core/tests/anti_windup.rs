//! `Controller::set_saturation` keeps its promise: every law with an
//! integrating state stops integrating it in the direction that would push
//! further into a reported actuator shortfall, and integrates as before
//! otherwise.

use qtra_core::model::interleave;
use qtra_core::prelude::*;

const H: f64 = 1e-3;

/// Below the reference on every channel: e < 0, ė = 0, so s = c·e < 0, and
/// every law commands a positive torque.
fn below() -> (State, RefSample) {
    let r = RefSample { r: Vec3::repeat(0.05), ..Default::default() };
    (interleave(&Vec3::zeros(), &Vec3::zeros()), r)
}

fn short_upward_on_roll<C: Controller>(c: &mut C) {
    c.set_saturation([true, false, false], [false; 3]);
}

#[test]
fn stsmc_v_does_not_rise_while_roll_is_short_upward() {
    let (y, r) = below();
    let mut c = Stsmc::new(StsmcGains::default(), &Inertia::default()).unwrap();
    short_upward_on_roll(&mut c);
    for _ in 0..100 {
        c.update(&y, &r, H);
    }
    c.update(&y, &r, H);
    let v = c.status().integrator;
    // sgn(s) = −1: v̇ = +k2 would raise u; held on roll, free elsewhere.
    assert_eq!(v[0], 0.0);
    assert!((v[1] - 100.0 * 2.2 * H).abs() < 1e-12, "{v:?}");
    // Short the other way: it integrates.
    c.set_saturation([false; 3], [true, false, false]);
    c.update(&y, &r, H);
    c.update(&y, &r, H);
    assert!(c.status().integrator[0] > 0.0);
    c.reset();
    c.update(&y, &r, H);
    c.update(&y, &r, H);
    assert!(c.status().integrator[0] > 0.0, "reset forgets the shortfall");
}

#[test]
fn cnnsmc_weights_hold_while_roll_is_short_upward() {
    let (y, r) = below();
    let g = CnnsmcGains::<4>::default();
    let mut c = Cnnsmc::<4>::new(g, &Inertia::default()).unwrap();
    short_upward_on_roll(&mut c);
    for _ in 0..50 {
        c.update(&y, &r, H);
    }
    assert_eq!(c.network(0).weights, g.weights[0]);
    assert_ne!(c.network(1).weights, g.weights[1]);
    // s < 0 on pitch made ℜ̂ fall, which raises u: on roll that is held.
    assert!(c.network(1).weights.iter().any(|w| *w < 0.0));
}

#[test]
fn annsmc_mu_does_not_grow_while_roll_is_short_upward() {
    let (y, r) = below();
    // Far from the surface μ* ≈ λ|s|/η is above μ_N: the adaptation raises μ_N.
    let mut free = Annsmc::<4>::new(AnnsmcGains::default(), &Inertia::default()).unwrap();
    let mut held = free.clone();
    short_upward_on_roll(&mut held);
    let (mut mu_free, mut mu_held) = (Vec3::zeros(), Vec3::zeros());
    for k in 0..200 {
        free.update(&y, &r, H);
        held.update(&y, &r, H);
        if k == 0 {
            (mu_free, mu_held) = (free.status().mu, held.status().mu);
        }
    }
    let (end_free, end_held) = (free.status().mu, held.status().mu);
    assert!(end_free[0] > mu_free[0] + 0.1, "{mu_free:?} → {end_free:?}");
    assert!(end_held[0] <= mu_held[0] + 1e-12, "{mu_held:?} → {end_held:?}");
    assert_eq!(end_held[1], end_free[1]);
}

#[test]
fn dipid_integral_does_not_fall_while_roll_is_short_upward() {
    let (y, r) = below();
    let mut c = Dipid::new(DipidGains::default(), &Inertia::default()).unwrap();
    short_upward_on_roll(&mut c);
    for _ in 0..10 {
        c.update(&y, &r, H);
    }
    let i = c.status().integrator;
    // e < 0 makes I fall, which raises u.
    assert_eq!(i[0], 0.0);
    assert!(i[1] < 0.0);
}
