"""Every example in python/examples runs (reduced sizes, --quick) and writes
what it says; the reproduce command runs end to end."""

import csv
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run(args, cwd, timeout=300):
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run([sys.executable, *args], cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)


def test_every_example_is_listed_here():
    assert {p.name for p in EXAMPLES.glob("*.py")} == set(EXAMPLE_OUTPUTS)


EXAMPLE_OUTPUTS = {
    "quickstart.py": ["quickstart.png"],
    "monte_carlo.py": ["monte_carlo.png"],
    "bench_vs_numpy.py": [],
    "compare_allocators.py": ["compare_allocators.png"],
    "tune_annsmc.py": ["tune_annsmc.png"],
    "tune_with_cma.py": [],
    "own_controller.py": ["own_controller.png"],
    "ray_campaign.py": [],
    "own_aircraft_gust.py": ["own_aircraft_gust.png"],
    "chirp_from_samples.py": ["chirp_from_samples.png"],
    "train_ars.py": [],
}


@pytest.mark.parametrize("name", sorted(EXAMPLE_OUTPUTS))
def test_every_example_runs_quick_and_draws_its_figures(name, tmp_path):
    args = [str(EXAMPLES / name), "--quick"]
    if EXAMPLE_OUTPUTS[name]:
        args += ["--out", str(tmp_path)]
    p = run(args, tmp_path)
    assert p.returncode == 0, p.stdout + p.stderr
    for out in EXAMPLE_OUTPUTS[name]:
        f = tmp_path / out
        assert f.exists() and f.stat().st_size > 10_000, out
        assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_qtra_reproduce_quick_writes_every_figure_and_the_metrics(tmp_path):
    import qtra

    t0 = time.perf_counter()
    p = run(["-m", "qtra.cli", "reproduce", "--quick", "--out", str(tmp_path / "res")], tmp_path)
    elapsed = time.perf_counter() - t0
    assert p.returncode == 0, p.stdout + p.stderr
    # The bar is under a minute on an idle 2-core machine (measured ~25 s at
    # load 15); the test only guards against a hang on a shared, loaded one.
    assert elapsed < 180, elapsed
    out = tmp_path / "res"
    for i, s in zip((7, 8, 9, 10), qtra.SCENARIOS, strict=True):
        for name in (f"figure{i}_{s}.png", f"control_{s}.png"):
            assert (out / name).stat().st_size > 20_000, name
    if "annsmc" in qtra.CONTROLLERS:
        assert (out / "mu_step.png").exists()
    with open(out / "metrics.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(qtra.SCENARIOS) * len(qtra.METRICS) * 3
    assert set(qtra.CONTROLLERS) <= set(rows[0])
    assert all(r["best"] == "" or set(r["best"].split()) <= set(qtra.CONTROLLERS) for r in rows)
    # The best of a row really is the smallest finite value of that row.
    for r in rows:
        vals = {c: float(r[c]) for c in qtra.CONTROLLERS}
        finite = {c: v for c, v in vals.items() if v == v}
        if finite:
            assert vals[r["best"].split()[0]] == min(finite.values()), r
    md = (out / "metrics.md").read_text()
    assert "**" in md and "## step" in md and "## tracking" in md
    assert (out / "gains.json").exists()
    # The one-screen summary.
    lines = p.stdout.strip().splitlines()
    assert len(lines) <= 30 and "done in" in lines[-1]
    if "mcap" in qtra.FEATURES:
        logs = sorted((out / "logs").glob("*.mcap"))
        assert len(logs) == len(qtra.SCENARIOS) * len(qtra.CONTROLLERS)
        back = qtra.read_log(logs[0])
        assert len(back) == 3000 and (back.scenario, back.controller) == tuple(logs[0].stem.split("_", 1))


def console_script():
    """The ``qtra`` script pip installed with this interpreter's package.

    Not skipped when absent: the tests run on the installed package, so a
    missing script is a broken install.
    """
    import sysconfig

    for d in (sysconfig.get_path("scripts"), str(Path(sys.executable).parent)):
        exe = Path(d) / "qtra"
        if exe.exists():
            return str(exe)
    raise AssertionError(f"no qtra console script in {sysconfig.get_path('scripts')} (is the package pip-installed?)")


def test_console_script_is_installed():
    exe = console_script()
    p = subprocess.run([exe, "reproduce", "--help"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and "--quick" in p.stdout and "--tune" in p.stdout
    assert "--log-encoding" in p.stdout
    bad = subprocess.run([exe, "reproduce", "--log-encoding", "xml"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "xml" in bad.stderr and "--log-encoding" in bad.stderr


@pytest.mark.parametrize(
    "args, status, says",
    [
        (["reproduce", "--quick", "--out", "/proc/nope/x"], 1, "/proc/nope"),
        (["reproduce", "--quick", "--out", "/dev/null/x"], 1, "/dev/null/x"),
        (["reproduce", "--log-encoding", "xml"], 2, "xml"),
        (["reproduce", "--frobnicate"], 2, "--frobnicate"),
        (["frobnicate"], 2, "frobnicate"),
        ([], 2, "command"),
    ],
)
def test_every_cli_failure_is_one_line_on_stderr_and_a_nonzero_status(args, status, says, tmp_path):
    p = subprocess.run([console_script(), *args], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert p.returncode == status, (p.returncode, p.stderr)
    assert "Traceback" not in p.stderr and p.stdout == "", p.stderr
    lines = p.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("qtra") and says in lines[0], p.stderr


@pytest.mark.parametrize(
    "exc, status, says",
    [
        (ValueError("a bug\non two lines"), 70, "internal error (please report): ValueError: a bug on two lines"),
        (KeyboardInterrupt(), 130, "interrupted"),
    ],
)
def test_an_unexpected_exception_in_reproduce_is_one_line_too(exc, status, says, monkeypatch, capsys):
    from qtra import cli

    def boom(*args, **kwargs):
        raise exc

    monkeypatch.setattr(cli, "reproduce", boom)
    assert cli.main(["reproduce", "--quick"]) == status
    err = capsys.readouterr().err
    assert err == f"qtra reproduce: {says}\n", err
