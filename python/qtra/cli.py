"""The ``qtra`` command line.

- ``qtra reproduce [--out DIR] [--quick] [--tune]``: the main job, below;
- ``qtra simulate CONTROLLER SCENARIO``: one run, its metrics on stdout, an
  MCAP log and a figure on request;
- ``qtra tune CONTROLLER``: M-CBDCS on the closed-loop cost, the gains to a
  JSON file that ``qtra simulate --gains`` reads;
- ``qtra montecarlo CONTROLLER SCENARIO``: many runs with a perturbed
  inertia and their own noise seeds, the success rate on stdout, every run
  to a CSV file on request.

Every command prints one line on stderr and exits 2 on bad input (a
``QtraError``, or a bad option, as argparse does), 1 when the operating
system refuses a file, 70 on a bug in qtra; never a traceback.

``qtra reproduce`` runs every controller on every scenario with the shipped
parameters (or freshly tuned ones with ``--tune``), then

- ``figure7_step.png`` … ``figure10_tracking.png``: the paper's Figures 7–10
  redrawn (roll, pitch, yaw against the reference, every controller, a zoomed
  inset where the curves overlap);
- ``control_<scenario>.png`` (torques) and ``mu_<scenario>.png`` (μ_N, for
  the controllers that adapt it);
- ``metrics.md`` and ``metrics.csv`` (best value per row marked);
- ``logs/<scenario>_<controller>.mcap``, one per run, where MCAP is built in;
- ``gains.json``: the parameters every controller ran with;

and a one-screen summary on stdout. ``--quick`` shortens every run to 3 s
(a smoke test well under a minute).
"""

from __future__ import annotations

import argparse
import csv
import inspect
import json
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal, NoReturn

import matplotlib
import numpy as np
import numpy.typing as npt

matplotlib.use("Agg")  # files only; never needs a display

import qtra
from qtra import plot, report

#: A controller's parameters by key, as `qtra.default_gains` returns them.
Gains = dict[str, npt.NDArray[np.float64]]

#: The paper's figure number of each scenario (Section 4, Figures 7–10).
FIGURE_NUMBER = {"step": 7, "noise": 8, "disturbance": 9, "tracking": 10}


def _has_mcap() -> bool:
    return "mcap" in qtra.FEATURES


def _tune_all(quick: bool, progress: bool) -> dict[str, Gains]:
    """Re-runs the shipped gains' tuning (:func:`qtra.shipped_tuning`: the
    scenarios and plants, M-CBDCS's swarm, budget and seed the file records)
    for every controller — a small swarm on the step case when ``quick`` —
    and says whether the gains are the shipped ones bit for bit."""
    run = qtra.shipped_tuning()
    gains: dict[str, Gains] = {}
    bar = report.Progress(len(qtra.CONTROLLERS), "tune    ")
    same = []
    t0 = time.perf_counter()
    for c in qtra.CONTROLLERS:
        if quick:
            problem = qtra.TuningProblem(c, ["step"])
            tr = qtra.tune(problem, particles=8, communities=2, iterations=3, progress=progress)
        else:
            problem = qtra.TuningProblem(c, list(run["scenarios"]), plant="+".join(run["plants"]))
            tr = qtra.tune(
                problem,
                particles=run["particles"],
                communities=run["communities"],
                iterations=run["evaluations"] // run["particles"],
                seed=run["seed"],
                progress=progress,
            )
        gains[c] = tr.gains
        shipped = qtra.default_gains(c)
        same.append(all(np.array_equal(np.asarray(tr.gains[k]), v) for k, v in shipped.items()))
        bar.update(f"{c}: fitness {tr.best_fitness:.4g} (start {tr.default_fitness:.4g})")
    took = time.perf_counter() - t0
    if quick:
        print(f"tuned in {took:.0f} s (--quick: a small swarm on the step case, not the shipped run)")
    elif all(same):
        print(f"tuned in {took:.0f} s: every controller's gains equal the shipped ones bit for bit")
    else:
        differ = [c for c, ok in zip(qtra.CONTROLLERS, same, strict=True) if not ok]
        print(f"tuned in {took:.0f} s: gains differ from the shipped ones for {', '.join(differ)}")
    return gains


def reproduce(
    out: Path, quick: bool = False, tune: bool = False, log_encoding: Literal["json", "cdr"] = "json"
) -> int:
    """Runs the main job into ``out``; returns the exit code."""
    t_start = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    duration = 3.0 if quick else 10.0
    controllers, scenarios = qtra.CONTROLLERS, qtra.SCENARIOS

    tuned: dict[str, Gains] = {}
    if tune:
        tuned = _tune_all(quick, progress=False)

    logs = out / "logs"
    if _has_mcap():
        logs.mkdir(exist_ok=True)
    runs: dict[str, dict[str, qtra.SimResult]] = {}
    bar = report.Progress(len(controllers) * len(scenarios), "simulate")
    for s in scenarios:
        runs[s] = {}
        for c in controllers:
            log = logs / f"{s}_{c}.mcap" if _has_mcap() else None
            runs[s][c] = qtra.simulate(
                c, s, duration=duration, gains=tuned.get(c), log=log, log_encoding=log_encoding
            )
            bar.update(f"{c}/{s}")

    figures = []
    n_fig = len(scenarios) * 3
    fbar = report.Progress(n_fig, "figures ")
    for s in scenarios:
        results = list(runs[s].values())
        name = f"figure{FIGURE_NUMBER.get(s, 0)}_{s}.png"
        plot.attitude_figure(results).savefig(out / name, dpi=110)
        figures.append(name)
        fbar.update(name)
        name = f"control_{s}.png"
        plot.control_figure(results).savefig(out / name, dpi=90)
        figures.append(name)
        fbar.update(name)
        if any(r.mu.size and (r.mu == r.mu).any() for r in results):
            name = f"mu_{s}.png"
            plot.mu_figure(results).savefig(out / name, dpi=90)
            figures.append(name)
        fbar.update(name)

    mode = f"{'quick ' if quick else ''}{duration:g} s runs at 1 kHz, {'tuned' if tuned else 'shipped'} parameters"
    report.write_markdown(runs, out / "metrics.md", preamble=f"qtra {qtra.__version__}: {mode}.")
    report.write_csv(runs, out / "metrics.csv")
    gains = {c: {k: v.tolist() for k, v in runs[scenarios[0]][c].gains.items()} for c in controllers}
    (out / "gains.json").write_text(json.dumps(gains, indent=2))

    elapsed = time.perf_counter() - t_start
    lines = [
        "",
        f"qtra reproduce — {len(controllers)} controllers × {len(scenarios)} scenarios, {mode}",
        "",
        "Summed over roll, pitch and yaw; * = best.",
        *report.summary_lines(runs),
        "",
        *report.summary_lines(runs, "chattering", 1.0, "N·m/s"),
        "",
        f"figures : {', '.join(figures[:4])}, … ({len(figures)} PNG)",
        f"metrics : {out / 'metrics.md'}, {out / 'metrics.csv'} (best per row marked)",
        f"gains   : {out / 'gains.json'}",
        f"logs    : {logs}/ ({len(controllers) * len(scenarios)} MCAP, open in Foxglove)"
        if _has_mcap() else "logs    : MCAP not in this build",
        f"done in {elapsed:.1f} s → {out}",
    ]
    print("\n".join(lines))
    return 0


def _bad(message: str) -> qtra.QtraError:
    """A bad-input error raised by the command line itself (exit 2)."""
    return qtra.QtraError(message)


def _read_gains(path: Path, controller: str) -> Gains:
    """A gains file: ``qtra tune --out``'s (``{"controller", "gains", ...}``),
    ``qtra reproduce``'s ``gains.json`` (controller -> gains) or a bare
    ``{key: values}``."""
    try:
        data = json.loads(path.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise _bad(f"--gains {str(path)!r}: not a JSON file: {e}") from None
    if not isinstance(data, dict):
        raise _bad(f"--gains {str(path)!r}: must hold a JSON object, got {type(data).__name__}")
    if isinstance(data.get("gains"), dict):
        if data.get("controller", controller) != controller:
            raise _bad(f"--gains {str(path)!r}: holds gains of {data['controller']!r}, not of {controller!r}")
        data = data["gains"]
    elif isinstance(data.get(controller), dict):
        data = data[controller]
    out: Gains = {}
    for k, v in data.items():
        try:
            out[k] = np.asarray(v, dtype=np.float64)
        except (TypeError, ValueError):
            raise _bad(f"--gains {str(path)!r}: gains[{k!r}] must be numbers, got {v!r}") from None
    return out


def _channels(v: npt.NDArray[np.float64]) -> str:
    return "  ".join(f"{x:10.4g}" for x in v)


def _scenario(text: str) -> str | qtra.Scenario:
    """SCENARIO: a name, or a JSON file of ``qtra.Scenario.to_dict()``."""
    if not text.endswith(".json"):
        return text
    path = Path(text)
    try:
        data = json.loads(path.read_text())  # an OSError is a file the system refused (exit 1)
    except ValueError as e:
        raise _bad(f"SCENARIO {text!r}: not JSON ({e})") from e
    return qtra.Scenario.from_dict(data)


def simulate(args: argparse.Namespace) -> int:
    """``qtra simulate``: one run, its metrics, optionally a log and a figure."""
    gains = _read_gains(args.gains, args.controller) if args.gains else None
    kwargs: dict[str, Any] = {}
    if args.allocator is not None:
        # simulate(allocator=...) selects the rigid body's allocator; a build
        # whose simulate has none says so instead of a TypeError.
        if "allocator" not in inspect.signature(qtra.simulate).parameters:
            raise _bad(f"--allocator {args.allocator!r}: this qtra's simulate has no allocator= option")
        kwargs["allocator"] = args.allocator
    res = qtra.simulate(
        args.controller,
        _scenario(args.scenario),
        plant=args.plant,
        dt=args.dt,
        duration=args.duration,
        seed=args.seed,
        gains=gains,
        log=args.log,
        **kwargs,
    )
    lines = [f"{res!r}", f"{'':22s}{'roll':>10s}  {'pitch':>10s}  {'yaw':>10s}"]
    lines += [f"{name:22s}{_channels(res.metrics[name])}" for name in qtra.METRICS]
    if args.log:
        lines.append(f"log  : {args.log}")
    if args.plot:
        plot.attitude_figure([res]).savefig(args.plot, dpi=110)
        lines.append(f"plot : {args.plot}")
    print("\n".join(lines))
    return 0


def tune(args: argparse.Namespace) -> int:
    """``qtra tune``: M-CBDCS on the closed-loop cost; the gains as JSON."""
    if args.particles < 1:
        raise _bad(f"--particles must be >= 1, got {args.particles}")
    iterations = args.iterations
    if args.evaluations is not None:
        # M-CBDCS evaluates every particle once per iteration (the first
        # iteration being the initial population).
        if args.evaluations < args.particles:
            raise _bad(f"--evaluations must be >= --particles ({args.particles}), got {args.evaluations}")
        iterations = args.evaluations // args.particles
    target: str | qtra.TuningProblem = args.controller
    scenarios: tuple[str, ...] | None = tuple(args.scenarios)
    if args.fitness == "eq28":
        # eq (28) fits ANNSMC's networks to samples: no closed loop, no plant.
        if args.plant != "nominal":
            raise _bad(f"--plant {args.plant!r}: applies to --fitness closed_loop only")
    else:
        target, scenarios = qtra.TuningProblem(args.controller, tuple(args.scenarios), plant=args.plant), None
    tr = qtra.tune(
        target,
        scenarios,
        particles=args.particles,
        communities=args.communities,
        iterations=iterations,
        seed=args.seed,
        threads=args.threads,
        fitness=args.fitness,
        progress=not args.quiet,
    )
    record = {
        "controller": tr.controller,
        "scenarios": list(args.scenarios),
        "plant": args.plant,
        "fitness": tr.fitness,
        "best_fitness": tr.best_fitness,
        "default_fitness": tr.default_fitness,
        "evaluations": tr.evaluations,
        "iterations": tr.iterations,
        "seed": args.seed,
        "gains": {k: v.tolist() for k, v in tr.gains.items()},
    }
    lines = [
        f"qtra tune {tr.controller} on {', '.join(args.scenarios)}: fitness {tr.best_fitness:.6g} "
        f"(start {tr.default_fitness:.6g}), {tr.evaluations} evaluations in {tr.elapsed:.1f} s",
    ]
    if args.out:
        args.out.write_text(json.dumps(record, indent=2) + "\n")
        lines.append(f"gains: {args.out} (qtra simulate {tr.controller} SCENARIO --gains {args.out})")
    else:
        lines.append(json.dumps(record["gains"]))
    print("\n".join(lines))
    return 0


def study_sampler() -> qtra.ScenarioSampler:
    """The Monte-Carlo study of docs/monte_carlo.md as a sampler: Case 1's step
    with Case 2's noise and Case 3's Ψ, run i drawing from seed i the inertia
    scale U[0.8, 1.2], a and b per channel × U[0.5, 1.5], ω × U[0.5, 2] and
    t_b U[4, 7] s, in this order (``qtra::monte_carlo::sampler`` in Rust)."""
    template = qtra.Scenario.paper("step").replace(
        disturbance=qtra.disturbance.paper(), noise=0.01 / 3, name="monte_carlo"
    )
    return qtra.ScenarioSampler(
        template,
        {
            "inertia_scale": qtra.draw.uniform(0.8, 1.2),
            "disturbance.a": qtra.draw.uniform(0.5, 1.5, relative=True),
            "disturbance.b": qtra.draw.uniform(0.5, 1.5, relative=True),
            "disturbance.omega": qtra.draw.uniform(0.5, 2.0, relative=True),
            "disturbance.t_b": qtra.draw.uniform(4.0, 7.0),
        },
    )


def _half_up(x: float) -> int:
    """round(x) half away from zero (Rust's f64::round) for x >= 0."""
    n = math.floor(x)
    return int(n + 1 if x - n >= 0.5 else n)


def _quantile(values: list[float], q: float) -> float:
    """The q-quantile as the Rust study takes it: sorted (NaN last), the element at round((n − 1)q)."""
    v = sorted(values, key=lambda x: (math.isnan(x), x))
    return v[_half_up((len(v) - 1) * q)] if v else math.nan


def study_table(runs: int, threads: int | None = None, progress: report.Progress | None = None) -> str:
    """The shipped-gains table of docs/monte_carlo.md for ``runs`` runs per
    controller and plant, through ``qtra.simulate_many`` and the study's
    sampler: the same text, digit for digit, as the Rust study
    (``cargo run --release --example monte_carlo``)."""
    sampler = study_sampler()
    bound = math.radians(0.5)
    lines = [
        "| plant | controller | success (|e| < 0.5° for t ≥ 3 s) "
        "| worst-channel error after 3 s: median / p95 / max (°) | mean IAE (sum of channels) |",
        "|---|---|---|---|---|",
    ]
    for plant in qtra.PLANTS:
        for c in qtra.CONTROLLERS:
            b = qtra.simulate_many(
                c, sampler, plant=plant, seeds=range(runs), duration=10.0, after=3.0, threads=threads
            )
            worst, ok, iae = [], 0, 0.0
            for e, i in zip(b.max_error_after.tolist(), b.metrics["iae"].tolist(), strict=True):
                m = 0.0
                for x in e:
                    m = math.nan if math.isnan(x) or math.isnan(m) else max(m, x)
                worst.append(math.degrees(m))
                ok += all(x < bound for x in e)
                iae += (i[0] + i[1]) + i[2]
            q = [_quantile(worst, p) for p in (0.5, 0.95, 1.0)]
            lines.append(
                f"| {plant} | {c} | {ok}/{runs} ({100 * ok / runs:.1f} %) | "
                f"{q[0]:.3f} / {q[1]:.3f} / {q[2]:.3f} | {iae / runs:.4f} |"
            )
            if progress:
                progress.update(f"{plant} {c}")
    return "\n".join(lines) + "\n"


def montecarlo(args: argparse.Namespace) -> int:
    """``qtra montecarlo``: runs with a perturbed inertia and their own noise
    seeds; the success rate, and every run to CSV. ``--study``: the study of
    docs/monte_carlo.md through the package."""
    if args.study:
        runs = 1000 if args.runs is None else args.runs
        if runs < 1:
            raise _bad(f"--runs must be >= 1, got {runs}")
        cells = len(qtra.PLANTS) * len(qtra.CONTROLLERS)
        bar = report.Progress(cells, "montecarlo --study") if not args.quiet else None
        print(study_table(runs, args.threads, bar), end="")
        return 0
    if args.controller is None or args.scenario is None:
        raise _bad("CONTROLLER and SCENARIO are needed (or --study, the study of docs/monte_carlo.md)")
    if args.runs is None:
        args.runs = 500
    if args.runs < 1:
        raise _bad(f"--runs must be >= 1, got {args.runs}")
    if not 0.0 <= args.spread < 1.0:
        raise _bad(f"--spread must be in [0, 1), got {args.spread}")
    gains = _read_gains(args.gains, args.controller) if args.gains else None
    rng = np.random.default_rng(args.seed)
    scale = rng.uniform(1 - args.spread, 1 + args.spread, args.runs)
    seeds = rng.integers(0, 2**63, args.runs, dtype=np.uint64)
    # Chunks only pace the progress line: every run is seeded on its own, so
    # the results are the same bits as one batch.
    chunk = max(1, -(-args.runs // 20))
    bar = report.Progress(-(-args.runs // chunk), "montecarlo") if not args.quiet else None
    late, iae = [], []
    for i in range(0, args.runs, chunk):
        b = qtra.simulate_many(
            args.controller,
            args.scenario,
            plant=args.plant,
            duration=args.duration,
            seeds=seeds[i : i + chunk],
            inertia_scale=scale[i : i + chunk],
            gains=gains,
            threads=args.threads,
            after=args.after,
        )
        late.append(np.degrees(b.max_error_after))
        iae.append(np.degrees(b.metrics["iae"]))
        if bar:
            bar.update(f"{min(i + chunk, args.runs)} runs")
    late_deg, iae_deg = np.vstack(late), np.vstack(iae)
    worst = late_deg.max(axis=1)
    ok = worst < args.tolerance  # NaN (a diverged run) is a failure
    lines = [
        f"qtra montecarlo {args.controller} on {args.scenario} ({args.plant}): {args.runs} runs, "
        f"inertia x U[{1 - args.spread:g}, {1 + args.spread:g}], seed {args.seed}",
        f"success (every channel within {args.tolerance:g} deg for t >= {args.after:g} s): "
        f"{int(ok.sum())}/{args.runs} = {100 * ok.mean():.1f} %",
        f"worst late error, deg: median {np.nanmedian(worst):.4g}, max {np.max(worst):.4g}",
        f"IAE summed over channels, deg*s: median {np.nanmedian(iae_deg.sum(axis=1)):.4g}",
    ]
    if args.out:
        with args.out.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["run", "seed", "inertia_scale", *(f"late_error_deg_{c}" for c in CHANNELS),
                        *(f"iae_deg_s_{c}" for c in CHANNELS), "success"])
            for r in range(args.runs):
                w.writerow([r, int(seeds[r]), repr(float(scale[r])), *map(repr, late_deg[r].tolist()),
                            *map(repr, iae_deg[r].tolist()), int(ok[r])])
        lines.append(f"runs : {args.out}")
    print("\n".join(lines))
    return 0


CHANNELS = ("roll", "pitch", "yaw")


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (the usage is ``--help``'s)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {_one_line(message)} (see {self.prog} --help)\n")


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="qtra",
        description="Attitude control of quad tilt-rotor aircraft. Exit status: 0 done, 2 bad input, "
        "1 a file the system refused, 70 a bug in qtra.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("reproduce", help="every controller on every scenario: figures, metrics, logs")
    rep.add_argument("--out", type=Path, default=Path("results"), help="output directory (default: results/)")
    rep.add_argument("--quick", action="store_true", help="short runs (3 s) for a smoke test")
    rep.add_argument(
        "--tune",
        action="store_true",
        help="re-run the shipped gains' tuning first (both plants, 2400 evaluations; "
        "reproduces crates/qtra-shipped/tuned.json) and fly its gains",
    )
    rep.add_argument(
        "--log-encoding",
        choices=("json", "cdr"),
        default="json",
        help="MCAP message encoding: json (default) or cdr (ROS 2 messages: smaller, faster)",
    )

    sim = sub.add_parser("simulate", help="one closed-loop run: metrics, and a log or a figure on request")
    sim.add_argument("controller", metavar="CONTROLLER", help=f"one of: {', '.join(qtra.CONTROLLERS)}")
    sim.add_argument(
        "scenario",
        metavar="SCENARIO",
        help=f"one of: {', '.join(qtra.SCENARIOS)}; or a .json file of qtra.Scenario.to_dict()",
    )
    sim.add_argument("--plant", default="nominal", help=f"one of: {', '.join(qtra.PLANTS)} (default: nominal)")
    sim.add_argument(
        "--allocator", default=None, help="the rigid body's allocator: fast or socp (default: simulate's)"
    )
    sim.add_argument("--gains", type=Path, metavar="FILE", help="gains JSON (qtra tune --out, or {key: values})")
    sim.add_argument(
        "--duration", type=float, default=None, help="simulated seconds (default: the scenario's, 10 for a name)"
    )
    sim.add_argument("--dt", type=float, default=1e-3, help="step, s (default 0.001)")
    sim.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    sim.add_argument("--log", type=Path, metavar="FILE", help="write the run as MCAP (open in Foxglove)")
    sim.add_argument("--plot", type=Path, metavar="FILE", help="draw roll, pitch, yaw against the reference (PNG)")

    tun = sub.add_parser("tune", help="M-CBDCS on a controller's gains (the closed-loop cost of TuningProblem)")
    tun.add_argument("controller", metavar="CONTROLLER", help=f"one of: {', '.join(qtra.CONTROLLERS)}")
    tun.add_argument("--scenarios", nargs="+", default=["step"], metavar="SCENARIO", help="default: step")
    budget = tun.add_mutually_exclusive_group()
    budget.add_argument("--iterations", type=int, default=60, help="iteration budget (default 60)")
    budget.add_argument(
        "--evaluations", type=int, default=None, help="evaluation budget instead: particles x (iterations + 1)"
    )
    tun.add_argument("--plant", default="nominal", help=f"one of: {', '.join(qtra.PLANTS)} (default: nominal)")
    tun.add_argument("--particles", type=int, default=40, help="swarm size (default 40)")
    tun.add_argument("--communities", type=int, default=4, help="communities (default 4)")
    tun.add_argument("--fitness", default="closed_loop", help="closed_loop (default) or eq28 (annsmc only)")
    tun.add_argument("--seed", type=int, default=0, help="default 0; the same seed, the same gains")
    tun.add_argument("--threads", type=int, default=None, help="worker threads (default: every core)")
    tun.add_argument("--out", type=Path, metavar="FILE", help="write the result and gains as JSON")
    tun.add_argument("--quiet", action="store_true", help="no progress line")

    mc = sub.add_parser("montecarlo", help="many runs with perturbed inertia and noise seeds: the success rate")
    mc.add_argument("controller", metavar="CONTROLLER", nargs="?", help=f"one of: {', '.join(qtra.CONTROLLERS)}")
    mc.add_argument("scenario", metavar="SCENARIO", nargs="?", help=f"one of: {', '.join(qtra.SCENARIOS)}")
    mc.add_argument(
        "--study",
        action="store_true",
        help="the study of docs/monte_carlo.md (every controller and plant, shipped gains, "
        "qtra.ScenarioSampler): prints its table",
    )
    mc.add_argument("--runs", type=int, default=None, help="number of runs (default 500; --study: 1000 per cell)")
    mc.add_argument("--plant", default="nominal", help=f"one of: {', '.join(qtra.PLANTS)} (default: nominal)")
    mc.add_argument("--after", type=float, default=3.0, help="success window starts here, s (default 3)")
    mc.add_argument("--tolerance", type=float, default=0.5, help="success: within this many degrees (default 0.5)")
    mc.add_argument("--spread", type=float, default=0.2, help="inertia off by U[1-spread, 1+spread] (default 0.2)")
    mc.add_argument("--duration", type=float, default=10.0, help="simulated seconds per run (default 10)")
    mc.add_argument("--gains", type=Path, metavar="FILE", help="gains JSON (qtra tune --out, or {key: values})")
    mc.add_argument("--seed", type=int, default=0, help="seed of the draws (default 0)")
    mc.add_argument("--threads", type=int, default=None, help="worker threads (default: every core)")
    mc.add_argument("--out", type=Path, metavar="FILE", help="write every run as CSV")
    mc.add_argument("--quiet", action="store_true", help="no progress line")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``qtra`` console script."""
    args = _parser().parse_args(argv)
    commands: dict[str, Callable[[argparse.Namespace], int]] = {
        "reproduce": lambda a: reproduce(a.out, quick=a.quick, tune=a.tune, log_encoding=a.log_encoding),
        "simulate": simulate,
        "tune": tune,
        "montecarlo": montecarlo,
    }
    # One line each, never a traceback, by whose problem it is: bad input (a
    # QtraError), the machine (an OSError: an unwritable --out, a missing
    # --gains file), a bug in qtra (a RuntimeError from the binding, or any
    # other exception: report it), or the user's Ctrl-C.
    def say(text: object) -> None:
        print(f"qtra {args.command}: {_one_line(text)}", file=sys.stderr)

    try:
        return commands[args.command](args)
    except qtra.QtraError as e:
        say(e)
        return 2
    except OSError as e:
        # reproduce only writes; the others also read a --gains file.
        what = "cannot write the results: " if args.command == "reproduce" else ""
        say(f"{what}{e}")
        return 1
    except RuntimeError as e:
        say(e)
        return 70  # EX_SOFTWARE: an internal error
    except KeyboardInterrupt:
        say("interrupted")
        return 130  # 128 + SIGINT, as a shell reports it
    except Exception as e:
        say(f"internal error (please report): {type(e).__name__}: {e}")
        return 70


if __name__ == "__main__":
    sys.exit(main())
