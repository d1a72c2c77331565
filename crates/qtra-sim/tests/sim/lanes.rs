use qtra_core::closed_loop::SimConfig;
use qtra_core::controller::{AnyGains, ControllerKind};
use qtra_core::metrics::Metrics;
use qtra_core::params::Params;
use qtra_core::scenario::{Scenario, ScenarioKind, SensorFault, SensorFaultKind};
use qtra_sim::lanes::*;
use qtra_sim::{RunSpec, RunSummary};
use qtra_testkit::allocations_in;

fn bits(r: &RunSummary) -> Vec<u64> {
    r.metrics.values.as_flattened().iter().chain(&r.max_error_after).map(|v| v.to_bits()).collect()
}

/// Every engine, the same bits as the scalar loop, run for run.
fn agree<'a>(kind: ControllerKind, runs: usize, spec: impl Fn(usize) -> RunSpec<'a> + Sync) {
    let params = Params::default();
    let gains = AnyGains::default_for(kind);
    let scalar = run_nominal_batch_with(Engine::Scalar, &gains, &params.inertia, &params, runs, &spec, 0.5, Some(1));
    let scalar = scalar.unwrap();
    let mut engines = vec![Engine::Lanes(Isa::Baseline)];
    if Isa::detect() == Isa::Avx2 {
        engines.push(Engine::Lanes(Isa::Avx2));
    }
    for engine in engines {
        for threads in [1, 2] {
            let lanes =
                run_nominal_batch_with(engine, &gains, &params.inertia, &params, runs, &spec, 0.5, Some(threads));
            for (i, (a, b)) in scalar.iter().zip(&lanes.unwrap()).enumerate() {
                assert_eq!(bits(a), bits(b), "{kind:?} run {i} on {engine:?}, {threads} threads");
            }
        }
    }
}

fn case(kind: ScenarioKind, i: usize) -> RunSpec<'static> {
    RunSpec {
        scenario: Scenario { plant_inertia_scale: 0.8 + 0.07 * i as f64, ..Scenario::new(kind) },
        config: SimConfig { duration: 1.5, seed: 11 + i as u64, ..SimConfig::default() },
    }
}

#[test]
fn lanes_give_the_scalar_loops_bits_in_every_paper_case() {
    for kind in ControllerKind::ALL.into_iter().filter(|k| lane_kernel(*k)) {
        for sk in ScenarioKind::ALL {
            // 7 runs: a full group and a padded one.
            agree(kind, 7, |i| case(sk, i));
        }
    }
}

#[test]
fn lanes_that_differ_in_reference_disturbance_and_faults_still_agree() {
    let fault = SensorFault { kind: SensorFaultKind::Nan { component: 3 }, start: 0.3, end: 0.4 };
    let dropout = SensorFault { kind: SensorFaultKind::Dropout, start: 0.2, end: 0.26 };
    for kind in ControllerKind::ALL.into_iter().filter(|k| lane_kernel(*k)) {
        agree(kind, 9, |i| {
            let mut s = case(ScenarioKind::ALL[i % 4], i);
            s.scenario.sensor_fault = [None, Some(fault), Some(dropout)][i % 3];
            s.scenario.x0[2 * (i % 3)] = 0.01 * i as f64;
            s
        });
    }
}

#[test]
fn a_group_whose_runs_differ_in_duration_runs_alone_and_agrees() {
    agree(ControllerKind::SmcSat, 5, |i| {
        let mut s = case(ScenarioKind::Noise, i);
        s.config.duration = 1.0 + 0.25 * i as f64;
        s
    });
}

#[test]
fn nominal_metrics_are_the_scalar_runs_metrics() {
    let params = Params::default();
    for kind in ControllerKind::ALL {
        let gains = AnyGains::default_for(kind);
        // Five scenarios: a full group and a padded one.
        let specs: Vec<RunSpec> = (0..5).map(|i| case(ScenarioKind::ALL[i % 4], i)).collect();
        let Some(lanes) = nominal_metrics(&gains, &params.inertia, &params, &specs) else {
            assert!(!lane_kernel(kind), "{kind:?}");
            continue;
        };
        let scalar =
            run_nominal_batch_with(Engine::Scalar, &gains, &params.inertia, &params, 5, |i| specs[i], 0.0, Some(1));
        let scalar = scalar.unwrap();
        for (a, b) in lanes.unwrap().iter().zip(&scalar) {
            let bits = |m: &Metrics| m.values.as_flattened().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(a), bits(&b.metrics), "{kind:?}");
        }
    }
}

#[test]
fn a_lane_group_allocates_at_start_up_only() {
    // Twice the steps, the same allocations: none in the step loop. One
    // group through `nominal_metrics`, which flies it on this thread.
    let params = Params::default();
    for kind in ControllerKind::ALL.into_iter().filter(|k| lane_kernel(*k)) {
        let gains = AnyGains::default_for(kind);
        let count = |duration: f64| {
            let specs: [RunSpec; WIDTH] = core::array::from_fn(|i| {
                let mut s = case(ScenarioKind::ALL[i % 4], i);
                s.config.duration = duration;
                s
            });
            let (r, n) = allocations_in(|| nominal_metrics(&gains, &params.inertia, &params, &specs));
            assert!(matches!(r, Some(Ok(_))));
            n
        };
        qtra_testkit::assert_counting();
        assert_eq!(count(1.0), count(2.0), "{kind:?}");
    }
}

#[test]
fn a_refused_run_fails_the_batch_with_the_scalar_error() {
    let params = Params::default();
    let gains = AnyGains::default_for(ControllerKind::SmcSat);
    let spec = |i: usize| {
        let mut s = case(ScenarioKind::Step, i);
        if i == 5 {
            s.scenario.plant_inertia_scale = -1.0;
        }
        s
    };
    for engine in [Engine::Scalar, Engine::best()] {
        let e = run_nominal_batch_with(engine, &gains, &params.inertia, &params, 6, spec, 0.5, Some(2));
        assert_eq!(e.unwrap_err().to_string(), "plant_inertia_scale must be finite and > 0, got -1", "{engine:?}");
        let e = run_nominal_batch_with(
            engine,
            &gains,
            &params.inertia,
            &params,
            6,
            |i| case(ScenarioKind::Step, i),
            1.5,
            Some(2),
        );
        assert_eq!(e.unwrap_err().to_string(), "after must be in [0, duration), got 1.5", "{engine:?}");
    }
}
