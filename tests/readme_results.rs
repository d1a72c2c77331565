//! README.md's generated blocks — the Results tables and the figures of the
//! claims — are the output of a fresh run: this test regenerates them
//! (`qtra::results`, 2 plants × 6 controllers × 4 cases of 10 s and the runs
//! the claims cite) and fails when the committed text between the markers differs.
//! Fix a failure with `cargo run --release --example metrics_table -- --update-readme`.

use qtra::core::plant::PlantKind;
use std::sync::OnceLock;

use qtra::results::{apply_blocks, equal_c_eta_chattering_ratios, generate, markers, Generated};

const README: &str = include_str!("../README.md");
const BENCHMARKS: &str = include_str!("../BENCHMARKS.md");

/// The generated blocks, computed once for every test here.
fn fresh() -> &'static Generated {
    static BLOCKS: OnceLock<Generated> = OnceLock::new();
    BLOCKS.get_or_init(|| generate().unwrap())
}

fn update_readme(text: &str) -> Result<String, String> {
    apply_blocks(text, &fresh().readme)
}

/// Fails, with the lines that differ, when `file`'s `committed` text is not
/// its `fresh` regeneration.
fn assert_fresh(file: &str, committed: &str, fresh: &str) {
    let diff: Vec<String> = committed
        .lines()
        .zip(fresh.lines())
        .filter(|(a, b)| a != b)
        .map(|(a, b)| format!("  committed: {a}\n  fresh:     {b}"))
        .collect();
    assert!(
        fresh == committed,
        "{file}'s generated blocks differ from a fresh run \
         (cargo run --release --example metrics_table -- --update-readme):\n{}",
        diff.join("\n")
    );
}

#[test]
fn the_readme_results_tables_are_what_a_fresh_run_gives() {
    for plant in PlantKind::ALL {
        let (open, close) = markers(plant);
        assert!(README.contains(&open) && README.contains(&close), "README.md lacks {open} … {close}");
    }
    assert_fresh("README.md", README, &update_readme(README).unwrap());
}

#[test]
fn the_benchmarks_non_timing_figures_are_what_a_fresh_run_gives() {
    assert_fresh("BENCHMARKS.md", BENCHMARKS, &apply_blocks(BENCHMARKS, &fresh().benchmarks).unwrap());
}

#[test]
fn a_changed_figure_is_caught() {
    // The check above can fail: one digit of one cell is enough.
    let (open, _) = markers(PlantKind::Nominal);
    let at = README.find(&open).unwrap();
    let cell = README[at..].find("| annsmc | ").unwrap() + at + "| annsmc | ".len();
    let mut edited = README.to_string();
    let digit = if &edited[cell..cell + 1] == "9" { "8" } else { "9" };
    edited.replace_range(cell..cell + 1, digit);
    assert_ne!(update_readme(&edited).unwrap(), edited);
    assert_eq!(update_readme(&edited).unwrap(), README);
}

/// The paper's central claim at equal c and η (`docs/MODEL.md` §7 chattering
/// index on `step`): ANNSMC below half of plain SMC on every channel, for the
/// defaults, `docs/MODEL.md`'s λ = 0 reading, other surfaces and switching
/// gains, and eq (23)'s ℜ_k fed forward (ρ = 1).
#[test]
fn annsmc_chatters_less_than_half_of_smc_at_equal_c_and_eta() {
    let ratios = equal_c_eta_chattering_ratios().unwrap();
    assert_eq!(ratios.len(), 15);
    for (i, r) in ratios.iter().enumerate() {
        assert!(*r < 0.5, "setting {} channel {}: ratio {r}", i / 3, i % 3);
    }
}
