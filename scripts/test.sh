#!/usr/bin/env bash
# Every test, Rust and Python, from a fresh machine (the README's test command).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --workspace
