"""PNG figures in the style of the paper's Fig. 4–9; every error bar is a 95% confidence interval.

Figures are drawn on :class:`matplotlib.figure.Figure` objects with the Agg canvas (no pyplot, no
global state, no display needed). Inputs are plain numbers: ``{method: Stat}`` mappings and a
long table of training histories.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from socialnav.methods import is_learned
from socialnav.report.results import Stat

LEARNED_COLOR = "#1f77b4"
RISK_COLOR = "#d62728"
BASELINE_COLOR = "#7f7f7f"
REFERENCE_COLOR = "#2ca02c"
# Line colours of the drift plot for methods other than irl_risk (red) and ground_truth (black):
# tab10 without its red and green, then darker shades.
LINE_COLORS = ("#1f77b4", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf",
               "#393b79", "#8c6d31", "#843c39", "#637939")
_TAB20 = colormaps["tab20"]          # one colour per method of the benchmark figure
PNG_METADATA = {"Software": None}   # no matplotlib version in the file: same inputs, same bytes


def method_color(method: str) -> str:
    if method == "irl_risk":
        return RISK_COLOR
    if method == "ground_truth":
        return REFERENCE_COLOR
    return LEARNED_COLOR if is_learned(method) else BASELINE_COLOR


def _new_figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png", metadata=PNG_METADATA)
    return path


def _yerr(stats: list[Stat | None]) -> np.ndarray:
    """Asymmetric error bars ``[2, n]`` from the intervals (0 where an interval is missing)."""
    err = np.zeros((2, len(stats)))
    for i, s in enumerate(stats):
        if s is not None and math.isfinite(s.lo) and math.isfinite(s.hi):
            err[0, i] = max(s.mean - s.lo, 0.0)
            err[1, i] = max(s.hi - s.mean, 0.0)
    return err


def _color_legend(ax) -> None:
    handles = [Patch(facecolor=c, edgecolor="black", linewidth=0.5, label=label) for c, label in (
        (RISK_COLOR, "risk + IRL"), (LEARNED_COLOR, "other learned"), (BASELINE_COLOR, "baselines"),
        (REFERENCE_COLOR, "ground truth"))]
    ax.legend(handles=handles, fontsize=7, loc="best")


def _bars(ax, stats: dict[str, Stat | None], ylabel: str, title: str) -> None:
    methods = list(stats)
    values = [s.mean if s is not None else np.nan for s in stats.values()]
    x = np.arange(len(methods))
    ax.bar(x, values, yerr=_yerr(list(stats.values())), capsize=3,
           color=[method_color(m) for m in methods], edgecolor="black", linewidth=0.5)
    for i, s in enumerate(stats.values()):
        if s is None:
            ax.text(x[i], 0, "not run", rotation=90, ha="center", va="bottom", fontsize=7, color="0.4")
    ax.set_xticks(x, methods, rotation=40, ha="right", fontsize=8)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(axis="y", alpha=0.3)


def outcome_figure(path: Path, dataset: str, panels: list[tuple[str, str, dict[str, Stat | None]]]) -> Path:
    """Paper Fig. 4/6: one bar panel per ``(title, ylabel, {method: Stat})``, e.g. goal-reaching and collisions."""
    fig = _new_figure(4.2 * len(panels), 4.2)
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, (title, ylabel, stats) in zip(axes, panels):
        _bars(ax, stats, ylabel, title)
    _color_legend(axes[0])
    fig.suptitle(f"{dataset}: goal reaching and collisions per method (error bars: 95% CI)")
    return _save(fig, path)


def orientation_figure(path: Path, dataset: str, stats: dict[str, Stat | None]) -> Path:
    """Paper Fig. 5/7: normalised change in orientation per method (deg/step)."""
    fig = _new_figure(7.0, 4.2)
    ax = fig.subplots()
    _bars(ax, stats, "orientation change (deg / step)",
          f"{dataset}: normalised change in orientation (lower = smoother; 95% CI)")
    _color_legend(ax)
    return _save(fig, path)


def drift_figure(path: Path, dataset: str, segments: list[int], curves: dict[str, list[Stat | None]]) -> Path:
    """Paper Fig. 8/9: drift (m) against segment length S_T (frames), one line per method."""
    fig = _new_figure(7.5, 4.6)
    ax = fig.subplots()
    markers = "osD^v<>pPX*h"
    others = iter(LINE_COLORS * 3)
    for i, (method, stats) in enumerate(curves.items()):
        ok = [j for j, s in enumerate(stats) if s is not None]
        if not ok:
            continue
        xs = np.array(segments, float)[ok]
        ys = [s.mean for s in stats if s is not None]   # those of ok, in order
        color = {"irl_risk": RISK_COLOR, "ground_truth": "black"}.get(method) or next(others)
        ax.errorbar(xs, ys, yerr=_yerr([stats[j] for j in ok]), marker=markers[i % len(markers)], capsize=3,
                    label=method, color=color, linestyle="--" if method == "ground_truth" else "-",
                    linewidth=2.2 if method == "irl_risk" else 1.2)
    ax.set_xscale("log")
    ax.set_xticks(segments, [str(s) for s in segments])
    ax.minorticks_off()
    ax.set_xlabel("segment length S_T (frames, 25 fps)")
    ax.set_ylabel("drift (m)")
    ax.set_title(f"{dataset}: drift from the ground truth vs segment length (95% CI)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return _save(fig, path)


TRAINING_CURVES = {
    "svf_diff": ("SVF difference ‖μ_D − μ_π‖₁", "Training: SVF difference per iteration (★ = selected checkpoint)"),
    "goal_rate": ("training goal rate (greedy, collisions end)",
                  "Training: goal rate of the greedy policy on the training pedestrians (★ = selected)"),
}


def training_figure(path: Path, history: pd.DataFrame, selected: dict[str, dict[int, int]],
                    column: str = "svf_diff") -> Path:
    """``column`` (SVF difference ‖μ_D − μ_π‖₁ or training goal rate) per IRL iteration, one line per seed,
    one panel per learned method.

    The checkpoint kept by ``select`` (smallest SVF difference) is marked with a star.
    """
    ylabel, title = TRAINING_CURVES[column]
    methods = [m for m in dict.fromkeys(history["method"]) if history.loc[history["method"] == m,
                                                                           "svf_diff"].notna().any()]
    n = max(len(methods), 1)
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    fig = _new_figure(4.4 * cols, 3.6 * rows)
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    for ax, method in zip(axes, methods):
        h = history[history["method"] == method]
        for seed, g in h.groupby("seed", sort=True):
            g = g.sort_values("iteration")
            (line,) = ax.plot(g["iteration"], g[column], marker=".", label=f"seed {seed}")
            it = selected.get(method, {}).get(int(seed))
            sel = g[g["iteration"] == it]
            if not sel.empty:
                ax.plot(sel["iteration"], sel[column], marker="*", markersize=13, color=line.get_color(),
                        markeredgecolor="black", linestyle="none")
        ax.set_title(method, fontsize=10)
        ax.set_xlabel("IRL iteration")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        if h["seed"].nunique() <= 8:
            ax.legend(fontsize=7)
    for ax in axes[len(methods):]:
        ax.set_axis_off()
    if not methods:
        axes[0].text(0.5, 0.5, "no training history", ha="center", va="center")
    fig.suptitle(title)
    return _save(fig, path)


def fold_outcome_figure(path: Path, folds: list[str],
                        points: dict[str, dict[str, dict[str, tuple[float, float]]]]) -> Path:
    """Success against collisions per method, one panel per fold (and the mean over folds, ``"mean"``), under each
    crowd: ``points[crowd][method][fold] = (collided, success)``. A filled marker is the first crowd (the replay),
    a hollow one the next; a thin line joins one method's two. Learned methods are circles, baselines squares."""
    panels = [*folds, "mean"]
    crowds = list(points)
    methods = list(dict.fromkeys(m for c in crowds for m in points[c]))
    palette = [tuple(c) for c in _TAB20(np.linspace(0, 1, 20))]
    colour = {m: palette[i % len(palette)] for i, m in enumerate(methods)}
    fig = _new_figure(3.0 * len(panels), 3.6)
    axes = fig.subplots(1, len(panels), sharex=True, sharey=True, squeeze=False)[0]
    for ax, panel in zip(axes, panels):
        for m in methods:
            xy = [points[c][m][panel] for c in crowds if m in points[c] and panel in points[c][m]]
            if len(xy) > 1:
                ax.plot([p[0] for p in xy], [p[1] for p in xy], color=colour[m], linewidth=0.6, alpha=0.6)
            for k, (x, y) in enumerate(xy):
                ax.scatter([x], [y], s=28, marker="o" if is_learned(m) else "s", linewidths=1.0,
                           facecolors=colour[m] if k == 0 else "none", edgecolors=colour[m], zorder=3)
        ax.set_title(panel, fontsize=9)
        ax.set_xlabel("collision rate", fontsize=8)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    axes[0].set_ylabel("success rate", fontsize=8)
    handles = [Patch(facecolor=colour[m], label=m) for m in methods]
    handles += [Patch(facecolor="grey", label=f"{crowds[0]} crowd (filled)")]
    handles += [Patch(facecolor="none", edgecolor="grey", label=f"{c} crowd (hollow)") for c in crowds[1:]]
    fig.legend(handles=handles, fontsize=6, loc="outside right center")
    return _save(fig, path)
