"""Metric catalogue and markdown tables of the evaluation results (docs/method.md §6)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from socialnav.report.results import EvalResult, Stat


@dataclass(frozen=True)
class Metric:
    """A column of the result tables: key in metrics.json, header, unit (empty: a fraction or count)."""

    key: str
    label: str
    unit: str = ""
    digits: int = 3

    @property
    def header(self) -> str:
        return f"{self.label} ({self.unit})" if self.unit else self.label


OUTCOME_METRICS = (
    Metric("success", "Goal-reaching rate"),
    Metric("goal_reached", "Goal reached (any)"),
    Metric("collided", "Collision rate"),
    Metric("collisions", "Collisions / episode"),
    Metric("timeout", "Timeout rate"),
)
MOTION_METRICS = (
    Metric("orientation_change_deg", "Orientation change", "deg/step"),
    Metric("path_length_ratio", "Path length ratio"),
    Metric("min_ped_distance", "Min. ped. distance", "m"),
    Metric("intimate_fraction", "Intimate fraction"),
    Metric("personal_fraction", "Personal fraction"),
)

# Who caused the collisions (docs/method.md §6 "Who caused a collision"); the agent's part is a ratio of means.
BLAME_METRICS = (
    Metric("collided", "Collision rate"),
    Metric("collided_by_agent", "Caused by the agent"),
    Metric("collided_by_pedestrian", "Caused by a pedestrian"),
)
# The metrics the field shares (docs/method.md §6 "Shared metrics").
SHARED_METRICS = (
    Metric("spl", "SPL"),
    Metric("col_ii", "Col-II (0.2 m)"),
    Metric("min_ttc_s", "Min. time to collision", "s", 2),
    Metric("jerk_mean", "Mean jerk", "m/s³", 1),
    Metric("timeout", "Timeout rate"),
    Metric("ade", "ADE 4.8 s", "m"),
    Metric("fde", "FDE 4.8 s", "m"),
)


REWARD_METRICS = (
    Metric("reward_high_risk", "Reward, high-risk states"),
    Metric("reward_low_risk", "Reward, no high-risk bin"),
)


def drift_metrics(segments: list[int]) -> tuple[Metric, ...]:
    return tuple(Metric(f"drift_{s}", f"Drift S_T={s}", "m") for s in segments)


def fmt(x: float | None, digits: int = 3, signed: bool = False) -> str:
    """A number as the report prints it (``signed``: with its sign, for a difference); None / NaN as an em dash."""
    if x is None or not math.isfinite(x):
        return "—"
    return f"{x:+.{digits}f}" if signed else f"{x:.{digits}f}"


def fmt_stat(s: Stat | None, digits: int = 3) -> str:
    """``mean [lo, hi]``, then ``⟨lo, hi⟩`` where the interval is over seeds (the prediction interval of a rerun's
    mean); the mean alone when the input had no interval."""
    if s is None:
        return "—"
    if not (math.isfinite(s.lo) and math.isfinite(s.hi)):
        return fmt(s.mean, digits)
    text = f"{fmt(s.mean, digits)} [{fmt(s.lo, digits)}, {fmt(s.hi, digits)}]"
    if math.isfinite(s.pred_lo) and math.isfinite(s.pred_hi):
        text += f" ⟨{fmt(s.pred_lo, digits)}, {fmt(s.pred_hi, digits)}⟩"
    return text


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    """A GitHub markdown table (pipes in cells escaped)."""
    def cell(x: str) -> str:
        return str(x).replace("|", "\\|")

    lines = ["| " + " | ".join(cell(h) for h in header) + " |",
             "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def interval_kind(result: EvalResult, metrics: tuple[Metric, ...]) -> str:
    """Which interval the row shows: across seeds if any of its metrics uses one, else bootstrap."""
    if any(result.uses_seed_interval(m.key) for m in metrics):
        return f"t over {len(result.seeds)} seeds"
    return "bootstrap"


def result_table(results: Mapping[str, EvalResult | None], metrics: tuple[Metric, ...],
                 with_counts: bool = False) -> str:
    """One row per method (``None``: not run), one column per metric that any method measured.

    Columns no method has are left out, so the table shows what exists.
    """
    present = [m for m in metrics if any(r is not None and r.stat(m.key) is not None for r in results.values())]
    if not present and not with_counts:
        return "*None of these metrics was measured.*"
    header = ["Method"] + (["Episodes (per seed)", "Seeds", "CI"] if with_counts else []) + [m.header for m in present]
    rows = []
    for method, r in results.items():
        if r is None:
            rows.append([method] + (["not run", "", ""] if with_counts else []) + ["not run"] * len(present))
            continue
        counts = [str(r.n_episodes), ", ".join(str(s) for s in r.seeds) or "—",
                  interval_kind(r, metrics)] if with_counts else []
        rows.append([method] + counts + [fmt_stat(r.stat(m.key), m.digits) for m in present])
    return markdown_table(header, rows)


def blame_table(results: dict[str, EvalResult | None]) -> str | None:
    """Collision rate, the episodes with a contact the agent / a pedestrian caused, and the agent's part of the
    collision rate (mean of collided_by_agent / mean of collided); None when no method has the blame columns."""
    rows = {m: r for m, r in results.items() if r is not None and r.stat("collided_by_agent") is not None}
    if not rows:
        return None
    header = ["Method"] + [m.header for m in BLAME_METRICS] + ["Agent's part of the collision rate"]
    body = []
    for method, r in rows.items():
        collided, by_agent = r.mean("collided"), r.mean("collided_by_agent")
        part = by_agent / collided if collided and by_agent is not None else None
        body.append([method] + [fmt_stat(r.stat(m.key), m.digits) for m in BLAME_METRICS] + [fmt(part, 2)])
    return markdown_table(header, body)

