//! Shared by the harness-less bench binaries: where results go and the
//! simulation every bench builds the same way.

#![allow(dead_code)] // each bench binary uses a different subset

use std::path::PathBuf;

use qtra::core::prelude::*;

/// `$QTRA_BENCH_OUT`, else `target/qtra-bench` of the workspace; created.
pub fn out_dir() -> PathBuf {
    let dir = std::env::var_os("QTRA_BENCH_OUT")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target").join("qtra-bench"));
    std::fs::create_dir_all(&dir).expect("create the bench output directory");
    dir
}

/// Writes `value` as pretty JSON to `out_dir()/name` and says where.
pub fn write_json(name: &str, value: &serde_json::Value) {
    let path = out_dir().join(name);
    std::fs::write(&path, serde_json::to_string_pretty(value).unwrap() + "\n").expect("write bench JSON");
    println!("wrote {}", path.display());
}

/// `--quick` on the command line (after `cargo bench --bench x --`): fewer
/// steps, for a smoke run; `cargo bench` itself passes `--bench`, ignored.
pub fn quick() -> bool {
    std::env::args().any(|a| a == "--quick")
}

/// The shipped controller of `kind` on the nominal plant of `scenario`, 1 kHz.
pub fn simulation(kind: ControllerKind, scenario: Scenario, duration: f64) -> Simulation<AnyController, NominalPlant> {
    let params = Params::default();
    let controller = AnyGains::default_for(kind).build(&params.inertia).unwrap();
    let plant = NominalPlant::new(&params, &scenario).unwrap();
    Simulation::new(controller, plant, scenario, &params, SimConfig { duration, ..SimConfig::default() }).unwrap()
}

/// `lscpu`'s model name and the core count, for the result files.
pub fn machine() -> serde_json::Value {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_default();
    let cores = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    serde_json::json!({ "cpu": cpu, "cores": cores, "loadavg_at_start": load.trim() })
}

/// The scheduling policy of this process (`/proc/self/stat` field 41):
/// `"other"` (the default time-sharing one), `"fifo"`, `"rr"`, ….
pub fn sched_policy() -> &'static str {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the parenthesised command name; policy is field 41 overall.
    let rest = stat.rsplit_once(')').map(|(_, r)| r).unwrap_or("");
    match rest.split_whitespace().nth(38).and_then(|p| p.parse::<u32>().ok()) {
        Some(0) => "other",
        Some(1) => "fifo",
        Some(2) => "rr",
        Some(3) => "batch",
        Some(5) => "idle",
        _ => "unknown",
    }
}

/// The tuning problem the M-CBDCS benches time: smc_sat's nine gains
/// (c, η, φ_b per channel) in a box around the shipped ones, cost = the sum
/// over channels of ITAE + 10⁻³·chattering of a `duration` s Case 1 run at
/// 1 kHz on the nominal plant — a closed-loop cost as `docs/MODEL.md` §8
/// describes (its own problem, so the benches do not depend on which
/// fitness the tuner ships).
pub fn tuning_problem(duration: f64) -> qtra::tune::FnProblem<impl Fn(&[f64]) -> f64 + Sync> {
    let lo = [1.0, 1.0, 1.0, 0.1, 0.1, 0.1, 0.005, 0.005, 0.005];
    let hi = [20.0, 20.0, 20.0, 10.0, 10.0, 10.0, 0.2, 0.2, 0.2];
    let bounds = qtra::tune::Bounds::new(lo.to_vec(), hi.to_vec()).unwrap();
    qtra::tune::FnProblem::new(bounds, move |x: &[f64]| {
        let params = Params::default();
        let scenario = Scenario::new(ScenarioKind::Step);
        let gains = SmcSatGains {
            c: Vec3::new(x[0], x[1], x[2]),
            eta: Vec3::new(x[3], x[4], x[5]),
            phi: Vec3::new(x[6], x[7], x[8]),
        };
        let Ok(controller) = SmcSat::new(gains, &params.inertia) else { return f64::INFINITY };
        let plant = NominalPlant::new(&params, &scenario).unwrap();
        let config = SimConfig { duration, ..SimConfig::default() };
        let m = qtra::core::runner::run_metrics(controller, plant, &scenario, &params, config).unwrap();
        let itae: f64 = m.get("itae").unwrap().iter().sum();
        let chattering: f64 = m.get("chattering").unwrap().iter().sum();
        itae + 1e-3 * chattering
    })
}
