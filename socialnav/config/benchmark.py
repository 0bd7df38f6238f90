"""``benchmark``: the five-fold ETH/UCY leave-one-out protocol."""

from __future__ import annotations

from typing import Annotated, cast

from pydantic import AfterValidator, Field, ValidationInfo, field_validator, model_validator

from socialnav.config.base import (
    BUDGET_SECTIONS,
    MAX_ITERATIONS,
    MAX_LIST,
    MAX_PEDS,
    MAX_SEED,
    MAX_SEEDS,
    MAX_UPDATES,
    BaselineNames,
    LearnedNames,
    SceneName,
    Section,
    _name,
    _short,
    _unique,
    check_name,
)
from socialnav.methods import BENCHMARK_LEARNED, DEFAULT_BASELINES, SECTION_MODELS, TRAINER_SECTIONS, resolve

# The five-scene ETH/UCY leave-one-out split of the trajectory literature (Alahi et al. 2016, Gupta et al.'s
# Social GAN 2018; docs/benchmark.md): each fold tests on one scene group and trains on the other four, plus
# uni_examples and crowds_zara03, which Social GAN's split uses for training only.
BENCHMARK_TEST = {
    "eth": ["seq_eth"],
    "hotel": ["seq_hotel"],
    "univ": ["students001", "students003"],
    "zara1": ["crowds_zara01"],
    "zara2": ["crowds_zara02"],
}
BENCHMARK_TRAIN_ONLY = ["uni_examples", "crowds_zara03"]
# A fold name is a scene name without '-': dvc.yaml's stage addresses join a fold and a method with it.
FOLD_PATTERN = r"[A-Za-z0-9][A-Za-z0-9_.]{0,63}"
FOLD_RULE = ("1-64 letters, digits, '_', '.', starting with a letter or digit, no '-' (it joins a fold and a method in "
             "a DVC stage's address) and no '..'")
FoldName = Annotated[str, AfterValidator(lambda v: check_name(v, "fold", FOLD_PATTERN, FOLD_RULE))]

# The trainer sections with a policy-solver budget per iteration (their model has rl_updates_per_iter): what
# benchmark.updates_per_iter may set for the folds' runs.
UPDATE_SECTIONS: tuple[str, ...] = tuple(
    s for s in TRAINER_SECTIONS
    if "rl_updates_per_iter" in cast(type[Section], resolve(SECTION_MODELS[s])).model_fields)


def literature_folds() -> dict[str, Fold]:
    """The default ``benchmark.folds``: :data:`BENCHMARK_TEST`, each trained on every other fold's test scenes
    plus :data:`BENCHMARK_TRAIN_ONLY`."""
    every = [s for scenes in BENCHMARK_TEST.values() for s in scenes]
    return {name: Fold(test=list(test), train=[s for s in every if s not in test] + BENCHMARK_TRAIN_ONLY)
            for name, test in BENCHMARK_TEST.items()}


class Fold(Section):
    """One benchmark fold: the scenes it tests on (pooled into one evaluation dataset named after the fold) and
    the scenes whose demonstrations its learned methods train on (pooled)."""

    test: Annotated[list[SceneName], AfterValidator(_unique("scene"))] = Field(
        ..., min_length=1, max_length=MAX_LIST, description="scenes evaluated (pooled)")
    train: Annotated[list[SceneName], AfterValidator(_unique("scene"))] = Field(
        ..., min_length=1, max_length=MAX_LIST, description="training scenes (demonstrations pooled)")

    @model_validator(mode="after")
    def _disjoint(self) -> Fold:
        both = [s for s in self.test if s in self.train]
        if both:
            raise ValueError(f"scene(s) {_short(both)} both in test and in train: a fold never trains on what it "
                             "tests")
        return self


class BenchmarkConfig(Section):
    """The leave-one-out benchmark (``make benchmark``; docs/benchmark.md): every fold's learned methods trained on
    its training scenes and evaluated, with every baseline, on its test scenes. A fold's runs are the main
    pipeline's with ``train.scenes`` = the fold's ``train``, ``train.methods`` / ``train.seeds`` /
    ``train.pool_sample`` = this section's, and one evaluation dataset, the fold's ``test`` (:meth:`Params.fold`)."""

    folds: dict[FoldName, Fold] = Field(
        default_factory=literature_folds, min_length=1, max_length=MAX_LIST,
        description="fold name -> {test, train} scenes; names: NAME_PATTERN without '-' (a fold is part of a dvc.yaml "
        "stage address); the default is the literature's five folds")
    methods: LearnedNames = Field(default_factory=lambda: list(BENCHMARK_LEARNED), max_length=MAX_LIST,
                               description="learned methods trained and evaluated per fold")
    baselines: BaselineNames = Field(default_factory=lambda: list(DEFAULT_BASELINES), max_length=MAX_LIST,
                                 description="baselines evaluated per fold")
    seeds: Annotated[list[Annotated[int, Field(ge=0, le=MAX_SEED)]], AfterValidator(_unique("seed"))] = Field(
        default_factory=lambda: [0, 1, 2, 3, 4], min_length=1, max_length=MAX_SEEDS,
        description="seeds per fold and learned method, 1 .. 64 distinct (5 by default: with 3, a t interval over "
        "the seeds is wide and a resampled one too narrow)")
    pool_sample: int | None = Field(430, ge=1, le=MAX_PEDS, description="train.pool_sample of the folds' runs: "
                                    "an iteration costs what one of N pedestrians does, whatever the pool (430: "
                                    "students003's pedestrians, the main run's); null: every pedestrian")
    budget: dict[str, Annotated[int, Field(ge=1, le=MAX_ITERATIONS)]] = Field(
        default_factory=dict, max_length=len(BUDGET_SECTIONS),
        description="trainer section -> its budget in the folds' runs (irl: irl.iterations, for irl_* and rl_risk; "
        "gail / airl: their iterations; bc: bc.epochs), 1 .. 10000; a section not named keeps the main run's (the "
        "default: every one). A smaller budget is a quick run of the whole benchmark, not its numbers: "
        "docs/benchmark.md#cost measures what it costs")
    updates_per_iter: dict[str, Annotated[int, Field(ge=1, le=MAX_UPDATES)]] = Field(
        default_factory=dict, max_length=len(UPDATE_SECTIONS),
        description="trainer section -> its rl_updates_per_iter in the folds' runs (irl: for irl_* and rl_risk; "
        "gail; airl), 1 .. 100000; a section not named keeps the main run's (the default: every one). With "
        "benchmark.budget it shapes a shorter run (profiles/benchmark_hour.yaml: fewer iterations of more policy "
        "updates each, docs/benchmark.md#the-benchmark-in-an-hour)")
    reference: Annotated[str, _name("method")] = Field(
        "irl_risk", description="the method every other is compared with, episode by episode (McNemar, Wilcoxon, "
        "Holm); one of benchmark.methods")

    @field_validator("budget", "updates_per_iter")
    @classmethod
    def _trainer_sections(cls, value: dict[str, int], info: ValidationInfo) -> dict[str, int]:
        keys = BUDGET_SECTIONS if info.field_name == "budget" else dict.fromkeys(UPDATE_SECTIONS, "rl_updates_per_iter")
        unknown = [k for k in value if k not in keys]
        if unknown:
            raise ValueError(f"unknown trainer section(s) {_short(unknown)}; expected some of {_short(list(keys))} "
                             f"(each one's {info.field_name}: {', '.join(f'{k}.{v}' for k, v in keys.items())})")
        return value

    @model_validator(mode="after")
    def _one_fold_per_scene(self) -> BenchmarkConfig:
        """The paired tests and the five-fold means read each scene's episodes once: no scene is tested twice."""
        seen: dict[str, str] = {}
        for name, fold in self.folds.items():
            for scene in fold.test:
                if scene in seen:
                    raise ValueError(f"folds: scene {scene!r} is tested by both fold {seen[scene]!r} and fold "
                                     f"{name!r}; each scene is tested by one fold at most")
                seen[scene] = name
        return self

    @model_validator(mode="after")
    def _reference(self) -> BenchmarkConfig:
        if self.methods and self.reference not in self.methods:
            raise ValueError(f"reference: {self.reference!r} is not in benchmark.methods {_short(self.methods)}")
        return self
