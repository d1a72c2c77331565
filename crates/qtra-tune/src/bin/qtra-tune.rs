//! The tuning command line.
//!
//! ```text
//! qtra-tune tune    [--out crates/qtra-shipped/tuned.json] [--evals 2400] [--seed 0] [--threads N] [--plant both]
//!                   [--controllers annsmc,cnnsmc,dipid,smc,smc_sat,stsmc] [--method mcbdcs]
//! qtra-tune compare [--seeds 11] [--first-seed 0] [--evals 20000] [--dims 10,30]
//!                   [--functions a,b] [--set key=value,...] [--methods mcbdcs,pso,cmaes,bipop-cmaes]
//!                   [--suite plain|shifted] [--verbose]
//! qtra-tune speed   [--evals 400] [--repeats 3] [--controller smc_sat]
//! qtra-tune eq28    [--evals 2400] [--seed 0]
//! ```
//!
//! `tune` writes the shipped parameter sets with a progress line per
//! controller on stderr; `compare` prints the table of medians of M-CBDCS, the standard PSO
//! and restart CMA-ES at equal budgets; `speed` measures closed-loop evaluations per second on 1 and 2
//! threads and the parallel efficiency; `eq28` fits ANNSMC's networks to
//! eq (28) on samples from closed-loop runs of the shipped ANNSMC and
//! reports the fitness and the closed-loop cost before and after.
//!
//! An unknown flag, a flag of another command or a value that does not
//! parse is refused with one line on stderr and exit status 2, before any
//! work starts: this is the tool that writes the shipped gains, and a
//! mistyped flag must not silently tune with the defaults. A failure while
//! running (an unwritable `--out`) exits with status 1.
#![warn(missing_docs)]

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};

use clap::{Args, Parser, Subcommand};
use qtra_core::controller::{AnyGains, ControllerKind, ParamSet};
use qtra_core::plant::PlantKind;
use qtra_core::scenario::ScenarioKind;
use qtra_tune::functions::{ShiftedRotated, TestFunction};
use qtra_tune::shipped::{Entry, TunedFile};
use qtra_tune::{minimize, supervised, tuning, Budget, McbdcsSettings, Method, Observer, Problem, ProgressLine};

type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;

/// M-CBDCS tuning of the qtra controllers.
#[derive(Parser)]
#[command(name = "qtra-tune", arg_required_else_help = false)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Tune every controller and write the shipped parameter sets.
    Tune(TuneArgs),
    /// Medians of M-CBDCS, PSO and CMA-ES on the test functions at equal budgets.
    Compare(CompareArgs),
    /// Closed-loop evaluations per second on 1 and 2 threads.
    Speed(SpeedArgs),
    /// Fit ANNSMC's networks to eq (28) and compare closed-loop costs.
    Eq28(Eq28Args),
}

#[derive(Args)]
struct TuneArgs {
    /// Where the tuned parameter sets are written (JSON).
    #[arg(long, default_value = "crates/qtra-shipped/tuned.json")]
    out: PathBuf,
    /// Cost evaluations per controller.
    #[arg(long, default_value_t = 2400)]
    evals: usize,
    /// The optimizer's seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Worker threads; 0 is rayon's default (one per core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Controllers to tune, comma-separated.
    #[arg(long, value_delimiter = ',', value_parser = controller, default_value = ALL_CONTROLLERS)]
    controllers: Vec<ControllerKind>,
    /// The optimizer: mcbdcs or pso.
    #[arg(long, value_parser = method, default_value = "mcbdcs")]
    method: Method,
    /// The plants every scenario is flown on: nominal, rigid_body or both
    /// (the cost averaged over all the runs; the shipped gains).
    #[arg(long, value_parser = plants, default_value = "both")]
    plant: Plants,
}

/// `--plant`'s value.
#[derive(Debug, Clone)]
struct Plants(Vec<PlantKind>);

fn plants(name: &str) -> std::result::Result<Plants, String> {
    match name {
        "both" => Ok(Plants(PlantKind::ALL.to_vec())),
        _ => PlantKind::from_name(name)
            .map(|p| Plants(vec![p]))
            .ok_or_else(|| format!("unknown plant {name:?}; expected one of: nominal, rigid_body, both")),
    }
}

#[derive(Args)]
struct CompareArgs {
    /// Seeds per function and dimension.
    #[arg(long, default_value_t = 11)]
    seeds: u64,
    /// The first seed.
    #[arg(long, default_value_t = 0)]
    first_seed: u64,
    /// Cost evaluations per run.
    #[arg(long, default_value_t = 20_000)]
    evals: usize,
    /// Dimensions, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "10,30")]
    dims: Vec<usize>,
    /// Test functions, comma-separated (default: all).
    #[arg(long, value_delimiter = ',', value_parser = test_function)]
    functions: Vec<TestFunction>,
    /// M-CBDCS settings to override, as key=value, comma-separated.
    #[arg(long, value_delimiter = ',', value_parser = setting)]
    set: Vec<(String, f64)>,
    /// Methods, comma-separated (mcbdcs, pso, cmaes, bipop-cmaes, acmaes, bipop-acmaes, acmaes-transform).
    #[arg(long, value_delimiter = ',', value_parser = method_name, default_value = "mcbdcs,pso,cmaes,bipop-cmaes")]
    methods: Vec<String>,
    /// plain: the functions as they are; shifted: CEC-style shifted and rotated instances.
    #[arg(long, value_parser = suite, default_value = "plain")]
    suite: String,
    /// Print every seed's result on stderr.
    #[arg(long)]
    verbose: bool,
}

#[derive(Args)]
struct SpeedArgs {
    /// Cost evaluations per timed run.
    #[arg(long, default_value_t = 400)]
    evals: usize,
    /// Timed runs per thread count; the best is reported.
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    /// The controller whose closed-loop cost is timed.
    #[arg(long, value_parser = controller, default_value = "smc_sat")]
    controller: ControllerKind,
}

#[derive(Args)]
struct Eq28Args {
    /// Cost evaluations of the fit.
    #[arg(long, default_value_t = 2400)]
    evals: usize,
    /// The optimizer's seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

const ALL_CONTROLLERS: &str = "annsmc,cnnsmc,dipid,smc,smc_sat,stsmc";

fn controller(name: &str) -> std::result::Result<ControllerKind, String> {
    ControllerKind::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
        format!("expected one of: {}", names.join(", "))
    })
}

fn method(name: &str) -> std::result::Result<Method, String> {
    Method::from_name(name).map_err(|e| e.to_string())
}

fn suite(name: &str) -> std::result::Result<String, String> {
    match name {
        "plain" | "shifted" => Ok(name.to_string()),
        _ => Err("expected one of: plain, shifted".into()),
    }
}

fn method_name(name: &str) -> std::result::Result<String, String> {
    method(name).map(|_| name.to_string())
}

fn test_function(name: &str) -> std::result::Result<TestFunction, String> {
    TestFunction::from_name(name).map_err(|e| e.to_string())
}

/// The McbdcsSettings fields `--set` may override.
const SETTINGS: &[&str] = &[
    "particles",
    "communities",
    "sync_interval",
    "decision_threshold",
    "learning_factor",
    "w_start",
    "w_end",
    "c1",
    "c2",
    "vmax_fraction",
    "elite",
    "reseed",
    "local_search",
    "local_search_max",
    "local_search_jump",
    "local_search_final",
];

fn setting(kv: &str) -> std::result::Result<(String, f64), String> {
    let (k, v) = kv.split_once('=').ok_or("expected key=value")?;
    if !SETTINGS.contains(&k) {
        return Err(format!("unknown setting {k:?}; expected one of: {}", SETTINGS.join(", ")));
    }
    let x: f64 = v.parse().map_err(|_| format!("{k}: expected a number, got {v:?}"))?;
    Ok((k.to_string(), x))
}

fn apply(settings: &mut McbdcsSettings, key: &str, x: f64) {
    match key {
        "particles" => settings.particles = x as usize,
        "communities" => settings.communities = x as usize,
        "sync_interval" => settings.sync_interval = x as usize,
        "decision_threshold" => settings.decision_threshold = x,
        "learning_factor" => settings.learning_factor = x,
        "w_start" => settings.w_start = x,
        "w_end" => settings.w_end = x,
        "c1" => settings.c1 = x,
        "c2" => settings.c2 = x,
        "vmax_fraction" => settings.vmax_fraction = x,
        "elite" => settings.elite = x != 0.0,
        "reseed" => settings.reseed = x != 0.0,
        "local_search" => settings.local_search = x,
        "local_search_max" => settings.local_search_max = x,
        "local_search_jump" => settings.local_search_jump = x as u32,
        "local_search_final" => settings.local_search_final = x,
        _ => unreachable!("`setting` admits only the SETTINGS keys"),
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn compare(a: &CompareArgs) -> Result<()> {
    use rayon::prelude::*;
    let (seeds, first, evals) = (a.seeds, a.first_seed, a.evals);
    let mut settings = McbdcsSettings::default();
    for (k, x) in &a.set {
        apply(&mut settings, k, *x);
    }
    let methods: Vec<(String, Method)> = a
        .methods
        .iter()
        .map(|m| (m.clone(), if m == "mcbdcs" { Method::Mcbdcs(settings) } else { method(m).expect("parsed") }))
        .collect();
    let shifted = a.suite == "shifted";
    let header: Vec<String> = methods.iter().map(|(n, _)| format!("{n} median")).collect();
    println!("| function | dim | {} | M-CBDCS ≤ best other |", header.join(" | "));
    println!("|---|---|{}---|", "---|".repeat(methods.len()));
    for &dim in &a.dims {
        for f in TestFunction::ALL.into_iter().filter(|f| a.functions.is_empty() || a.functions.contains(f)) {
            let mut medians = Vec::new();
            for (name, m) in &methods {
                // Seeds in parallel, each run on the calling worker: a run's result depends
                // only on its seed, so the table is the same for any number of threads.
                let runs: Vec<std::result::Result<f64, qtra_core::Error>> = (first..first + seeds)
                    .into_par_iter()
                    .map(|seed| {
                        let b = Budget::evaluations(evals);
                        if shifted {
                            // The instance's own seed, apart from the optimizer's.
                            let p = ShiftedRotated::new(f, dim, 1000 + seed)?;
                            minimize(&p, *m, b, seed, None).map(|r| r.fun)
                        } else {
                            minimize(&f.problem(dim)?, *m, b, seed, None).map(|r| r.fun)
                        }
                    })
                    .collect();
                let mut v = runs.into_iter().collect::<std::result::Result<Vec<f64>, _>>()?;
                if a.verbose {
                    eprintln!("{} {dim} {name} {:?}", f.name(), v);
                }
                medians.push(median(&mut v));
            }
            let ours = methods.iter().position(|(n, _)| n == "mcbdcs").map(|i| medians[i]);
            let best_other = methods
                .iter()
                .zip(&medians)
                .filter(|((n, _), _)| n != "mcbdcs")
                .map(|(_, m)| *m)
                .fold(f64::INFINITY, f64::min);
            let verdict = match ours {
                Some(o) if o <= best_other || (o <= 1e-8 && best_other <= 1e-8) => "yes",
                Some(_) => "no",
                None => "-",
            };
            let cells: Vec<String> = medians.iter().map(|m| format!("{m:.3e}")).collect();
            println!("| {} | {dim} | {} | {verdict} |", f.name(), cells.join(" | "));
        }
    }
    println!(
        "\n{} suite, {seeds} seeds ({first}..{}), {evals} evaluations each; ties: both ≤ 1e-8.",
        if shifted { "shifted-rotated (instance seed 1000 + seed)" } else { "plain" },
        first + seeds
    );
    Ok(())
}

const ALL_SCENARIOS: [ScenarioKind; 4] =
    [ScenarioKind::Step, ScenarioKind::Noise, ScenarioKind::Disturbance, ScenarioKind::Tracking];

fn tune_cmd(a: &TuneArgs, args: &[String]) -> Result<()> {
    let (evals, seed, method) = (a.evals, a.seed, a.method);
    let threads = (a.threads > 0).then_some(a.threads);
    // Refused before the minutes of tuning, not after them.
    let dir = a.out.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
    if !dir.is_dir() {
        return Err(format!("cannot write --out {}: {} is not a directory", a.out.display(), dir.display()).into());
    }
    let mut file = TunedFile {
        format: 1,
        command: format!("cargo run --release -p qtra-tune --bin qtra-tune -- {}", args.join(" ")),
        method: method.name().into(),
        seed,
        evaluations: evals,
        particles: method.particles(),
        communities: match method {
            Method::Mcbdcs(s) => s.communities,
            Method::Pso(_) | Method::Cmaes(_) => 1,
        },
        scenarios: ALL_SCENARIOS.iter().map(|s| s.name().to_string()).collect(),
        plants: a.plant.0.iter().map(|p| p.name().to_string()).collect(),
        cost: "J = mean over (plant, scenario) runs of sum_channels [ITAE/|A| + 1e-3 chattering/u_max + saturation share], 10 s at 1 kHz, noise seed 0, inside each law's stability conditions (qtra_tune::tuning)".into(),
        note: "tuned with the same optimizer, budget and seed for every controller".into(),
        controllers: Default::default(),
    };
    println!("| controller | dim | default cost | tuned cost | itae | chattering | saturation | evals | s | evals/s |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for &kind in &a.controllers {
        let name = kind.name();
        let observers: Vec<Box<dyn Observer>> = vec![Box::new(ProgressLine::new(format!("{name:>8}")))];
        let cost =
            tuning::ClosedLoopCost::new(tuning::GainSpace::new(kind)?, &ALL_SCENARIOS)?.with_plants(&a.plant.0)?;
        let t = tuning::tune_with(&cost, method, Budget::evaluations(evals), seed, threads, observers)?;
        let secs = t.run.elapsed.as_secs_f64();
        println!(
            "| {name} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {} | {:.1} | {:.0} |",
            t.run.x.len(),
            t.default_cost.total,
            t.cost.total,
            t.cost.itae,
            t.cost.chattering,
            t.cost.saturation,
            t.run.evaluations,
            secs,
            t.run.evaluations as f64 / secs
        );
        let gains = t
            .gains
            .params()
            .iter()
            .enumerate()
            .map(|(i, p)| (p.name.to_string(), t.gains.values(i).to_vec()))
            .collect();
        let terms = [("itae", t.cost.itae), ("chattering", t.cost.chattering), ("saturation", t.cost.saturation)];
        file.controllers.insert(
            name.to_string(),
            Entry {
                gains,
                cost: t.cost.total,
                default_cost: t.default_cost.total,
                cost_terms: terms.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
                evaluations: t.run.evaluations,
                seconds: (secs * 10.0).round() / 10.0,
            },
        );
    }
    let text = serde_json::to_string_pretty(&file).expect("plain data serialises");
    let out = &a.out;
    std::fs::write(out, text + "\n").map_err(|e| format!("cannot write --out {}: {e}", out.display()))?;
    eprintln!("wrote {}", out.display());
    Ok(())
}

/// CPU seconds (user + system) this process has used, from
/// `/proc/self/stat` (Linux; `None` elsewhere). Assumes 100 ticks/s, the
/// Linux default.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn speed(a: &SpeedArgs) -> Result<()> {
    let (evals, repeats, kind) = (a.evals, a.repeats, a.controller);
    let name = kind.name();
    let cost = tuning::ClosedLoopCost::new(tuning::GainSpace::new(kind)?, &ALL_SCENARIOS)?;
    // Best of `repeats` wall times per thread count, alternating 1 and 2 so
    // that a change in the machine's load hits both alike.
    let mut best = [f64::INFINITY; 2];
    let mut cpu = [f64::INFINITY; 2];
    let mut fun = [0u64; 2];
    for _ in 0..repeats.max(1) {
        for (i, threads) in [1, 2].into_iter().enumerate() {
            let c0 = cpu_seconds();
            let r = minimize(&cost, Method::default(), Budget::evaluations(evals), 0, Some(threads))?;
            if let (Some(a), Some(b)) = (c0, cpu_seconds()) {
                cpu[i] = cpu[i].min(b - a);
            }
            best[i] = best[i].min(r.elapsed.as_secs_f64());
            fun[i] = r.fun.to_bits();
        }
    }
    for (i, threads) in [1, 2].into_iter().enumerate() {
        println!(
            "{name}: {threads} thread(s): {evals} evaluations ({} closed-loop runs of 10 s at 1 kHz): best of {repeats} {:.2} s = {:.1} evals/s, CPU {:.2} s",
            evals * ALL_SCENARIOS.len(),
            best[i],
            evals as f64 / best[i],
            cpu[i]
        );
    }
    println!(
        "parallel efficiency on 2 threads: {:.1} % (wall), CPU time 2 vs 1 thread: {:.3}x, same result: {}",
        100.0 * best[0] / (2.0 * best[1]),
        cpu[1] / cpu[0],
        fun[0] == fun[1]
    );
    // Load balance, which a busy machine cannot distort: how the 2-thread
    // run's evaluations were shared between the two workers. The efficiency
    // an idle machine would show is bounded by balance / CPU ratio.
    let counted = Counted { inner: &cost, per_thread: [AtomicUsize::new(0), AtomicUsize::new(0)] };
    minimize(&counted, Method::default(), Budget::evaluations(evals), 0, Some(2))?;
    let n: Vec<usize> = counted.per_thread.iter().map(|a| a.load(Ordering::Relaxed)).collect();
    let balance = (n[0] + n[1]) as f64 / (2.0 * n[0].max(n[1]) as f64);
    println!(
        "2-thread load balance: evaluations per worker {} / {} = {:.1} %; balance / CPU ratio = {:.1} %",
        n[0],
        n[1],
        100.0 * balance,
        100.0 * balance * cpu[0] / cpu[1]
    );
    Ok(())
}

/// Counts evaluations per rayon worker.
struct Counted<'a> {
    inner: &'a tuning::ClosedLoopCost,
    per_thread: [AtomicUsize; 2],
}

impl Problem for Counted<'_> {
    fn bounds(&self) -> &qtra_tune::Bounds {
        self.inner.bounds()
    }
    fn cost(&self, x: &[f64]) -> f64 {
        if let Some(i) = rayon::current_thread_index() {
            self.per_thread[i.min(1)].fetch_add(1, Ordering::Relaxed);
        }
        self.inner.cost(x)
    }
}

fn eq28(a: &Eq28Args) -> Result<()> {
    let (evals, seed) = (a.evals, a.seed);
    let AnyGains::Annsmc(base) = qtra_tune::shipped_gains(ControllerKind::Annsmc) else {
        unreachable!("annsmc's gains");
    };
    let observers: Vec<Box<dyn Observer>> = vec![Box::new(ProgressLine::new("    eq28"))];
    let f = supervised::tune_eq28(
        base,
        &ALL_SCENARIOS,
        Method::default(),
        Budget::evaluations(evals),
        seed,
        None,
        observers,
    )?;
    let cost = tuning::ClosedLoopCost::new(tuning::GainSpace::new(ControllerKind::Annsmc)?, &ALL_SCENARIOS)?;
    println!("eq (28) on N = {} samples (4 scenarios, one per 10 ms), {evals} evaluations, seed {seed}:", f.samples);
    println!("| networks | eq (28) fitness | closed-loop cost J |");
    println!("|---|---|---|");
    println!("| shipped annsmc | {:.5} | {:.4} |", f.base_fitness, cost.breakdown(&AnyGains::Annsmc(base)).total);
    println!("| eq (28)-fitted | {:.5} | {:.4} |", f.fitness, cost.breakdown(&AnyGains::Annsmc(f.gains)).total);
    Ok(())
}

fn main() -> ExitCode {
    // The raw arguments as typed, recorded in the tuned file's `command`.
    let args: Vec<String> = std::env::args().skip(1).collect();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() => {
            // clap's first line names the flag or value and why; the rest
            // (usage, hints) is one `--help` away.
            let text = e.to_string();
            eprintln!("qtra-tune: {} (try --help)", text.lines().next().unwrap_or("bad arguments"));
            return ExitCode::from(2);
        }
        // --help, --version: printed on stdout, success.
        Err(e) => {
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
    };
    let r = match &cli.command {
        Command::Compare(a) => compare(a),
        Command::Tune(a) => tune_cmd(a, &args),
        Command::Speed(a) => speed(a),
        Command::Eq28(a) => eq28(a),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("qtra-tune: error: {e}");
            ExitCode::FAILURE
        }
    }
}
