//! The `qtra-tune` binary refuses what it does not understand: it writes the
//! shipped gains, so a mistyped flag or value must stop it with a status and
//! one line naming the culprit, never tune with the defaults instead.

use std::process::{Command, Output};

fn qtra_tune(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_qtra-tune")).args(args).output().expect("run qtra-tune")
}

/// Exit status 2, nothing on stdout, and one line on stderr containing
/// every piece of `names`.
#[track_caller]
fn refused(args: &[&str], names: &[&str]) {
    let out = qtra_tune(args);
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert!(out.stdout.is_empty(), "{args:?} started work: {}", String::from_utf8_lossy(&out.stdout));
    assert_eq!(stderr.lines().count(), 1, "{args:?}: not one line: {stderr}");
    for name in names {
        assert!(stderr.contains(name), "{args:?}: {stderr:?} does not name {name:?}");
    }
}

#[test]
fn an_unknown_flag_is_refused_with_status_2_and_one_line_naming_it() {
    refused(&["tune", "--evlas", "10"], &["unexpected argument '--evlas'"]);
    refused(&["compare", "--nope"], &["'--nope'"]);
}

#[test]
fn a_flag_of_another_command_is_refused() {
    refused(&["speed", "--out", "x.json"], &["'--out'"]);
    refused(&["eq28", "--controllers", "smc"], &["'--controllers'"]);
}

#[test]
fn a_value_that_does_not_parse_is_refused_naming_the_flag_and_the_value() {
    refused(&["tune", "--evals", "abc"], &["'abc'", "--evals"]);
    refused(&["tune", "--seed", "1.5"], &["'1.5'", "--seed"]);
    refused(&["compare", "--dims", "10,x"], &["'x'", "--dims"]);
    refused(&["tune", "--evals"], &["--evals", "a value is required"]);
}

#[test]
fn an_unknown_name_is_refused_listing_the_names_it_takes() {
    refused(&["tune", "--controllers", "smc,lqr"], &["'lqr'", "--controllers", "annsmc, cnnsmc"]);
    refused(&["tune", "--method", "cma"], &["'cma'", "--method", "mcbdcs, pso"]);
    refused(&["speed", "--controller", "pid"], &["'pid'", "--controller"]);
    refused(&["compare", "--functions", "sphere,nope"], &["'nope'", "--functions", "rastrigin"]);
    refused(&["compare", "--set", "bogus=1"], &["bogus", "--set", "particles"]);
    refused(&["compare", "--set", "particles=many"], &["particles", "many"]);
    refused(&["compare", "--methods", "mcbdcs,ga"], &["'ga'", "--methods", "cmaes"]);
    refused(&["compare", "--suite", "cec"], &["'cec'", "--suite", "shifted"]);
}

#[test]
fn no_command_or_an_unknown_command_is_refused() {
    refused(&[], &["requires a subcommand"]);
    refused(&["tnue"], &["'tnue'"]);
}

#[test]
fn help_is_printed_on_stdout_with_status_0_and_shows_the_defaults() {
    let out = qtra_tune(&["tune", "--help"]);
    assert_eq!(out.status.code(), Some(0));
    let help = String::from_utf8(out.stdout).unwrap();
    for default in ["[default: crates/qtra-shipped/tuned.json]", "[default: 2400]", "[default: mcbdcs]"] {
        assert!(help.contains(default), "{help}");
    }
}

#[test]
fn an_out_path_in_a_missing_directory_fails_before_tuning_with_status_1() {
    let out = qtra_tune(&["tune", "--controllers", "smc", "--evals", "10", "--out", "/proc/nope/tuned.json"]);
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(out.stdout.is_empty(), "tuning started: {}", String::from_utf8_lossy(&out.stdout));
    assert!(stderr.contains("/proc/nope/tuned.json") && stderr.contains("not a directory"), "{stderr}");
}

#[test]
fn well_formed_flags_still_run_the_command() {
    let out = qtra_tune(&[
        "compare",
        "--seeds",
        "2",
        "--first-seed",
        "3",
        "--evals",
        "200",
        "--dims",
        "2",
        "--functions",
        "sphere",
        "--set",
        "particles=20,elite=0",
        "--suite",
        "shifted",
    ]);
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let rows: Vec<&str> = stdout.lines().filter(|l| l.starts_with("| sphere | 2 |")).collect();
    assert_eq!(rows.len(), 1, "{stdout}");
    assert!(stdout.contains("2 seeds (3..5), 200 evaluations each"), "{stdout}");
    assert!(stdout.contains("shifted-rotated"), "{stdout}");
    // One column per default method, then the verdict.
    assert_eq!(rows[0].matches('|').count(), 2 + 4 + 2, "{stdout}");
}
