"""The installed ``qtra`` console script: simulate, tune and montecarlo beside
reproduce, each with --help, and one line with an exit status on bad input
(2 bad input, 1 a file the system refused), never a traceback."""

import csv
import inspect
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import qtra

SCRIPT = Path(sys.executable).parent / "qtra"


def qtra_cli(*args, cwd=None):
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run([str(SCRIPT), *map(str, args)], capture_output=True, text=True, timeout=300, cwd=cwd, env=env)


def test_the_console_script_is_installed():
    assert SCRIPT.exists(), SCRIPT


@pytest.mark.parametrize(
    ("command", "options"),
    [
        ("simulate", ["CONTROLLER", "SCENARIO", "--plant", "--allocator", "--gains", "--duration", "--log", "--plot"]),
        ("tune", ["CONTROLLER", "--scenarios", "--evaluations", "--iterations", "--seed", "--out"]),
        ("montecarlo", ["CONTROLLER", "SCENARIO", "--runs", "--plant", "--after", "--out"]),
    ],
)
def test_every_command_has_help_listing_its_options(command, options):
    p = qtra_cli(command, "--help")
    assert p.returncode == 0, p.stderr
    for o in options:
        assert o in p.stdout, o


def test_simulate_prints_the_metrics_and_writes_the_plot_and_the_log(tmp_path):
    log = tmp_path / "run.mcap"
    png = tmp_path / "run.png"
    args = ["simulate", "smc_sat", "step", "--duration", "1", "--plot", png]
    if "mcap" in qtra.FEATURES:
        args += ["--log", log]
    p = qtra_cli(*args)
    assert p.returncode == 0, p.stderr
    res = qtra.simulate("smc_sat", "step", duration=1.0)
    row = next(line for line in p.stdout.splitlines() if line.startswith("itae "))
    np.testing.assert_allclose([float(v) for v in row.split()[1:]], res.metrics["itae"], rtol=1e-3)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    if "mcap" in qtra.FEATURES:
        assert qtra.read_log(log).state.tobytes() == res.state.tobytes()


def test_tune_writes_gains_that_simulate_and_montecarlo_fly(tmp_path):
    out = tmp_path / "gains.json"
    p = qtra_cli("tune", "smc", "--evaluations", 24, "--particles", 8, "--communities", 2, "--seed", 4, "--out", out)
    assert p.returncode == 0, p.stderr
    assert "tune smc" in p.stderr  # the progress line
    record = json.loads(out.read_text())
    tr = qtra.tune("smc", ["step"], particles=8, communities=2, iterations=3, seed=4)
    assert record["evaluations"] == tr.evaluations == 24
    assert record["best_fitness"] == tr.best_fitness
    assert record["best_fitness"] == qtra.TuningProblem("smc", ["step"])(tr.x)
    p = qtra_cli("simulate", "smc", "step", "--duration", "1", "--gains", out)
    assert p.returncode == 0, p.stderr
    res = qtra.simulate("smc", "step", duration=1.0, gains=tr.gains)
    row = next(line for line in p.stdout.splitlines() if line.startswith("iae "))
    np.testing.assert_allclose([float(v) for v in row.split()[1:]], res.metrics["iae"], rtol=1e-3)
    p = qtra_cli("montecarlo", "smc", "step", "--runs", 3, "--duration", 1, "--after", 0.5, "--gains", out)
    assert p.returncode == 0, p.stderr


def test_montecarlo_reports_the_success_rate_and_writes_every_run(tmp_path):
    out = tmp_path / "runs.csv"
    p = qtra_cli("montecarlo", "smc_sat", "noise", "--runs", 30, "--duration", 4, "--seed", 2, "--out", out)
    assert p.returncode == 0, p.stderr
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 30
    seeds = np.array([int(r["seed"]) for r in rows], dtype=np.uint64)
    scale = np.array([float(r["inertia_scale"]) for r in rows])
    # The chunks of the progress line change nothing: one batch gives the same bits.
    b = qtra.simulate_many("smc_sat", "noise", duration=4.0, seeds=seeds, inertia_scale=scale, after=3.0)
    late = np.array([[float(r[f"late_error_deg_{c}"]) for c in ("roll", "pitch", "yaw")] for r in rows])
    assert late.tobytes() == np.degrees(b.max_error_after).tobytes()
    ok = sum(int(r["success"]) for r in rows)
    assert ok == int((late.max(axis=1) < 0.5).sum())
    assert f"{ok}/30" in p.stdout
    assert "montecarlo" in p.stderr  # the progress line


@pytest.mark.parametrize(
    ("args", "status", "message"),
    [
        (["simulate", "pid", "step"], 2, "unknown controller 'pid'"),
        (["simulate", "smc", "gust"], 2, "unknown scenario 'gust'"),
        (["simulate", "smc", "step", "--plant", "rigid"], 2, "unknown plant 'rigid'"),
        (["simulate", "smc", "step", "--duration", "-1"], 2, "duration must be"),
        (["simulate", "smc", "step", "--gains", "/nonexistent/gains.json"], 1, "No such file"),
        (["simulate", "smc", "step", "--duration", "0.1", "--plot", "/nonexistent/dir/p.png"], 1, "No such file"),
        (["simulate", "smc", "step", "--duration", "abc"], 2, "invalid float value"),
        (["tune", "smc", "--scenarios", "gust"], 2, "unknown scenario 'gust'"),
        (["tune", "smc", "--evaluations", "3"], 2, "--evaluations must be >= --particles"),
        (["tune", "smc", "--iterations", "3", "--evaluations", "80"], 2, "not allowed with argument"),
        (["tune", "smc", "--particles", "0"], 2, "--particles must be >= 1"),
        (["tune", "smc", "--fitness", "eq28", "--iterations", "1", "--quiet"], 2, "controller must be 'annsmc'"),
        (["tune", "smc", "--iterations", "1", "--particles", "4", "--communities", "2", "--out", "/nonexistent/g.json"],
         1, "No such file"),
        (["montecarlo", "smc", "noise", "--runs", "0"], 2, "--runs must be >= 1"),
        (["montecarlo", "smc", "noise", "--spread", "1.5"], 2, "--spread must be in [0, 1)"),
        (
            ["montecarlo", "smc", "noise", "--runs", "2", "--duration", "0.5", "--after", "0.2",
             "--out", "/nonexistent/r.csv"],
            1,
            "No such file",
        ),
    ],
)
def test_bad_input_is_one_line_and_an_exit_status_never_a_traceback(args, status, message):
    p = qtra_cli(*args)
    assert p.returncode == status, p.stdout + p.stderr
    assert message in p.stderr
    assert "Traceback" not in p.stderr
    # The message is the last line (argparse prints its usage above its own).
    assert p.stderr.strip().splitlines()[-1].startswith("qtra")


def test_a_gains_file_that_is_not_json_or_of_another_controller_is_bad_input(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    p = qtra_cli("simulate", "smc", "step", "--gains", bad)
    assert p.returncode == 2 and "not a JSON file" in p.stderr and "Traceback" not in p.stderr
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"controller": "dipid", "gains": {"kp": [1, 1, 1]}}))
    p = qtra_cli("simulate", "smc", "step", "--gains", other)
    assert p.returncode == 2 and "holds gains of 'dipid'" in p.stderr
    unknown = tmp_path / "unknown.json"
    unknown.write_text(json.dumps({"kp": [1, 1, 1]}))
    p = qtra_cli("simulate", "smc", "step", "--gains", unknown)
    assert p.returncode == 2 and "unknown gains key 'kp'" in p.stderr


def test_the_allocator_option_reaches_simulate():
    p = qtra_cli("simulate", "smc", "step", "--plant", "rigid_body", "--allocator", "socp", "--duration", "0.1")
    if "allocator" in inspect.signature(qtra.simulate).parameters:
        assert p.returncode == 0, p.stderr
    else:
        assert p.returncode == 2 and "no allocator= option" in p.stderr, p.stderr


def test_tune_on_the_rigid_body_minimises_that_problem(tmp_path):
    out = tmp_path / "rb.json"
    p = qtra_cli("tune", "smc_sat", "--plant", "rigid_body", "--iterations", 2, "--particles", 6, "--communities", 2,
                 "--quiet", "--out", out)
    assert p.returncode == 0, p.stderr
    record = json.loads(out.read_text())
    assert record["plant"] == "rigid_body"
    problem = qtra.TuningProblem("smc_sat", ["step"], plant="rigid_body")
    tr = qtra.tune(problem, particles=6, communities=2, iterations=2)
    assert record["best_fitness"] == tr.best_fitness == problem(tr.x)
    bad = qtra_cli("tune", "annsmc", "--fitness", "eq28", "--plant", "rigid_body")
    assert bad.returncode == 2 and "--plant 'rigid_body': applies to --fitness closed_loop only" in bad.stderr
