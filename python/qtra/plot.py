"""Figures of qtra runs with matplotlib (object API, no pyplot state, so any
backend works; ``qtra reproduce`` renders with Agg).

- :func:`attitude_figure`: roll, pitch and yaw against the reference for
  several controllers on one scenario, with a zoomed inset per channel where
  the curves overlap — the layout of the paper's Figures 7–10.
- :func:`control_figure`: the applied torques u (N·m).
- :func:`mu_figure`: the adaptive switching factor μ_N of eq (22).
- :func:`signal_figure`: any (N, 3) per-channel signal.

Angles are shown in degrees (the edge of the program, where people read them).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from qtra._qtra import SimResult

#: A fixed colour per controller, so every figure reads the same way; the
#: paper's own controller (annsmc) is drawn thicker.
COLORS = {
    "annsmc": "#d62728",
    "cnnsmc": "#ff7f0e",
    "dipid": "#2ca02c",
    "smc": "#9467bd",
    "smc_sat": "#1f77b4",
    "stsmc": "#8c564b",
}
CHANNELS = ("roll φ", "pitch θ", "yaw ψ")
SCENARIO_TITLES = {
    "step": "Case 1: step to (3°, 1°, 2°)",
    "noise": "Case 2: step with sensor noise (±0.01)",
    "disturbance": "Case 3: step with disturbance Ψ(t) and 1.1× inertia",
    "tracking": "Case 4: hybrid superposition tracking",
}


def _style(name: str) -> dict[str, Any]:
    return {
        "color": COLORS.get(name),
        "lw": 1.8 if name == "annsmc" else 1.1,
        "label": name,
        "zorder": 3 if name == "annsmc" else 2,
    }


def _inset_window(
    t: np.ndarray, curves: list[np.ndarray], ref: np.ndarray, tracking: bool
) -> tuple[float, float, float, float] | None:
    """Where the curves overlap, as (t0, t1, y0, y1).

    A step: the knee where the controllers arrive at the reference (from
    0.1 s before the median curve reaches 95 % of the step to 0.6 s after),
    y within ±5 % of the step around the reference, so that curves lying
    on top of each other separate. Tracking: ±0.04 s around the highest peak of
    the reference in 30–90 % of the run, y from the curves there.
    """
    if len(t) < 10:
        return None
    T = float(t[-1])
    stack = np.vstack(curves)
    if tracking:
        sel = np.flatnonzero((t >= 0.3 * T) & (t <= 0.9 * T))
        if len(sel) == 0:
            return None
        tc = float(t[sel[np.argmax(ref[sel])]])
        t0, t1 = tc - 0.04, tc + 0.04
        win = (t >= t0) & (t <= t1)
        vals = np.concatenate([stack[:, win].ravel(), ref[win]])
    else:
        step = float(ref[-1])
        if step == 0.0:
            return None
        med = np.median(stack, axis=0) / step
        arrived = np.flatnonzero(med >= 0.95)
        t95 = float(t[arrived[0]]) if len(arrived) else 0.3 * T
        t0, t1 = max(0.0, t95 - 0.1), min(T, t95 + 0.6)
        win = (t >= t0) & (t <= t1)
        band = 0.05 * abs(step)
        vals = np.clip(np.concatenate([stack[:, win].ravel(), ref[win]]), step - band, step + band)
    vals = vals[np.isfinite(vals)]
    if len(vals) == 0:
        return None
    lo, hi = float(vals.min()), float(vals.max())
    pad = max(0.12 * (hi - lo), 1e-4)
    return t0, t1, lo - pad, hi + pad


def _make_room_below(ax: Axes, t: np.ndarray, curves: list[np.ndarray], box: tuple[float, float, float, float]) -> None:
    """Lowers the axes' bottom limit until no curve passes under the inset
    `box` (axes coordinates), so the zoom never hides data."""
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    left, right = x0 + box[0] * (x1 - x0), x0 + (box[0] + box[2]) * (x1 - x0)
    top = box[1] + box[3] + 0.03
    sel = (t >= left) & (t <= right)
    if not sel.any():
        return
    lowest = min(float(np.nanmin(c[sel])) for c in curves)
    # Want (lowest - y0') / (y1 - y0') >= top  <=>  y0' <= (lowest - top*y1) / (1 - top).
    need = (lowest - top * y1) / (1 - top)
    if need < y0:
        ax.set_ylim(need, y1)


def attitude_figure(results: Sequence[SimResult], title: str | None = None, inset: bool = True) -> Figure:
    """Roll, pitch, yaw (deg) of each result against the (shared) reference."""
    if not results:
        raise ValueError("attitude_figure needs at least one result")
    fig = Figure(figsize=(10, 8.5), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    scenario = results[0].scenario
    fig.suptitle(title or SCENARIO_TITLES.get(scenario, scenario), fontsize=13)
    for ch, ax in enumerate(axes):
        t = results[0].t
        ref = np.degrees(results[0].reference[:, 2 * ch])
        curves = []
        for res in results:
            y = np.degrees(res.state[:, 2 * ch])
            curves.append(y)
            ax.plot(res.t, y, **_style(res.controller))
        ax.plot(t, ref, color="black", ls="--", lw=1.0, label="reference", zorder=4)
        ax.set_ylabel(f"{CHANNELS[ch]} (deg)")
        ax.grid(True, alpha=0.3)
        window = _inset_window(t, curves, ref, tracking=scenario == "tracking") if inset else None
        if window is not None:
            x0, x1, y0, y1 = window
            box = (0.60, 0.11, 0.37, 0.47)
            _make_room_below(ax, t, [*curves, ref], box)
            ins = ax.inset_axes(box)
            for res, y in zip(results, curves, strict=True):
                ins.plot(res.t, y, **_style(res.controller))
            ins.plot(t, ref, color="black", ls="--", lw=1.0)
            ins.set_xlim(x0, x1)
            ins.set_ylim(y0, y1)
            ins.tick_params(labelsize=7)
            ins.grid(True, alpha=0.3)
            ins.set_facecolor("#fafafa")
            ax.indicate_inset_zoom(ins, edgecolor="0.4")
    axes[-1].set_xlabel("t (s)")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=10, frameon=False)
    return fig


def draw_signal(ax: Axes, t: np.ndarray, y: np.ndarray, color: str | None, bins: int = 500) -> None:
    """Draws y(t); a long signal as its min–max band per time bin (filled)
    plus the bin means. A chattering torque drawn sample by sample is a solid
    block of long strokes that is slow to render and hides nothing more than
    the band shows: at the panel's resolution the two look the same."""
    n = len(t)
    if n <= 4 * bins:
        ax.plot(t, y, color=color, lw=0.7)
        return
    edges = np.linspace(0, n, bins + 1).astype(int)
    seg = np.minimum.reduceat(y, edges[:-1]), np.maximum.reduceat(y, edges[:-1]), np.add.reduceat(y, edges[:-1])
    lo, hi, total = seg
    mean = total / np.diff(edges)
    tc = t[edges[:-1]]
    ax.fill_between(tc, lo, hi, color=color, alpha=0.45, lw=0, step="post")
    ax.plot(tc, mean, color=color, lw=0.7)


def signal_figure(
    results: Sequence[SimResult], attr: str, ylabel: str, title: str, names: Sequence[str] = CHANNELS
) -> Figure:
    """One (N, 3) array attribute of each result: a grid with a row per
    channel and a column per controller (chattering signals drawn over each
    other would hide one another); long signals as min–max bands
    (:func:`draw_signal`). Results whose signal is all NaN (a
    controller without it) are left out; rows share their y range."""
    shown = [r for r in results if np.isfinite(getattr(r, attr)).any()]
    ncol = max(1, len(shown))
    fig = Figure(figsize=(max(8.5, 2.6 * ncol), 6.5), layout="constrained")
    axes = np.atleast_2d(fig.subplots(3, ncol, sharex=True, sharey="row", squeeze=False))
    fig.suptitle(title, fontsize=13)
    for j, res in enumerate(shown):
        axes[0, j].set_title(res.controller, color=COLORS.get(res.controller, "black"), fontsize=11)
        for ch in range(3):
            ax = axes[ch, j]
            draw_signal(ax, res.t, getattr(res, attr)[:, ch], COLORS.get(res.controller))
            ax.grid(True, alpha=0.3)
            ax.tick_params(labelsize=8)
    for ch in range(3):
        axes[ch, 0].set_ylabel(f"{names[ch]}\n{ylabel}")
    for j in range(ncol):
        axes[-1, j].set_xlabel("t (s)")
    if not shown:
        axes[1, 0].text(0.5, 0.5, f"no controller has {attr}", ha="center", transform=axes[1, 0].transAxes)
    return fig


def control_figure(results: Sequence[SimResult], title: str | None = None) -> Figure:
    """Applied (clamped) torques u, N·m."""
    scenario = results[0].scenario if results else ""
    return signal_figure(
        results, "control", "u (N·m)", title or f"Control input — {SCENARIO_TITLES.get(scenario, scenario)}",
        names=("roll", "pitch", "yaw"),
    )


def mu_figure(results: Sequence[SimResult], title: str | None = None) -> Figure:
    """μ_N of eq (22) for the controllers that have it."""
    scenario = results[0].scenario if results else ""
    return signal_figure(
        results, "mu", "μ_N", title or f"μ_N, eq (22) — {SCENARIO_TITLES.get(scenario, scenario)}",
        names=("roll", "pitch", "yaw"),
    )
