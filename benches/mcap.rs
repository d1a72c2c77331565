//! What MCAP logging costs next to the simulation it logs: a 10 s / 1 kHz
//! run (10 000 samples) simulated, then logged to memory and to a file, then
//! read back; and the same run logged while it runs through the streaming
//! sink. `cargo bench --bench mcap`
//!
//! Compare `mcap_10s_1khz/simulate_*` with `mcap_10s_1khz/log_*`: the issue's
//! bar is log ≤ 1 × simulate. Every log is measured in both encodings
//! (`json`, `cdr`); `simulate_and_stream_*` is the whole run with the writer
//! thread logging beside it, to compare with `simulate_*` itself.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use qtra::core::prelude::*;
use qtra::core::runner::{run, Trajectory};
use qtra::mcap::{
    read_run_bytes, write_run_to, write_run_with, Encoding, Overflow, RunInfo, StreamSink, WriterOptions,
};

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
        for encoding in Encoding::ALL {
            let e = encoding.name();
            let opts = WriterOptions { encoding, ..WriterOptions::default() };
            group.bench_function(format!("log_to_memory_{e}_{name}"), |b| {
                b.iter(|| black_box(write_run_to(Vec::with_capacity(4 << 20), &traj, &info, opts).unwrap()))
            });
            let path = dir.join(format!("qtra-bench-{}-{name}.mcap", std::process::id()));
            group.bench_function(format!("log_to_file_{e}_{name}"), |b| {
                b.iter(|| black_box(write_run_with(&path, &traj, &info, opts).unwrap()))
            });
            std::fs::remove_file(&path).ok();
            let (stats, bytes) = write_run_to(Vec::new(), &traj, &info, opts).unwrap();
            eprintln!(
                "{name} {e}: {} samples, {} messages, {} chunks, {} bytes",
                stats.samples, stats.messages, stats.chunks, stats.bytes
            );
            group.bench_function(format!("read_back_{e}_{name}"), |b| {
                b.iter(|| black_box(read_run_bytes(&bytes).unwrap()))
            });
        }
    }
    // Simulate and log at once: the loop hands samples to the writer thread.
    let params = Params::default();
    let scenario = Scenario::new(ScenarioKind::Tracking);
    for plant in PlantKind::ALL {
        let info = info(plant);
        for encoding in Encoding::ALL {
            let opts = WriterOptions { encoding, ..WriterOptions::default() };
            group.bench_function(format!("simulate_and_stream_{}_{}", encoding.name(), plant.name()), |b| {
                b.iter(|| {
                    let controller = AnyGains::default_for(ControllerKind::SmcSat).build(&params.inertia).unwrap();
                    let plant = AnyPlant::new(plant, &params, &scenario).unwrap();
                    let mut sim = Simulation::new(controller, plant, scenario, &params, SimConfig::default()).unwrap();
                    let out: Box<dyn std::io::Write + Send> = Box::new(Vec::with_capacity(4 << 20));
                    let mut sink = StreamSink::new(out, &info, 4096, Overflow::Block, opts).unwrap();
                    sim.run(&mut sink);
                    black_box(sink.finish(None).unwrap())
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, mcap_10s);
criterion_main!(benches);
