//! The Monte-Carlo study in CI size (issue 9): 20 runs of every controller
//! on both plants. The full 1 000-run study is
//! `cargo run --release --example monte_carlo` (`docs/monte_carlo.md`).

use qtra::monte_carlo as study;

use qtra::core::controller::ControllerKind;
use qtra::core::plant::PlantKind;

const RUNS: u64 = 20;

#[test]
fn the_draws_stay_inside_the_study_ranges() {
    for seed in 0..200 {
        let s = study::scenario(seed);
        assert!((0.8..=1.2).contains(&s.plant_inertia_scale), "{}", s.plant_inertia_scale);
        let Some(qtra::core::scenario::DisturbancePart::Paper(d)) = s.disturbance.parts().next() else {
            panic!("the study flies Ψ: {:?}", s.disturbance)
        };
        assert!((4.0..=7.0).contains(&d.t_b));
        assert!(s.validate().is_ok());
    }
    // Different seeds draw different worlds.
    assert_ne!(study::scenario(1).plant_inertia_scale, study::scenario(2).plant_inertia_scale);
}

/// Both gain sets: every run finite, the same on one thread, and the
/// controller that holds 0.5° in all of them for each set.
fn check(gains: study::GainChoice, robust: ControllerKind) {
    let runs = study::study(RUNS, gains).unwrap();
    assert_eq!(runs.len(), (RUNS as usize) * ControllerKind::ALL.len() * PlantKind::ALL.len());
    // One thread gives bit-identical results (runs are independent and seeded).
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let again = pool.install(|| study::study(3, gains)).unwrap();
    for r in &again {
        let same =
            runs.iter().find(|x| x.plant == r.plant && x.controller == r.controller && x.seed == r.seed).unwrap();
        assert_eq!(same.max_error.map(f64::to_bits), r.max_error.map(f64::to_bits));
    }
    for r in &runs {
        assert!(r.max_error.iter().all(|e| e.is_finite()), "{:?} diverged", r);
    }
    let cells = study::summarise(&runs);
    for c in &cells {
        eprintln!(
            "{} gains, {} {}: {}/{} within 0.5 deg after 3 s, worst error median {:.3} p95 {:.3} max {:.3} deg",
            gains.name(),
            c.plant.name(),
            c.controller.name(),
            c.successes,
            c.runs,
            c.error_deg[0],
            c.error_deg[1],
            c.error_deg[2]
        );
    }
    for plant in PlantKind::ALL {
        let cell = cells.iter().find(|c| c.plant == plant && c.controller == robust).unwrap();
        assert_eq!(cell.successes, cell.runs, "{} gains, {} on {}", gains.name(), robust.name(), plant.name());
    }
}

#[test]
fn with_the_shipped_gains_twenty_runs_stay_finite_and_dipid_holds_every_one() {
    // The integral action holds 0.5° in every one of the 1 000 worlds
    // (docs/monte_carlo.md); the shipped annsmc, tuned on the paper cases on
    // both plants, misses a few of the ±20 % inertia worlds.
    check(study::GainChoice::Shipped, ControllerKind::Dipid);
}

#[test]
fn with_the_core_defaults_twenty_runs_stay_finite_and_smc_sat_holds_every_one() {
    check(study::GainChoice::CoreDefault, ControllerKind::SmcSat);
}
