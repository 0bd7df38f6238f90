"""The leave-one-out benchmark's tables (``reports/benchmark.md``): methods × folds, the mean, paired tests, floors.

Inputs are the episodes of every (fold, method) evaluation (``data/benchmark_eval/<fold>/<method>/``). Per
fold a learned method's cell is the mean of its seeds' means with the seed-level intervals
(:func:`socialnav.eval.stats.seed_interval`: the t confidence interval and the prediction interval of a rerun's
mean), a baseline's the mean of its one deterministic run; the mean column is the mean of the fold means (the
literature's AVG: every fold weighs the same, whatever its number of pedestrians), with the same two intervals
over each seed's own mean of fold means for a learned method.

Paired comparisons pool the five folds' episodes (a scene is the test scene of one fold only, so
(seed, scene, ped_id) names one episode): each reference method (``benchmark.reference`` and the learned
methods of :data:`socialnav.methods.SECOND_REFERENCES` that ran) against every other method, McNemar on the
rates and Wilcoxon on the continuous metrics, with the seed as the unit
(:func:`socialnav.eval.paired.seed_unit_test`: each seed's pairs tested apart, p the largest of the seeds'), and
one Holm correction over every comparison of the table.

The collision floor: the ground truth baseline replays each pedestrian as recorded, so the fraction of its
episodes that touch another disc is the collision rate the data itself imposes on a scene.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from socialnav.eval.paired import holm
from socialnav.eval.stats import summarize
from socialnav.methods import SECOND_REFERENCES, is_learned
from socialnav.report.seeds import (
    SEPARATED,
    metric_bounds,
    pair_by_seed,
    seed_interval,
    seed_unit_test,
)
from socialnav.report.summary import order_lines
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
CROWD_METRICS = ("success", "collided", "collided_by_agent")            # the tables of another crowd
FLOOR_METHOD = "ground_truth"
# How an episode ends, each in one class (they sum to 1): the outcomes of socialnav.eval.outcome, a collision without
# the goal split by who caused its contacts (socialnav.eval.shared: the agent's when it caused any).
FAILURE_CLASSES = ("success", "goal after collision", "collision, agent's", "collision, pedestrian's", "timeout")
BEGIN = "<!-- benchmark:begin -->"
END = "<!-- benchmark:end -->"


@dataclass(frozen=True)
class Cell:
    """One method on one fold (or the mean over folds): ``mean``, the seed-level confidence interval (``lo``,
    ``hi``) and prediction interval (``pred_lo``, ``pred_hi``; all None for a baseline or a single seed) and each
    seed's value."""

    mean: float
    lo: float | None = None
    hi: float | None = None
    per_seed: dict[int, float] = field(default_factory=dict)
    pred_lo: float | None = None
    pred_hi: float | None = None

    @classmethod
    def of_seeds(cls, per_seed: dict[int, float], key: str, confidence: float) -> Cell:
        """A learned method's cell from its seeds' values of metric ``key``: their mean and seed intervals."""
        iv = seed_interval(per_seed.values(), confidence, metric_bounds(key))
        return cls(iv.mean, _finite(iv.lo), _finite(iv.hi), dict(per_seed), _finite(iv.pred_lo), _finite(iv.pred_hi))

    def text(self, digits: int, prediction: bool = True) -> str:
        out = fmt(self.mean, digits)
        if self.lo is not None and self.hi is not None:
            out += f" [{fmt(self.lo, digits)}, {fmt(self.hi, digits)}]"
        if prediction and self.pred_lo is not None and self.pred_hi is not None:
            out += f" ⟨{fmt(self.pred_lo, digits)}, {fmt(self.pred_hi, digits)}⟩"
        return out

    def to_json(self) -> dict:
        return {"mean": _finite(self.mean), "lo": self.lo, "hi": self.hi, "pred_lo": self.pred_lo,
                "pred_hi": self.pred_hi, "per_seed": {str(s): _finite(v) for s, v in sorted(self.per_seed.items())}}


@dataclass(frozen=True)
class Comparison:
    """``reference`` against ``method`` on ``metric`` over the pooled folds, the seed as the unit: ``seeds``
    tested, ``n`` pairs in all, the mean and median paired difference (the reference's value minus the
    method's; for a rate the mean is the difference of the rates), the discordant pairs for a rate, p (the
    largest of the seeds' p-values) and its Holm adjustment."""

    method: str
    metric: str
    test: str
    n: int
    effect: float            # the mean paired difference
    detail: str
    p: float
    p_holm: float = math.nan
    reference: str = ""
    median: float = math.nan
    seeds: int = 0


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
    # method -> fold -> each of FAILURE_CLASSES' share and, where the episodes have them, the median pedestrians
    # within r2 at a failure's decisive state and the median distance left to the goal at a timeout
    failures: dict[str, dict[str, dict[str, float]]] = field(default_factory=dict)
    crowd: str = "replay"                            # the crowd of these cells (eval.crowd)
    crowds: dict[str, Benchmark] = field(default_factory=dict)   # the same folds against each other crowd


def with_crowds(b: Benchmark, crowd: str, crowds: dict[str, Benchmark]) -> Benchmark:
    """``b`` (the main protocol, against ``crowd``) with the benchmarks of the other crowds beside it."""
    return replace(b, crowd=crowd, crowds={c: replace(x, crowd=c) for c, x in crowds.items()})


def _finite(x: float | None) -> float | None:
    return float(x) if x is not None and math.isfinite(x) else None


def fold_cells(episodes: pd.DataFrame, learned: bool, n_resamples: int, confidence: float) -> dict[str, Cell]:
    """``{metric: Cell}`` of one method on one fold (the metrics of :data:`TABLE_METRICS` it has)."""
    columns = [m.key for m in TABLE_METRICS if m.key in episodes.columns]
    stats = summarize(episodes, columns, n_resamples, confidence)
    out = {}
    for key, st in stats.items():
        mean = math.nan if st["mean"] is None else float(st["mean"])
        per_seed = {int(s): (math.nan if v is None else float(v)) for s, v in st["per_seed"].items()}
        if learned and sum(math.isfinite(v) for v in per_seed.values()) > 1:
            out[key] = Cell.of_seeds(per_seed, key, confidence)
        else:
            out[key] = Cell(mean, per_seed=per_seed)
    return out


def failure_breakdown(episodes: pd.DataFrame) -> dict[str, float]:
    """How one method's episodes on one fold end (every seed's episodes pooled, so the mean of the seeds' shares):
    the share of each of :data:`FAILURE_CLASSES`, then ``density`` (median ``end_density`` over the failed
    episodes) and ``left_m`` (median ``end_goal_distance`` over the timeouts), NaN where there are none or the
    episodes predate those columns."""
    outcome = episodes["outcome"].astype(str)
    crashed = outcome == "collision"
    by_agent = episodes["collided_by_agent"].astype(bool) if "collided_by_agent" in episodes else crashed
    classes = {"success": outcome == "success", "goal after collision": outcome == "goal_after_collision",
               "collision, agent's": crashed & by_agent, "collision, pedestrian's": crashed & ~by_agent,
               "timeout": outcome == "timeout"}
    n = max(len(episodes), 1)
    out = {k: float(v.sum()) / n for k, v in classes.items()}
    failed = ~classes["success"]
    out["density"] = (float(episodes.loc[failed, "end_density"].median())
                      if "end_density" in episodes and failed.any() else math.nan)
    out["left_m"] = (float(episodes.loc[classes["timeout"], "end_goal_distance"].median())
                     if "end_goal_distance" in episodes and classes["timeout"].any() else math.nan)
    return out


def mean_cell(cells: list[Cell], key: str = "", confidence: float = 0.95) -> Cell:
    """The mean over folds: the mean of the fold means and, with 2 or more seeds that every fold has, per seed the
    mean of that seed's fold means, with the seed intervals of ``key`` over those."""
    mean = float(np.mean([c.mean for c in cells])) if cells else math.nan
    seeds = set.intersection(*(set(c.per_seed) for c in cells)) if cells else set()
    per_seed = {s: float(np.mean([c.per_seed[s] for c in cells])) for s in sorted(seeds)}
    if sum(math.isfinite(v) for v in per_seed.values()) > 1:
        seeded = Cell.of_seeds(per_seed, key, confidence)
        return Cell(mean, seeded.lo, seeded.hi, per_seed, seeded.pred_lo, seeded.pred_hi)
    return Cell(mean)


def compare(reference: pd.DataFrame, other: pd.DataFrame, method: str, reference_name: str = "") -> list[Comparison]:
    """The reference's pooled episodes against ``method``'s, one comparison per metric both have, each seed's pairs
    tested apart (:func:`~socialnav.eval.paired.seed_unit_test`)."""
    out = []
    for key in RATES + CONTINUOUS:
        if key not in reference.columns or key not in other.columns:
            continue
        t = seed_unit_test(pair_by_seed(reference, other, key), rate=key in RATES)
        detail = f"{t.a_only} / {t.b_only}" if key in RATES else ""
        out.append(Comparison(method, key, t.test, t.n, t.mean_diff, detail, t.p, reference=reference_name,
                              median=t.median_diff, seeds=t.seeds))
    return out


def build(episodes: dict[tuple[str, str], pd.DataFrame], folds: list[str], methods: list[str], reference: str,
          n_resamples: int, confidence: float, paired: bool = True) -> Benchmark:
    """The benchmark of ``episodes[(fold, method)]`` (every fold × method must be there; KeyError otherwise);
    ``paired=False`` leaves out the paired tests (another crowd's benchmark shows its tables only)."""
    cells: dict[str, dict[str, dict[str, Cell]]] = {m.key: {} for m in TABLE_METRICS}
    seeds: set[int] = set()
    for method in methods:
        per_fold = {f: fold_cells(episodes[(f, method)], is_learned(method), n_resamples, confidence) for f in folds}
        if is_learned(method):
            seeds |= {int(s) for f in folds for s in episodes[(f, method)]["seed"].unique()}
        for metric in TABLE_METRICS:
            if all(metric.key in per_fold[f] for f in folds):
                row = {f: per_fold[f][metric.key] for f in folds}
                row["mean"] = mean_cell([row[f] for f in folds], metric.key, confidence)
                cells[metric.key][method] = row
    comparisons: list[Comparison] = []
    references = [r for r in dict.fromkeys((reference, *SECOND_REFERENCES)) if r in methods] if paired else []
    if references:
        pooled = {m: pd.concat([episodes[(f, m)] for f in folds], ignore_index=True) for m in methods}
        done: set[frozenset] = set()
        for ref in references:
            for method in methods:
                if method != ref and frozenset((ref, method)) not in done:
                    done.add(frozenset((ref, method)))
                    comparisons += compare(pooled[ref], pooled[method], method, ref)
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
    failures = {m: {f: failure_breakdown(episodes[(f, m)]) for f in folds} for m in methods
                if all("outcome" in episodes[(f, m)] for f in folds)}
    return Benchmark(folds=list(folds), methods=list(methods), reference=reference, seeds=sorted(seeds),
                     confidence=confidence, cells=cells, comparisons=comparisons, floor=floor, n_episodes=n_episodes,
                     failures=failures)


def _p(p: float) -> str:
    if not math.isfinite(p):
        return "—"
    return "< 0.001" if p < 0.001 else f"{p:.3f}"


def metric_table(b: Benchmark, metric: Metric) -> str:
    header = ["method"] + b.folds + ["mean"]
    rows = []
    for method, row in b.cells[metric.key].items():
        mean = row["mean"]
        text = mean.text(metric.digits)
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
    header = ["reference", "method", "metric", "test", "seeds", "pairs", "mean (reference − method)", "median",
              "discordant (ref only / method only)", "p (every seed)", "p (Holm)"]
    rows = [[f"`{c.reference or b.reference}`", f"`{c.method}`", c.metric, c.test, str(c.seeds), str(c.n),
             fmt(c.effect, 3, signed=True), fmt(c.median, 3, signed=True), c.detail or "—", _p(c.p), _p(c.p_holm)]
            for c in b.comparisons]
    return markdown_table(header, rows)


def failure_table(b: Benchmark, fold: str) -> str:
    """One fold's :func:`failure_breakdown` per method."""
    header = ["method", *FAILURE_CLASSES, "pedestrians within r2 at a failure (median)",
              "left to the goal at a timeout (median, m)"]
    rows = [[f"`{m}`", *(fmt(by_fold[fold][k]) for k in FAILURE_CLASSES), fmt(by_fold[fold]["density"], 1),
             fmt(by_fold[fold]["left_m"], 2)] for m, by_fold in b.failures.items()]
    return markdown_table(header, rows)


def failure_section(b: Benchmark, level: str = "##") -> list[str]:
    """The "how each method fails" tables of ``b``, one per fold."""
    if not b.failures:
        return []
    out = ["", f"{level} How each method fails ({b.crowd} crowd)", "",
           "Every episode in one class, the shares summing to 1 (every seed's episodes pooled): success; the goal "
           "reached after a contact; a contact and no goal, the agent's when it caused any contact of the episode, "
           "else the pedestrians'; a timeout without contact. Where: the pedestrians within r2 of the agent at a "
           "failed episode's decisive state (its first contact, else its last state), and what a timeout still had "
           "to walk."]
    for fold in b.folds:
        out += ["", f"{level}# {fold}", "", failure_table(b, fold)]
    return out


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
        f"and the protocol. Learned methods, seeds {', '.join(map(str, b.seeds))}, with the seed as the unit: the "
        f"mean of the seeds' means, its {conf} confidence interval (t over the seeds) as `[lo, hi]` and the {conf} "
        f"prediction interval as `⟨lo, hi⟩`, where the mean of {len(b.seeds)} new seeds (or of these seeds on "
        "another processor) should fall; both clipped to a metric's range. The mean column is the mean of the fold "
        "means, its intervals over each seed's own mean of fold means (in parentheses); baselines are "
        "deterministic.",
    ]
    for metric in TABLE_METRICS:
        if b.cells[metric.key]:
            parts += ["", f"## {metric.header}", "", metric_table(b, metric)]
    if any(is_learned(m) for m in b.cells["success"]):
        parts += ["", "## Success per seed", "", seed_table(b)]
    if b.comparisons:
        refs = sorted({c.reference or b.reference for c in b.comparisons}, key=lambda r: r != b.reference)
        parts += ["", f"## {' and '.join(f'`{r}`' for r in refs)} against every other method, episode by episode", "",
                  "The five folds' episodes pooled, each pair the same pedestrian and seed (a deterministic "
                  "baseline's one episode is paired with every seed of a learned method). The seed is the unit: "
                  "each seed's pairs are tested on their own (rates: exact McNemar test on the discordant pairs; "
                  "continuous metrics: Wilcoxon signed-rank test) and p (every seed) is the largest of the seeds' "
                  "p-values, small only when the difference shows in every seed (an intersection–union test). "
                  "mean and median: of the paired differences, over every pair. p (Holm): Holm–Bonferroni over "
                  "every row of this table.", "", comparison_table(b)]
    parts += failure_section(b)
    for crowd, other in b.crowds.items():
        parts += ["", f"## Against the {crowd} crowd", "",
                  f"The same policies and folds evaluated again with pedestrians that step round the agent (the "
                  f"{crowd} crowd; the tables above: the {b.crowd} one; training always replays). Outcomes only."]
        for metric in TABLE_METRICS:
            if metric.key in CROWD_METRICS and other.cells[metric.key]:
                parts += ["", f"### {metric.header}, {crowd} crowd", "", metric_table(other, metric)]
        parts += failure_section(other, "###")
    if len(b.floor):
        parts += ["", "## Collision floor", "",
                  "The ground truth replays each pedestrian as recorded: the fraction of its episodes that touch "
                  "another disc (radii env.agent_radius + env.ped_radius) is the collision rate the data itself "
                  "imposes on a scene.", "", floor_table(b)]
    return "\n".join(parts) + "\n"


def summary(b: Benchmark, *, params_hash: str) -> str:
    """README's block: the mean over folds per method of success, collided and orientation change, then success
    and collided against each other crowd (both protocols side by side), and the orders that hold."""
    labels = {"success": "success", "collided": "collided", "orientation_change_deg": "deg/step"}
    columns = [(b, k, f"mean {labels[k]}") for k in SUMMARY_METRICS]
    columns += [(other, k, f"{crowd}: {labels[k]}") for crowd, other in b.crowds.items()
                for k in ("success", "collided")]
    header = ["method"] + [label for _, _, label in columns]
    digits = {m.key: m.digits for m in TABLE_METRICS}
    rows = []
    for method in b.methods:
        row = [f"`{method}`"]
        for source, key, _ in columns:
            cell = source.cells[key].get(method, {}).get("mean")
            if cell is None:
                row.append("—")
                continue
            text = cell.text(digits[key])
            if key == "success" and cell.per_seed and source is b:
                text += " (" + " / ".join(fmt(v) for _, v in sorted(cell.per_seed.items())) + ")"
            row.append(text)
        rows.append(row)
    ordered = mean_orders(b)
    for crowd, other in b.crowds.items():
        ordered += [f"{line[:2]}{crowd} crowd: {line[2:]}" for line in mean_orders(other)]
    note = (f"Generated by `socialnav benchmark-report` (params {params_hash}): the mean over the folds "
            f"{', '.join(b.folds)}; learned methods with the {round(100 * b.confidence)}% confidence interval of "
            "that mean over their seeds `[lo, hi]`, the prediction interval of a rerun's mean with as many new seeds "
            "`⟨lo, hi⟩`, and each seed's success in parentheses"
            + (f"; against the {b.crowd} crowd, then the " + ", ".join(b.crowds) + " one (pedestrians that step "
               "round the agent; training always replays)" if b.crowds else "")
            + "; per fold and the paired tests: reports/benchmark.md.")
    text = markdown_table(header, rows) + "\n\n" + note + "\n"
    if ordered:
        text += (f"\nWhich orders of mean success hold (stated where they hold in at least {SEPARATED:.0%} of "
                 "resamples of the seeds, the share in parentheses, and the prediction intervals do not overlap):"
                 "\n\n" + "\n".join(ordered) + "\n")
    return text


def mean_orders(b: Benchmark, key: str = "success") -> list[str]:
    """The learned methods' mean over folds ordered against the references
    (:func:`~socialnav.report.summary.order_lines`), by resampling each seed's mean of fold means."""
    row = b.cells.get(key, {})

    def values(method: str) -> list[float]:
        cell = row.get(method, {}).get("mean")
        if cell is None:
            return []
        return [v for v in cell.per_seed.values() if math.isfinite(v)] or [cell.mean]

    return order_lines(values, b.methods, [m for m in b.methods if is_learned(m)], b.confidence, key)


def outcome_points(b: Benchmark) -> dict[str, dict[str, dict[str, tuple[float, float]]]]:
    """``{crowd: {method: {fold or "mean": (collided, success)}}}`` of ``b`` and its other crowds: what
    :func:`socialnav.report.figures.fold_outcome_figure` draws."""
    out = {}
    for crowd, x in [(b.crowd, b), *b.crowds.items()]:
        success, collided = x.cells.get("success", {}), x.cells.get("collided", {})
        out[crowd] = {m: {f: (collided[m][f].mean, success[m][f].mean) for f in success[m]}
                      for m in success if m in collided}
    return out


def to_json(b: Benchmark) -> dict:
    return {
        "folds": b.folds, "methods": b.methods, "reference": b.reference, "seeds": b.seeds,
        "n_episodes": b.n_episodes,
        "metrics": {metric: {method: {k: c.to_json() for k, c in row.items()} for method, row in by_method.items()}
                    for metric, by_method in b.cells.items() if by_method},
        "paired": [{"reference": c.reference or b.reference, "method": c.method, "metric": c.metric, "test": c.test,
                    "seeds": c.seeds, "n": c.n, "mean_diff": _finite(c.effect), "median_diff": _finite(c.median),
                    "p": _finite(c.p), "p_holm": _finite(c.p_holm)} for c in b.comparisons],
        "floor": [{"fold": r.fold, "scene": r.scene, "episodes": int(r.episodes), "touching": float(r.touching)}
                  for r in b.floor.itertuples()],
        "failures": {m: {f: {k: _finite(v) for k, v in d.items()} for f, d in by_fold.items()}
                     for m, by_fold in b.failures.items()},
        "crowd": b.crowd,
        "crowds": {crowd: to_json(other) for crowd, other in b.crowds.items()},
    }
