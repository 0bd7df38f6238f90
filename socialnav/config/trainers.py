"""The trainers' sections (``irl``, ``rl``, ``bc``, ``gail``, ``airl``) and ``train``, which runs them."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import AfterValidator, Field, model_validator

from socialnav.config.base import (
    MAX_LIST,
    MAX_PEDS,
    MAX_SEED,
    MAX_SEEDS,
    LearnedNames,
    SceneName,
    Section,
    _unique,
)
from socialnav.methods import (
    DEFAULT_LEARNED,
)


class TrainConfig(Section):
    """The train stage: which methods and seeds, where, on what hardware."""

    @model_validator(mode="before")
    @classmethod
    def _moved(cls, data: object) -> object:
        moved = sorted(k for k in ("executor", "workers", "ray_address") if isinstance(data, dict) and k in data)
        if moved:
            raise ValueError(f"train.{moved[0]} is now runner.{moved[0]} (socialnav repro runs every stale stage, "
                             "not only training)")
        return data

    scenes: Annotated[list[SceneName], AfterValidator(_unique("scene"))] = Field(
        default_factory=lambda: ["students003"], min_length=1, max_length=MAX_LIST,
        description="training scenes, their demonstrations pooled (the paper: students003 alone)")
    methods: LearnedNames = Field(default_factory=lambda: list(DEFAULT_LEARNED),
                               min_length=1, max_length=MAX_LIST, description="learned methods to train")
    seeds: Annotated[list[Annotated[int, Field(ge=0, le=MAX_SEED)]], AfterValidator(_unique("seed"))] = Field(
        default_factory=lambda: [0, 1, 2], min_length=1, max_length=MAX_SEEDS,
        description="seeds to train, 1 .. 64 distinct, each 0 .. 2**32 - 1 (>= 3 for intervals across seeds; "
        "the paper: 21); one training stage per method and seed")
    max_peds: int | None = Field(None, ge=1, le=MAX_PEDS, description="use only the first N training pedestrians "
                                 "(tiny runs), 1 .. 1e6")
    device: Literal["cpu", "cuda"] = "cpu"
    num_threads: int = Field(1, ge=1, le=1024, description="torch threads per process, 1 .. 1024 (part of the run "
                             "fingerprint: another number gives other checkpoint bytes)")
    demonstrations: Literal["all", "no_contact"] = Field(
        "all", description="the demonstrations the learned methods train on: all, or no_contact (without the "
        "pedestrians whose own motion touches another disc, the ground truth's collisions; their episodes leave the "
        "agent's training set too); a method with its own choice keeps it (irl_risk_ttc_nc: no_contact)")
    pool_sample: int | None = Field(
        None, ge=1, le=MAX_PEDS, description="null: every training pedestrian in every iteration (the paper). N: "
        "a training pool's cost fixed at N pedestrians: the policy solver runs N lock-step episode slots cycling "
        "over the pool in an order drawn by the seed, and each iteration's greedy (SVF) rollout and the "
        "demonstrations it is compared with are N pedestrians drawn afresh by the seed; a pool of at most N "
        "pedestrians trains exactly as with null, 1 .. 1e6")
    select_by: Literal["svf_diff", "goal_rate"] = Field(
        "svf_diff", description="checkpoint kept per seed of irl_* and rl_risk: smallest SVF difference (paper Sec. "
        "V-B) or highest training goal rate of the greedy SVF rollout (ties: smaller SVF difference); bc_*, gail_* "
        "and airl_* keep theirs (socialnav.methods: lowest held-out loss, highest training goal rate), as does "
        "irl_risk_ttc_nc (goal_rate)")
