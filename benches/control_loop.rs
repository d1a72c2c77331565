//! Real-time control-loop timing: one closed-loop step (controller + RK4 on
//! the nominal plant) and a whole 10 s / 1 kHz run, per controller (every
//! entry of `ControllerKind::ALL` and every law of `examples/laws/`, so new
//! controllers join by themselves);
//! the RK4 step of both plants (the rigid body's 14-state ẋ alone, and its
//! `Plant::step`, which also runs the fast allocator); the closed loop on the
//! rigid-body plant. `cargo bench --bench control_loop`; the allocators have
//! their own `benches/alloc.rs`, M-CBDCS `benches/mcbdcs.rs`; tails are in
//! `benches/latency.rs`. Results and machine: `BENCHMARKS.md`.

use std::hint::black_box;

#[path = "../examples/laws/mod.rs"]
mod laws;

use criterion::measurement::WallTime;
use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkGroup, Criterion, Throughput};
use qtra::core::controller::{GainSet, Law};
use qtra::core::nalgebra;
use qtra::core::plant::RigidBodyDynamics;
use qtra::core::prelude::*;

fn simulation<G: GainSet>(gains: G, scenario: Scenario, duration: f64) -> Simulation<G::Controller, NominalPlant> {
    let params = Params::default();
    let controller = gains.build(&params.inertia).unwrap();
    let plant = NominalPlant::new(&params, &scenario).unwrap();
    Simulation::new(controller, plant, scenario, &params, SimConfig { duration, ..SimConfig::default() }).unwrap()
}

fn bench_step<G: GainSet>(group: &mut BenchmarkGroup<'_, WallTime>, name: &str, gains: G) {
    // A long run so the step never runs out inside the measurement.
    let mut sim = simulation(gains, Scenario::new(ScenarioKind::Disturbance), 1.0e5);
    group.bench_function(name, |b| b.iter(|| black_box(sim.step())));
}

fn bench_update<G: GainSet>(group: &mut BenchmarkGroup<'_, WallTime>, name: &str, gains: G) {
    let params = Params::default();
    let y = State::from([0.01, 0.1, -0.02, 0.05, 0.03, -0.1]);
    let r = Scenario::new(ScenarioKind::Tracking).reference.sample(0.7);
    let mut controller = gains.build(&params.inertia).unwrap();
    group.bench_function(name, |b| b.iter(|| black_box(controller.update(black_box(&y), &r, 1e-3))));
}

/// Times the closed-loop step of every law of `examples/laws/`.
struct Steps<'g, 'c>(&'g mut BenchmarkGroup<'c, WallTime>);

impl laws::Visit for Steps<'_, '_> {
    fn visit<L: Law>(&mut self) {
        bench_step(self.0, L::NAME, L::Gains::default());
    }
}

/// Times the controller update of every law of `examples/laws/`.
struct Updates<'g, 'c>(&'g mut BenchmarkGroup<'c, WallTime>);

impl laws::Visit for Updates<'_, '_> {
    fn visit<L: Law>(&mut self) {
        bench_update(self.0, L::NAME, L::Gains::default());
    }
}

fn closed_loop_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("closed_loop_step");
    group.throughput(Throughput::Elements(1));
    for kind in ControllerKind::ALL {
        bench_step(&mut group, kind.name(), AnyGains::default_for(kind));
    }
    laws::for_each(&mut Steps(&mut group));
    group.finish();
}

fn controller_update(c: &mut Criterion) {
    let mut group = c.benchmark_group("controller_update");
    for kind in ControllerKind::ALL {
        bench_update(&mut group, kind.name(), AnyGains::default_for(kind));
    }
    laws::for_each(&mut Updates(&mut group));
    group.finish();
}

fn rk4_nominal(c: &mut Criterion) {
    let params = Params::default();
    let scenario = Scenario::new(ScenarioKind::Disturbance);
    let mut plant = NominalPlant::new(&params, &scenario).unwrap();
    plant.reset(&State::from([0.01, 0.1, -0.02, 0.05, 0.03, -0.1]));
    let u = Vec3::new(1.0, -0.5, 0.2);
    // ℜ at the stage times as the loop computes it, inside the timed step.
    let d = &scenario.disturbance;
    c.bench_function("rk4_step/nominal", |b| {
        b.iter(|| plant.step(black_box(0.3), &u, 1e-3, &d.stages(300, 0.3, 1e-3)))
    });
}

fn rk4_rigid_body(c: &mut Criterion) {
    let params = Params::default();
    let scenario = Scenario::new(ScenarioKind::Disturbance);
    let mut plant = RigidBodyPlant::new(&params, &scenario).unwrap();
    plant.reset(&State::from([0.01, 0.1, -0.02, 0.05, 0.03, -0.1]));
    let u = Vec3::new(1.0, -0.5, 0.2);
    // ẋ of the rigid body alone: the plant's own dynamics, rebuilt here from
    // its public parts, at its current state and held commands.
    let model = NominalModel::new(params.inertia.scaled_diagonal(scenario.plant_inertia_scale));
    let eff = Effectiveness::from_params(&params).unwrap();
    let dynamics = RigidBodyDynamics {
        model: &model,
        eff: &eff,
        k_thrust: params.k_thrust,
        motor_tau: params.motor_tau,
        servo_tau: params.servo_tau,
        tilt_rate_max: params.tilt_rate_max,
        failed: None,
        rotor_inertia: params.rotor_inertia,
        disturbance: |t| scenario.disturbance_at(t),
    };
    plant.step(0.0, &u, 1e-3, &scenario.disturbance.stages(0, 0.0, 1e-3));
    let x = *plant.state();
    // Commands = the actuators' present values (a step near trim).
    let (speeds, tilts) = (plant.rotor_speeds(), plant.tilts());
    let cmd = nalgebra::SVector::<f64, 8>::from_fn(|i, _| if i < 4 { speeds[i] } else { tilts[i - 4] });
    c.bench_function("rk4_step/rigid_body", |b| {
        b.iter(|| rk4_step(&dynamics, black_box(0.3), black_box(&x), &cmd, 1e-3))
    });
    let d = &scenario.disturbance;
    c.bench_function("plant_step/rigid_body (allocation + RK4)", |b| {
        b.iter(|| plant.step(black_box(0.3), &u, 1e-3, &d.stages(300, 0.3, 1e-3)))
    });
}

/// The real-time allocator of the rigid-body plant alone, on a hover wrench
/// with a small torque and one at the torque limits u_max (the SOCP allocator
/// of `qtra-alloc` and the allocation helper's own benches: `benches/alloc.rs`).
fn fast_allocation(c: &mut Criterion) {
    let params = Params::default();
    let allocator = FastAllocator::from_params(&params).unwrap();
    let weight = params.mass * params.g;
    let mut group = c.benchmark_group("fast_allocation");
    for (name, torque) in [("inside", [1.0, -0.5, 0.2]), ("at_torque_limits", [12.0, -12.0, 4.0])] {
        let wrench = Wrench::new(weight, torque[0], torque[1], torque[2]);
        group.bench_function(name, |b| b.iter(|| black_box(allocator.allocate(black_box(&wrench)))));
    }
    group.finish();
}

fn rigid_body_loop(c: &mut Criterion) {
    let mut group = c.benchmark_group("closed_loop_step_rigid_body");
    group.throughput(Throughput::Elements(1));
    let params = Params::default();
    let scenario = Scenario::new(ScenarioKind::Disturbance);
    for kind in ControllerKind::ALL {
        let controller = AnyGains::default_for(kind).build(&params.inertia).unwrap();
        let plant = RigidBodyPlant::new(&params, &scenario).unwrap();
        let config = SimConfig { duration: 1.0e5, ..SimConfig::default() };
        let mut sim = Simulation::new(controller, plant, scenario, &params, config).unwrap();
        group.bench_function(kind.name(), |b| b.iter(|| black_box(sim.step())));
    }
    group.finish();
}

fn full_run(c: &mut Criterion) {
    let mut group = c.benchmark_group("run_10s_1kHz");
    group.sample_size(20);
    group.throughput(Throughput::Elements(10_000));
    for kind in ControllerKind::ALL {
        group.bench_function(kind.name(), |b| {
            b.iter_batched(
                || simulation(AnyGains::default_for(kind), Scenario::new(ScenarioKind::Tracking), 10.0),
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

criterion_group!(
    benches,
    closed_loop_step,
    controller_update,
    rk4_nominal,
    rk4_rigid_body,
    fast_allocation,
    rigid_body_loop,
    full_run
);
criterion_main!(benches);
