"""The metrics table of a set of runs (docs/MODEL.md §7), as Markdown and CSV,
with the best controller per row marked, and a plain stderr progress bar."""

from __future__ import annotations

import csv
import math
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TextIO, TypedDict

import numpy as np

from qtra._qtra import METRICS, SimResult

CHANNELS = ("roll", "pitch", "yaw")

#: Units of each metric, for the table headers.
UNITS = {
    "rise_time": "s",
    "settling_time": "s",
    "overshoot": "%",
    "steady_state_error": "rad",
    "iae": "rad·s",
    "ise": "rad²·s",
    "itae": "rad·s²",
    "rms_error": "rad",
    "rms_error_after_1s": "rad",
    "max_tracking_error_pct": "%",
    "control_effort": "N²·m²·s",
    "chattering": "N·m/s",
    "saturation_fraction": "1",
}

Runs = Mapping[str, Mapping[str, SimResult]]  # scenario -> controller -> result


class Row(TypedDict):
    """One (scenario, metric, channel) of the metrics table."""

    scenario: str
    metric: str
    unit: str
    channel: str
    values: dict[str, float]  # controller -> value
    best: list[str]  # the controllers with the smallest finite value


def rows(runs: Runs) -> list[Row]:
    """One row per (scenario, metric, channel): every controller's value and
    the best one (smallest; every metric here is better lower). NaN (e.g. a
    step size of zero, or never settling) never wins."""
    out: list[Row] = []
    for scenario, by_ctrl in runs.items():
        names = list(by_ctrl)
        for metric in METRICS:
            for ch, channel in enumerate(CHANNELS):
                values = {c: float(by_ctrl[c].metrics[metric][ch]) for c in names}
                finite = {c: v for c, v in values.items() if math.isfinite(v)}
                best_v = min(finite.values()) if finite else math.nan
                # Ties (e.g. zero overshoot for several) are all marked.
                best = [c for c, v in finite.items() if np.isclose(v, best_v, rtol=1e-12, atol=0.0)]
                out.append(
                    {"scenario": scenario, "metric": metric, "unit": UNITS.get(metric, ""), "channel": channel,
                     "values": values, "best": best}
                )
    return out


def _fmt(v: float) -> str:
    return "NaN" if not math.isfinite(v) else f"{v:.4g}"


def write_csv(runs: Runs, path: Path) -> None:
    """scenario, metric, unit, channel, one column per controller, best."""
    table = rows(runs)
    controllers = list(next(iter(runs.values())))
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["scenario", "metric", "unit", "channel", *controllers, "best"])
        for r in table:
            w.writerow([r["scenario"], r["metric"], r["unit"], r["channel"],
                        *[repr(r["values"][c]) for c in controllers], " ".join(r["best"])])


def write_markdown(runs: Runs, path: Path, preamble: str = "") -> None:
    """One table per scenario, the best value of each row in bold."""
    table = rows(runs)
    controllers = list(next(iter(runs.values())))
    lines = ["# qtra metrics (MODEL.md §7)", ""]
    if preamble:
        lines += [preamble, ""]
    lines += ["Best value per row in **bold** (every metric is better lower). Errors use the true state.", ""]
    for scenario in runs:
        lines += [f"## {scenario}", "", "| metric | unit | channel | " + " | ".join(controllers) + " |",
                  "|---|---|---|" + "---:|" * len(controllers)]
        for r in (r for r in table if r["scenario"] == scenario):
            cells = [f"**{_fmt(r['values'][c])}**" if c in r["best"] else _fmt(r["values"][c]) for c in controllers]
            lines.append(f"| {r['metric']} | {r['unit']} | {r['channel']} | " + " | ".join(cells) + " |")
        lines.append("")
    path.write_text("\n".join(lines))


class Progress:
    """A one-line progress bar on stderr, redrawn in place on a terminal and
    printed every ~10 % otherwise (logs stay short)."""

    def __init__(self, total: int, label: str = "", stream: TextIO | None = None, width: int = 30) -> None:
        self.total, self.label, self.width = max(total, 1), label, width
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.done = 0
        self.t0 = time.perf_counter()
        self._last_decile = -1

    def update(self, what: str = "", n: int = 1) -> None:
        self.done = min(self.done + n, self.total)
        frac = self.done / self.total
        filled = round(self.width * frac)
        bar = "#" * filled + "." * (self.width - filled)
        elapsed = time.perf_counter() - self.t0
        line = f"{self.label} [{bar}] {self.done}/{self.total} {elapsed:5.1f}s {what}"
        if self.tty:
            self.stream.write("\r" + line[:119].ljust(119))
            if self.done == self.total:
                self.stream.write("\n")
        else:
            decile = int(frac * 10)
            if decile != self._last_decile or self.done == self.total:
                self._last_decile = decile
                self.stream.write(line + "\n")
        self.stream.flush()


def summary_lines(runs: Runs, metric: str = "iae", scale: float = 180 / np.pi, unit: str = "deg·s") -> list[str]:
    """A compact table: per scenario, the metric summed over the channels for
    each controller, the best marked with *."""
    controllers = list(next(iter(runs.values())))
    table = {}
    for scenario, by_ctrl in runs.items():
        vals = [float(np.sum(by_ctrl[c].metrics[metric])) * scale for c in controllers]
        finite = [v for v in vals if math.isfinite(v)]
        best = min(finite) if finite else math.nan
        table[scenario] = [f"{v:.4g}" + ("*" if v == best else " ") for v in vals]
    w = max([len(c) for c in controllers] + [len(x) for r in table.values() for x in r]) + 2
    first = max(len(f"{metric} ({unit})"), *(len(s) for s in runs)) + 2
    lines = [f"{metric} ({unit})".ljust(first) + "".join(c.rjust(w) for c in controllers)]
    for scenario, cells in table.items():
        lines.append(scenario.ljust(first) + "".join(x.rjust(w) for x in cells))
    return lines


def controllers_of(runs: Runs) -> Sequence[str]:
    """The controllers of a run set, in table order."""
    return list(next(iter(runs.values())))
