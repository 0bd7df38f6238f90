"""Replication, measured: does a rerun's mean fall inside the first run's prediction interval?

The input is the first benchmark's ``benchmark.json`` and the same file of each replica (another draw: new seeds,
or the same seeds on another float path). For every learned method, every fold and the mean over folds, each
crowd the benchmark ran against (the replayed one and those of its ``crowds``) and each of :data:`METRICS`, the
first run's seeds give the prediction interval of the mean of as many new seeds as the replica has
(:func:`socialnav.report.seeds.seed_interval`), and the replica's mean is inside it or not. The
coverage is the share of those rows inside; at 95% prediction intervals a replica should cover about 95% of them,
and the target is at least :data:`TARGET`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from socialnav.errors import InputError
from socialnav.report.seeds import SeedInterval, metric_bounds, seed_interval
from socialnav.report.tables import fmt, markdown_table

METRICS = ("success", "collided")
TARGET = 0.90


@dataclass(frozen=True)
class Row:
    """One learned method on one fold (or ``"mean"``) and metric: the first run's seed intervals for ``n_new`` new
    seeds, and the replica's mean."""

    replica: str
    method: str
    fold: str
    crowd: str
    metric: str
    interval: SeedInterval
    mean: float

    @property
    def first(self) -> float:
        return self.interval.mean

    @property
    def pred_lo(self) -> float:
        return self.interval.pred_lo

    @property
    def pred_hi(self) -> float:
        return self.interval.pred_hi

    @property
    def n_new(self) -> int:
        return self.interval.n_new

    @property
    def inside(self) -> bool:
        return self.interval.contains(self.mean)


def _cells(bench: dict, source: str) -> dict:
    try:
        return bench["metrics"]
    except (KeyError, TypeError):
        raise InputError(f"{source}: no 'metrics' (expected a benchmark.json written by `socialnav "
                         "benchmark-report`)") from None


def _learned(bench: dict) -> list[str]:
    """The methods with several seeds' values on their mean (the learned ones)."""
    success = bench.get("metrics", {}).get("success", {})
    return [m for m, row in success.items() if len((row.get("mean") or {}).get("per_seed") or {}) > 1]


def _crowds(bench: dict) -> dict[str, dict]:
    """``{crowd: its benchmark dict}``: the replayed crowd's (the file itself), then each of its ``crowds``."""
    return {bench.get("crowd", "replay"): bench, **(bench.get("crowds") or {})}


def rows(first: dict, replicas: dict[str, dict], confidence: float) -> list[Row]:
    """Every (replica, learned method, fold or mean, crowd, metric) row; InputError when a replica lacks a method,
    fold or crowd the first run has."""
    folds = [*first.get("folds", []), "mean"]
    out = []
    for name, rep in replicas.items():
        rep_crowds = _crowds(rep)
        rep_seeds = list(rep.get("seeds", []))
        for crowd, bench in _crowds(first).items():
            if crowd not in rep_crowds:
                raise InputError(f"replica {name}: no results against the {crowd} crowd (is it a benchmark of the "
                                 "same crowds?)")
            first_cells = _cells(bench, "the first run")
            rep_cells = _cells(rep_crowds[crowd], f"replica {name}")
            for method in _learned(first):
                for metric in METRICS:
                    for fold in folds:
                        try:
                            cell = first_cells[metric][method][fold]
                            other = rep_cells[metric][method][fold]
                        except KeyError:
                            raise InputError(f"replica {name}: no {metric} of {method} on {fold} against the {crowd} "
                                             "crowd (is it a benchmark of the same methods and folds?)") from None
                        values = [v for v in (cell.get("per_seed") or {}).values() if v is not None]
                        n_new = max(1, len(other.get("per_seed") or {}) or len(rep_seeds))
                        iv = seed_interval(values, confidence, metric_bounds(metric), n_new=n_new)
                        mean = other.get("mean")
                        out.append(Row(name, method, fold, crowd, metric, iv,
                                       math.nan if mean is None else float(mean)))
    return out


def coverage(found: list[Row], replica: str, metric: str | None = None) -> tuple[int, int]:
    """``(inside, rows)`` of ``replica`` (fold rows and the mean alike), optionally of one metric."""
    mine = [r for r in found if r.replica == replica and (metric is None or r.metric == metric)]
    return sum(r.inside for r in mine), len(mine)


def markdown(found: list[Row], first_seeds: list[int], replicas: dict[str, str], confidence: float) -> str:
    """``reports/replication.md``: the coverage per replica, the rows that miss, then every row."""
    conf = f"{round(100 * confidence)}%"
    parts = ["# Replication of the benchmark", "",
             f"Generated by `socialnav replicate`. The first run (seeds {', '.join(map(str, first_seeds))}) gives, "
             f"for every learned method, fold and the mean over folds, and crowd, the {conf} prediction interval of "
             "the mean of "
             "as many new seeds as a replica has (t over the first run's seed means, clipped to [0, 1]); each "
             f"replica is a rerun of the whole benchmark. Target: at least {TARGET:.0%} of the rows inside.", ""]
    header = ["replica", "what changed", "success inside", "collided inside", "all rows", "coverage"]
    body = []
    for name, what in replicas.items():
        k, n = coverage(found, name)
        ks, ns = coverage(found, name, "success")
        kc, nc = coverage(found, name, "collided")
        body.append([name, what, f"{ks} / {ns}", f"{kc} / {nc}", f"{k} / {n}",
                     f"{k / n:.0%}" + (" ✅" if n and k / n >= TARGET else " ❌") if n else "—"])
    parts += [markdown_table(header, body), ""]
    missed = [r for r in found if not r.inside]
    parts += ["## Rows outside the prediction interval", ""]
    if missed:
        parts.append(markdown_table(
            ["replica", "method", "fold", "crowd", "metric", "first run", "prediction interval", "replica"],
            [[r.replica, f"`{r.method}`", r.fold, r.crowd, r.metric, fmt(r.first),
              f"[{fmt(r.pred_lo)}, {fmt(r.pred_hi)}]", fmt(r.mean)] for r in missed]))
    else:
        parts.append("None: every replica's mean fell inside the first run's prediction interval.")
    parts += ["", "## Every row", "",
              markdown_table(["replica", "method", "fold", "crowd", "metric", "first run", "prediction interval",
                              "seeds", "replica", "inside"],
                             [[r.replica, f"`{r.method}`", r.fold, r.crowd, r.metric, fmt(r.first),
                               f"[{fmt(r.pred_lo)}, {fmt(r.pred_hi)}]", str(r.n_new), fmt(r.mean),
                               "yes" if r.inside else "**no**"] for r in found])]
    return "\n".join(parts) + "\n"


def to_json(found: list[Row], replicas: dict[str, str]) -> dict:
    out: dict = {"target": TARGET, "replicas": {}}
    for name, what in replicas.items():
        k, n = coverage(found, name)
        out["replicas"][name] = {"what": what, "inside": k, "rows": n, "coverage": k / n if n else None,
                                 "missed": [{"method": r.method, "fold": r.fold, "crowd": r.crowd, "metric": r.metric,
                                             "mean": r.mean, "pred_lo": r.pred_lo, "pred_hi": r.pred_hi}
                                            for r in found if r.replica == name and not r.inside]}
    return out
