"""The leave-one-out benchmark's tables (``reports/benchmark.md``): methods × folds, the mean, paired tests, floors.

Inputs are the episodes of every (fold, method) evaluation (``data/benchmark_eval/<fold>/<method>/``). Per
fold a learned method's cell is the mean over its seeds and episodes with the hierarchical interval across
seeds and episodes (:func:`socialnav.eval.stats.summarize`), a baseline's the mean of its one deterministic
run; the mean column is the mean of the fold means (the literature's AVG: every fold weighs the same,
whatever its number of pedestrians), with each seed's own mean of fold means for a learned method.

Paired comparisons pool the five folds' episodes (a scene is the test scene of one fold only, so
(seed, scene, ped_id) names one episode): the reference method (``benchmark.reference``) against every other
method, McNemar on the rates and Wilcoxon on the continuous metrics (:mod:`socialnav.eval.paired`), with one
Holm correction over every comparison of the table.

The collision floor: the ground truth baseline replays each pedestrian as recorded, so the fraction of its
episodes that touch another disc is the collision rate the data itself imposes on a scene.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from socialnav.eval.paired import holm, mcnemar, pair_episodes, wilcoxon
from socialnav.eval.stats import summarize
from socialnav.methods import is_learned
from socialnav.report.tables import Metric, fmt, markdown_table

TABLE_METRICS = (
    Metric("success", "Goal-reaching rate (success)"),
    Metric("collided", "Collision rate"),
    Metric("orientation_change_deg", "Orientation change", "deg/step", 2),
    Metric("collided_by_agent", "Collisions caused by the agent"),
    Metric("spl", "SPL"),
    Metric("path_length_ratio", "Path length ratio"),
    Metric("min_ttc_s", "Min. time to collision", "s", 2),
    Metric("jerk_mean", "Mean jerk", "m/s³", 1),
)
RATES = ("success", "collided", "collided_by_agent")            # McNemar
CONTINUOUS = ("orientation_change_deg", "spl", "path_length_ratio", "jerk_mean")   # Wilcoxon
SUMMARY_METRICS = ("success", "collided", "orientation_change_deg")   # README's mean row per method
FLOOR_METHOD = "ground_truth"
BEGIN = "<!-- benchmark:begin -->"
END = "<!-- benchmark:end -->"


@dataclass(frozen=True)
class Cell:
    """One method on one fold (or the mean over folds): ``mean``, the interval across seeds and episodes
    (``lo``, ``hi``; None for a baseline or the mean column) and each seed's value."""

    mean: float
    lo: float | None = None
    hi: float | None = None
    per_seed: dict[int, float] = field(default_factory=dict)

    def text(self, digits: int) -> str:
        out = fmt(self.mean, digits)
        if self.lo is not None and self.hi is not None:
            out += f" [{fmt(self.lo, digits)}, {fmt(self.hi, digits)}]"
        return out

    def to_json(self) -> dict:
        return {"mean": _finite(self.mean), "lo": self.lo, "hi": self.hi,
                "per_seed": {str(s): _finite(v) for s, v in sorted(self.per_seed.items())}}


@dataclass(frozen=True)
class Comparison:
    """The reference against ``method`` on ``metric`` over the pooled folds: ``n`` pairs, the effect (the
    reference's rate minus the method's, or the median paired difference), the raw and Holm-adjusted p."""

    method: str
    metric: str
    test: str
    n: int
    effect: float
    detail: str
    p: float
    p_holm: float = math.nan


@dataclass(frozen=True)
class Benchmark:
    """Everything ``reports/benchmark.md`` and ``benchmark.json`` show."""

    folds: list[str]
    methods: list[str]
    reference: str
    seeds: list[int]
    confidence: float
    cells: dict[str, dict[str, dict[str, Cell]]]   # metric -> method -> fold | "mean" -> Cell
    comparisons: list[Comparison]
    floor: pd.DataFrame                              # fold, scene, episodes, touching (ground truth)
    n_episodes: dict[str, int]                       # fold -> evaluated pedestrians


def _finite(x: float) -> float | None:
    return float(x) if x is not None and math.isfinite(x) else None


def fold_cells(episodes: pd.DataFrame, learned: bool, n_resamples: int, confidence: float) -> dict[str, Cell]:
    """``{metric: Cell}`` of one method on one fold (the metrics of :data:`TABLE_METRICS` it has)."""
    columns = [m.key for m in TABLE_METRICS if m.key in episodes.columns]
    stats = summarize(episodes, columns, n_resamples, confidence)
    out = {}
    for key, st in stats.items():
        mean = math.nan if st["mean"] is None else float(st["mean"])
        per_seed = {int(s): (math.nan if v is None else float(v)) for s, v in st["per_seed"].items()}
        if learned:
            out[key] = Cell(mean, st["seed_lo"], st["seed_hi"], per_seed)
        else:
            out[key] = Cell(mean, per_seed=per_seed)
    return out


def mean_cell(cells: list[Cell]) -> Cell:
    """The mean over folds: the mean of the fold means, and per seed the mean of that seed's fold means
    (seeds every fold has)."""
    mean = float(np.mean([c.mean for c in cells])) if cells else math.nan
    seeds = set.intersection(*(set(c.per_seed) for c in cells)) if cells else set()
    per_seed = {s: float(np.mean([c.per_seed[s] for c in cells])) for s in sorted(seeds)}
    return Cell(mean, per_seed=per_seed if len(per_seed) > 1 else {})


def compare(reference: pd.DataFrame, other: pd.DataFrame, method: str) -> list[Comparison]:
    """The reference's pooled episodes against ``method``'s, one comparison per metric both have."""
    out = []
    for key in RATES + CONTINUOUS:
        if key not in reference.columns or key not in other.columns:
            continue
        a, b = pair_episodes(reference, other, key)
        if key in RATES:
            t = mcnemar(a.astype(bool), b.astype(bool))
            effect = (t.a_only - t.b_only) / t.n if t.n else math.nan
            out.append(Comparison(method, key, "McNemar", t.n, effect,
                                  f"{t.a_only} / {t.b_only}", t.p))
        else:
            w = wilcoxon(a.astype(np.float64), b.astype(np.float64))
            out.append(Comparison(method, key, "Wilcoxon", w.n, w.median_diff, "", w.p))
    return out


def build(episodes: dict[tuple[str, str], pd.DataFrame], folds: list[str], methods: list[str], reference: str,
          n_resamples: int, confidence: float) -> Benchmark:
    """The benchmark of ``episodes[(fold, method)]`` (every fold × method must be there; KeyError otherwise)."""
    cells: dict[str, dict[str, dict[str, Cell]]] = {m.key: {} for m in TABLE_METRICS}
    seeds: set[int] = set()
    for method in methods:
        per_fold = {f: fold_cells(episodes[(f, method)], is_learned(method), n_resamples, confidence) for f in folds}
        if is_learned(method):
            seeds |= {int(s) for f in folds for s in episodes[(f, method)]["seed"].unique()}
        for metric in TABLE_METRICS:
            if all(metric.key in per_fold[f] for f in folds):
                row = {f: per_fold[f][metric.key] for f in folds}
                row["mean"] = mean_cell([row[f] for f in folds])
                cells[metric.key][method] = row
    comparisons: list[Comparison] = []
    if reference in methods:
        pooled = {m: pd.concat([episodes[(f, m)] for f in folds], ignore_index=True) for m in methods}
        for method in methods:
            if method != reference:
                comparisons += compare(pooled[reference], pooled[method], method)
        adjusted = holm([c.p for c in comparisons])
        comparisons = [Comparison(**{**c.__dict__, "p_holm": float(p)}) for c, p in zip(comparisons, adjusted)]
    floor_rows = []
    if FLOOR_METHOD in methods:
        for f in folds:
            gt = episodes[(f, FLOOR_METHOD)]
            for scene, g in gt.groupby("scene", sort=False):
                floor_rows.append({"fold": f, "scene": scene, "episodes": len(g),
                                   "touching": float(g["collided"].mean())})
    floor = pd.DataFrame(floor_rows, columns=["fold", "scene", "episodes", "touching"])
    n_episodes = {f: int(episodes[(f, methods[0])].groupby(["scene", "ped_id"]).ngroups) if methods else 0
                  for f in folds}
    return Benchmark(folds=list(folds), methods=list(methods), reference=reference, seeds=sorted(seeds),
                     confidence=confidence, cells=cells, comparisons=comparisons, floor=floor, n_episodes=n_episodes)


def _p(p: float) -> str:
    if not math.isfinite(p):
        return "—"
    return "< 0.001" if p < 0.001 else f"{p:.3f}"


def metric_table(b: Benchmark, metric: Metric) -> str:
    header = ["method"] + b.folds + ["mean"]
    rows = []
    for method, row in b.cells[metric.key].items():
        mean = row["mean"]
        text = fmt(mean.mean, metric.digits)
        if mean.per_seed:
            text += " (" + " / ".join(fmt(v, metric.digits) for _, v in sorted(mean.per_seed.items())) + ")"
        rows.append([f"`{method}`"] + [row[f].text(metric.digits) for f in b.folds] + [text])
    return markdown_table(header, rows)


def seed_table(b: Benchmark, key: str = "success") -> str:
    """Each learned method's value per fold and seed (the detailed table)."""
    header = ["method", "seed"] + b.folds + ["mean"]
    rows = []
    for method, row in b.cells[key].items():
        if not is_learned(method):
            continue
        for s in sorted(row[b.folds[0]].per_seed):
            vals = [row[f].per_seed.get(s, math.nan) for f in b.folds]
            rows.append([f"`{method}`", str(s)] + [fmt(v) for v in vals] + [fmt(float(np.mean(vals)))])
    return markdown_table(header, rows)


def comparison_table(b: Benchmark) -> str:
    header = ["method", "metric", "test", "pairs", f"`{b.reference}` − method", "discordant (ref only / method only)",
              "p", "p (Holm)"]
    rows = [[f"`{c.method}`", c.metric, c.test, str(c.n), fmt(c.effect, 3, signed=True), c.detail or "—", _p(c.p),
             _p(c.p_holm)] for c in b.comparisons]
    return markdown_table(header, rows)


def floor_table(b: Benchmark) -> str:
    header = ["fold", "scene", "episodes", "ground-truth episodes touching another disc"]
    rows = [[r.fold, r.scene, str(r.episodes), fmt(r.touching)] for r in b.floor.itertuples()]
    return markdown_table(header, rows)


def markdown(b: Benchmark, *, params_hash: str, git_commit: str | None) -> str:
    conf = f"{round(100 * b.confidence)}%"
    parts = [
        "# ETH/UCY leave-one-out benchmark",
        "",
        f"Generated by `socialnav benchmark-report` (params {params_hash}, commit {git_commit or 'unknown'}). "
        f"Folds {', '.join(b.folds)}: each trains on the other scenes and tests on its own "
        f"({', '.join(f'{f} {n} pedestrians' for f, n in b.n_episodes.items())}); docs/benchmark.md has the split "
        "and the protocol. Learned methods: mean over seeds "
        f"{', '.join(map(str, b.seeds))} [{conf} interval across seeds and episodes]; the mean column is the mean "
        "of the fold means (each seed's own in brackets); baselines are deterministic.",
    ]
    for metric in TABLE_METRICS:
        if b.cells[metric.key]:
            parts += ["", f"## {metric.header}", "", metric_table(b, metric)]
    if any(is_learned(m) for m in b.cells["success"]):
        parts += ["", "## Success per seed", "", seed_table(b)]
    if b.comparisons:
        parts += ["", f"## `{b.reference}` against every other method, episode by episode", "",
                  "The five folds' episodes pooled, each pair the same pedestrian (and seed: a deterministic "
                  "baseline's one episode is paired with every seed of a learned method). Rates: exact McNemar "
                  "test on the discordant pairs; continuous metrics: Wilcoxon signed-rank test, the effect the "
                  "median paired difference. p (Holm): Holm–Bonferroni over every row of this table.", "",
                  comparison_table(b)]
    if len(b.floor):
        parts += ["", "## Collision floor", "",
                  "The ground truth replays each pedestrian as recorded: the fraction of its episodes that touch "
                  "another disc (radii env.agent_radius + env.ped_radius) is the collision rate the data itself "
                  "imposes on a scene.", "", floor_table(b)]
    return "\n".join(parts) + "\n"


def summary(b: Benchmark, *, params_hash: str) -> str:
    """README's block: the mean over folds per method of success, collided and orientation change."""
    labels = {"success": "success", "collided": "collided", "orientation_change_deg": "deg/step"}
    header = ["method"] + [f"mean {labels[k]}" for k in SUMMARY_METRICS]
    digits = {m.key: m.digits for m in TABLE_METRICS}
    rows = []
    for method in b.methods:
        row = [f"`{method}`"]
        for key in SUMMARY_METRICS:
            cell = b.cells[key].get(method, {}).get("mean")
            if cell is None:
                row.append("—")
                continue
            text = fmt(cell.mean, digits[key])
            if key == "success" and cell.per_seed:
                text += " (" + " / ".join(fmt(v) for _, v in sorted(cell.per_seed.items())) + ")"
            row.append(text)
        rows.append(row)
    note = (f"Generated by `socialnav benchmark-report` (params {params_hash}): the mean over the folds "
            f"{', '.join(b.folds)} (each seed's success in brackets); per fold, intervals and paired tests: "
            "reports/benchmark.md.")
    return markdown_table(header, rows) + "\n\n" + note + "\n"


def to_json(b: Benchmark) -> dict:
    return {
        "folds": b.folds, "methods": b.methods, "reference": b.reference, "seeds": b.seeds,
        "n_episodes": b.n_episodes,
        "metrics": {metric: {method: {k: c.to_json() for k, c in row.items()} for method, row in by_method.items()}
                    for metric, by_method in b.cells.items() if by_method},
        "paired": [{"method": c.method, "metric": c.metric, "test": c.test, "n": c.n, "effect": _finite(c.effect),
                    "p": _finite(c.p), "p_holm": _finite(c.p_holm)} for c in b.comparisons],
        "floor": [{"fold": r.fold, "scene": r.scene, "episodes": int(r.episodes), "touching": float(r.touching)}
                  for r in b.floor.itertuples()],
    }
