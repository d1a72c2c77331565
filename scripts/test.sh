#!/usr/bin/env bash
# Every test, Rust and Python, from a fresh machine (the README's test command).
# Needs Rust and CPython >= 3.11 with pip; everything else is installed here:
# the package itself (built by maturin from pyproject.toml), numpy, matplotlib
# and the test extras.
set -euo pipefail
cd "$(dirname "$0")/.."
PY="${PYTHON:-python3}"

echo "== cargo test --workspace"
cargo test --workspace

echo "== pip install .[test] (builds the qtra wheel with maturin)"
"$PY" -m pip install --quiet --disable-pip-version-check ".[test]"

echo "== pytest"
# From another directory, so that `import qtra` is the installed wheel, not
# the source tree.
cd python/tests
"$PY" -m pytest -q -p no:cacheprovider .
