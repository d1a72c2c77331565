//! The Rust side of issue 15's "`qtra.simulate` ≤ 1.1× the Rust run" goal:
//! the run that `qtra.simulate(controller, scenario)` performs — shipped
//! (tuned) gains, nominal plant, 10 s at 1 kHz, every sample recorded plus
//! the metrics — timed with `Instant`, best of R repetitions (the minimum is
//! the least noisy estimate on a shared machine). Each repetition records
//! into the buffers of the one before, as `qtra.simulate` does through its
//! pool. `python/examples/bench_vs_numpy.py --rust` runs it beside the binding.
//!
//! ```text
//! cargo run --release -p qtra-py --example time_run -- [controller] [scenario] [repetitions]
//! ```

use std::time::Instant;

use qtra_core::prelude::*;
use qtra_core::runner::{run_into, Trajectory};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let controller = args.get(1).map(String::as_str).unwrap_or("smc_sat");
    let scenario = args.get(2).map(String::as_str).unwrap_or("step");
    let reps: usize = args.get(3).map(|s| s.parse()).transpose()?.unwrap_or(50);
    let kind = ControllerKind::from_name(controller).ok_or("unknown controller")?;
    let scenario = Scenario::by_name(scenario).ok_or("unknown scenario")?;
    let params = Params::default();
    let config = SimConfig::default();
    let mut times = Vec::with_capacity(reps);
    let mut checksum = 0.0;
    let mut spare: Vec<Vec<f64>> = Vec::new();
    for _ in 0..reps {
        let recycled = |len: usize| match spare.iter().position(|v| v.capacity() == len) {
            Some(i) => spare.swap_remove(i),
            None => Vec::with_capacity(len),
        };
        let t0 = Instant::now();
        let gains = qtra_tune::shipped_gains(kind);
        let empty = |n| Trajectory::with_buffers(n, recycled);
        let traj = run_into(
            gains.build(&params.inertia)?,
            NominalPlant::new(&params, &scenario)?,
            &scenario,
            &params,
            config,
            empty,
        )?;
        times.push(t0.elapsed().as_secs_f64());
        checksum += traj.state[traj.state.len() - 6];
        let t = traj;
        spare = vec![t.t, t.state, t.measured, t.reference, t.control, t.sliding, t.sliding_rate, t.mu, t.integrator];
    }
    times.sort_by(f64::total_cmp);
    println!(
        "rust runner::run {controller}/{} 10 s @ 1 kHz: best {:.3} ms, median {:.3} ms over {reps} (checksum {checksum:.6e})",
        scenario.name,
        times[0] * 1e3,
        times[reps / 2] * 1e3
    );
    Ok(())
}
