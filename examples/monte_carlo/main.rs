//! The Monte-Carlo robustness study (issue 9): every controller on both
//! plants, N runs each with the plant inertia ±20 %, sensor-noise and
//! disturbance seeds; success = attitude within 0.5° of the reference after
//! 3 s. See `study.rs` for the draws.
//!
//! ```text
//! cargo run --release --example monte_carlo -- [RUNS=1000] [OUT_DIR=docs] [GAINS=shipped|default]
//! cargo run --release --example monte_carlo -- --update-docs
//! python3 scripts/monte_carlo_plot.py docs/monte_carlo_runs.csv docs/monte_carlo.png
//! ```
//!
//! `--update-docs` rewrites the generated tables of `docs/monte_carlo.md`
//! and `README.md` (between their `<!-- qtra:monte-carlo… -->` markers) from
//! a fresh study, as `tests/monte_carlo_docs.rs` checks them.
//!
//! Writes `OUT_DIR/monte_carlo_runs.csv` (shipped gains) or
//! `OUT_DIR/monte_carlo_runs_default.csv` (one row per run) and prints the
//! Markdown table with the wall time and thread count.

use std::io::Write;
use std::time::Instant;

use qtra::monte_carlo as study;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    if std::env::args().nth(1).as_deref() == Some("--update-docs") {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let (doc_path, readme_path) = (root.join("docs/monte_carlo.md"), root.join("README.md"));
        let (doc, readme) = (std::fs::read_to_string(&doc_path)?, std::fs::read_to_string(&readme_path)?);
        let start = Instant::now();
        let (doc, readme) = study::update_docs(&doc, &readme, study::PUBLISHED_RUNS)?;
        std::fs::write(&doc_path, doc)?;
        std::fs::write(&readme_path, readme)?;
        eprintln!(
            "wrote {} and {} in {:.1} s",
            doc_path.display(),
            readme_path.display(),
            start.elapsed().as_secs_f64()
        );
        return Ok(());
    }
    let mut args = std::env::args().skip(1);
    let runs: u64 = args.next().map(|a| a.parse()).transpose()?.unwrap_or(1000);
    let out = std::path::PathBuf::from(args.next().unwrap_or_else(|| "docs".into()));
    let gains = match args.next() {
        None => study::GainChoice::Shipped,
        Some(g) => {
            study::GainChoice::from_name(&g).ok_or_else(|| format!("GAINS must be shipped or default, got {g:?}"))?
        }
    };
    let threads = rayon::current_num_threads();
    let start = Instant::now();
    let results = study::study(runs, gains)?;
    let wall = start.elapsed().as_secs_f64();

    std::fs::create_dir_all(&out)?;
    let path = match gains {
        study::GainChoice::Shipped => out.join("monte_carlo_runs.csv"),
        study::GainChoice::CoreDefault => out.join("monte_carlo_runs_default.csv"),
    };
    let mut f = std::io::BufWriter::new(std::fs::File::create(&path)?);
    writeln!(f, "plant,controller,seed,inertia_scale,max_err_roll_rad,max_err_pitch_rad,max_err_yaw_rad,iae_roll,iae_pitch,iae_yaw,success")?;
    for r in &results {
        let e = r.max_error;
        let i = r.iae;
        writeln!(
            f,
            "{},{},{},{:.6},{:e},{:e},{:e},{:e},{:e},{:e},{}",
            r.plant.name(),
            r.controller.name(),
            r.seed,
            r.inertia_scale,
            e[0],
            e[1],
            e[2],
            i[0],
            i[1],
            i[2],
            r.success() as u8
        )?;
    }
    f.flush()?;

    println!(
        "{} gains: {} runs per controller and plant, {} runs of {} s at 1 kHz in {:.1} s wall on {} threads ({:.2} ms per run-thread)\n",
        gains.name(),
        runs,
        results.len(),
        study::DURATION,
        wall,
        threads,
        1e3 * wall * threads as f64 / results.len() as f64
    );
    print!("{}", study::doc_table(&study::summarise(&results)));
    eprintln!("wrote {}", path.display());
    Ok(())
}
