//! The tuning command line.
//!
//! ```text
//! qtra-tune compare [--seeds 11] [--evals 20000] [--dims 10,30]
//! ```
#![warn(missing_docs)]

use std::process::ExitCode;

use qtra_core::Error;
use qtra_tune::functions::TestFunction;
use qtra_tune::{minimize, Budget, McbdcsSettings, Method};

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
            "reseed_near_elite" => settings.reseed_near_elite = x != 0.0,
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
            for seed in 0..seeds {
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
    println!("\n{seeds} seeds (0..{seeds}), {evals} evaluations each, 40 particles; M-CBDCS defaults, PSO w=0.729, c1=c2=1.494.");
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let r = match args.first().map(String::as_str) {
        Some("compare") => compare(&args),
        _ => {
            eprintln!("usage: qtra-tune compare [--seeds N] [--evals N] [--dims 10,30]");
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
