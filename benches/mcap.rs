//! What MCAP logging costs next to the simulation it logs: a 10 s / 1 kHz
//! run (10 000 samples) simulated, then logged to memory and to a file, then
//! read back; and the same run logged while it runs through the streaming
//! sink. `cargo bench --bench mcap`
//!
//! Compare `mcap_10s_1khz/simulate_*` with `mcap_10s_1khz/log_*`: the issue's
//! bar is log ≤ 1 × simulate.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use qtra::core::prelude::*;
use qtra::core::runner::{run, Trajectory};
use qtra::mcap::{read_run_bytes, write_run_to, write_run_with, Overflow, RunInfo, StreamSink, WriterOptions};

fn simulate(plant: PlantKind) -> Trajectory {
    let params = Params::default();
    let scenario = Scenario::new(ScenarioKind::Tracking);
    let controller = AnyGains::default_for(ControllerKind::SmcSat).build(&params.inertia).unwrap();
    let plant = AnyPlant::new(plant, &params, &scenario).unwrap();
    run(controller, plant, &scenario, &params, SimConfig::default()).unwrap()
}

fn info(plant: PlantKind) -> RunInfo {
    RunInfo::new("smc_sat", "tracking", plant.name(), &SimConfig::default())
        .with_gains(&AnyGains::default_for(ControllerKind::SmcSat))
}

fn mcap_10s(c: &mut Criterion) {
    let mut group = c.benchmark_group("mcap_10s_1khz");
    group.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(4));
    let dir = std::env::temp_dir();
    for plant in PlantKind::ALL {
        let name = plant.name();
        let traj = simulate(plant);
        let info = info(plant);
        group.bench_function(format!("simulate_{name}"), |b| b.iter(|| black_box(simulate(plant))));
        group.bench_function(format!("log_to_memory_{name}"), |b| {
            b.iter(|| {
                let out = Vec::with_capacity(4 << 20);
                black_box(write_run_to(out, &traj, &info, WriterOptions::default()).unwrap())
            })
        });
        let path = dir.join(format!("qtra-bench-{}-{name}.mcap", std::process::id()));
        group.bench_function(format!("log_to_file_{name}"), |b| {
            b.iter(|| black_box(write_run_with(&path, &traj, &info, WriterOptions::default()).unwrap()))
        });
        let two = WriterOptions { compression_threads: 1, ..WriterOptions::default() };
        group.bench_function(format!("log_to_memory_zstd_worker_{name}"), |b| {
            b.iter(|| black_box(write_run_to(Vec::with_capacity(4 << 20), &traj, &info, two).unwrap()))
        });
        let (stats, bytes) = write_run_to(Vec::new(), &traj, &info, WriterOptions::default()).unwrap();
        eprintln!(
            "{name}: {} samples, {} messages, {} chunks, {} bytes",
            stats.samples, stats.messages, stats.chunks, stats.bytes
        );
        group.bench_function(format!("read_back_{name}"), |b| b.iter(|| black_box(read_run_bytes(&bytes).unwrap())));
        std::fs::remove_file(&path).ok();
    }
    // Simulate and log at once: the loop hands samples to the writer thread.
    let params = Params::default();
    let scenario = Scenario::new(ScenarioKind::Tracking);
    let info = info(PlantKind::Nominal);
    group.bench_function("simulate_and_stream_nominal", |b| {
        b.iter(|| {
            let controller = AnyGains::default_for(ControllerKind::SmcSat).build(&params.inertia).unwrap();
            let plant = AnyPlant::new(PlantKind::Nominal, &params, &scenario).unwrap();
            let mut sim = Simulation::new(controller, plant, scenario, &params, SimConfig::default()).unwrap();
            let out: Box<dyn std::io::Write + Send> = Box::new(Vec::with_capacity(4 << 20));
            let mut sink = StreamSink::new(out, &info, 4096, Overflow::Block, WriterOptions::default()).unwrap();
            sim.run(&mut sink);
            black_box(sink.finish(None).unwrap())
        })
    });
    group.finish();
}

criterion_group!(benches, mcap_10s);
criterion_main!(benches);
