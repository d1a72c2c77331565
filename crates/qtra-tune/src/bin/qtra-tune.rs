//! The tuning command line.
//!
//! ```text
//! qtra-tune tune    [--out data/tuned.json] [--evals 2400] [--seed 0] [--threads N]
//!                   [--controllers annsmc,cnnsmc,dipid,smc,smc_sat,stsmc] [--method mcbdcs]
//! qtra-tune compare [--seeds 11] [--evals 20000] [--dims 10,30] [--functions a,b]
//! qtra-tune speed   [--evals 400] [--controller smc_sat]
//! qtra-tune eq28    [--evals 2400] [--seed 0]
//! ```
//!
//! `tune` writes the shipped parameter sets with a progress line per
//! controller on stderr; `compare` prints the M-CBDCS vs PSO table at equal
//! budgets; `speed` measures closed-loop evaluations per second on 1 and 2
//! threads and the parallel efficiency; `eq28` fits ANNSMC's networks to
//! eq (28) on samples from closed-loop runs of the shipped ANNSMC and
//! reports the fitness and the closed-loop cost before and after.
#![warn(missing_docs)]

use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};

use qtra_core::controller::{AnyGains, ControllerKind, ParamSet};
use qtra_core::scenario::ScenarioKind;
use qtra_core::Error;
use qtra_tune::functions::TestFunction;
use qtra_tune::shipped::{Entry, TunedFile};
use qtra_tune::{minimize, supervised, tuning, Budget, McbdcsSettings, Method, Observer, Problem, ProgressLine};

fn arg<T: std::str::FromStr>(args: &[String], name: &str, default: T) -> T {
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).and_then(|v| v.parse().ok()).unwrap_or(default)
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

fn compare(args: &[String]) -> Result<(), Error> {
    let seeds: u64 = arg(args, "--seeds", 11);
    let first: u64 = arg(args, "--first-seed", 0);
    let evals: usize = arg(args, "--evals", 20_000);
    let dims: String = arg(args, "--dims", "10,30".to_string());
    let mut settings = McbdcsSettings::default();
    let set: String = arg(args, "--set", String::new());
    for kv in set.split(',').filter(|s| !s.is_empty()) {
        let (k, v) = kv.split_once('=').ok_or(Error::UnknownName { arg: "--set entry", expected: "key=value" })?;
        let x: f64 = v.parse().map_err(|_| Error::UnknownName { arg: "--set value", expected: "a number" })?;
        match k {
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
            _ => return Err(Error::UnknownName { arg: "--set key", expected: "an McbdcsSettings field" }),
        }
    }
    println!("| function | dim | M-CBDCS median | PSO median | M-CBDCS best | PSO best | M-CBDCS ≤ PSO |");
    println!("|---|---|---|---|---|---|---|");
    for dim in dims.split(',').filter_map(|d| d.parse::<usize>().ok()) {
        let only: String = arg(args, "--functions", String::new());
        for f in TestFunction::ALL.into_iter().filter(|f| only.is_empty() || only.split(',').any(|o| o == f.name())) {
            let p = f.problem(dim)?;
            let mut m = Vec::new();
            let mut s = Vec::new();
            for seed in first..first + seeds {
                m.push(minimize(&p, Method::Mcbdcs(settings), Budget::evaluations(evals), seed, None)?.fun);
                s.push(minimize(&p, Method::from_name("pso")?, Budget::evaluations(evals), seed, None)?.fun);
            }
            let (mm, sm) = (median(&mut m), median(&mut s));
            if args.iter().any(|a| a == "--verbose") {
                eprintln!("{} mcbdcs {:?}\n{} pso {:?}", f.name(), m, f.name(), s);
            }
            println!(
                "| {} | {dim} | {mm:.3e} | {sm:.3e} | {:.3e} | {:.3e} | {} |",
                f.name(),
                m[0],
                s[0],
                if mm <= sm { "yes" } else { "no" }
            );
        }
    }
    println!("\n{seeds} seeds ({first}..{}), {evals} evaluations each, 40 particles; M-CBDCS defaults, PSO w=0.729, c1=c2=1.494.", first + seeds);
    Ok(())
}

const ALL_SCENARIOS: [ScenarioKind; 4] =
    [ScenarioKind::Step, ScenarioKind::Noise, ScenarioKind::Disturbance, ScenarioKind::Tracking];

fn tune_cmd(args: &[String]) -> Result<(), Error> {
    let out: String = arg(args, "--out", "data/tuned.json".to_string());
    let evals: usize = arg(args, "--evals", 2400);
    let seed: u64 = arg(args, "--seed", 0);
    let threads: usize = arg(args, "--threads", 0);
    let threads = (threads > 0).then_some(threads);
    let method = Method::from_name(&arg(args, "--method", "mcbdcs".to_string()))?;
    let names: String =
        arg(args, "--controllers", ControllerKind::ALL.iter().map(|k| k.name()).collect::<Vec<_>>().join(","));
    let mut file = TunedFile {
        format: 1,
        command: format!("cargo run --release -p qtra-tune --bin qtra-tune -- {}", args.join(" ")),
        method: method.name().into(),
        seed,
        evaluations: evals,
        particles: method.particles(),
        communities: match method {
            Method::Mcbdcs(s) => s.communities,
            Method::Pso(_) => 1,
        },
        scenarios: ALL_SCENARIOS.iter().map(|s| s.name().to_string()).collect(),
        cost: "J = (1/S) sum_scenarios sum_channels [ITAE/|A| + 1e-3 chattering/u_max + saturation share], nominal plant, 10 s at 1 kHz, noise seed 0 (qtra_tune::tuning)".into(),
        note: "tuned with the same optimizer, budget and seed for every controller".into(),
        controllers: Default::default(),
    };
    println!("| controller | dim | default cost | tuned cost | itae | chattering | saturation | evals | s | evals/s |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for name in names.split(',') {
        let kind = ControllerKind::from_name(name)
            .ok_or(Error::UnknownName { arg: "controller", expected: "annsmc, cnnsmc, dipid, smc, smc_sat, stsmc" })?;
        let observers: Vec<Box<dyn Observer>> = vec![Box::new(ProgressLine::new(format!("{name:>8}")))];
        let t = tuning::tune(kind, &ALL_SCENARIOS, method, Budget::evaluations(evals), seed, threads, observers)?;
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
    std::fs::write(&out, text + "\n").map_err(|_| Error::UnknownName { arg: "--out", expected: "a writable path" })?;
    eprintln!("wrote {out}");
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

fn speed(args: &[String]) -> Result<(), Error> {
    let evals: usize = arg(args, "--evals", 400);
    let repeats: usize = arg(args, "--repeats", 3);
    let name: String = arg(args, "--controller", "smc_sat".to_string());
    let kind = ControllerKind::from_name(&name)
        .ok_or(Error::UnknownName { arg: "controller", expected: "annsmc, cnnsmc, dipid, smc, smc_sat, stsmc" })?;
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

fn eq28(args: &[String]) -> Result<(), Error> {
    let evals: usize = arg(args, "--evals", 2400);
    let seed: u64 = arg(args, "--seed", 0);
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
    let args: Vec<String> = std::env::args().skip(1).collect();
    let r = match args.first().map(String::as_str) {
        Some("compare") => compare(&args),
        Some("tune") => tune_cmd(&args),
        Some("speed") => speed(&args),
        Some("eq28") => eq28(&args),
        _ => {
            eprintln!("usage: qtra-tune tune|compare|speed [options] (see the crate docs of the binary)");
            return ExitCode::from(2);
        }
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
