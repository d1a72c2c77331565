//! Invariants of the nominal model and the integrator (`docs/MODEL.md` §2, §4).

use approx::assert_relative_eq;
use proptest::prelude::*;
use qtra_core::integrate::{rk4_step, Dynamics};
use qtra_core::model::{rates, AttitudeDynamics};
use qtra_core::nalgebra::SVector;
use qtra_core::prelude::*;

proptest! {
    /// f = −I⁻¹(ω × Iω) equals the written-out Stevens & Lewis form.
    #[test]
    fn matrix_form_of_f_equals_written_out_form(
        p in -20.0..20.0f64, q in -20.0..20.0f64, r in -20.0..20.0f64,
        ixx in 0.5..10.0f64, iyy in 0.5..10.0f64, izz in 0.5..10.0f64, k in -0.9..0.9f64,
    ) {
        // Ixz inside the positive-definite range |Ixz| < √(Ixx·Izz).
        let inertia = Inertia { ixx, iyy, izz, ixz: k * (ixx * izz).sqrt() };
        let model = NominalModel::new(inertia);
        let w = Vec3::new(p, q, r);
        let (a, b) = (model.f(&w), model.f_written_out(&w));
        let scale = 1.0 + a.norm();
        prop_assert!((a - b).norm() <= 1e-11 * scale, "matrix {a:?} vs written {b:?}");
    }

    /// Γ is the inverse of the inertia tensor, for any positive-definite tensor.
    #[test]
    fn gamma_inverts_the_tensor(ixx in 0.5..10.0f64, iyy in 0.5..10.0f64, izz in 0.5..10.0f64, k in -0.9..0.9f64) {
        let inertia = Inertia { ixx, iyy, izz, ixz: k * (ixx * izz).sqrt() };
        let prod = inertia.gamma() * inertia.matrix();
        prop_assert!((prod - Mat3::identity()).norm() < 1e-9);
    }

    /// The derivative is finite for any finite state and torque.
    #[test]
    fn derivative_is_finite(x in prop::array::uniform6(-50.0..50.0f64), u in prop::array::uniform3(-100.0..100.0f64)) {
        let model = NominalModel::default();
        let dynamics = AttitudeDynamics { model: &model, disturbance: |_| Vec3::zeros() };
        let d = dynamics.derivative(0.0, &State::from(x), &Vec3::from(u));
        prop_assert!(d.iter().all(|v| v.is_finite()));
    }
}

/// Torque-free: kinetic energy ½ωᵀIω and |Iω| are conserved (RK4, 1 ms,
/// 10 s), to `tol` relative in the scalar `T`.
fn torque_free_motion_conserves<T: Real>(tol: f64) {
    let model = NominalModel::<T>::default();
    let dynamics = AttitudeDynamics { model: &model, disturbance: |_| Vec3Of::zeros() };
    let x0 = State::from([0.0, 0.8, 0.0, -0.5, 0.0, 1.2]);
    let mut x: StateOf<T> = x0.cast();
    let energy_momentum = |x: &StateOf<T>| {
        let w = rates(x);
        (model.kinetic_energy(&w).to_f64(), model.angular_momentum(&w).norm().to_f64())
    };
    let (e0, l0) = energy_momentum(&x);
    let h = 1e-3;
    for k in 0..10_000 {
        x = rk4_step(&dynamics, k as f64 * h, &x, &Vec3Of::zeros(), h);
    }
    let (e1, l1) = energy_momentum(&x);
    assert_relative_eq!(e1, e0, max_relative = tol);
    assert_relative_eq!(l1, l0, max_relative = tol);
    // Not trivially conserved: the rates did change (the body tumbles).
    assert!((rates(&x).map(T::to_f64) - rates(&x0)).norm() > 1e-3);
}

#[test]
fn torque_free_motion_conserves_energy_and_momentum() {
    torque_free_motion_conserves::<f64>(1e-11);
    // 10⁴ steps of f32 rounding (ε = 6e-8) as a random walk: ≈ 100·ε.
    torque_free_motion_conserves::<f32>(1e-5);
}

/// ẍ = −x, x(0) = 1: x(t) = cos t, ẋ = −sin t.
struct Oscillator;
impl<T: Real> Dynamics<2, T> for Oscillator {
    type Input = ();
    fn derivative(&self, _t: f64, x: &SVector<T, 2>, _u: &()) -> SVector<T, 2> {
        SVector::<T, 2>::new(x[1], -x[0])
    }
}

/// ẋ = cos(t) + u: exercises the stage times (x = sin t + u·t) and the held input.
struct Forced;
impl<T: Real> Dynamics<1, T> for Forced {
    type Input = T;
    fn derivative(&self, t: f64, _x: &SVector<T, 1>, u: &T) -> SVector<T, 1> {
        SVector::<T, 1>::new(T::of(t.cos()) + *u)
    }
}

fn global_error<const N: usize, T: Real, D: Dynamics<N, T>>(
    d: &D,
    u: &D::Input,
    x0: SVector<f64, N>,
    h: f64,
    t_end: f64,
    exact: SVector<f64, N>,
) -> f64 {
    let n = (t_end / h).round() as usize;
    let mut x: SVector<T, N> = x0.cast();
    for k in 0..n {
        x = rk4_step(d, k as f64 * h, &x, u, h);
    }
    (x.map(T::to_f64) - exact).norm()
}

/// RK4 is fourth order: halving h divides the global error by ≈ 16, in the
/// scalar `T`, at steps `hs` whose truncation error is well above `T`'s
/// rounding.
fn rk4_is_fourth_order<T: Real>(oscillator_hs: [f64; 3], forced_hs: [f64; 3]) {
    let t = 2.0f64;
    let exact = SVector::<f64, 2>::new(t.cos(), -t.sin());
    let x0 = SVector::<f64, 2>::new(1.0, 0.0);
    let errors: Vec<f64> =
        oscillator_hs.iter().map(|&h| global_error::<2, T, _>(&Oscillator, &(), x0, h, t, exact)).collect();
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        assert!((14.5..17.5).contains(&ratio), "error ratio {ratio} (errors {errors:?})");
    }
    let exact = SVector::<f64, 1>::new(t.sin() + 0.3 * t);
    let x0 = SVector::<f64, 1>::zeros();
    let errors: Vec<f64> =
        forced_hs.iter().map(|&h| global_error::<1, T, _>(&Forced, &T::of(0.3), x0, h, t, exact)).collect();
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        assert!((14.5..17.5).contains(&ratio), "error ratio {ratio} (errors {errors:?})");
    }
}

#[test]
fn rk4_error_shrinks_sixteenfold_when_h_halves() {
    rk4_is_fourth_order::<f64>([0.1, 0.05, 0.025], [0.2, 0.1, 0.05]);
    // f32: errors of 1e-4…1e-6, far above its 1e-7 rounding floor.
    rk4_is_fourth_order::<f32>([0.4, 0.2, 0.1], [1.0, 0.5, 0.25]);
}

/// Every controller, from rest, asked to hold zero, outputs zero and stays at zero.
#[test]
fn all_zero_case_stays_at_zero() {
    let params = Params::default();
    let mut scenario = Scenario::new(ScenarioKind::Step);
    scenario.reference = qtra_core::scenario::Reference::Step { target: Vec3::zeros() };
    for kind in ControllerKind::ALL {
        let controller = AnyGains::default_for(kind).build(&params.inertia).unwrap();
        let plant = NominalPlant::new(&params, &scenario).unwrap();
        let config = SimConfig { duration: 2.0, ..SimConfig::default() };
        let mut sim = Simulation::new(controller, plant, scenario, &params, config).unwrap();
        let mut worst: f64 = 0.0;
        sim.run(&mut |s: &Sample| {
            worst = worst.max(s.x.abs().max()).max(s.u.abs().max());
        });
        assert_eq!(worst, 0.0, "{} left zero", kind.name());
    }
}

/// Same seed, same noise; another seed, other noise.
#[test]
fn seeded_noise_is_reproducible() {
    let params = Params::default();
    let scenario = Scenario::new(ScenarioKind::Noise);
    let measured = |seed: u64| {
        let controller = AnyGains::default_for(ControllerKind::SmcSat).build(&params.inertia).unwrap();
        let plant = NominalPlant::new(&params, &scenario).unwrap();
        let config = SimConfig { duration: 0.5, seed, ..SimConfig::default() };
        qtra_core::runner::run(controller, plant, &scenario, &params, config).unwrap().measured
    };
    let (a, b, c) = (measured(3), measured(3), measured(4));
    assert_eq!(a, b);
    assert_ne!(a, c);
    // The noise is there, bounded by the clip of Case 2 (±0.01).
    let n0 = &a[..6];
    assert!(n0.iter().any(|v| *v != 0.0));
    assert!(n0.iter().all(|v| v.abs() <= 0.01));
}
