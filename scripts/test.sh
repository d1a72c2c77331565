#!/usr/bin/env bash
# Every test, Rust and Python, from a fresh machine (the README's test command).
# Needs Rust and CPython >= 3.11 with pip; everything else is installed here:
# the package itself (built by maturin from pyproject.toml), numpy, matplotlib
# and the test extras (pytest, mypy, ruff…).
set -euo pipefail
cd "$(dirname "$0")/.."
PY="${PYTHON:-python3}"

echo "== cargo test --workspace"
cargo test --workspace

echo "== pip install .[test] (builds the qtra wheel with maturin)"
"$PY" -m pip install --quiet --disable-pip-version-check ".[test]"

# The stubs against the built module, and the Python sources linted and
# type-checked (settings: pyproject.toml's [tool.ruff] and [tool.mypy]).
echo "== stubtest qtra._qtra"
(cd python/tests && "$PY" -m mypy.stubtest qtra._qtra)
echo "== ruff check python/"
"$PY" -m ruff check python/
echo "== mypy python/qtra (strict)"
"$PY" -m mypy python/qtra

echo "== pytest"
# From another directory, so that `import qtra` is the installed wheel, not
# the source tree. One worker per core, a file's tests on one worker (its
# module fixtures are built once): most of the suite's time is the pure-Python
# reference implementations, which one process runs on one core.
cd python/tests
"$PY" -m pytest -q -p no:cacheprovider -n auto --dist loadfile .
