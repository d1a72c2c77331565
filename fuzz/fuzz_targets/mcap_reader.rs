//! The MCAP reader on arbitrary bytes: refused or recovered, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = qtra_mcap::read_run_bytes(data);
    if let Ok(r) = qtra_mcap::recover_run_bytes(data) {
        let t = &r.trajectory;
        assert_eq!(t.state.len(), 6 * t.len());
        assert_eq!(t.control.len(), 3 * t.len());
    }
});
