"""docs/monte_carlo.md's CI-size table regenerates through the Python package
(``qtra montecarlo --study``: qtra.ScenarioSampler and qtra.simulate_many),
digit for digit; tests/monte_carlo_docs.rs regenerates the same table, and
the full 1 000-run tables, in Rust."""

from __future__ import annotations

from pathlib import Path

from qtra.cli import study_table

DOC = Path(__file__).resolve().parents[2] / "docs" / "monte_carlo.md"
CI_RUNS = 10  # qtra::monte_carlo::CI_RUNS


def committed(name: str) -> str:
    text = DOC.read_text()
    open_, close = f"<!-- qtra:{name} -->\n", f"<!-- /qtra:{name} -->"
    start = text.index(open_) + len(open_)
    return text[start : text.index(close, start)]


def test_the_ci_size_table_is_what_the_python_package_gives():
    assert study_table(CI_RUNS, threads=2) == committed("monte-carlo-ci")


def test_a_changed_cell_would_be_caught():
    table = committed("monte-carlo-ci")
    at = table.index("| nominal | annsmc | ") + len("| nominal | annsmc | ")
    edited = table[:at] + ("8" if table[at] == "9" else "9") + table[at + 1 :]
    assert study_table(CI_RUNS, threads=2) != edited
