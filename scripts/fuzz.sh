#!/usr/bin/env bash
# A fuzzing campaign over every libFuzzer target in fuzz/ (not run by CI,
# which only builds and lints them): installs cargo-fuzz if it is missing,
# then runs each target for SECONDS (default 60).
#   scripts/fuzz.sh [SECONDS]
# Findings land in fuzz/artifacts/<target>/; the growing corpus in
# fuzz/corpus/<target>/ (both git-ignored). Replay one with
#   cd fuzz && cargo fuzz run <target> artifacts/<target>/<file>
# Works on a stable toolchain: without nightly, RUSTC_BOOTSTRAP=1 unlocks the
# -Z flags cargo-fuzz passes. No AddressSanitizer (--sanitizer none): the
# code under test is safe Rust, and a panic or failed assertion is the
# finding. fuzz/run.sh does the same for one target without cargo-fuzz.
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
secs="${1:-60}"
command -v cargo-fuzz >/dev/null || cargo install --locked cargo-fuzz
if rustup toolchain list 2>/dev/null | grep -q nightly; then tc=+nightly; else tc=; export RUSTC_BOOTSTRAP=1; fi
failed=()
for target in $(cargo $tc fuzz list); do
    echo "== $target: ${secs} s"
    if ! cargo $tc fuzz run --sanitizer none "$target" -- -max_total_time="$secs" -print_final_stats=1; then
        failed+=("$target")
    fi
done
if ((${#failed[@]})); then
    echo "failed: ${failed[*]} (see fuzz/artifacts/)" >&2
    exit 1
fi
echo "every target ran ${secs} s without a finding"
