//! docs/monte_carlo.md's and README.md's Monte-Carlo tables are the output of
//! a fresh study (`qtra::monte_carlo`). The published study (1 000 runs per
//! controller and plant, both gain sets: 24 000 runs of 10 s, ≈ 140 s on two
//! cores, two thirds of it the rigid body's) is rerun by the ignored test
//! below, `cargo test --release --test monte_carlo_docs -- --ignored`, which
//! fails on any difference; the README's test command instead regenerates the
//! CI-size table (10 runs per cell: the first ten of the same runs, shipped
//! gains), here and in `python/tests/test_monte_carlo_docs.py`, so that a
//! change of the numerics, the gains or the study shows there in seconds. Fix
//! a failure with `cargo run --release --example monte_carlo -- --update-docs`.

use qtra::monte_carlo::{markers, update_docs, PUBLISHED_RUNS};

const DOC: &str = include_str!("../docs/monte_carlo.md");
const README: &str = include_str!("../README.md");

fn diff(name: &str, committed: &str, fresh: &str) -> Option<String> {
    (committed != fresh).then(|| {
        let lines: Vec<String> = committed
            .lines()
            .zip(fresh.lines())
            .filter(|(a, b)| a != b)
            .map(|(a, b)| format!("  committed: {a}\n  fresh:     {b}"))
            .collect();
        format!("{name}:\n{}", lines.join("\n"))
    })
}

#[test]
#[ignore = "the full 24 000-run study, ≈ 140 s: cargo test --release --test monte_carlo_docs -- --ignored"]
fn the_monte_carlo_tables_are_what_a_fresh_study_gives() {
    for name in ["monte-carlo-shipped", "monte-carlo-default", "monte-carlo-ci"] {
        let (open, close) = markers(name);
        assert!(DOC.contains(&open) && DOC.contains(&close), "docs/monte_carlo.md lacks {open} … {close}");
    }
    let (open, _) = markers("monte-carlo");
    assert!(README.contains(&open), "README.md lacks {open}");
    let (doc, readme) = update_docs(DOC, README, PUBLISHED_RUNS).unwrap();
    let problems: Vec<String> =
        [diff("docs/monte_carlo.md", DOC, &doc), diff("README.md", README, &readme)].into_iter().flatten().collect();
    assert!(
        problems.is_empty(),
        "the Monte-Carlo tables differ from a fresh study \
         (cargo run --release --example monte_carlo -- --update-docs):\n{}",
        problems.join("\n")
    );
}

/// The CI-size table is a fresh study's, and the check can fail: one digit
/// of one cell is enough.
#[test]
fn a_changed_cell_is_caught() {
    let (open, _) = markers("monte-carlo-ci");
    let at = DOC.find(&open).unwrap();
    let cell = DOC[at..].find("| nominal | annsmc | ").unwrap() + at + "| nominal | annsmc | ".len();
    let mut edited = DOC.to_string();
    let digit = if &edited[cell..cell + 1] == "9" { "8" } else { "9" };
    edited.replace_range(cell..cell + 1, digit);
    let fresh = qtra::monte_carlo::replace_between(
        &edited,
        "monte-carlo-ci",
        &qtra::monte_carlo::doc_table(&qtra::monte_carlo::summarise(
            &qtra::monte_carlo::study(qtra::monte_carlo::CI_RUNS, qtra::monte_carlo::GainChoice::Shipped).unwrap(),
        )),
    )
    .unwrap();
    assert_ne!(fresh, edited);
    assert_eq!(fresh, DOC);
}
