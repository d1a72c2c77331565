//! The optimizers' promises: determinism across thread counts, exact
//! budgets, NaN handling, validated settings, and reaching known optima.

use std::ops::ControlFlow;

use qtra_core::Error;
use qtra_tune::functions::TestFunction;
use qtra_tune::mcbdcs::Class;
use qtra_tune::solver::Recorder;
use qtra_tune::{
    minimize, Bounds, Budget, Executor, FnProblem, Mcbdcs, McbdcsSettings, Method, Observer, OptResult, Problem,
    Progress, Pso, PsoSettings, Solver, State, Termination,
};
use qtra_tune::{Boundary, CmaesSettings, Restarts};

fn bits(r: &OptResult) -> (Vec<u64>, u64, Vec<u64>, usize) {
    (
        r.x.iter().map(|v| v.to_bits()).collect(),
        r.fun.to_bits(),
        r.history.iter().map(|h| h.best.to_bits()).collect(),
        r.evaluations,
    )
}

fn on_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(f)
}

fn methods() -> [Method; 8] {
    [
        Method::Mcbdcs(McbdcsSettings::default()),
        // Uneven communities: 40 = 6·6 + 4 dealt at random.
        Method::Mcbdcs(McbdcsSettings { communities: 6, sync_interval: 3, ..McbdcsSettings::default() }),
        // The swarm alone (the M-CBDCS of before the local search).
        Method::Mcbdcs(McbdcsSettings { local_search: 0.0, local_search_max: 0.0, ..McbdcsSettings::default() }),
        Method::Pso(PsoSettings::default()),
        Method::Pso(PsoSettings { boundary: Boundary::Absorb, ..PsoSettings::default() }),
        Method::Cmaes(CmaesSettings::default()),
        Method::Cmaes(CmaesSettings { restarts: Restarts::Bipop, ..CmaesSettings::default() }),
        Method::Cmaes(CmaesSettings { restarts: Restarts::None, population: Some(6), ..CmaesSettings::default() }),
    ]
}

#[test]
fn same_seed_is_bit_identical_on_1_2_and_8_threads() {
    let p = TestFunction::Rastrigin.problem(10).unwrap();
    for method in methods() {
        for seed in [0, 1, 12345] {
            let budget = Budget::evaluations(3001);
            let one = on_pool(1, || minimize(&p, method, budget, seed, None).unwrap());
            let two = on_pool(2, || minimize(&p, method, budget, seed, None).unwrap());
            let eight = on_pool(8, || minimize(&p, method, budget, seed, None).unwrap());
            assert_eq!(bits(&one), bits(&two), "{} seed {seed}: 1 vs 2 threads", method.name());
            assert_eq!(bits(&one), bits(&eight), "{} seed {seed}: 1 vs 8 threads", method.name());
            // The executor's own pools agree too.
            let own = minimize(&p, method, budget, seed, Some(2)).unwrap();
            assert_eq!(bits(&one), bits(&own));
        }
    }
}

#[test]
fn parallel_bulk_cost_is_bit_identical_too() {
    // A problem whose batches are evaluated on the pool (as closed-loop costs are).
    let b = Bounds::uniform(6, -5.0, 5.0).unwrap();
    let p = FnProblem::parallel(b, |x: &[f64]| TestFunction::Ackley.eval(x) + 1e-3 * x[0].sin());
    for method in methods() {
        let budget = Budget::evaluations(1200);
        let one = on_pool(1, || minimize(&p, method, budget, 9, None).unwrap());
        let eight = on_pool(8, || minimize(&p, method, budget, 9, None).unwrap());
        assert_eq!(bits(&one), bits(&eight), "{}", method.name());
    }
}

#[test]
fn different_seeds_give_different_searches() {
    let p = TestFunction::Rastrigin.problem(10).unwrap();
    for method in methods() {
        let a = minimize(&p, method, Budget::evaluations(2000), 1, None).unwrap();
        let b = minimize(&p, method, Budget::evaluations(2000), 2, None).unwrap();
        assert_ne!(a.x, b.x, "{}", method.name());
    }
}

#[test]
fn evaluation_budget_is_spent_exactly() {
    let p = TestFunction::Sphere.problem(4).unwrap();
    for method in methods() {
        for evals in [1, 39, 40, 41, 777, 2000] {
            let r = minimize(&p, method, Budget::evaluations(evals), 3, None).unwrap();
            assert_eq!(r.evaluations, evals, "{} with {evals}", method.name());
            assert_eq!(r.termination, Termination::Evaluations);
            assert_eq!(r.history.last().unwrap().evaluations, evals);
        }
    }
}

#[test]
fn iteration_budget_and_history_agree() {
    let p = TestFunction::Sphere.problem(4).unwrap();
    for method in methods() {
        // An iteration budget alone (the Python `tune(iterations=…)` form).
        let alone = Budget { iterations: 23, ..Budget::evaluations(usize::MAX) };
        let r = minimize(&p, method, alone, 3, None).unwrap();
        assert_eq!(r.iterations, 23, "{}", method.name());
        // A swarm iteration moves all 40 particles; M-CBDCS's local-search
        // iterations are CMA-ES generations of λ = 8 (4-D) or more.
        let per_iteration_40 = match method {
            Method::Mcbdcs(s) => s.local_search == 0.0,
            Method::Pso(s) => s.boundary == Boundary::Absorb,
            _ => false,
        };
        if per_iteration_40 {
            assert_eq!(r.evaluations, 23 * 40, "{}", method.name());
        }
        let budget = Budget { iterations: 23, ..Budget::evaluations(1_000_000) };
        let r = minimize(&p, method, budget, 3, None).unwrap();
        assert_eq!(r.iterations, 23, "{}", method.name());
        assert_eq!(r.history.len(), 23);
        assert_eq!(r.termination, Termination::Iterations);
        assert_eq!(r.evaluations, r.history.last().unwrap().evaluations);
        assert!(r.history.windows(2).all(|w| w[1].evaluations >= w[0].evaluations));
        if per_iteration_40 {
            assert_eq!(r.evaluations, 23 * 40);
        }
        // The history is the running best: never increasing, ending at the result.
        assert!(r.history.windows(2).all(|w| w[1].best <= w[0].best));
        assert_eq!(r.history.last().unwrap().best, r.fun);
        assert_eq!(TestFunction::Sphere.eval(&r.x), r.fun);
    }
}

#[test]
fn stagnation_and_target_end_the_run() {
    // A constant function never improves after the first iteration.
    let flat = FnProblem::new(Bounds::uniform(3, -1.0, 1.0).unwrap(), |_: &[f64]| 1.0);
    for method in methods() {
        let budget = Budget { stagnation: Some(10), ..Budget::evaluations(100_000) };
        let r = minimize(&flat, method, budget, 0, None).unwrap();
        assert_eq!(r.termination, Termination::Stagnation, "{}", method.name());
        assert!(r.iterations <= 1 + 10 + 5 + 1, "{} ran {} iterations", method.name(), r.iterations);
        let p = TestFunction::Sphere.problem(3).unwrap();
        let budget = Budget { target: Some(1e-3), ..Budget::evaluations(100_000) };
        let r = minimize(&p, method, budget, 0, None).unwrap();
        assert_eq!(r.termination, Termination::Target);
        assert!(r.fun <= 1e-3 && r.evaluations < 100_000);
    }
}

#[test]
fn nan_costs_rank_worst_and_never_become_the_best() {
    // NaN on half the box; the finite part's best is on its edge x0 = 0.
    let b = Bounds::uniform(5, -2.0, 2.0).unwrap();
    let p = FnProblem::new(b, |x: &[f64]| {
        if x[0] > 0.0 {
            f64::NAN
        } else {
            (x[0] - 1.0).powi(2) + x[1..].iter().map(|v| v * v).sum::<f64>()
        }
    });
    for method in methods() {
        let r = minimize(&p, method, Budget::evaluations(4000), 5, None).unwrap();
        assert!(r.fun.is_finite(), "{}", method.name());
        assert!(r.x[0] <= 0.0);
        assert!(r.fun >= 1.0 && r.fun < 1.01, "{}: {}", method.name(), r.fun);
        assert!(r.history.iter().all(|h| !h.best.is_nan()));
    }
    // Nothing finite at all: no best, +∞ reported.
    let all_nan = FnProblem::new(Bounds::uniform(2, -1.0, 1.0).unwrap(), |_: &[f64]| f64::NAN);
    for method in methods() {
        let r = minimize(&all_nan, method, Budget::evaluations(500), 5, None).unwrap();
        assert_eq!(r.fun, f64::INFINITY);
        assert!(r.x.is_empty());
    }
}

#[test]
fn mcbdcs_reaches_the_optimum_of_sphere_and_ackley_in_10d() {
    for seed in 0..4 {
        let sphere = TestFunction::Sphere.problem(10).unwrap();
        let r = minimize(&sphere, Method::default(), Budget::evaluations(20_000), seed, None).unwrap();
        assert!(r.fun < 1e-10, "sphere seed {seed}: {}", r.fun);
        assert!(r.x.iter().all(|v| v.abs() < 1e-4), "sphere x {:?}", r.x);
        let ackley = TestFunction::Ackley.problem(10).unwrap();
        let r = minimize(&ackley, Method::default(), Budget::evaluations(20_000), seed, None).unwrap();
        assert!(r.fun < 1e-6, "ackley seed {seed}: {}", r.fun);
        assert!(r.x.iter().all(|v| v.abs() < 1e-5), "ackley x {:?}", r.x);
    }
}

#[test]
fn communities_split_int_n_over_q_with_the_remainder_dealt_at_random() {
    let p = TestFunction::Sphere.problem(3).unwrap();
    let mut seen = std::collections::HashSet::new();
    for seed in 0..20 {
        let s = McbdcsSettings { particles: 40, communities: 6, ..McbdcsSettings::default() };
        let mut m = Mcbdcs::new(s);
        let mut state = State::new(Budget::evaluations(1000), seed);
        m.init(&p, &mut state).unwrap();
        let sizes = m.sizes();
        assert_eq!(sizes.iter().sum::<usize>(), 40);
        assert_eq!(sizes.iter().filter(|&&n| n == 7).count(), 4);
        assert_eq!(sizes.iter().filter(|&&n| n == 6).count(), 2);
        seen.insert(sizes);
        // Step 4: round(0.5·6) = 3 model communities, and the drive keeps it so.
        assert_eq!(m.classes().iter().filter(|c| **c == Class::Model).count(), 3);
        for _ in 0..10 {
            m.next_iter(&p, &mut state);
            assert_eq!(m.classes().iter().filter(|c| **c == Class::Model).count(), 3);
        }
    }
    assert!(seen.len() > 1, "the remainder always went to the same communities");
}

#[test]
fn bad_settings_are_typed_errors_naming_the_argument() {
    let p = TestFunction::Sphere.problem(3).unwrap();
    let run = |m: Method, b: Budget| minimize(&p, m, b, 0, None).unwrap_err();
    let e = run(Method::Mcbdcs(McbdcsSettings { particles: 0, ..Default::default() }), Budget::default());
    assert_eq!(e.to_string(), "particles must be >= 1, got 0");
    let e = run(Method::Pso(PsoSettings { particles: 0, ..Default::default() }), Budget::default());
    assert_eq!(e.arg(), "particles");
    let e =
        run(Method::Mcbdcs(McbdcsSettings { particles: 10, communities: 11, ..Default::default() }), Budget::default());
    assert_eq!(e.to_string(), "communities must be <= particles, got 11");
    let e = run(Method::default(), Budget { iterations: 0, ..Budget::default() });
    assert_eq!(e.to_string(), "iterations must be >= 1, got 0");
    let e = run(Method::default(), Budget::evaluations(0));
    assert_eq!(e.arg(), "evaluations");
    let e = run(Method::Mcbdcs(McbdcsSettings { learning_factor: 1.5, ..Default::default() }), Budget::default());
    assert_eq!(e.to_string(), "learning_factor must be in [0, 1], got 1.5");
    let e = run(Method::Mcbdcs(McbdcsSettings { decision_threshold: 0.0, ..Default::default() }), Budget::default());
    assert_eq!(e.arg(), "decision_threshold");
    let e = run(Method::Mcbdcs(McbdcsSettings { sync_interval: 0, ..Default::default() }), Budget::default());
    assert_eq!(e.arg(), "sync_interval");
    let e = run(Method::Mcbdcs(McbdcsSettings { local_search_jump: 11, ..Default::default() }), Budget::default());
    assert_eq!(e.to_string(), "local_search_jump must be <= 10, got 11");
    let e = run(Method::Mcbdcs(McbdcsSettings { local_search_final: 1.0, ..Default::default() }), Budget::default());
    assert_eq!(e.to_string(), "local_search_final must be in [0, 1), got 1");
    let e = minimize(&p, Method::default(), Budget::default(), 0, Some(0)).unwrap_err();
    assert_eq!(e.to_string(), "threads must be >= 1, got 0");
    assert!(matches!(Bounds::new(vec![1.0], vec![0.0]), Err(Error::Invalid { arg: "bounds.hi", .. })));
    assert!(matches!(Bounds::new(vec![f64::NEG_INFINITY], vec![0.0]), Err(Error::Invalid { arg: "bounds.lo", .. })));
    assert_eq!(Method::from_name("de").unwrap_err().arg(), "method");
    for name in ["mcbdcs", "pso", "pso-absorb", "cmaes", "bipop-cmaes", "acmaes", "bipop-acmaes", "acmaes-transform"] {
        assert_eq!(Method::from_name(name).unwrap().name(), name);
    }
}

struct StopAfter(usize);

impl Observer for StopAfter {
    fn observe(&mut self, p: &Progress) -> ControlFlow<()> {
        if p.iteration >= self.0 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

#[test]
fn observers_see_progress_and_can_stop_the_run() {
    let p = TestFunction::Rastrigin.problem(5).unwrap();
    let mut rec = Recorder::default();
    let absorb = PsoSettings { boundary: Boundary::Absorb, ..PsoSettings::default() };
    let r = Executor::new(&p, Pso::new(absorb)).budget(Budget::evaluations(4000)).observe(&mut rec).run().unwrap();
    assert_eq!(rec.seen.len(), 100, "iteration 0 and 99 more");
    assert!(rec.seen.windows(2).all(|w| w[1].evaluations > w[0].evaluations && w[1].best <= w[0].best));
    assert_eq!(rec.seen.last().unwrap().best, r.fun);
    assert!(rec.seen.iter().all(|s| s.evals_per_sec > 0.0 && s.solver == "pso"));
    let r =
        Executor::new(&p, Mcbdcs::default()).budget(Budget::evaluations(4000)).observe(StopAfter(30)).run().unwrap();
    assert_eq!(r.termination, Termination::Stopped);
    assert!(r.iterations >= 30 && r.iterations < 40);
    // Observers are usable as trait objects.
    let boxed: Vec<Box<dyn Observer>> = vec![Box::new(StopAfter(3))];
    let r = qtra_tune::minimize_observed(&p, Method::default(), Budget::evaluations(4000), 0, Some(1), boxed).unwrap();
    assert_eq!(r.termination, Termination::Stopped);
}

#[test]
fn results_stay_inside_the_box() {
    // The optimum of a shifted sphere lies outside the box: the best is on its edge.
    let b = Bounds::new(vec![-1.0, 2.0], vec![1.0, 3.0]).unwrap();
    let p = FnProblem::new(b.clone(), |x: &[f64]| (x[0] - 5.0).powi(2) + (x[1] + 5.0).powi(2));
    for method in methods() {
        let r = minimize(&p, method, Budget::evaluations(2000), 1, None).unwrap();
        assert!(b.contains(&r.x));
        // Let-fly PSO evaluates feasible particles only, so it closes in on a
        // corner from inside; the others evaluate points on the bound itself.
        let tol = if method == Method::Pso(PsoSettings::default()) { 1e-4 } else { 1e-9 };
        assert!((r.x[0] - 1.0).abs() < tol && (r.x[1] - 2.0).abs() < tol, "{}: {:?}", method.name(), r.x);
    }
    assert!(p.bounds().contains(&[0.0, 2.5]));
}

#[test]
fn one_community_with_the_baseline_constants_is_the_pso_baseline_bit_for_bit() {
    // The two solvers share the particle machinery and the budget rules, so
    // M-CBDCS reduced to one community is exactly the baseline: the
    // comparison measures the community structure, nothing else.
    let s = McbdcsSettings {
        communities: 1,
        w_start: 0.729,
        w_end: 0.729,
        vmax_fraction: 1.0,
        local_search: 0.0,
        local_search_max: 0.0,
        ..McbdcsSettings::default()
    };
    let absorb = PsoSettings { boundary: Boundary::Absorb, ..PsoSettings::default() };
    for f in [TestFunction::Rastrigin, TestFunction::Rosenbrock] {
        let p = f.problem(10).unwrap();
        for seed in 0..3 {
            let a = minimize(&p, Method::Mcbdcs(s), Budget::evaluations(4000), seed, None).unwrap();
            let b = minimize(&p, Method::Pso(absorb), Budget::evaluations(4000), seed, None).unwrap();
            assert_eq!(bits(&a), bits(&b), "{} seed {seed}", f.name());
        }
    }
}

#[test]
fn no_method_evaluates_a_point_outside_the_box() {
    // The optimum outside the box pulls every method against its walls:
    // PSO's particles fly out (and are not evaluated), CMA-ES's samples are
    // repaired, M-CBDCS's particles are clamped and its local search repairs.
    let b = Bounds::new(vec![-1.0, 0.0, 2.0, -3.0], vec![1.0, 0.5, 3.0, 3.0]).unwrap();
    let outside = std::sync::atomic::AtomicUsize::new(0);
    let p = FnProblem::new(b.clone(), |x: &[f64]| {
        if !b.contains(x) {
            outside.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
        (x[0] - 10.0).powi(2) + (x[1] + 10.0).powi(2) + (x[2] - 2.5).powi(2) + TestFunction::Rastrigin.eval(&x[3..])
    });
    for method in methods() {
        let r = minimize(&p, method, Budget::evaluations(2000), 4, None).unwrap();
        assert_eq!(outside.load(std::sync::atomic::Ordering::Relaxed), 0, "{}", method.name());
        assert_eq!(r.evaluations, 2000, "{}", method.name());
    }
}
