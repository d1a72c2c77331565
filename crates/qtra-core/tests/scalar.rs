//! The core in `f32` beside `f64` (`qtra_core::real`): every law flies the
//! four cases in single precision close to its double-precision run, and the
//! invariants that matter in flight hold in both scalars. (The `f64` results
//! themselves are pinned elsewhere, bit for bit: README figures, the
//! independent reference implementations, the MCU firmware's host run.)

use qtra_core::controller::sgn;
use qtra_core::prelude::*;

/// What one run leaves, in `f64` (exact): the true state, the status and
/// whether the torque was clamped, per step.
struct Run {
    x: Vec<State>,
    status: Vec<Status>,
    saturated: Vec<[bool; 3]>,
}

/// `gains` flying the nominal plant through `scenario`, everything in `T`.
fn fly<T: Real>(gains: AnyGains, scenario: &Scenario, duration: f64) -> Run {
    let params = Params::default();
    let controller = gains.build_in::<T>(&params.inertia).unwrap();
    let plant = NominalPlant::<T>::new(&params, scenario).unwrap();
    let config = SimConfig { duration, seed: 5, ..SimConfig::default() };
    let mut sim = Simulation::new(controller, plant, *scenario, &params, config).unwrap();
    let mut run = Run { x: Vec::new(), status: Vec::new(), saturated: Vec::new() };
    sim.run(&mut |s: &Sample<T>| {
        run.x.push(s.x.map(T::to_f64));
        run.status.push(s.status.to_f64());
        run.saturated.push(s.saturated);
    });
    run
}

/// The largest |φ, θ, ψ| difference between two runs, rad.
fn angle_gap(a: &Run, b: &Run) -> f64 {
    a.x.iter().zip(&b.x).flat_map(|(xa, xb)| (0..3).map(move |ch| (xa[2 * ch] - xb[2 * ch]).abs())).fold(0.0, f64::max)
}

/// Every law on every case, 10 s: the f32 attitude stays within 2e-4 rad
/// (0.011°) of the f64 one at every step. Measured (release build): 1.2e-4
/// for annsmc and cnnsmc on the noise case — sgn(s) flips where s is at
/// rounding level, and the network laws adapt on those flips — 5e-5 or less
/// elsewhere, below 1e-6 for dipid, smc_sat and stsmc. The bound is 1.1 % of
/// the smallest step (1°).
#[test]
fn f32_flies_every_law_within_2e_4_rad_of_f64_on_the_four_cases() {
    for kind in ControllerKind::ALL {
        for case in ScenarioKind::ALL {
            let scenario = Scenario::new(case);
            let gains = AnyGains::default_for(kind);
            let (wide, narrow) = (fly::<f64>(gains, &scenario, 10.0), fly::<f32>(gains, &scenario, 10.0));
            assert_eq!(wide.x.len(), narrow.x.len());
            let gap = angle_gap(&wide, &narrow);
            assert!(gap < 2e-4, "{} on {}: f32 is {gap:.2e} rad from f64", kind.name(), case.name());
            // Not the same run computed twice: single precision shows.
            assert!(gap > 0.0, "{} on {}: f32 equals f64 bit for bit", kind.name(), case.name());
        }
    }
}

/// Eq (26) needs μ_N ≥ 0 at every step; the projection also keeps
/// μ_N ≤ μ_max. Both hold in either scalar on every case, noise included.
#[test]
fn annsmc_mu_stays_in_zero_to_mu_max_in_both_scalars() {
    let gains = AnnsmcGains::default();
    for case in ScenarioKind::ALL {
        let scenario = Scenario::new(case);
        for (name, run) in [
            ("f64", fly::<f64>(AnyGains::Annsmc(gains), &scenario, 10.0)),
            ("f32", fly::<f32>(AnyGains::Annsmc(gains), &scenario, 10.0)),
        ] {
            for (k, st) in run.status.iter().enumerate() {
                for ch in 0..3 {
                    let mu = st.mu[ch];
                    assert!(
                        (0.0..=gains.mu_max[ch]).contains(&mu),
                        "{name} {}: μ_N[{ch}] = {mu} at step {k}",
                        case.name()
                    );
                }
            }
        }
    }
}

/// Outside the boundary layer, smc_sat satisfies the reaching condition
/// s·ṡ ≤ −η|s| of Section 3.1 in discrete form, (s_{k+1} − s_k)/h · sgn(s_k)
/// ≤ −η, in either scalar.
fn reaching_condition_holds<T: Real>() {
    let gains = SmcSatGains { c: Vec3::repeat(5.0), eta: Vec3::repeat(1.0), phi: Vec3::repeat(0.01) };
    let run = fly::<T>(AnyGains::SmcSat(gains), &Scenario::new(ScenarioKind::Step), 2.0);
    let h = 1e-3;
    let mut checked = 0;
    for k in 0..run.status.len() - 1 {
        for ch in 0..3 {
            let (s0, s1) = (run.status[k].sliding[ch], run.status[k + 1].sliding[ch]);
            if s0.abs() > gains.phi[ch] && !run.saturated[k][ch] {
                let rate = (s1 - s0) / h * sgn(s0);
                assert!(rate <= -gains.eta[ch] * (1.0 - 1e-3), "k={k} ch={ch}: sgn(s)·ṡ = {rate}");
                checked += 1;
            }
        }
    }
    // The reaching phase lasts |s0|/η ≈ 0.26 s on roll: hundreds of steps are checked.
    assert!(checked > 300, "only {checked} samples outside the layer");
}

#[test]
fn smc_sat_outside_boundary_layer_satisfies_reaching_condition() {
    reaching_condition_holds::<f64>();
    reaching_condition_holds::<f32>();
}
