//! The log's `format_version`: today's is read, any other refused by name.
//! `fixtures/v1_smc_sat_disturbance.mcap` is a committed log of format
//! version 1 (smc_sat, disturbance, 50 ms, seed 3, JSON, nominal plant):
//! it must read back as the same run forever, or the format version must
//! be bumped. Rewrite it only with a version bump:
//! `QTRA_WRITE_FIXTURE=1 cargo test -p qtra-mcap --test format_version`.

mod common;

use common::{assert_same, real_run};
use qtra_core::prelude::*;
use qtra_mcap::info::FORMAT_VERSION;
use qtra_mcap::{read_run, read_run_bytes, write_run_with, LogError, WriterOptions};

const FIXTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/v1_smc_sat_disturbance.mcap");

fn fixture_run() -> (qtra_core::runner::Trajectory, qtra_mcap::RunInfo) {
    real_run(ControllerKind::SmcSat, ScenarioKind::Disturbance, 0.05, 3)
}

/// `bytes` with the metadata value of `format_version` replaced by `to`
/// (same length, so every offset and index of the file stays valid).
fn patched(bytes: &[u8], to: u8) -> Vec<u8> {
    // MCAP strings are a u32 little-endian length, then the bytes.
    let needle = b"format_version\x01\x00\x00\x001";
    let at = bytes.windows(needle.len()).position(|w| w == needle).expect("the log has a format_version");
    let mut out = bytes.to_vec();
    out[at + needle.len() - 1] = to;
    out
}

#[test]
fn the_committed_version_1_log_reads_back_as_the_same_run() {
    let (traj, info) = fixture_run();
    if std::env::var_os("QTRA_WRITE_FIXTURE").is_some() {
        write_run_with(FIXTURE, &traj, &info, WriterOptions::default()).unwrap();
    }
    assert_eq!(FORMAT_VERSION, "1", "a new format version needs its own fixture (and this one kept)");
    let (back, info_back) = read_run(FIXTURE).unwrap();
    assert_eq!(info_back, info);
    assert_eq!(back.t.len(), 50);
    assert_same(&traj, &back);
}

#[test]
fn a_log_of_an_unknown_format_version_is_refused_naming_it() {
    let bytes = std::fs::read(FIXTURE).unwrap();
    assert!(read_run_bytes(&patched(&bytes, b'1')).is_ok(), "the patch itself keeps the file readable");
    for v in [b'9', b'0', b'2'] {
        let e = read_run_bytes(&patched(&bytes, v)).unwrap_err();
        assert!(matches!(e, LogError::Format { .. }), "{e:?}");
        assert_eq!(
            e.to_string(),
            format!("not a qtra log: qtra.run: format_version \"{}\" is not one this reader knows (1)", v as char)
        );
    }
}

#[test]
fn a_log_without_a_format_version_is_refused() {
    let bytes = std::fs::read(FIXTURE).unwrap();
    // Renaming the key (same length) removes it from the map.
    let mut out = bytes.clone();
    let at = out.windows(14).position(|w| w == b"format_version").unwrap();
    out[at..at + 14].copy_from_slice(b"format_versioX");
    let e = read_run_bytes(&out).unwrap_err();
    assert_eq!(e.to_string(), "not a qtra log: qtra.run: missing key \"format_version\"");
}
