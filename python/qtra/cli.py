"""The ``qtra`` command line: ``qtra reproduce [--out DIR] [--quick] [--tune]``.

The main job of the project: every controller on every scenario with the
shipped parameters (or freshly tuned ones with ``--tune``), then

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
import json
import sys
import time
from pathlib import Path
from typing import Literal, NoReturn, TypedDict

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


class _TuneSize(TypedDict, total=False):
    """`qtra.tune`'s search size, when not its default."""

    particles: int
    communities: int
    iterations: int


def _tune_all(scenarios: tuple[str, ...], quick: bool, progress: bool) -> dict[str, Gains]:
    """Re-runs M-CBDCS for every controller that has tuning; returns gains."""
    gains: dict[str, Gains] = {}
    kwargs: _TuneSize = {"particles": 8, "communities": 2, "iterations": 3} if quick else {}
    bar = report.Progress(len(qtra.CONTROLLERS), "tune    ")
    for c in qtra.CONTROLLERS:
        tr = qtra.tune(c, scenarios=scenarios, progress=progress, **kwargs)
        gains[c] = tr.gains
        bar.update(f"{c}: fitness {tr.best_fitness:.4g} (start {tr.default_fitness:.4g})")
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
        tuned = _tune_all(("step",), quick, progress=False)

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


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (the usage is ``--help``'s)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {_one_line(message)} (see {self.prog} --help)\n")


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``qtra`` console script."""
    parser = _Parser(prog="qtra", description="Attitude control of quad tilt-rotor aircraft.")
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("reproduce", help="every controller on every scenario: figures, metrics, logs")
    rep.add_argument("--out", type=Path, default=Path("results"), help="output directory (default: results/)")
    rep.add_argument("--quick", action="store_true", help="short runs (3 s) for a smoke test")
    rep.add_argument("--tune", action="store_true", help="re-run M-CBDCS tuning first instead of shipped parameters")
    rep.add_argument(
        "--log-encoding",
        choices=("json", "cdr"),
        default="json",
        help="MCAP message encoding: json (default) or cdr (ROS 2 messages: smaller, faster)",
    )
    args = parser.parse_args(argv)
    if args.command == "reproduce":
        # One line each, by whose problem it is: bad input (a QtraError),
        # the machine (an OSError: an unwritable --out, a full disk), or a
        # bug in qtra (a RuntimeError from the binding: report it).
        # Anything else is a bug too, and Ctrl-C is the user's: one line each,
        # never a traceback.
        def say(text: str) -> None:
            print(f"qtra reproduce: {_one_line(text)}", file=sys.stderr)

        try:
            return reproduce(args.out, quick=args.quick, tune=args.tune, log_encoding=args.log_encoding)
        except qtra.QtraError as e:
            say(str(e))
            return 1
        except OSError as e:
            say(f"cannot write the results: {e}")
            return 1
        except RuntimeError as e:
            say(str(e))
            return 70  # EX_SOFTWARE: an internal error
        except KeyboardInterrupt:
            say("interrupted")
            return 130  # 128 + SIGINT, as a shell reports it
        except Exception as e:
            say(f"internal error (please report): {type(e).__name__}: {e}")
            return 70
    return 2


if __name__ == "__main__":
    sys.exit(main())
