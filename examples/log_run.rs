//! Simulates one run on the nominal plant and logs it as MCAP (open it in
//! Foxglove), timing the simulation and the logging separately:
//!
//! ```text
//! cargo run --release --example log_run -- OUT.mcap [CONTROLLER] [SCENARIO] [DURATION_S]
//!     [--plant=nominal|rigid_body] [--encoding=json|cdr] [--stream] [--sim-only] [--zstd-level=N]
//! ```
//!
//! Defaults: `smc_sat`, `step`, nominal plant, 10 s at 1 kHz, JSON, zstd level 1. `--stream` logs through the
//! [`StreamSink`](qtra::mcap::StreamSink) writer thread while the loop runs
//! instead of after it.

use std::time::Instant;

use qtra::core::prelude::*;
use qtra::core::runner::{run, Trajectory};
use qtra::mcap::{write_run_with, Encoding, LogError, Overflow, RunInfo, StreamSink, WriterOptions};

/// CPU time of this thread, s, or `None` off Linux: on a shared machine
/// wall time also counts the time spent waiting for a core, CPU time does
/// not, so the ratio of CPU times is the one to compare.
#[cfg(target_os = "linux")]
fn thread_cpu_s() -> Option<f64> {
    #[repr(C)]
    struct Timespec {
        sec: i64,
        nsec: i64,
    }
    extern "C" {
        fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
    }
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut ts = Timespec { sec: 0, nsec: 0 };
    // SAFETY: clock_gettime writes one timespec (two longs on 64-bit Linux) to a valid pointer.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    (rc == 0 && cfg!(target_pointer_width = "64")).then_some(ts.sec as f64 + ts.nsec as f64 * 1e-9)
}

#[cfg(not(target_os = "linux"))]
fn thread_cpu_s() -> Option<f64> {
    None
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let stream = args.iter().any(|a| a == "--stream");
    // Simulate only (for instruction-count comparisons: `perf stat`).
    let sim_only = args.iter().any(|a| a == "--sim-only");
    let level: i32 = args.iter().find_map(|a| a.strip_prefix("--zstd-level=")).map_or(Ok(1), |s| s.parse())?;
    let encoding =
        args.iter().find_map(|a| a.strip_prefix("--encoding=")).map_or(Ok(Encoding::Json), Encoding::from_name)?;
    let plant_kind = match args.iter().find_map(|a| a.strip_prefix("--plant=")) {
        None => PlantKind::Nominal,
        Some(p) => PlantKind::from_name(p).ok_or_else(|| format!("unknown plant {p:?}"))?,
    };
    let options = WriterOptions { encoding, zstd_level: level, ..WriterOptions::default() };
    let pos: Vec<&String> = args.iter().filter(|a| !a.starts_with("--")).collect();
    let Some(out) = pos.first() else {
        eprintln!("usage: log_run OUT.mcap [CONTROLLER] [SCENARIO] [DURATION_S] [--plant=P] [--encoding=E] [--stream] [--zstd-level=N]");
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
        let c0 = thread_cpu_s();
        let traj: Trajectory = run(
            gains.build(&params.inertia)?,
            AnyPlant::new(plant_kind, &params, &scenario)?,
            &scenario,
            &params,
            config,
        )?;
        let sim_s = t0.elapsed().as_secs_f64();
        let c1 = thread_cpu_s();
        if sim_only {
            println!("simulate: {:.2} ms, {} samples", sim_s * 1e3, traj.len());
            return Ok(());
        }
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
        let c2 = thread_cpu_s();
        println!(
            "wall: simulate {:.2} ms, log {:.2} ms ({:.2}x the simulation)",
            sim_s * 1e3,
            log_s * 1e3,
            log_s / sim_s
        );
        if let (Some(c0), Some(c1), Some(c2)) = (c0, c1, c2) {
            let (sim_c, log_c) = (c1 - c0, c2 - c1);
            println!(
                "cpu:  simulate {:.2} ms, log {:.2} ms ({:.2}x the simulation)",
                sim_c * 1e3,
                log_c * 1e3,
                log_c / sim_c
            );
        }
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
