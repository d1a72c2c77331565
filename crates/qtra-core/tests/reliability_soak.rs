//! Soak on the rigid-body plant (issue 9): one simulated hour at 1 kHz
//! (3.6 million steps) per controller on the noisy, disturbed case flown
//! through the allocation and the lagged rotors and servos. States finite,
//! integrators and adaptive quantities bounded, the attitude still held,
//! zero allocations during the loop and the resident memory flat.
//!
//! The nominal plant's hour is in `zero_alloc.rs`; this is its own binary
//! because each installs the counting allocator (one `#[global_allocator]`
//! per test binary).
//!
//! The rigid body costs 3–30 µs a step (the sgn laws chatter the allocator
//! into its desaturation path), so the full hour of all six controllers is
//! minutes of CPU: `cargo test -p qtra-core --release --test reliability_soak -- --ignored`.
//! The default run soaks five simulated minutes per controller.

use std::time::Instant;

use qtra_core::prelude::*;
use qtra_testkit::{assert_allocates_nothing, CountingAllocator};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Resident set size of this process, kB (Linux; `None` elsewhere).
fn rss_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

#[test]
#[ignore = "minutes of CPU; the figures are in the issue-9 report"]
fn every_controller_holds_the_rigid_body_for_an_hour_without_allocating() {
    soak(3600.0);
}

#[test]
fn every_controller_holds_the_rigid_body_for_five_minutes_without_allocating() {
    soak(300.0);
}

fn soak(seconds: f64) {
    let params = Params::default();
    let mut scenario = Scenario::new(ScenarioKind::Disturbance);
    scenario.noise = Scenario::new(ScenarioKind::Noise).noise;
    let config = SimConfig { duration: seconds, seed: 13, ..SimConfig::default() };
    let steps = (seconds * 1000.0).round() as usize;
    for kind in ControllerKind::ALL {
        let controller = AnyGains::default_for(kind).build(&params.inertia).unwrap();
        let plant = RigidBodyPlant::new(&params, &scenario).unwrap();
        let mut sim = Simulation::new(controller, plant, scenario, &params, config).unwrap();
        assert_eq!(sim.steps(), steps);
        let (mut finite, mut worst_late_error, mut worst_status, mut worst_speed) = (true, 0.0f64, 0.0f64, 0.0f64);
        let (mut first_minute_rss, mut saturated_steps) = (None, 0usize);
        let (rss_before, start) = (rss_kb(), Instant::now());
        // Counted outside the sink so that reading /proc (which allocates)
        // happens between two slices of the run, never inside one.
        while sim.done() < sim.steps() {
            let slice = (sim.done() + 60_000).min(sim.steps());
            let what = format!("{} during the soak", kind.name());
            assert_allocates_nothing(&what, || {
                while sim.done() < slice {
                    let s = sim.step().unwrap();
                    finite &= s.x.iter().all(|v| v.is_finite()) && s.u.iter().all(|v| v.is_finite());
                    let st = &s.status;
                    for v in st.integrator.iter().chain(st.mu.iter()).chain(st.sliding.iter()) {
                        if v.is_finite() {
                            worst_status = worst_status.max(v.abs());
                        }
                    }
                    if let Some(a) = &s.actuators {
                        finite &= a.rotor_speed.iter().chain(a.tilt.iter()).all(|v| v.is_finite());
                        worst_speed = a.rotor_speed.iter().fold(worst_speed, |m, v| m.max(*v));
                        saturated_steps += (a.status != AllocStatus::Solved) as usize;
                    }
                    if s.t > 10.0 {
                        for ch in 0..3 {
                            worst_late_error = worst_late_error.max((s.x[2 * ch] - s.reference.r[ch]).abs());
                        }
                    }
                }
            });
            if first_minute_rss.is_none() {
                first_minute_rss = rss_kb();
            }
        }
        let wall = start.elapsed().as_secs_f64();
        let rss_after = rss_kb();
        eprintln!(
            "soak rigid_body {}: {steps} steps in {wall:.1} s ({:.2} us/step), worst |e| after 10 s {:.4} deg, \
             worst status {worst_status:.3}, max rotor speed {worst_speed:.1} rad/s, non-solved allocations {saturated_steps}, \
             RSS kB before/after 1 min/end {:?}/{:?}/{:?}",
            kind.name(),
            1e6 * wall / steps as f64,
            worst_late_error.to_degrees(),
            rss_before,
            first_minute_rss,
            rss_after
        );
        assert!(finite, "{}: non-finite state, torque or actuator", kind.name());
        assert!(worst_status < 1e3, "{}: status grew to {worst_status}", kind.name());
        assert!(worst_speed <= params.rotor_speed_max + 1e-9, "{}: rotor beyond its range", kind.name());
        assert!(worst_late_error < 1f64.to_radians(), "{}: error {worst_late_error} rad", kind.name());
        // Memory flat: no growth from the first simulated minute to the end
        // beyond a page-table's worth of noise.
        if let (Some(a), Some(b)) = (first_minute_rss, rss_after) {
            assert!(b <= a + 256, "{}: RSS grew from {a} kB to {b} kB", kind.name());
        }
    }
}
