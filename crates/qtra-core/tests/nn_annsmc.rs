//! Invariants of the paper's ANNSMC (eq 22–28, `docs/MODEL.md` §5) in closed loop:
//! μ_N stays in [0, μ_max] on every step, V = ½s² decreases outside a small
//! band whenever the switching gain dominates the disturbance (eq 25–26),
//! and the adaptive factor learns what it must dominate. The paper's central
//! claim (less than half of plain SMC's chattering at equal c and η) is
//! checked with the README's figures, in `tests/readme_results.rs`.

use proptest::prelude::*;
use qtra_core::prelude::*;
use qtra_core::runner::run_metrics;
use qtra_core::scenario::{Psi, SensorNoise};

fn params() -> Params {
    Params::default()
}

/// Runs `controller` on the nominal plant through `scenario` and hands every
/// sample to `f`; returns the simulation so the controller can be inspected.
fn simulate<C: Controller>(
    controller: C,
    scenario: Scenario,
    config: SimConfig,
    mut f: impl FnMut(&Sample),
) -> Simulation<C, NominalPlant> {
    let p = params();
    let plant = NominalPlant::new(&p, &scenario).unwrap();
    let mut sim = Simulation::new(controller, plant, scenario, &p, config).unwrap();
    sim.run(&mut |s: &Sample| f(s));
    sim
}

fn annsmc(g: AnnsmcGains) -> Annsmc {
    Annsmc::new(g, &params().inertia).unwrap()
}

/// The default annsmc flies plain SMC's surface and switching gain, so the
/// chattering comparison of `tests/readme_results.rs` is at equal c and η.
#[test]
fn default_annsmc_uses_the_default_smc_surface_and_switching_gain() {
    let a = AnnsmcGains::<4>::default();
    let s = SmcGains::default();
    assert_eq!((a.c, a.eta), (s.c, s.eta));
}

/// With nothing to reject, the adaptive factor falls from its initial ~1.5
/// to the margin: the "adaptive learned upper bound" of the paper's Case 2
/// discussion, and the reason for the low chattering.
#[test]
fn mu_settles_at_the_margin_on_the_undisturbed_step() {
    let g = AnnsmcGains::default();
    let config = SimConfig::default();
    let mut last = Vec3::zeros();
    let mut count = 0.0;
    simulate(annsmc(g), Scenario::new(ScenarioKind::Step), config, |s| {
        if s.t >= config.duration - 1.0 {
            last += s.status.mu;
            count += 1.0;
        }
    });
    let mean = last / count;
    for k in 0..3 {
        assert!(mean[k] < g.margin[k] + 0.02 && mean[k] >= g.margin[k] * 0.5, "channel {k}: mean mu {}", mean[k]);
    }
}

/// A constant matched disturbance d is recovered by the residual ℜ̃, and μ_N
/// settles at |d|/η + margin (the ideal factor μ* of the default reading).
/// The step case under a constant matched disturbance d, 4 s: the final
/// residual ℜ̃ (checked to estimate d within 5 % + 0.01) and μ_N.
fn learn_constant_disturbance(g: AnnsmcGains, d: Vec3) -> Vec3 {
    let scenario = Scenario {
        disturbance: Psi { a: Vec3::zeros(), omega: 0.0, b: d, t_b: 0.0 }.into(),
        ..Scenario::new(ScenarioKind::Step)
    };
    let config = SimConfig { duration: 4.0, ..Default::default() };
    let mut mu_end = Vec3::zeros();
    let sim = simulate(annsmc(g), scenario, config, |s| mu_end = s.status.mu);
    let residual = sim.controller().residual();
    for k in 0..3 {
        assert!(
            (residual[k] - d[k]).abs() < 0.05 * d[k].abs() + 0.01,
            "channel {k}: residual {} vs {}",
            residual[k],
            d[k]
        );
    }
    mu_end
}

#[test]
fn residual_and_mu_learn_a_constant_matched_disturbance() {
    let d = Vec3::new(0.6, -0.4, 0.25);
    let g = AnnsmcGains::default();
    let mu_end = learn_constant_disturbance(g, d);
    for k in 0..3 {
        let ideal = d[k].abs() / g.eta[k] + g.margin[k];
        assert!((mu_end[k] - ideal).abs() < 0.05, "channel {k}: mu {} vs ideal {ideal}", mu_end[k]);
    }
}

/// With eq (23)'s ℜ_k fed forward (ρ = 1) the residual still estimates the
/// whole disturbance, and the switching term only covers the margin.
#[test]
fn fed_forward_residual_leaves_only_the_margin_to_the_switching_term() {
    let g = AnnsmcGains { rho: Vec3::repeat(1.0), ..Default::default() };
    let mu_end = learn_constant_disturbance(g, Vec3::new(0.6, -0.4, 0.25));
    for k in 0..3 {
        assert!((mu_end[k] - g.margin[k]).abs() < 0.03, "channel {k}: mu {} vs margin {}", mu_end[k], g.margin[k]);
    }
}

/// The filtered difference is what makes the ṡ estimate usable under the
/// paper's sensor noise: with the raw difference (τ_s = 0) the RMS error of
/// the noise case is many times larger.
#[test]
fn filtered_sliding_rate_is_needed_under_sensor_noise() {
    let p = params();
    let scenario = Scenario::new(ScenarioKind::Noise);
    let rms = |g: AnnsmcGains| {
        let plant = NominalPlant::new(&p, &scenario).unwrap();
        run_metrics(annsmc(g), plant, &scenario, &p, SimConfig::default()).unwrap().get("rms_error_after_1s").unwrap()
    };
    let filtered = rms(AnnsmcGains::default());
    let raw = rms(AnnsmcGains { tau_s: Vec3::zeros(), ..Default::default() });
    for k in 0..3 {
        assert!(raw[k] > 5.0 * filtered[k], "channel {k}: raw {} vs filtered {}", raw[k], filtered[k]);
    }
}

/// Eq (25)–(26): on the nominal plant, at every step where the switching
/// gain dominates the disturbance (μ_N·η > |ℜ| + δ over the whole step) and
/// s is outside the discrete sliding band h·(μ_N·η + |ℜ|), V = ½s² does not
/// increase. δ = 0.02 rad/s² covers the zero-order hold: within one step ė
/// and ω move, so ṡ differs from its value at t_k by about c·h·|ë|.
/// Returns the fraction of steps at which the gain dominated.
fn check_lyapunov(g: AnnsmcGains, dist: Psi) -> Result<f64, TestCaseError> {
    let scenario = Scenario { disturbance: dist.into(), ..Scenario::new(ScenarioKind::Step) };
    let config = SimConfig { duration: 5.0, ..Default::default() };
    let h = config.dt;
    let mut prev: Option<(Vec3, Vec3, Vec3)> = None; // s, mu, |ℜ| at k−1
    let mut dominated = 0usize;
    let mut steps = 0usize;
    let mut failure = None;
    simulate(annsmc(g), scenario, config, |smp| {
        let s = smp.status.sliding;
        if let Some((s_prev, mu_prev, d_prev)) = prev {
            for k in 0..3 {
                let gain = mu_prev[k] * g.eta[k];
                steps += 1;
                if gain > d_prev[k] + 0.02 {
                    dominated += 1;
                    let band = h * (gain + d_prev[k]);
                    if s_prev[k].abs() > band && s[k].abs() > s_prev[k].abs() && failure.is_none() {
                        failure = Some((smp.t, k, s_prev[k], s[k], band));
                    }
                }
            }
        }
        // The largest |ℜ| over the coming step (ℜ is monotone within 1 ms).
        let d = scenario.disturbance_at(smp.t).abs().sup(&scenario.disturbance_at(smp.t + h).abs());
        prev = Some((s, smp.status.mu, d));
    });
    if let Some((t, k, a, b, band)) = failure {
        return Err(TestCaseError::fail(format!("V rose at t={t} channel {k}: s {a} -> {b} (band {band})")));
    }
    Ok(dominated as f64 / steps as f64)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// μ_N ∈ [0, μ_max] and finite on every step, weights in [0, W_max], over
    /// seeds and gains, on a run with the paper's sensor noise, a doubled
    /// Case 3 disturbance and inertia mismatch together.
    #[test]
    fn mu_stays_in_zero_to_mu_max_on_every_step(
        seed in any::<u64>(),
        gamma in 0.0f64..300.0,
        kappa in 0.0f64..1.0,
        margin in 0.0f64..0.5,
        lambda in 0.0f64..60.0,
        mu_max in 0.2f64..5.0,
        w_max in 0.2f64..5.0,
        width in 0.05f64..3.0,
        tau_s in 0.0f64..0.1,
        rho in 0.0f64..=1.0,
        w0 in 0.0f64..1.0,
        scale in 0.0f64..2.0,
    ) {
        let g = AnnsmcGains {
            gamma: Vec3::repeat(gamma),
            kappa: Vec3::repeat(kappa),
            margin: Vec3::repeat(margin),
            lambda: Vec3::repeat(lambda),
            mu_max: Vec3::repeat(mu_max),
            w_max: Vec3::repeat(w_max),
            widths: [[width; 4]; 3],
            weights: [[w0 * w_max; 4]; 3],
            tau_s: Vec3::repeat(tau_s),
            rho: Vec3::repeat(rho),
            ..Default::default()
        };
        let d = Psi::CASE3;
        let scenario = Scenario {
            noise: Some(SensorNoise::CASE2),
            disturbance: Psi { a: d.a * scale, b: d.b * scale, ..d }.into(),
            ..Scenario::new(ScenarioKind::Disturbance)
        };
        let config = SimConfig { duration: 6.0, seed, ..Default::default() };
        let mut bad = None;
        let sim = simulate(annsmc(g), scenario, config, |s| {
            let mu = s.status.mu;
            if bad.is_none() && !mu.iter().all(|m| m.is_finite() && *m >= 0.0 && *m <= mu_max) {
                bad = Some((s.t, mu));
            }
        });
        prop_assert!(bad.is_none(), "mu left [0, {mu_max}]: {bad:?}");
        for k in 0..3 {
            prop_assert!(sim.controller().network(k).weights.iter().all(|w| (0.0..=w_max).contains(w)));
        }
    }

    /// V = ½s² non-increasing outside the band whenever μ_N·η > |ℜ|, on the
    /// nominal plant with a smooth matched disturbance below η, for the
    /// default reading (λ = 0) and the shipped one. Up to Case 3's ω = π the
    /// adaptive gain dominates on (nearly) every step; faster disturbances it
    /// tracks with the τ_s lag (measured for amplitude 0.6, bias 0.2: 88 %
    /// of the steps with λ = 0 and 91 % with λ = 20 at ω = 2π), and there
    /// the test only checks the Lyapunov decrease where the premise of
    /// eq (25) holds.
    #[test]
    fn lyapunov_function_decreases_outside_the_band(
        amp in 0.0f64..0.6,
        bias in -0.4f64..0.4,
        omega in 0.0f64..6.3,
        lambda in prop::sample::select(vec![0.0, 20.0]),
    ) {
        let g = AnnsmcGains { lambda: Vec3::repeat(lambda), ..Default::default() };
        let dist = Psi { a: Vec3::new(amp, 0.8 * amp, 0.5 * amp), omega, b: Vec3::new(bias, -bias, 0.5 * bias), t_b: 0.0 };
        let dominated = check_lyapunov(g, dist)?;
        prop_assert!(omega > 3.2 || dominated > 0.99, "switching gain dominated only {dominated} of the steps");
    }
}
