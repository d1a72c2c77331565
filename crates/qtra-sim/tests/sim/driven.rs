use qtra_core::closed_loop::{Observation, SimConfig, Simulation};
use qtra_core::lanes::{gather3, Lanes};
use qtra_core::params::Params;
use qtra_core::plant::NominalPlant;
use qtra_core::scenario::{Scenario, ScenarioKind, SensorFault, SensorFaultKind};
use qtra_core::Vec3;
use qtra_sim::driven::*;
use qtra_sim::lanes::{Isa, WIDTH};

fn bits(o: &Observation) -> Vec<u64> {
    let r = &o.reference;
    o.x.iter().chain(o.y.iter()).chain(r.r.iter()).chain(r.rd.iter()).chain(r.rdd.iter()).map(|v| v.to_bits()).collect()
}

/// Episode `e` of lane `l`: a scenario of every paper case, faults and
/// inertia scales that differ.
fn episode(l: usize, e: usize, h: f64, steps: usize) -> Simulation<'static, External, NominalPlant> {
    let params = Params::default();
    let i = l + 3 * e;
    let mut scenario = Scenario::new(ScenarioKind::ALL[i % 4]);
    scenario.plant_inertia_scale = 0.85 + 0.05 * (i % 5) as f64;
    scenario.x0[2 * (i % 3)] = 0.01 * (i % 7) as f64;
    scenario.sensor_fault = [
        None,
        Some(SensorFault { kind: SensorFaultKind::Nan { component: 1 }, start: 0.01, end: 0.02 }),
        Some(SensorFault { kind: SensorFaultKind::Dropout, start: 0.005, end: 0.007 }),
    ][i % 3];
    let config = SimConfig { dt: h, duration: steps as f64 * h, seed: 100 + i as u64 };
    let plant = NominalPlant::new(&params, &scenario).unwrap();
    Simulation::new(External, plant, scenario, &params, config).unwrap()
}

/// Lanes and their own simulations, episodes restarted at different
/// steps, lanes left out and uneven torques: every observation the same bits.
fn agree(isa: Isa, substeps: usize) {
    let (h, steps) = (1e-3, 40 * substeps + 1);
    let params = Params::default();
    let mut lanes = DrivenLanes::new(&params, h, isa).unwrap();
    let mut sims: Vec<Simulation<External, NominalPlant>> = (0..WIDTH).map(|l| episode(l, 0, h, steps)).collect();
    let mut episodes = [0; WIDTH];
    for (l, sim) in sims.iter_mut().enumerate() {
        lanes.start(l, sim).unwrap();
        assert_eq!(bits(&lanes.observation(l).unwrap()), bits(sim.observe().unwrap()), "lane {l} at start");
    }
    for step in 0..120 {
        // Lane 3 sits out every third step; lane l restarts every 9 + 5l steps.
        let active = core::array::from_fn(|l| !(l == 3 && step % 3 == 0));
        let raw: [Vec3; WIDTH] = core::array::from_fn(|l| {
            let a = (step as f64 * 0.37 + l as f64).sin();
            match (step + l) % 11 {
                0 => Vec3::new(f64::NAN, 1.0, 0.0),
                1 => Vec3::new(40.0, -40.0, 9.0),
                _ => Vec3::new(3.0 * a, -2.0 * a, a),
            }
        });
        lanes.advance(&gather3(|l| raw[l].into()), active, substeps).unwrap();
        for l in 0..WIDTH {
            if active[l] {
                for _ in 0..substeps {
                    sims[l].act(&raw[l]).unwrap();
                }
            }
            let o = sims[l].observe().unwrap();
            assert_eq!(bits(&lanes.observation(l).unwrap()), bits(o), "{isa:?} lane {l} step {step}");
            assert_eq!(lanes.observation(l).unwrap().k, o.k);
            if step % (9 + 5 * l) == 8 {
                episodes[l] += 1;
                sims[l] = episode(l, episodes[l], h, steps);
                lanes.start(l, &sims[l]).unwrap();
                assert_eq!(bits(&lanes.observation(l).unwrap()), bits(sims[l].observe().unwrap()));
            }
        }
    }
}

#[test]
fn every_lane_is_its_own_simulation_bit_for_bit() {
    let mut isas = vec![Isa::Baseline];
    if Isa::detect() == Isa::Avx2 {
        isas.push(Isa::Avx2);
    }
    for isa in isas {
        for substeps in [1, 3] {
            agree(isa, substeps);
        }
    }
}

#[test]
fn lanes_in_lockstep_on_one_scenario_share_its_reference_and_disturbance() {
    // Case 3 (ℜ a sine) and Case 4 (a hybrid reference), all lanes the
    // same scenario: the shared path, still each simulation's bits.
    for kind in [ScenarioKind::Disturbance, ScenarioKind::Tracking, ScenarioKind::Noise] {
        let params = Params::default();
        let h = 1e-3;
        let mut lanes = DrivenLanes::new(&params, h, Isa::detect()).unwrap();
        let mut sims: Vec<_> = (0..WIDTH)
            .map(|l| {
                let scenario = Scenario::new(kind);
                let config = SimConfig { dt: h, duration: 0.5, seed: l as u64 };
                Simulation::new(External, NominalPlant::new(&params, &scenario).unwrap(), scenario, &params, config)
                    .unwrap()
            })
            .collect();
        for (l, s) in sims.iter().enumerate() {
            lanes.start(l, s).unwrap();
        }
        let raw = [Vec3::new(1.0, -0.5, 0.2); WIDTH];
        for _ in 0..100 {
            lanes.advance(&gather3(|l| raw[l].into()), [true; WIDTH], 2).unwrap();
            for (l, s) in sims.iter_mut().enumerate() {
                s.act(&raw[l]).unwrap();
                s.act(&raw[l]).unwrap();
                assert_eq!(bits(&lanes.observation(l).unwrap()), bits(s.observe().unwrap()), "{kind:?}");
            }
        }
    }
}

#[test]
fn a_step_allocates_nothing() {
    // The counting allocator is the test binary's (`crate::lanes`' tests).
    let params = Params::default();
    let h = 1e-3;
    let mut lanes = DrivenLanes::new(&params, h, Isa::detect()).unwrap();
    for l in 0..WIDTH {
        lanes.start(l, &episode(l, 0, h, 400)).unwrap();
    }
    let raw = [Lanes::splat(0.5), Lanes::splat(-0.5), Lanes::splat(0.1)];
    qtra_testkit::assert_counting();
    let (r, n) = qtra_testkit::allocations_in(|| {
        (0..100).try_for_each(|i| lanes.advance(&raw, core::array::from_fn(|l| (i + l) % 3 != 0), 2))
    });
    assert_eq!((r, n), (Ok(()), 0));
}

#[test]
fn a_lane_not_started_or_out_of_steps_is_refused() {
    let params = Params::default();
    let h = 1e-3;
    let mut lanes = DrivenLanes::new(&params, h, Isa::detect()).unwrap();
    assert!(lanes.observation(1).is_none());
    let raw = [Lanes::splat(0.0); 3];
    assert_eq!(lanes.advance(&raw, [true, false, false, false], 1), Err(0));
    let sim = episode(0, 0, h, 3);
    lanes.start(0, &sim).unwrap();
    lanes.advance(&raw, [true, false, false, false], 2).unwrap();
    assert_eq!(lanes.advance(&raw, [true, false, false, false], 1), Err(0));
    let other = episode(0, 0, 2e-3, 3);
    assert!(lanes.start(1, &other).is_err());
}
