//! Real-time control-loop timing: one closed-loop step (controller + RK4 on
//! the nominal plant) and a whole 10 s / 1 kHz run, per controller.
//! `cargo bench --bench control_loop`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use qtra::core::prelude::*;

fn simulation(kind: ControllerKind, scenario: Scenario, duration: f64) -> Simulation<AnyController, NominalPlant> {
    let params = Params::default();
    let controller = AnyGains::default_for(kind).build(&params.inertia).unwrap();
    let plant = NominalPlant::new(&params, &scenario).unwrap();
    Simulation::new(controller, plant, scenario, &params, SimConfig { duration, ..SimConfig::default() }).unwrap()
}

fn closed_loop_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("closed_loop_step");
    group.throughput(Throughput::Elements(1));
    for kind in ControllerKind::ALL {
        // A long run so the step never runs out inside the measurement.
        let mut sim = simulation(kind, Scenario::new(ScenarioKind::Disturbance), 1.0e5);
        group.bench_function(kind.name(), |b| b.iter(|| black_box(sim.step())));
    }
    group.finish();
}

fn controller_update(c: &mut Criterion) {
    let mut group = c.benchmark_group("controller_update");
    let params = Params::default();
    let y = State::from([0.01, 0.1, -0.02, 0.05, 0.03, -0.1]);
    let r = Scenario::new(ScenarioKind::Tracking).reference.sample(0.7);
    for kind in ControllerKind::ALL {
        let mut controller = AnyGains::default_for(kind).build(&params.inertia).unwrap();
        group.bench_function(kind.name(), |b| b.iter(|| black_box(controller.update(black_box(&y), &r, 1e-3))));
    }
    group.finish();
}

fn rk4_nominal(c: &mut Criterion) {
    let params = Params::default();
    let scenario = Scenario::new(ScenarioKind::Disturbance);
    let mut plant = NominalPlant::new(&params, &scenario).unwrap();
    plant.reset(&State::from([0.01, 0.1, -0.02, 0.05, 0.03, -0.1]));
    let u = Vec3::new(1.0, -0.5, 0.2);
    c.bench_function("rk4_step/nominal", |b| b.iter(|| plant.step(black_box(0.3), &u, 1e-3)));
}

fn full_run(c: &mut Criterion) {
    let mut group = c.benchmark_group("run_10s_1kHz");
    group.sample_size(20);
    group.throughput(Throughput::Elements(10_000));
    for kind in ControllerKind::ALL {
        group.bench_function(kind.name(), |b| {
            b.iter_batched(
                || simulation(kind, Scenario::new(ScenarioKind::Tracking), 10.0),
                |mut sim| {
                    let scenario = Scenario::new(ScenarioKind::Tracking);
                    let mut m = MetricsAccumulator::new(&scenario, 1e-3, sim.steps());
                    sim.run(&mut m);
                    black_box(m.finish())
                },
                BatchSize::SmallInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, closed_loop_step, controller_update, rk4_nominal, full_run);
criterion_main!(benches);
