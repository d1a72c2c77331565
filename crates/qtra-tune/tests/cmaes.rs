//! CMA-ES's promises: the restart rules of IPOP (Auger & Hansen 2005) and
//! BIPOP (Hansen 2009), the box, the convergence rate on the sphere, and the
//! active update's gain on an ill-conditioned ellipsoid.

use std::sync::atomic::{AtomicUsize, Ordering};

use qtra_tune::cmaes::{RunEnd, RunRecord};
use qtra_tune::functions::{ShiftedRotated, TestFunction};
use qtra_tune::{
    minimize, BoundHandling, Bounds, Budget, Cmaes, CmaesSettings, FnProblem, Method, Problem, Restarts, Solver, State,
};

/// Runs `solver` by hand (the executor would consume it) and returns its runs.
fn runs_of<P: Problem>(p: &P, settings: CmaesSettings, evals: usize, seed: u64) -> (Vec<RunRecord>, State) {
    let mut solver = Cmaes::new(settings);
    let mut state = State::new(Budget::evaluations(evals), seed);
    solver.init(p, &mut state).unwrap();
    while state.remaining_evaluations() > 0 {
        solver.next_iter(p, &mut state);
    }
    (solver.runs().to_vec(), state)
}

#[test]
fn ipop_doubles_the_population_at_every_restart_and_spends_the_budget_exactly() {
    let p = ShiftedRotated::new(TestFunction::Rastrigin, 5, 1).unwrap();
    let (runs, state) = runs_of(&p, CmaesSettings::default(), 20_000, 3);
    assert!(runs.len() >= 4, "{runs:?}");
    let def = CmaesSettings::default_population(5);
    for (i, r) in runs.iter().enumerate() {
        assert_eq!(r.population, def << i, "run {i}");
        assert_eq!(r.sigma0, 0.3);
        assert!(r.large);
        // Every run but the last ended by a criterion, the last by the budget.
        if i + 1 < runs.len() {
            assert_ne!(r.end, RunEnd::Running, "run {i}");
            assert_eq!(r.evaluations, r.generations * r.population);
        }
    }
    assert_eq!(runs.iter().map(|r| r.evaluations).sum::<usize>(), 20_000);
    assert_eq!(state.evaluations, 20_000);
}

#[test]
fn bipop_splits_the_budget_between_its_regimes() {
    let p = ShiftedRotated::new(TestFunction::Rastrigin, 5, 2).unwrap();
    let s = CmaesSettings { restarts: Restarts::Bipop, ..CmaesSettings::default() };
    let (runs, _) = runs_of(&p, s, 40_000, 5);
    let def = CmaesSettings::default_population(5);
    assert!(runs[0].large && runs[0].population == def && runs[0].sigma0 == 0.3);
    let (mut large, mut small) = (0usize, 0usize);
    let (mut last_large_evals, mut last_large_lambda, mut large_runs) = (0usize, def, 0u32);
    let mut seen_small = false;
    for (i, r) in runs.iter().enumerate() {
        if i > 0 {
            // Each restart goes to the regime that has spent less so far.
            assert_eq!(!r.large, small < large, "run {i}: small {small} large {large}");
        }
        if r.large {
            assert_eq!(r.population, def << large_runs, "run {i}");
            assert_eq!(r.sigma0, 0.3);
            large_runs += 1;
        } else {
            seen_small = true;
            assert!(r.population >= def && r.population <= (last_large_lambda / 2).max(def), "run {i}: {r:?}");
            assert!(r.sigma0 <= 0.3 && r.sigma0 >= 0.3e-2, "run {i}: {r:?}");
            // At most half the evaluations of the last large run.
            assert!(r.evaluations <= last_large_evals / 2 + r.population, "run {i}: {r:?}");
        }
        if i + 1 < runs.len() {
            if r.large {
                large += r.evaluations;
                last_large_evals = r.evaluations;
                last_large_lambda = r.population;
            } else {
                small += r.evaluations;
            }
        }
    }
    assert!(seen_small && large_runs >= 2, "{runs:?}");
}

#[test]
fn every_evaluated_point_is_inside_the_box() {
    // The optimum far outside the box: most samples leave it and are repaired.
    let b = Bounds::new(vec![-1.0, 0.0, 2.0], vec![1.0, 0.5, 3.0]).unwrap();
    let outside = AtomicUsize::new(0);
    let p = FnProblem::new(b.clone(), |x: &[f64]| {
        if !b.contains(x) {
            outside.fetch_add(1, Ordering::Relaxed);
        }
        (x[0] - 10.0).powi(2) + (x[1] + 10.0).powi(2) + (x[2] - 2.5).powi(2)
    });
    for restarts in [Restarts::Ipop, Restarts::Bipop] {
        let r = minimize(
            &p,
            Method::Cmaes(CmaesSettings { restarts, ..Default::default() }),
            Budget::evaluations(3000),
            0,
            None,
        )
        .unwrap();
        assert_eq!(outside.load(Ordering::Relaxed), 0);
        assert_eq!(r.x[0], 1.0);
        assert_eq!(r.x[1], 0.0);
        assert!((r.x[2] - 2.5).abs() < 1e-6, "{:?}", r.x);
    }
}

#[test]
fn converges_on_the_sphere_at_the_published_rate() {
    // Hansen's tutorial (Fig. 3 and §4): on the sphere, CMA-ES with default λ
    // converges linearly, σ and f shrinking geometrically. pycma 4.6.0
    // (x₀ uniform, σ₀ = 0.3·width, bounds [−5, 5]¹⁰, seeds 0–10) needs a
    // median of 1 890 evaluations to f < 1e-10 in 10-D (measured 2026-12-17;
    // ours then: 1 790). Ours must stay within 15 % of it; the Python suite
    // checks the same against pycma live.
    let p = FnProblem::new(Bounds::uniform(10, -5.0, 5.0).unwrap(), |x: &[f64]| x.iter().map(|v| v * v).sum());
    let mut needed: Vec<usize> = (0..11)
        .map(|seed| {
            let r = minimize(
                &p,
                Method::Cmaes(CmaesSettings::default()),
                Budget { target: Some(1e-10), ..Budget::evaluations(20_000) },
                seed,
                None,
            )
            .unwrap();
            assert!(r.fun <= 1e-10);
            r.evaluations
        })
        .collect();
    needed.sort();
    let median = needed[needed.len() / 2] as f64;
    assert!((median / 1890.0 - 1.0).abs() < 0.15, "median {median} evaluations: {needed:?}");
}

#[test]
fn settings_are_checked_by_name() {
    let p = TestFunction::Sphere.problem(3).unwrap();
    let e = minimize(
        &p,
        Method::Cmaes(CmaesSettings { population: Some(1), ..Default::default() }),
        Budget::default(),
        0,
        None,
    )
    .unwrap_err();
    assert_eq!(e.arg(), "population");
    let e =
        minimize(&p, Method::Cmaes(CmaesSettings { sigma0: 0.0, ..Default::default() }), Budget::default(), 0, None)
            .unwrap_err();
    assert_eq!(e.arg(), "sigma0");
    let e = minimize(
        &p,
        Method::Cmaes(CmaesSettings { tol_fun: f64::NAN, ..Default::default() }),
        Budget::default(),
        0,
        None,
    )
    .unwrap_err();
    assert_eq!(e.arg(), "tol_fun");
    let e = minimize(
        &p,
        Method::Cmaes(CmaesSettings { rankmu_offset: -0.25, ..Default::default() }),
        Budget::default(),
        0,
        None,
    )
    .unwrap_err();
    assert_eq!(e.arg(), "rankmu_offset");
}

/// Median evaluations to f < 1e-10 over seeds 0–10 (each run must get there).
fn median_evaluations_to_1e_10<P: Problem>(p: &P, settings: CmaesSettings) -> (f64, Vec<usize>) {
    let mut needed: Vec<usize> = (0..11)
        .map(|seed| {
            let r = minimize(
                p,
                Method::Cmaes(settings),
                Budget { target: Some(1e-10), ..Budget::evaluations(40_000) },
                seed,
                None,
            )
            .unwrap();
            assert!(r.fun <= 1e-10, "seed {seed}: {}", r.fun);
            r.evaluations
        })
        .collect();
    needed.sort();
    (needed[needed.len() / 2] as f64, needed)
}

#[test]
fn the_active_update_learns_an_ill_conditioned_ellipsoid_faster() {
    // Jastrebski & Arnold (CEC 2006) and Hansen & Ros (BBOB 2010): the
    // negative weights shrink the long axes' variance sooner, so on the
    // ellipsoid f = Σ 10^{6(i−1)/(n−1)} x_i² (condition 1e6) the active
    // update needs fewer evaluations, and on the sphere about as many. Here
    // with pycma's c_μ too (`acmaes`): 4 480 against 6 080 on the
    // ellipsoid, 1 820 against 1 790 on the sphere.
    let n = 10;
    let ellipsoid = FnProblem::new(Bounds::uniform(n, -5.0, 5.0).unwrap(), move |x: &[f64]| {
        x.iter().enumerate().map(|(i, v)| 10f64.powf(6.0 * i as f64 / (n - 1) as f64) * v * v).sum()
    });
    let (passive, p) = median_evaluations_to_1e_10(&ellipsoid, CmaesSettings::default());
    let (active, a) = median_evaluations_to_1e_10(&ellipsoid, CmaesSettings::pycma_like(Restarts::Ipop));
    eprintln!("ellipsoid: passive {passive} {p:?}, active {active} {a:?}");
    assert!(active < 0.85 * passive, "active {active} {a:?} against passive {passive} {p:?}");
    let sphere = FnProblem::new(Bounds::uniform(n, -5.0, 5.0).unwrap(), |x: &[f64]| x.iter().map(|v| v * v).sum());
    let (passive, p) = median_evaluations_to_1e_10(&sphere, CmaesSettings::default());
    let (active, a) = median_evaluations_to_1e_10(&sphere, CmaesSettings::pycma_like(Restarts::Ipop));
    eprintln!("sphere: passive {passive} {p:?}, active {active} {a:?}");
    assert!(active <= 1.05 * passive, "active {active} {a:?} against passive {passive} {p:?}");
}

#[test]
fn the_bound_transformation_converges_onto_an_optimum_on_the_bounds_faster() {
    // Like dipid's tuning optimum (five of nine gains on an upper bound): the
    // unconstrained minimum of the first five coordinates lies outside the
    // box, so the box's minimum has them on the bound x = 5, where the
    // penalty pushes the samples inside and pycma's transformation maps an
    // interior point of the search space (module docs).
    let n = 10;
    let p = FnProblem::new(Bounds::uniform(n, -5.0, 5.0).unwrap(), |x: &[f64]| {
        let on: f64 = x[..5].iter().map(|v| (v - 7.0) * (v - 7.0) - 4.0).sum();
        let inside: f64 = x[5..].iter().map(|v| (v - 1.0) * (v - 1.0)).sum();
        on + inside
    });
    let transformed = CmaesSettings { bounds: BoundHandling::Transform, ..CmaesSettings::default() };
    let (penalty, a) = median_evaluations_to_1e_10(&p, CmaesSettings::default());
    let (transform, b) = median_evaluations_to_1e_10(&p, transformed);
    eprintln!("on the bounds: penalty {penalty} {a:?}, transform {transform} {b:?}");
    assert!(transform < 0.5 * penalty, "transform {transform} {b:?} against penalty {penalty} {a:?}");
    // Inside the box the two are the same search but near the faces.
    let sphere = FnProblem::new(Bounds::uniform(n, -5.0, 5.0).unwrap(), |x: &[f64]| x.iter().map(|v| v * v).sum());
    let (penalty, a) = median_evaluations_to_1e_10(&sphere, CmaesSettings::default());
    let (transform, b) = median_evaluations_to_1e_10(&sphere, transformed);
    eprintln!("sphere: penalty {penalty} {a:?}, transform {transform} {b:?}");
    assert!(transform <= 1.05 * penalty, "transform {transform} {b:?} against penalty {penalty} {a:?}");
}
