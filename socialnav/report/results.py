"""Read the artifacts the report is built from: evaluation metrics, training histories, recordings, scenes.

The layout and the readers are :mod:`socialnav.artifacts`' (``metrics.json`` of every
method and dataset, ``history.tsv`` of every seed of train.seeds and ``selected.json`` of
every learned method, the recordings indexes, ``<scene>.json``). Everything missing is
tolerated (the report says "not run"), except a malformed file, which raises
:class:`~socialnav.errors.InputError` naming it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from socialnav.artifacts import (
    EvalMetrics,
    MethodModels,
    ScenesFolder,
    Selection,
    crowd_folder,
    eval_folder,
    recordings_folder,
)
from socialnav.errors import InputError
from socialnav.methods import is_learned
from socialnav.report.seeds import metric_bounds, seed_interval

SEED_INTERVAL = "seeds"
BOOTSTRAP_INTERVAL = "bootstrap"


def _number(x: object) -> float:
    """A JSON number (or null) as a float; null and non-numbers become NaN."""
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return math.nan
    return float(x)


@dataclass(frozen=True)
class Stat:
    """One metric of one method on one dataset: mean and a confidence interval ``[lo, hi]``.

    ``interval`` says where the interval comes from: ``"seeds"`` (a learned method's t interval over its seeds'
    means, :func:`~socialnav.report.seeds.seed_interval`; then ``pred_lo``, ``pred_hi`` are the prediction interval
    of the mean of as many new seeds) or ``"bootstrap"`` (bootstrap across episodes: a deterministic run, no
    prediction interval); NaN bounds when the input had none.
    """

    mean: float
    lo: float
    hi: float
    interval: str
    pred_lo: float = math.nan
    pred_hi: float = math.nan


@dataclass(frozen=True)
class EvalResult:
    """The contents of one ``metrics.json``."""

    method: str
    dataset: str
    n_episodes: int
    seeds: tuple[int, ...]
    metrics: dict[str, dict]
    path: Path
    confidence: float = 0.95     # eval.confidence: the level of the seed intervals

    @property
    def learned(self) -> bool:
        return is_learned(self.method)

    def uses_seed_interval(self, name: str) -> bool:
        """Learned methods with 2 or more seeds that measured the metric show intervals over the seeds
        (docs/method.md §6)."""
        return self.learned and sum(math.isfinite(v) for v in self.per_seed(name).values()) > 1

    def stat(self, name: str) -> Stat | None:
        """The metric ``name`` with the interval the report shows for it, or None if not measured.

        A learned method with several seeds: the mean of its seeds' means, with the seed-level confidence and
        prediction intervals at :attr:`confidence`; otherwise the pooled mean and the episode bootstrap of
        ``metrics.json``.
        """
        m = self.metrics.get(name)
        if m is None or not math.isfinite(_number(m.get("mean"))):
            return None
        if self.uses_seed_interval(name):
            iv = seed_interval(self.per_seed(name).values(), self.confidence, metric_bounds(name))
            return Stat(iv.mean, iv.lo, iv.hi, SEED_INTERVAL, iv.pred_lo, iv.pred_hi)
        return Stat(_number(m["mean"]), _number(m.get("boot_lo")), _number(m.get("boot_hi")), BOOTSTRAP_INTERVAL)

    def mean(self, name: str) -> float | None:
        s = self.stat(name)
        return None if s is None else s.mean

    def per_seed(self, name: str) -> dict[int, float]:
        """``{seed: mean}`` of the metric (empty when metrics.json has none, e.g. from an older run)."""
        values = (self.metrics.get(name) or {}).get("per_seed") or {}
        return {int(k): _number(v) for k, v in values.items() if str(k).lstrip("-").isdigit()}


def eval_result(metrics: EvalMetrics, path: Path, confidence: float = 0.95) -> EvalResult:
    return EvalResult(method=metrics.method, dataset=metrics.dataset, n_episodes=metrics.n_episodes,
                      seeds=metrics.seeds, metrics=metrics.metrics, path=path, confidence=confidence)


def _require_eval_dir(eval_dir: Path) -> None:
    if not Path(eval_dir).is_dir():
        raise InputError(f"{eval_dir}: evaluation folder not found; run the evaluate stages first "
                         "(`dvc repro evaluate_learned evaluate_baseline`)")


def discover_methods(eval_dir: Path, known: list[str]) -> list[str]:
    """``known`` in order, then any other method folder found under ``eval_dir`` (sorted)."""
    _require_eval_dir(eval_dir)
    found = sorted(p.name for p in Path(eval_dir).iterdir() if p.is_dir() and not p.name.startswith("."))
    return list(known) + [m for m in found if m not in known]


def load_eval(eval_dir: Path, methods: list[str], datasets: list[str],
              confidence: float = 0.95) -> dict[tuple[str, str], EvalResult]:
    """Every ``(method, dataset)`` that has a metrics.json (seed intervals at ``confidence``); a missing
    ``eval_dir`` is an InputError."""
    _require_eval_dir(eval_dir)
    out = {}
    for method in methods:
        for dataset in datasets:
            folder = eval_folder(eval_dir, method, dataset)
            if folder.metrics_path.is_file():
                out[method, dataset] = eval_result(folder.read_metrics(), folder.metrics_path, confidence)
    return out


def load_crowds(eval_dir: Path, methods: list[str], datasets: list[str], crowds: list[str],
                confidence: float = 0.95) -> dict[tuple[str, str, str], EvalResult]:
    """Every ``(crowd, method, dataset)`` comparison (``eval.compare_crowds``) that has a metrics.json."""
    out = {}
    for crowd in crowds:
        for method in methods:
            for dataset in datasets:
                folder = crowd_folder(eval_dir, method, dataset, crowd)
                if folder.metrics_path.is_file():
                    out[crowd, method, dataset] = eval_result(folder.read_metrics(), folder.metrics_path,
                                                               confidence)
    return out


HISTORY_COLUMNS = ("method", "seed", "iteration", "svf_diff")


@dataclass(frozen=True)
class Training:
    """Training histories (long table, one row per method, seed and iteration) and the selected iterations."""

    history: pd.DataFrame
    selected: dict[str, dict[int, int]] = field(default_factory=dict)   # method -> seed -> iteration
    best_seed: dict[str, int] = field(default_factory=dict)


def load_training(models: Path, methods: list[str], seeds: list[int]) -> Training:
    """``history.tsv`` of every seed of every method and its ``selected.json``; missing files are skipped."""
    frames, selected, best = [], {}, {}
    for method in methods:
        trained = MethodModels(Path(models), method)
        for seed in seeds:
            run = trained.run(seed)
            if run.history_path.is_file():
                h = pd.DataFrame(run.read_history())
                h.insert(0, "seed", seed)
                h.insert(0, "method", method)
                frames.append(h)
        if trained.selection.is_file():
            sel = Selection.read(trained.selection, method)
            selected[method] = {k: c.iteration for k, c in sel.seeds.items()}
            best[method] = sel.best_seed
    history = (pd.concat(frames, ignore_index=True) if frames
               else pd.DataFrame(columns=list(HISTORY_COLUMNS)))
    return Training(history=history, selected=selected, best_seed=best)


def load_recordings(recordings: Path, methods: list[str], datasets: list[str]) -> pd.DataFrame:
    """All ``index.parquet`` rows, with ``method``, ``dataset`` and ``path`` (the recording file); may be empty."""
    frames = []
    for method in methods:
        for dataset in datasets:
            idx = recordings_folder(recordings, method, dataset).read_index()
            if idx is not None:
                frames.append(idx.assign(method=method, dataset=dataset))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=["file", "method", "dataset",
                                                                                   "path"])


def load_scenes(scenes: Path, names: list[str]) -> dict[str, dict]:
    """``<scene>.json`` metadata of every name that has one."""
    folder = ScenesFolder(Path(scenes))
    return {name: meta for name in names if (meta := folder.metadata(name)) is not None}
