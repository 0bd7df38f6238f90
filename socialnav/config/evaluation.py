"""``baselines`` and ``eval``: the hand-made controllers' constants and the evaluation protocol."""

from __future__ import annotations

from typing import Annotated, Literal, get_args

from pydantic import AfterValidator, Field, field_validator, model_validator

from socialnav.config.base import (
    MAX_BOOTSTRAP,
    MAX_LIST,
    MAX_PEDS,
    MAX_SEGMENT_FRAMES,
    MAX_SEGMENTS,
    BaselineNames,
    DatasetName,
    SceneName,
    Section,
    _short,
    _unique,
)
from socialnav.methods import (
    DEFAULT_BASELINES,
)


class PotentialFieldConfig(Section):
    k_att: float = Field(1.0, gt=0, description="goal attraction gain")
    k_rep: float = Field(0.5, ge=0, description="pedestrian repulsion gain")
    influence: float = Field(1.35, gt=0, description="repulsion range, m")
    slow_distance: float = Field(0.8, gt=0, description="below this distance to a pedestrian the agent slows, m")
    preferred_speed: float = Field(1.2, gt=0, description="walking speed wanted by the potential field, m/s")


class SocialForceConfig(Section):
    tau: float = Field(0.5, gt=0, description="relaxation time, s")
    a: float = Field(2.1, ge=0, description="repulsion strength, m/s^2")
    b: float = Field(0.3, gt=0, description="repulsion range, m")
    lambda_: float = Field(0.35, ge=0, le=1, alias="lambda", description="anisotropy")
    preferred_speed: float = Field(1.2, gt=0, description="desired walking speed, m/s")


class OrcaConfig(Section):
    neighbor_dist: float = Field(3.0, gt=0, le=1000.0, description="m (<= 1000)")
    max_neighbors: int = Field(10, ge=1, le=1000, description="count, 1 .. 1000")
    time_horizon: float = Field(2.0, gt=0, le=1000.0, description="s (<= 1000)")
    preferred_speed: float = Field(1.2, gt=0, description="m/s")


class BaselinesConfig(Section):
    potential_field: PotentialFieldConfig = Field(default_factory=PotentialFieldConfig)
    social_force: SocialForceConfig = Field(default_factory=SocialForceConfig)
    orca: OrcaConfig = Field(default_factory=OrcaConfig)


Crowd = Literal["replay", "reactive"]   # eval.crowd's choices (docs/method.md §6 "Reactive crowd")
DEFAULT_COMPARE_CROWDS: tuple[Crowd, ...] = ("reactive",)
CROWDS: tuple[str, ...] = get_args(Crowd)


class EvalConfig(Section):
    """Evaluation (docs/method.md §6)."""

    def scenes_of(self, dataset: str) -> list[str]:
        """The scenes pooled in ``dataset``; InputError naming the datasets of eval.datasets otherwise."""
        if dataset not in self.datasets:
            from socialnav.errors import InputError, shown

            raise InputError(f"unknown dataset {shown(dataset, 80)}; eval.datasets has {shown(sorted(self.datasets))}")
        return list(self.datasets[dataset])

    datasets: dict[DatasetName, Annotated[list[SceneName], Field(max_length=MAX_LIST)]] = Field(
        default_factory=lambda: {
            "students001": ["students001"],
            "zara": ["crowds_zara01", "crowds_zara02", "crowds_zara03"],
            "students003": ["students003"],
        },
        max_length=MAX_LIST,
        description="evaluation dataset -> scenes pooled in it; names: NAME_PATTERN (a dataset is a dvc.yaml "
        "stage and a folder)",
    )
    baselines: BaselineNames = Field(default_factory=lambda: list(DEFAULT_BASELINES), max_length=MAX_LIST,
                                 description="baseline controllers to evaluate (learned methods: train.methods)")
    drift_segments: Annotated[list[Annotated[int, Field(ge=1, le=MAX_SEGMENT_FRAMES)]],
                              AfterValidator(_unique("drift segment"))] = Field(
        default_factory=lambda: [10, 25, 50, 100, 200], min_length=1, max_length=MAX_SEGMENTS,
        description="drift segment lengths S_T, frames: 1 .. 32 distinct lengths, each 1 .. 10000 (one drift "
        "rollout of every episode each)")
    intimate: float = Field(0.45, gt=0, le=100.0, description="intimate-space radius, m (<= 100)")
    personal: float = Field(1.2, gt=0, le=100.0, description="personal-space radius, m (<= 100)")
    bootstrap: int = Field(1000, ge=10, le=MAX_BOOTSTRAP, description="bootstrap resamples over episodes, "
                           "10 .. 100000 (time grows with resamples x episodes)")
    confidence: float = Field(0.95, gt=0, lt=1)
    max_peds: int | None = Field(None, ge=1, le=MAX_PEDS, description="evaluate only the first N pedestrians per "
                                 "scene, 1 .. 1e6")
    # The crowd of the evaluation episodes (docs/method.md §6 "Reactive crowd"; socialnav.env.crowd). Training replays.
    crowd: Crowd = Field("replay", description="replay: the pedestrians follow the data "
                                                 "(the paper's protocol); reactive: they step round the agent")
    crowd_reaction_distance: float = Field(2.0, gt=0, le=100.0, description="reactive: a pedestrian farther than "
                                           "this from the agent follows its recording, m (<= 100)")
    crowd_rejoin_time: float = Field(1.0, gt=0, le=100.0, description="reactive: time constant of a pedestrian's "
                                     "return to its recorded path, s (<= 100)")
    compare_crowds: Annotated[list[Crowd], AfterValidator(_unique("crowd"))] = Field(
        default_factory=lambda: list(DEFAULT_COMPARE_CROWDS), max_length=2,
        description="crowds every method is evaluated against besides eval.crowd (stages compare_learned, "
        "compare_baseline: outcomes only, no drift, ADE/FDE or recordings); the report sets the protocols side by "
        "side. [] : none")

    @model_validator(mode="after")
    def _other_crowds(self) -> EvalConfig:
        if self.crowd in self.compare_crowds:
            raise ValueError(f"compare_crowds: {self.crowd!r} is eval.crowd itself (the main evaluation); list only "
                             "the other crowds, or []")
        return self

    @field_validator("datasets")
    @classmethod
    def _scenes(cls, v: dict[str, list[str]]) -> dict[str, list[str]]:
        for name, scenes in v.items():
            if not scenes or len(set(scenes)) != len(scenes):
                raise ValueError(f"dataset {name!r}: expected distinct scenes, got {_short(scenes)}")
        return v
