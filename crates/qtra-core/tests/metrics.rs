//! The streaming metrics of `docs/MODEL.md` §7 against closed forms.

use approx::assert_relative_eq;
use qtra_core::closed_loop::{Sample, Sink};
use qtra_core::controller::Status;
use qtra_core::prelude::*;
use qtra_core::scenario::RefSample;

/// Feeds a synthetic run: angle x(t) on every channel, reference `a`, torque u(k).
fn feed(a: f64, h: f64, n: usize, x: impl Fn(f64) -> f64, u: impl Fn(usize) -> f64) -> Metrics {
    let mut scenario = Scenario::new(ScenarioKind::Step);
    scenario.reference = qtra_core::scenario::Reference::Step { target: Vec3::repeat(a) };
    let mut acc = MetricsAccumulator::new(&scenario, h, n);
    for k in 0..n {
        let t = k as f64 * h;
        let v = x(t);
        let sample = Sample {
            k,
            t,
            x: State::from([v, 0.0, v, 0.0, v, 0.0]),
            y: State::zeros(),
            reference: RefSample { r: Vec3::repeat(a), ..RefSample::default() },
            u: Vec3::repeat(u(k)),
            status: Status::EMPTY,
            saturated: [k % 4 == 0, false, false],
            actuators: None,
        };
        acc.record(&sample);
    }
    acc.finish()
}

#[test]
fn first_order_response_matches_closed_forms() {
    let (a, tau, h, n) = (0.05, 0.3, 1e-4, 100_000); // 10 s
    let m = feed(a, h, n, |t| a * (1.0 - (-t / tau).exp()), |_| 1.0);
    let g = |name: &str| m.get(name).unwrap()[0];
    // Rise 10–90 %: τ ln 9; settling into ±2 %: τ ln 50; no overshoot.
    assert_relative_eq!(g("rise_time"), tau * 9f64.ln(), epsilon = 2.0 * h);
    assert_relative_eq!(g("settling_time"), tau * 50f64.ln(), epsilon = 2.0 * h);
    assert_eq!(g("overshoot"), 0.0);
    // ∫|e| = aτ, ∫e² = a²τ/2, ∫t|e| = aτ² (tails beyond 10 s negligible).
    assert_relative_eq!(g("iae"), a * tau, max_relative = 1e-3);
    assert_relative_eq!(g("ise"), a * a * tau / 2.0, max_relative = 1e-3);
    assert_relative_eq!(g("itae"), a * tau * tau, max_relative = 1e-3);
    assert_relative_eq!(g("rms_error"), (a * a * tau / 2.0 / 10.0).sqrt(), max_relative = 1e-3);
    assert!(g("steady_state_error") < 1e-12);
    // max over t ≥ 1 s of |e| is e(1) = a e^{−1/τ}; max |r| = a.
    assert_relative_eq!(g("max_tracking_error_pct"), 100.0 * (-1.0 / tau).exp(), max_relative = 1e-3);
    // Constant u = 1: effort = T, no variation.
    assert_relative_eq!(g("control_effort"), 10.0, max_relative = 1e-9);
    assert_eq!(g("chattering"), 0.0);
    assert_relative_eq!(m.get("saturation_fraction").unwrap()[0], 0.25, epsilon = 1e-9);
    assert_eq!(m.get("saturation_fraction").unwrap()[1], 0.0);
}

#[test]
fn overshoot_settling_and_chattering_of_a_ringing_response() {
    let (a, h, n) = (0.1, 1e-3, 5_000); // 5 s
                                        // Under-damped: x = a(1 − e^{−t}cos(5t)); peaks above a.
    let m = feed(a, h, n, |t| a * (1.0 - (-t).exp() * (5.0 * t).cos()), |k| if k % 2 == 0 { 1.0 } else { -1.0 });
    let g = |name: &str| m.get(name).unwrap()[1];
    // First peak of e^{−t}cos 5t below zero: the overshoot is the largest lead.
    let peak = (0..n).map(|k| -(-(k as f64 * h)).exp() * (5.0 * k as f64 * h).cos()).fold(f64::MIN, f64::max);
    assert_relative_eq!(g("overshoot"), 100.0 * peak, max_relative = 1e-9);
    // Last exit of the ±2 % band happens when e^{−t} ≈ 0.02, t ≈ 3.9 s.
    let s = g("settling_time");
    assert!(s > 3.0 && s < 3.95, "settling {s}");
    // u alternates ±1: |Δu| = 2 per step, (n − 1) steps over T = 5 s.
    assert_relative_eq!(g("chattering"), 2.0 * (n - 1) as f64 / 5.0, max_relative = 1e-12);
}

#[test]
fn response_that_never_settles_reports_nan() {
    let m = feed(0.1, 1e-3, 1000, |_| 0.0, |_| 0.0);
    assert!(m.get("settling_time").unwrap()[0].is_nan());
    assert!(m.get("rise_time").unwrap()[0].is_nan());
}
