use qtra_core::rng::Rng;
use qtra_core::scenario::{DisturbancePart, Psi, Scenario, ScenarioKind, Turbulence};
use qtra_core::Vec3;
use qtra_sim::sampler::*;

fn study() -> ScenarioSampler {
    let mut template = Scenario::new(ScenarioKind::Step);
    template.noise = Some(qtra_core::scenario::SensorNoise::CASE2);
    template.disturbance = Psi::CASE3.into();
    let d = |t: Target, dist: Dist, relative: bool| Draw { target: t, dist, relative };
    let u = |lo, hi| Dist::Uniform { lo, hi };
    let dist = |f: &str| Target::Disturbance(0, f.into());
    ScenarioSampler::new(
        template,
        vec![
            d(Target::InertiaScale, u(0.8, 1.2), false),
            d(dist("a"), u(0.5, 1.5), true),
            d(dist("b"), u(0.5, 1.5), true),
            d(dist("omega"), u(0.5, 2.0), true),
            d(dist("t_b"), u(4.0, 7.0), false),
        ],
    )
    .unwrap()
}

/// The study's draws written out (examples/monte_carlo/study.rs before
/// the sampler): the sampler gives the same bits.
#[test]
fn the_sampler_draws_what_the_hand_written_study_drew() {
    for seed in 0..50 {
        let mut rng = Rng::stream(seed, 0x4d43);
        let scale = rng.range(0.8, 1.2);
        let d = Psi::CASE3;
        let a = Vec3::new(rng.range(0.5, 1.5), rng.range(0.5, 1.5), rng.range(0.5, 1.5));
        let b = Vec3::new(rng.range(0.5, 1.5), rng.range(0.5, 1.5), rng.range(0.5, 1.5));
        let want = Psi {
            a: d.a.component_mul(&a),
            omega: d.omega * rng.range(0.5, 2.0),
            b: d.b.component_mul(&b),
            t_b: rng.range(4.0, 7.0),
        };
        let s = study().sample(seed).unwrap();
        assert_eq!(s.plant_inertia_scale.to_bits(), scale.to_bits());
        let got = match s.disturbance.parts().next() {
            Some(DisturbancePart::Paper(p)) => *p,
            other => panic!("{other:?}"),
        };
        assert_eq!(got, want, "seed {seed}");
        assert_eq!(s.noise, Some(qtra_core::scenario::SensorNoise::CASE2));
    }
}

#[test]
fn turbulence_is_redrawn_per_run_and_bad_paths_are_refused() {
    let mut template = Scenario::new(ScenarioKind::Step);
    let tb = Turbulence::new(Vec3::repeat(0.1), 0.5, 200.0, 0).unwrap();
    template.disturbance = DisturbancePart::Turbulence(tb).into();
    let draws = vec![Draw {
        target: Target::Disturbance(0, "sigma".into()),
        dist: Dist::Choice(vec![0.2, 0.4]),
        relative: false,
    }];
    let sampler = ScenarioSampler::new(template, draws).unwrap();
    let (a, b) = (sampler.sample(1).unwrap(), sampler.sample(2).unwrap());
    let (ta, tb2) = match (a.disturbance.parts().next(), b.disturbance.parts().next()) {
        (Some(DisturbancePart::Turbulence(x)), Some(DisturbancePart::Turbulence(y))) => (*x, *y),
        _ => unreachable!(),
    };
    assert_ne!(ta.seed(), tb2.seed());
    assert!([0.2, 0.4].contains(&ta.sigma()[0]));
    assert_eq!(sampler.sample(1).unwrap(), a, "reproducible");
    let bad = Draw { target: Target::Reference("omega".into()), dist: Dist::Fixed(1.0), relative: false };
    let e = ScenarioSampler::new(Scenario::new(ScenarioKind::Step), vec![bad]).unwrap_err();
    assert_eq!(e.to_string(), "reference.omega names no parameter of the template scenario");
    let bad = Draw { target: Target::InertiaScale, dist: Dist::Uniform { lo: 1.0, hi: 0.5 }, relative: false };
    assert!(ScenarioSampler::new(Scenario::new(ScenarioKind::Step), vec![bad]).is_err());
}
