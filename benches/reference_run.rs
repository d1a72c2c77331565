//! The Rust side of the "what users would otherwise write" comparison
//! (`scripts/bench_python.py`): `smc_sat` on Case 1 (`step`) with the
//! nominal plant, 10 s at 1 kHz (`docs/MODEL.md` §4), timed two ways —
//! `runner::run` (stores the whole trajectory, as `qtra.simulate` does) and
//! the metrics-only loop — and the trajectory written out so the Python
//! script can check its numpy loop and `solve_ivp` against it.
//!
//! `cargo bench --bench reference_run [-- --duration S]`. Writes
//! `reference_run.json` (timings) and `reference_run.csv`
//! (t, x[6], u[3] per sample) to `$QTRA_BENCH_OUT`.

mod common;

use std::fmt::Write as _;
use std::hint::black_box;
use std::time::Instant;

use qtra::core::prelude::*;
use qtra::core::runner;
use serde_json::json;

fn arg(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1).cloned())
}

/// Median and minimum of `reps` timings of `f`, s.
fn time(reps: usize, mut f: impl FnMut()) -> (f64, f64) {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(|a, b| a.partial_cmp(b).unwrap());
    (t[reps / 2], t[0])
}

fn main() {
    let duration: f64 = arg("--duration").map(|s| s.parse().expect("--duration S")).unwrap_or(10.0);
    let params = Params::default();
    let scenario = Scenario::new(ScenarioKind::Step);
    let config = SimConfig { duration, ..SimConfig::default() };
    let build = || {
        let c = AnyGains::default_for(ControllerKind::SmcSat).build(&params.inertia).unwrap();
        let p = NominalPlant::new(&params, &scenario).unwrap();
        (c, p)
    };
    let reps = 31;
    let (traj_median, traj_min) = time(reps, || {
        let (c, p) = build();
        black_box(runner::run(c, p, &scenario, &params, config).unwrap());
    });
    let (metrics_median, metrics_min) = time(reps, || {
        let (c, p) = build();
        black_box(runner::run_metrics(c, p, &scenario, &params, config).unwrap());
    });
    let (c, p) = build();
    let traj = runner::run(c, p, &scenario, &params, config).unwrap();
    let n = traj.len();
    let mut csv = String::with_capacity(n * 200);
    csv.push_str("t,phi,phi_dot,theta,theta_dot,psi,psi_dot,u1,u2,u3\n");
    for k in 0..n {
        write!(csv, "{:e}", traj.t[k]).unwrap();
        for v in traj.state[6 * k..6 * k + 6].iter().chain(&traj.control[3 * k..3 * k + 3]) {
            // {:e} prints the shortest representation that round-trips.
            write!(csv, ",{v:e}").unwrap();
        }
        csv.push('\n');
    }
    let path = common::out_dir().join("reference_run.csv");
    std::fs::write(&path, csv).expect("write the trajectory");
    println!("wrote {}", path.display());
    println!(
        "smc_sat/step {duration} s ({n} steps): runner::run median {:.3} ms (min {:.3}), metrics-only median {:.3} ms (min {:.3})",
        traj_median * 1e3,
        traj_min * 1e3,
        metrics_median * 1e3,
        metrics_min * 1e3
    );
    common::write_json(
        "reference_run.json",
        &json!({
            "bench": "reference_run", "controller": "smc_sat", "scenario": "step", "plant": "nominal",
            "dt": config.dt, "duration_s": duration, "steps": n, "reps": reps,
            "trajectory_run_median_s": traj_median, "trajectory_run_min_s": traj_min,
            "metrics_run_median_s": metrics_median, "metrics_run_min_s": metrics_min,
            "machine": common::machine(),
        }),
    );
}
