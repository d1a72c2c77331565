#!/usr/bin/env bash
# Build and run one libFuzzer target without cargo-fuzz:
#   fuzz/run.sh controller_step 60
# The flags are cargo-fuzz's coverage instrumentation, minus the sanitizer.
set -euo pipefail
cd "$(dirname "$0")"
target="${1:?target: controller_step | validation | closed_loop | mcap_reader}"
secs="${2:-60}"
export RUSTFLAGS="-Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
 -Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
 -Cllvm-args=-sanitizer-coverage-trace-compares --cfg fuzzing -Cdebug-assertions -Coverflow-checks"
# Nightly if installed, else the stable compiler with its nightly features unlocked.
if rustup toolchain list 2>/dev/null | grep -q nightly; then tc=+nightly; else tc=; export RUSTC_BOOTSTRAP=1; fi
# An explicit --target (the host's), as cargo-fuzz does: RUSTFLAGS then
# instrument the target only, not the build scripts (which would not link).
host=$(rustc -vV | sed -n 's/^host: //p')
cargo $tc build --release --target "$host" --bin "$target"
mkdir -p "corpus/$target" artifacts
exec "target/$host/release/$target" "corpus/$target" -artifact_prefix=artifacts/ -max_total_time="$secs" -print_final_stats=1
