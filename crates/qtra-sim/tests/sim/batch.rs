use qtra_core::closed_loop::{Sample, SimConfig, Sink};
use qtra_core::controller::{AnyGains, ControllerKind};
use qtra_core::params::Params;
use qtra_core::plant::{AnyPlant, PlantKind};
use qtra_core::scenario::{Scenario, ScenarioKind};
use qtra_sim::*;

fn spec(i: usize) -> RunSpec<'static> {
    RunSpec {
        scenario: Scenario {
            plant_inertia_scale: 0.8 + 0.1 * (i % 5) as f64,
            ..Scenario::new(ScenarioKind::Disturbance)
        },
        config: SimConfig { duration: 2.0, seed: i as u64, ..SimConfig::default() },
    }
}

fn nominal(p: &Params, s: &Scenario) -> Result<AnyPlant, qtra_core::Error> {
    AnyPlant::new(PlantKind::Nominal, p, s)
}

#[test]
fn a_batch_run_equals_the_same_run_alone_for_any_thread_count() {
    let params = Params::default();
    let g = AnyGains::default_for(ControllerKind::Annsmc);
    // Bits, not ==: some metrics are NaN by definition (never settled).
    let bits = |r: &RunSummary| {
        let m = r.metrics.values.as_flattened().iter().chain(&r.max_error_after);
        m.map(|v| v.to_bits()).collect::<Vec<u64>>()
    };
    let controller = || g.build(&params.inertia);
    let batch = run_batch(controller, &params, 7, spec, nominal, 1.0, Some(2)).unwrap();
    let serial = run_batch(controller, &params, 7, spec, nominal, 1.0, Some(1)).unwrap();
    for (i, r) in batch.iter().enumerate() {
        let s = spec(i);
        let alone = run_one(controller().unwrap(), nominal(&params, &s.scenario).unwrap(), &params, &s, 1.0).unwrap();
        assert_eq!(bits(r), bits(&alone), "run {i} against itself alone");
        assert_eq!(bits(r), bits(&serial[i]), "run {i} on 1 thread");
        assert_ne!(r.max_error_after, [0.0; 3], "the window saw samples");
    }
    assert_ne!(bits(&batch[0]), bits(&batch[1]), "runs differ in inertia and seed");
}

#[test]
fn the_max_error_window_starts_at_the_sample_at_after() {
    let sample = |t: f64, e: f64| {
        let mut x = qtra_core::State::zeros();
        x[0] = e;
        Sample {
            k: 0,
            t,
            x,
            y: x,
            reference: Default::default(),
            u: qtra_core::Vec3::zeros(),
            status: Default::default(),
            saturated: [false; 3],
            actuators: None,
        }
    };
    let mut m = MaxErrorAfter::new(0.003, 1e-3);
    // 3 · 1e-3 rounds to 0.0030000000000000001 as k·h; 0.002 is outside.
    for (k, e) in [(2, 5.0), (3, 1.0), (4, -2.0)] {
        m.record(&sample(k as f64 * 1e-3, e));
    }
    assert_eq!(m.max(), [2.0, 0.0, 0.0]);
    m.record(&sample(0.005, f64::NAN));
    assert!(m.max()[0].is_nan(), "a NaN sticks");
}

#[test]
fn an_after_outside_zero_to_duration_is_refused_naming_after() {
    // An empty window would score every run a perfect 0.
    let params = Params::default();
    let g = AnyGains::default_for(ControllerKind::SmcSat);
    for after in [2.0, 2.5, -0.1, f64::NAN, f64::INFINITY] {
        let e = run_batch(|| g.build(&params.inertia), &params, 2, spec, nominal, after, Some(1)).unwrap_err();
        assert!(matches!(e, BatchError::Input(qtra_core::Error::Invalid { arg: "after", .. })), "{e:?}");
        assert_eq!(e.to_string(), format!("after must be in [0, duration), got {after}"));
    }
    let last = run_batch(|| g.build(&params.inertia), &params, 2, spec, nominal, 1.999, Some(1)).unwrap();
    assert!(last.iter().all(|r| r.max_error_after.iter().all(|e| *e > 0.0)), "the last sample is in");
}

#[test]
fn a_refused_run_fails_the_batch_with_its_error() {
    let params = Params::default();
    let mut g = AnyGains::default_for(ControllerKind::Smc);
    qtra_core::controller::ParamSet::set(&mut g, "c", &[0.0, 1.0, 1.0]).unwrap();
    let e = run_batch(|| g.build(&params.inertia), &params, 3, spec, nominal, 0.0, Some(1)).unwrap_err();
    assert_eq!(e.to_string(), "c[0] must be finite and > 0, got 0");
}
