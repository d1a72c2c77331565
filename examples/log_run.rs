//! Simulates one run on the nominal plant and logs it as MCAP (open it in
//! Foxglove), timing the simulation and the logging separately:
//!
//! ```text
//! cargo run --release --example log_run -- OUT.mcap [CONTROLLER] [SCENARIO] [DURATION_S]
//!     [--plant=nominal|rigid_body] [--stream] [--zstd-level=N] [--zstd-threads=N]
//! ```
//!
//! Defaults: `smc_sat`, `step`, nominal plant, 10 s at 1 kHz, zstd level 1 on the writing thread. `--stream` logs through the
//! [`StreamSink`](qtra::mcap::StreamSink) writer thread while the loop runs
//! instead of after it.

use std::time::Instant;

use qtra::core::prelude::*;
use qtra::core::runner::{run, Trajectory};
use qtra::mcap::{write_run_with, LogError, Overflow, RunInfo, StreamSink, WriterOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let stream = args.iter().any(|a| a == "--stream");
    let threads: u32 = args.iter().find_map(|a| a.strip_prefix("--zstd-threads=")).map_or(Ok(0), |s| s.parse())?;
    let level: u32 = args.iter().find_map(|a| a.strip_prefix("--zstd-level=")).map_or(Ok(1), |s| s.parse())?;
    let plant_kind = match args.iter().find_map(|a| a.strip_prefix("--plant=")) {
        None => PlantKind::Nominal,
        Some(p) => PlantKind::from_name(p).ok_or_else(|| format!("unknown plant {p:?}"))?,
    };
    let options = WriterOptions { compression_threads: threads, zstd_level: level, ..WriterOptions::default() };
    let pos: Vec<&String> = args.iter().filter(|a| !a.starts_with("--")).collect();
    let Some(out) = pos.first() else {
        eprintln!("usage: log_run OUT.mcap [CONTROLLER] [SCENARIO] [DURATION_S] [--plant=P] [--stream] [--zstd-level=N] [--zstd-threads=N]");
        std::process::exit(2);
    };
    let controller = pos.get(1).map_or("smc_sat", |s| s.as_str());
    let scenario_name = pos.get(2).map_or("step", |s| s.as_str());
    let duration: f64 = pos.get(3).map_or(Ok(10.0), |s| s.parse())?;

    let kind = ControllerKind::from_name(controller).ok_or_else(|| format!("unknown controller {controller:?}"))?;
    let skind = ScenarioKind::ALL
        .into_iter()
        .find(|k| k.name() == scenario_name)
        .ok_or_else(|| format!("unknown scenario {scenario_name:?}"))?;
    let params = Params::default();
    let scenario = Scenario::new(skind);
    let config = SimConfig { duration, ..SimConfig::default() };
    let gains = AnyGains::default_for(kind);
    let info = RunInfo::new(controller, scenario_name, plant_kind.name(), &config).with_gains(&gains);

    let t0 = Instant::now();
    let stats = if stream {
        let mut sim = Simulation::new(
            gains.build(&params.inertia)?,
            AnyPlant::new(plant_kind, &params, &scenario)?,
            scenario,
            &params,
            config,
        )?;
        let mut sink = (
            MetricsAccumulator::new(&scenario, config.dt, sim.steps()),
            StreamSink::create(out.as_str(), &info, 4096, Overflow::Block, options)?,
        );
        sim.run(&mut sink);
        let (metrics, log) = sink;
        let stats = log.finish(Some(&metrics.finish()))?;
        println!("simulate + stream log: {:.2} ms", t0.elapsed().as_secs_f64() * 1e3);
        stats
    } else {
        let traj: Trajectory = run(
            gains.build(&params.inertia)?,
            AnyPlant::new(plant_kind, &params, &scenario)?,
            &scenario,
            &params,
            config,
        )?;
        let sim_s = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let stats = match write_run_with(out.as_str(), &traj, &info, options) {
            Ok(s) => s,
            Err(e @ (LogError::Create { .. } | LogError::Write { .. })) => {
                // The results are still here; only the log failed.
                eprintln!("log not written: {e}; {} samples simulated", traj.len());
                std::process::exit(1);
            }
            Err(e) => return Err(e.into()),
        };
        let log_s = t1.elapsed().as_secs_f64();
        println!("simulate: {:.2} ms, log: {:.2} ms ({:.2}x the simulation)", sim_s * 1e3, log_s * 1e3, log_s / sim_s);
        stats
    };
    println!(
        "{out}: {} samples, {} messages, {} chunks, {} bytes ({:.1} bytes/sample)",
        stats.samples,
        stats.messages,
        stats.chunks,
        stats.bytes,
        stats.bytes as f64 / stats.samples.max(1) as f64
    );
    Ok(())
}
