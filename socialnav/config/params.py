"""``runner``, ``record``, ``report`` and :class:`Params`, the whole params.yaml."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import AfterValidator, Field, model_validator

from socialnav.config.base import (
    BUDGET_SECTIONS,
    MAX_LIST,
    MAX_PEDS,
    MAX_SEED,
    MAX_SEEDS,
    Section,
    _methods,
    _name,
    _short,
    _unique,
    feature_set_of,
)
from socialnav.config.benchmark import BenchmarkConfig
from socialnav.config.data import DataConfig
from socialnav.config.evaluation import BaselinesConfig, EvalConfig
from socialnav.config.trainers import TrainConfig
from socialnav.config.world import EnvConfig, FeaturesConfig
from socialnav.il.params import AirlConfig, BcConfig, GailConfig
from socialnav.irl.params import IrlConfig
from socialnav.rl.params import RlConfig


class RunnerConfig(Section):
    """How ``socialnav repro`` runs the stale stages of dvc.yaml (``make repro``); no stage reads it."""

    executor: Literal["local", "ray"] = Field("local", description="local: worker processes on this machine; "
                                              "ray: one task per stage on an existing Ray cluster")
    workers: int | None = Field(None, ge=1, le=1024, description="local worker processes (null: every core)")
    ray_address: str | None = Field(None, max_length=4096, description="Ray cluster address for executor ray "
                                    "(null: $RAY_ADDRESS)")


class RecordConfig(Section):
    """Which evaluated episodes get a Rerun recording."""

    episodes: Literal["all", "sample", "none"] = Field(
        "all", description="all: every evaluated episode (every method, dataset and seed; the crowd is in one "
        "scene layer per scene, so each file holds only its episode); sample: the first per_dataset episodes "
        "of the dataset plus up to per_dataset collided episodes from anywhere in it (best seed); none")
    per_dataset: int = Field(20, ge=0, le=MAX_PEDS, description="episodes recorded per method and dataset with "
                             "'sample', 0 .. 1e6")
    methods: Annotated[list[Annotated[str, _name("method")]], _methods("method", learned=None)] | None = Field(
        None, max_length=MAX_LIST, description="record only these methods (null: all evaluated)")
    seeds: Annotated[list[Annotated[int, Field(ge=0, le=MAX_SEED)]], AfterValidator(_unique("seed"))] | None = Field(
        None, max_length=MAX_SEEDS, description="with all: record the episodes of only these seeds of the learned "
        "methods (null: every seed; baselines have seed 0 and are always recorded). For many seeds: every "
        "pedestrian's episode is still recorded for these, the others' are in episodes.parquet")


class ReportConfig(Section):
    confidence: float = Field(0.95, gt=0, lt=1)
    recordings_per_kind: int = Field(3, ge=0, le=1000, description="recordings linked per kind (collisions, drift, "
                                     "successes), 0 .. 1000")


class Params(Section):
    """The whole params.yaml."""

    data: DataConfig = Field(default_factory=DataConfig)
    env: EnvConfig = Field(default_factory=EnvConfig)
    features: FeaturesConfig = Field(default_factory=FeaturesConfig)
    irl: IrlConfig = Field(default_factory=IrlConfig)
    rl: RlConfig = Field(default_factory=RlConfig)
    bc: BcConfig = Field(default_factory=BcConfig)
    gail: GailConfig = Field(default_factory=GailConfig)
    airl: AirlConfig = Field(default_factory=AirlConfig)
    train: TrainConfig = Field(default_factory=TrainConfig)
    baselines: BaselinesConfig = Field(default_factory=BaselinesConfig)
    eval: EvalConfig = Field(default_factory=EvalConfig)
    record: RecordConfig = Field(default_factory=RecordConfig)
    report: ReportConfig = Field(default_factory=ReportConfig)
    benchmark: BenchmarkConfig = Field(default_factory=BenchmarkConfig)
    runner: RunnerConfig = Field(default_factory=RunnerConfig)

    @model_validator(mode="after")
    def _registered(self) -> Params:
        """Every scene named outside ``data.scenes`` is registered there; training scenes have features."""
        known = list(self.data.scenes)
        uses = [("features.scenes", self.features.scenes), ("train.scenes", self.train.scenes)]
        uses += [(f"eval.datasets.{name}", scenes) for name, scenes in self.eval.datasets.items()]
        for key, names in uses:
            unknown = [n for n in names if n not in self.data.scenes]
            if unknown:
                raise ValueError(f"{key}: scene(s) {_short(unknown)} not registered in data.scenes (registered: "
                                 f"{_short(known)})")
        self._check_training(("train.scenes", self.train.scenes), ("train.methods", self.train.methods))
        return self

    def _check_training(self, scenes: tuple[str, list[str]], methods: tuple[str, list[str]]) -> None:
        """The ``(key, scenes)`` have expert features (features.scenes) and the ``(key, methods)`` their feature
        sets; ValueError naming the key otherwise."""
        key, names = scenes
        missing = [n for n in names if n not in self.features.scenes]
        if missing:
            raise ValueError(f"{key}: {missing} must also be in features.scenes (their expert features are the "
                             "demonstrations)")
        key, learned = methods
        without = {m: feature_set_of(m) for m in learned if feature_set_of(m) not in self.features.sets}
        if without:
            raise ValueError(f"{key}: {sorted(without)} read feature set(s) {sorted(set(without.values()))} "
                             f"that features.sets ({self.features.sets}) does not compute")

    def check_fold(self, name: str) -> None:
        """Benchmark fold ``name`` can run: its scenes registered, its training scenes with expert features, the
        benchmark's methods with their feature sets. Checked where a fold's stage starts (:meth:`fold`), not when
        the file loads, so a params file that trims the registry for the main run needs no benchmark of its own;
        InputError naming the key."""
        from socialnav.errors import InputError

        fold = self.benchmark.folds[name]
        for part in ("test", "train"):
            unknown = [n for n in getattr(fold, part) if n not in self.data.scenes]
            if unknown:
                raise InputError(f"benchmark.folds.{name}.{part}: scene(s) {_short(unknown)} not registered in "
                                 f"data.scenes (registered: {_short(list(self.data.scenes))})")
        try:
            self._check_training((f"benchmark.folds.{name}.train", fold.train),
                                 ("benchmark.methods", self.benchmark.methods))
        except ValueError as e:
            raise InputError(str(e)) from None

    def check_benchmark(self) -> None:
        """Every benchmark fold can run (:meth:`check_fold`): what `socialnav validate` checks, since dvc.yaml holds
        the benchmark's stages beside the main run's. InputError naming the first fold's key that cannot."""
        for name in self.benchmark.folds:
            self.check_fold(name)

    def fold(self, name: str) -> Params:
        """The params of benchmark fold ``name``: these, with ``train.scenes`` = the fold's training scenes,
        ``train.methods``, ``train.seeds`` and ``train.pool_sample`` = ``benchmark``'s, each trainer section's budget
        key (its iterations or epochs) = ``benchmark.budget``'s where it names the section, each one's
        ``rl_updates_per_iter`` = ``benchmark.updates_per_iter``'s where it names the section, and one evaluation
        dataset, ``name``, pooling the fold's test scenes, evaluated against ``benchmark.baselines`` without drift (its
        cost; so without ADE/FDE either). Every stage of a fold runs the main pipeline's code on these. InputError
        naming the folds for an unknown one, and :meth:`check_fold`'s for a fold that cannot run."""
        if name not in self.benchmark.folds:
            from socialnav.errors import InputError, shown

            raise InputError(f"unknown benchmark fold {shown(name, 80)}; benchmark.folds has "
                             f"{shown(sorted(self.benchmark.folds))}")
        self.check_fold(name)
        fold, bench = self.benchmark.folds[name], self.benchmark
        train = self.train.model_copy(update={"scenes": list(fold.train), "methods": list(bench.methods),
                                              "seeds": list(bench.seeds), "pool_sample": bench.pool_sample})
        changes: dict[str, dict[str, int]] = {}
        for section, value in bench.budget.items():
            changes.setdefault(section, {})[BUDGET_SECTIONS[section]] = value
        for section, value in bench.updates_per_iter.items():
            changes.setdefault(section, {})["rl_updates_per_iter"] = value
        budgets = {section: getattr(self, section).model_copy(update=update) for section, update in changes.items()}
        # No drift segments: a fold's evaluation skips drift and, with it, ADE/FDE (outcomes and per-episode metrics).
        evaluation = self.eval.model_copy(update={"datasets": {name: list(fold.test)},
                                                  "baselines": list(bench.baselines), "drift_segments": []})
        return self.model_copy(update={"train": train, "eval": evaluation, **budgets})
